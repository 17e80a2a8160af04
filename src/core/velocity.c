/* vesiflow: membrane velocity, tension and coefficient rates (velocity.h). */
#include "vesiflow/velocity.h"
#include "blas_impl.h"
#include "geometry_impl.h"
#include "vesiflow/gauge.h"
#include "vesiflow/status.h"

#include <gsl/gsl_cblas.h>
#include <math.h>
#ifdef _OPENMP
#include <omp.h>
#endif
#include <stdlib.h>
#include <string.h>

void vf_velocity_workspace_free(vf_velocity_workspace *ws) {
  if (!ws) return;
  vf_grid_free(&ws->grid);
  vf_quadrature_free(&ws->quad);
  vf_geometry_free(&ws->geo);
  vf_tension_factor_free(&ws->tension);
  free(ws->d_even);
  free(ws->A);
  free(ws->scratch);
  free(ws->gauge_integral);
  memset(ws, 0, sizeof *ws);
}

int vf_velocity_workspace_alloc(vf_velocity_workspace *ws, int n, int n_sigma) {
  if (!ws || n < 8 || n_sigma < 0 || n_sigma >= n) return VF_EINVAL;
  if (n > VF_MAX_NODES) return VF_ERANGE;
  memset(ws, 0, sizeof *ws);
  ws->n = n;
  ws->n_sigma = n_sigma ? n_sigma : n - 1;
  ws->gauge_rate = 1.0;
  vf_gauge_profile_graded(&ws->gauge, 0.0);
  ws->pull_force = 0.0;
  ws->bending = 1.0;
  ws->pull_power = 8;
  ws->pull_scale = 1.0;
  const size_t K = (size_t)ws->n_sigma + 1, nn = (size_t)n * n;
  int st = vf_grid_alloc(&ws->grid, n);
  if (!st) st = vf_quadrature_alloc(&ws->quad, &ws->grid);
  if (!st) st = vf_geometry_alloc(&ws->geo, n);
  if (st) {
    vf_velocity_workspace_free(ws);
    return st;
  }
  const size_t hh = (size_t)((n + 1) / 2) * ((n + 1) / 2);
  ws->d_even = malloc((2 * nn + 2 * hh) * sizeof(double));
  ws->A = malloc(4 * nn * sizeof(double));
  ws->scratch = malloc((7 * K * n + 16 * (size_t)n + K) * sizeof(double));
  ws->gauge_integral = malloc(nn * sizeof(double));
  if (!ws->d_even || !ws->A || !ws->scratch || !ws->gauge_integral) {
    vf_velocity_workspace_free(ws);
    return VF_ENOMEM;
  }
  ws->d_odd = ws->d_even + nn;
  ws->d_fold_odd = ws->d_odd + nn;
  ws->d_fold_even = ws->d_fold_odd + hh;
  /* Spectral tau-derivatives at the nodes:
   * even f = sum_{k<n} a_k cos(k theta): f_tau = -pi sum k a_k sin(k theta);
   * odd f = sum_{k=1..n} b_k sin(k theta): f_tau = pi sum k b_k cos(k theta)
   * (the k = n term has cos(n theta_i) = 0 at the nodes). */
  const vf_grid *g = &ws->grid;
  /* as products (node values of the derivative's series) x (coefficients from node
   * values): d_even = E cos_coef with E_ik = -pi k sin(k theta_i) (k >= 1), d_odd =
   * O sin_coef with O_i,k-1 = pi k cos(k theta_i) (k = 1..n-1; sin_coef's row k - 1
   * is the coefficient of sin(k theta)), formed by BLAS products: a triple loop is
   * slow at the largest node counts (docs/performance.md, "Barriers: what a path
   * point costs") */
  double *ks = malloc(nn * sizeof *ks);
  if (!ks) {
    vf_velocity_workspace_free(ws);
    return VF_ENOMEM;
  }
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < n; ++k)
      ks[(size_t)i * n + k] = k ? -M_PI * g->ksin_table[(size_t)i * n + k] : 0.0;
  vf__gemm_columns(n, n, n, 1.0, ks, n, ws->quad.cos_coef, n, 0.0, ws->d_even, n);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < n; ++k)
      ks[(size_t)i * n + k] =
          k + 1 < n ? M_PI * (k + 1) * g->cos_table[(size_t)i * n + k + 1] : 0.0;
  vf__gemm_columns(n, n, n, 1.0, ks, n, ws->quad.sin_coef, n, 0.0, ws->d_odd, n);
  /* u = U g: u(tau_i) = int_0^tau_i g dtau for an even g by its cosine series
   * (u_i = sum_k a_k sin(k theta_i) / (pi k), the gauge of vf_velocity_evaluate) */
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < n; ++k)
      ks[(size_t)i * n + k] = k ? g->ksin_table[(size_t)i * n + k] / (M_PI * (double)k * k) : 0.0;
  vf__gemm_columns(n, n, n, 1.0, ks, n, ws->quad.cos_coef, n, 0.0, ws->gauge_integral, n);
  free(ks);
  /* the folded derivatives for the symmetric subspace (surface_div): rows i < h, a
   * node's column plus (d_odd, on rho: even under tau -> 1 - tau) or minus (d_even, on
   * z: odd) its mirror image's, the middle node of an odd n once */
  const int h = (n + 1) / 2;
  for (int i = 0; i < h; ++i)
    for (int j = 0; j < h; ++j) {
      const int jm = n - 1 - j;
      const size_t a = (size_t)i * n + j, b = (size_t)i * n + jm, f = (size_t)i * h + j;
      ws->d_fold_odd[f] = ws->d_odd[a] + (jm != j ? ws->d_odd[b] : 0.0);
      ws->d_fold_even[f] = ws->d_even[a] - (jm != j ? ws->d_even[b] : 0.0);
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
/* div_s of node fields V (2n rows, `cols` columns) into out (n rows); dvr, dvz are
 * scratch of n rows.  In the symmetric subspace (the cached shape's) every such field is
 * of the symmetric kind (v_rho even, v_z odd under tau -> 1 - tau) and its divergence
 * even: the upper half by the folded derivatives, the lower half its mirror image. */
static void surface_div(const vf_velocity_workspace *ws, const double *V, int cols, double *dvr,
                        double *dvz, double *out) {
  const int n = ws->n, folded = ws->have_shape && ws->shape.symmetric;
  const int rows = folded ? (n + 1) / 2 : n;
  const vf_geometry *g = &ws->geo;
  const size_t c0 = (size_t)cols;
  if (folded) {
    vf__gemm_columns(rows, cols, rows, 1.0, ws->d_fold_odd, rows, V, cols, 0.0, dvr, cols);
    vf__gemm_columns(rows, cols, rows, 1.0, ws->d_fold_even, rows, V + n * c0, cols, 0.0, dvz,
                     cols);
  } else {
    vf__gemm_columns(n, cols, n, 1.0, ws->d_odd, n, V, cols, 0.0, dvr, cols);
    vf__gemm_columns(n, cols, n, 1.0, ws->d_even, n, V + n * c0, cols, 0.0, dvz, cols);
  }
  for (int i = 0; i < rows; ++i) {
    const double s2 = g->speed[i] * g->speed[i];
    for (int c = 0; c < cols; ++c) {
      const size_t k = (size_t)i * cols + c;
      out[k] = (g->rho_tau[i] * dvr[k] + g->z_tau[i] * dvz[k]) / s2 + V[k] / g->rho[i];
    }
  }
  for (int i = rows; i < n; ++i)
    memcpy(out + (size_t)i * c0, out + (size_t)(n - 1 - i) * c0, c0 * sizeof *out);
}

/* Y = A X + beta Y for node fields X, Y of 2n rows and `cols` columns (row-major, ld
 * cols), with the workspace's single layer: the full matrix, or in the symmetric
 * subspace the folded one (quadrature.h), which takes the upper half of X (the
 * densities there are of the symmetric kind) and gives the upper half of A X, the
 * lower half its mirror image (v_rho even, v_z odd under tau -> 1 - tau).  T is
 * scratch of 2h cols (folded case only). */
static void single_layer_apply(const vf_velocity_workspace *ws, const double *X, int cols,
                               double beta, double *Y, double *T) {
  const int n = ws->n;
  if (!ws->shape.symmetric) {
    vf__gemm_columns(2 * n, cols, 2 * n, 1.0, ws->A, 2 * n, X, cols, beta, Y, cols);
    return;
  }
  const int h = ws->quad.n_half;
  const size_t c = (size_t)cols;
  vf__gemm_columns(2 * h, cols, h, 1.0, ws->A, 2 * h, X, cols, 0.0, T, cols);
  vf__gemm_columns(2 * h, cols, h, 1.0, ws->A + h, 2 * h, X + n * c, cols, 1.0, T, cols);
  for (int i = 0; i < n; ++i) {
    const int up = i < h ? i : n - 1 - i;
    const double sz = i < h ? 1.0 : -1.0;
    double *yr = Y + i * c, *yz = Y + (n + i) * c;
    const double *tr = T + up * c, *tz = T + (h + up) * c;
    for (size_t k = 0; k < c; ++k) {
      yr[k] = (beta != 0.0 ? beta * yr[k] : 0.0) + tr[k];
      yz[k] = (beta != 0.0 ? beta * yz[k] : 0.0) + sz * tz[k];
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

/* fk += mu h_i n_i: the pulling force density of velocity.h (per unit area,
 * kappa/a^3 with mu = pull_force).  Even p: h = (z/l)^p.  Odd p: the centred
 * asymmetry density h = (zeta/l)^p - c zeta/l, zeta = z - z_c, z_c the volume
 * centroid and c = p M / V, M = int_V (zeta/l)^(p-1) dV: the variation of
 * Lambda = int_V (zeta/l)^p dV, whose second term comes from the centroid's
 * own variation dz_c = int zeta dn dS / V and makes the net force vanish
 * (int_V d/dz h dV = (p/l)(M - c V) = 0).  The volume integrals use the node
 * rule of grid.h, as in pulling.c (the integrands are odd in theta). */
static int add_pulling_force(const vf_velocity_workspace *ws, const vf_geometry *g, double *fk) {
  const int n = ws->n, p = ws->pull_power;
  const double mu = ws->pull_force, l = ws->pull_scale;
  if (!isfinite(mu) || p < 2 || p > 64 || !(l > 0.0) || !isfinite(l)) return VF_EINVAL;
  double zc = 0.0, c = 0.0;
  if (p % 2) {
    const double *w = ws->grid.weight;
    double V = 0.0, Z = 0.0, M = 0.0;
    for (int i = 0; i < n; ++i) {
      const double dv = -M_PI * w[i] * g->rho[i] * g->rho[i] * g->z_tau[i];
      V += dv;
      Z += dv * g->z[i];
    }
    if (!(V > 0.0)) return VF_EBADSHAPE;
    zc = Z / V;
    for (int i = 0; i < n; ++i)
      M -= M_PI * w[i] * g->rho[i] * g->rho[i] * g->z_tau[i] * pow((g->z[i] - zc) / l, p - 1);
    c = p * M / V;
  }
  for (int i = 0; i < n; ++i) {
    const double zeta = (g->z[i] - zc) / l;
    const double h = mu * (pow(zeta, p) - c * zeta);
    fk[i] += h * g->normal_rho[i];
    fk[n + i] += h * g->normal_z[i];
  }
  return VF_OK;
}

/* Pointers into the workspace scratch of one evaluation (kept after it for the
 * Jacobian). */
typedef struct eval_scratch {
  double *Fs;   /* 2n x K: tension force of each mode */
  double *Vs;   /* 2n x K: its velocity */
  double *Gm;   /* n x K: its surface divergence */
  double *d1;   /* n x K scratch */
  double *d2;   /* n x K scratch */
  double *fk;   /* 2n: bending (and pulling) force */
  double *vb;   /* 2n: v_ext + SL f_kappa */
  double *rhs;  /* n */
  double *v;    /* 2n: total velocity */
  double *dv;   /* n: div of v */
  double *gt;   /* n: tangential gauge integrand */
  double *coef; /* n: its cosine coefficients */
  double *tmp;  /* 2n */
  double *sig;  /* K: tension coefficients */
  double *vns;  /* n: v . n */
  double *us;   /* n: tangential velocity */
} eval_scratch;

static void scratch_layout(const vf_velocity_workspace *ws, eval_scratch *s) {
  const size_t n = (size_t)ws->n, n2 = 2 * n, K = (size_t)ws->n_sigma + 1;
  s->Fs = ws->scratch;
  s->Vs = s->Fs + n2 * K;
  s->Gm = s->Vs + n2 * K;
  s->d1 = s->Gm + n * K;
  s->d2 = s->d1 + n * K;
  s->fk = s->d2 + n * K;
  s->vb = s->fk + n2;
  s->rhs = s->vb + n2;
  s->v = s->rhs + n;
  s->dv = s->v + n2;
  s->gt = s->dv + n;
  s->coef = s->gt + n;
  s->tmp = s->coef + n;
  s->sig = s->tmp + n2;
  s->vns = s->sig + K;
  s->us = s->vns + n;
}

/* The gauge's target (velocity.h): q_i = ln(psi_i L / S_i) before centring, its
 * arc-length mean and the meridian length L = int_0^1 S dtau (S is even: the
 * node mean is exact). */
static void gauge_target(const vf_velocity_workspace *ws, const vf_geometry *g, double *q,
                         double *qmean, double *length) {
  const int n = ws->n;
  const vf_grid *grid = &ws->grid;
  const vf_gauge_profile *profile = &ws->gauge;
  double L = 0.0, psi_norm = 0.0, qm = 0.0;
  /* psi at the nodes first (q is the scratch), then normalised by its node mean */
  for (int i = 0; i < n; ++i) {
    q[i] = vf_gauge_profile_density(profile, grid->tau[i]);
    L += g->speed[i] / n;
    psi_norm += q[i] / n;
  }
  for (int i = 0; i < n; ++i) {
    const double psi = q[i] / psi_norm;
    q[i] = log(psi * L / g->speed[i]);
    qm += q[i] * g->speed[i] / n;
  }
  *qmean = qm / L;
  *length = L;
}

/* The tension modes that enter: cos(pi m tau) for m = 0..K-1, or, in the symmetric
 * subspace, the even m only (the tension of an up-down symmetric shape is even about
 * the equator; the odd modes' divergences are antisymmetric, orthogonal to the even
 * ones and to the symmetric right-hand side, so they drop out of the least squares
 * exactly).  Column c of the tension arrays is the mode m = stride c. */
static int tension_columns(const vf_velocity_workspace *ws, const vf_shape *shape, int *stride) {
  const int K = ws->n_sigma + 1;
  *stride = shape->symmetric ? 2 : 1;
  return shape->symmetric ? (K + 1) / 2 : K;
}

/* The geometry and the single-layer matrix of the shape, unless the workspace holds
 * them already (a new rate on the same shape reuses the matrix). */
static int cache_shape(vf_velocity_workspace *ws, const vf_shape *shape) {
  if (ws->have_shape && same_shape(&ws->shape, shape)) return VF_OK;
  ws->have_shape = 0;
  int st = vf_geometry_compute(shape, &ws->grid, &ws->geo);
  /* the symmetric subspace's densities are all of the symmetric kind: the folded matrix */
  if (!st)
    st = shape->symmetric
             ? vf_quadrature_single_layer_symmetric(&ws->quad, &ws->grid, shape, &ws->geo, ws->A)
             : vf_quadrature_single_layer(&ws->quad, &ws->grid, shape, &ws->geo, ws->A);
  if (st) return st;
  ws->shape = *shape;
  ws->have_shape = 1;
  return VF_OK;
}

/* The bending (and pulling) force fk and the force Fs of each of the K tension modes
 * (column k is the mode m = ms k). */
static int membrane_forces(const vf_velocity_workspace *ws, int K, int ms, const eval_scratch *sc) {
  const int n = ws->n;
  const vf_geometry *g = &ws->geo;
  const vf_grid *grid = &ws->grid;
  double *Fs = sc->Fs, *fk = sc->fk;
  /* f_kappa = (f_kappa . n) n; f_sigma[cos(pi k tau)] = sigma_tau e_tau / S - sigma H n */
  for (int i = 0; i < n; ++i) {
    fk[i] = ws->bending * g->bending_force[i] * g->normal_rho[i];
    fk[n + i] = ws->bending * g->bending_force[i] * g->normal_z[i];
    const double s2 = g->speed[i] * g->speed[i], h = g->mean_curvature[i];
    for (int k = 0; k < K; ++k) {
      const double sg = grid->cos_table[(size_t)i * n + ms * k];
      const double sgt = -M_PI * grid->ksin_table[(size_t)i * n + ms * k];
      Fs[(size_t)i * K + k] = sgt * g->rho_tau[i] / s2 - sg * h * g->normal_rho[i];
      Fs[(size_t)(n + i) * K + k] = sgt * g->z_tau[i] / s2 - sg * h * g->normal_z[i];
    }
  }
  return ws->pull_force != 0.0 ? add_pulling_force(ws, g, fk) : VF_OK;
}

/* The tension sig: the velocities of the forces (vb with the external flow), and the
 * least-squares tension whose velocity cancels the surface divergence of vb. */
static int solve_tension(vf_velocity_workspace *ws, double rate, int K, const eval_scratch *sc,
                         vf_tension_info *info) {
  const int n = ws->n;
  const vf_geometry *g = &ws->geo;
  double *rhs = sc->rhs, *vb = sc->vb, *tmp = sc->tmp;
  single_layer_apply(ws, sc->Fs, K, 0.0, sc->Vs, sc->d1); /* d1, d2 and tmp are free until later */
  single_layer_apply(ws, sc->fk, 1, 0.0, vb, tmp);
  for (int i = 0; i < n; ++i) {
    vb[i] += -0.5 * rate * g->rho[i]; /* v_ext = rate (z e_z - rho/2 e_rho) */
    vb[n + i] += rate * g->z[i];
  }
  surface_div(ws, sc->Vs, K, sc->d1, sc->d2, sc->Gm);
  surface_div(ws, vb, 1, tmp, tmp + n, rhs);
  for (int i = 0; i < n; ++i) rhs[i] = -rhs[i];
  return vf_tension_factor_lsq(&ws->tension, sc->Gm, rhs, n, K, sc->sig, info);
}

/* The total velocity v, its divergence dv and normal part vns; the sums of the result
 * (div2 = sum dv^2, the largest |v_n|) and lam = <c1 v_n>, the arc-length mean. */
static void total_velocity(const vf_velocity_workspace *ws, int K, const eval_scratch *sc,
                           double *div2_out, double *maxvn_out, double *lam_out) {
  const int n = ws->n;
  const size_t n2 = 2 * (size_t)n;
  const vf_geometry *g = &ws->geo;
  double *v = sc->v, *dv = sc->dv, *vns = sc->vns, *tmp = sc->tmp;
  memcpy(v, sc->vb, n2 * sizeof *v);
  cblas_dgemv(CblasRowMajor, CblasNoTrans, (int)n2, K, 1.0, sc->Vs, K, sc->sig, 1, 1.0, v, 1);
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
  *div2_out = div2;
  *maxvn_out = maxvn;
  *lam_out = num / den;
}

/* The tangential velocity us of the gauge.
 * gauge: du/dtau = S (<c1 v_n> - c1 v_n + gamma q), u(0) = 0.  Since
 * d ln(S/L)/dt = c1 v_n + du/ds - <c1 v_n>, this gives d ln(S/L)/dt = gamma q with
 * q = ln(psi L / S) - <ln(psi L / S)>_s: the relative speed S/L relaxes to the
 * target psi (normalised, int psi dtau = 1) at the rate gamma, and a stationary
 * shape has a unique parametrisation (no neutral gauge modes: they decay at
 * -gamma).  Both terms have zero arc-length mean, so u(1) = 0 too. */
static void gauge_velocity(const vf_velocity_workspace *ws, double lam, const eval_scratch *sc) {
  const int n = ws->n;
  const vf_geometry *g = &ws->geo;
  const vf_grid *grid = &ws->grid;
  double *gt = sc->gt, *coef = sc->coef, *vns = sc->vns, *us = sc->us;
  const double gamma = ws->gauge_rate;
  double length, qmean;
  gauge_target(ws, g, us, &qmean, &length); /* q before centring (us is scratch here) */
  for (int i = 0; i < n; ++i)
    gt[i] = g->speed[i] * (lam - g->c1[i] * vns[i] + (gamma > 0.0 ? gamma * (us[i] - qmean) : 0.0));
  vf_grid_cosine_coefficients(grid, gt, coef);
  for (int i = 0; i < n; ++i) {
    double u = 0.0;
    for (int k = 1; k < n; ++k)
      u += coef[k] * grid->ksin_table[(size_t)i * n + k] / (M_PI * (double)k * k);
    us[i] = u;
  }
}

/* dR/dt at the nodes and its projection r on the Fourier basis of the shape. */
static void coefficient_rates(const vf_velocity_workspace *ws, const vf_shape *shape,
                              const eval_scratch *sc, vf_shape *r) {
  const int n = ws->n;
  const vf_geometry *g = &ws->geo;
  const vf_grid *grid = &ws->grid;
  const double *vns = sc->vns, *us = sc->us;
  double *tmp = sc->tmp;
  vf_shape_init(r, shape->n_harmonics, shape->symmetric);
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
    r->rho[j] = j > 0 ? a / n : 0.0;
    r->z[j] = b / n;
    if (shape->symmetric && j % 2 == 0) r->rho[j] = r->z[j] = 0.0;
  }
}

/* The node fields of the result: the tension at the nodes, the velocity and its normal
 * and tangential parts, and the tension's coefficients per mode m. */
static void store_nodes(const vf_velocity_workspace *ws, int K, int ms, const eval_scratch *sc,
                        vf_velocity_result *res) {
  const int n = ws->n, Kall = ws->n_sigma + 1;
  const vf_grid *grid = &ws->grid;
  const double *sig = sc->sig, *v = sc->v;
  for (int i = 0; i < n; ++i) {
    double sv = 0.0;
    for (int k = 0; k < K; ++k) sv += sig[k] * grid->cos_table[(size_t)i * n + ms * k];
    res->sigma[i] = sv;
    res->v_rho[i] = v[i];
    res->v_z[i] = v[n + i];
    res->v_n[i] = sc->vns[i];
    res->u_t[i] = sc->us[i];
  }
  memset(res->sigma_coef, 0, (size_t)Kall * sizeof *sig); /* per mode m, the odd ones 0 */
  for (int k = 0; k < K; ++k) res->sigma_coef[ms * k] = sig[k];
}

int vf_velocity_evaluate(vf_velocity_workspace *ws, const vf_shape *shape, double rate,
                         vf_velocity_result *res) {
  if (!ws || !shape || !res || !isfinite(rate)) return VF_EINVAL;
  const int n = ws->n;
  int ms;
  const int K = tension_columns(ws, shape, &ms);
  if (res->n != n || res->n_sigma != ws->n_sigma) return VF_EINVAL;
  if (shape->n_harmonics >= n || shape->n_harmonics < 1) return VF_EINVAL;
  int st = cache_shape(ws, shape);
  if (st) return st;
  eval_scratch sc;
  scratch_layout(ws, &sc);
  st = membrane_forces(ws, K, ms, &sc);
  if (st) return st;
  vf_tension_info info;
  st = solve_tension(ws, rate, K, &sc, &info);
  if (st) return st;
  double div2, maxvn, lam;
  total_velocity(ws, K, &sc, &div2, &maxvn, &lam);
  gauge_velocity(ws, lam, &sc);
  vf_shape r;
  coefficient_rates(ws, shape, &sc, &r);
  /* tension at the mid-plane; nothing is stored unless the whole state is finite */
  const double tm = midplane_tau(shape);
  double s0 = 0.0;
  for (int k = 0; k < K; ++k) s0 += sc.sig[k] * cos(M_PI * ms * k * tm);
  int finite = isfinite(s0) && isfinite(lam);
  for (size_t k = 0; k < 2 * (size_t)n; ++k) finite = finite && isfinite(sc.v[k]);
  if (!finite) return VF_ENONFINITE;
  store_nodes(ws, K, ms, &sc, res);
  res->sigma0 = s0;
  res->max_vn = maxvn;
  res->div_rms = sqrt(div2 / n);
  res->tension = info;
  res->rate = r;
  return VF_OK;
}

int vf_velocity_force_density(const vf_velocity_workspace *ws, const vf_velocity_result *result,
                              double *f) {
  if (!ws || !result || !f || !ws->have_shape) return VF_EINVAL;
  const int n = ws->n, K = ws->n_sigma + 1;
  if (result->n != n || result->n_sigma != ws->n_sigma) return VF_EINVAL;
  const vf_geometry *g = &ws->geo;
  const vf_grid *grid = &ws->grid;
  double *tmp = malloc(2 * (size_t)n * sizeof *tmp);
  if (!tmp) return VF_ENOMEM;
  /* sigma_tau from the tension's cosine modes, as the tension force of
   * vf_velocity_evaluate (the odd modes of a symmetric shape are stored as 0) */
  for (int i = 0; i < n; ++i) {
    double sv = 0.0, st = 0.0;
    for (int k = 0; k < K; ++k) {
      sv += result->sigma_coef[k] * grid->cos_table[(size_t)i * n + k];
      st -= M_PI * result->sigma_coef[k] * grid->ksin_table[(size_t)i * n + k];
    }
    const double s2 = g->speed[i] * g->speed[i], h = g->mean_curvature[i];
    const double fn = ws->bending * g->bending_force[i] - sv * h;
    tmp[i] = fn * g->normal_rho[i] + st * g->rho_tau[i] / s2;
    tmp[n + i] = fn * g->normal_z[i] + st * g->z_tau[i] / s2;
  }
  const int status = ws->pull_force != 0.0 ? add_pulling_force(ws, g, tmp) : VF_OK;
  for (int k = 0; k < 2 * n && !status; ++k)
    if (!isfinite(tmp[k])) {
      free(tmp);
      return VF_ENONFINITE;
    }
  if (!status) memcpy(f, tmp, 2 * (size_t)n * sizeof *f);
  free(tmp);
  return status;
}

/* Node fields of one geometry that the Jacobian differentiates (FD_FIELDS rows
 * of n): S, n, e_tau, c1, the membrane force at fixed node values of the
 * tension and its tau-derivative (sigma, sigma_tau), and div_s v at fixed node
 * values of v and of its tau-derivatives (v, vd). */
enum { FD_SPEED, FD_NR, FD_NZ, FD_TR, FD_TZ, FD_C1, FD_FR, FD_FZ, FD_DIV, FD_FIELDS };

static int node_record(const vf_velocity_workspace *ws, const vf_geometry *g, const double *sigma,
                       const double *sigma_tau, const double *v, const double *vd, double *rec) {
  const int n = ws->n;
  double *f = rec + (size_t)FD_FR * n; /* FD_FR and FD_FZ rows are adjacent: a 2n force */
  for (int i = 0; i < n; ++i) {
    const double s = g->speed[i], s2 = s * s, h = g->mean_curvature[i];
    rec[(size_t)FD_SPEED * n + i] = s;
    rec[(size_t)FD_NR * n + i] = g->normal_rho[i];
    rec[(size_t)FD_NZ * n + i] = g->normal_z[i];
    rec[(size_t)FD_TR * n + i] = g->rho_tau[i] / s;
    rec[(size_t)FD_TZ * n + i] = g->z_tau[i] / s;
    rec[(size_t)FD_C1 * n + i] = g->c1[i];
    /* f = f_kappa n + sigma_tau e_tau / S - sigma H n (as in vf_velocity_evaluate) */
    f[i] = ws->bending * g->bending_force[i] * g->normal_rho[i] +
           sigma_tau[i] * g->rho_tau[i] / s2 - sigma[i] * h * g->normal_rho[i];
    f[n + i] = ws->bending * g->bending_force[i] * g->normal_z[i] +
               sigma_tau[i] * g->z_tau[i] / s2 - sigma[i] * h * g->normal_z[i];
    rec[(size_t)FD_DIV * n + i] =
        (g->rho_tau[i] * vd[i] + g->z_tau[i] * vd[n + i]) / s2 + v[i] / g->rho[i];
  }
  return ws->pull_force != 0.0 ? add_pulling_force(ws, g, f) : VF_OK;
}

/* The length scale of the geometry's dependence on harmonic j: the fields are
 * nonlinear in |R_tau| (through 1/S, the normal and the gauge target ln S) and in
 * rho (through the azimuthal curvature n_rho / rho and v_rho / rho in div_s v).  A
 * harmonic moves R_tau by up to 2 pi j times its amplitude and rho_i by
 * 2 |sin(pi j tau_i)| times it, so the scale is the smaller of S_min / (2 pi j) and
 * min_i rho_i / (2 |sin(pi j tau_i)|).  The second bounds the rho harmonics; it is
 * used for the z harmonics too, where it only costs a smaller step (the rounding error
 * stays far below the truncation error, see below).  On a thin tube it is the smaller
 * by far, and a step from S alone leaves the Jacobian off by enough to move the zero of
 * a test function at a fold (docs/performance.md, the Stokes core). */
static double harmonic_scale(const vf_velocity_workspace *ws, int j, double smin) {
  const int n = ws->n;
  const int jj = j > 1 ? j : 1;
  double scale = smin / (2.0 * M_PI * jj);
  for (int i = 0; i < n; ++i) {
    const double s = fabs(ws->grid.ksin_table[(size_t)i * n + jj]) / jj; /* |sin(pi j tau_i)| */
    if (2.0 * s * scale > ws->geo.rho[i]) scale = ws->geo.rho[i] / (2.0 * s);
  }
  return scale;
}

/* The perturbed curve of column c at offset a (in units of the harmonic's amplitude):
 * a single harmonic moves the curve by 2 a sin(pi j tau) (rho) or 2 a cos(pi j tau)
 * (z; a for z_0), as in vf_shape_eval, whose symmetric series skips the even
 * harmonics: the perturbed curve is the base curve plus that, in O(n). */
static void perturbed_curve(const vf_velocity_workspace *ws, const vf_shape *shape, int zc, int j,
                            double a, const vf_shape_curve *base, vf_shape_curve *pert) {
  const int n = ws->n;
  const int in_series = !(shape->symmetric && j > 0 && j % 2 == 0);
  const double k = M_PI * j;
  a *= in_series ? (j == 0 ? 1.0 : 2.0) : 0.0;
  for (int m = 0; m < 3; ++m) {
    memcpy(pert->rho[m], base->rho[m], (size_t)n * sizeof(double));
    memcpy(pert->z[m], base->z[m], (size_t)n * sizeof(double));
  }
  for (int i = 0; i < n; ++i) {
    const size_t ij = (size_t)i * n + (size_t)j;
    const double cj = ws->grid.cos_table[ij];
    const double sj = j > 0 ? ws->grid.ksin_table[ij] / j : 0.0;
    if (zc) { /* z: cos, -k sin, -k^2 cos */
      pert->z[0][i] += a * cj;
      pert->z[1][i] -= a * k * sj;
      pert->z[2][i] -= a * k * k * cj;
    } else { /* rho: sin, k cos, -k^2 sin */
      pert->rho[0][i] += a * sj;
      pert->rho[1][i] += a * k * cj;
      pert->rho[2][i] -= a * k * k * sj;
    }
  }
}

/* Columns per block of geometric_derivatives: 4 perturbed curves each, whose mean
 * curvatures are differentiated together by matrix products (the memory traffic of
 * the n x n tables once per block instead of once per curve). */
#define GEO_BLOCK 8

/* Columns [c0, c1) of the geometric derivatives by fourth-order central
 * differences of the geometry, at steps 1e-3 of harmonic_scale, so that every field
 * changes by about 1e-3 of itself: the truncation error is then small, and the rounding
 * error is not felt (much smaller steps give the same Jacobian: docs/performance.md, the
 * Stokes core).
 * dgeo holds FD_FIELDS blocks of n x count. */
static int geometric_derivatives(const vf_velocity_workspace *ws, const vf_shape *shape, int count,
                                 const int *component, const int *harmonic, const double *sigma,
                                 const double *sigma_tau, const double *v, const double *vd, int c0,
                                 int c1, double *dgeo) {
  const int n = ws->n, Q = 4 * GEO_BLOCK;
  const vf_grid *grid = &ws->grid;
  double smin = INFINITY;
  for (int i = 0; i < n; ++i) smin = fmin(smin, ws->geo.speed[i]);
  vf_geometry g;
  int st = vf_geometry_alloc(&g, n);
  /* rec: the node fields of the 4 offsets; H and its derivatives for a block (n x Q) */
  double *rec =
      malloc((4 * (size_t)FD_FIELDS * n + 5 * (size_t)n * Q + 3 * (size_t)n) * sizeof *rec);
  double *Hm = rec ? rec + 4 * (size_t)FD_FIELDS * n : NULL, *Ac = Hm ? Hm + (size_t)n * Q : NULL;
  double *Ht = Ac ? Ac + (size_t)n * Q : NULL, *Hs = Ht ? Ht + (size_t)n * Q : NULL;
  double *Htt = Hs ? Hs + (size_t)n * Q : NULL, *col = Htt ? Htt + (size_t)n * Q : NULL;
  vf_shape_curve base, pert;
  memset(&base, 0, sizeof base);
  memset(&pert, 0, sizeof pert);
  if (!st) st = vf_shape_curve_alloc(&base, n);
  if (!st) st = vf_shape_curve_alloc(&pert, n);
  if (!st) st = rec ? vf_shape_eval(shape, grid->tau, n, 2, &base) : VF_ENOMEM;
  pert.max_order = 2;
  static const double off[4] = {1.0, -1.0, 2.0, -2.0}, wt[4] = {8.0, -8.0, -1.0, 1.0};
  for (int cb = c0; cb < c1 && !st; cb += GEO_BLOCK) {
    const int nb = c1 - cb < GEO_BLOCK ? c1 - cb : GEO_BLOCK, q = 4 * nb;
    /* the mean curvatures of the block's curves, one column each */
    for (int c = cb; c < cb + nb && !st; ++c) {
      const double h = 1e-3 * harmonic_scale(ws, harmonic[c], smin);
      for (int o = 0; o < 4 && !st; ++o) {
        perturbed_curve(ws, shape, component[c], harmonic[c], off[o] * h, &base, &pert);
        st = vf__geometry_pointwise(&pert, grid, &g);
        for (int i = 0; i < n; ++i) Hm[(size_t)i * Q + 4 * (c - cb) + o] = g.mean_curvature[i];
      }
    }
    if (st) break;
    /* their cosine coefficients and tau-derivatives (vf_grid_derivatives, q at once).  In
     * the symmetric subspace every curve is mirror-symmetric and H even about the equator:
     * its odd coefficients vanish, the sums run over the upper half of the nodes (the
     * mirror node's share doubled, the middle of an odd n once), and the derivatives are
     * taken there, H_tau and H_tau / sin(theta) odd below, H_tau,tau even. */
    const int fold = shape->symmetric, rows = fold ? (n + 1) / 2 : n;
    if (fold)
      for (int i = 0; i < rows; ++i)
        if (n - 1 - i != i)
          for (int c = 0; c < q; ++c) Hm[(size_t)i * Q + c] *= 2.0;
    cblas_dgemm(CblasRowMajor, CblasTrans, CblasNoTrans, n, q, rows, 2.0 / n, grid->cos_table, n,
                Hm, Q, 0.0, Ac, Q);
    for (int k = 0; k < q; ++k) Ac[k] *= 0.5;
    if (fold)
      for (int k = 1; k < n; k += 2)
        for (int c = 0; c < q; ++c) Ac[(size_t)k * Q + c] = 0.0;
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, rows, q, n, -M_PI, grid->ksin_table, n,
                Ac, Q, 0.0, Ht, Q);
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, rows, q, n, -M_PI, grid->ku_table, n, Ac,
                Q, 0.0, Hs, Q);
    for (int k = 0; k < n; ++k)
      for (int c = 0; c < q; ++c) Ac[(size_t)k * Q + c] *= (double)k * k;
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, rows, q, n, -M_PI * M_PI,
                grid->cos_table, n, Ac, Q, 0.0, Htt, Q);
    for (int i = rows; i < n; ++i)
      for (int c = 0; c < q; ++c) {
        const size_t lo = (size_t)i * Q + c, up = (size_t)(n - 1 - i) * Q + c;
        Ht[lo] = -Ht[up];
        Hs[lo] = -Hs[up];
        Htt[lo] = Htt[up];
      }
    /* each curve's geometry finished, its node fields, and the difference quotients */
    for (int c = cb; c < cb + nb && !st; ++c) {
      const double h = 1e-3 * harmonic_scale(ws, harmonic[c], smin);
      for (int o = 0; o < 4 && !st; ++o) {
        const int qc = 4 * (c - cb) + o;
        perturbed_curve(ws, shape, component[c], harmonic[c], off[o] * h, &base, &pert);
        st = vf__geometry_pointwise(&pert, grid, &g);
        if (st) break;
        for (int i = 0; i < n; ++i) {
          col[i] = Ht[(size_t)i * Q + qc];
          col[n + i] = Htt[(size_t)i * Q + qc];
          col[2 * n + i] = Hs[(size_t)i * Q + qc];
        }
        vf__geometry_finish(&pert, grid, col, col + n, col + 2 * n, &g);
        st = node_record(ws, &g, sigma, sigma_tau, v, vd, rec + (size_t)o * FD_FIELDS * n);
      }
      for (int f = 0; f < FD_FIELDS && !st; ++f)
        for (int i = 0; i < n; ++i) {
          double d = 0.0;
          for (int o = 0; o < 4; ++o) d += wt[o] * rec[((size_t)o * FD_FIELDS + f) * n + i];
          dgeo[((size_t)f * n + i) * count + c] = d / (12.0 * h);
        }
    }
  }
  vf_geometry_free(&g);
  vf_shape_curve_free(&base);
  vf_shape_curve_free(&pert);
  free(rec);
  return st;
}

