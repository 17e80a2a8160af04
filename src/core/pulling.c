/* vesiflow: length-constrained stationary states, force-extension paths and
 * energy barriers (see pulling.h). */
#include "vesiflow/pulling.h"
#include "vesiflow/dynamics.h"
#include "vesiflow/gauge.h"
#include "vesiflow/geometry.h"
#include "vesiflow/resolution.h"
#include "vesiflow/stationary.h"
#include "vesiflow/status.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Private stop codes of the path callback (not vf_status values). */
enum {
  STOP_ZERO = 1000,
  STOP_LENGTH = 1001,
  STOP_FOLD = 1002,
  STOP_PROBE = 1003,
  STOP_TAIL = 1004,
  STOP_STALL = 1005,
  STOP_REFINE = 1006,
  STOP_REGAUGE = 1007,
  STOP_SADDLE = 1008 /* vf_pulling_barrier: the path's first point is not the stable state */
};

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

/* The moment functionals on a grid (see pulling.h):
 *   Lambda = int_V (z/l)^p dV = -pi int_0^1 P^2 (Z/l)^p Z_tau dtau,
 *   axial  = int_{z>0} p z^(p-1)/l^p dV = -(pi/2) int_0^1 P^2 p |Z|^(p-1)/l^p Z_tau dtau
 * (symmetric shapes; the integrands are odd in tau, so the node rule of grid.h
 * is spectral for Lambda; |Z|^(p-1) has a kink of order p-1 at the mid-plane,
 * which leaves an O(n^-p) error in `axial`, a reported quantity only), and
 * the gradient of L_p = l (Lambda/V0)^(1/p) from dLambda = int (z/l)^p n.dR dS,
 * n.dR dS = 2 pi P (-Z_tau dP + P_tau dZ) dtau. */
typedef struct moment_work {
  vf_grid grid;
  vf_geometry geo;
  double *h; /* n: the functional's normal density at the nodes */
  int ready;
} moment_work;

static void moment_free(moment_work *m) {
  if (m->ready) {
    free(m->h);
    vf_geometry_free(&m->geo);
    vf_grid_free(&m->grid);
  }
  m->ready = 0;
}

