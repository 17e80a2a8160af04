/* vesiflow: least-squares tension solve by SVD (see tension.h). */
#include "vesiflow/tension.h"
#include "vesiflow/status.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

int vf_tension_lsq(const double *G, const double *b, int m, int k, double *x,
                   vf_tension_info *info) {
  if (!G || !b || !x || k < 1 || m < k) return VF_EINVAL;
  gsl_matrix *U = gsl_matrix_alloc((size_t)m, (size_t)k);
  gsl_matrix *V = gsl_matrix_alloc((size_t)k, (size_t)k);
  gsl_vector *s = gsl_vector_alloc((size_t)k);
  gsl_vector *w = gsl_vector_alloc((size_t)k);
  int st = VF_OK;
  if (!U || !V || !s || !w) {
    st = VF_ENOMEM;
    goto done;
  }
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < k; ++j) {
      const double g = G[(size_t)i * k + j];
      if (!isfinite(g)) {
        st = VF_ENONFINITE;
        goto done;
      }
      gsl_matrix_set(U, (size_t)i, (size_t)j, g);
    }
  /* One-sided Jacobi: accurate small singular values, which the gauge needs. */
  if (gsl_linalg_SV_decomp_jacobi(U, V, s) != GSL_SUCCESS) {
    st = VF_ENOCONV;
    goto done;
  }
  double smax = 0.0, smin = INFINITY;
  for (int j = 0; j < k; ++j) {
    smax = fmax(smax, gsl_vector_get(s, (size_t)j));
    smin = fmin(smin, gsl_vector_get(s, (size_t)j));
  }
  if (!(smax > 0.0)) {
    st = VF_ESINGULAR;
    goto done;
  }
  /* x = sum_{s_j > tol} v_j (u_j . b) / s_j */
  int rank = 0;
  for (int j = 0; j < k; ++j) {
    const double sj = gsl_vector_get(s, (size_t)j);
    double c = 0.0;
    if (sj > VF_TENSION_RTOL * smax) {
      for (int i = 0; i < m; ++i) c += gsl_matrix_get(U, (size_t)i, (size_t)j) * b[i];
      c /= sj;
      ++rank;
    }
    gsl_vector_set(w, (size_t)j, c);
  }
  double res2 = 0.0;
  for (int j = 0; j < k; ++j) {
    double a = 0.0;
    for (int l = 0; l < k; ++l)
      a += gsl_matrix_get(V, (size_t)j, (size_t)l) * gsl_vector_get(w, (size_t)l);
    x[j] = a;
  }
  for (int i = 0; i < m; ++i) {
    double r = -b[i];
    for (int j = 0; j < k; ++j) r += G[(size_t)i * k + j] * x[j];
    res2 += r * r;
  }
  if (info) {
    info->n_modes = k;
    info->rank = rank;
    info->cond = smin > 0.0 ? smax / smin : INFINITY;
    info->residual = sqrt(res2 / m);
  }
done:
  gsl_matrix_free(U);
  gsl_matrix_free(V);
  gsl_vector_free(s);
  gsl_vector_free(w);
  return st;
}