/* The Jacobian's work: its arrays in one block (and the gauge part's in a second),
 * n x C or 2n x C with the columns last. */
typedef struct jac_work {
  int n, K, ms, C;
  size_t n2, w; /* 2n; N + 1, the row length of Dr and Dz */
  double *work; /* the block */
  double *ftot; /* 2n: total force of the base state */
  double *vv;   /* 2n: its velocity */
  double *vd;   /* 2n: the velocity's tau-derivatives */
  double *sgt;  /* n: sigma_tau */
  double *qg;   /* n: the gauge's target before centring */
  double *Dr;   /* 2n x (N + 1): the single layer's shape derivative, rho harmonics */
  double *Dz;   /* 2n x (N + 1): and z harmonics */
  double *dgeo; /* FD_FIELDS n x C: geometric derivatives */
  double *Q0;   /* 2n x C: the force's tangent at fixed sigma */
  double *W;    /* 2n x C: the velocity's tangent at fixed sigma */
  double *dV;   /* 2n x C: the velocity's tangent */
  double *DR;   /* 2n x C: the tangent of dR/dt */
  double *tmp2; /* 2n x C scratch */
  double *DIV;  /* n x C: the divergence's tangent at fixed v */
  double *R;    /* n x C: the tension's right-hand side, then the tangent of v_n */
  double *GT;   /* n x C: the tangent of the gauge integrand */
  double *UG;   /* n x C: the tangent of u */
  double *dS;   /* K x C: the tension's tangent */
  double *Proj; /* C x 2n: the projection on the coefficients */
  double *GTg;  /* gauge part: 2 n x C + 3 n, or NULL */
  double qmean; /* the gauge's target: its mean */
} jac_work;

