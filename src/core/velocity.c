/* vesiflow: membrane velocity, tension and coefficient rates (velocity.h). */
#include "vesiflow/velocity.h"
#include "vesiflow/status.h"

#include <gsl/gsl_cblas.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void vf_velocity_workspace_free(vf_velocity_workspace *ws) {
  if (!ws) return;
  vf_grid_free(&ws->grid);
  vf_quadrature_free(&ws->quad);
  vf_geometry_free(&ws->geo);
  free(ws->d_even);
  free(ws->A);
  free(ws->scratch);
  memset(ws, 0, sizeof *ws);
}

int vf_velocity_workspace_alloc(vf_velocity_workspace *ws, int n, int n_sigma) {
  if (!ws || n < 8 || n_sigma < 0 || n_sigma >= n) return VF_EINVAL;
  if (n > VF_MAX_NODES) return VF_ERANGE;
  memset(ws, 0, sizeof *ws);
  ws->n = n;
  ws->n_sigma = n_sigma ? n_sigma : n - 1;
  ws->gauge_rate = 1.0;
  ws->gauge_grading = 0.0;
  ws->pull_force = 0.0;
  ws->pull_power = 8;
  ws->pull_scale = 1.0;
  const size_t K = (size_t)ws->n_sigma + 1, nn = (size_t)n * n;
  int st = vf_grid_create(&ws->grid, n);
  if (!st) st = vf_quadrature_create(&ws->quad, &ws->grid);
  if (!st) st = vf_geometry_alloc(&ws->geo, n);
  if (st) {
    vf_velocity_workspace_free(ws);
    return st;
  }
  ws->d_even = malloc(2 * nn * sizeof(double));
  ws->A = malloc(4 * nn * sizeof(double));
  ws->scratch = malloc((7 * K * n + 16 * (size_t)n + K) * sizeof(double));
  if (!ws->d_even || !ws->A || !ws->scratch) {
    vf_velocity_workspace_free(ws);
    return VF_ENOMEM;
  }
  ws->d_odd = ws->d_even + nn;
  /* Spectral tau-derivatives at the nodes:
   * even f = sum_{k<n} a_k cos(k theta): f_tau = -pi sum k a_k sin(k theta);
   * odd f = sum_{k=1..n} b_k sin(k theta): f_tau = pi sum k b_k cos(k theta)
   * (the k = n term has cos(n theta_i) = 0 at the nodes). */
  const vf_grid *g = &ws->grid;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double de = 0.0, dodd = 0.0;
      for (int k = 1; k < n; ++k) {
        de -= M_PI * g->ksin_table[(size_t)i * n + k] * ws->quad.cos_coef[(size_t)k * n + j];
        dodd +=
            M_PI * k * g->cos_table[(size_t)i * n + k] * ws->quad.sin_coef[(size_t)(k - 1) * n + j];
      }
      ws->d_even[(size_t)i * n + j] = de;
      ws->d_odd[(size_t)i * n + j] = dodd;
    }
  return VF_OK;
}

void vf_velocity_result_free(vf_velocity_result *res) {
  if (!res) return;
  free(res->v_rho);
  memset(res, 0, sizeof *res);
}

int vf_velocity_result_alloc(vf_velocity_result *res, int n, int n_sigma) {
  if (!res || n < 8 || n_sigma < 0 || n_sigma >= n) return VF_EINVAL;
  memset(res, 0, sizeof *res);
  const int ns = n_sigma ? n_sigma : n - 1;
  double *b = calloc(6 * (size_t)n + ns + 1, sizeof *b);
  if (!b) return VF_ENOMEM;
  res->n = n;
  res->n_sigma = ns;
  res->v_rho = b;
  res->v_z = b + n;
  res->v_n = b + 2 * n;
  res->u_t = b + 3 * n;
  res->sigma = b + 4 * n;
  res->sigma_coef = b + 5 * n;
  return VF_OK;
}

