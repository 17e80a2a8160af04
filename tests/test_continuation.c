/* Newton and pseudo-arclength continuation on the Bratu problem
 * u'' + lambda e^u = 0, u(0) = u(1) = 0.  Its closed-form solution is
 * u = -2 ln(cosh((x - 1/2) th/2) / cosh(th/4)) with lambda = th^2 / (2 cosh^2(th/4)),
 * so the fold is the maximum of lambda over th: lambda_c = 3.513830719125162
 * (Boyd, Appl. Math. Comput. 142 (2003) 189).  The second-order finite-difference fold converges
 * like h^2, so two resolutions and Richardson extrapolation give an error
 * estimate against the exact value. */
#include "tap.h"
#include "vesiflow/continuation.h"
#include "vesiflow/fit.h"
#include "vesiflow/fold.h"
#include "vesiflow/status.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_min.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct bratu {
  int n;
  double h;
} bratu;

static int bratu_residual(void *ctx, const double *u, double lambda, double *g) {
  const bratu *b = ctx;
  for (int i = 0; i < b->n; ++i) {
    const double l = i > 0 ? u[i - 1] : 0.0, r = i < b->n - 1 ? u[i + 1] : 0.0;
    g[i] = (l - 2 * u[i] + r) / (b->h * b->h) + lambda * exp(u[i]);
  }
  return 0;
}
/* A problem with a floor no step can remove: G1 = max(|y1 - 1|, f), f within f of
 * y1 = 1, where Newton's steps only move y1 about; and a soft
 * direction G2 = 1e-4 (y2 - 1), whose Newton step is 1e4 times its residual (as along
 * the null vector near a fold). */
static int floor_residual(void *ctx, const double *y, double lambda, double *g) {
  (void)lambda;
  g[0] = fmax(fabs(y[0] - 1.0), *(const double *)ctx);
  g[1] = 1e-4 * (y[1] - 1.0);
  return 0;
}
static int floor_jacobian(void *ctx, const double *y, double lambda, double *jy, double *jl) {
  (void)ctx, (void)lambda;
  jy[0] = y[0] >= 1.0 ? 1.0 : -1.0, jy[1] = 0.0;
  jy[2] = 0.0, jy[3] = 1e-4;
  if (jl) jl[0] = jl[1] = 0.0;
  return 0;
}

static int square_residual(void *ctx, const double *y, double lambda, double *g) {
  (void)ctx, (void)lambda;
  g[0] = y[0] * y[0] - 4.0;
  return 0;
}
static int square_jacobian(void *ctx, const double *y, double lambda, double *jy, double *jl) {
  (void)ctx, (void)lambda;
  jy[0] = 2.0 * y[0];
  if (jl) jl[0] = 0.0;
  return 0;
}

static int bratu_jacobian(void *ctx, const double *u, double lambda, double *jy, double *jl) {
  const bratu *b = ctx;
  const int n = b->n;
  memset(jy, 0, (size_t)n * n * sizeof *jy);
  for (int i = 0; i < n; ++i) {
    jy[i * n + i] = -2 / (b->h * b->h) + lambda * exp(u[i]);
    if (i > 0) jy[i * n + i - 1] = 1 / (b->h * b->h);
    if (i < n - 1) jy[i * n + i + 1] = 1 / (b->h * b->h);
    if (jl) jl[i] = exp(u[i]);
  }
  return 0;
}

/* Exact fold: lambda(th) = th^2 / (2 cosh^2(th/4)) (from the closed-form solution), maximum. */
static double exact_lambda(double th, void *p) {
  (void)p;
  const double c = cosh(th / 4);
  return -th * th / (2 * c * c);
}
static double exact_fold(void) {
  gsl_function f = {exact_lambda, NULL};
  gsl_min_fminimizer *m = gsl_min_fminimizer_alloc(gsl_min_fminimizer_brent);
  gsl_min_fminimizer_set(m, &f, 4.8, 3.0, 7.0);
  for (int i = 0; i < 100; ++i) {
    gsl_min_fminimizer_iterate(m);
    if (gsl_min_fminimizer_x_upper(m) - gsl_min_fminimizer_x_lower(m) < 1e-12) break;
  }
  double v = -gsl_min_fminimizer_f_minimum(m);
  gsl_min_fminimizer_free(m);
  return v;
}

