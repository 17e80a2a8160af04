/* vesiflow: least-squares tension solve by rank-revealing QR (see tension.h). */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include "vesiflow/status.h"
#include "vesiflow/tension.h"

#include <gsl/gsl_cblas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#if defined(HAVE_DGEQP3_) && defined(HAVE_DORMQR_) && defined(HAVE_DTRCON_)
#define VF_LAPACK 1
/* LAPACK (Fortran calling convention: arguments by address, column-major arrays, the
 * lengths of character arguments appended) */
extern void dgeqp3_(const int *m, const int *n, double *a, const int *lda, int *jpvt, double *tau,
                    double *work, const int *lwork, int *info);
extern void dormqr_(const char *side, const char *trans, const int *m, const int *n, const int *k,
                    const double *a, const int *lda, const double *tau, double *c, const int *ldc,
                    double *work, const int *lwork, int *info, size_t side_len, size_t trans_len);
extern void dtrcon_(const char *norm, const char *uplo, const char *diag, const int *n,
                    const double *a, const int *lda, double *rcond, double *work, int *iwork,
                    int *info, size_t norm_len, size_t uplo_len, size_t diag_len);
#endif

void vf_tension_factor_alloc(vf_tension_factor *f) { memset(f, 0, sizeof *f); }

void vf_tension_factor_free(vf_tension_factor *f) {
  if (!f) return;
  free(f->a);
  free(f->tau);
  free(f->perm);
  free(f->scratch);
  vf_tension_factor_alloc(f);
}

/* f->scratch of at least n doubles */
static int scratch_reserve(vf_tension_factor *f, size_t n) {
  if (f->scratch_n >= n) return VF_OK;
  double *s = realloc(f->scratch, n * sizeof *s);
  if (!s) return VF_ENOMEM;
  f->scratch = s;
  f->scratch_n = n;
  return VF_OK;
}

/* storage for an m x k factor */
static int factor_reserve(vf_tension_factor *f, int m, int k) {
  const size_t need = (size_t)m * k;
  if (f->capacity < need || !f->tau || !f->perm || f->k < k) {
    double *a = realloc(f->a, need * sizeof *a);
    if (!a) return VF_ENOMEM;
    f->a = a;
    f->capacity = need;
    double *tau = realloc(f->tau, (size_t)k * sizeof *tau);
    if (!tau) return VF_ENOMEM;
    f->tau = tau;
    int *perm = realloc(f->perm, (size_t)k * sizeof *perm);
    if (!perm) return VF_ENOMEM;
    f->perm = perm;
  }
  return VF_OK;
}

#ifdef VF_LAPACK
/* a holds G column-major (lda = m): A P = Q R by dgeqp3, R in the upper triangle. */
static int factor_lapack(vf_tension_factor *f, int m, int k) {
  int info = 0, lwork = -1;
  double query = 0.0;
  for (int j = 0; j < k; ++j) f->perm[j] = 0; /* all columns free to pivot */
  dgeqp3_(&m, &k, f->a, &m, f->perm, f->tau, &query, &lwork, &info);
  if (info != 0) return VF_ENOCONV;
  lwork = (int)query;
  if (lwork < 3 * k + 1) lwork = 3 * k + 1;
  int st = scratch_reserve(f, (size_t)lwork + 4 * (size_t)k);
  if (st) return st;
  dgeqp3_(&m, &k, f->a, &m, f->perm, f->tau, f->scratch, &lwork, &info);
  if (info != 0) return VF_ENOCONV;
  for (int j = 0; j < k; ++j) f->perm[j] -= 1; /* 1-based */
  /* dtrcon's integer workspace lives past its 3 k doubles */
  double rcond = 0.0;
  dtrcon_("1", "U", "N", &k, f->a, &m, &rcond, f->scratch, (int *)(f->scratch + 3 * (size_t)k),
          &info, 1, 1, 1);
  f->rcond = info == 0 && isfinite(rcond) ? rcond : 0.0;
  return VF_OK;
}
#endif

