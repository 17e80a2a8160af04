/* vesiflow: pseudo-arclength continuation and fold location (see continuation.h). */
#include "vesiflow/continuation.h"
#include "gsl_guard_impl.h"
#include "lu_impl.h"
#include "vesiflow/status.h"

#include <gsl/gsl_linalg.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void vf_continuation_options_default(vf_continuation_options *o) {
  memset(o, 0, sizeof *o);
  o->ds = 1e-2;
  o->ds_min = 1e-8;
  o->ds_max = 1.0;
  o->lambda_weight = 1.0;
  o->lambda_end = INFINITY;
  o->max_points = 1000;
  o->fold_tol = 1e-10;
  vf_newton_options_default(&o->newton);
}

typedef struct cont_work {
  int n;
  double w2; /* lambda weight squared */
  double *g, *jy, *jl, *big, *rhs, *x, *xt;
  double *jac_at; /* the point (y, lambda) where jy, jl were evaluated */
  int have_jac;   /* jy, jl hold a Jacobian (at jac_at) */
  int jacobians;  /* evaluations so far */
  gsl_permutation *perm;
  double *steps, *step_norm2; /* the corrector's steps since its factors (Broyden) */
  int max_steps;
} cont_work;

/* G_y and G_lambda at x into w->jy, w->jl. */
static int jacobian_at(const vf_residual_system *sys, cont_work *w, const double *x) {
  const int n = w->n;
  int st = sys->jacobian(sys->ctx, x, x[n], w->jy, w->jl);
  w->jacobians++;
  w->have_jac = !st;
  if (!st) memcpy(w->jac_at, x, (size_t)(n + 1) * sizeof *x);
  return st;
}

/* LU factors of the bordered matrix [[G_y, G_lambda]; row] in w->big. */
static int bordered_factor(cont_work *w, const double *row, double row_lambda) {
  const int n = w->n, m = n + 1;
  for (int i = 0; i < n; ++i) {
    memcpy(w->big + (size_t)i * m, w->jy + (size_t)i * n, (size_t)n * sizeof(double));
    w->big[(size_t)i * m + n] = w->jl[i];
  }
  for (int j = 0; j < n; ++j) w->big[(size_t)n * m + j] = row[j];
  w->big[(size_t)n * m + n] = row_lambda;
  gsl_matrix_view A = gsl_matrix_view_array(w->big, (size_t)m, (size_t)m);
  int sign;
  if (gsl_linalg_LU_decomp(&A.matrix, w->perm, &sign)) return VF_ESINGULAR;
  double big = 0.0, small = INFINITY;
  for (int i = 0; i < m; ++i) {
    const double d = fabs(w->big[(size_t)i * m + i]);
    big = fmax(big, d);
    small = fmin(small, d);
  }
  return small > 1e-15 * big ? VF_OK : VF_ESINGULAR;
}

static int bordered_solve(cont_work *w, double *b) {
  const int m = w->n + 1;
  gsl_matrix_view A = gsl_matrix_view_array(w->big, (size_t)m, (size_t)m);
  gsl_vector_view B = gsl_vector_view_array(b, (size_t)m);
  const int pivots = vf__lu_pivots_check(&A.matrix);
  if (pivots) return pivots;
  if (gsl_linalg_LU_svx(&A.matrix, w->perm, &B.vector)) return VF_ESINGULAR;
  return vf__max_abs(m, b) < INFINITY ? VF_OK : VF_ENONFINITE;
}

/* Tangent at x solving [[Gy, Gl]; [t_ref weighted]] t = [0; 1], normalised in the
 * weighted metric, with the Jacobian evaluated at x (kept in w for the next
 * corrector and the callback).  t_ref == NULL: use dlambda = 1 (initial tangent). */
static int tangent_at(const vf_residual_system *sys, cont_work *w, const double *x,
                      const double *t_ref, double *t) {
  const int n = w->n, m = n + 1;
  int st = jacobian_at(sys, w, x);
  if (st) return st;
  for (int j = 0; j < n; ++j) w->xt[j] = t_ref ? t_ref[j] : 0.0;
  st = bordered_factor(w, w->xt, t_ref ? w->w2 * t_ref[n] : 1.0);
  if (st) return st;
  for (int i = 0; i < n; ++i) w->rhs[i] = 0.0;
  w->rhs[n] = 1.0;
  st = bordered_solve(w, w->rhs);
  if (st) return st;
  double nrm = 0.0;
  for (int j = 0; j < n; ++j) nrm += w->rhs[j] * w->rhs[j];
  nrm = sqrt(nrm + w->w2 * w->rhs[n] * w->rhs[n]);
  for (int j = 0; j < m; ++j) t[j] = w->rhs[j] / nrm;
  return VF_OK;
}

