/* vesiflow: equilibrium shapes by Newton's method on the KKT system.
 *
 * Unknowns x: the Fourier coefficients (P_j, Z_j) of the active harmonics (odd j for the
 * up-down symmetric branches, j = 1..N otherwise; Z_0 is left out because E, A and V do
 * not depend on it, and the shape is centred afterwards).  Constraints c(x) = 0:
 *   c_A = A(x) - A0,  c_V = V(x) - V0,
 *   c_k = k-th cosine coefficient of the node-density function G(tau), k in the gauge set,
 * with G = S^2 / psi(tau)^2, S = |R_tau| and psi = 1 - gamma cos^2(pi tau) a prescribed
 * relative speed.  G = const is the reparametrisation with arc length per unit tau
 * proportional to psi: gamma = 0 is constant speed, gamma > 0 crowds the nodes towards the
 * poles (the bulbous ends of long prolates).  For stomatocytes (general space) G is also
 * divided by P^2 + eps^2, eps = 0.08 a: the speed is proportional to sqrt(P^2 + eps^2), so
 * nodes crowd into the neck (and the poles).  G is even in tau, so its cosine coefficients
 * from the nodes (DCT-II) are the natural constraints; the gauge set is k = 1..N (general)
 * or k = 2, 4, .., N+1 (symmetric: G is then even about tau = 1/2), one constraint per
 * harmonic, which at the sphere is triangular and of full rank in the tangential
 * combinations of (P_j, Z_j).
 *
 * The discrete energy, area and volume are node sums of local densities of
 * u = (P, P_tau, Z_tau, P_tautau, Z_tautau), which are linear in x (u = B x):
 *   E = sum_i w_i (1/2) H^2 2 pi P S,  A = sum_i w_i 2 pi P S,  V = -sum_i w_i pi P^2 Z_tau,
 * with H = c1 + c2 (geometry.h) and w_i the grid weights.  The Lagrangian
 *   L = E + sigma (A - A0) - p (V - V0) + sum_k mu_k c_k = sum_i l_i(u_i) + const
 * therefore has the exact gradient B^T dl/du and Hessian B^T (d2l/du2) B, with d2l/du2
 * block diagonal (5 x 5 per node).  The local gradient is taken by the complex step
 * (exact to round-off), its Hessian by central differences of that gradient (relative error
 * ~1e-10, so Newton converges quadratically down to that level).  The bending force of
 * geometry.c is not used in the solve; it gives the independent check of the returned
 * shape: the residual of the shape equation f_n - sigma H + p = 0 at the nodes.
 * Newton's method on (x, sigma, p, mu) with a backtracking line search on the KKT residual
 * and a Levenberg-Marquardt shift of the Hessian when the line search fails.
 *
 * Resolution: after a solve at N the geometric decay rate of the coefficient envelope
 * predicts the N at which the tail falls below the target; the shape is resampled and
 * re-solved until the tail criterion holds at the current N (tail < min(1e-3 tol, 1e-13));
 * if the nodal residual still misses its limit, N is raised by a fifth up to three times.
 * Continuation in v from the
 * sphere (or from the caller's start) uses a secant predictor and an adaptive step. */
#include "vesiflow/equilibrium.h"
#include "gsl_guard_impl.h"
#include "vesiflow/geometry.h"
#include "vesiflow/grid.h"
#include "vesiflow/status.h"

#include <complex.h>
#include <float.h>
#include <gsl/gsl_cblas.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_permutation.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char *const branch_names[] = {"prolate", "oblate", "stomatocyte"};

const char *vf_equilibrium_branch_name(int branch) {
  if (branch < 0 || branch > 2) return NULL;
  return branch_names[branch];
}

int vf_equilibrium_branch_parse(const char *name, int *branch) {
  if (!name || !branch) return VF_EINVAL;
  for (int b = 0; b < 3; ++b)
    if (strcmp(name, branch_names[b]) == 0) {
      *branch = b;
      return VF_OK;
    }
  return VF_EINVAL;
}

int vf_equilibrium_options_default(vf_equilibrium_options *o) {
  if (!o) return VF_EINVAL;
  o->tolerance = 1e-10;
  o->max_harmonics = 340;
  o->max_iterations = 40;
  o->residual_limit = 0.0; /* automatic: 100 tolerance */
  return VF_OK;
}

/* ---------------------------------------------------------------------------------------- */
/* The discrete problem at one resolution.                                                  */

#define LOCAL 5 /* u = (P, P_tau, Z_tau, P_tautau, Z_tautau) */

typedef struct problem {
  int symmetric;
  int n_harmonics;
  int modes;      /* active harmonics */
  int *js;        /* their j */
  int m;          /* unknowns = 2 modes: x[2q] = P_j, x[2q+1] = Z_j */
  int ng;         /* gauge constraints */
  int *gk;        /* their cosine mode k */
  int nc;         /* constraints = 2 + ng */
  double stretch; /* gamma in psi = 1 - gamma cos^2(pi tau) */
  double neck;    /* > 0: speed also proportional to sqrt(P^2 + neck^2) */
  double area0, volume0;
  int n; /* nodes */
  vf_grid grid;
  double *basis;   /* (LOCAL n) x m: u = basis x */
  double *gcos;    /* ng x n: (2/n) cos(k theta_i), maps node values of G to c_k */
  double *gweight; /* n: 1/psi(tau_i)^2 */
  double *omega;   /* n: sum_k mu_k (2/n) cos(k theta_i) */
  double *u;       /* LOCAL n */
  double *grad;    /* LOCAL n: dl_i/du */
  double *hess;    /* LOCAL^2 n: d2 l_i/du2 */
  double *work;    /* (LOCAL n) x m */
  double *gnode;   /* n: G_i */
} problem;

static void problem_free(problem *pb) {
  vf_grid_free(&pb->grid);
  free(pb->js);
  free(pb->basis);
  memset(pb, 0, sizeof *pb);
}

static int nodes_for(int n_harmonics) {
  int n = 3 * n_harmonics + 24;
  if (n < 64) n = 64;
  if (n > VF_MAX_NODES) n = VF_MAX_NODES;
  return n;
}

