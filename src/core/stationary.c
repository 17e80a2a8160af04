/* vesiflow: Newton and continuation for stationary shapes (see stationary.h). */
#include "vesiflow/stationary.h"
#include "vesiflow/geometry.h"
#include "vesiflow/grid.h"
#include "vesiflow/status.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void vf_stationary_options_default(vf_stationary_options *o) {
  memset(o, 0, sizeof *o);
  vf_newton_options_default(&o->newton);
  o->newton.tol = 1e-10;
  o->fd_step = 1e-7;
}

void vf_stationary_branch_options_default(vf_stationary_branch_options *o) {
  vf_stationary_options_default(&o->stationary);
  vf_continuation_options_default(&o->continuation);
  o->continuation.newton = o->stationary.newton;
}

typedef struct stat_ctx {
  vf_velocity_fn velocity;
  void *velocity_ctx;
  vf_shape shape, rate_of_change;
  int n;     /* packed shape unknowns */
  int m;     /* constraints: 2 (A, V) or 3 (+ centroid) */
  double area0, volume0;
  double fd_step;
  vf_grid grid;
  vf_geometry geometry;
  double *basis_rho, *basis_z; /* n x nodes: the node displacement of each unknown */
  double *f0, *f1, *gA, *gV, *gC;
  vf_flow_info info;
} stat_ctx;

/* Node displacements of unit changes of each packed unknown. */
static void build_basis(stat_ctx *c) {
  const int nodes = c->grid.n;
  double *y = calloc((size_t)c->n, sizeof *y);
  vf_shape e = c->shape;
  vf_curve cur;
  vf_curve_alloc(&cur, nodes);
  for (int k = 0; k < c->n; ++k) {
    memset(y, 0, (size_t)c->n * sizeof *y);
    y[k] = 1.0;
    vf_dynamics_unpack(y, &e);
    vf_shape_eval(&e, c->grid.tau, nodes, 0, &cur);
    memcpy(c->basis_rho + (size_t)k * nodes, cur.rho[0], (size_t)nodes * sizeof(double));
    memcpy(c->basis_z + (size_t)k * nodes, cur.z[0], (size_t)nodes * sizeof(double));
  }
  vf_curve_free(&cur);
  free(y);
}

/* A, V, centroid moment and their gradients: dA = int H n.dR dS, dV = int n.dR dS,
 * d(int z dV) = int z n.dR dS + int (n_z... ) -- the centroid moment M = int z dV has
 * dM = int z (n.dR) dS for normal displacements plus V dz for a translation; we use
 * the exact first variation dM = int z n.dR dS, valid for any dR. */
static int constraints(stat_ctx *c, const double *y, double *A, double *V, double *M) {
  vf_dynamics_unpack(y, &c->shape);
  int st = vf_geometry_compute(&c->shape, &c->grid, &c->geometry);
  if (st) return st;
  const vf_geometry *g = &c->geometry;
  const int nodes = c->grid.n;
  double mom = 0.0;
  for (int i = 0; i < nodes; ++i)
    mom -= M_PI * c->grid.weight[i] * g->rho[i] * g->rho[i] * g->z[i] * g->z_tau[i];
  *A = g->area;
  *V = g->volume;
  *M = mom;
  for (int k = 0; k < c->n; ++k) {
    double a = 0.0, v = 0.0, m = 0.0;
    const double *br = c->basis_rho + (size_t)k * nodes, *bz = c->basis_z + (size_t)k * nodes;
    for (int i = 0; i < nodes; ++i) {
      const double dn = (g->normal_rho[i] * br[i] + g->normal_z[i] * bz[i]) * g->surface_weight[i];
      a += g->mean_curvature[i] * dn;
      v += dn;
      m += g->z[i] * dn;
    }
    c->gA[k] = a;
    c->gV[k] = v;
    c->gC[k] = m;
  }
  return VF_OK;
}

static int eval_f(stat_ctx *c, const double *y, double rate, double *f) {
  vf_dynamics_unpack(y, &c->shape);
  int st = c->velocity(c->velocity_ctx, &c->shape, rate, &c->rate_of_change, &c->info);
  if (st) return st;
  c->rate_of_change.n_harmonics = c->shape.n_harmonics;
  c->rate_of_change.symmetric = c->shape.symmetric;
  vf_dynamics_pack(&c->rate_of_change, f);
  for (int i = 0; i < c->n; ++i)
    if (!isfinite(f[i])) return VF_ENONFINITE;
  return VF_OK;
}

