/* Barriers at a fold of the stationary branch (pulling.h, vf_pulling_barrier):
 * the v = 0.5 prolate at N = 24 (a discrete model whose shapes near the fold
 * are not converged, coefficient tail ~1e-3: the test checks the algorithm,
 * not the physics).  Just below the fold the path from the stable state
 * finds the force back at zero at the saddle, which is the unstable
 * stationary state of the branch; the barrier computed from the saddle
 * (downwards) is the same; and it scales as (1 - rate/rate_c)^(3/2), the
 * saddle-node normal form. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct record {
  vf_shape stable; /* the last branch point before the fold */
  double rate_c;
  int have;
} record;

static int on_point(void *ctx, const vf_stationary_point *p) {
  record *r = ctx;
  if (p->is_fold) {
    r->rate_c = p->rate;
    return 0;
  }
  if (r->rate_c == 0.0) {
    r->stable = *p->shape;
    r->have = 1;
  }
  return 0;
}

/* What options.stable_callback heard, and when (after how many path points). */
typedef struct stable_heard {
  int calls, points, points_at_call;
  vf_shape shape;
  double length;
} stable_heard;

static int count_point(void *ctx, const vf_pull_point *p) {
  (void)p;
  ((stable_heard *)ctx)->points++;
  return 0;
}

static int hear_stable(void *ctx, const vf_shape *stable, double length) {
  stable_heard *h = ctx;
  h->calls++;
  h->points_at_call = h->points;
  h->shape = *stable;
  h->length = length;
  return 0;
}

/* The same coefficients. */
static int same_shape(const vf_shape *a, const vf_shape *b) {
  if (a->n_harmonics != b->n_harmonics) return 0;
  for (int j = 0; j <= a->n_harmonics; ++j)
    if (a->rho[j] != b->rho[j] || a->z[j] != b->z[j]) return 0;
  return 1;
}