static int same_shape(const vf_shape *a, const vf_shape *b) {
  if (a->n_harmonics != b->n_harmonics || a->symmetric != b->symmetric) return 0;
  return !memcmp(a->rho, b->rho, (size_t)(a->n_harmonics + 1) * sizeof(double)) &&
         !memcmp(a->z, b->z, (size_t)(a->n_harmonics + 1) * sizeof(double));
}

/* div_s v = (P_tau dv_rho/dtau + Z_tau dv_z/dtau) / S^2 + v_rho / P (paper eq.
 * surface_div_v) for `cols` columns of node fields (v_rho rows 0..n-1, v_z
 * rows n..2n-1 of a 2n x cols row-major block). */
static void surface_div(const vf_velocity_workspace *ws, const double *V, int cols, double *dvr,
                        double *dvz, double *out) {
  const int n = ws->n;
  const vf_geometry *g = &ws->geo;
  cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, n, cols, n, 1.0, ws->d_odd, n, V, cols,
              0.0, dvr, cols);
  cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, n, cols, n, 1.0, ws->d_even, n,
              V + (size_t)n * cols, cols, 0.0, dvz, cols);
  for (int i = 0; i < n; ++i) {
    const double s2 = g->speed[i] * g->speed[i];
    for (int c = 0; c < cols; ++c) {
      const size_t k = (size_t)i * cols + c;
      out[k] = (g->rho_tau[i] * dvr[k] + g->z_tau[i] * dvz[k]) / s2 + V[k] / g->rho[i];
    }
  }
}

/* tau in (0, 1) where Z crosses the mid-plane between the poles (bisection). */
static double midplane_tau(const vf_shape *shape) {
  double zt, zb;
  vf_shape_point(shape, 0.0, NULL, &zt, NULL, NULL);
  vf_shape_point(shape, 1.0, NULL, &zb, NULL, NULL);
  const double zm = 0.5 * (zt + zb);
  double a = 0.0, b = 1.0;
  for (int it = 0; it < 60; ++it) {
    const double c = 0.5 * (a + b);
    double z;
    vf_shape_point(shape, c, NULL, &z, NULL, NULL);
    if ((z - zm) * (zt - zm) > 0.0)
      a = c;
    else
      b = c;
  }
  return 0.5 * (a + b);
}

/* fk += mu (z_i / l)^p n_i: the pulling force density of velocity.h (per unit
 * area, kappa/a^3 with mu = pull_force). */
static int add_pulling_force(const vf_velocity_workspace *ws, double *fk) {
  const int n = ws->n, p = ws->pull_power;
  const double mu = ws->pull_force, l = ws->pull_scale;
  if (!isfinite(mu) || p < 2 || p % 2 || p > 64 || !(l > 0.0) || !isfinite(l)) return VF_EINVAL;
  const vf_geometry *g = &ws->geo;
  for (int i = 0; i < n; ++i) {
    const double h = mu * pow(g->z[i] / l, p);
    fk[i] += h * g->normal_rho[i];
    fk[n + i] += h * g->normal_z[i];
  }
  return VF_OK;
}

