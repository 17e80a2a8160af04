/* vesiflow: length-constrained stationary states: the moment functionals and the
 * constrained Newton system (see pulling.h; the path, its work and the barrier are in
 * pulling_path.c, pulling_work.c and pulling_barrier.c). */
#include "vesiflow/pulling.h"
#include "pulling_impl.h"
#include "vesiflow/dynamics.h"
#include "vesiflow/geometry.h"
#include "vesiflow/status.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void vf_pulling_options_default(vf_pulling_options *o) {
  memset(o, 0, sizeof *o);
  vf_newton_options_default(&o->newton);
  o->newton.tol = 1e-10;
  o->fd_step = 1e-5;
  vf_continuation_options_default(&o->continuation);
  o->continuation.newton = o->newton;
  o->continuation.ds = 0.02;
  /* the path is smooth: the Hermite predictor and the work's error set the step */
  o->continuation.ds_max = 1.0;
  o->continuation.predictor = 1;
  o->continuation.corrector_jacobian = 1;
  o->work_tol = 1e-8;
  o->continuation.max_points = 400;
  o->length_max = 0.0;
  o->stop_at_zero_force = 1;
  o->tail_max = 1e-3;
}

int vf_pulling_length(const vf_shape *s, double *length) {
  if (!s || !length || s->n_harmonics < 1) return VF_EINVAL;
  /* Z(0) - Z(1) = 2 sum_j Z_j (1 - (-1)^j) = 4 sum_{j odd} Z_j (shape.h series) */
  double L = 0.0;
  for (int j = 1; j <= s->n_harmonics; j += 2) L += 2.0 * s->z[j];
  *length = L;
  return VF_OK;
}

/* The moment functionals (pulling_impl.h). */
void vf__pulling_moments_free(vf__pulling_moments *m) {
  if (m->ready) {
    free(m->h);
    vf_geometry_free(&m->geo);
    vf_grid_free(&m->grid);
  }
  m->ready = 0;
}

int vf__pulling_moments_alloc(vf__pulling_moments *m, int n) {
  memset(m, 0, sizeof *m);
  const int st = vf_geometry_grid_alloc(&m->grid, &m->geo, n);
  if (st) return st;
  m->h = malloc((size_t)n * sizeof *m->h);
  if (!m->h) {
    vf_geometry_free(&m->geo);
    vf_grid_free(&m->grid);
    return VF_ENOMEM;
  }
  m->ready = 1;
  return VF_OK;
}

/* The gradient of a functional int h dn dS with respect to the packed
 * coefficients (vf_dynamics_pack order), h at the nodes, times `factor`:
 * n.dR dS = 2 pi P (-Z_tau dP + P_tau dZ) dtau. */
static void normal_gradient(const vf_grid *g, const vf_geometry *geo, const vf_shape *s,
                            const double *h, double factor, double *grad) {
  const int n = g->n, N = s->n_harmonics;
  int k = 0;
  for (int part = 0; part < 2; ++part)
    for (int j = s->symmetric ? 1 : (part ? 0 : 1); j <= N; j += s->symmetric ? 2 : 1) {
      double sum = 0.0;
      for (int i = 0; i < n; ++i) {
        const double b = part ? (j ? 2.0 * g->cos_table[(size_t)i * n + j] : 1.0)
                              : 2.0 * g->ksin_table[(size_t)i * n + j] / j;
        const double nd = part ? geo->rho_tau[i] * b : -geo->z_tau[i] * b;
        sum += 2.0 * M_PI * g->weight[i] * geo->rho[i] * h[i] * nd;
      }
      grad[k++] = sum * factor;
    }
}

/* The asymmetry coordinate of an odd power p (velocity.h):
 *   Lambda = int_V (zeta/l)^p dV,  zeta = z - z_c,   s = Lambda / V0,
 * its gradient (1/V0) int h dn dS with h = (zeta/l)^p - (p M / V) zeta/l,
 * M = int_V (zeta/l)^(p-1) dV (the centroid's variation included), and in
 * place of the axial force the factor V0 that makes mu V0 the force conjugate
 * to s (dF_eff = mu dLambda = mu V0 ds). */