static int problem_init(problem *pb, int n_harmonics, int symmetric, double stretch, double area0,
                        double volume0) {
  memset(pb, 0, sizeof *pb);
  if (!(stretch >= 0.0 && stretch < 1.0)) return VF_EINVAL;
  pb->n = nodes_for(n_harmonics);
  if (n_harmonics >= pb->n || n_harmonics > VF_MAX_HARMONICS) return VF_ERANGE;
  pb->symmetric = symmetric;
  pb->n_harmonics = n_harmonics;
  pb->stretch = stretch;
  /* Stomatocytes: nodes crowd into the neck (and, less usefully, the poles), which
   * resolves the neck at a fraction of the N that constant speed needs for the same tail
   * (docs/performance.md, accurate by default). */
  pb->neck = symmetric ? 0.0 : 0.08;
  pb->area0 = area0;
  pb->volume0 = volume0;
  pb->modes = symmetric ? (n_harmonics + 1) / 2 : n_harmonics;
  pb->m = 2 * pb->modes;
  pb->ng = pb->modes;
  pb->nc = 2 + pb->ng;
  const int n = pb->n, md = pb->modes, m = pb->m;
  const size_t rows = (size_t)LOCAL * n;
  int st = vf_grid_alloc(&pb->grid, n);
  if (st) goto fail;
  pb->js = malloc(2 * (size_t)md * sizeof *pb->js);
  const size_t doubles =
      2 * rows * m + (size_t)pb->ng * n + 3 * (size_t)n + 2 * rows + (size_t)LOCAL * rows;
  pb->basis = calloc(doubles, sizeof(double));
  if (!pb->js || !pb->basis) {
    st = VF_ENOMEM;
    goto fail;
  }
  pb->gk = pb->js + md;
  pb->work = pb->basis + rows * m;
  pb->gcos = pb->work + rows * m;
  pb->gweight = pb->gcos + (size_t)pb->ng * n;
  pb->omega = pb->gweight + n;
  pb->gnode = pb->omega + n;
  pb->u = pb->gnode + n;
  pb->grad = pb->u + rows;
  pb->hess = pb->grad + rows;
  for (int q = 0; q < md; ++q) {
    pb->js[q] = symmetric ? 2 * q + 1 : q + 1;
    pb->gk[q] = symmetric ? 2 * q + 2 : q + 1;
  }
  for (int i = 0; i < n; ++i) {
    const double c = cos(pb->grid.theta[i]), psi = 1.0 - stretch * c * c;
    pb->gweight[i] = 1.0 / (psi * psi);
    double *row = pb->basis + (size_t)LOCAL * i * m;
    for (int q = 0; q < md; ++q) {
      const int j = pb->js[q];
      const double k = M_PI * j;
      const double sn = 2.0 * pb->grid.ksin_table[(size_t)i * n + j] / j;
      const double cs = 2.0 * pb->grid.cos_table[(size_t)i * n + j];
      /* P_j: 2 sin(pi j tau) and its derivatives; Z_j: 2 cos(pi j tau). */
      row[0 * m + 2 * q] = sn;
      row[1 * m + 2 * q] = k * cs;
      row[3 * m + 2 * q] = -k * k * sn;
      row[2 * m + 2 * q + 1] = -k * sn;
      row[4 * m + 2 * q + 1] = -k * k * cs;
    }
  }
  for (int g = 0; g < pb->ng; ++g) {
    const int k = pb->gk[g];
    if (k >= n) {
      st = VF_ERANGE;
      goto fail;
    }
    for (int i = 0; i < n; ++i)
      pb->gcos[(size_t)g * n + i] = 2.0 / n * pb->grid.cos_table[(size_t)i * n + k];
  }
  return VF_OK;
fail:
  problem_free(pb);
  return st;
}

static void problem_shape(const problem *pb, const double *x, vf_shape *s) {
  vf_shape_init(s, pb->n_harmonics, pb->symmetric);
  for (int q = 0; q < pb->modes; ++q) {
    s->rho[pb->js[q]] = x[2 * q];
    s->z[pb->js[q]] = x[2 * q + 1];
  }
}

static void problem_unknowns(const problem *pb, const vf_shape *s, double *x) {
  for (int q = 0; q < pb->modes; ++q) {
    const int j = pb->js[q];
    x[2 * q] = j <= s->n_harmonics ? s->rho[j] : 0.0;
    x[2 * q + 1] = j <= s->n_harmonics ? s->z[j] : 0.0;
  }
}

/* Multipliers and weights of one node's Lagrangian density. */
typedef struct local_weights {
  double w;     /* grid weight */
  double sigma; /* tension */
  double p;     /* pressure difference */
  double omega; /* gauge weight sum_k mu_k dc_k/dG_i */
  double gw;    /* 1/psi^2 */
  double eps2;  /* > 0: G also divided by P^2 + eps2 (nodes crowd where the radius is small) */
} local_weights;

/* l = w [(H^2/2 + sigma) 2 pi P S + p pi P^2 Z_tau] + omega G,  G = gw S^2, in complex
 * arithmetic for the complex-step derivative. */
static double complex local_density(const double complex *u, const local_weights *lw) {
  const double complex p0 = u[0], p1 = u[1], z1 = u[2], p2 = u[3], z2 = u[4];
  const double complex s2 = p1 * p1 + z1 * z1, s = csqrt(s2);
  const double complex c1 = (z1 * p2 - p1 * z2) / (s2 * s), c2 = -z1 / (p0 * s);
  const double complex h = c1 + c2;
  const double complex gdiv = lw->eps2 > 0.0 ? p0 * p0 + lw->eps2 : 1.0;
  return lw->w * ((0.5 * h * h + lw->sigma) * 2.0 * M_PI * p0 * s + lw->p * M_PI * p0 * p0 * z1) +
         lw->omega * lw->gw * s2 / gdiv;
}

/* Exact gradient of the local density by the complex step (no subtractive cancellation). */
static void local_gradient(const double *u, const double *step, const local_weights *lw,
                           double *g) {
  double complex uc[LOCAL];
  for (int a = 0; a < LOCAL; ++a) uc[a] = u[a];
  for (int a = 0; a < LOCAL; ++a) {
    const double h = 1e-30 * step[a];
    uc[a] = u[a] + I * h;
    g[a] = cimag(local_density(uc, lw)) / h;
    uc[a] = u[a];
  }
}

/* Local steps: P by its own size (the density is singular at P = 0), P_tau and Z_tau by
 * S, second derivatives by S^2 (the density is a quadratic polynomial in them). */