/* G(x, rate), x = (y, mu). */
static int stat_residual(void *p, const double *x, double rate, double *g) {
  stat_ctx *c = p;
  const int n = c->n;
  int st = eval_f(c, x, rate, g);
  if (st) return st;
  double A, V, M;
  st = constraints(c, x, &A, &V, &M);
  if (st) return st;
  for (int i = 0; i < n; ++i) {
    g[i] += x[n] * c->gA[i] + x[n + 1] * c->gV[i];
    if (c->m == 3) g[i] += x[n + 2] * c->gC[i];
  }
  /* constraints scaled to be O(1) relative quantities */
  g[n] = (A - c->area0) / c->area0;
  g[n + 1] = (V - c->volume0) / c->volume0;
  if (c->m == 3) g[n + 2] = M / (c->volume0 * sqrt(c->area0));
  return VF_OK;
}

static int stat_jacobian(void *p, const double *x, double rate, double *jy, double *jl) {
  stat_ctx *c = p;
  const int n = c->n, nt = n + c->m;
  int st = eval_f(c, x, rate, c->f0);
  if (st) return st;
  double *xx = malloc((size_t)nt * sizeof *xx);
  if (!xx) return VF_ENOMEM;
  memcpy(xx, x, (size_t)nt * sizeof *xx);
  double scale = 0.0;
  for (int i = 0; i < n; ++i) scale = fmax(scale, fabs(x[i]));
  for (int j = 0; j < n && !st; ++j) {
    const double h = c->fd_step * fmax(fabs(x[j]), 1e-3 * scale);
    xx[j] = x[j] + h;
    st = eval_f(c, xx, rate, c->f1);
    xx[j] = x[j];
    for (int i = 0; i < n; ++i) jy[(size_t)i * nt + j] = (c->f1[i] - c->f0[i]) / h;
  }
  if (!st && jl) {
    /* F is affine in the rate: the difference quotient is exact up to round-off */
    const double dr = fmax(1.0, fabs(rate));
    st = eval_f(c, x, rate + dr, c->f1);
    for (int i = 0; i < n && !st; ++i) jl[i] = (c->f1[i] - c->f0[i]) / dr;
    for (int i = n; i < nt; ++i) jl[i] = 0.0;
  }
  double A, V, M;
  if (!st) st = constraints(c, x, &A, &V, &M);
  if (!st) {
    /* multiplier columns and constraint rows; the multiplier terms' dependence on
     * y (mu d(grad A)/dy) is dropped: mu = 0 at a solution, so Newton stays quadratic */
    for (int i = 0; i < n; ++i) {
      jy[(size_t)i * nt + n] = c->gA[i];
      jy[(size_t)i * nt + n + 1] = c->gV[i];
      if (c->m == 3) jy[(size_t)i * nt + n + 2] = c->gC[i];
    }
    for (int j = 0; j < n; ++j) {
      jy[(size_t)n * nt + j] = c->gA[j] / c->area0;
      jy[(size_t)(n + 1) * nt + j] = c->gV[j] / c->volume0;
      if (c->m == 3) jy[(size_t)(n + 2) * nt + j] = c->gC[j] / (c->volume0 * sqrt(c->area0));
    }
    for (int i = n; i < nt; ++i)
      for (int j = n; j < nt; ++j) jy[(size_t)i * nt + j] = 0.0;
  }
  free(xx);
  return st;
}

static void ctx_free(stat_ctx *c) {
  free(c->basis_rho);
  free(c->f0);
  vf_geometry_free(&c->geometry);
  vf_grid_free(&c->grid);
}