/* Corrector from the predictor xp = x0 + ds t0: Newton on [G; t0 . (x - xp)] = 0,
 * started from xp or from `start` (the Hermite predictor; the hyperplane is the same).
 * Iterations on the last Jacobian (that of the previous point, a distance ds away), or
 * with fresh_start on one evaluated at the start (corrector_jacobian in
 * continuation.h), updated between iterations by Broyden's rule unless plain_chord;
 * when an iteration reduces the residual by less than half the Jacobian is evaluated
 * afresh at the iterate.  Each iteration is one residual; the Jacobian (analytic, or
 * 2n residuals by central differences in the physics layers) is evaluated about once
 * per point by the tangent, twice with fresh_start.  On success w->x holds the point;
 * *first_failed says whether the first step failed to halve the residual. */
static int corrector(const vf_residual_system *sys, cont_work *w, const double *x0,
                     const double *t0, double ds, const double *start, int fresh_start,
                     int plain_chord, const vf_newton_options *o, int *iterations,
                     int *first_failed) {
  const int n = w->n, m = n + 1;
  for (int j = 0; j < m; ++j) w->x[j] = start ? start[j] : x0[j] + ds * t0[j];
  const int maxit = o->max_iterations > 0 ? 2 * o->max_iterations : 60;
  const double step_tol = o->step_tol > 0.0 ? o->step_tol : 1e3 * o->tol;
  double last = INFINITY, prev_res = INFINITY;
  *first_failed = 0;
  int st = w->have_jac && !fresh_start ? VF_OK : jacobian_at(sys, w, w->x);
  if (!st) st = bordered_factor(w, t0, w->w2 * t0[n]);
  if (st) return st;
  /* the steps taken since the factors were made, and their squared norms */
  double *steps = w->steps, *step_norm2 = w->step_norm2;
  int k = 0;
  /* fresh: the factors are of the Jacobian at the last iterate */
  int fresh = fresh_start, refreshes = 0;
  for (int it = 0; it <= maxit; ++it) {
    if (o->cancel && *o->cancel) return VF_ECANCELLED;
    st = sys->residual(sys->ctx, w->x, w->x[n], w->g);
    if (st) return st;
    const double res = vf__max_abs(n, w->g);
    if (!(res < INFINITY)) return VF_ENONFINITE;
    if (res <= o->tol && it > 0 && last <= step_tol) {
      *iterations = it;
      return VF_OK;
    }
    if (it == maxit) return VF_ENOCONV;
    if (it > 0 && res > 0.5 * prev_res && res > o->tol) {
      /* slow: a Newton step from here; if even that did not help, give up, unless
       * this is the roundoff floor (as in vf_newton_solve) */
      if (fresh && res <= VF_NEWTON_FLOOR * o->tol && last <= step_tol) {
        *iterations = it;
        return VF_OK;
      }
      if (it == 1) *first_failed = 1;
      if (fresh || refreshes >= 4) return VF_ENOCONV;
      st = jacobian_at(sys, w, w->x);
      if (!st) st = bordered_factor(w, t0, w->w2 * t0[n]);
      if (st) return st;
      fresh = 1;
      refreshes++;
      k = 0;
    } else {
      fresh = 0;
    }
    prev_res = res;
    double *z = w->rhs;
    for (int i = 0; i < n; ++i) z[i] = -w->g[i];
    double h = 0.0;
    for (int j = 0; j < n; ++j) h += t0[j] * (w->x[j] - x0[j] - ds * t0[j]);
    h += w->w2 * t0[n] * (w->x[n] - x0[n] - ds * t0[n]);
    z[n] = -h;
    st = bordered_solve(w, z);
    if (st) return st;
    /* Broyden's update of the factored Jacobian B0 (Kelley, Iterative Methods for
     * Linear and Nonlinear Equations, SIAM 1995, sec. 7.3), kept as the steps
     * s_0..s_{k-1} since B0 was factored: the step is z / (1 - s_{k-1}.z / |s_{k-1}|^2)
     * with z = prod_j (I + s_{j+1} s_j^T / |s_j|^2) (-B0^{-1} G).  On thin tubes the
     * residual is so nonlinear in the top harmonics that chord iterations on a
     * Jacobian a predictor's distance away contract only linearly; the secant updates
     * make them superlinear at a few inner products each. */
    if (k > 0 && !plain_chord) {
      for (int j = 0; j + 1 < k; ++j) {
        const double *sj = steps + (size_t)j * m, *sj1 = sj + m;
        double d = 0.0;
        for (int i = 0; i < m; ++i) d += sj[i] * z[i];
        d /= step_norm2[j];
        for (int i = 0; i < m; ++i) z[i] += d * sj1[i];
      }
      const double *sl = steps + (size_t)(k - 1) * m;
      double d = 0.0;
      for (int i = 0; i < m; ++i) d += sl[i] * z[i];
      const double denominator = 1.0 - d / step_norm2[k - 1];
      if (fabs(denominator) > 0.1 && isfinite(denominator)) {
        for (int i = 0; i < m; ++i) z[i] /= denominator;
      } else { /* a degenerate update: the history is dropped and z is the chord step */
        k = 0;
        for (int i = 0; i < n; ++i) z[i] = -w->g[i];
        z[n] = -h;
        st = bordered_solve(w, z);
        if (st) return st;
      }
    }
    double norm2 = 0.0;
    for (int i = 0; i < m; ++i) norm2 += z[i] * z[i];
    if (k == w->max_steps) k = 0; /* (no more room: the history starts again) */
    if (norm2 > 0.0) {
      memcpy(steps + (size_t)k * m, z, (size_t)m * sizeof *z);
      step_norm2[k++] = norm2;
    }
    for (int j = 0; j < m; ++j) w->x[j] += z[j];
    last = vf__max_abs(m, z);
  }
  return VF_ENOCONV;
}