static int jac_columns_valid(const vf_shape *shape, int count, const int *component,
                             const int *harmonic) {
  const int N = shape->n_harmonics;
  for (int c = 0; c < count; ++c)
    if ((component[c] != 0 && component[c] != 1) || harmonic[c] > N ||
        harmonic[c] < (component[c] ? 0 : 1) || (shape->symmetric && harmonic[c] % 2 == 0))
      return 0;
  return 1;
}

static int jac_work_alloc(const vf_velocity_workspace *ws, const vf_shape *shape, int count,
                          int gauge_part, jac_work *jw) {
  memset(jw, 0, sizeof *jw);
  const int n = ws->n, C = count;
  jw->n = n;
  jw->C = C;
  jw->K = tension_columns(ws, shape, &jw->ms);
  const int K = jw->K;
  const size_t n2 = 2 * (size_t)n, w = (size_t)shape->n_harmonics + 1;
  jw->n2 = n2;
  jw->w = w;
  const size_t need = 3 * n2 + 2 * (size_t)n + 2 * n2 * w + (size_t)FD_FIELDS * n * C + 5 * n2 * C +
                      4 * (size_t)n * C + (size_t)K * C + (size_t)C * n2;
  double *work = malloc(need * sizeof *work);
  if (!work) return VF_ENOMEM;
  jw->work = work;
  jw->ftot = work;
  jw->vv = jw->ftot + n2;
  jw->vd = jw->vv + n2;
  jw->sgt = jw->vd + n2;
  jw->qg = jw->sgt + n;
  jw->Dr = jw->qg + n;
  jw->Dz = jw->Dr + n2 * w;
  jw->dgeo = jw->Dz + n2 * w;
  jw->Q0 = jw->dgeo + (size_t)FD_FIELDS * n * C;
  jw->W = jw->Q0 + n2 * C;
  jw->dV = jw->W + n2 * C;
  jw->DR = jw->dV + n2 * C;
  jw->tmp2 = jw->DR + n2 * C;
  jw->DIV = jw->tmp2 + n2 * C;
  jw->R = jw->DIV + (size_t)n * C;
  jw->GT = jw->R + (size_t)n * C;
  jw->UG = jw->GT + (size_t)n * C;
  jw->dS = jw->UG + (size_t)n * C;
  jw->Proj = jw->dS + (size_t)K * C;
  if (gauge_part) {
    jw->GTg = malloc((2 * (size_t)n * C + 3 * (size_t)n) * sizeof *jw->GTg);
    if (!jw->GTg) {
      free(work);
      return VF_ENOMEM;
    }
  }
  return VF_OK;
}

