/* vesiflow: Newton and continuation for stationary shapes (see stationary.h). */
#include "vesiflow/stationary.h"
#include "gsl_guard_impl.h"
#include "vesiflow/resolution.h"
#include "vesiflow/status.h"

#include <gsl/gsl_linalg.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void vf_stationary_options_default(vf_stationary_options *o) {
  memset(o, 0, sizeof *o);
  vf_newton_options_default(&o->newton);
  o->newton.tol = 1e-10;
  o->fd_step = 1e-5;
}

void vf_stationary_branch_options_default(vf_stationary_branch_options *o) {
  vf_stationary_options_default(&o->stationary);
  vf_continuation_options_default(&o->continuation);
  o->continuation.newton = o->stationary.newton;
  o->refine_tail = 0.0;
  o->max_harmonics = 0;
  o->restart = NULL;
  o->restart_ctx = NULL;
  o->restart_wanted = NULL;
  o->direction = 0;
}

typedef struct stat_ctx {
  vf_velocity_fn velocity;
  void *velocity_ctx;
  vf_shape shape;
  int n; /* packed shape unknowns */
  int m; /* constraints: 2 (A, V) or 3 (+ centroid) */
  double area0, volume0;
  double fd_step;
  vf_jacobian_fn jacobian;
  double *f0, *f1, *gA, *gV, *gM, *jac;
  vf_flow_info info;
  vf_dynamics_invariants_work invariants; /* the constraints' grid, kept between residuals */
} stat_ctx;

static int eval_f(stat_ctx *c, const double *y, double rate, double *f) {
  return vf_dynamics_rate(c->velocity, c->velocity_ctx, y, rate, &c->shape, f, &c->info);
}

/* Constraint values (relative) and gradients at the packed unknowns y. */
static int constraints(stat_ctx *c, const double *y, double *cv) {
  vf_dynamics_unpack(y, &c->shape);
  double A, V, M;
  int st = vf_dynamics_invariants_kept(&c->invariants, &c->shape, &A, &V, &M, c->gA, c->gV, c->gM);
  if (st) return st;
  cv[0] = (A - c->area0) / c->area0;
  cv[1] = (V - c->volume0) / c->volume0;
  cv[2] = M / (c->volume0 * sqrt(c->area0));
  return VF_OK;
}

/* G(x, rate), x = (y, mu). */
static int stat_residual(void *p, const double *x, double rate, double *g) {
  stat_ctx *c = p;
  const int n = c->n;
  int st = eval_f(c, x, rate, g);
  if (st) return st;
  double cv[3];
  st = constraints(c, x, cv);
  if (st) return st;
  for (int i = 0; i < n; ++i) {
    g[i] += x[n] * c->gA[i] + x[n + 1] * c->gV[i];
    if (c->m == 3) g[i] += x[n + 2] * c->gM[i];
  }
  for (int k = 0; k < c->m; ++k) g[n + k] = cv[k];
  return VF_OK;
}

static int stat_jacobian(void *p, const double *x, double rate, double *jy, double *jl) {
  stat_ctx *c = p;
  const int n = c->n, nt = n + c->m;
  vf_dynamics_unpack(x, &c->shape);
  vf_shape at = c->shape;
  int st = c->jacobian ? c->jacobian(c->velocity_ctx, &at, rate, c->fd_step, c->f0, c->jac)
                       : vf_dynamics_jacobian(c->velocity, c->velocity_ctx, &at, rate, c->fd_step,
                                              c->f0, c->jac);
  if (st) return st;
  for (int i = 0; i < n; ++i)
    memcpy(jy + (size_t)i * nt, c->jac + (size_t)i * n, (size_t)n * sizeof(double));
  if (jl) {
    /* F is affine in the rate: the difference quotient is exact up to round-off */
    const double dr = fmax(1.0, fabs(rate));
    st = eval_f(c, x, rate + dr, c->f1);
    if (st) return st;
    for (int i = 0; i < n; ++i) jl[i] = (c->f1[i] - c->f0[i]) / dr;
    for (int i = n; i < nt; ++i) jl[i] = 0.0;
  }
  double cv[3];
  st = constraints(c, x, cv);
  if (st) return st;
  /* Multiplier columns and constraint rows.  The terms mu d(grad A)/dy are
   * dropped: mu = 0 at a solution, so Newton stays quadratic. */
  const double scale[3] = {1.0 / c->area0, 1.0 / c->volume0, 1.0 / (c->volume0 * sqrt(c->area0))};
  const double *grads[3] = {c->gA, c->gV, c->gM};
  for (int k = 0; k < c->m; ++k) {
    for (int i = 0; i < n; ++i) jy[(size_t)i * nt + n + k] = grads[k][i];
    for (int j = 0; j < n; ++j) jy[(size_t)(n + k) * nt + j] = grads[k][j] * scale[k];
    for (int j = n; j < nt; ++j) jy[(size_t)(n + k) * nt + j] = 0.0;
  }
  return VF_OK;
}

