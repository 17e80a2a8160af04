/* vesiflow: Fejer node grid, regular quadrature and spectral differentiation. */
#include "vesiflow/grid.h"
#include "vesiflow/status.h"

#include <gsl/gsl_cblas.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

int vf_grid_fejer_weights(int n, double *w) {
  if (n < 1 || !w) return VF_EINVAL;
  /* Fejer's first rule (Waldvogel 2006): w_i = (2/n)(1 - 2 sum_{k=1}^{n/2} cos(2k th_i)/(4k^2-1)).
   */
  /* 2 k th_i = 2 k (2i+1) pi / (2n), reduced exactly mod 4n: 4n distinct cosines */
  double *c = malloc(4 * (size_t)n * sizeof *c);
  if (!c) return VF_ENOMEM;
  for (int m = 0; m < 4 * n; ++m) c[m] = cos(m * M_PI / (2.0 * n));
  for (int i = 0; i < n; ++i) {
    double s = 0.0;
    const int step = (2 * (2 * i + 1)) % (4 * n);
    for (int k = 1, m = step; k <= n / 2; ++k, m = m + step >= 4 * n ? m + step - 4 * n : m + step)
      s += c[m] / (4.0 * k * k - 1.0);
    w[i] = 2.0 / n * (1.0 - 2.0 * s);
  }
  free(c);
  return VF_OK;
}

void vf_grid_free(vf_grid *grid) {
  if (!grid) return;
  free(grid->tau);
  free(grid->cos_table);
  memset(grid, 0, sizeof *grid);
}

int vf_grid_alloc(vf_grid *grid, int n) {
  if (!grid) return VF_EINVAL;
  if (n < 4) return VF_EINVAL;
  if (n > VF_MAX_NODES) return VF_ERANGE;
  memset(grid, 0, sizeof *grid);
  const size_t nn = (size_t)n * (size_t)n;
  grid->tau = malloc(3 * (size_t)n * sizeof(double));
  grid->cos_table = malloc(3 * nn * sizeof(double));
  if (!grid->tau || !grid->cos_table) {
    vf_grid_free(grid);
    return VF_ENOMEM;
  }
  grid->n = n;
  grid->theta = grid->tau + n;
  grid->weight = grid->tau + 2 * n;
  grid->ksin_table = grid->cos_table + nn;
  grid->ku_table = grid->cos_table + 2 * nn;
  if (vf_grid_fejer_weights(n, grid->weight)) {
    vf_grid_free(grid);
    return VF_ENOMEM;
  }
  /* k theta_i = (2i+1) k pi / (2n) reduced exactly mod 4n: only the 4n angles
   * m pi / (2n) occur, so their sines and cosines are computed once. */
  double *cm = malloc(8 * (size_t)n * sizeof *cm);
  if (!cm) {
    vf_grid_free(grid);
    return VF_ENOMEM;
  }
  double *sm = cm + 4 * (size_t)n;
  for (int m = 0; m < 4 * n; ++m) {
    const double a = m * M_PI / (2.0 * n);
    cm[m] = cos(a);
    sm[m] = sin(a);
  }
  for (int i = 0; i < n; ++i) {
    const double th = (i + 0.5) * M_PI / n, st = sin(th);
    grid->tau[i] = (i + 0.5) / n;
    grid->theta[i] = th;
    grid->weight[i] /= M_PI * st;
    const int step = (2 * i + 1) % (4 * n);
    for (int k = 0, m = 0; k < n; ++k, m = m + step >= 4 * n ? m + step - 4 * n : m + step) {
      const double sk = sm[m];
      grid->cos_table[(size_t)i * n + k] = cm[m];
      grid->ksin_table[(size_t)i * n + k] = k * sk;
      grid->ku_table[(size_t)i * n + k] = k * sk / st;
    }
  }
  free(cm);
  return VF_OK;
}

int vf_grid_cosine_coefficients(const vf_grid *grid, const double *f, double *a) {
  if (!grid || !f || !a) return VF_EINVAL;
  const int n = grid->n;
  /* a = (2/n) C^T f, then a_0 halved (discrete orthogonality of cos(k theta_j), k < n). */
  cblas_dgemv(CblasRowMajor, CblasTrans, n, n, 2.0 / n, grid->cos_table, n, f, 1, 0.0, a, 1);
  a[0] *= 0.5;
  return VF_OK;
}

int vf_grid_derivatives(const vf_grid *grid, const double *f, double *f_tau, double *f_tautau,
                        double *f_tau_over_sin, double *work) {
  if (!grid || !f || !work) return VF_EINVAL;
  const int n = grid->n;
  vf_grid_cosine_coefficients(grid, f, work);
  /* f_tau = -pi sum k a_k sin(k theta); f_tau/sin = -pi sum k a_k U_{k-1}. */
  if (f_tau)
    cblas_dgemv(CblasRowMajor, CblasNoTrans, n, n, -M_PI, grid->ksin_table, n, work, 1, 0.0, f_tau,
                1);
  if (f_tau_over_sin)
    cblas_dgemv(CblasRowMajor, CblasNoTrans, n, n, -M_PI, grid->ku_table, n, work, 1, 0.0,
                f_tau_over_sin, 1);
  if (f_tautau) {
    /* f_tautau = -pi^2 sum k^2 a_k cos(k theta): scale the coefficients in place. */
    for (int k = 0; k < n; ++k) work[k] *= (double)k * k;
    cblas_dgemv(CblasRowMajor, CblasNoTrans, n, n, -M_PI * M_PI, grid->cos_table, n, work, 1, 0.0,
                f_tautau, 1);
  }
  return VF_OK;
}