/* base state: total force, velocity and its tau-derivatives, sigma_tau */
static void jac_base_state(const vf_velocity_workspace *ws, const vf_velocity_result *res,
                           const eval_scratch *sc, const jac_work *jw) {
  const int n = jw->n, K = jw->K, ms = jw->ms;
  const size_t n2 = jw->n2;
  const vf_grid *grid = &ws->grid;
  double *ftot = jw->ftot, *vv = jw->vv, *vd = jw->vd, *sgt = jw->sgt;
  memcpy(ftot, sc->fk, n2 * sizeof *ftot);
  cblas_dgemv(CblasRowMajor, CblasNoTrans, (int)n2, K, 1.0, sc->Fs, K, sc->sig, 1, 1.0, ftot, 1);
  memcpy(vv, res->v_rho, (size_t)n * sizeof *vv);
  memcpy(vv + n, res->v_z, (size_t)n * sizeof *vv);
  cblas_dgemv(CblasRowMajor, CblasNoTrans, n, n, 1.0, ws->d_odd, n, vv, 1, 0.0, vd, 1);
  cblas_dgemv(CblasRowMajor, CblasNoTrans, n, n, 1.0, ws->d_even, n, vv + n, 1, 0.0, vd + n, 1);
  for (int i = 0; i < n; ++i) {
    double s = 0.0;
    for (int k = 0; k < K; ++k) s -= M_PI * sc->sig[k] * grid->ksin_table[(size_t)i * n + ms * k];
    sgt[i] = s;
  }
}