int main(void) {
  gsl_set_error_handler_off();
  vf_equilibrium eq;
  int st = vf_equilibrium_solve(0.5, VF_BRANCH_PROLATE, NULL, NULL, &eq);
  vf_shape s = eq.shape;
  vf_shape_resample(&s, 24);
  vf_flow flow;
  vf_flow_alloc(&flow, 0);
  vf_stationary_branch_options bo;
  vf_stationary_branch_options_default(&bo);
  bo.stationary.jacobian = vf_flow_jacobian;
  bo.stationary.area = eq.area;
  bo.stationary.volume = eq.volume;
  if (!st) st = vf_stationary_solve(vf_flow_velocity, &flow, &s, 0.0, &bo.stationary, NULL);
  double rate = 0.0;
  bo.continuation.lambda_end = 5.0;
  bo.continuation.ds = 0.1;
  bo.continuation.ds_max = 0.5;
  bo.continuation.stop_after_folds = 1;
  record rec;
  memset(&rec, 0, sizeof rec);
  vf_continuation_report rep;
  if (!st)
    st = vf_stationary_continue(vf_flow_velocity, &flow, &s, &rate, &bo, on_point, &rec, &rep);
  tap_ok(st == VF_OK && rep.folds == 1 && rec.have, "v = 0.5, N = 24: fold at rate_c = %.10f",
         rec.rate_c);
  /* a few points further on the unstable side (the Jacobian is singular at the fold) */
  bo.continuation.stop_after_folds = 0;
  bo.continuation.max_points = 3;
  bo.continuation.lambda_end = 0.0;
  bo.continuation.ds = 0.005;
  bo.continuation.ds_max = 0.005;
  if (!st) st = vf_stationary_continue(vf_flow_velocity, &flow, &s, &rate, &bo, NULL, NULL, &rep);
  const vf_shape past_fold = s;

  vf_pulling_options o;
  vf_pulling_options_default(&o);
  o.area = eq.area;
  o.volume = eq.volume;
  o.continuation.ds_max = 0.02;
  /* Newton to 1e-12: at 1e-10 the two paths' barriers differ by 3e-9 (3e-7 of it),
   * the constrained states' own error, above the rule's (1e-11) */
  o.newton.tol = 1e-12;
  o.continuation.newton.tol = 1e-12;
  o.tail_max = 0.0; /* the discrete model, resolved or not */
  o.pole_length_max = 3.0 * eq.half_length;
  o.length_max = 1e300;
  const double delta[2] = {1e-3, 3e-3};
  double bar[2] = {0, 0};
  for (int q = 0; q < 2; ++q) {
    const double r = rec.rate_c * (1.0 - delta[q]);
    vf_pulling_path path;
    vf_pulling_path_alloc(&path);
    vf_barrier_result res;
    stable_heard heard;
    memset(&heard, 0, sizeof heard);
    vf_pulling_options oq = o;
    oq.callback = count_point;
    oq.callback_ctx = &heard;
    oq.stable_callback = hear_stable;
    oq.stable_ctx = &heard;
    st = vf_pulling_barrier(&flow, &rec.stable, r, &oq, &path, &res);
    bar[q] = res.barrier;
    /* a sweep starts its next rate from the stable state as soon as Newton has it */
    tap_ok(st == VF_OK && heard.calls == 1 && heard.points_at_call == 0 && heard.points > 1 &&
               same_shape(&heard.shape, &res.stable) && heard.length == res.length_stable,
           "the stable state handed over once, before the path's first point callback of %d: "
           "L = %.8f",
           heard.points, heard.length);
    tap_ok(st == VF_OK && res.found && !res.started_at_saddle && res.barrier > 0.0,
           "1 - rate/rate_c = %g: barrier %.10g kappa (error estimate %.1e), L_stable %.8f, "
           "L_saddle %.8f, %d path points",
           delta[q], res.barrier, res.barrier_error, res.length_stable, res.length_saddle,
           path.count);
    if (q == 0) {
      /* the saddle is the unstable stationary state of the branch */
      vf_shape u = past_fold;
      vf_stationary_options so = bo.stationary;
      vf_stationary_report srep;
      double Lpf;
      vf_pulling_length(&u, &Lpf);
      int su = vf_stationary_solve(vf_flow_velocity, &flow, &u, r, &so, &srep);
      double Lu;
      vf_pulling_length(&u, &Lu);
      printf("# Newton from the unstable branch point at L = %.8f: %d iterations, max |v.n| %.1e, "
             "multipliers %.1e %.1e\n",
             Lpf, srep.newton.iterations, srep.max_normal_velocity, srep.multipliers[0],
             srep.multipliers[1]);
      tap_ok(su == VF_OK && fabs(Lu - res.length_saddle) < 1e-8 * Lu,
             "L_saddle %.10f = L of the unstable branch state %.10f", res.length_saddle, Lu);
      /* the same barrier from the saddle, downwards */
      vf_pulling_path p2;
      vf_pulling_path_alloc(&p2);
      vf_barrier_result r2;
      memset(&heard, 0, sizeof heard);
      int s2 = vf_pulling_barrier(&flow, &u, r, &oq, &p2, &r2);
      /* the path up from the saddle stops at its first point (dF/dL < 0 there), which the
       * path down reports again: the callback hears of the path kept */
      tap_ok(s2 == VF_OK && heard.calls == 1 && heard.points == p2.count &&
                 heard.points_at_call == heard.points && same_shape(&heard.shape, &r2.stable) &&
                 heard.length == r2.length_stable,
             "from the saddle: the %d points down, the stable state handed over at the end",
             p2.count);
      const double tol = 10.0 * (res.barrier_error + r2.barrier_error) + 1e-10;
      tap_ok(s2 == VF_OK && r2.found && r2.started_at_saddle &&
                 fabs(r2.barrier - res.barrier) < tol &&
                 fabs(r2.length_stable - res.length_stable) < 1e-8 * res.length_stable,
             "from the saddle: barrier %.10g (difference %.1e, tolerance %.1e), L_stable %.8f",
             r2.barrier, r2.barrier - res.barrier, tol, r2.length_stable);
      vf_pulling_path_free(&p2);
    }
    vf_pulling_path_free(&path);
  }
  const double beta = log(bar[1] / bar[0]) / log(delta[1] / delta[0]);
  tap_ok(fabs(beta - 1.5) < 0.15,
         "barrier ~ (1 - rate/rate_c)^beta near the fold: beta = %.4f (saddle-node: 3/2; the "
         "paper's section 2.2 states 1/2)",
         beta);
  vf_flow_free(&flow);
  return tap_done();
}
