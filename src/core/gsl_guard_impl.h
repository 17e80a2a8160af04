/* vesiflow core, internal: the checks made before a GSL call.
 *
 * GSL reports a violated precondition (a singular LU factor, mismatched sizes, a
 * function value that is not finite) through gsl_error(), whose default handler aborts
 * the process.  The library must never abort its caller and must not touch the
 * process-wide handler (that would be a mutable global, and not thread-safe), so each
 * GSL call is made only with inputs that it accepts, and anything else is a status. */
#ifndef VESIFLOW_GSL_GUARD_IMPL_H
#define VESIFLOW_GSL_GUARD_IMPL_H

#include <math.h>

#include <gsl/gsl_matrix.h>

#include "vesiflow/status.h"

/* The pivots of an LU factor: gsl_linalg_LU_svx and _solve call the error handler on
 * an exactly zero one (VF_ESINGULAR); a non-finite one would only spread (VF_ENONFINITE). */
static inline int vf__lu_pivots_check(const gsl_matrix *lu) {
  const size_t n = lu->size1 < lu->size2 ? lu->size1 : lu->size2;
  for (size_t i = 0; i < n; ++i) {
    const double d = lu->data[i * lu->tda + i];
    if (d == 0.0) return VF_ESINGULAR;
    if (!isfinite(d)) return VF_ENONFINITE;
  }
  return VF_OK;
}

/* All entries finite (the iterative eigenvalue and SVD solvers get no NaN or inf). */
static inline int vf__matrix_finite(const gsl_matrix *a) {
  for (size_t i = 0; i < a->size1; ++i)
    for (size_t j = 0; j < a->size2; ++j)
      if (!isfinite(a->data[i * a->tda + j])) return 0;
  return 1;
}

static inline int vf__array_finite(const double *v, size_t n) {
  for (size_t i = 0; i < n; ++i)
    if (!isfinite(v[i])) return 0;
  return 1;
}

#endif