static void ctx_free(stat_ctx *c) {
  free(c->f0);
  c->f0 = NULL;
  vf_dynamics_invariants_work_free(&c->invariants);
}

static int ctx_init(stat_ctx *c, vf_velocity_fn velocity, void *vctx, const vf_shape *shape,
                    double rate, const vf_stationary_options *o) {
  memset(c, 0, sizeof *c);
  c->velocity = velocity;
  c->velocity_ctx = vctx;
  c->shape = *shape;
  c->n = vf_dynamics_unknowns(shape);
  c->m = (!shape->symmetric && rate == 0.0) ? 3 : 2;
  c->fd_step = o->fd_step > 0.0 ? o->fd_step : 1e-5;
  c->jacobian = o->jacobian;
  const size_t n3 = (size_t)c->n + 3;
  c->f0 = malloc((5 * n3 + (size_t)c->n * c->n) * sizeof(double));
  if (!c->f0) return VF_ENOMEM;
  c->f1 = c->f0 + n3;
  c->gA = c->f1 + n3;
  c->gV = c->gA + n3;
  c->gM = c->gV + n3;
  c->jac = c->gM + n3;
  double A, V;
  int st = vf_dynamics_invariants(shape, 0, &A, &V, NULL, NULL, NULL, NULL);
  if (st) return st;
  c->area0 = o->area > 0.0 ? o->area : A;
  c->volume0 = o->volume > 0.0 ? o->volume : V;
  return VF_OK;
}