static void local_steps(const double *u, double *step) {
  const double s = hypot(u[1], u[2]);
  step[0] = fabs(u[0]);
  step[1] = step[2] = s;
  step[3] = step[4] = s * s;
}

/* u = B x, the node quantities, with the validity check of the meridian. */
static int problem_nodes(problem *pb, const double *x) {
  const int n = pb->n, m = pb->m;
  cblas_dgemv(CblasRowMajor, CblasNoTrans, LOCAL * n, m, 1.0, pb->basis, m, x, 1, 0.0, pb->u, 1);
  for (int i = 0; i < n; ++i) {
    const double *u = pb->u + (size_t)LOCAL * i;
    if (!(u[0] > 0.0) || !(hypot(u[1], u[2]) > 0.0)) return VF_EBADSHAPE;
    for (int a = 0; a < LOCAL; ++a)
      if (!isfinite(u[a])) return VF_ENONFINITE;
  }
  return VF_OK;
}

static void gauge_weights(problem *pb, const double *lambda) {
  const int n = pb->n;
  for (int i = 0; i < n; ++i) pb->omega[i] = 0.0;
  for (int k = 0; k < pb->ng; ++k) {
    const double mu = lambda[2 + k];
    if (mu == 0.0) continue;
    const double *row = pb->gcos + (size_t)k * n;
    for (int i = 0; i < n; ++i) pb->omega[i] += mu * row[i];
  }
}

/* F = [grad L (m); c (nc)] at x with multipliers lambda = (sigma, -p, mu_1..mu_ng).
 * With jac != NULL also the constraint Jacobian (nc x m, row-major), and with hess != NULL
 * the Hessian of L (m x m, row-major). */
static int problem_eval(problem *pb, const double *x, const double *lambda, double *F, double *jac,
                        double *hess) {
  int st = problem_nodes(pb, x);
  if (st) return st;
  const int n = pb->n, m = pb->m;
  gauge_weights(pb, lambda);
  const double sigma = lambda[0], pressure = -lambda[1];
  double area = 0.0, volume = 0.0;
  for (int i = 0; i < n; ++i) {
    const double *u = pb->u + (size_t)LOCAL * i;
    const double w = pb->grid.weight[i], s2 = u[1] * u[1] + u[2] * u[2], s = sqrt(s2);
    area += w * 2.0 * M_PI * u[0] * s;
    volume -= w * M_PI * u[0] * u[0] * u[2];
    const double gdiv = pb->neck > 0.0 ? u[0] * u[0] + pb->neck * pb->neck : 1.0;
    pb->gnode[i] = pb->gweight[i] * s2 / gdiv;
    const local_weights lw = {
        w, sigma, pressure, pb->omega[i], pb->gweight[i], pb->neck * pb->neck};
    double step[LOCAL];
    local_steps(u, step);
    local_gradient(u, step, &lw, pb->grad + (size_t)LOCAL * i);
    if (hess) {
      double up[LOCAL], gp[LOCAL], gm[LOCAL];
      double *hb = pb->hess + (size_t)LOCAL * LOCAL * i;
      for (int b = 0; b < LOCAL; ++b) {
        const double d = 1e-5 * step[b];
        memcpy(up, u, sizeof up);
        up[b] = u[b] + d;
        local_gradient(up, step, &lw, gp);
        up[b] = u[b] - d;
        local_gradient(up, step, &lw, gm);
        for (int a = 0; a < LOCAL; ++a) hb[a * LOCAL + b] = (gp[a] - gm[a]) / (2.0 * d);
      }
      for (int a = 0; a < LOCAL; ++a)
        for (int b = a + 1; b < LOCAL; ++b) {
          const double sym = 0.5 * (hb[a * LOCAL + b] + hb[b * LOCAL + a]);
          hb[a * LOCAL + b] = hb[b * LOCAL + a] = sym;
        }
    }
  }
  /* grad L = B^T dl/du */
  cblas_dgemv(CblasRowMajor, CblasTrans, LOCAL * n, m, 1.0, pb->basis, m, pb->grad, 1, 0.0, F, 1);
  F[m] = area - pb->area0;
  F[m + 1] = volume - pb->volume0;
  for (int k = 0; k < pb->ng; ++k) {
    const double *row = pb->gcos + (size_t)k * n;
    double c = 0.0;
    for (int i = 0; i < n; ++i) c += row[i] * pb->gnode[i];
    F[m + 2 + k] = c;
  }
  if (jac) {
    /* Rows A and V: B^T of the local derivatives of 2 pi P S w and -pi P^2 Z_tau w. */
    double *da = pb->grad, *dv = pb->grad; /* reuse as scratch after grad L was formed */
    double *tmp = pb->work;                /* n x m: dG_i/dx */
    memset(jac, 0, (size_t)pb->nc * m * sizeof *jac);
    for (int i = 0; i < n; ++i) {
      const double *u = pb->u + (size_t)LOCAL * i;
      const double w = pb->grid.weight[i], s = hypot(u[1], u[2]);
      const double *row = pb->basis + (size_t)LOCAL * i * m;
      const double a0 = w * 2.0 * M_PI * s, a1 = w * 2.0 * M_PI * u[0] * u[1] / s,
                   a2 = w * 2.0 * M_PI * u[0] * u[2] / s;
      const double v0 = -w * 2.0 * M_PI * u[0] * u[2], v2 = -w * M_PI * u[0] * u[0];
      const double gdiv = pb->neck > 0.0 ? u[0] * u[0] + pb->neck * pb->neck : 1.0;
      const double g0 = pb->neck > 0.0 ? -2.0 * u[0] * pb->gnode[i] / gdiv : 0.0;
      const double g1 = 2.0 * pb->gweight[i] * u[1] / gdiv, g2 = 2.0 * pb->gweight[i] * u[2] / gdiv;
      double *t = tmp + (size_t)i * m;
      for (int q = 0; q < m; ++q) {
        const double b0 = row[q], b1 = row[m + q], b2 = row[2 * m + q];
        jac[q] += a0 * b0 + a1 * b1 + a2 * b2;
        jac[m + q] += v0 * b0 + v2 * b2;
        t[q] = g0 * b0 + g1 * b1 + g2 * b2;
      }
    }
    (void)da;
    (void)dv;
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, pb->ng, m, n, 1.0, pb->gcos, n, tmp, m,
                0.0, jac + 2 * (size_t)m, m);
  }
  if (hess) {
    /* work = D B (block diagonal D), then Hess = B^T work. */
    for (int i = 0; i < n; ++i) {
      const double *hb = pb->hess + (size_t)LOCAL * LOCAL * i;
      const double *row = pb->basis + (size_t)LOCAL * i * m;
      double *out = pb->work + (size_t)LOCAL * i * m;
      for (int a = 0; a < LOCAL; ++a)
        for (int q = 0; q < m; ++q) {
          double acc = 0.0;
          for (int b = 0; b < LOCAL; ++b) acc += hb[a * LOCAL + b] * row[b * m + q];
          out[a * m + q] = acc;
        }
    }
    cblas_dgemm(CblasRowMajor, CblasTrans, CblasNoTrans, m, m, LOCAL * n, 1.0, pb->basis, m,
                pb->work, m, 0.0, hess, m);
  }
  for (int q = 0; q < m + pb->nc; ++q)
    if (!isfinite(F[q])) return VF_ENONFINITE;
  return VF_OK;
}