int vf_tension_factor_compute(vf_tension_factor *f, const double *G, int m, int k) {
  if (!f || !G || k < 1 || m < k) return VF_EINVAL;
  int st = factor_reserve(f, m, k);
  if (st) return st;
  f->m = m;
  f->k = k;
  f->rank = 0;
  f->rcond = 0.0;
  for (size_t i = 0; i < (size_t)m * k; ++i)
    if (!isfinite(G[i])) return VF_ENONFINITE;
#ifdef VF_LAPACK
  for (int i = 0; i < m; ++i) /* column-major for LAPACK */
    for (int j = 0; j < k; ++j) f->a[(size_t)j * m + i] = G[(size_t)i * k + j];
  st = factor_lapack(f, m, k);
  if (st) return st;
#define R_DIAG(i) f->a[(size_t)(i)*m + (i)]
#else
  /* GSL: G P = Q R in place, row-major, Businger-Golub column pivoting */
  memcpy(f->a, G, (size_t)m * k * sizeof *f->a);
  st = scratch_reserve(f, 3 * (size_t)k + (size_t)k);
  if (st) return st;
  gsl_matrix_view QR = gsl_matrix_view_array(f->a, (size_t)m, (size_t)k);
  gsl_vector_view tau = gsl_vector_view_array(f->tau, (size_t)k);
  gsl_vector_view norm = gsl_vector_view_array(f->scratch + 3 * (size_t)k, (size_t)k);
  gsl_vector_view work = gsl_vector_view_array(f->scratch, 3 * (size_t)k);
  gsl_permutation *p = gsl_permutation_alloc((size_t)k);
  if (!p) return VF_ENOMEM;
  int signum;
  if (gsl_linalg_QRPT_decomp(&QR.matrix, &tau.vector, p, &signum, &norm.vector) != GSL_SUCCESS) {
    gsl_permutation_free(p);
    return VF_ENOCONV;
  }
  for (int j = 0; j < k; ++j) f->perm[j] = (int)gsl_permutation_get(p, (size_t)j);
  gsl_permutation_free(p);
  double rcond = 0.0;
  if (gsl_linalg_QRPT_rcond(&QR.matrix, &rcond, &work.vector) != GSL_SUCCESS) rcond = 0.0;
  f->rcond = isfinite(rcond) ? rcond : 0.0;
#define R_DIAG(i) f->a[(size_t)(i)*k + (i)]
#endif
  const double r00 = fabs(R_DIAG(0));
  if (!(r00 > 0.0)) return VF_ESINGULAR;
  int rank = 0;
  while (rank < k && fabs(R_DIAG(rank)) > VF_TENSION_RTOL * r00) ++rank;
#undef R_DIAG
  f->rank = rank;
  return VF_OK;
}