#define DG(f, i, c) dgeo[((size_t)(f)*n + (i)) * C + (c)]

/* The velocity's tangent dV: W = dv_ext + dSL[f] (positions), Q0 = df (fixed sigma) +
 * f dS/S (arc-length weight), their velocity, and the tension's response dS through
 * the factor of sc->Gm from the evaluation. */
static int jac_velocity(vf_velocity_workspace *ws, double rate, const int *component,
                        const int *harmonic, const eval_scratch *sc, const jac_work *jw) {
  const int n = jw->n, K = jw->K, C = jw->C;
  const size_t n2 = jw->n2, w = jw->w;
  const vf_geometry *g = &ws->geo;
  const vf_grid *grid = &ws->grid;
  const double *Dr = jw->Dr, *Dz = jw->Dz, *dgeo = jw->dgeo, *ftot = jw->ftot;
  double *W = jw->W, *Q0 = jw->Q0, *DIV = jw->DIV, *R = jw->R, *tmp2 = jw->tmp2, *dV = jw->dV;
  for (int c = 0; c < C; ++c) {
    const int j = harmonic[c], zc = component[c];
    const double *D = zc ? Dz : Dr;
    for (int i = 0; i < n; ++i) {
      const double bas =
          zc ? (j ? 2.0 * grid->cos_table[(size_t)i * n + j] : 1.0)
             : 2.0 * grid->ksin_table[(size_t)i * n + j] / j; /* d rho or d z at node i */
      const double rs = DG(FD_SPEED, i, c) / g->speed[i];
      W[(size_t)i * C + c] = D[(size_t)i * w + j] + (zc ? 0.0 : -0.5 * rate * bas);
      W[((size_t)n + i) * C + c] = D[((size_t)n + i) * w + j] + (zc ? rate * bas : 0.0);
      Q0[(size_t)i * C + c] = DG(FD_FR, i, c) + ftot[i] * rs;
      Q0[((size_t)n + i) * C + c] = DG(FD_FZ, i, c) + ftot[n + i] * rs;
      DIV[(size_t)i * C + c] = DG(FD_DIV, i, c);
    }
  }
  single_layer_apply(ws, Q0, C, 1.0, W, tmp2); /* tmp2 is free until the divergence */
  /* the tension's response: Gm dsigma = -(d div|_sigma) */
  surface_div(ws, W, C, tmp2, tmp2 + (size_t)n * C, R);
  for (size_t k = 0; k < (size_t)n * C; ++k) R[k] = -(R[k] + DIV[k]);
  int st = vf_tension_factor_solve(&ws->tension, R, C, jw->dS);
  if (st) return st;
  memcpy(dV, W, n2 * C * sizeof *dV);
  vf__gemm_columns((int)n2, C, K, 1.0, sc->Vs, K, jw->dS, C, 1.0, dV, C);
  return VF_OK;
}