/* Scaled size of the KKT residual: the Lagrangian gradient relative to the area scale, and
 * the constraints relative to A0, V0 and the size of G. */
static double kkt_norm(const problem *pb, const double *F) {
  const int m = pb->m;
  double r = 0.0;
  const double scale_l = 1.0 + fabs(pb->area0);
  for (int q = 0; q < m; ++q) r = fmax(r, fabs(F[q]) / scale_l);
  r = fmax(r, fabs(F[m]) / pb->area0);
  r = fmax(r, fabs(F[m + 1]) / pb->volume0);
  const double gscale = pb->area0; /* G ~ S^2 ~ (half perimeter)^2 ~ A */
  for (int k = 0; k < pb->ng; ++k) r = fmax(r, fabs(F[m + 2 + k]) / gscale);
  return r;
}

/* Scaled KKT residual below which remaining changes are round-off (spectral derivatives
 * up to fourth order amplify eps = 2.2e-16 by ~N^2..N^4). */
#define ROUNDOFF_FLOOR 1e-10

typedef struct newton_report {
  int iterations;
  double residual; /* final kkt_norm */
  int history_length;
  double history[VF_EQUILIBRIUM_HISTORY];
} newton_report;

/* Least-squares multipliers for the given x: minimise |grad E + J^T lambda| (QR). */
static int initial_multipliers(problem *pb, const double *x, double *lambda, double *F,
                               double *jac) {
  const int m = pb->m, nc = pb->nc;
  if (m < nc || nc < 1) return VF_EINVAL; /* gsl_linalg_QR_lssolve needs M >= N */
  for (int k = 0; k < nc; ++k) lambda[k] = 0.0;
  int st = problem_eval(pb, x, lambda, F, jac, NULL);
  if (st) return st;
  gsl_matrix *a = gsl_matrix_alloc((size_t)m, (size_t)nc);
  gsl_vector *tauv = gsl_vector_alloc((size_t)nc), *b = gsl_vector_alloc((size_t)m);
  gsl_vector *sol = gsl_vector_alloc((size_t)nc), *res = gsl_vector_alloc((size_t)m);
  if (!a || !tauv || !b || !sol || !res) {
    st = VF_ENOMEM;
    goto done;
  }
  for (int q = 0; q < m; ++q) {
    for (int k = 0; k < nc; ++k) gsl_matrix_set(a, (size_t)q, (size_t)k, jac[(size_t)k * m + q]);
    gsl_vector_set(b, (size_t)q, -F[q]);
  }
  if (gsl_linalg_QR_decomp(a, tauv)) {
    st = VF_ESINGULAR;
    goto done;
  }
  for (int k = 0; k < nc; ++k)
    if (fabs(gsl_matrix_get(a, (size_t)k, (size_t)k)) < 1e-14) {
      st = VF_ESINGULAR;
      goto done;
    }
  if (gsl_linalg_QR_lssolve(a, tauv, b, sol, res)) {
    st = VF_ESINGULAR;
    goto done;
  }
  for (int k = 0; k < nc; ++k) lambda[k] = gsl_vector_get(sol, (size_t)k);
done:
  gsl_matrix_free(a);
  gsl_vector_free(tauv);
  gsl_vector_free(b);
  gsl_vector_free(sol);
  gsl_vector_free(res);
  return st;
}

/* Newton on the KKT system from (x, lambda); both are updated in place on success and on
 * VF_ENOCONV (then with the best point reached). */