/* The unknowns x = (packed shape, multipliers = 0) of a start shape. */
static int packed_start(const stat_ctx *c, const vf_shape *shape, double **x) {
  *x = calloc((size_t)(c->n + c->m), sizeof **x);
  if (!*x) return VF_ENOMEM;
  vf_dynamics_pack(shape, *x);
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
  if (!st) st = packed_start(&c, shape, &x);
  if (st) goto done;
  vf_residual_system sys = {c.n + c.m, stat_residual, stat_jacobian, &c};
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

/* The stationary states at a fixed half-length L = (z(0) - z(1)) / 2 =
 * 2 sum_{j odd} Z_j (the poles' distance, linear in the coefficients), the rate
 * free: unknowns X = (x, rate), G_L(X) = [G(x, rate); (L(x) - L*) / L*].  L is a
 * regular parameter through a fold of the rate, so Newton converges there from a
 * shape resampled from another N, where at a fixed rate near the fold it may not. */
typedef struct length_ctx {
  stat_ctx *c;
  double length;
  double *grad; /* dL/dx, n + m */
  double *jy, *jl;
} length_ctx;

static int length_residual(void *p, const double *X, double unused, double *g) {
  (void)unused;
  length_ctx *l = p;
  const int nt = l->c->n + l->c->m;
  int st = stat_residual(l->c, X, X[nt], g);
  if (st) return st;
  double L = 0.0;
  for (int i = 0; i < nt; ++i) L += l->grad[i] * X[i];
  g[nt] = (L - l->length) / l->length;
  return VF_OK;
}

static int length_jacobian(void *p, const double *X, double unused, double *J, double *jl) {
  (void)unused;
  length_ctx *l = p;
  const int nt = l->c->n + l->c->m, m = nt + 1;
  int st = stat_jacobian(l->c, X, X[nt], l->jy, l->jl);
  if (st) return st;
  for (int i = 0; i < nt; ++i) {
    memcpy(J + (size_t)i * m, l->jy + (size_t)i * nt, (size_t)nt * sizeof *J);
    J[(size_t)i * m + nt] = l->jl[i];
  }
  for (int j = 0; j < nt; ++j) J[(size_t)nt * m + j] = l->grad[j] / l->length;
  J[(size_t)nt * m + nt] = 0.0;
  if (jl)
    for (int i = 0; i < m; ++i) jl[i] = 0.0;
  return VF_OK;
}

/* The length walk of vf_stationary_fold: unknowns X = (x, rate) in m = nt + 1. */
typedef struct length_walk {
  length_ctx l;
  int nt, m;
  double *X, *J, *t; /* the point, G_L's Jacobian there, d X / d L* */
  gsl_permutation *perm;
} length_walk;

static void walk_free(length_walk *w) {
  free(w->l.jy);
  if (w->perm) gsl_permutation_free(w->perm);
}

static int walk_init(length_walk *w, stat_ctx *c, const double *x, double rate) {
  memset(w, 0, sizeof *w);
  w->l.c = c;
  w->nt = c->n + c->m;
  w->m = w->nt + 1;
  const size_t nt = (size_t)w->nt, m = (size_t)w->m;
  double *work = malloc((nt * nt + m * m + 5 * m) * sizeof *work);
  w->perm = gsl_permutation_alloc(m);
  if (!work || !w->perm) {
    free(work);
    w->l.jy = NULL;
    walk_free(w);
    return VF_ENOMEM;
  }
  w->l.jy = work;
  w->l.jl = w->l.jy + nt * nt;
  w->l.grad = w->l.jl + m;
  w->X = w->l.grad + m;
  w->t = w->X + m;
  w->J = w->t + m;
  vf_shape code = c->shape; /* dL/dZ_j = 2 for odd j, packed */
  memset(code.rho, 0, sizeof code.rho);
  memset(code.z, 0, sizeof code.z);
  for (int j = 1; j <= code.n_harmonics; j += 2) code.z[j] = 2.0;
  for (size_t i = 0; i < m; ++i) w->l.grad[i] = 0.0;
  vf_dynamics_pack(&code, w->l.grad);
  memcpy(w->X, x, nt * sizeof *w->X);
  w->X[nt] = rate;
  return VF_OK;
}

static double walk_length(const length_walk *w, const double *X) {
  double L = 0.0;
  for (int i = 0; i < w->nt; ++i) L += w->l.grad[i] * X[i];
  return L;
}

/* Newton at the half-length `length` from w->X (chord steps), then the tangent
 * d X / d L* at the solution from G_L's Jacobian there: its rate entry is the
 * slope d rate / d L of the branch, zero at the fold. */
static int walk_solve(length_walk *w, double length, const vf_newton_options *no, double *slope) {
  w->l.length = length;
  vf_residual_system sys = {w->m, length_residual, length_jacobian, &w->l};
  vf_newton_report nr;
  int st = vf_newton_solve(&sys, 0.0, w->X, no, &nr);
  if (!st) st = length_jacobian(&w->l, w->X, 0.0, w->J, NULL);
  if (st) return st;
  gsl_matrix_view A = gsl_matrix_view_array(w->J, (size_t)w->m, (size_t)w->m);
  gsl_vector_view T = gsl_vector_view_array(w->t, (size_t)w->m);
  int sign;
  if (gsl_linalg_LU_decomp(&A.matrix, w->perm, &sign)) return VF_ESINGULAR;
  const int pivots = vf__lu_pivots_check(&A.matrix);
  if (pivots) return pivots;
  for (int i = 0; i < w->m; ++i) w->t[i] = 0.0;
  w->t[w->nt] = 1.0 / length; /* d(row L)/dL* = -1/L*, moved to the right */
  if (gsl_linalg_LU_svx(&A.matrix, w->perm, &T.vector)) return VF_ESINGULAR;
  *slope = w->t[w->nt];
  return isfinite(*slope) ? VF_OK : VF_ENONFINITE;
}

/* The problem of a branch (the centroid pinned in the general space) from `shape` at
 * rate, with its length walk; the caller frees c, w and *x whatever the status. */
static int walk_setup(stat_ctx *c, length_walk *w, double **x, vf_velocity_fn velocity, void *vctx,
                      const vf_shape *shape, double rate, const vf_stationary_options *o) {
  memset(w, 0, sizeof *w);
  *x = NULL;
  int st = ctx_init(c, velocity, vctx, shape, rate, o);
  c->m = shape->symmetric ? 2 : 3;
  if (!st) st = packed_start(c, shape, x);
  if (!st) st = walk_init(w, c, *x, rate);
  return st;
}

/* The walk's point into shape and *rate (unchanged on failure), with max |v.n| there. */
static int walk_result(const length_walk *w, stat_ctx *c, vf_shape *shape, double *rate,
                       double *max_normal_velocity) {
  vf_shape s = *shape;
  vf_dynamics_unpack(w->X, &s);
  vf_shape tmp = s;
  const int st = c->velocity(c->velocity_ctx, &s, w->X[w->nt], &tmp, &c->info);
  if (st) return st;
  *max_normal_velocity = c->info.max_normal_velocity;
  *shape = s;
  *rate = w->X[w->nt];
  return VF_OK;
}

/* One step of a length walk from the point in w (its tangent in w->t): the predictor
 * along the tangent to L + *step and Newton there, the step halved while Newton fails
 * (max_halvings times at most; a long predictor on a thin tube leaves the chord's
 * basin).  On success w holds the new point, *step the step taken and *slope its
 * d rate / d L; `good` is scratch (2 m), *solves counts the Newton solves. */
static int walk_step(length_walk *w, double *good, double L, double *step, int max_halvings,
                     const vf_newton_options *no, double *slope, int *solves) {
  memcpy(good, w->X, (size_t)w->m * sizeof *good);
  memcpy(good + w->m, w->t, (size_t)w->m * sizeof *good);
  for (int tries = 0;; ++tries) {
    for (int i = 0; i < w->m; ++i) w->X[i] = good[i] + *step * good[w->m + i];
    const int st = walk_solve(w, L + *step, no, slope);
    ++*solves;
    if (!st || st == VF_ECANCELLED || tries >= max_halvings) return st;
    *step *= 0.5;
    memcpy(w->t, good + w->m, (size_t)w->m * sizeof *w->t);
  }
}

int vf_stationary_solve_length(vf_velocity_fn velocity, void *vctx, vf_shape *shape, double *rate,
                               double length, const vf_stationary_options *o,
                               vf_stationary_report *rep) {
  if (!velocity || !shape || !rate || !o || !isfinite(*rate) || !(length > 0.0)) return VF_EINVAL;
  stat_ctx c;
  length_walk w;
  double *x;
  vf_stationary_report r;
  memset(&r, 0, sizeof r);
  int st = walk_setup(&c, &w, &x, velocity, vctx, shape, *rate, o);
  if (!st) {
    w.l.length = length;
    vf_residual_system sys = {w.m, length_residual, length_jacobian, &w.l};
    st = vf_newton_solve(&sys, 0.0, w.X, &o->newton, &r.newton);
  }
  if (!st) st = walk_result(&w, &c, shape, rate, &r.max_normal_velocity);
  if (!st)
    for (int k = 0; k < c.m; ++k) r.multipliers[k] = w.X[c.n + k];
  if (rep) *rep = r;
  walk_free(&w);
  free(x);
  ctx_free(&c);
  return st;
}

int vf_stationary_walk_length(vf_velocity_fn velocity, void *vctx, vf_shape *shape, double *rate,
                              double length, const vf_stationary_options *o,
                              vf_stationary_walk_report *rep) {
  if (!velocity || !shape || !rate || !o || !isfinite(*rate) || !(length > 0.0)) return VF_EINVAL;
  stat_ctx c;
  length_walk w;
  double *x, *good = NULL;
  vf_stationary_walk_report r;
  memset(&r, 0, sizeof r);
  r.reached_length = NAN;
  r.reached_rate = NAN;
  int st = walk_setup(&c, &w, &x, velocity, vctx, shape, *rate, o);
  if (!st) {
    good = malloc(2 * (size_t)w.m * sizeof *good);
    if (!good) st = VF_ENOMEM;
  }
  vf_newton_options no = o->newton;
  no.chord = 1; /* every start is a predictor near the solution */
  double L = st ? 0.0 : walk_length(&w, w.X), slope = 0.0;
  const double L0 = L;
  if (!st) st = L > 0.0 ? walk_solve(&w, L, &no, &slope) : VF_EDOMAIN;
  r.length_steps = 1;
  if (!st) r.reached_length = L, r.reached_rate = w.X[w.nt];
  const double r_start = r.reached_rate;
  while (!st && fabs(length - L) > 1e-12 * length) {
    double step = copysign(fmin(0.02 * L0, fabs(length - L)), length - L), s_new;
    const double r_prev = r.reached_rate;
    st = walk_step(&w, good, L, &step, 5, &no, &s_new, &r.length_steps);
    if (st) break;
    /* a rate of the other sign far from the start's: the branch passed through
     * rate = infinity (its L has a limit there, v > v_c), onto the states of the
     * opposite flow, which are not this branch's: the walk ends */
    const double r_new = w.X[w.nt];
    if (r_prev != 0.0 && r_prev * r_new < 0.0 && fabs(r_prev) > 100.0 * fabs(r_start)) {
      st = VF_EDOMAIN;
      break;
    }
    if (!isfinite(r_new)) {
      st = VF_ENONFINITE;
      break;
    }
    L += step;
    slope = s_new;
    r.reached_length = L, r.reached_rate = r_new;
  }
  (void)slope;
  if (!st) st = walk_result(&w, &c, shape, rate, &r.max_normal_velocity);
  if (rep) *rep = r;
  free(good);
  walk_free(&w);
  free(x);
  ctx_free(&c);
  return st;
}

/* The fold's Newton (vf_fold_solve on the problem of c) from the walk's point, bordered
 * by its tangent, to tol in the rate, with at most max_iterations (0: the Newton
 * options').  On success, and when the fold lies within max_shift of the point in L,
 * the fold becomes the walk's point; otherwise the point is kept and the status is the
 * solve's, or VF_ENOCONV for a fold too far.  x is scratch (nt entries). */
static int walk_fold_newton(length_walk *w, stat_ctx *c, const vf_stationary_options *o, double tol,
                            int max_iterations, double max_shift, double *x,
                            vf_fold_report *report) {
  const int nt = w->nt;
  double lam = w->X[nt];
  memcpy(x, w->X, (size_t)nt * sizeof *x);
  vf_residual_system sys = {nt, stat_residual, stat_jacobian, c};
  vf_fold_options fo;
  vf_fold_options_default(&fo);
  fo.newton = o->newton;
  if (max_iterations > 0) fo.newton.max_iterations = max_iterations;
  fo.lambda_tol = tol;
  const int st = vf_fold_solve(&sys, x, &lam, w->t, NULL, &fo, report);
  if (st) return st;
  if (!(fabs(walk_length(w, x) - walk_length(w, w->X)) <= max_shift)) return VF_ENOCONV;
  w->X[nt] = lam;
  memcpy(w->X, x, (size_t)nt * sizeof *x);
  return VF_OK;
}

int vf_stationary_fold(vf_velocity_fn velocity, void *vctx, vf_shape *shape, double *rate,
                       const vf_stationary_options *o, double rate_tol,
                       vf_stationary_fold_report *rep) {
  if (!velocity || !shape || !rate || !o || !isfinite(*rate)) return VF_EINVAL;
  stat_ctx c;
  length_walk w;
  double *x;
  vf_stationary_fold_report r;
  memset(&r, 0, sizeof r);
  int st = walk_setup(&c, &w, &x, velocity, vctx, shape, *rate, o);
  double *good = st ? NULL : malloc(2 * (size_t)w.m * sizeof *good);
  if (!st && !good) st = VF_ENOMEM;
  if (st) goto done;
  const int nt = w.nt;
  const double tol = rate_tol > 0.0 ? rate_tol : 1e-10;
  vf_newton_options no = o->newton;
  no.chord = 1; /* every start is a predictor near the solution */
  /* The walk: the fold is the largest rate along the branch, where the slope
   * s(L) = d rate / d L of the fixed-length states vanishes; L is a regular parameter
   * there.  Secant steps on s(L), each start predicted along the tangent, at most 2 %
   * of L at a time; the fold's own Newton (vf_fold_solve) finishes from within 0.2 %
   * of L, where it converges quadratically. */
  double L = walk_length(&w, w.X), slope = 0.0, L_prev = NAN, s_prev = NAN;
  const double L0 = L;
  st = L > 0.0 ? walk_solve(&w, L, &no, &slope) : VF_EDOMAIN;
  r.length_steps = 1;
  /* A start at a fold already (the fold at a lower N, resampled, moves by far less than
   * the walk's 0.2 % of L as N is raised): the fold's Newton at once, from the start, kept
   * when it ends within 0.2 % of L of it, where the walk would hand over to the same
   * Newton; otherwise the walk from the start.  A few iterations decide: within that
   * distance the Newton converges quadratically. */
  int direct = 0;
  if (!st) {
    const int fs = walk_fold_newton(&w, &c, o, tol, 6, 2e-3 * L0, x, &r.fold);
    if (fs == VF_ECANCELLED) st = fs;
    direct = fs == VF_OK;
  }
  double dL = 0.0;
  for (int it = 0; !st && !direct; ++it) {
    if (it >= 40) {
      st = VF_ENOCONV;
      break;
    }
    double step;
    const double secant = isfinite(s_prev) ? (slope - s_prev) / (L - L_prev) : NAN;
    if (isfinite(secant) && secant < 0.0)
      step = -slope / secant;
    else /* not yet where the slope falls: towards larger rates, growing */
      step = (slope > 0.0 ? 1.0 : -1.0) * (dL != 0.0 ? 2.0 * fabs(dL) : 0.01 * L0);
    if (fabs(step) > 0.02 * L0) step = copysign(0.02 * L0, step);
    /* near enough: the fold's Newton from here */
    if (fabs(step) <= 2e-3 * L0) {
      if (walk_fold_newton(&w, &c, o, tol, 0, INFINITY, x, &r.fold) == VF_OK) break;
      /* or on by secant steps until the rate settles */
      if (fabs(step * slope) <= tol * fabs(w.X[nt])) break;
    }
    /* predictor along the tangent, halved while Newton fails from it */
    double s_new;
    st = walk_step(&w, good, L, &step, 4, &no, &s_new, &r.length_steps);
    if (!st) {
      L_prev = L;
      s_prev = slope;
      L += step;
      slope = s_new;
      dL = step;
    }
  }
  if (!st) st = walk_result(&w, &c, shape, rate, &r.max_normal_velocity);
done:
  if (rep) *rep = r;
  free(good);
  walk_free(&w);
  free(x);
  ctx_free(&c);
  return st;
}

struct branch_relay;
static int relay_callback(struct branch_relay *r, const vf_branch_point *bp, const vf_shape *shape);

/* Private stop code of the relay: raise N and go on (not a vf_status value). */
enum { STOP_REFINE = 1100 };

typedef struct branch_relay {
  stat_ctx *c;
  vf_stationary_callback callback;
  void *ctx;
  double refine_tail;
  int max_harmonics;
  int skip_start; /* the refined restart's first point is the last one again */
  int (*restart_wanted)(void *ctx, const vf_shape *shape);
  void *restart_ctx;
  int segment_points; /* points of the current segment passed on */
  int same_harmonics; /* the restart asked for keeps N (restart_wanted) */
  vf_shape refined;   /* the point to refine, with its rate and tangent direction */
  double refined_rate;
  int refined_direction;
  /* the last RECENT regular points (ring), for a restart further back when Newton
   * at the refined point's fixed rate fails (next to a fold its basin is narrow,
   * and at the new N the fold may have moved below that rate) */
#define RECENT 6
  vf_shape recent[RECENT];
  double recent_rate[RECENT];
  int recent_direction[RECENT];
  int n_recent;
} branch_relay;

static int relay_point(void *p, const vf_branch_point *bp) {
  branch_relay *r = p;
  if (r->skip_start) {
    r->skip_start = 0;
    return VF_OK;
  }
  vf_shape s = r->c->shape;
  vf_dynamics_unpack(bp->y, &s);
  if (!bp->is_fold) {
    const int k = r->n_recent++ % RECENT;
    r->recent[k] = s;
    r->recent_rate[k] = bp->lambda;
    r->recent_direction[k] = bp->tangent[r->c->n + r->c->m] >= 0.0 ? +1 : -1;
  }
  r->segment_points++;
  const int raise = r->refine_tail > 0.0 && !bp->is_fold && s.n_harmonics < r->max_harmonics &&
                    vf_dynamics_tail(&s, 0.2) > r->refine_tail;
  const int regauge = !raise && r->refine_tail > 0.0 && r->restart_wanted && !bp->is_fold &&
                      r->segment_points > 1 && r->restart_wanted(r->restart_ctx, &s);
  if (raise || regauge) {
    int st = r->callback ? relay_callback(r, bp, &s) : VF_OK;
    if (st) return st;
    r->same_harmonics = regauge;
    r->refined = s;
    r->refined_rate = bp->lambda;
    r->refined_direction = bp->tangent[r->c->n + r->c->m] >= 0.0 ? +1 : -1;
    return STOP_REFINE;
  }
  return r->callback ? relay_callback(r, bp, &s) : VF_OK;
}

static int relay_callback(branch_relay *r, const vf_branch_point *bp, const vf_shape *shape) {
  vf_shape s = *shape;
  vf_stationary_point sp = {bp->lambda, &s, bp->tangent[r->c->n + r->c->m], bp->is_fold, NULL};
  if (bp->jacobian) { /* the F block of G_y */
    const int n = r->c->n, nt = n + r->c->m;
    for (int i = 0; i < n; ++i)
      memcpy(r->c->jac + (size_t)i * n, bp->jacobian + (size_t)i * nt, (size_t)n * sizeof(double));
    sp.jacobian = r->c->jac;
  }
  return r->callback(r->ctx, &sp);
}

int vf_stationary_continue(vf_velocity_fn velocity, void *vctx, vf_shape *shape, double *rate,
                           const vf_stationary_branch_options *o, vf_stationary_callback cb,
                           void *cb_ctx, vf_continuation_report *report) {
  if (!velocity || !shape || !rate || !o || !isfinite(*rate)) return VF_EINVAL;
  stat_ctx c;
  int st = ctx_init(&c, velocity, vctx, shape, *rate, &o->stationary);
  double *x = NULL;
  c.m = shape->symmetric ? 2 : 3; /* the centroid is pinned along a whole branch */
  if (!st) st = packed_start(&c, shape, &x);
  if (st) goto done;
  vf_residual_system sys = {c.n + c.m, stat_residual, stat_jacobian, &c};
  branch_relay relay = {.c = &c,
                        .callback = cb,
                        .ctx = cb_ctx,
                        .refine_tail = o->refine_tail,
                        .restart_wanted = o->restart ? o->restart_wanted : NULL,
                        .restart_ctx = o->restart_ctx,
                        .max_harmonics =
                            o->max_harmonics > 0 ? o->max_harmonics : VF_MAX_HARMONICS};
  double lambda = *rate;
  int direction =
      o->direction ? (o->direction > 0 ? +1 : -1) : (o->continuation.lambda_end >= *rate ? +1 : -1);
  vf_continuation_options co = o->continuation;
  vf_continuation_report total, seg;
  memset(&total, 0, sizeof total);
  int restarted = 0, back = 0, n_refined = 0, n_ring = 0, ring_newest = 0;
  for (;;) {
    st = vf_continuation_run(&sys, x, &lambda, direction, &co, relay_point, &relay, &seg);
    /* the segments add up (a restart's first point is the previous segment's last) */
    const int skipped = total.points > 0 && seg.points > 0;
    for (int k = 0; k < seg.folds; ++k)
      if (total.folds + k < 8) total.fold_lambda[total.folds + k] = seg.fold_lambda[k];
    total.folds += seg.folds;
    total.points += seg.points - skipped;
    total.jacobians += seg.jacobians;
    total.lambda_last = seg.lambda_last;
    total.reason = seg.reason;
    if (st != STOP_REFINE && !(restarted && seg.points == 0 && back < 3 && st != VF_ECANCELLED))
      break;
    /* restart from the point to refine at the raised N; when Newton failed there at its rate
     * (seg.points == 0), from a point 2, then 4 steps further back at the coarse N */
    if (st == STOP_REFINE) {
      back = 0;
      /* N raised to where the tail is predicted at a tenth of refine_tail (the tube
       * goes on thinning), not by a fixed half: the cost of a point grows like N^3 */
      n_refined = relay.refined.n_harmonics;
      if (!relay.same_harmonics && vf_resolution_predict(&relay.refined, 0.1 * relay.refine_tail,
                                                         relay.max_harmonics, &n_refined) != VF_OK)
        n_refined = (3 * relay.refined.n_harmonics + 1) / 2;
      if (n_refined > relay.max_harmonics) n_refined = relay.max_harmonics;
      /* the ring keeps this N's points until the next segment records its own */
      n_ring = relay.n_recent < RECENT ? relay.n_recent : RECENT;
      ring_newest = (relay.n_recent - 1) % RECENT;
      relay.n_recent = 0;
    } else {
      back += 1;
      if (2 * back >= n_ring) break; /* no point that far back: keep the failure */
    }
    vf_shape s2 = relay.refined;
    double rate2 = relay.refined_rate;
    int direction2 = relay.refined_direction;
    if (back > 0) {
      const int k = (ring_newest - 2 * back + 2 * RECENT) % RECENT;
      s2 = relay.recent[k];
      rate2 = relay.recent_rate[k];
      direction2 = relay.recent_direction[k];
    }
    st = vf_shape_resample(&s2, n_refined);
    if (!st && o->restart) st = o->restart(o->restart_ctx, &s2);
    if (st) break;
    vf_stationary_options so = o->stationary;
    so.area = c.area0;
    so.volume = c.volume0;
    const int m = c.m;
    ctx_free(&c);
    free(x);
    x = NULL;
    st = ctx_init(&c, velocity, vctx, &s2, rate2, &so);
    c.m = m;
    if (!st) st = packed_start(&c, &s2, &x);
    if (st) break;
    sys.n = c.n + c.m;
    lambda = rate2;
    direction = direction2;
    relay.skip_start = 1;
    relay.segment_points = 0;
    restarted = 1;
    if (co.max_points > 0) co.max_points = o->continuation.max_points - total.points + 1;
    if (o->continuation.stop_after_folds > 0)
      co.stop_after_folds = o->continuation.stop_after_folds - total.folds;
    if (co.max_points < 2 || (o->continuation.stop_after_folds > 0 && co.stop_after_folds < 1))
      break;
  }
  if (report) *report = total;
  if (x) { /* the last point reached (a failed restart keeps the input) */
    vf_shape s = c.shape;
    vf_dynamics_unpack(x, &s);
    *shape = s;
    *rate = lambda;
  }
done:
  free(x);
  ctx_free(&c);
  return st;
}

/* Half the pole-to-pole distance, (Z(0) - Z(1)) / 2 = 2 sum_{j odd} Z_j (shape.h series):
 * enough to tell along which branch the length moves. */
static double pole_half_length(const vf_shape *s) {
  double L = 0.0;
  for (int j = 1; j <= s->n_harmonics; j += 2) L += 2.0 * s->z[j];
  return L;
}

int vf_stationary_branch_to(vf_velocity_fn velocity, void *vctx, vf_shape *shape, double from,
                            double to, const vf_stationary_branch_options *options,
                            int stop_at_fold, double *fold_rate) {
  if (!velocity || !shape || !options || !isfinite(from) || !isfinite(to) || from == to)
    return VF_EINVAL;
  vf_stationary_branch_options o = *options;
  o.continuation.lambda_end = to;
  o.continuation.stop_after_folds = 0;
  o.direction = 0;
  o.continuation.max_points = 2; /* the first step: which branch */
  vf_shape s = *shape;
  double rate = from;
  vf_continuation_report rep;
  const double L0 = pole_half_length(&s);
  int st = vf_stationary_continue(velocity, vctx, &s, &rate, &o, NULL, NULL, &rep);
  if (st) return st;
  const double L1 = pole_half_length(&s);
  if (rep.reason != 0) { /* not there yet */
    o.continuation.max_points =
        options->continuation.max_points > 2 ? options->continuation.max_points : 1000;
    if (stop_at_fold)
      o.continuation.stop_after_folds = 1;
    else if ((L1 - L0) * (rate - from) < 0.0 && to < rate)
      o.direction = +1; /* on the unstable branch: back through the fold */
    st = vf_stationary_continue(velocity, vctx, &s, &rate, &o, NULL, NULL, &rep);
    if (!st && stop_at_fold && rep.reason == 2) {
      if (fold_rate) *fold_rate = rep.fold_lambda[0];
      return VF_EDOMAIN;
    }
    if (!st && rep.reason != 0) st = VF_ENOCONV; /* stopped short of `to` */
  }
  if (!st) *shape = s;
  return st;
}