/* The tangent DR of dR/dt = v_n n + u e_tau (vf_velocity_evaluate): the tangent of
 * v_n (in R), of the gauge's integrand (GT, and its part proportional to gamma in
 * GTg) and of u = U GT. */
static void jac_rates(jac_work *jw, const vf_velocity_workspace *ws,
                      const vf_velocity_result *res) {
  const int n = jw->n, C = jw->C;
  const vf_geometry *g = &ws->geo;
  const double *dgeo = jw->dgeo, *dV = jw->dV, *vv = jw->vv, *qg = jw->qg;
  double *R = jw->R, *GT = jw->GT, *GTg = jw->GTg, *UG = jw->UG, *DR = jw->DR;
  const int gauge_part = GTg != NULL;
  double L, qmean, num = 0.0, den = 0.0;
  gauge_target(ws, g, jw->qg, &qmean, &L);
  jw->qmean = qmean;
  for (int i = 0; i < n; ++i) {
    num += g->speed[i] * g->c1[i] * res->v_n[i];
    den += g->speed[i];
  }
  const double lam = num / den, gamma = ws->gauge_rate;
  for (int c = 0; c < C; ++c) {
    double dnum = 0.0, dden = 0.0, dq = 0.0;
    for (int i = 0; i < n; ++i) {
      const double dvn = dV[(size_t)i * C + c] * g->normal_rho[i] +
                         dV[((size_t)n + i) * C + c] * g->normal_z[i] + vv[i] * DG(FD_NR, i, c) +
                         vv[n + i] * DG(FD_NZ, i, c);
      R[(size_t)i * C + c] = dvn; /* R is free now */
      const double s = g->speed[i], ds = DG(FD_SPEED, i, c);
      dnum += ds * g->c1[i] * res->v_n[i] + s * DG(FD_C1, i, c) * res->v_n[i] + s * g->c1[i] * dvn;
      dden += ds;
    }
    const double dlam = (dnum - lam * dden) / den, dL = dden / n;
    for (int i = 0; i < n; ++i) {
      const double dqi = dL / L - DG(FD_SPEED, i, c) / g->speed[i];
      dq += dqi * g->speed[i] + qg[i] * DG(FD_SPEED, i, c);
    }
    const double dqmean = dq / n / L - qmean * dL / L;
    for (int i = 0; i < n; ++i) {
      const double s = g->speed[i], ds = DG(FD_SPEED, i, c), vn = res->v_n[i];
      const double dvn = R[(size_t)i * C + c];
      const double gti = s * (lam - g->c1[i] * vn + (gamma > 0.0 ? gamma * (qg[i] - qmean) : 0.0));
      const double dqi = dL / L - ds / s;
      GT[(size_t)i * C + c] = ds * gti / s + s * (dlam - DG(FD_C1, i, c) * vn - g->c1[i] * dvn +
                                                  (gamma > 0.0 ? gamma * (dqi - dqmean) : 0.0));
      /* the part proportional to gamma: the evaluation is affine in the gauge rate */
      if (gauge_part) GTg[(size_t)i * C + c] = ds * (qg[i] - qmean) + s * (dqi - dqmean);
    }
  }
  vf__gemm_columns(n, C, n, 1.0, ws->gauge_integral, n, GT, C, 0.0, UG, C);
  for (int i = 0; i < n; ++i) {
    const double s = g->speed[i], tr = g->rho_tau[i] / s, tz = g->z_tau[i] / s;
    const double vn = res->v_n[i], u = res->u_t[i];
    for (int c = 0; c < C; ++c) {
      const double dvn = R[(size_t)i * C + c], du = UG[(size_t)i * C + c];
      DR[(size_t)i * C + c] =
          dvn * g->normal_rho[i] + vn * DG(FD_NR, i, c) + du * tr + u * DG(FD_TR, i, c);
      DR[((size_t)n + i) * C + c] =
          dvn * g->normal_z[i] + vn * DG(FD_NZ, i, c) + du * tz + u * DG(FD_TZ, i, c);
    }
  }
}
#undef DG