static int newton_solve(problem *pb, double *x, double *lambda, int max_iterations, double target,
                        newton_report *rep) {
  const int m = pb->m, nc = pb->nc, nt = m + nc;
  int st = VF_OK;
  double *F = malloc((size_t)nt * 4 * sizeof *F);
  double *jac = malloc((size_t)nc * m * sizeof *jac);
  double *xt = malloc(((size_t)nt + (size_t)m) * sizeof *xt);
  gsl_matrix *K = gsl_matrix_alloc((size_t)nt, (size_t)nt);
  gsl_vector *rhs = gsl_vector_alloc((size_t)nt), *dx = gsl_vector_alloc((size_t)nt);
  gsl_permutation *perm = gsl_permutation_alloc((size_t)nt);
  double *hess = malloc((size_t)m * m * sizeof *hess);
  if (!F || !jac || !xt || !K || !rhs || !dx || !perm || !hess) {
    st = VF_ENOMEM;
    goto done;
  }
  double *Ft = F + nt, *lt = xt + m;
  memset(rep, 0, sizeof *rep);
  st = problem_eval(pb, x, lambda, F, NULL, NULL);
  if (st) goto done;
  double r = kkt_norm(pb, F);
  rep->history[rep->history_length++] = r;
  /* Levenberg-Marquardt shift nu (relative to the largest Hessian diagonal): zero near the
   * solution (pure Newton); raised when the line search fails, which far from a minimum
   * turns the step towards projected gradient descent on the Lagrangian. */
  double nu = 0.0;
  int fresh = 0;
  for (int it = 0; it < max_iterations; ++it) {
    if (r < target) break;
    if (!fresh) {
      st = problem_eval(pb, x, lambda, F, jac, hess);
      if (st) goto done;
    }
    fresh = 0;
    double hmax = 0.0;
    for (int p = 0; p < m; ++p) hmax = fmax(hmax, fabs(hess[(size_t)p * m + p]));
    for (int p = 0; p < m; ++p)
      for (int q = 0; q < m; ++q)
        gsl_matrix_set(K, (size_t)p, (size_t)q,
                       hess[(size_t)p * m + q] + (p == q ? nu * hmax : 0.0));
    for (int k = 0; k < nc; ++k)
      for (int q = 0; q < m; ++q) {
        gsl_matrix_set(K, (size_t)(m + k), (size_t)q, jac[(size_t)k * m + q]);
        gsl_matrix_set(K, (size_t)q, (size_t)(m + k), jac[(size_t)k * m + q]);
      }
    for (int k = 0; k < nc; ++k)
      for (int l = 0; l < nc; ++l) gsl_matrix_set(K, (size_t)(m + k), (size_t)(m + l), 0.0);
    for (int p = 0; p < nt; ++p) gsl_vector_set(rhs, (size_t)p, -F[p]);
    int sign;
    if (gsl_linalg_LU_decomp(K, perm, &sign)) {
      st = VF_ESINGULAR;
      goto done;
    }
    double umax = 0.0, umin = INFINITY;
    for (int p = 0; p < nt; ++p) {
      const double u = fabs(gsl_matrix_get(K, (size_t)p, (size_t)p));
      umax = fmax(umax, u);
      umin = fmin(umin, u);
    }
    if (!(umin > 1e-15 * umax)) {
      st = VF_ESINGULAR;
      goto done;
    }
    if (gsl_linalg_LU_solve(K, perm, rhs, dx)) {
      st = VF_ESINGULAR;
      goto done;
    }
    /* Backtracking on the scaled KKT residual; an invalid shape counts as a failure. */
    double alpha = 1.0, rt = INFINITY;
    int accepted = 0;
    for (int ls = 0; ls < 30; ++ls) {
      for (int q = 0; q < m; ++q) xt[q] = x[q] + alpha * gsl_vector_get(dx, (size_t)q);
      for (int k = 0; k < nc; ++k) lt[k] = lambda[k] + alpha * gsl_vector_get(dx, (size_t)(m + k));
      int se = problem_eval(pb, xt, lt, Ft, NULL, NULL);
      if (se == VF_OK) {
        rt = kkt_norm(pb, Ft);
        if (rt < (1.0 - 1e-4 * alpha) * r || (alpha == 1.0 && rt < 1e-9 && rt < 10.0 * r)) {
          accepted = 1;
          break;
        }
      } else if (se != VF_EBADSHAPE && se != VF_ENONFINITE) {
        st = se;
        goto done;
      }
      alpha *= 0.5;
    }
    rep->iterations = it + 1;
    if (!accepted) {
      /* No decrease: damp and retry from the same point, or stop at the best point. */
      if (nu >= 1e2) break;
      nu = nu > 0.0 ? 10.0 * nu : 1e-6;
      fresh = 1;
      continue;
    }
    nu = nu > 1e-6 ? 0.1 * nu : 0.0;
    const double r_old = r;
    memcpy(x, xt, (size_t)m * sizeof *x);
    memcpy(lambda, lt, (size_t)nc * sizeof *lambda);
    memcpy(F, Ft, (size_t)nt * sizeof *F);
    r = rt;
    if (rep->history_length < VF_EQUILIBRIUM_HISTORY) rep->history[rep->history_length++] = r;
    /* At the round-off floor a full step no longer halves the residual: converged. */
    if (r < ROUNDOFF_FLOOR && r > 0.5 * r_old) break;
  }
  rep->residual = r;
  st = (r < target || r < ROUNDOFF_FLOOR) ? VF_OK : VF_ENOCONV;
done:
  free(hess);
  free(F);
  free(jac);
  free(xt);
  gsl_matrix_free(K);
  gsl_vector_free(rhs);
  gsl_vector_free(dx);
  gsl_permutation_free(perm);
  return st;
}

/* ---------------------------------------------------------------------------------------- */
/* Resolution control and the state of a branch.                                           */

typedef struct state {
  vf_shape shape;
  double sigma, pressure;
  double v;
} state;

/* Envelope of the mode amplitudes |(P_j, Z_j)| relative to the largest, and the predicted
 * N at which the tail falls below `target`.  Returns the current relative tail (largest
 * amplitude in the top eighth of the modes). */
static double tail_predict(const vf_shape *s, double target, int *n_needed) {
  const int N = s->n_harmonics, step = s->symmetric ? 2 : 1;
  double amax = 0.0;
  for (int j = 1; j <= N; j += step) amax = fmax(amax, hypot(s->rho[j], s->z[j]));
  double env[VF_MAX_HARMONICS + 2] = {0};
  double e = 0.0;
  for (int j = N; j >= 1; --j) {
    if ((j - 1) % step == 0) e = fmax(e, hypot(s->rho[j], s->z[j]) / amax);
    env[j] = fmax(e, 1e-300);
  }
  const int top = N - (N / 8 > step ? N / 8 : step);
  double tail = env[top > 1 ? top : 1];
  /* Geometric rate between the middle and the 7/8 point, ignoring the round-off floor. */
  int j1 = N / 2 > 1 ? N / 2 : 1, j2 = top > j1 ? top : N;
  double l1 = log(fmax(env[j1], 1e-16)), l2 = log(fmax(env[j2], 1e-16));
  double rate = j2 > j1 ? (l2 - l1) / (j2 - j1) : 0.0;
  int need = N;
  if (tail > target) {
    if (rate < -1e-3) {
      double extra = (log(target) - l2) / rate;
      need = (int)ceil(j2 + 1.15 * extra) + 4;
    } else {
      need = 2 * N;
    }
    /* Small increments cost a full solve each: step by at least a sixth. */
    const int least = N + (N / 6 > 4 ? N / 6 : 4);
    if (need < least) need = least;
    if (need > 2 * N + 8) need = 2 * N + 8;
  }
  *n_needed = need;
  return tail;
}

/* Node crowding towards the poles for the elongated prolates, whose bulbous ends need
 * most of the harmonics at constant speed (docs/performance.md, accurate by default); it
 * does not help (nor hurt much) for moderate shapes.  Piecewise constant, so that continuation
 * changes the gauge (which costs Newton iterations) only at a few points. */
static double gauge_stretch(double v, int branch) {
  if (branch != VF_BRANCH_PROLATE || v >= 0.45) return 0.0;
  return v >= 0.18 ? 0.8 : 0.9;
}