/* The cubic Hermite extrapolation of the branch through the last two points, in
 * arclength: x(s) with x(-h) = xprev, x'(-h) = tprev, x(0) = x0, x'(0) = t0 (unit
 * tangents in the weighted metric, h the arclength between the points), evaluated
 * where it meets the hyperplane t0 . (x - x0) = ds, into out.  Its error is O(ds^4) against O(ds^2)
 * for the tangent predictor x0 + ds t0, so the chord corrector starts much closer on a smooth
 * branch and the step can grow.  0 (out untouched) when the two tangents differ by more than 60
 * degrees (the branch turns too fast for a cubic) or the step is more than twice the last (too far
 * an extrapolation). */
static int hermite_predictor(const cont_work *w, const double *xprev, const double *tprev,
                             const double *x0, const double *t0, double ds, double *out) {
  const int n = w->n, m = n + 1;
  double h2 = 0.0, dot = 0.0;
  for (int j = 0; j < m; ++j) {
    const double wj = j == n ? w->w2 : 1.0, d = x0[j] - xprev[j];
    h2 += wj * d * d;
    dot += wj * tprev[j] * t0[j];
  }
  const double chord = sqrt(h2);
  if (!(chord > 0.0) || !(dot > 0.5) || ds > 2.0 * chord) return 0;
  /* The cubic must be parametrised by arclength (the tangents have unit speed), and
   * the point sought is where the branch meets the corrector's hyperplane, at
   * projected distance ds along t0, not at arclength ds: both differ from the chord
   * and from ds at O(h^3), which would leave the predictor O(h^3).  With the arc
   * of a circle through the two points (turning angle theta between the tangents,
   * curvature k = theta / h): h = chord (theta/2) / sin(theta/2), and the hyperplane
   * is met at arclength asin(k ds) / k. */
  const double theta = acos(fmin(1.0, dot));
  const double h = theta > 1e-8 ? chord * 0.5 * theta / sin(0.5 * theta) : chord;
  const double curvature = theta / h;
  if (curvature * ds >= 0.9) return 0;
  const double s = curvature * ds > 1e-8 ? asin(curvature * ds) / curvature : ds;
  const double tau = 1.0 + s / h, t2 = tau * tau, t3 = t2 * tau;
  const double h00 = 2.0 * t3 - 3.0 * t2 + 1.0, h10 = t3 - 2.0 * t2 + tau;
  const double h01 = -2.0 * t3 + 3.0 * t2, h11 = t3 - t2;
  for (int j = 0; j < m; ++j)
    out[j] = h00 * xprev[j] + h10 * h * tprev[j] + h01 * x0[j] + h11 * h * t0[j];
  for (int j = 0; j < m; ++j)
    if (!isfinite(out[j])) return 0;
  return 1;
}