/* rows: the discrete projection of vf_velocity_evaluate for each coefficient, and the
 * Jacobian jac = Proj DR */
static int jac_project(const vf_velocity_workspace *ws, const int *component, const int *harmonic,
                       const jac_work *jw, double *jac) {
  const int n = jw->n, C = jw->C;
  const size_t n2 = jw->n2;
  const vf_grid *grid = &ws->grid;
  double *Proj = jw->Proj;
  memset(Proj, 0, (size_t)C * n2 * sizeof *Proj);
  for (int r = 0; r < C; ++r) {
    const int j = harmonic[r];
    for (int i = 0; i < n; ++i) {
      if (component[r])
        Proj[(size_t)r * n2 + n + i] = grid->cos_table[(size_t)i * n + j] / n;
      else
        Proj[(size_t)r * n2 + i] = grid->ksin_table[(size_t)i * n + j] / j / n;
    }
  }
  vf__gemm_columns(C, C, (int)n2, 1.0, Proj, (int)n2, jw->DR, C, 0.0, jac, C);
  int st = VF_OK;
  for (size_t k = 0; k < (size_t)C * C; ++k)
    if (!isfinite(jac[k])) st = VF_ENONFINITE;
  return st;
}

/* d/dgamma of the rates and of the Jacobian: u_g = U [S (q - <q>)], its tangent
 * U GTg, through dR/dt = ... + u e_tau and the projection */