typedef struct level_report {
  int iterations;
  double kkt;
  newton_report newton;
} level_report;

/* Solve at the shape's current N, from st->shape and multipliers (sigma, p). */
static int solve_level(state *s, double area0, double volume0, double stretch, int max_iterations,
                       double target, level_report *lr) {
  problem pb;
  int st = problem_init(&pb, s->shape.n_harmonics, s->shape.symmetric, stretch, area0, volume0);
  if (st) return st;
  double *x = malloc(
      ((size_t)pb.m + (size_t)pb.nc + (size_t)(pb.m + pb.nc) + (size_t)pb.nc * pb.m) * sizeof *x);
  if (!x) {
    problem_free(&pb);
    return VF_ENOMEM;
  }
  double *lambda = x + pb.m, *F = lambda + pb.nc, *jac = F + pb.m + pb.nc;
  problem_unknowns(&pb, &s->shape, x);
  st = initial_multipliers(&pb, x, lambda, F, jac);
  if (st == VF_OK) {
    st = newton_solve(&pb, x, lambda, max_iterations, target, &lr->newton);
    lr->iterations = lr->newton.iterations;
    lr->kkt = lr->newton.residual;
    if (st == VF_OK || st == VF_ENOCONV) {
      const double z0 = s->shape.z[0];
      problem_shape(&pb, x, &s->shape);
      s->shape.z[0] = z0;
      s->sigma = lambda[0];
      s->pressure = -lambda[1];
    }
  }
  free(x);
  problem_free(&pb);
  return st;
}

/* Normalised shape-equation residual and the reported quantities of a solved state. */
static int finish(const state *s, int branch, int n_nodes_hint, vf_equilibrium *out) {
  vf_shape shape = s->shape;
  int st = vf_geometry_centre(&shape);
  if (st) return st;
  const int n = n_nodes_hint > 0 ? n_nodes_hint : nodes_for(shape.n_harmonics);
  vf_grid grid;
  vf_geometry g;
  st = vf_geometry_grid_alloc(&grid, &g, n);
  if (st) return st;
  st = vf_geometry_compute(&shape, &grid, &g);
  vf_observables o;
  if (!st) st = vf_geometry_observables(&shape, n, &o);
  if (!st) {
    double rmax = 0.0, scale = 1.0;
    for (int i = 0; i < n; ++i) {
      const double fn = g.bending_force[i], sh = s->sigma * g.mean_curvature[i];
      rmax = fmax(rmax, fabs(fn - sh + s->pressure));
      scale = fmax(scale, fabs(fn) + fabs(sh) + fabs(s->pressure));
    }
    memset(out, 0, sizeof *out);
    out->shape = shape;
    out->branch = branch;
    out->reduced_volume = g.reduced_volume;
    out->n_harmonics = shape.n_harmonics;
    out->n_nodes = n;
    out->residual = rmax / scale;
    out->tension = s->sigma;
    out->pressure = s->pressure;
    out->energy = g.energy;
    out->e = g.e;
    out->area = g.area;
    out->volume = g.volume;
    out->half_length = o.half_length;
    out->central_radius = o.central_radius;
    out->max_radius = o.max_radius;
  }
  vf_geometry_free(&g);
  vf_grid_free(&grid);
  return st;
}

/* Solve at fixed v with automatic N; `tail_target` the relative coefficient tail,
 * `kkt_target` the Newton tolerance.  Accumulates iterations in *iters. */
static int solve_resolved(state *s, int branch, double tail_target, double kkt_target,
                          const vf_equilibrium_options *opt, int *iters, level_report *last,
                          double *energy_change) {
  const double volume0 = 4.0 * M_PI / 3.0, area0 = 4.0 * M_PI * pow(s->v, -2.0 / 3.0);
  const double stretch = gauge_stretch(s->v, branch);
  double e_prev = NAN;
  *energy_change = NAN;
  for (int level = 0; level < 12; ++level) {
    level_report lr;
    memset(&lr, 0, sizeof lr);
    state trial = *s;
    int st = solve_level(&trial, area0, volume0, stretch, opt->max_iterations, kkt_target, &lr);
    *iters += lr.iterations;
    *last = lr;
    if (st == VF_ENOCONV) {
      *s = trial;
      return st;
    }
    if (st) return st;
    *s = trial;
    vf_observables o;
    st = vf_geometry_observables(&s->shape, nodes_for(s->shape.n_harmonics), &o);
    if (st) return st;
    if (isfinite(e_prev)) *energy_change = fabs(o.energy - e_prev) / o.energy;
    e_prev = o.energy;
    int need;
    const double tail = tail_predict(&s->shape, tail_target, &need);
    if (tail <= tail_target) return VF_OK;
    if (need > opt->max_harmonics) {
      if (s->shape.n_harmonics >= opt->max_harmonics) return VF_ENOCONV;
      need = opt->max_harmonics;
    }
    if (s->shape.symmetric && need % 2 == 0) ++need;
    st = vf_shape_resample(&s->shape, need);
    if (st) return st;
  }
  return VF_ENOCONV;
}

/* Coarse solve used during continuation. */
#define CONTINUATION_TAIL 1e-6
#define CONTINUATION_KKT 1e-9

