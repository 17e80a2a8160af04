/* The saddle of a barrier is a saddle of the dynamics (pulling.h, spectrum.h): in
 * the discrete model of the v = 0.5 prolate at N = 24 (as tests/test_barrier), the
 * stationary state where the pulling path's force returns to zero has exactly one
 * unstable symmetric mode, and the stable state it started from has none. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* 1 - rate/rate_c: the discrete model's paths fold in L_p near L = 5.8, so its
 * saddles lie within about 1e-2 of the fold */
#define FOLD_DISTANCE 3e-3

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

/* Unstable shape modes (growth rate above `floor`) of a symmetric stationary state. */
static int unstable_modes(vf_flow *flow, const vf_shape *shape, double rate, double floor,
                          double *leading) {
  vf_spectrum_options so;
  vf_spectrum_options_default(&so);
  so.jacobian = vf_flow_jacobian;
  so.parity = VF_PARITY_SYM;
  vf_spectrum sp;
  if (vf_spectrum_compute(vf_flow_velocity, flow, shape, rate, &so, &sp)) return -1;
  int count = 0;
  *leading = -1e300;
  for (int k = 0; k < sp.count; ++k) {
    if (sp.modes[k].kind != VF_MODE_SHAPE) continue;
    if (sp.modes[k].re > *leading) *leading = sp.modes[k].re;
    if (sp.modes[k].re > floor) count++;
  }
  return count;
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

  const double r = (1.0 - FOLD_DISTANCE) * rec.rate_c;
  vf_pulling_options o;
  vf_pulling_options_default(&o);
  o.area = eq.area;
  o.volume = eq.volume;
  o.continuation.ds_max = 0.02;
  o.newton.tol = 1e-12;
  o.continuation.newton.tol = 1e-12;
  o.tail_max = 0.0; /* the discrete model */
  o.pole_length_max = 6.0 * eq.half_length;
  o.length_max = 1e300;
  vf_pulling_path path;
  vf_pulling_path_alloc(&path);
  vf_barrier_result res;
  memset(&res, 0, sizeof res);
  if (!st) st = vf_pulling_barrier(&flow, &rec.stable, r, &o, &path, &res);
  tap_ok(st == VF_OK && res.found && res.length_saddle > res.length_stable,
         "1 - rate/rate_c = %g: barrier %.8g kappa, L_stable %.8f, L_saddle %.8f (%d path points)",
         FOLD_DISTANCE, res.barrier, res.length_stable, res.length_saddle, path.count);
  if (path.count > 0)
    printf("# last path point: L = %.6f, force %.6g, applied %.6g, reason %d, N %d\n",
           path.points[path.count - 1].length, path.points[path.count - 1].force,
           path.points[path.count - 1].force_applied, path.reason,
           path.points[path.count - 1].harmonics);
  vf_pulling_path_free(&path);
  if (st || !res.found) {
    vf_flow_free(&flow);
    return tap_done();
  }

  double lead_saddle, lead_stable;
  const int n_saddle = unstable_modes(&flow, &res.saddle, r, 0.0, &lead_saddle);
  const int n_stable = unstable_modes(&flow, &res.stable, r, 0.0, &lead_stable);
  tap_ok(n_saddle == 1 && lead_saddle > 0.0,
         "the saddle has exactly one unstable symmetric mode (%d; growth rate %.6g)", n_saddle,
         lead_saddle);
  tap_ok(n_stable == 0 && lead_stable < 0.0,
         "the stable state has none (%d; leading growth rate %.6g)", n_stable, lead_stable);

  /* vf_stationary_branch_to (stationary.h): from the saddle, on the unstable branch, to a
   * lower rate the walk goes back through the fold and down the stable branch; from the
   * stable state it goes straight down.  Two routes to one state. */
  const double to = 0.9 * rec.rate_c;
  vf_shape via_fold = res.saddle, direct = res.stable;
  const int s1 = vf_stationary_branch_to(vf_flow_velocity, &flow, &via_fold, r, to, &bo, 0, NULL);
  const int s2 = vf_stationary_branch_to(vf_flow_velocity, &flow, &direct, r, to, &bo, 0, NULL);
  double L1 = 0.0, L2 = 0.0, lead_to = 0.0;
  vf_pulling_length(&via_fold, &L1);
  vf_pulling_length(&direct, &L2);
  const int n_to = s1 ? -1 : unstable_modes(&flow, &via_fold, to, 0.0, &lead_to);
  tap_ok(s1 == VF_OK && s2 == VF_OK && fabs(L1 - L2) < 1e-8 && n_to == 0,
         "branch to 0.9 rate_c from the saddle (through the fold) and from the stable state: L "
         "= %.10f and %.10f, stable (leading growth rate %.4g)",
         L1, L2, lead_to);
  /* towards a rate above the fold with stop_at_fold: the fold's rate, as the branch found */
  double fold_rate = 0.0;
  vf_shape up = res.stable;
  const int s3 = vf_stationary_branch_to(vf_flow_velocity, &flow, &up, r, 1.01 * rec.rate_c, &bo, 1,
                                         &fold_rate);
  tap_ok(s3 == VF_EDOMAIN && fabs(fold_rate - rec.rate_c) < 1e-7 * rec.rate_c,
         "branch to 1.01 rate_c stops at the fold: VF_EDOMAIN, rate %.10f against %.10f", fold_rate,
         rec.rate_c);
  /* and where the branch cannot start: bad arguments, the shape unchanged */
  tap_ok(vf_stationary_branch_to(vf_flow_velocity, &flow, &up, r, r, &bo, 0, NULL) == VF_EINVAL &&
             vf_stationary_branch_to(vf_flow_velocity, &flow, &up, r, NAN, &bo, 0, NULL) ==
                 VF_EINVAL,
         "branch to the rate it starts at, or to NaN: VF_EINVAL");

  vf_flow_free(&flow);
  return tap_done();
}
