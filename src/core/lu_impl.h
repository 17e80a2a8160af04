/* vesiflow core, internal: the dense LU factors and the residual norm shared by
 * Newton, continuation and the fold solve (newton.c, continuation.c, fold.c). */
#ifndef VESIFLOW_LU_IMPL_H
#define VESIFLOW_LU_IMPL_H

#include "gsl_guard_impl.h"
#include "vesiflow/status.h"

#include <gsl/gsl_linalg.h>
#include <math.h>

static inline double vf__max_abs(int n, const double *v) {
  double m = 0.0;
  for (int i = 0; i < n; ++i) {
    if (!isfinite(v[i])) return INFINITY;
    if (fabs(v[i]) > m) m = fabs(v[i]);
  }
  return m;
}

/* LU factors of the m x m row-major matrix a (overwritten) into a and p; an
 * exactly singular or numerically rank-deficient pivot is VF_ESINGULAR. */
static inline int vf__lu_factor(int m, double *a, gsl_permutation *p) {
  gsl_matrix_view A = gsl_matrix_view_array(a, (size_t)m, (size_t)m);
  int sign;
  if (gsl_linalg_LU_decomp(&A.matrix, p, &sign)) return VF_ESINGULAR;
  double big = 0.0, small = INFINITY;
  for (int i = 0; i < m; ++i) {
    double d = fabs(gsl_matrix_get(&A.matrix, (size_t)i, (size_t)i));
    if (d > big) big = d;
    if (d < small) small = d;
  }
  return small > 1e-15 * big ? VF_OK : VF_ESINGULAR;
}

/* b -> x with the factors of vf__lu_factor. */
static inline int vf__lu_solve(int m, const double *lu, const gsl_permutation *p, double *b) {
  gsl_matrix_const_view A = gsl_matrix_const_view_array(lu, (size_t)m, (size_t)m);
  gsl_vector_view B = gsl_vector_view_array(b, (size_t)m);
  const int pivots = vf__lu_pivots_check(&A.matrix);
  if (pivots) return pivots;
  if (gsl_linalg_LU_svx(&A.matrix, p, &B.vector)) return VF_ESINGULAR;
  return vf__max_abs(m, b) < INFINITY ? VF_OK : VF_ENONFINITE;
}

#endif