int vf_tension_factor_solve(vf_tension_factor *f, const double *B, int nrhs, double *X) {
  if (!f || !B || !X || nrhs < 1 || f->rank < 1 || !f->a) return VF_EINVAL;
  const int m = f->m, k = f->k, rank = f->rank;
  for (size_t i = 0; i < (size_t)m * nrhs; ++i)
    if (!isfinite(B[i])) return VF_ENONFINITE;
#ifdef VF_LAPACK
  /* The row-major B (m x nrhs) is the column-major B^T: C = B^T Q = (Q^T B)^T in place,
   * then Y^T R11^T = C_1 (the first rank columns of C) by one triangular solve. */
  int info = 0, lwork = -1;
  double query = 0.0;
  dormqr_("R", "N", &nrhs, &m, &k, f->a, &m, f->tau, NULL, &nrhs, &query, &lwork, &info, 1, 1);
  if (info != 0) return VF_ENOCONV;
  lwork = (int)query;
  if (lwork < nrhs) lwork = nrhs;
  int st = scratch_reserve(f, (size_t)m * nrhs + (size_t)lwork);
  if (st) return st;
  double *C = f->scratch, *work = f->scratch + (size_t)m * nrhs;
  memcpy(C, B, (size_t)m * nrhs * sizeof *C);
  dormqr_("R", "N", &nrhs, &m, &k, f->a, &m, f->tau, C, &nrhs, work, &lwork, &info, 1, 1);
  if (info != 0) return VF_ENOCONV;
  cblas_dtrsm(CblasColMajor, CblasRight, CblasUpper, CblasTrans, CblasNonUnit, nrhs, rank, 1.0,
              f->a, m, C, nrhs);
  /* C's column j (j < rank) is row j of Y; x = P y */
  for (int j = 0; j < k; ++j) {
    double *x = X + (size_t)f->perm[j] * nrhs;
    if (j < rank)
      memcpy(x, C + (size_t)j * nrhs, (size_t)nrhs * sizeof *x);
    else
      for (int c = 0; c < nrhs; ++c) x[c] = 0.0;
  }
#else
  /* y = [R11^{-1} (Q^T b)_1; 0], x = P y, one right-hand side at a time */
  int st = scratch_reserve(f, (size_t)m + (size_t)k);
  if (st) return st;
  double *qb = f->scratch, *y = f->scratch + m;
  gsl_matrix_view QR = gsl_matrix_view_array(f->a, (size_t)m, (size_t)k);
  gsl_vector_view tau = gsl_vector_view_array(f->tau, (size_t)k);
  gsl_vector_view qv = gsl_vector_view_array(qb, (size_t)m);
  for (int c = 0; c < nrhs; ++c) {
    for (int i = 0; i < m; ++i) qb[i] = B[(size_t)i * nrhs + c];
    gsl_linalg_QR_QTvec(&QR.matrix, &tau.vector, &qv.vector);
    for (int i = rank - 1; i >= 0; --i) {
      double s = qb[i];
      for (int j = i + 1; j < rank; ++j) s -= f->a[(size_t)i * k + j] * y[j];
      y[i] = s / f->a[(size_t)i * k + i];
    }
    for (int j = 0; j < k; ++j) X[(size_t)f->perm[j] * nrhs + c] = j < rank ? y[j] : 0.0;
  }
#endif
  return VF_OK;
}

int vf_tension_factor_lsq(vf_tension_factor *f, const double *G, const double *b, int m, int k,
                          double *x, vf_tension_info *info) {
  if (!f || !G || !b || !x || k < 1 || m < k) return VF_EINVAL;
  int st = vf_tension_factor_compute(f, G, m, k);
  if (!st) st = vf_tension_factor_solve(f, b, 1, x);
  if (st) return st;
  double res2 = 0.0;
  for (int i = 0; i < m; ++i) {
    double r = -b[i];
    for (int j = 0; j < k; ++j) r += G[(size_t)i * k + j] * x[j];
    res2 += r * r;
  }
  if (info) {
    info->n_modes = k;
    info->rank = f->rank;
    info->cond = f->rcond > 0.0 ? 1.0 / f->rcond : INFINITY;
    info->residual = sqrt(res2 / m);
  }
  return VF_OK;
}

int vf_tension_lsq(const double *G, const double *b, int m, int k, double *x,
                   vf_tension_info *info) {
  if (!G || !b || !x || k < 1 || m < k) return VF_EINVAL;
  vf_tension_factor f;
  vf_tension_factor_alloc(&f);
  const int st = vf_tension_factor_lsq(&f, G, b, m, k, x, info);
  vf_tension_factor_free(&f);
  return st;
}

int vf_tension_lsq_many(const double *G, const double *B, int m, int k, int nrhs, double *X) {
  if (!G || !B || !X || k < 1 || m < k || nrhs < 1) return VF_EINVAL;
  vf_tension_factor f;
  vf_tension_factor_alloc(&f);
  int st = vf_tension_factor_compute(&f, G, m, k);
  if (!st) st = vf_tension_factor_solve(&f, B, nrhs, X);
  vf_tension_factor_free(&f);
  return st;
}