static int ctx_init(stat_ctx *c, vf_velocity_fn velocity, void *vctx, const vf_shape *shape,
                    double rate, const vf_stationary_options *o) {
  memset(c, 0, sizeof *c);
  c->velocity = velocity;
  c->velocity_ctx = vctx;
  c->shape = *shape;
  c->rate_of_change = *shape;
  c->n = vf_dynamics_unknowns(shape);
  c->m = (!shape->symmetric && rate == 0.0) ? 3 : 2;
  c->fd_step = o->fd_step > 0.0 ? o->fd_step : 1e-7;
  const int nodes = vf_geometry_default_nodes(shape->n_harmonics);
  int st = vf_grid_create(&c->grid, nodes);
  if (!st) st = vf_geometry_alloc(&c->geometry, nodes);
  if (st) return st;
  c->basis_rho = malloc(2 * (size_t)c->n * nodes * sizeof(double));
  c->f0 = malloc(5 * (size_t)(c->n + 3) * sizeof(double));
  if (!c->basis_rho || !c->f0) return VF_ENOMEM;
  c->basis_z = c->basis_rho + (size_t)c->n * nodes;
  c->f1 = c->f0 + c->n + 3;
  c->gA = c->f1 + c->n + 3;
  c->gV = c->gA + c->n + 3;
  c->gC = c->gV + c->n + 3;
  build_basis(c);
  st = vf_geometry_compute(shape, &c->grid, &c->geometry);
  if (st) return st;
  c->area0 = o->area > 0.0 ? o->area : c->geometry.area;
  c->volume0 = o->volume > 0.0 ? o->volume : c->geometry.volume;
  return VF_OK;
}

int vf_stationary_solve(vf_velocity_fn velocity, void *vctx, vf_shape *shape, double rate,
                        const vf_stationary_options *o, vf_stationary_report *rep) {
  if (!velocity || !shape || !o || !isfinite(rate)) return VF_EINVAL;
  stat_ctx c;
  int st = ctx_init(&c, velocity, vctx, shape, rate, o);
  double *x = NULL;
  vf_stationary_report r;
  memset(&r, 0, sizeof r);
  if (st) goto done;
  const int nt = c.n + c.m;
  x = calloc((size_t)nt, sizeof *x);
  if (!x) {
    st = VF_ENOMEM;
    goto done;
  }
  vf_dynamics_pack(shape, x);
  vf_residual_system sys = {nt, stat_residual, stat_jacobian, &c};
  st = vf_newton_solve(&sys, rate, x, &o->newton, &r.newton);
  if (!st) {
    vf_shape s = *shape;
    vf_dynamics_unpack(x, &s);
    vf_shape tmp = s;
    st = velocity(vctx, &s, rate, &tmp, &c.info);
    if (!st) {
      r.max_normal_velocity = c.info.max_normal_velocity;
      for (int k = 0; k < c.m; ++k) r.multipliers[k] = x[c.n + k];
      *shape = s;
    }
  }
done:
  if (rep) *rep = r;
  free(x);
  ctx_free(&c);
  return st;
}

typedef struct branch_relay {
  stat_ctx *c;
  vf_stationary_callback callback;
  void *ctx;
} branch_relay;

static int relay_point(void *p, const vf_branch_point *bp) {
  branch_relay *r = p;
  if (!r->callback) return VF_OK;
  vf_shape s = r->c->shape;
  vf_dynamics_unpack(bp->y, &s);
  vf_stationary_point sp = {bp->lambda, &s, bp->tangent[r->c->n + r->c->m], bp->is_fold};
  return r->callback(r->ctx, &sp);
}

int vf_stationary_continue(vf_velocity_fn velocity, void *vctx, vf_shape *shape, double *rate,
                           const vf_stationary_branch_options *o, vf_stationary_callback cb,
                           void *cb_ctx, vf_continuation_report *report) {
  if (!velocity || !shape || !rate || !o || !isfinite(*rate)) return VF_EINVAL;
  stat_ctx c;
  int st = ctx_init(&c, velocity, vctx, shape, *rate, &o->stationary);
  double *x = NULL;
  if (st) goto done;
  c.m = shape->symmetric ? 2 : 3; /* the centroid is pinned along a whole branch */
  const int nt = c.n + c.m;
  x = calloc((size_t)nt, sizeof *x);
  if (!x) {
    st = VF_ENOMEM;
    goto done;
  }
  vf_dynamics_pack(shape, x);
  vf_residual_system sys = {nt, stat_residual, stat_jacobian, &c};
  branch_relay relay = {&c, cb, cb_ctx};
  double lambda = *rate;
  const int direction = o->continuation.lambda_end >= *rate ? +1 : -1;
  st = vf_continuation_run(&sys, x, &lambda, direction, &o->continuation, relay_point, &relay,
                           report);
  vf_shape s = *shape;
  vf_dynamics_unpack(x, &s);
  *shape = s;
  *rate = lambda;
done:
  free(x);
  ctx_free(&c);
  return st;
}