/* The Jacobian G_y for the callback if it was evaluated at x, else NULL. */
static const double *jacobian_for(const cont_work *w, const double *x) {
  if (!w->have_jac) return NULL;
  return memcmp(w->jac_at, x, (size_t)(w->n + 1) * sizeof *x) ? NULL : w->jy;
}

/* One vf_continuation_run: the work and the branch's points, in one block. */
typedef struct cont_run {
  cont_work w;
  double *block;
  double *x0, *t0; /* the last point on the branch and its tangent */
  double *x1, *t1; /* the next point and its tangent */
  double *xprev, *tprev;
  int have_prev; /* xprev, tprev: the point before x0 on the branch (Hermite predictor) */
  int fresh_points, first_failed;
} cont_run;

static int cont_run_alloc(cont_run *c, int n, double lambda_weight) {
  const int m = n + 1;
  cont_work *w = &c->w;
  w->n = n;
  w->w2 = lambda_weight * lambda_weight;
  w->max_steps = 16;
  c->block =
      malloc(((size_t)n * n + (size_t)m * m + 13 * (size_t)m + (size_t)w->max_steps * (m + 1)) *
             sizeof(double));
  w->perm = gsl_permutation_alloc((size_t)m);
  if (!c->block || !w->perm) {
    free(c->block);
    if (w->perm) gsl_permutation_free(w->perm);
    return VF_ENOMEM;
  }
  w->have_jac = 0;
  w->jacobians = 0;
  w->jy = c->block;
  w->big = w->jy + (size_t)n * n;
  w->g = w->big + (size_t)m * m;
  w->jl = w->g + m;
  w->rhs = w->jl + m;
  w->x = w->rhs + m;
  w->xt = w->x + m;
  c->x0 = w->xt + m, c->t0 = c->x0 + m, c->t1 = c->t0 + m, c->x1 = c->t1 + m;
  w->jac_at = c->x1 + m;
  c->xprev = w->jac_at + m, c->tprev = c->xprev + m;
  w->steps = c->tprev + m;
  w->step_norm2 = w->steps + (size_t)w->max_steps * m;
  c->have_prev = 0;
  c->fresh_points = 0, c->first_failed = 0;
  return VF_OK;
}

static void cont_run_free(cont_run *c) {
  free(c->block);
  gsl_permutation_free(c->w.perm);
}

/* The first point: y converged at fixed lambda, its tangent with the requested
 * orientation, and the callback's. */
static int start_branch(const vf_residual_system *sys, cont_run *c, double *y, double lambda,
                        int direction, const vf_continuation_options *o, vf_branch_callback cb,
                        void *ctx) {
  const int n = c->w.n, m = n + 1;
  vf_newton_report nr;
  int st = vf_newton_solve(sys, lambda, y, &o->newton, &nr);
  if (st) return st;
  memcpy(c->x0, y, (size_t)n * sizeof *c->x0);
  c->x0[n] = lambda;
  st = tangent_at(sys, &c->w, c->x0, NULL, c->t0);
  if (st) return st;
  if ((direction >= 0) != (c->t0[n] >= 0.0))
    for (int j = 0; j < m; ++j) c->t0[j] = -c->t0[j];
  if (cb) {
    vf_branch_point p = {c->x0[n], c->x0, c->t0, 0, nr.iterations, jacobian_for(&c->w, c->x0),
                         0.0,      0.0,   NULL};
    st = cb(ctx, &p);
  }
  return st;
}

/* The corrector from the predicted point a step ds along the branch (w.x on success),
 * and the predictor's distance to the point, for the callback. */
