/* The gauge's neck along a pulling path (pulling.h, follow_neck): the v = 0.5
 * prolate at rate 0.9, whose stationary shape has a neck between its tube and
 * end bulbs, pulled from L = 5.67 to L_p + 0.8.  As the tube lengthens its necks
 * move towards the poles in tau.  With follow_neck the neck term is placed again
 * where the neck is, the path's work is the same physical quantity (it does not
 * depend on the parametrisation), and at a given N it is closer to a finer
 * resolution's value than with the neck term left where the start had it. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The path from `start` (a stationary state in the gauge of `flow`) resampled to N,
 * at fixed N, to L_p = lp_end; work and L at the end, the neck moves. */
static int run(vf_flow *flow, const vf_shape *start, int N, double rate, double lp_end, int follow,
               double area, double volume, double *work, double *length, int *moves,
               double *neck_end, double *neck_located) {
  vf_shape s = *start;
  int st = vf_shape_resample(&s, N);
  if (st) return st;
  vf_pulling_options o;
  vf_pulling_options_default(&o);
  o.area = area;
  o.volume = volume;
  o.length_max = 1e300;
  o.continuation.lambda_end = lp_end;
  o.stop_at_zero_force = 0;
  o.tail_max = 0.0;
  o.work_tol = 1e-9;
  o.follow_neck = follow;
  vf_pulling_path path;
  vf_pulling_path_alloc(&path);
  const double neck0 = flow->gauge.neck_position;
  st = vf_pulling_follow(flow, &s, rate, 0.0, +1, &o, &path);
  if (!st && (path.count < 2 || path.reason != 4)) st = VF_ENOCONV;
  if (!st) {
    *work = path.points[path.count - 1].work;
    *length = path.points[path.count - 1].length;
    *moves = path.neck_moves;
    *neck_end = flow->gauge.neck_position;
    vf_gauge_profile g = flow->gauge;
    st = vf_gauge_locate_neck(&path.last_shape, &g, NULL);
    *neck_located = g.neck_position;
  }
  flow->gauge.neck_position = neck0;
  vf_pulling_path_free(&path);
  return st;
}

int main(void) {
  gsl_set_error_handler_off();
  vf_equilibrium eq;
  int st = vf_equilibrium_solve(0.5, VF_BRANCH_PROLATE, NULL, NULL, &eq);
  vf_shape s = eq.shape;
  if (!st) st = vf_shape_resample(&s, 32);
  vf_flow flow;
  vf_flow_alloc(&flow, 0);
  flow.gauge.grading = 0.5;
  vf_stationary_branch_options bo;
  vf_stationary_branch_options_default(&bo);
  bo.stationary.jacobian = vf_flow_jacobian;
  bo.stationary.area = eq.area;
  bo.stationary.volume = eq.volume;
  if (!st) st = vf_shape_reparametrise(&s, flow.gauge.grading);
  if (!st) st = vf_stationary_solve(vf_flow_velocity, &flow, &s, 0.0, &bo.stationary, NULL);
  const double rate = 0.9;
  double r = 0.0;
  bo.continuation.lambda_end = rate;
  bo.continuation.ds = 0.1;
  bo.continuation.ds_max = 0.5;
  vf_continuation_report rep;
  if (!st) st = vf_stationary_continue(vf_flow_velocity, &flow, &s, &r, &bo, NULL, NULL, &rep);
  /* the neck term (density 5) at the neck of the stationary state, which is then
   * solved again in that gauge */
  vf_gauge_profile g = flow.gauge;
  g.neck_density = 5.0;
  g.neck_position = 0.25;
  g.neck_width = VF_GAUGE_NECK_WIDTH;
  double arc = 0.0;
  if (!st) st = vf_gauge_locate_neck(&s, &g, &arc);
  if (!st) st = vf_shape_reparametrise_profile(&s, &g);
  flow.gauge.neck_density = g.neck_density;
  flow.gauge.neck_position = g.neck_position;
  flow.gauge.neck_width = g.neck_width;
  if (!st) st = vf_stationary_solve(vf_flow_velocity, &flow, &s, rate, &bo.stationary, NULL);
  double lp0 = 0.0, L0 = 0.0;
  if (!st) st = vf_pulling_moment(&flow, &s, eq.volume, NULL, &lp0, NULL);
  if (!st) st = vf_pulling_length(&s, &L0);
  tap_ok(st == VF_OK && fabs(r - rate) < 1e-12,
         "v = 0.5 at rate %g, N = 32: stationary, L = %.8f, L_p = %.8f, neck at tau = %.6f (arc "
         "length %.4f from the pole)",
         r, L0, lp0, g.neck_position, arc);
  if (st) return tap_done();
  const double lp_end = lp0 + 0.8;
  /* the same path at N = 40 with the neck fixed and followed, and at N = 96 (fixed) */
  double w[3] = {0, 0, 0}, len[3] = {0, 0, 0}, ne[3] = {0, 0, 0}, nl[3] = {0, 0, 0};
  int mv[3] = {0, 0, 0};
  const int N[3] = {40, 40, 96}, follow[3] = {0, 1, 0};
  int ok = 1;
  for (int q = 0; q < 3; ++q) {
    const int sq = run(&flow, &s, N[q], rate, lp_end, follow[q], eq.area, eq.volume, &w[q], &len[q],
                       &mv[q], &ne[q], &nl[q]);
    printf("# N = %d, follow_neck %d: work %.10f, L %.8f, %d neck moves, neck at the end %.6f, "
           "located %.6f (status %d)\n",
           N[q], follow[q], w[q], len[q], mv[q], ne[q], nl[q], sq);
    if (sq) ok = 0;
  }
  tap_ok(ok && mv[0] == 0 && mv[1] >= 1 && fabs(ne[1] - nl[1]) < 0.25 * VF_GAUGE_NECK_WIDTH &&
             fabs(nl[0] - g.neck_position) > 0.25 * VF_GAUGE_NECK_WIDTH,
         "the neck moved from %.6f to %.6f: followed %d times, within %.1e of the last shape's "
         "neck (a quarter width: %.3f)",
         g.neck_position, nl[0], mv[1], fabs(ne[1] - nl[1]), 0.25 * VF_GAUGE_NECK_WIDTH);
  const double e_fixed = fabs(w[0] - w[2]), e_follow = fabs(w[1] - w[2]);
  tap_ok(ok && e_follow < 0.5 * e_fixed,
         "work to L_p + 0.8 at N = 40, against N = 96 (%.10f): neck followed %.2e, fixed %.2e "
         "(relative)",
         w[2], e_follow / w[2], e_fixed / w[2]);
  vf_flow_free(&flow);
  return tap_done();
}