static int asymmetry_eval(const vf_grid *g, const vf_geometry *geo, const vf_shape *s, int p,
                          double l, double volume, double *h, double *lam, double *sp,
                          double *axial, double *grad) {
  const int n = g->n;
  double V = 0.0, Z = 0.0;
  for (int i = 0; i < n; ++i) {
    const double dv = -M_PI * g->weight[i] * geo->rho[i] * geo->rho[i] * geo->z_tau[i];
    V += dv;
    Z += dv * geo->z[i];
  }
  if (!(V > 0.0) || !isfinite(Z)) return VF_EBADSHAPE;
  if (!(volume > 0.0)) volume = V;
  const double zc = Z / V;
  double L = 0.0, M = 0.0;
  for (int i = 0; i < n; ++i) {
    const double dv = -M_PI * g->weight[i] * geo->rho[i] * geo->rho[i] * geo->z_tau[i];
    const double zeta = (geo->z[i] - zc) / l;
    L += dv * pow(zeta, p);
    M += dv * pow(zeta, p - 1);
  }
  if (!isfinite(L)) return VF_ENONFINITE;
  if (grad) {
    const double c = p * M / V;
    for (int i = 0; i < n; ++i) {
      const double zeta = (geo->z[i] - zc) / l;
      h[i] = pow(zeta, p) - c * zeta;
    }
    normal_gradient(g, geo, s, h, 1.0 / volume, grad);
  }
  if (lam) *lam = L;
  if (sp) *sp = L / volume;
  if (axial) *axial = volume;
  return VF_OK;
}

int vf__pulling_moments_eval(vf__pulling_moments *m, const vf_shape *s, int p, double l,
                             double volume, double *lam, double *lp, double *axial,
                             double *grad_lp) {
  int st = vf_geometry_compute(s, &m->grid, &m->geo);
  if (st) return st;
  const vf_grid *g = &m->grid;
  const vf_geometry *geo = &m->geo;
  const int n = g->n;
  if (p % 2) return asymmetry_eval(g, geo, s, p, l, volume, m->h, lam, lp, axial, grad_lp);
  double L = 0.0, ax = 0.0, V = 0.0;
  for (int i = 0; i < n; ++i) {
    const double r2 = geo->rho[i] * geo->rho[i], zl = geo->z[i] / l;
    L -= M_PI * g->weight[i] * r2 * pow(zl, p) * geo->z_tau[i];
    ax -= 0.5 * M_PI * g->weight[i] * r2 * p * pow(fabs(zl), p - 1) / l * geo->z_tau[i];
    V -= M_PI * g->weight[i] * r2 * geo->z_tau[i];
  }
  if (!(volume > 0.0)) volume = V;
  if (!(L > 0.0) || !isfinite(L)) return VF_EBADSHAPE;
  const double Lp = l * pow(L / volume, 1.0 / p);
  if (grad_lp) {
    for (int i = 0; i < n; ++i) m->h[i] = pow(geo->z[i] / l, p);
    normal_gradient(g, geo, s, m->h, Lp / (p * L), grad_lp);
  }
  if (lam) *lam = L;
  if (lp) *lp = Lp;
  if (axial) *axial = ax;
  return VF_OK;
}

int vf_pulling_moment(const vf_flow *flow, const vf_shape *shape, double volume, double *lambda,
                      double *weighted_length, double *axial_per_mu) {
  if (!flow || !shape) return VF_EINVAL;
  vf__pulling_moments m;
  int st = vf__pulling_moments_alloc(&m, vf_flow_nodes(flow, shape->n_harmonics));
  if (st) return st;
  st = vf__pulling_moments_eval(&m, shape, flow->pull_power, flow->pull_scale, volume, lambda,
                                weighted_length, axial_per_mu, NULL);
  vf__pulling_moments_free(&m);
  return st;
}

