/* The barrier sweep (barrier.h, vf_barrier_sweep) on three rates just below the fold of
 * the v = 0.5 prolate at N = 24 (the discrete model of tests/test_barrier.c, whose paths
 * there are short): each row is the barrier of a single vf_pulling_barrier call at its
 * rate from the branch's state (within the two error estimates), one thread and two
 * threads give the same rows, the shape is left at the last rate's stable state, and a
 * cancelled sweep leaves it unchanged. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define RATES 3

typedef struct record {
  vf_shape stable; /* the last branch point before the fold */
  double stable_rate, rate_c;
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
    r->stable_rate = p->rate;
    r->have = 1;
  }
  return 0;
}

/* What the sweep's callbacks heard. */
typedef struct heard {
  int calls[RATES], found[RATES], status[RATES];
  double barrier[RATES], error[RATES], length_stable[RATES], length_saddle[RATES];
  int side_by_side, points, cancel_at_rate;
  volatile int cancel;
} heard;

static int on_result(void *ctx, const vf_barrier_sweep_rate *r) {
  heard *h = ctx;
  if (r->index < 0 || r->index >= RATES) return VF_EINVAL;
  const int i = r->index;
  h->calls[i]++;
  h->status[i] = r->status;
  if (r->status) return VF_OK;
  h->found[i] = r->result->found && r->stationary->symmetric;
  h->barrier[i] = r->result->barrier;
  h->error[i] = r->result->barrier_error + r->result->resolution_error;
  h->length_stable[i] = r->result->length_stable;
  h->length_saddle[i] = r->result->length_saddle;
  return VF_OK;
}

static int on_progress(void *ctx, int index, double rate, int side_by_side,
                       const vf_pull_point *pt) {
  (void)rate;
  (void)pt;
  heard *h = ctx;
#ifdef _OPENMP
#pragma omp atomic
#endif
  h->points++;
  if (side_by_side) {
#ifdef _OPENMP
#pragma omp atomic write
#endif
    h->side_by_side = 1;
  }
  if (index == h->cancel_at_rate) h->cancel = 1;
  return VF_OK;
}