static int moment_alloc(moment_work *m, int n) {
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

static int moment_eval(moment_work *m, const vf_shape *s, int p, double l, double volume,
                       double *lam, double *lp, double *axial, double *grad_lp) {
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
  moment_work m;
  int st = moment_alloc(&m, vf_flow_nodes(flow, shape->n_harmonics));
  if (st) return st;
  st = moment_eval(&m, shape, flow->pull_power, flow->pull_scale, volume, lambda, weighted_length,
                   axial_per_mu, NULL);
  moment_free(&m);
  return st;
}

typedef struct pull_ctx {
  vf_flow *flow;
  vf_shape shape;
  double rate;
  int n; /* packed shape unknowns; x has n + m */
  int m; /* 3 (mu_A, mu_V, mu) or 4 (+ the centroid's multiplier: general shapes at rate 0,
            where the translation is neutral, as in stationary.c) */
  double area0, volume0, fd_step;
  double mu_scale; /* mu = mu_scale x[n + 2] */
  moment_work mom;
  vf_dynamics_invariants_work invariants; /* the constraints' grid, kept between residuals */
  double *f0, *f1, *xs, *gA, *gV, *gL, *gM, *jac;
} pull_ctx;

static int eval_f(pull_ctx *c, const double *x, double *f) {
  c->flow->pull_force = c->mu_scale * x[c->n + 2];
  return vf_dynamics_rate(vf_flow_velocity, c->flow, x, c->rate, &c->shape, f, NULL);
}

static int constraints(pull_ctx *c, const double *x, double target, double *cv) {
  vf_dynamics_unpack(x, &c->shape);
  double A, V, M, Lp;
  int st = vf_dynamics_invariants_kept(&c->invariants, &c->shape, &A, &V, &M, c->gA, c->gV, c->gM);
  if (!st)
    st = moment_eval(&c->mom, &c->shape, c->flow->pull_power, c->flow->pull_scale, c->volume0, NULL,
                     &Lp, NULL, c->gL);
  if (st) return st;
  cv[0] = (A - c->area0) / c->area0;
  cv[1] = (V - c->volume0) / c->volume0;
  cv[2] = Lp - target;
  cv[3] = M / (c->volume0 * sqrt(c->area0));
  return VF_OK;
}

static int pull_residual(void *p, const double *x, double target, double *g) {
  pull_ctx *c = p;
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

static int pull_jacobian(void *p, const double *x, double target, double *jy, double *jl) {
  pull_ctx *c = p;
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

static void ctx_free(pull_ctx *c) {
  free(c->f0);
  c->f0 = NULL;
  moment_free(&c->mom);
  vf_dynamics_invariants_work_free(&c->invariants);
}

static int ctx_init(pull_ctx *c, vf_flow *flow, const vf_shape *shape, double rate,
                    const vf_pulling_options *o) {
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
  int st = moment_alloc(&c->mom, vf_flow_nodes(flow, shape->n_harmonics));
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
  pull_ctx c;
  int st = ctx_init(&c, flow, shape, rate, o);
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
    vf_residual_system sys = {c.n + c.m, pull_residual, pull_jacobian, &c};
    st = vf_newton_solve(&sys, weighted_length, x, &o->newton, &r.newton);
  }
  double axial = 0.0;
  vf_shape s = *shape;
  if (!st) {
    vf_dynamics_unpack(x, &s);
    st = moment_eval(&c.mom, &s, flow->pull_power, flow->pull_scale, c.volume0, NULL, NULL, &axial,
                     NULL);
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
  ctx_free(&c);
  return st;
}

void vf_pulling_path_alloc(vf_pulling_path *p) { memset(p, 0, sizeof *p); }

void vf_pulling_path_free(vf_pulling_path *p) {
  if (!p) return;
  free(p->points);
  memset(p, 0, sizeof *p);
}

/* The cubic Hermite interpolant of mu(Lambda) from a to b at a + t h (the zero of the force). */
static double hermite_value(const vf_pull_point *a, const vf_pull_point *b, double t) {
  const double h = b->moment - a->moment, t2 = t * t, t3 = t2 * t;
  return a->mu * (2.0 * t3 - 3.0 * t2 + 1.0) + h * a->dmu * (t3 - 2.0 * t2 + t) +
         b->mu * (-2.0 * t3 + 3.0 * t2) + h * b->dmu * (t3 - t2);
}

/* The work's rule.  F_eff = int mu dLambda = int g dL_p with g = mu dLambda/dL_p
 * (force_weighted), integrated in the continuation parameter L_p, where the
 * points are about evenly spaced: on each step, the polynomial through the
 * WORK_STENCIL points nearest to it (values only: the slopes from the tangent carry
 * the error of an inexact Jacobian), integrated by 4-point Gauss-Legendre (exact up
 * to degree 7).  The error per step is O(h^7); the rule with one point fewer,
 * O(h^6), differs from it by about its own error, and that difference is the
 * estimate (for the step control and the path's work_error). */
#define WORK_STENCIL 6

/* the polynomial through (x_j, g_j), j = first .. first + m - 1, at x (Neville) */
static double stencil_value(const vf_pull_point *pts, int first, int m, double x) {
  double q[WORK_STENCIL];
  for (int j = 0; j < m; ++j) q[j] = pts[first + j].force_weighted;
  for (int level = 1; level < m; ++level)
    for (int j = 0; j + level < m; ++j) {
      const double xj = pts[first + j].weighted_length, xl = pts[first + j + level].weighted_length;
      q[j] = ((x - xl) * q[j] + (xj - x) * q[j + 1]) / (xj - xl);
    }
  return q[0];
}

static double stencil_integral(const vf_pull_point *pts, int first, int m, double xa, double xb) {
  static const double node[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                                 0.8611363115940526};
  static const double weight[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                                   0.3478548451374538};
  const double mid = 0.5 * (xa + xb), half = 0.5 * (xb - xa);
  double sum = 0.0;
  for (int i = 0; i < 4; ++i) sum += weight[i] * stencil_value(pts, first, m, mid + half * node[i]);
  return half * sum;
}

/* The first point of the m-point stencil of step k (from point k - 1 to k) among
 * points 0 .. last: as centred on the step as the ends allow. */
static int stencil_first(int k, int last, int m) {
  int first = k - m / 2;
  if (first > last - m + 1) first = last - m + 1;
  return first < 0 ? 0 : first;
}

/* The work over step k from point k - 1 to x with the m-point stencil from
 * `first`, and its difference to the rule of one point fewer (signed; may be NULL;
 * that stencil drops the point farther from the step). */
static double stencil_work(const vf_pull_point *pts, int k, int first, int m, double x,
                           double *error) {
  const double xa = pts[k - 1].weighted_length;
  const double w = stencil_integral(pts, first, m, xa, x);
  if (error) {
    *error = 0.0;
    if (m > 2) {
      const int drop_first = k - first > first + m - 1 - (k - 1);
      *error = w - stencil_integral(pts, first + drop_first, m - 1, xa, x);
    }
  }
  return w;
}

/* The same with the stencil as centred on the step as the points 0 .. last allow. */
static double step_work(const vf_pull_point *pts, int k, int last, double x, double *error) {
  const int m = last + 1 < WORK_STENCIL ? last + 1 : WORK_STENCIL;
  return stencil_work(pts, k, stencil_first(k, last, m), m, x, error);
}

/* The composite rule over points 0 .. last of pts: the work at last. */
static double composite_work(const vf_pull_point *pts, int last) {
  double w = 0.0;
  for (int k = 1; k <= last; ++k) w += step_work(pts, k, last, pts[k].weighted_length, NULL);
  return w;
}

/* The work error of a stretch of points first .. last in one discrete model whose
 * integrand g is off by `change` at L_p = end_lp, where the tail is end_tail
 * (pulling.h, resolution_error): change int tail / end_tail dL_p by the trapezoid,
 * up to end_lp (beyond the last point when the end point was replaced). */
static double stretch_error(const vf_pull_point *pts, int first, int last, double end_lp,
                            double end_tail, double change) {
  if (last < first) return 0.0; /* the model's only point was the one replaced */
  if (!(end_tail > 0.0)) return change * fabs(end_lp - pts[first].weighted_length);
  double w = 0.0;
  for (int j = first + 1; j <= last; ++j)
    w += 0.5 * (pts[j].tail + pts[j - 1].tail) *
         fabs(pts[j].weighted_length - pts[j - 1].weighted_length);
  w += 0.5 * (pts[last].tail + end_tail) * fabs(end_lp - pts[last].weighted_length);
  return change * w / end_tail;
}

/* The change of the work's integrand g from point `old` to `now_pt`, the same L_p
 * solved in the next discrete model: the old model's error there.  (At equal L_p:
 * the work is int g dL_p with L_p computed to spectral accuracy in either model;
 * carried to equal L instead, by the path's slope, the change took up the models'
 * difference in L times dg/dL, and was 30 times the true error at rate 0.) */
static double model_change(const vf_pull_point *old, const vf_pull_point *now_pt) {
  return fabs(now_pt->force_weighted - old->force_weighted);
}

/* The path's resolution_error (pulling.h): the stretches' errors recorded where the
 * next model took over, and the last stretch's from end_change. */
static void path_resolution(vf_pulling_path *p) {
  p->resolution_error = 0.0;
  p->resolution_measured = p->end_change > 0.0;
  int first = 0; /* the first point of the last stretch */
  for (int k = 1; k < p->count; ++k)
    if (p->points[k].segment != p->points[k - 1].segment) {
      p->resolution_error += p->points[k].model_error;
      p->resolution_measured = 1;
      first = k;
    }
  if (p->count > 0 && p->end_change > 0.0) {
    const vf_pull_point *e = &p->points[p->count - 1];
    p->resolution_error +=
        stretch_error(p->points, first, p->count - 1, e->weighted_length, e->tail, p->end_change);
  } else if (p->count > 0 && p->last_change > 0.0) { /* the last raise's change by the tail */
    p->resolution_error +=
        stretch_error(p->points, first, p->count - 1, p->points[p->count - 1].weighted_length,
                      p->last_change_tail, p->last_change);
    p->resolution_measured = 1; /* (also when N was raised only at the first point) */
  }
}

/* The works of all points again with the centred stencils the whole path now
 * allows, and the path's error estimate by halving: the rule on every other point
 * (0, 2, 4, ..., and the last) against the rule on all; the rule's error goes as
 * h^6 over the path, so the difference is 63 times the error of the finer (short
 * paths below).  And the resolution's error (path_resolution). */
static void path_integrate(vf_pulling_path *p) {
  path_resolution(p);
  if (p->count > 0) p->points[0].work = 0.0;
  p->work_error = 0.0;
  const int last = p->count - 1;
  /* the lower rule's difference, summed over the steps: the rule of one point fewer
   * on each step against the rule used estimates the lower order's error, so
   * bounds the rule's (by 4x to 18x on the short rate-0 paths of tests/test_pulling) */
  double lower = 0.0;
  for (int k = 1; k <= last; ++k) {
    double e;
    p->points[k].work =
        p->points[k - 1].work + step_work(p->points, k, last, p->points[k].weighted_length, &e);
    lower += fabs(e);
  }
  if (last < 1) return;
  if (last == 1) { /* the trapezoid carries no estimate of its own: the work itself */
    p->work_error = fabs(p->points[1].work);
    return;
  }
  if (last < 4) { /* every other point would leave fewer than three */
    p->work_error = lower;
    return;
  }
  const int half = last / 2 + (last % 2 ? 2 : 1);
  vf_pull_point *coarse = malloc((size_t)half * sizeof *coarse);
  if (!coarse) {
    p->work_error = INFINITY; /* unknown */
    return;
  }
  int c = 0;
  for (int k = 0; k <= last; k += 2) coarse[c++] = p->points[k];
  if (last % 2) coarse[c++] = p->points[last];
  const double diff = fabs(composite_work(coarse, c - 1) - p->points[last].work);
  free(coarse);
  if (c >= WORK_STENCIL) {
    p->work_error = diff / 63.0;
    return;
  }
  /* Fewer than WORK_STENCIL coarse points: the coarse rule's order (h^c over the
   * path) is below the fine one's, so diff / (2^c - 1) is the estimate; on these
   * short paths, not yet in the asymptotic range, it fell 15x below the true error
   * (six points), and the lower rule's difference bounds it. */
  p->work_error = fmax(diff / (double)((1 << c) - 1), lower);
}

typedef struct path_relay {
  pull_ctx *c;
  vf_pulling_path *path;
  const vf_pulling_options *o;
  double length_max;
  int direction;
  int positive_seen;
  int probe;
  double probe_slope; /* |dx_mu/dL_p| at the start */
  double next_step;   /* the step proposed after the last point (0: none yet) */
  int segment;        /* the discrete model's count: raised at each raise of N or neck move */
  int replacing;      /* the next point replaces `replaced` in a new discrete model */
  vf_pull_point replaced;
} path_relay;

/* The flow's gauge profile with its neck placed at the neck of `shape`, or the local
 * profile of `shape` when the flow's is local (follow_neck, pulling.h).  VF_EDOMAIN
 * when the shape has no neck. */
static int neck_profile(const vf_flow *flow, const vf_shape *shape, vf_gauge_profile *g) {
  if (flow->gauge.n_modes > 0) return vf_gauge_profile_local(shape, g);
  *g = flow->gauge;
  return vf_gauge_locate_neck(shape, g, NULL);
}

static int following_neck(const vf_pulling_options *o, const vf_flow *flow) {
  return (o->follow_neck && flow->gauge.neck_density > 1.0) ||
         ((o->follow_neck || o->follow_local) && flow->gauge.n_modes > 0);
}

/* The gauge has drifted from the shape's: the neck by a quarter of the term's width,
 * or the local profile by a fifth in the node density. */
static int profile_drifted(const vf_flow *flow, const vf_gauge_profile *g) {
  if (flow->gauge.n_modes > 0) return vf_gauge_profile_distance(g, &flow->gauge) > 0.2;
  return fabs(g->neck_position - flow->gauge.neck_position) > 0.25 * g->neck_width;
}

/* The next step from the error estimate of the work's rule over the last step
 * (one-sided stencils: the points after it are not there yet), against the target
 * work_tol S h / lambda_scale (pulling.h).  With m points the estimate (the rule of
 * m - 1 points against that of m) goes as h^m per step, h^(m-1) per unit length,
 * so the step is scaled by (target / error)^(1/(m-1)), by at most 2 and at least
 * 0.3, with a safety factor 0.8.  The stencil holds only points at the N of the
 * last (across a raise of N it would see the change of the discrete model); with
 * fewer than four such points (a three-point estimate is too crude: it cut the step
 * after every raise) the step is held.  The first steps, with short
 * stencils, are held to the same target by the lower rules' larger errors.  Only ever lowers the
 * corrector's proposal. */
static void step_from_work_error(path_relay *r, const vf_branch_point *bp) {
  const vf_pulling_path *path = r->path;
  const int k = path->count - 1;
  if (k < 1 || !(bp->step > 0.0)) return;
  const vf_pull_point *pts = path->points;
  int m = 1; /* the last points at the N of point k, up to a full stencil */
  while (m < WORK_STENCIL && m <= k && pts[k - m].segment == pts[k].segment) ++m;
  if (m < 4) { /* no estimate yet: hold the step */
    if (bp->step < *bp->next_step) *bp->next_step = bp->step;
    return;
  }
  double error;
  stencil_work(pts, k, k - m + 1, m, pts[k].weighted_length, &error);
  error = fabs(error);
  /* the work scale: the largest so far, but at least what the start's stiffness
   * does up to here, or over a hundredth of the moment's range (near the start the
   * work is quadratic in the moment, and so small that it would set no scale) */
  const vf_pull_point *p0 = &pts[0];
  const int odd = r->c->flow->pull_power % 2;
  const double range = odd ? r->c->volume0 * fabs(r->length_max) : fabs(p0->moment);
  const double reach = fmax(fabs(pts[k].moment - p0->moment), 0.01 * range);
  double big = fabs(p0->dmu) * reach * reach;
  for (int j = 0; j <= k; ++j)
    big = fmax(big, fabs(pts[j].work) + fabs(pts[j].mu * (pts[j].moment - p0->moment)));
  /* lambda's scale: the range covered so far (the end is not known), so that the
   * steps' targets add up to about work_tol S ln(range / first step) on a short
   * path as on a long one */
  const double scale = fmax(fabs(pts[k].weighted_length - p0->weighted_length),
                            1e-3 * (odd ? fabs(r->length_max) : fabs(p0->weighted_length)));
  const double h = fabs(pts[k].weighted_length - pts[k - 1].weighted_length);
  const double target = r->o->work_tol * big * h / scale;
  if (!(target > 0.0) || !isfinite(error)) return;
  const double factor =
      error > 0.0 ? fmin(2.0, fmax(0.3, 0.8 * pow(target / error, 1.0 / (m - 1)))) : 2.0;
  if (factor * bp->step < *bp->next_step) *bp->next_step = factor * bp->step;
}

static int record_point(void *p, const vf_branch_point *bp) {
  path_relay *r = p;
  pull_ctx *c = r->c;
  vf_pulling_path *path = r->path;
  const int n = c->n, pw = c->flow->pull_power;
  if (bp->is_fold) return STOP_FOLD; /* L_p passes a fold: mu(Lambda) is not single valued */
  const double dl = bp->tangent[n + c->m];
  if (!(fabs(dl) > 0.0)) return STOP_FOLD;
  if (r->probe) {
    r->probe_slope = fabs(bp->tangent[n + 2] / dl);
    return STOP_PROBE;
  }
  vf_shape s = c->shape;
  vf_dynamics_unpack(bp->y, &s);
  vf_observables obs;
  double lam, lp, axial, L;
  int st = vf_geometry_observables(&s, 0, &obs);
  if (!st)
    st = moment_eval(&c->mom, &s, pw, c->flow->pull_scale, c->volume0, &lam, &lp, &axial, NULL);
  if (!st) st = vf_pulling_length(&s, &L);
  if (st) return st;
  if (path->count == path->capacity) {
    const int cap = path->capacity ? 2 * path->capacity : 64;
    vf_pull_point *q = realloc(path->points, (size_t)cap * sizeof *q);
    if (!q) return VF_ENOMEM;
    path->points = q;
    path->capacity = cap;
  }
  vf_pull_point *pt = &path->points[path->count];
  pt->length = L;
  pt->weighted_length = bp->lambda;
  pt->mu = c->mu_scale * bp->y[n + 2];
  pt->force_applied = pt->mu * axial;
  pt->moment = lam;
  /* F = (1/2) dF_eff/dL = (mu/2) (dLambda/ds)/(dL/ds): the force conjugate to
   * the pole half-length along the path (dL/ds from the tangent; L is linear) */
  vf_shape ts = c->shape;
  vf_dynamics_unpack(bp->tangent, &ts);
  double dLds;
  vf_pulling_length(&ts, &dLds);
  /* dLambda/dL_p = p Lambda / L_p on the path (L_p = lambda there); for the
   * asymmetry s = Lambda / V0, dLambda/ds = V0 and the force is mu V0 itself */
  const double dlam = pw % 2 ? c->volume0 : pw * lam / lp;
  if (pw % 2)
    pt->force = pt->force_applied;
  else
    pt->force =
        fabs(dLds) > 1e-12 * fabs(dl) ? 0.5 * pt->mu * (dl * dlam) / dLds : pt->force_applied;
  pt->dmu = c->mu_scale * bp->tangent[n + 2] / (dl * dlam);
  pt->energy = obs.energy;
  pt->e = obs.e;
  pt->central_radius = obs.central_radius;
  pt->max_radius = obs.max_radius;
  pt->harmonics = s.n_harmonics;
  pt->segment = r->segment;
  pt->force_weighted = pt->mu * dlam;
  pt->tail = vf_dynamics_tail(&s, 0.2);
  pt->model_error = 0.0;
  if (r->replacing) { /* the old model's stretch: its points before this one */
    const vf_pull_point *old = &r->replaced;
    int first = path->count;
    while (first > 0 && path->points[first - 1].segment == old->segment) --first;
    path->last_change = model_change(old, pt);
    path->last_change_tail = old->tail;
    pt->model_error = stretch_error(path->points, first, path->count - 1, pt->weighted_length,
                                    old->tail, path->last_change);
  }
  r->replacing = 0;
  pt->work = path->count
                 ? path->points[path->count - 1].work +
                       step_work(path->points, path->count, path->count, pt->weighted_length, NULL)
                 : 0.0;
  if (!isfinite(pt->work) || !isfinite(pt->dmu) || !isfinite(pt->force) ||
      !isfinite(pt->force_applied))
    return VF_ENONFINITE;
  path->count++;
  path->last_shape = s;
  if (r->o->callback) {
    st = r->o->callback(r->o->callback_ctx, pt);
    if (st) return st;
  }
  if (r->o->stop_at_zero_force) { /* on the applied force (the sign of mu) */
    /* between the stable state and the saddle the holding force is positive
     * whichever way the path runs; the stop is where it comes back through 0 */
    if (pt->force_applied > 0.0 && path->count > 1) r->positive_seen = 1;
    if (r->positive_seen && pt->force_applied <= 0.0) return STOP_ZERO;
  }
  if (bp->next_step && r->o->work_tol > 0.0) step_from_work_error(r, bp);
  if (bp->next_step) r->next_step = *bp->next_step;
  if (r->direction * (bp->lambda - r->length_max) > 0.0) return STOP_LENGTH;
  if (r->o->pole_length_max > 0.0 && r->direction * (L - r->o->pole_length_max) > 0.0)
    return STOP_LENGTH;
  const double tail = pt->tail;
  if (r->o->refine_tail > 0.0 && tail > r->o->refine_tail &&
      s.n_harmonics < (r->o->max_harmonics > 0 ? r->o->max_harmonics : VF_MAX_HARMONICS))
    return STOP_REFINE;
  /* (not on the first point of a model: that is the point just placed) */
  if (following_neck(r->o, c->flow) && path->count > 1 &&
      path->points[path->count - 2].segment == r->segment) {
    vf_gauge_profile g;
    if (neck_profile(c->flow, &s, &g) == VF_OK && profile_drifted(c->flow, &g)) return STOP_REGAUGE;
  }
  if (r->o->tail_max > 0.0 && tail > r->o->tail_max) return STOP_TAIL;
  if (path->count > 10) {
    const vf_pull_point *q = &path->points[path->count - 11];
    if (fabs(pt->weighted_length - q->weighted_length) < 1e-7 * fabs(pt->weighted_length) &&
        fabs(pt->mu) > fabs(q->mu))
      return STOP_STALL;
  }
  return VF_OK;
}

/* The last point of the path solved again at 1.5 N (chord steps from the zero-padded
 * shape, which is within the truncation error of the solution there): the change of
 * the work's integrand at the same L_p.  VF_EDOMAIN at the cap of N. */
static int end_model_change(vf_flow *flow, const vf_pulling_path *path, double rate, double area,
                            double volume, const vf_pulling_options *o, double *change) {
  const vf_pull_point *last = &path->points[path->count - 1];
  const int cap = o->max_harmonics > 0 ? o->max_harmonics : VF_MAX_HARMONICS;
  vf_shape s = path->last_shape;
  int n2 = (3 * s.n_harmonics + 1) / 2;
  if (n2 > cap) n2 = cap;
  if (n2 <= s.n_harmonics) return VF_EDOMAIN;
  int st = vf_shape_resample(&s, n2);
  if (st) return st;
  vf_pulling_options ro = *o;
  ro.area = area;
  ro.volume = volume;
  ro.newton.chord = 1;
  const int power = flow->pull_power;
  double mu = last->mu, lam, lp;
  st = vf_pulling_solve(flow, &s, rate, last->weighted_length, &mu, &ro, NULL);
  if (!st) st = vf_pulling_moment(flow, &s, volume, &lam, &lp, NULL);
  if (st) return st;
  vf_pull_point now_pt = *last;
  now_pt.force_weighted = mu * (power % 2 ? volume : power * lam / lp);
  if (!isfinite(now_pt.force_weighted)) return VF_ENONFINITE;
  *change = model_change(last, &now_pt);
  return VF_OK;
}

int vf_pulling_follow(vf_flow *flow, const vf_shape *shape, double rate, double mu, int direction,
                      const vf_pulling_options *o, vf_pulling_path *path) {
  if (!flow || !shape || !o || !path || !isfinite(rate) || !isfinite(mu)) return VF_EINVAL;
  const double saved = flow->pull_force, saved_scale = flow->pull_scale;
  pull_ctx c;
  double *x = NULL, lp0 = 0.0, axial = 0.0;
  int st = ctx_init(&c, flow, shape, rate, o);
  /* the profile's scale: L_p of the start, so that (z/l)^p is O(1) at the ends;
   * for the asymmetry the pole half-length of the start (s is O(1) for a shape
   * with all its volume at one end) */
  flow->pull_scale = 1.0;
  if (!st && flow->pull_power % 2) {
    st = vf_pulling_length(shape, &lp0);
    if (!st && !(lp0 > 0.0)) st = VF_EBADSHAPE;
    if (!st) flow->pull_scale = lp0;
  } else if (!st)
    st = moment_eval(&c.mom, shape, flow->pull_power, 1.0, c.volume0, NULL, &lp0, NULL, NULL);
  if (!st && flow->pull_power % 2)
    st = moment_eval(&c.mom, shape, flow->pull_power, flow->pull_scale, c.volume0, NULL, &lp0,
                     &axial, NULL);
  else if (!st) {
    flow->pull_scale = lp0;
    st = moment_eval(&c.mom, shape, flow->pull_power, lp0, c.volume0, NULL, NULL, &axial, NULL);
  }
  if (!st) {
    x = calloc((size_t)c.n + c.m, sizeof *x);
    if (!x) st = VF_ENOMEM;
  }
  if (st) goto done;
  /* force unknown: first in units of the axial force, then scaled by the
   * start's slope |dF/dL_p| so that all unknowns change at O(1) per unit L_p
   * (the arclength metric of continuation.h weighs them equally) */
  c.mu_scale = axial > 0.0 ? 1.0 / axial : 1.0;
  vf_dynamics_pack(shape, x);
  x[c.n + 2] = mu / c.mu_scale;
  path->count = 0;
  path->refinements = 0;
  path->neck_moves = 0;
  path->work_error = 0.0;
  path->end_change = path->last_change = path->last_change_tail = 0.0;
  direction = direction >= 0 ? 1 : -1;
  path_relay relay = {&c, path, o, 0.0, direction, 0, 1, 0.0, 0.0, 0, 0, {.length = 0.0}};
  if (flow->pull_power % 2) /* |s| up to length_max (default 1/2) */
    relay.length_max = direction * (o->length_max > 0.0 ? o->length_max : 0.5);
  else
    relay.length_max =
        o->length_max > 0.0 ? o->length_max : (direction > 0 ? 4.0 * lp0 : 0.25 * lp0);
  vf_residual_system sys = {c.n + c.m, pull_residual, pull_jacobian, &c};
  vf_continuation_options co = o->continuation;
  co.max_points = 1;
  double lambda = lp0;
  st = vf_continuation_run(&sys, x, &lambda, direction, &co, record_point, &relay,
                           &path->continuation);
  if (st != STOP_PROBE) {
    if (!st) st = VF_ENOCONV;
    goto done;
  }
  const double k = fmin(1e4, fmax(1e-2, relay.probe_slope));
  c.mu_scale *= k;
  x[c.n + 2] /= k;
  relay.probe = 0;
  lambda = lp0;
  vf_continuation_options run = o->continuation;
  for (;;) {
    st = vf_continuation_run(&sys, x, &lambda, direction, &run, record_point, &relay,
                             &path->continuation);
    if (st != STOP_REFINE && st != STOP_REGAUGE) break;
    /* The last point's coefficient tail is above refine_tail: the same point again
     * at 1.5 N (zero padding is exact), which replaces it on the path; the
     * continuation resumes from there.  Area, volume, the profile and the force's
     * scale are those of the start.  Or its neck has moved (follow_neck): the
     * same point in the gauge with the neck placed there.  With follow_neck a
     * raise places the neck too. */
    const vf_pull_point last = path->points[path->count - 1];
    vf_shape s = path->last_shape;
    const int refining = st == STOP_REFINE;
    if (refining) {
      const int cap = o->max_harmonics > 0 ? o->max_harmonics : VF_MAX_HARMONICS;
      int n2 = (3 * s.n_harmonics + 1) / 2;
      if (n2 > cap) n2 = cap;
      st = vf_shape_resample(&s, n2);
      if (st) break;
      path->refinements++;
    }
    vf_gauge_profile g;
    int prefer = 0;
    if (refining && o->follow_local && flow->gauge.n_modes == 0 &&
        vf_resolution_prefer_local(&s, &flow->gauge, o->refine_tail > 0.0 ? o->refine_tail : 1e-7,
                                   &g, &prefer) == VF_OK &&
        prefer) {
      st = vf_shape_reparametrise_profile(&s, &g);
      if (st) break;
      flow->gauge = g;
      path->neck_moves++;
    } else if (following_neck(o, flow) && neck_profile(flow, &s, &g) == VF_OK) {
      /* the shape is the same curve to its coefficient tail (shape.h) */
      st = vf_shape_reparametrise_profile(&s, &g);
      if (st) break;
      flow->gauge = g;
      path->neck_moves++;
    }
    relay.segment++;
    const double mu_scale = c.mu_scale;
    vf_pulling_options ro = *o;
    ro.area = c.area0;
    ro.volume = c.volume0;
    ctx_free(&c);
    free(x);
    x = NULL;
    st = ctx_init(&c, flow, &s, rate, &ro);
    if (!st) {
      x = calloc((size_t)c.n + c.m, sizeof *x);
      if (!x) st = VF_ENOMEM;
    }
    if (st) break;
    c.mu_scale = mu_scale;
    vf_dynamics_pack(&s, x);
    x[c.n + 2] = last.mu / mu_scale;
    sys.n = c.n + c.m;
    path->count--;
    relay.replacing = 1;
    relay.replaced = last;
    lambda = last.weighted_length;
    /* resume with the step the path had reached, not the first step: the start's
     * small steps are for the quadratic work there, and growing back from them by
     * 1.5 per point cost about ten points per raise.  (The arclength metric is
     * that of the packed coefficients, which the zero padding leaves unchanged.) */
    if (relay.next_step > 0.0) run.ds = fmin(fmax(relay.next_step, run.ds_min), run.ds_max);
    /* the padded point is within the truncation error of the solution at 1.5 N:
     * chord steps on one Jacobian get there */
    run.newton.chord = 1;
  }
  /* the last stretch's model change (resolution_error) when no raise measured one: the
   * last point at 1.5 N (a failed probe leaves it unmeasured).  After a raise the last
   * change, scaled by the tail, serves, and the solve at 1.5 N is saved
   * (docs/performance.md, "Barriers: what a path point costs"). */
  if ((st == STOP_ZERO || st == STOP_LENGTH || st == STOP_FOLD || st == STOP_TAIL ||
       st == STOP_STALL || st == VF_OK) &&
      o->refine_tail > 0.0 && path->count > 0 && !(path->last_change > 0.0))
    end_model_change(flow, path, rate, c.area0, c.volume0, o, &path->end_change);
  if (st == STOP_ZERO)
    path->reason = 0, st = VF_OK;
  else if (st == STOP_LENGTH)
    path->reason = 1, st = VF_OK;
  else if (st == STOP_FOLD)
    path->reason = 5, st = VF_OK;
  else if (st == STOP_TAIL)
    path->reason = 6, st = VF_OK;
  else if (st == STOP_STALL)
    path->reason = 7, st = VF_OK;
  else if (!st)
    path->reason = path->continuation.reason == 0 ? 4 : 2;
  else if (st == VF_ENOCONV && path->continuation.reason == 3 && path->count >= 2)
    path->reason = 3, st = VF_OK;
  path_integrate(path);
done:
  flow->pull_force = saved;
  if (st) flow->pull_scale = saved_scale;
  free(x);
  ctx_free(&c);
  return st;
}

int vf_pulling_path_work_at(const vf_pulling_path *p, double weighted_length, double *work,
                            double *error) {
  if (!p || !work || p->count < 1 || !isfinite(weighted_length)) return VF_EINVAL;
  const vf_pull_point *pt = p->points;
  const double x = weighted_length;
  if (p->count == 1) {
    if (x != pt[0].weighted_length) return VF_EDOMAIN;
    *work = 0.0;
    if (error) *error = 0.0;
    return VF_OK;
  }
  const int last = p->count - 1;
  const double dir = pt[last].weighted_length < pt[0].weighted_length ? -1.0 : 1.0;
  if (dir * (x - pt[0].weighted_length) < 0.0 || dir * (x - pt[last].weighted_length) > 0.0)
    return VF_EDOMAIN;
  int k = 1;
  while (k < last && dir * (pt[k].weighted_length - x) < 0.0) ++k;
  *work = pt[k - 1].work + step_work(pt, k, last, x, NULL);
  if (error) *error = p->work_error;
  return VF_OK;
}

int vf_pulling_path_zero(const vf_pulling_path *p, int k, double *moment) {
  if (!p || !moment || k < 1 || k >= p->count) return VF_EINVAL;
  const vf_pull_point *a = &p->points[k - 1], *b = &p->points[k];
  if (a->mu * b->mu > 0.0) return VF_EDOMAIN;
  double lo = 0.0, hi = 1.0;
  for (int it = 0; it < 100; ++it) {
    const double mid = 0.5 * (lo + hi);
    if ((hermite_value(a, b, mid) > 0.0) == (a->mu > 0.0))
      lo = mid;
    else
      hi = mid;
  }
  *moment = a->moment + 0.5 * (lo + hi) * (b->moment - a->moment);
  return VF_OK;
}

/* The free stationary state where the path's force returned to zero between its
 * last two points: Newton from the path's last shape (in/out), its weighted and
 * pole lengths, and the path's work there.  VF_ENOCONV if Newton lands on another
 * stationary state than the zero of this path. */
static int path_end_state(vf_flow *flow, const vf_pulling_path *path, double rate,
                          const vf_stationary_options *so, const vf_pulling_options *po,
                          vf_shape *shape, double *weighted, double *length, double *work,
                          double *work_error) {
  const int k = path->count - 1;
  double lam_zero, lam;
  int st = vf_pulling_path_zero(path, k, &lam_zero);
  if (st) return st;
  /* First the constrained state at the zero's L_p (interpolated in the moment): the
   * last step may have passed the zero by far (its length is set by the work's
   * rule, not by mu), and Newton for the free state from there can fail, while the
   * constrained problem is the path's own and the last point is within a step of
   * the target.  The free state is then a small correction away.  If that solve
   * fails, the free Newton starts from the last point itself. */
  const vf_pull_point *a = &path->points[k - 1], *b = &path->points[k];
  const double t = (lam_zero - a->moment) / (b->moment - a->moment);
  const double lp_zero = a->weighted_length + t * (b->weighted_length - a->weighted_length);
  vf_shape held = *shape;
  double mu = 0.0;
  vf_pulling_options hold = *po;
  hold.area = so->area;
  hold.volume = so->volume;
  if (isfinite(lp_zero) && vf_pulling_solve(flow, &held, rate, lp_zero, &mu, &hold, NULL) == VF_OK)
    *shape = held;
  /* chord steps (a fresh Jacobian whenever one does not cut the residual tenfold) */
  vf_stationary_options end = *so;
  end.newton.chord = 1;
  st = vf_stationary_solve(vf_flow_velocity, flow, shape, rate, &end, NULL);
  if (!st) st = vf_pulling_moment(flow, shape, so->volume, &lam, weighted, NULL);
  if (!st) st = vf_pulling_length(shape, length);
  if (st) return st;
  const double lo = fmin(path->points[k - 1].moment, path->points[k].moment);
  const double hi = fmax(path->points[k - 1].moment, path->points[k].moment);
  if (fabs(lam - lam_zero) > hi - lo) return VF_ENOCONV;
  const double wlo = fmin(path->points[k - 1].weighted_length, path->points[k].weighted_length);
  const double whi = fmax(path->points[k - 1].weighted_length, path->points[k].weighted_length);
  return vf_pulling_path_work_at(path, fmin(whi, fmax(wlo, *weighted)), work, work_error);
}

/* The path's first point tells whether Newton reached the stable state
 * (dmu/dLambda >= 0) or the saddle.  With the former, options->stable_callback hears
 * of it there, before the path's own callback; with the latter the path up in L
 * stops there, unreported (beyond the saddle it would run on to the length limit). */
typedef struct stable_watch {
  const vf_pulling_options *o;
  const vf_shape *stable;
  int points;
} stable_watch;

static int watch_stable(void *ctx, const vf_pull_point *pt) {
  stable_watch *w = ctx;
  const int first = w->points++ == 0;
  if (first && pt->dmu < 0.0) return STOP_SADDLE; /* the path down reports this point again */
  if (first && w->o->stable_callback) {
    const int st = w->o->stable_callback(w->o->stable_ctx, w->stable, pt->length);
    if (st) return st;
  }
  return w->o->callback ? w->o->callback(w->o->callback_ctx, pt) : VF_OK;
}

static int barrier_once(vf_flow *flow, const vf_shape *shape, double rate,
                        const vf_pulling_options *o, vf_pulling_path *path,
                        vf_barrier_result *res) {
  vf_barrier_result r;
  memset(&r, 0, sizeof r);
  const double saved = flow->pull_force;
  flow->pull_force = 0.0;
  vf_stationary_options so;
  vf_stationary_options_default(&so);
  so.newton = o->newton;
  so.fd_step = o->fd_step;
  so.jacobian = vf_flow_jacobian;
  double A0, V0;
  int st = vf_dynamics_invariants(shape, 0, &A0, &V0, NULL, NULL, NULL, NULL);
  so.area = o->area > 0.0 ? o->area : A0;
  so.volume = o->volume > 0.0 ? o->volume : V0;
  vf_pulling_options po = *o;
  po.area = so.area;
  po.volume = so.volume;
  po.stop_at_zero_force = 1;
  vf_shape stable = *shape;
  stable_watch watch = {o, &stable, 0};
  po.callback = watch_stable;
  po.callback_ctx = &watch;
  if (!st) st = vf_stationary_solve(vf_flow_velocity, flow, &stable, rate, &so, NULL);
  if (!st) st = vf_pulling_follow(flow, &stable, rate, 0.0, +1, &po, path);
  if (st == STOP_SADDLE) st = VF_OK; /* one point, dmu < 0: below */
  if (st) goto done;
  if (path->count < 1) {
    st = VF_ENOCONV;
    goto done;
  }
  /* A negative stiffness dF/dL at the start: the stationary state reached is
   * the saddle (unstable), not the stable state.  Then the path goes down in L
   * (the holding force is positive between the two states) to the stable
   * state, and the barrier is minus the work there. */
  if (flow->pull_power % 2) /* dF_s/ds = V0^2 dmu/dLambda (F_s = mu V0, s = Lambda/V0) */
    r.stiffness = path->points[0].dmu * po.volume * po.volume;
  if (path->points[0].dmu < 0.0 && flow->pull_power % 2) {
    /* the asymmetry: dF/ds < 0 at the state reached, which is unstable to the
     * asymmetric perturbation itself (past the crossing of its growth rate) */
    r.unstable_start = 1;
    r.stable = stable;
    r.length_stable = path->points[0].length;
    r.weighted_stable = path->points[0].weighted_length;
    r.e_stable = path->points[0].e;
    goto done;
  }
  if (path->points[0].dmu < 0.0) {
    r.started_at_saddle = 1;
    vf_shape saddle0 = stable;
    vf_pulling_options down = po;
    down.callback = o->callback; /* the stable state comes at the end */
    down.callback_ctx = o->callback_ctx;
    down.length_max = 0.0; /* the default lower limit, L_p / 4 */
    down.pole_length_max = 0.0;
    st = vf_pulling_follow(flow, &saddle0, rate, 0.0, -1, &down, path);
    if (st) goto done;
    if (path->count < 2) {
      st = VF_ENOCONV;
      goto done;
    }
    r.saddle = saddle0;
    r.length_saddle = path->points[0].length;
    r.weighted_saddle = path->points[0].weighted_length;
    r.e_saddle = path->points[0].e;
    for (int k = 0; k < path->count; ++k)
      if (k == 0 || path->points[k].force_applied > r.force_max) {
        r.force_max = path->points[k].force_applied;
        r.length_force_max = path->points[k].length;
      }
    if (path->reason != 0) {
      double wmin = 0.0;
      for (int k = 0; k < path->count; ++k) wmin = fmin(wmin, path->points[k].work);
      r.barrier = -wmin; /* the work down from the saddle so far (a lower bound) */
      r.barrier_error = path->work_error;
      goto done;
    }
    vf_shape st_shape = path->last_shape;
    double lp_s, w;
    st = path_end_state(flow, path, rate, &so, &po, &st_shape, &lp_s, &r.length_stable, &w,
                        &r.barrier_error);
    if (st) goto done;
    vf_observables obs;
    st = vf_geometry_observables(&st_shape, 0, &obs);
    if (st) goto done;
    r.barrier = -w;
    r.stable = st_shape;
    r.weighted_stable = lp_s;
    r.e_stable = obs.e;
    r.found = 1;
    if (o->stable_callback) st = o->stable_callback(o->stable_ctx, &r.stable, r.length_stable);
    goto done;
  }
  r.stable = stable;
  r.length_stable = path->points[0].length;
  r.weighted_stable = path->points[0].weighted_length;
  r.e_stable = path->points[0].e;
  double wmax = 0.0;
  for (int k = 0; k < path->count; ++k) {
    if (k == 0 || path->points[k].force_applied > r.force_max) {
      r.force_max = path->points[k].force_applied;
      r.length_force_max = path->points[k].length;
    }
    wmax = fmax(wmax, path->points[k].work);
  }
  if (path->reason != 0) {
    r.barrier = wmax;
    r.barrier_error = path->work_error;
    goto done;
  }
  /* mu returned to 0 between the last two points: the saddle */
  vf_shape saddle = path->last_shape;
  double lp_s;
  st = path_end_state(flow, path, rate, &so, &po, &saddle, &lp_s, &r.length_saddle, &r.barrier,
                      &r.barrier_error);
  if (st) goto done;
  vf_observables obs;
  st = vf_geometry_observables(&saddle, 0, &obs);
  if (st) goto done;
  r.weighted_saddle = lp_s;
  r.e_saddle = obs.e;
  r.saddle = saddle;
  r.found = 1;
done:
  flow->pull_force = saved;
  r.resolution_error = path->resolution_error;
  r.resolution_measured = path->resolution_measured;
  if (!st) *res = r;
  return st;
}

/* Near the fold (or the asymmetry's threshold) the saddle can lie within the
 * path's first few steps.  step_from_work_error holds those steps (its stencil is
 * short), and a path of under five points has no halving estimate: the work was
 * never held to work_tol, and its estimate (path_integrate) is the lower rule's.
 * Then the path runs again from the stable state with its first step cut
 * fourfold, until the estimate is within work_tol of the barrier or the path is
 * long enough for the halving (at most three times).  A run that fails keeps
 * the coarser result. */
#define BARRIER_SHORT_PATH 5

int vf_pulling_barrier(vf_flow *flow, const vf_shape *shape, double rate,
                       const vf_pulling_options *o, vf_pulling_path *path, vf_barrier_result *res) {
  if (!flow || !shape || !o || !path || !res || !isfinite(rate)) return VF_EINVAL;
  int st = barrier_once(flow, shape, rate, o, path, res);
  vf_pulling_options again = *o;
  again.stable_callback = NULL; /* heard of the stable state once already */
  for (int retry = 0; !st && res->found && path->count < BARRIER_SHORT_PATH && retry < 3 &&
                      !(res->barrier_error <= o->work_tol * fabs(res->barrier));
       ++retry) {
    again.continuation.ds *= 0.25;
    vf_pulling_path fine;
    vf_pulling_path_alloc(&fine);
    vf_barrier_result r;
    const vf_shape start = res->stable;
    if (barrier_once(flow, &start, rate, &again, &fine, &r) != VF_OK || !r.found) {
      vf_pulling_path_free(&fine);
      break;
    }
    vf_pulling_path_free(path);
    *path = fine;
    *res = r;
  }
  return st;
}

/* ---- the slender model (pulling.h; paper section 2.1) ---- */

int vf_slender_init(vf_slender_model *m, double area, double volume, double length0, double radius0,
                    double energy0) {
  if (!m || !(area > 0.0) || !(volume > 0.0) || !(length0 > 0.0) || !(radius0 > 0.0) ||
      !isfinite(area) || !isfinite(volume) || !isfinite(length0) || !isfinite(radius0) ||
      !isfinite(energy0))
    return VF_EINVAL;
  const double a = cbrt(3.0 * volume / (4.0 * M_PI));
  const double st = area - 4.0 * M_PI * a * a;
  if (!(st > 1e-12 * area)) return VF_EDOMAIN;
  memset(m, 0, sizeof *m);
  m->area = area;
  m->volume = volume;
  m->length0 = length0;
  m->log_factor = fmax(1.0, log(2.0 * length0 / radius0));
  m->tube_area = st;
  m->stiffness = 8.0 * M_PI * M_PI / st;
  m->energy0 = energy0;
  return VF_OK;
}

int vf_slender_barrier(const vf_slender_model *m, double rate, double *barrier, double *ls,
                       double *lu, double *rate_c) {
  if (!m || !isfinite(rate)) return VF_EINVAL;
  const double k = m->stiffness, L0 = m->length0;
  if (rate_c) *rate_c = k * m->log_factor / (4.0 * M_PI * L0);
  if (!(rate > 0.0)) return VF_EDOMAIN; /* no saddle at rest: F grows without bound */
  const double beta = M_PI * rate / m->log_factor;
  const double disc = k * k - 4.0 * beta * k * L0;
  if (!(disc > 0.0)) return VF_EDOMAIN;
  const double sq = sqrt(disc);
  /* L_s = (k - sq)/(2 beta) without cancellation: 2 k L0 / (k + sq) */
  const double Ls = 2.0 * k * L0 / (k + sq), Lu = (k + sq) / (2.0 * beta);
  const double d = sq / beta;
  if (barrier) *barrier = beta * d * d * d / 3.0;
  if (ls) *ls = Ls;
  if (lu) *lu = Lu;
  return VF_OK;
}

int vf_slender_eval(const vf_slender_model *m, double rate, double L, double *force, double *work) {
  if (!m || !isfinite(rate) || !isfinite(L) || rate < 0.0) return VF_EINVAL;
  const double k = m->stiffness, L0 = m->length0, beta = M_PI * rate / m->log_factor;
  if (force) *force = k * (L - L0) - beta * L * L;
  if (work) {
    double Ls = L0;
    if (rate > 0.0) {
      int st = vf_slender_barrier(m, rate, NULL, &Ls, NULL, NULL);
      if (st) return st;
    }
    /* 2 int_{Ls}^{L} (k (x - L0) - beta x^2) dx */
    const double P = k * (0.5 * L * L - L0 * L) - beta * L * L * L / 3.0;
    const double Q = k * (0.5 * Ls * Ls - L0 * Ls) - beta * Ls * Ls * Ls / 3.0;
    *work = 2.0 * (P - Q);
  }
  return VF_OK;
}