static int eval_f(vf__pulling_system *c, const double *x, double *f) {
  c->flow->pull_force = c->mu_scale * x[c->n + 2];
  return vf_dynamics_rate(vf_flow_velocity, c->flow, x, c->rate, &c->shape, f, NULL);
}

static int constraints(vf__pulling_system *c, const double *x, double target, double *cv) {
  vf_dynamics_unpack(x, &c->shape);
  double A, V, M, Lp;
  int st = vf_dynamics_invariants_kept(&c->invariants, &c->shape, &A, &V, &M, c->gA, c->gV, c->gM);
  if (!st)
    st = vf__pulling_moments_eval(&c->mom, &c->shape, c->flow->pull_power, c->flow->pull_scale,
                                  c->volume0, NULL, &Lp, NULL, c->gL);
  if (st) return st;
  cv[0] = (A - c->area0) / c->area0;
  cv[1] = (V - c->volume0) / c->volume0;
  cv[2] = Lp - target;
  cv[3] = M / (c->volume0 * sqrt(c->area0));
  return VF_OK;
}

int vf__pulling_residual(void *p, const double *x, double target, double *g) {
  vf__pulling_system *c = p;
  const int n = c->n;
  int st = eval_f(c, x, g);
  double cv[4];
  if (!st) st = constraints(c, x, target, cv);
  if (st) return st;
  for (int i = 0; i < n; ++i) {
    g[i] += x[n] * c->gA[i] + x[n + 1] * c->gV[i];
    if (c->m == 4) g[i] += x[n + 3] * c->gM[i];
  }
  for (int k = 0; k < c->m; ++k) g[n + k] = cv[k];
  return VF_OK;
}

int vf__pulling_jacobian(void *p, const double *x, double target, double *jy, double *jl) {
  vf__pulling_system *c = p;
  const int n = c->n, nt = n + c->m;
  vf_dynamics_unpack(x, &c->shape);
  vf_shape at = c->shape;
  c->flow->pull_force = c->mu_scale * x[n + 2];
  int st = vf_flow_jacobian(c->flow, &at, c->rate, c->fd_step, c->f0, c->jac);
  if (st) return st;
  /* dF/dx_mu: the velocity is affine in the force density, so one difference
   * quotient is exact up to round-off */
  const double dx = fmax(1.0, fabs(x[n + 2]));
  memcpy(c->xs, x, (size_t)nt * sizeof *c->xs);
  c->xs[n + 2] = x[n + 2] + dx;
  st = eval_f(c, c->xs, c->f1);
  c->flow->pull_force = c->mu_scale * x[n + 2];
  if (st) return st;
  double cv[4];
  st = constraints(c, x, target, cv);
  if (st) return st;
  for (int i = 0; i < n; ++i) {
    memcpy(jy + (size_t)i * nt, c->jac + (size_t)i * n, (size_t)n * sizeof(double));
    jy[(size_t)i * nt + n] = c->gA[i];
    jy[(size_t)i * nt + n + 1] = c->gV[i];
    jy[(size_t)i * nt + n + 2] = (c->f1[i] - c->f0[i]) / dx;
    if (c->m == 4) jy[(size_t)i * nt + n + 3] = c->gM[i];
  }
  /* constraint rows; the terms mu d(grad)/dy are dropped (mu = 0 at a solution) */
  const double scale[4] = {1.0 / c->area0, 1.0 / c->volume0, 1.0,
                           1.0 / (c->volume0 * sqrt(c->area0))};
  const double *grads[4] = {c->gA, c->gV, c->gL, c->gM};
  for (int k = 0; k < c->m; ++k) {
    double *row = jy + (size_t)(n + k) * nt;
    for (int j = 0; j < n; ++j) row[j] = grads[k][j] * scale[k];
    for (int j = n; j < nt; ++j) row[j] = 0.0;
  }
  if (jl) {
    for (int i = 0; i < nt; ++i) jl[i] = 0.0;
    jl[n + 2] = -1.0; /* d(L_p - L_target)/dL_target */
  }
  return VF_OK;
}