static int correct_step(const vf_residual_system *sys, cont_run *c,
                        const vf_continuation_options *o, double ds, int *its, double *predicted) {
  cont_work *w = &c->w;
  const int n = w->n, m = n + 1;
  const double *start = NULL;
  if (o->predictor == 1 && c->have_prev &&
      hermite_predictor(w, c->xprev, c->tprev, c->x0, c->t0, ds, w->xt))
    start = w->xt;
  const int st =
      corrector(sys, w, c->x0, c->t0, ds, start, o->corrector_jacobian || c->fresh_points > 0,
                o->plain_chord, &o->newton, its, &c->first_failed);
  /* a first step that failed to halve the residual will fail at the next points too
   * (the branch's nonlinearity changes slowly): start the next eight on a Jacobian at
   * their predicted points, then try the last point's again */
  if (c->first_failed && !o->plain_chord)
    c->fresh_points = 8;
  else if (c->fresh_points > 0)
    c->fresh_points--;
  double distance2 = 0.0;
  if (!st)
    for (int j = 0; j < m; ++j) {
      const double d = w->x[j] - (start ? start[j] : c->x0[j] + ds * c->t0[j]);
      distance2 += (j == n ? w->w2 : 1.0) * d * d;
    }
  *predicted = sqrt(distance2);
  return st;
}

/* The fold between x0 and x1 (the lambda component of the tangent changes sign), located
 * by regula falsi in the step length, counted in the report and passed to the callback. */
static int locate_fold(const vf_residual_system *sys, cont_run *c, const vf_continuation_options *o,
                       double ds, vf_continuation_report *r, vf_branch_callback cb, void *ctx) {
  cont_work *w = &c->w;
  const int n = w->n, m = n + 1;
  const double *x0 = c->x0, *t0 = c->t0;
  double sa = 0.0, fa = t0[n], sb = ds, fb = c->t1[n];
  double lam_prev = NAN, lam = c->x1[n], s_prev = NAN;
  double *tf = malloc((size_t)m * sizeof *tf), *xf = malloc((size_t)m * sizeof *xf);
  if (!tf || !xf) {
    free(tf);
    free(xf);
    return VF_ENOMEM;
  }
  memcpy(xf, c->x1, (size_t)m * sizeof *xf);
  memcpy(tf, c->t1, (size_t)m * sizeof *tf);
  int side = 0;
  for (int it = 0; it < 60; ++it) {
    /* Illinois-modified regula falsi on s -> t_lambda(s). */
    double s = sb - fb * (sb - sa) / (fb - fa);
    int ci;
    int failed;
    if (corrector(sys, w, x0, t0, s, NULL, 0, o->plain_chord, &o->newton, &ci, &failed)) break;
    double *tt = w->xt; /* scratch, m values */
    if (tangent_at(sys, w, w->x, t0, tt)) break;
    memcpy(xf, w->x, (size_t)m * sizeof *xf);
    memcpy(tf, tt, (size_t)m * sizeof *tf);
    lam_prev = lam;
    lam = w->x[n];
    const double fs = tt[n];
    if (fs * fa < 0.0) { /* root in [sa, s] */
      sb = s, fb = fs;
      if (side == 1) fa *= 0.5; /* Illinois: the same end kept twice */
      side = 1;
    } else { /* root in [s, sb] */
      sa = s, fa = fs;
      if (side == -1) fb *= 0.5;
      side = -1;
    }
    /* lambda is stationary at the fold, so it settles long before the point does
     * (an error e in s moves lambda by O(e^2) but the shape by O(e)): ask for
     * both, so that the fold's shape (L_c) is as good as its lambda */
    const int settled = fabs(s - s_prev) <= 1e-7 * ds || fabs(sb - sa) <= 1e-9 * ds;
    if ((fabs(lam - lam_prev) <= o->fold_tol * fabs(lam) && settled) || fs == 0.0) break;
    s_prev = s;
  }
  if (r->folds < 8) r->fold_lambda[r->folds] = xf[n];
  r->folds++;
  int st = VF_OK;
  if (cb) {
    vf_branch_point p = {xf[n], xf, tf, 1, 0, jacobian_for(w, xf), 0.0, 0.0, NULL};
    st = cb(ctx, &p);
  }
  free(tf);
  free(xf);
  return st;
}

/* The step from x0 to x1 crossed lambda_end: the last point lands on it by Newton at
 * fixed lambda (from the linear interpolation; x1 itself where Newton fails). */