static int start_shape(int branch, double v, state *s) {
  memset(s, 0, sizeof *s);
  s->v = v;
  if (branch == VF_BRANCH_STOMATOCYTE) {
    /* A cup: inner sphere (radius R - d), rim (torus of radius d/2), outer sphere (radius R),
     * meeting at the polar angle phi_r from the bottom pole.  tau = 0 is the inner pole. */
    const double R = 1.0, d = 0.5, phi = 2.7; /* gives v = 0.613 */
    const int nfit = 24;
    enum { M = 400 };
    double rho[M], z[M];
    const int m1 = 160, m2 = 80, m3 = M - m1 - m2;
    const double ri = R - d, rc = R - 0.5 * d;
    for (int k = 0; k < m1; ++k) {
      const double a = phi * k / m1;
      rho[k] = ri * sin(a);
      z[k] = -ri * cos(a);
    }
    for (int k = 0; k < m2; ++k) {
      const double psi = M_PI * (1.0 - (double)k / m2);
      const double er = sin(phi), ez = -cos(phi), tr = cos(phi), tz = sin(phi);
      rho[m1 + k] = rc * er + 0.5 * d * (cos(psi) * er + sin(psi) * tr);
      z[m1 + k] = rc * ez + 0.5 * d * (cos(psi) * ez + sin(psi) * tz);
    }
    for (int k = 0; k < m3; ++k) {
      const double a = phi * (1.0 - (double)k / (m3 - 1));
      rho[m1 + m2 + k] = R * sin(a);
      z[m1 + m2 + k] = -R * cos(a);
    }
    int st = vf_shape_fit_contour(&s->shape, rho, z, M, nfit, 0);
    if (st) return st;
    vf_observables o;
    st = vf_geometry_observables(&s->shape, 256, &o);
    if (st) return st;
    st = vf_shape_scale(&s->shape, pow(4.0 * M_PI / 3.0 / o.volume, 1.0 / 3.0));
    if (st) return st;
    s->v = o.reduced_volume;
    return VF_OK;
  }
  const double v0 = v > 0.97 ? v : 0.97;
  int st = vf_shape_spheroid(&s->shape, v0, branch == VF_BRANCH_OBLATE, 15, NULL);
  if (st) return st;
  s->v = v0;
  return VF_OK;
}

/* Shapes that left the branch: an oblate whose poles cross the mid-plane (self-contact of
 * the discocyte's dimples), or any shape whose meridian is invalid. */
static int branch_valid(const state *s, int branch) {
  if (branch != VF_BRANCH_OBLATE) return 1;
  double ztop;
  if (vf_shape_point(&s->shape, 0.0, NULL, &ztop, NULL, NULL)) return 0;
  return ztop > 1e-3;
}

static int continue_to(state *s, int branch, double v_target, const vf_equilibrium_options *opt,
                       int *iters) {
  double dv = 0.04;
  state prev = *s;
  int have_prev = 0;
  level_report lr;
  double change;
  while (fabs(s->v - v_target) > 1e-15) {
    double vn = s->v + (v_target > s->v ? fmin(dv, v_target - s->v) : -fmin(dv, s->v - v_target));
    state trial = *s;
    trial.v = vn;
    if (have_prev && prev.shape.n_harmonics == s->shape.n_harmonics && prev.v != s->v) {
      /* Secant predictor in v for the coefficients and the multipliers. */
      const double t = (vn - s->v) / (s->v - prev.v);
      for (int j = 0; j <= s->shape.n_harmonics; ++j) {
        trial.shape.rho[j] += t * (s->shape.rho[j] - prev.shape.rho[j]);
        trial.shape.z[j] += t * (s->shape.z[j] - prev.shape.z[j]);
      }
      trial.sigma += t * (s->sigma - prev.sigma);
      trial.pressure += t * (s->pressure - prev.pressure);
    }
    int st = solve_resolved(&trial, branch, CONTINUATION_TAIL, CONTINUATION_KKT, opt, iters, &lr,
                            &change);
    if (st == VF_OK && !branch_valid(&trial, branch)) return VF_EDOMAIN;
    if (st == VF_OK && lr.iterations <= 12) {
      prev = *s;
      have_prev = 1;
      *s = trial;
      if (lr.iterations <= 6) dv = fmin(1.5 * dv, 0.08);
    } else {
      if (st != VF_OK && st != VF_ENOCONV && st != VF_ESINGULAR && st != VF_EBADSHAPE) return st;
      dv *= 0.4;
      if (dv < 2e-4) return VF_ENOCONV;
    }
  }
  return VF_OK;
}