static void jac_gauge_rate(const vf_velocity_workspace *ws, const jac_work *jw, double *jac_gauge,
                           double *rate_gauge) {
  const int n = jw->n, C = jw->C;
  const size_t n2 = jw->n2;
  const vf_geometry *g = &ws->geo;
  const double *qg = jw->qg, *dgeo = jw->dgeo, *Proj = jw->Proj, qmean = jw->qmean;
  double *GTg = jw->GTg, *DR = jw->DR;
  double *UGg = GTg + (size_t)n * C, *gq = UGg + (size_t)n * C, *ug = gq + n, *rg = ug + n;
  for (int i = 0; i < n; ++i) gq[i] = g->speed[i] * (qg[i] - qmean);
  cblas_dgemv(CblasRowMajor, CblasNoTrans, n, n, 1.0, ws->gauge_integral, n, gq, 1, 0.0, ug, 1);
  vf__gemm_columns(n, C, n, 1.0, ws->gauge_integral, n, GTg, C, 0.0, UGg, C);
  for (int i = 0; i < n; ++i) {
    const double s = g->speed[i], tr = g->rho_tau[i] / s, tz = g->z_tau[i] / s;
    for (int c = 0; c < C; ++c) {
      const double du = UGg[(size_t)i * C + c];
      DR[(size_t)i * C + c] = du * tr + ug[i] * dgeo[((size_t)FD_TR * n + i) * C + c];
      DR[((size_t)n + i) * C + c] = du * tz + ug[i] * dgeo[((size_t)FD_TZ * n + i) * C + c];
    }
    rg[i] = ug[i] * tr;
    gq[i] = ug[i] * tz; /* gq is free now: the z part of u_g e_tau */
  }
  if (jac_gauge) vf__gemm_columns(C, C, (int)n2, 1.0, Proj, (int)n2, DR, C, 0.0, jac_gauge, C);
  if (rate_gauge)
    for (int r = 0; r < C; ++r) {
      double a = 0.0;
      for (int i = 0; i < n; ++i)
        a += Proj[(size_t)r * n2 + i] * rg[i] + Proj[(size_t)r * n2 + n + i] * gq[i];
      rate_gauge[r] = a;
    }
}

int vf_velocity_jacobian(vf_velocity_workspace *ws, const vf_shape *shape, double rate, int count,
                         const int *component, const int *harmonic, vf_velocity_result *res,
                         double *jac, double *jac_gauge, double *rate_gauge) {
  if (!ws || !shape || !res || !jac || !component || !harmonic || count < 1) return VF_EINVAL;
  if (!jac_columns_valid(shape, count, component, harmonic)) return VF_EINVAL;
  int st = vf_velocity_evaluate(ws, shape, rate, res);
  if (st) return st;
  const int C = count;
  const vf_geometry *g = &ws->geo;
  const vf_grid *grid = &ws->grid;
  eval_scratch sc;
  scratch_layout(ws, &sc);
  const int gauge_part = jac_gauge || rate_gauge;
  jac_work jw;
  st = jac_work_alloc(ws, shape, count, gauge_part, &jw);
  if (st) return st;
  jac_base_state(ws, res, &sc, &jw);
  /* the single layer's own shape derivative at the fixed density */
  st = shape->symmetric
           ? vf_quadrature_shape_derivative_symmetric(&ws->quad, grid, shape, g, jw.ftot, jw.Dr,
                                                      jw.Dz)
           : vf_quadrature_shape_derivative(&ws->quad, grid, shape, g, jw.ftot, jw.Dr, jw.Dz);
  /* geometric derivatives, columns over threads */
  double *const sgt = jw.sgt, *const vv = jw.vv, *const vd = jw.vd, *const dgeo = jw.dgeo;
#ifdef _OPENMP
#pragma omp parallel if (C > 8)
#endif
  {
    int t = 0, nt = 1;
#ifdef _OPENMP
    t = omp_get_thread_num();
    nt = omp_get_num_threads();
#endif
    const int c0 = (int)((long)C * t / nt), c1 = (int)((long)C * (t + 1) / nt);
    int stt = st ? st
                 : geometric_derivatives(ws, shape, C, component, harmonic, res->sigma, sgt, vv, vd,
                                         c0, c1, dgeo);
    if (stt) {
#ifdef _OPENMP
#pragma omp critical(vf_velocity_jacobian_status)
#endif
      if (!st) st = stt;
    }
  }
  if (!st) st = jac_velocity(ws, rate, component, harmonic, &sc, &jw);
  if (!st) {
    jac_rates(&jw, ws, res);
    st = jac_project(ws, component, harmonic, &jw, jac);
  }
  if (gauge_part && !st) jac_gauge_rate(ws, &jw, jac_gauge, rate_gauge);
  free(jw.work);
  free(jw.GTg);
  return st;
}