void vf__pulling_system_free(vf__pulling_system *c) {
  free(c->f0);
  c->f0 = NULL;
  vf__pulling_moments_free(&c->mom);
  vf_dynamics_invariants_work_free(&c->invariants);
}

int vf__pulling_system_init(vf__pulling_system *c, vf_flow *flow, const vf_shape *shape,
                            double rate, const vf_pulling_options *o) {
  memset(c, 0, sizeof *c);
  /* the length profile (even p) in the symmetric subspace, the asymmetry (odd p)
   * in the general space */
  if ((flow->pull_power % 2 == 0) != (shape->symmetric != 0)) return VF_EINVAL;
  c->flow = flow;
  c->shape = *shape;
  c->rate = rate;
  c->n = vf_dynamics_unknowns(shape);
  c->m = !shape->symmetric && rate == 0.0 ? 4 : 3;
  c->fd_step = o->fd_step > 0.0 ? o->fd_step : 1e-5;
  c->mu_scale = 1.0;
  const size_t n3 = (size_t)c->n + 4;
  c->f0 = malloc((7 * n3 + (size_t)c->n * c->n) * sizeof(double));
  if (!c->f0) return VF_ENOMEM;
  c->f1 = c->f0 + n3;
  c->xs = c->f1 + n3;
  c->gA = c->xs + n3;
  c->gV = c->gA + n3;
  c->gL = c->gV + n3;
  c->gM = c->gL + n3;
  c->jac = c->gM + n3;
  int st = vf__pulling_moments_alloc(&c->mom, vf_flow_nodes(flow, shape->n_harmonics));
  if (st) return st;
  double A, V;
  st = vf_dynamics_invariants(shape, 0, &A, &V, NULL, NULL, NULL, NULL);
  if (st) return st;
  c->area0 = o->area > 0.0 ? o->area : A;
  c->volume0 = o->volume > 0.0 ? o->volume : V;
  return VF_OK;
}

int vf_pulling_solve(vf_flow *flow, vf_shape *shape, double rate, double weighted_length,
                     double *mu, const vf_pulling_options *o, vf_pulling_report *rep) {
  if (!flow || !shape || !mu || !o || !isfinite(rate) || !isfinite(weighted_length) ||
      !isfinite(*mu))
    return VF_EINVAL;
  const double saved = flow->pull_force;
  vf__pulling_system c;
  int st = vf__pulling_system_init(&c, flow, shape, rate, o);
  double *x = NULL;
  vf_pulling_report r;
  memset(&r, 0, sizeof r);
  if (!st) {
    x = calloc((size_t)c.n + c.m, sizeof *x);
    if (!x) st = VF_ENOMEM;
  }
  if (!st) {
    vf_dynamics_pack(shape, x);
    x[c.n + 2] = *mu;
    vf_residual_system sys = {c.n + c.m, vf__pulling_residual, vf__pulling_jacobian, &c};
    st = vf_newton_solve(&sys, weighted_length, x, &o->newton, &r.newton);
  }
  double axial = 0.0;
  vf_shape s = *shape;
  if (!st) {
    vf_dynamics_unpack(x, &s);
    st = vf__pulling_moments_eval(&c.mom, &s, flow->pull_power, flow->pull_scale, c.volume0, NULL,
                                  NULL, &axial, NULL);
  }
  if (!st) {
    *shape = s;
    *mu = r.mu = x[c.n + 2];
    r.force = r.mu * axial;
    r.multipliers[0] = x[c.n];
    r.multipliers[1] = x[c.n + 1];
  }
  flow->pull_force = saved;
  if (rep) *rep = r;
  free(x);
  vf__pulling_system_free(&c);
  return st;
}