static int land_on_end(const vf_residual_system *sys, cont_run *c, const vf_continuation_options *o,
                       double ds, int its, vf_continuation_report *r, vf_branch_callback cb,
                       void *ctx) {
  cont_work *w = &c->w;
  const int n = w->n, m = n + 1;
  double *x0 = c->x0, *x1 = c->x1;
  const double f = (o->lambda_end - x0[n]) / (x1[n] - x0[n]);
  for (int j = 0; j < n; ++j) w->xt[j] = x0[j] + f * (x1[j] - x0[j]);
  vf_newton_report nr;
  if (vf_newton_solve(sys, o->lambda_end, w->xt, &o->newton, &nr) == VF_OK) {
    memcpy(x1, w->xt, (size_t)n * sizeof *x1);
    x1[n] = o->lambda_end;
    its = nr.iterations;
  }
  memcpy(x0, x1, (size_t)m * sizeof *x0);
  r->points++;
  int st = VF_OK;
  if (cb) {
    vf_branch_point p = {x0[n], x0, c->t1, 0, its, jacobian_for(w, x0), ds, 0.0, NULL};
    st = cb(ctx, &p);
  }
  r->reason = 0;
  return st;
}

int vf_continuation_run(const vf_residual_system *sys, double *y, double *lambda, int direction,
                        const vf_continuation_options *o, vf_branch_callback cb, void *ctx,
                        vf_continuation_report *rep) {
  if (!sys || !y || !lambda || !o || sys->n < 1 || !(o->ds > 0.0)) return VF_EINVAL;
  const int n = sys->n, m = n + 1;
  vf_continuation_report local;
  vf_continuation_report *r = rep ? rep : &local;
  memset(r, 0, sizeof *r);
  cont_run c;
  if (cont_run_alloc(&c, n, o->lambda_weight)) return VF_ENOMEM;
  cont_work *w = &c.w;
  double *x0 = c.x0, *t0 = c.t0, *x1 = c.x1, *t1 = c.t1;
  int st = start_branch(sys, &c, y, *lambda, direction, o, cb, ctx);
  if (st) goto done;
  r->points = 1;
  double ds = o->ds;
  r->reason = 1;
  while (r->points < o->max_points) {
    if (o->newton.cancel && *o->newton.cancel) {
      st = VF_ECANCELLED;
      break;
    }
    int its = 0;
    double predicted;
    st = correct_step(sys, &c, o, ds, &its, &predicted);
    if (st) {
      if (st == VF_ECANCELLED) break;
      /* a Jacobian refreshed at a diverging iterate is no chord for the retry */
      if (!jacobian_for(w, x0)) w->have_jac = 0;
      ds *= 0.5;
      if (ds < o->ds_min) {
        r->reason = 3;
        st = VF_ENOCONV;
        break;
      }
      st = VF_OK;
      continue;
    }
    memcpy(x1, w->x, (size_t)m * sizeof *x1);
    st = tangent_at(sys, w, x1, t0, t1);
    if (st) break;
    if (t0[n] * t1[n] < 0.0) {
      st = locate_fold(sys, &c, o, ds, r, cb, ctx);
      if (st) break;
    }
    /* Stop on crossing lambda_end. */
    if (isfinite(o->lambda_end) && (x0[n] - o->lambda_end) * (x1[n] - o->lambda_end) <= 0.0 &&
        x1[n] != x0[n]) {
      st = land_on_end(sys, &c, o, ds, its, r, cb, ctx);
      break;
    }
    memcpy(c.xprev, x0, (size_t)m * sizeof *c.xprev);
    memcpy(c.tprev, t0, (size_t)m * sizeof *c.tprev);
    /* a fold between the two points: the Hermite cubic through them is no guide */
    c.have_prev = t0[n] * t1[n] >= 0.0;
    memcpy(x0, x1, (size_t)m * sizeof *x0);
    memcpy(t0, t1, (size_t)m * sizeof *t0);
    r->points++;
    /* chord iterations: about 4 when the step is well inside the contraction */
    double next = ds;
    if (its <= 5)
      next *= 1.5;
    else if (its > 10)
      next *= 0.6;
    if (cb) {
      vf_branch_point p = {x0[n], x0, t0, 0, its, jacobian_for(w, x0), ds, predicted, &next};
      st = cb(ctx, &p);
      if (st) break;
    }
    if (o->stop_after_folds > 0 && r->folds >= o->stop_after_folds) {
      r->reason = 2;
      break;
    }
    if (!(next > 0.0)) next = ds; /* a callback's nonsense is ignored */
    ds = fmin(fmax(next, o->ds_min), o->ds_max);
  }
  memcpy(y, x0, (size_t)n * sizeof *y);
  *lambda = x0[n];
  r->lambda_last = x0[n];
done:
  r->jacobians = w->jacobians;
  cont_run_free(&c);
  return st;
}