typedef struct collect {
  int n, count;
  double lambda[2000], umax[2000];
  double fold_lambda, fold_umax;
} collect;
static int on_point(void *ctx, const vf_branch_point *p) {
  collect *c = ctx;
  double um = 0;
  for (int i = 0; i < c->n; ++i)
    if (p->y[i] > um) um = p->y[i];
  if (p->is_fold) {
    c->fold_lambda = p->lambda;
    c->fold_umax = um;
  } else if (c->count < 2000) {
    c->lambda[c->count] = p->lambda;
    c->umax[c->count++] = um;
  }
  return 0;
}

static double fold_at(int n, collect *c) {
  bratu b = {n, 1.0 / (n + 1)};
  vf_residual_system sys = {n, bratu_residual, bratu_jacobian, &b};
  double *u = calloc((size_t)n, sizeof *u), lambda = 0.5;
  vf_continuation_options o;
  vf_continuation_options_default(&o);
  o.ds = 0.1;
  o.ds_max = 0.3;
  o.stop_after_folds = 1;
  o.max_points = 400;
  o.lambda_weight = 1.0;
  memset(c, 0, sizeof *c);
  c->n = n;
  vf_continuation_report r;
  int st = vf_continuation_run(&sys, u, &lambda, +1, &o, on_point, c, &r);
  /* follow the upper branch a little past the fold, in small steps */
  tap_ok(st == VF_OK && r.folds == 1, "n=%d continuation passes one fold (%d points)", n, r.points);
  free(u);
  return r.fold_lambda[0];
}

/* The unit circle y^2 + lambda^2 = 1: a branch of constant curvature 1, on which
 * the tangent predictor misses the branch by about ds^2 / 2 and the cubic Hermite
 * one through the last two points by O(ds^4). */
static int circle_residual(void *ctx, const double *y, double lambda, double *g) {
  (void)ctx;
  g[0] = y[0] * y[0] + lambda * lambda - 1.0;
  return VF_OK;
}

static int circle_jacobian(void *ctx, const double *y, double lambda, double *jy, double *jl) {
  (void)ctx;
  jy[0] = 2.0 * y[0];
  if (jl) jl[0] = 2.0 * lambda;
  return VF_OK;
}

/* sinh(4 y) = lambda: along the branch the Jacobian 4 cosh(4 y) changes by a large
 * factor over a step near y = 0, so chord steps on the last point's Jacobian contract
 * slowly there, while Newton from the predicted point converges quadratically. */
static int sinh_residual(void *ctx, const double *y, double lambda, double *g) {
  (void)ctx;
  g[0] = sinh(4.0 * y[0]) - lambda;
  return VF_OK;
}

static int sinh_jacobian(void *ctx, const double *y, double lambda, double *jy, double *jl) {
  (void)ctx;
  (void)lambda;
  jy[0] = 4.0 * cosh(4.0 * y[0]);
  if (jl) jl[0] = -1.0;
  return VF_OK;
}

typedef struct fixed_step {
  double step, distance[64], taken[64];
  int count;
  int iterations[64];
  double point[64][2]; /* (y_0, lambda) */
} fixed_step;

/* holds every step at `step` (the callback's say over the next step) and records
 * the predictor's distance to each point */
static int fixed_step_point(void *ctx, const vf_branch_point *p) {
  fixed_step *f = ctx;
  if (p->next_step) *p->next_step = f->step;
  if (p->step > 0.0 && f->count < 64) {
    f->distance[f->count] = p->predictor_distance;
    f->iterations[f->count] = p->newton_iterations;
    f->point[f->count][0] = p->y[0];
    f->point[f->count][1] = p->lambda;
    f->taken[f->count++] = p->step;
  }
  return VF_OK;
}