int vf_equilibrium_solve(double v, int branch, const vf_equilibrium_options *options,
                         const vf_equilibrium *start, vf_equilibrium *result) {
  if (!result || !isfinite(v) || !(v > 0.0) || v > 1.0) return VF_EINVAL;
  if (branch < 0 || branch > 2) return VF_EINVAL;
  vf_equilibrium_options opt;
  vf_equilibrium_options_default(&opt);
  if (options) opt = *options;
  if (!(opt.tolerance > 0.0) || opt.max_harmonics < 8 || opt.max_iterations < 1) return VF_EINVAL;
  if (opt.max_harmonics > VF_MAX_HARMONICS) opt.max_harmonics = VF_MAX_HARMONICS;
  if (nodes_for(opt.max_harmonics) <= opt.max_harmonics) opt.max_harmonics = VF_MAX_NODES / 3 - 8;
  /* Stomatocytes exist only well below v = 1 (the cup needs excess area), the symmetric
   * branches end at the sphere. */
  if (branch == VF_BRANCH_STOMATOCYTE && v > 0.7) return VF_EDOMAIN;
  if (v == 1.0 && branch != VF_BRANCH_STOMATOCYTE) {
    /* The sphere: the area and volume constraints are degenerate, so (sigma, p) is fixed only
     * as the limit v -> 1 along the branch: the l = 2 mode is marginal when
     * l(l+1) + sigma a^2/kappa = 0, i.e. sigma = -6, and p = 2 sigma / a (Laplace). */
    state s;
    memset(&s, 0, sizeof s);
    vf_shape_sphere(&s.shape, 1.0, 1);
    s.sigma = -6.0;
    s.pressure = -12.0;
    s.v = 1.0;
    vf_equilibrium out;
    int st = finish(&s, branch, 0, &out);
    if (st) return st;
    *result = out;
    return VF_OK;
  }
  int iters = 0;
  state s;
  int st;
  if (start && start->branch == branch && start->reduced_volume > 0.0) {
    memset(&s, 0, sizeof s);
    s.shape = start->shape;
    s.sigma = start->tension;
    s.pressure = start->pressure;
    s.v = start->reduced_volume;
  } else {
    st = start_shape(branch, v, &s);
    if (st) return st;
    level_report lr;
    double change;
    st =
        solve_resolved(&s, branch, CONTINUATION_TAIL, CONTINUATION_KKT, &opt, &iters, &lr, &change);
    if (st) return st == VF_ENOCONV ? VF_ENOCONV : st;
  }
  st = continue_to(&s, branch, v, &opt, &iters);
  if (st) return st;
  /* Final resolution: tail well below the energy tolerance (the energy error of the
   * truncated minimiser is quadratic in the omitted coefficients) and below what the
   * fourth-order shape equation needs for its residual. */
  const double tail_target = fmax(1e-3 * opt.tolerance, 1e-15);
  if (!(opt.residual_limit > 0.0)) opt.residual_limit = 100.0 * opt.tolerance;
  level_report lr;
  double change;
  s.v = v;
  st = solve_resolved(&s, branch, tail_target, 1e-14, &opt, &iters, &lr, &change);
  vf_equilibrium out;
  int sf = st ? st : finish(&s, branch, 0, &out);
  /* The tail criterion is a proxy; the fourth-order shape equation can still miss its limit
   * by a small factor.  Then raise N by a fifth (at most three times) and re-solve, keeping the
   * best; round-off in the fourth derivatives grows with N, so stop as soon as the residual no
   * longer falls. */
  for (int more = 0; more < 3 && !sf && out.residual > opt.residual_limit &&
                     s.shape.n_harmonics < opt.max_harmonics;
       ++more) {
    state up = s;
    int n_up = s.shape.n_harmonics + s.shape.n_harmonics / 5 + 2;
    if (n_up > opt.max_harmonics) n_up = opt.max_harmonics;
    if (up.shape.symmetric && n_up % 2 == 0) --n_up;
    if (n_up <= s.shape.n_harmonics || vf_shape_resample(&up.shape, n_up)) break;
    const double e_before = out.energy;
    level_report lr_up;
    double change_up;
    int su = solve_resolved(&up, branch, tail_target, 1e-14, &opt, &iters, &lr_up, &change_up);
    vf_equilibrium out_up;
    if (su || finish(&up, branch, 0, &out_up)) break;
    if (!(out_up.residual < out.residual)) break;
    s = up;
    out = out_up;
    lr = lr_up;
    change = fabs(out.energy - e_before) / out.energy;
  }
  if (st == VF_ENOCONV) sf = finish(&s, branch, 0, &out);
  if (sf) return st ? st : sf;
  /* A warm start already resolved at its N changes no level, and so measures no error:
   * the energy at a fifth more harmonics is the estimate then (an error of 0 is not one). */
  if (!st && !(isfinite(change) && change > 0.0) && s.shape.n_harmonics < opt.max_harmonics) {
    state up = s;
    int n_up = s.shape.n_harmonics + s.shape.n_harmonics / 5 + 2;
    if (n_up > opt.max_harmonics) n_up = opt.max_harmonics;
    if (up.shape.symmetric && n_up % 2 == 0) --n_up;
    level_report lr_up;
    double change_up;
    int it_up = 0;
    vf_equilibrium out_up;
    if (n_up > s.shape.n_harmonics && !vf_shape_resample(&up.shape, n_up) &&
        !solve_resolved(&up, branch, tail_target, 1e-14, &opt, &it_up, &lr_up, &change_up) &&
        !finish(&up, branch, 0, &out_up))
      change = fmax(fabs(out_up.energy - out.energy) / out.energy, DBL_EPSILON);
  }
  out.iterations = iters;
  out.final_iterations = lr.iterations;
  out.history_length = lr.newton.history_length;
  memcpy(out.history, lr.newton.history, sizeof out.history);
  out.energy_error = isfinite(change) ? change : 0.0;
  if (st == VF_ENOCONV) {
    *result = out;
    return VF_ENOCONV;
  }
  if (st) return st;
  if (!branch_valid(&s, branch)) return VF_EDOMAIN;
  *result = out;
  return out.residual <= opt.residual_limit ? VF_OK : VF_ENOCONV;
}

int vf_equilibrium_table(int branch, const double *vs, int count,
                         const vf_equilibrium_options *options, vf_equilibrium *rows, int *done) {
  if (!vs || !rows || count < 0) return VF_EINVAL;
  int filled = 0, st = VF_OK;
  for (int k = 0; k < count; ++k) {
    vf_equilibrium r;
    st = vf_equilibrium_solve(vs[k], branch, options, k > 0 ? &rows[k - 1] : NULL, &r);
    if (st) break;
    rows[k] = r;
    filled = k + 1;
  }
  if (done) *done = filled;
  return st;
}

/* log(L/R) - log(aspect) along the prolate branch, continuing from *near. */
static int aspect_residual(double v, double log_aspect, const vf_equilibrium_options *opt,
                           vf_equilibrium *near, int have_near, double *f) {
  vf_equilibrium r;
  int st = vf_equilibrium_solve(v, VF_BRANCH_PROLATE, opt, have_near ? near : NULL, &r);
  if (st) return st;
  *near = r;
  *f = log(r.half_length / r.central_radius) - log_aspect;
  return VF_OK;
}

int vf_equilibrium_aspect(double aspect, const vf_equilibrium_options *options,
                          vf_equilibrium *result) {
  if (!result || !isfinite(aspect) || !(aspect >= 1.0)) return VF_EINVAL;
  if (aspect == 1.0) return vf_equilibrium_solve(1.0, VF_BRANCH_PROLATE, options, NULL, result);
  const double la = log(aspect);
  /* Secant iteration in (log v, log(L/R)); L/R grows monotonically as v decreases.  The
   * first two points come from the rough law L/R ~ v^-2 of long tubes, clamped. */
  vf_equilibrium a, b;
  double va = 0.9, fa, vb, fb;
  int st = aspect_residual(va, la, options, &a, 0, &fa);
  if (st) return st;
  if (fa >= 0.0)
    vb = fmin(0.995, va + 0.05);
  else
    vb = fmax(0.1, va * exp(0.5 * fa));
  b = a;
  st = aspect_residual(vb, la, options, &b, 1, &fb);
  if (st) return st;
  for (int it = 0; it < 40; ++it) {
    if (fabs(fb) < 1e-11) {
      *result = b;
      return VF_OK;
    }
    if (fb == fa) return VF_ENOCONV;
    double lv = log(vb) - fb * (log(vb) - log(va)) / (fb - fa);
    /* Keep steps moderate so continuation from the last point stays cheap. */
    const double lmax = log(vb) + 0.4, lmin = log(vb) - 0.4;
    lv = fmin(fmax(lv, lmin), lmax);
    double vn = exp(lv);
    if (vn > 0.999) vn = 0.999;
    if (vn < 0.1) {
      if (vb <= 0.1 + 1e-12) return VF_EDOMAIN;
      vn = 0.1;
    }
    va = vb;
    fa = fb;
    a = b;
    st = aspect_residual(vn, la, options, &b, 1, &fb);
    if (st) return st;
    vb = vn;
  }
  return VF_ENOCONV;
}