static int sweep(vf_flow *flow, const record *rec, const double *rates,
                 const vf_pulling_options *po, int threads, heard *h, vf_shape *shape,
                 double *shape_rate) {
  vf_barrier_sweep_options o;
  vf_barrier_sweep_options_default(&o);
  o.pulling = *po;
  o.threads = threads;
  o.result = on_result;
  o.progress = on_progress;
  o.cancel = &h->cancel;
  o.ctx = h;
  *shape = rec->stable;
  *shape_rate = rec->stable_rate;
  return vf_barrier_sweep(flow, shape, shape_rate, rates, RATES, &o);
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

  vf_pulling_options o;
  vf_pulling_options_default(&o);
  o.area = eq.area;
  o.volume = eq.volume;
  o.continuation.ds_max = 0.02;
  o.newton.tol = 1e-12;
  o.continuation.newton.tol = 1e-12;
  o.tail_max = 0.0; /* the discrete model, resolved or not */
  o.pole_length_max = 3.0 * eq.half_length;
  o.length_max = 1e300;
  const double delta[RATES] = {3e-3, 2e-3, 1e-3};
  double rates[RATES];
  for (int i = 0; i < RATES; ++i) rates[i] = rec.rate_c * (1.0 - delta[i]);

  /* the single calls, each from the branch's state */
  double bar[RATES], err[RATES], ls[RATES];
  for (int i = 0; i < RATES; ++i) {
    vf_pulling_path path;
    vf_pulling_path_alloc(&path);
    vf_barrier_result res;
    int si = vf_pulling_barrier(&flow, &rec.stable, rates[i], &o, &path, &res);
    bar[i] = si == VF_OK && res.found ? res.barrier : NAN;
    err[i] = res.barrier_error + res.resolution_error;
    ls[i] = res.length_stable;
    vf_pulling_path_free(&path);
  }

  heard one, two;
  memset(&one, 0, sizeof one);
  memset(&two, 0, sizeof two);
  one.cancel_at_rate = two.cancel_at_rate = -1;
  vf_shape last1, last2;
  double rate1, rate2;
  const int s1 = sweep(&flow, &rec, rates, &o, 1, &one, &last1, &rate1);
  const int s2 = sweep(&flow, &rec, rates, &o, 2, &two, &last2, &rate2);
  tap_ok(s1 == VF_OK && s2 == VF_OK && !one.side_by_side && one.points > RATES,
         "one thread: the rates one after the other (%d path points), status %d; two threads: "
         "status %d, %d path points%s",
         one.points, s1, s2, two.points, two.side_by_side ? ", side by side" : "");
  for (int i = 0; i < RATES; ++i) {
    const double tol = one.error[i] + err[i] + 1e-9 * fabs(bar[i]);
    tap_ok(one.calls[i] == 1 && one.status[i] == VF_OK && one.found[i] &&
               fabs(one.barrier[i] - bar[i]) <= tol &&
               fabs(one.length_stable[i] - ls[i]) <= 1e-8 * ls[i],
           "1 - rate/rate_c = %g: the sweep's barrier %.10g, the single call's %.10g "
           "(difference %.1e, errors %.1e + %.1e), L_stable %.10f",
           delta[i], one.barrier[i], bar[i], one.barrier[i] - bar[i], one.error[i], err[i],
           one.length_stable[i]);
    const double tol2 = one.error[i] + two.error[i] + 1e-9 * fabs(bar[i]);
    tap_ok(two.calls[i] == 1 && two.status[i] == VF_OK && two.found[i] &&
               fabs(two.barrier[i] - one.barrier[i]) <= tol2 &&
               fabs(two.length_stable[i] - one.length_stable[i]) <= 1e-8 * ls[i] &&
               fabs(two.length_saddle[i] - one.length_saddle[i]) <= 1e-8 * ls[i],
           "two threads: barrier %.10g (difference to one thread %.1e, tolerance %.1e), "
           "L_saddle %.10f against %.10f",
           two.barrier[i], two.barrier[i] - one.barrier[i], tol2, two.length_saddle[i],
           one.length_saddle[i]);
  }
  double L1 = 0.0, L2 = 0.0;
  vf_pulling_length(&last1, &L1);
  vf_pulling_length(&last2, &L2);
  tap_ok(rate1 == rates[RATES - 1] && rate2 == rates[RATES - 1] &&
             fabs(L1 - one.length_stable[RATES - 1]) <= 1e-12 * L1 &&
             fabs(L2 - two.length_stable[RATES - 1]) <= 1e-12 * L2,
         "the shape left at the last rate's stable state: L = %.10f (one thread), %.10f (two)", L1,
         L2);

  /* raised during rate 1's path: no rate after it, the shape as it was */
  heard cut;
  memset(&cut, 0, sizeof cut);
  cut.cancel_at_rate = 1;
  vf_shape kept;
  double kept_rate;
  const int sc = sweep(&flow, &rec, rates, &o, 1, &cut, &kept, &kept_rate);
  tap_ok(sc == VF_ECANCELLED && cut.calls[0] == 1 && cut.status[0] == VF_OK &&
             cut.status[1] == VF_ECANCELLED && cut.calls[2] == 0 && kept_rate == rec.stable_rate &&
             !memcmp(&kept, &rec.stable, sizeof kept),
         "cancelled in rate 1: %s, rate 2 not started, the shape unchanged", vf_status_string(sc));

  vf_barrier_sweep_options bad;
  vf_barrier_sweep_options_default(&bad);
  vf_shape x = rec.stable;
  double xr = rec.stable_rate;
  const double nan_rate[1] = {NAN};
  tap_ok(vf_barrier_sweep(&flow, &x, &xr, rates, 0, &bad) == VF_EINVAL &&
             vf_barrier_sweep(&flow, &x, &xr, nan_rate, 1, &bad) == VF_EINVAL &&
             vf_barrier_sweep(NULL, &x, &xr, rates, 1, &bad) == VF_EINVAL &&
             !memcmp(&x, &rec.stable, sizeof x),
         "no rates, a NaN rate, no provider: VF_EINVAL, the shape unchanged");
  vf_flow_free(&flow);
  return tap_done();
}