int main(void) {
  gsl_set_error_handler_off();
  const double lc = exact_fold();
  TAP_CLOSE(lc, 3.513830719125162, 1e-12, "exact Bratu fold from the closed form");
  collect *c = malloc(sizeof *c);
  const double l1 = fold_at(63, c);
  const double l2 = fold_at(127, c);
  const double extrap = (4 * l2 - l1) / 3;
  TAP_CLOSE(l2, lc, 2e-4, "fold at n=127 (second order in h)");
  tap_ok(fabs(l1 - lc) / fabs(l2 - lc) > 3.5 && fabs(l1 - lc) / fabs(l2 - lc) < 4.5,
         "fold error falls like h^2: ratio %.3f", fabs(l1 - lc) / fabs(l2 - lc));
  TAP_CLOSE(extrap, lc, 1e-6, "Richardson-extrapolated fold");
  /* The fold solved for directly (vf_fold_solve) from a point of the lower branch at
   * lambda = 3.3, 6 % below the fold: the same fold as the continuation located, and
   * the same h^2 convergence to the closed form. */
  {
    double lf[2];
    const int ns[2] = {63, 127};
    const double lcont[2] = {l1, l2};
    for (int k = 0; k < 2; ++k) {
      const int n = ns[k];
      bratu b = {n, 1.0 / (n + 1)};
      vf_residual_system sys = {n, bratu_residual, bratu_jacobian, &b};
      double *u = calloc((size_t)n, sizeof *u), *v = calloc((size_t)n, sizeof *v), lambda = 3.3;
      vf_newton_options no;
      vf_newton_options_default(&no);
      no.tol = 1e-10;
      vf_newton_report nr;
      int st = vf_newton_solve(&sys, lambda, u, &no, &nr);
      vf_fold_options fo;
      vf_fold_options_default(&fo);
      fo.newton.tol = 1e-9; /* G carries 1/h^2 ~ 1.6e4 at n = 127 */
      vf_fold_report fr;
      st |= vf_fold_solve(&sys, u, &lambda, NULL, v, &fo, &fr);
      char seq[256] = "";
      for (int i = 0; i < fr.iterations && i < 12; ++i) {
        const size_t len = strlen(seq);
        snprintf(seq + len, sizeof seq - len, " %.1e", fr.lambda_step[i]);
      }
      /* the null vector of G_y at the fold is the branch's tangent: one-signed, like u */
      int positive = 1;
      for (int i = 0; i < n; ++i) positive &= v[i] * v[n / 2] > 0.0;
      tap_ok(st == VF_OK && fabs(lambda - lcont[k]) < 1e-10 * lcont[k] && fr.iterations <= 10 &&
                 positive,
             "n=%d fold solved directly: lambda_c = %.13f (continuation %.13f), %d iterations, "
             "%d Jacobians, |dlambda|%s",
             n, lambda, lcont[k], fr.iterations, fr.jacobians, seq);
      lf[k] = lambda;
      free(u);
      free(v);
    }
    const double ratio = fabs(lf[0] - lc) / fabs(lf[1] - lc);
    tap_ok(ratio > 3.5 && ratio < 4.5, "directly solved folds converge like h^2: ratio %.3f",
           ratio);
  }
  /* Square-root law near the fold: umax - umax_c ~ (1 - lambda/lambda_c)^(1/2). */
  double x[2000], a[2000];
  int k = 0;
  for (int i = 0; i < c->count; ++i) {
    double d = 1 - c->lambda[i] / c->fold_lambda;
    if (d > 1e-6 && d < 0.02) x[k] = d, a[k++] = c->umax[i];
  }
  double beta = 0, err = 0;
  int st = vf_fit_power_law(x, a, k, c->fold_umax, &beta, &err, NULL);
  tap_ok(st == VF_OK && fabs(beta - 0.5) < 0.05 && err < 0.05,
         "square-root law at the fold: exponent %.4f +- %.4f from %d points", beta, err, k);
  /* with the normal form's first correction the exponent is 1/2 within its error */
  double cb = 0, ce = 0, cc = 0;
  st = vf_fit_power_law_corrected(x, a, k, c->fold_umax, &cb, &ce, NULL, &cc);
  tap_ok(st == VF_OK && fabs(cb - 0.5) < fmax(3.0 * ce, 1e-3) && fabs(cb - 0.5) < fabs(beta - 0.5),
         "corrected fit: exponent %.5f +- %.5f (correction %.3g), closer to 1/2 than %.4f", cb, ce,
         cc, beta);
  /* Both sides of the fold: the half-width between them at equal lambda goes like
   * (1 - lambda/lambda_c)^(1/2), without u_c; so a wrong u_c (here off by 1e-3, larger
   * than the fold's own error) bends the one-sided fits but not this one. */
  {
    const int n = 63;
    bratu b = {n, 1.0 / (n + 1)};
    vf_residual_system sys = {n, bratu_residual, bratu_jacobian, &b};
    double *u = calloc((size_t)n, sizeof *u), lambda = 3.3; /* the lower branch, near the fold */
    vf_continuation_options o;
    vf_continuation_options_default(&o);
    o.ds = o.ds_max = 0.02, o.lambda_weight = 1.0;
    o.max_points = 300;
    memset(c, 0, sizeof *c);
    c->n = n;
    vf_continuation_report r;
    st = vf_continuation_run(&sys, u, &lambda, +1, &o, on_point, c, &r);
    free(u);
    double xs[2000], as[2000], xu[2000], au[2000];
    int ms = 0, mu = 0;
    for (int i = 0; i < c->count; ++i) {
      const double d = 1 - c->lambda[i] / c->fold_lambda;
      if (!(d > 1e-6 && d < 0.02)) continue;
      if (c->umax[i] < c->fold_umax)
        xs[ms] = d, as[ms++] = c->umax[i];
      else
        xu[mu] = d, au[mu++] = c->umax[i];
    }
    double wb = 0, we = 0, wp = 0, sb = 0, se = 0, scc = 0;
    int pairs = 0;
    const int sw = vf_fit_fold_width(xu, au, mu, xs, as, ms, &wb, &we, &wp, &pairs);
    tap_ok(st == VF_OK && r.folds == 1 && sw == VF_OK && pairs >= 6 && fabs(wb - 0.5) <= 3 * we &&
               we < 3e-3,
           "fold half-width: exponent %.5f +- %.5f from %d pairs (%d and %d points each side)", wb,
           we, pairs, mu, ms);
    double xa[4000], aa[4000];
    int ma = 0;
    for (int i = 0; i < ms; ++i) xa[ma] = xs[i], aa[ma++] = as[i];
    for (int i = 0; i < mu; ++i) xa[ma] = xu[i], aa[ma++] = au[i];
    const int s2 =
        vf_fit_power_law_corrected(xa, aa, ma, c->fold_umax * (1 + 1e-3), &sb, &se, NULL, &scc);
    tap_ok(s2 == VF_OK && fabs(sb - 0.5) > fabs(wb - 0.5),
           "with u_c off by 1e-3 the corrected one-sided fit gives %.5f +- %.5f", sb, se);
  }
  /* Newton converges quadratically from a perturbed solution. */
  {
    const int n = 63;
    bratu b = {n, 1.0 / (n + 1)};
    vf_residual_system sys = {n, bratu_residual, bratu_jacobian, &b};
    double u[63] = {0};
    vf_newton_options o;
    vf_newton_options_default(&o);
    o.tol = 1e-11; /* G carries 1/h^2 ~ 4e3: round-off floor ~1e-12 */
    vf_newton_report rep;
    vf_newton_solve(&sys, 2.0, u, &o, &rep); /* lower branch at lambda = 2 */
    for (int i = 0; i < n; ++i) u[i] *= 1.3;
    st = vf_newton_solve(&sys, 2.0, u, &o, &rep);
    int quad = rep.n_residuals >= 4;
    for (int i = 1; i + 1 < rep.n_residuals; ++i)
      if (rep.residual[i] < 1e-3 && rep.residual[i + 1] > 1e-10)
        quad &=
            rep.residual[i + 1] < 10 * rep.residual[i] * rep.residual[i] / rep.residual[0] + 1e-11;
    char seq[256] = "";
    for (int i = 0; i < rep.n_residuals; ++i) {
      size_t len = strlen(seq);
      snprintf(seq + len, sizeof seq - len, " %.1e", rep.residual[i]);
    }
    tap_ok(st == VF_OK && quad, "Newton quadratic: residuals%s", seq);
    /* Chord (simplified) Newton near the solution: the same solution with one
     * Jacobian. */
    double full[63], ch[63];
    vf_newton_solve(&sys, 2.0, u, &o, &rep);
    for (int i = 0; i < n; ++i) full[i] = u[i], ch[i] = u[i] * 1.01;
    vf_newton_report rf, rc;
    for (int i = 0; i < n; ++i) u[i] = ch[i];
    const int sf = vf_newton_solve(&sys, 2.0, u, &o, &rf);
    vf_newton_options oc = o;
    oc.chord = 1;
    const int sc = vf_newton_solve(&sys, 2.0, ch, &oc, &rc);
    double d = 0.0;
    for (int i = 0; i < n; ++i) d = fmax(d, fabs(ch[i] - full[i]));
    tap_ok(sf == VF_OK && sc == VF_OK && d < 1e-12 && rc.jacobians == 1 && rf.jacobians > 1 &&
               rc.chord_rejected == 0,
           "chord Newton from u * 1.01: the same solution (%.1e) with %d Jacobian against %d, "
           "%d residuals",
           d, rc.jacobians, rf.jacobians, rc.n_residuals);
  }
  /* Chord Newton far from the root of y^2 - 4 from y = 10: the Jacobian at 10 contracts
   * a chord step by |1 - 4/20| = 0.8 only, so steps are rejected and the Jacobian
   * is evaluated again; it converges to 2. */
  {
    vf_residual_system sys = {1, square_residual, square_jacobian, NULL};
    vf_newton_options oc;
    vf_newton_options_default(&oc);
    oc.chord = 1;
    vf_newton_report rc;
    double y = 10.0;
    st = vf_newton_solve(&sys, 0.0, &y, &oc, &rc);
    tap_ok(st == VF_OK && fabs(y * y - 4.0) <= oc.tol && rc.chord_rejected > 0,
           "chord Newton from y = 10 on y^2 = 4: y = %.15g, %d Jacobians, %d chord steps "
           "rejected",
           y, rc.jacobians, rc.chord_rejected);
  }
  /* The roundoff floor: Newton stops converged on a floor within VF_NEWTON_FLOOR tol
   * (3 tol here) reached by a small step or by a large one that cut the residual
   * tenfold, and fails on a floor above it (1e3 tol), keeping y. */
  {
    double f = 1.5e-10, y[2] = {1.0 + 1e-8, 1.0};
    vf_residual_system sys = {2, floor_residual, floor_jacobian, &f};
    vf_newton_options o;
    vf_newton_options_default(&o);
    o.tol = 1e-10;
    vf_newton_report rep;
    st = vf_newton_solve(&sys, 0.0, y, &o, &rep);
    tap_ok(st == VF_OK && fabs(y[0] - 1.0) <= 3e-10 && rep.final_residual > o.tol &&
               rep.final_residual <= VF_NEWTON_FLOOR * o.tol,
           "Newton converged on a floor of 3 tol: y - 1 = %.1e, residual %.1e", y[0] - 1.0,
           rep.final_residual);
    y[0] = 1.0 + 1e-8, y[1] = 1.0 + 1e-4;
    st = vf_newton_solve(&sys, 0.0, y, &o, &rep);
    tap_ok(st == VF_OK && fabs(y[1] - 1.0) <= 1e-12,
           "and after a step of 1e-4 along a soft direction: y2 - 1 = %.1e (%d iterations)",
           y[1] - 1.0, rep.iterations);
    f = 5e-8, y[0] = 1.0 + 1e-8, y[1] = 1.0;
    st = vf_newton_solve(&sys, 0.0, y, &o, &rep);
    tap_ok(st == VF_ENOCONV && y[0] == 1.0 + 1e-8,
           "Newton fails on a floor of 1e3 tol, y kept (%s)", vf_status_string(st));
  }
  /* The predictors' order on the circle, steps fixed by the callback at h and h/2
   * from lambda = 0 to 0.8: the predictor's distance to the point, after the
   * first steps, falls 4x (tangent, O(h^2)) and 16x (Hermite, O(h^4)). */
  {
    vf_residual_system sys = {1, circle_residual, circle_jacobian, NULL};
    double dist[2][2] = {{0, 0}, {0, 0}};
    int held = 1;
    for (int pred = 0; pred < 2; ++pred)
      for (int r = 0; r < 2; ++r) {
        vf_continuation_options co;
        vf_continuation_options_default(&co);
        co.newton.tol = 1e-14;
        co.predictor = pred;
        co.ds = r ? 0.05 : 0.1;
        co.ds_max = 1.0;
        co.lambda_end = 0.8;
        fixed_step f = {.step = co.ds};
        double y = 1.0, lambda = 0.0;
        vf_continuation_report rep;
        int st = vf_continuation_run(&sys, &y, &lambda, +1, &co, fixed_step_point, &f, &rep);
        /* the point at lambda_end is landed on, not predicted: left out */
        for (int k = 2; k + 1 < f.count; ++k) dist[pred][r] = fmax(dist[pred][r], f.distance[k]);
        for (int k = 0; k + 1 < f.count; ++k) held = held && fabs(f.taken[k] - co.ds) < 1e-15;
        if (st || f.count < 6) dist[pred][r] = NAN;
      }
    const double rt = dist[0][0] / dist[0][1], rh = dist[1][0] / dist[1][1];
    tap_ok(held && rt > 3.6 && rt < 4.4 && fabs(dist[0][0] / 0.005 - 1.0) < 0.1,
           "circle: tangent predictor misses by %.3e at ds = 0.1 (ds^2/2 = 5e-3), %.3e at 0.05: "
           "ratio %.2f (h^2: 4); the steps are the callback's",
           dist[0][0], dist[0][1], rt);
    tap_ok(
        rh > 13.0 && rh < 20.0 && dist[1][0] < 0.02 * dist[0][0],
        "circle: Hermite predictor misses by %.3e at ds = 0.1, %.3e at 0.05: ratio %.2f (h^4: 16)",
        dist[1][0], dist[1][1], rh);
  }
  /* The corrector's three ways on sinh(4 y) = lambda with the Hermite predictor and
   * the same fixed steps (so the same hyperplanes and the same points): plain chord
   * iterations on the last point's Jacobian (plain_chord = 1) contract only linearly,
   * up to a dozen a point; Broyden's updates of that Jacobian (the default) make them
   * superlinear for no more Jacobians; a Jacobian at the predicted point
   * (corrector_jacobian = 1) needs two to four Newton iterations for one more
   * Jacobian a point. */
  {
    vf_residual_system sys = {1, sinh_residual, sinh_jacobian, NULL};
    fixed_step f[3];
    int jacobians[3] = {0, 0, 0}, sum[3] = {0, 0, 0}, most[3] = {0, 0, 0}, ok = 1;
    for (int way = 0; way < 3; ++way) {
      vf_continuation_options co;
      vf_continuation_options_default(&co);
      co.newton.tol = 1e-13;
      co.predictor = 1;
      co.plain_chord = way == 0;
      co.corrector_jacobian = way == 2;
      co.ds = 0.3;
      co.max_points = 21;
      memset(&f[way], 0, sizeof f[way]);
      f[way].step = co.ds;
      double y = 0.0, lambda = 0.0;
      vf_continuation_report rep;
      ok = ok && vf_continuation_run(&sys, &y, &lambda, +1, &co, fixed_step_point, &f[way], &rep) ==
                     VF_OK;
      jacobians[way] = rep.jacobians;
      for (int k = 0; k < f[way].count; ++k) {
        sum[way] += f[way].iterations[k];
        most[way] = f[way].iterations[k] > most[way] ? f[way].iterations[k] : most[way];
      }
    }
    double diff = 0.0;
    ok = ok && f[0].count == 20 && f[1].count == 20 && f[2].count == 20;
    for (int way = 1; ok && way < 3; ++way)
      for (int k = 0; k < f[0].count; ++k)
        diff = fmax(diff, fmax(fabs(f[0].point[k][0] - f[way].point[k][0]),
                               fabs(f[0].point[k][1] - f[way].point[k][1])));
    tap_ok(ok && diff < 1e-10 && most[0] >= 8 && 3 * sum[1] < 2 * sum[0] &&
               jacobians[1] <= jacobians[0] && most[2] <= 4 && sum[2] < sum[1],
           "sinh(4y) = lambda, 20 fixed steps of 0.3, the same points to %.1e: chord %d iterations "
           "(at most %d, %d Jacobians), Broyden %d (at most %d, %d Jacobians), the Jacobian at the "
           "predicted point %d (at most %d, %d Jacobians)",
           diff, sum[0], most[0], jacobians[0], sum[1], most[1], jacobians[1], sum[2], most[2],
           jacobians[2]);
  }
  /* The barrier near a saddle-node (vf_fit_power_law_regular): the work between the
   * roots of F(u) = x - u^2 + g u^3, exactly by the antiderivative at the roots found
   * by bisection, for x = 1 - rate/rate_c from 0.005 to 0.2 (as a barrier sweep has
   * them): the plain fit's exponent drifts off 3/2, the regular series' does not. */
  {
    const double g = 0.8;
    double xs[20], ws[20];
    for (int i = 0; i < 20; ++i) {
      const double xv = 0.005 + (0.2 - 0.005) * i / 19.0;
      double r[2];
      for (int side = 0; side < 2; ++side) { /* the roots near -+sqrt(x) */
        double lo = side ? 0.0 : -2.0 * sqrt(xv), hi = side ? 2.0 * sqrt(xv) : 0.0;
        for (int it = 0; it < 200; ++it) {
          const double mid = 0.5 * (lo + hi), f = xv - mid * mid + g * mid * mid * mid;
          if ((f > 0.0) == (side == 0))
            hi = mid;
          else
            lo = mid;
        }
        r[side] = 0.5 * (lo + hi);
      }
      /* int F du = x u - u^3/3 + g u^4/4 */
      const double W1 = xv * r[1] - r[1] * r[1] * r[1] / 3.0 + g * pow(r[1], 4) / 4.0;
      const double W0 = xv * r[0] - r[0] * r[0] * r[0] / 3.0 + g * pow(r[0], 4) / 4.0;
      xs[i] = xv;
      ws[i] = W1 - W0;
    }
    double bp, ep, Ap, br, er, Ar;
    int s1 = vf_fit_power_law(xs, ws, 20, 0.0, &bp, &ep, &Ap);
    int s2 = vf_fit_power_law_regular(xs, ws, 20, &br, &er, &Ar);
    tap_ok(s1 == VF_OK && s2 == VF_OK && fabs(br - 1.5) < 3e-3 && fabs(br - 1.5) <= er &&
               fabs(bp - 1.5) > 10.0 * fabs(br - 1.5) && fabs(Ar / (4.0 / 3.0) - 1.0) < 1e-2,
           "saddle-node work W(x) ~ (4/3) x^(3/2) (1 + O(x)), x = 0.005..0.2: regular series "
           "exponent %.6f +- %.1e, prefactor %.5f (4/3); plain fit %.4f",
           br, er, Ar, bp);
  }
  free(c);
  return tap_done();
}