int vf_velocity_evaluate(vf_velocity_workspace *ws, const vf_shape *shape, double rate,
                         vf_velocity_result *res) {
  if (!ws || !shape || !res || !isfinite(rate)) return VF_EINVAL;
  const int n = ws->n, K = ws->n_sigma + 1;
  if (res->n != n || res->n_sigma != ws->n_sigma) return VF_EINVAL;
  if (shape->n_harmonics >= n || shape->n_harmonics < 1) return VF_EINVAL;
  int st;
  if (!ws->have_shape || !same_shape(&ws->shape, shape)) {
    ws->have_shape = 0;
    st = vf_geometry_compute(shape, &ws->grid, &ws->geo);
    if (!st) st = vf_single_layer_matrix(&ws->quad, &ws->grid, shape, &ws->geo, ws->A);
    if (st) return st;
    ws->shape = *shape;
    ws->have_shape = 1;
  }
  const vf_geometry *g = &ws->geo;
  const vf_grid *grid = &ws->grid;
  const size_t n2 = 2 * (size_t)n;
  double *Fs = ws->scratch;        /* 2n x K: tension force of each mode */
  double *Vs = Fs + n2 * K;        /* 2n x K: its velocity */
  double *Gm = Vs + n2 * K;        /* n x K: its surface divergence */
  double *d1 = Gm + (size_t)n * K; /* n x K scratch */
  double *d2 = d1 + (size_t)n * K; /* n x K scratch */
  double *fk = d2 + (size_t)n * K; /* 2n: bending force */
  double *vb = fk + n2;            /* 2n: v_ext + SL f_kappa */
  double *rhs = vb + n2;           /* n */
  double *v = rhs + n;             /* 2n: total velocity */
  double *dv = v + n2;             /* n: div of v */
  double *gt = dv + n;             /* n: tangential gauge integrand */
  double *coef = gt + n;           /* n: its cosine coefficients */
  double *tmp = coef + n;          /* 2n */
  double *sig = tmp + n2;          /* K */
  double *vns = sig + K;           /* n: v . n */
  double *us = vns + n;            /* n: tangential velocity */

  /* f_kappa = (f_kappa . n) n; f_sigma[cos(pi k tau)] = sigma_tau e_tau / S - sigma H n */
  for (int i = 0; i < n; ++i) {
    fk[i] = g->bending_force[i] * g->normal_rho[i];
    fk[n + i] = g->bending_force[i] * g->normal_z[i];
    const double s2 = g->speed[i] * g->speed[i], h = g->mean_curvature[i];
    for (int k = 0; k < K; ++k) {
      const double sg = grid->cos_table[(size_t)i * n + k];
      const double sgt = -M_PI * grid->ksin_table[(size_t)i * n + k];
      Fs[(size_t)i * K + k] = sgt * g->rho_tau[i] / s2 - sg * h * g->normal_rho[i];
      Fs[(size_t)(n + i) * K + k] = sgt * g->z_tau[i] / s2 - sg * h * g->normal_z[i];
    }
  }
  if (ws->pull_force != 0.0) {
    st = add_pulling_force(ws, fk);
    if (st) return st;
  }
  cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, (int)n2, K, (int)n2, 1.0, ws->A, (int)n2,
              Fs, K, 0.0, Vs, K);
  cblas_dgemv(CblasRowMajor, CblasNoTrans, (int)n2, (int)n2, 1.0, ws->A, (int)n2, fk, 1, 0.0, vb,
              1);
  for (int i = 0; i < n; ++i) {
    vb[i] += -0.5 * rate * g->rho[i]; /* v_ext = rate (z e_z - rho/2 e_rho) */
    vb[n + i] += rate * g->z[i];
  }
  surface_div(ws, Vs, K, d1, d2, Gm);
  surface_div(ws, vb, 1, tmp, tmp + n, rhs);
  for (int i = 0; i < n; ++i) rhs[i] = -rhs[i];
  vf_tension_info info;
  st = vf_tension_lsq(Gm, rhs, n, K, sig, &info);
  if (st) return st;
  /* total velocity, its divergence, normal part */
  memcpy(v, vb, n2 * sizeof *v);
  cblas_dgemv(CblasRowMajor, CblasNoTrans, (int)n2, K, 1.0, Vs, K, sig, 1, 1.0, v, 1);
  surface_div(ws, v, 1, tmp, tmp + n, dv);
  double div2 = 0.0, maxvn = 0.0, num = 0.0, den = 0.0;
  for (int i = 0; i < n; ++i) {
    div2 += dv[i] * dv[i];
    const double vn = v[i] * g->normal_rho[i] + v[n + i] * g->normal_z[i];
    vns[i] = vn;
    maxvn = fmax(maxvn, fabs(vn));
    num += g->speed[i] * g->c1[i] * vn;
    den += g->speed[i];
  }
  /* gauge: du/dtau = S (<c1 v_n> - c1 v_n + gamma q), u(0) = 0.  Since
   * d ln(S/L)/dt = c1 v_n + du/ds - <c1 v_n>, this gives d ln(S/L)/dt = gamma q with
   * q = ln(psi L / S) - <ln(psi L / S)>_s: the relative speed S/L relaxes to the
   * target psi (normalised, int psi dtau = 1) at the rate gamma, and a stationary
   * shape has a unique parametrisation (no neutral gauge modes: they decay at
   * -gamma).  Both terms have zero arc-length mean, so u(1) = 0 too. */
  const double lam = num / den;
  double length = 0.0, psi_norm = 0.0, qmean = 0.0;
  const double beta = ws->gauge_grading, gamma = ws->gauge_rate;
  for (int i = 0; i < n; ++i) {
    const double c = cos(M_PI * grid->tau[i]);
    length += g->speed[i] / n; /* int_0^1 S dtau: S is even, the node mean is exact */
    psi_norm += (1.0 - beta * c * c) / n;
  }
  for (int i = 0; i < n; ++i) {
    const double c = cos(M_PI * grid->tau[i]);
    const double psi = (1.0 - beta * c * c) / psi_norm;
    us[i] = log(psi * length / g->speed[i]); /* q before centring (us is scratch here) */
    qmean += us[i] * g->speed[i] / n;
  }
  qmean /= length;
  for (int i = 0; i < n; ++i)
    gt[i] = g->speed[i] * (lam - g->c1[i] * vns[i] + (gamma > 0.0 ? gamma * (us[i] - qmean) : 0.0));
  vf_grid_cosine_coefficients(grid, gt, coef);
  for (int i = 0; i < n; ++i) {
    double u = 0.0;
    for (int k = 1; k < n; ++k)
      u += coef[k] * grid->ksin_table[(size_t)i * n + k] / (M_PI * (double)k * k);
    us[i] = u;
  }
  /* dR/dt at the nodes and its projection on the Fourier basis */
  vf_shape r;
  vf_shape_init(&r, shape->n_harmonics, shape->symmetric);
  for (int i = 0; i < n; ++i) {
    const double vn = vns[i], u = us[i], s = g->speed[i];
    tmp[i] = vn * g->normal_rho[i] + u * g->rho_tau[i] / s;
    tmp[n + i] = vn * g->normal_z[i] + u * g->z_tau[i] / s;
  }
  for (int j = 0; j <= shape->n_harmonics; ++j) {
    double a = 0.0, b = 0.0;
    for (int i = 0; i < n; ++i) {
      if (j > 0) a += tmp[i] * grid->ksin_table[(size_t)i * n + j] / j;
      b += tmp[n + i] * grid->cos_table[(size_t)i * n + j];
    }
    r.rho[j] = j > 0 ? a / n : 0.0;
    r.z[j] = b / n;
    if (shape->symmetric && j % 2 == 0) r.rho[j] = r.z[j] = 0.0;
  }
  /* tension at the nodes and at the mid-plane */
  const double tm = midplane_tau(shape);
  double s0 = 0.0;
  for (int k = 0; k < K; ++k) s0 += sig[k] * cos(M_PI * k * tm);
  int finite = isfinite(s0) && isfinite(lam);
  for (size_t k = 0; k < n2; ++k) finite = finite && isfinite(v[k]);
  if (!finite) return VF_ENONFINITE;
  for (int i = 0; i < n; ++i) {
    double sv = 0.0;
    for (int k = 0; k < K; ++k) sv += sig[k] * grid->cos_table[(size_t)i * n + k];
    res->sigma[i] = sv;
    res->v_rho[i] = v[i];
    res->v_z[i] = v[n + i];
    res->v_n[i] = vns[i];
    res->u_t[i] = us[i];
  }
  memcpy(res->sigma_coef, sig, (size_t)K * sizeof *sig);
  res->sigma0 = s0;
  res->max_vn = maxvn;
  res->div_rms = sqrt(div2 / n);
  res->tension = info;
  res->rate = r;
  return VF_OK;
}
