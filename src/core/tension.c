/* vesiflow: least-squares tension solve by rank-revealing QR (see tension.h). */
#include "vesiflow/tension.h"
#include "vesiflow/status.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_permute_vector.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* min || G X - B || for nrhs right-hand sides (B m x nrhs, X k x nrhs, row-major)
 * by one pivoted QR with the truncation of tension.h. */
static int qr_solve(const double *G, const double *B, int m, int k, int nrhs, double *X,
                    int *rank_out, double *rcond_out) {
  gsl_matrix *QR = gsl_matrix_alloc((size_t)m, (size_t)k);
  gsl_vector *tau = gsl_vector_alloc((size_t)k);
  gsl_vector *norm = gsl_vector_alloc((size_t)k);
  gsl_vector *work = gsl_vector_alloc(3 * (size_t)k);
  gsl_vector *qb = gsl_vector_alloc((size_t)m);
  gsl_vector *y = gsl_vector_alloc((size_t)k);
  gsl_permutation *p = gsl_permutation_alloc((size_t)k);
  int st = VF_OK, signum;
  if (!QR || !tau || !norm || !work || !qb || !y || !p) {
    st = VF_ENOMEM;
    goto done;
  }
  for (size_t i = 0; i < (size_t)m * nrhs; ++i)
    if (!isfinite(B[i])) {
      st = VF_ENONFINITE;
      goto done;
    }
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < k; ++j) {
      const double g = G[(size_t)i * k + j];
      if (!isfinite(g)) {
        st = VF_ENONFINITE;
        goto done;
      }
      gsl_matrix_set(QR, (size_t)i, (size_t)j, g);
    }
  /* G P = Q R with |R_00| >= |R_11| >= ... (Businger-Golub column pivoting) */
  if (gsl_linalg_QRPT_decomp(QR, tau, p, &signum, norm) != GSL_SUCCESS) {
    st = VF_ENOCONV;
    goto done;
  }
  const double r00 = fabs(gsl_matrix_get(QR, 0, 0));
  if (!(r00 > 0.0)) {
    st = VF_ESINGULAR;
    goto done;
  }
  int rank = 0;
  while (rank < k && fabs(gsl_matrix_get(QR, (size_t)rank, (size_t)rank)) > VF_TENSION_RTOL * r00)
    ++rank;
  double rcond = 0.0;
  if (rcond_out && gsl_linalg_QRPT_rcond(QR, &rcond, work) != GSL_SUCCESS) rcond = 0.0;
  /* y = [R11^{-1} (Q^T b)_1; 0], x = P y */
  for (int c = 0; c < nrhs; ++c) {
    for (int i = 0; i < m; ++i) gsl_vector_set(qb, (size_t)i, B[(size_t)i * nrhs + c]);
    gsl_linalg_QR_QTvec(QR, tau, qb);
    for (int i = rank - 1; i >= 0; --i) {
      double s = gsl_vector_get(qb, (size_t)i);
      for (int j = i + 1; j < rank; ++j)
        s -= gsl_matrix_get(QR, (size_t)i, (size_t)j) * gsl_vector_get(y, (size_t)j);
      gsl_vector_set(y, (size_t)i, s / gsl_matrix_get(QR, (size_t)i, (size_t)i));
    }
    for (int i = rank; i < k; ++i) gsl_vector_set(y, (size_t)i, 0.0);
    gsl_permute_vector_inverse(p, y);
    for (int j = 0; j < k; ++j) X[(size_t)j * nrhs + c] = gsl_vector_get(y, (size_t)j);
  }
  *rank_out = rank;
  if (rcond_out) *rcond_out = rcond;
done:
  gsl_matrix_free(QR);
  gsl_vector_free(tau);
  gsl_vector_free(norm);
  gsl_vector_free(work);
  gsl_vector_free(qb);
  gsl_vector_free(y);
  gsl_permutation_free(p);
  return st;
}

int vf_tension_lsq(const double *G, const double *b, int m, int k, double *x,
                   vf_tension_info *info) {
  if (!G || !b || !x || k < 1 || m < k) return VF_EINVAL;
  int rank = 0;
  double rcond = 0.0;
  const int st = qr_solve(G, b, m, k, 1, x, &rank, &rcond);
  if (st) return st;
  double res2 = 0.0;
  for (int i = 0; i < m; ++i) {
    double r = -b[i];
    for (int j = 0; j < k; ++j) r += G[(size_t)i * k + j] * x[j];
    res2 += r * r;
  }
  if (info) {
    info->n_modes = k;
    info->rank = rank;
    info->cond = rcond > 0.0 ? 1.0 / rcond : INFINITY;
    info->residual = sqrt(res2 / m);
  }
  return VF_OK;
}

int vf_tension_lsq_many(const double *G, const double *B, int m, int k, int nrhs, double *X) {
  if (!G || !B || !X || k < 1 || m < k || nrhs < 1) return VF_EINVAL;
  int rank = 0;
  return qr_solve(G, B, m, k, nrhs, X, &rank, NULL);
}
