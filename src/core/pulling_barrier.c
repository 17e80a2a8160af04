/* vesiflow: the energy barrier of a stationary state, from the stable state along
 * the force-extension path to the saddle (see pulling.h). */
#include "pulling_impl.h"
#include "vesiflow/dynamics.h"
#include "vesiflow/geometry.h"
#include "vesiflow/pulling.h"
#include "vesiflow/stationary.h"
#include "vesiflow/status.h"

#include <math.h>
#include <string.h>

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
  if (first && pt->dmu < 0.0)
    return VF__PULLING_STOP_SADDLE; /* the path down reports this point again */
  if (first && w->o->stable_callback) {
    const int st = w->o->stable_callback(w->o->stable_ctx, w->stable, pt->length);
    if (st) return st;
  }
  return w->o->callback ? w->o->callback(w->o->callback_ctx, pt) : VF_OK;
}

/* One barrier computation: the flow and rate, the caller's options, and the stationary
 * solver's and the path's derived from them. */
typedef struct barrier_run {
  vf_flow *flow;
  double rate;
  const vf_pulling_options *o;
  vf_stationary_options so;
  vf_pulling_options po;
  vf_pulling_path *path;
} barrier_run;

/* The solvers' options, with the constraints' values of o or those of `shape`. */
static int barrier_options(barrier_run *b, const vf_shape *shape) {
  const vf_pulling_options *o = b->o;
  vf_stationary_options_default(&b->so);
  b->so.newton = o->newton;
  b->so.fd_step = o->fd_step;
  b->so.jacobian = vf_flow_jacobian;
  double A0, V0;
  const int st = vf_dynamics_invariants(shape, 0, &A0, &V0, NULL, NULL, NULL, NULL);
  b->so.area = o->area > 0.0 ? o->area : A0;
  b->so.volume = o->volume > 0.0 ? o->volume : V0;
  b->po = *o;
  b->po.area = b->so.area;
  b->po.volume = b->so.volume;
  b->po.stop_at_zero_force = 1;
  return st;
}

/* The largest applied axial force on the path and the pole half-length there. */
static void largest_force(const vf_pulling_path *path, vf_barrier_result *r) {
  for (int k = 0; k < path->count; ++k)
    if (k == 0 || path->points[k].force_applied > r->force_max) {
      r->force_max = path->points[k].force_applied;
      r->length_force_max = path->points[k].length;
    }
}

/* The state Newton reached is the saddle (a negative stiffness dF/dL at the start): the
 * path goes down in L from it (the holding force is positive between the two states) to
 * the stable state, and the barrier is minus the work there. */
static int barrier_from_saddle(barrier_run *b, const vf_shape *saddle, vf_barrier_result *r) {
  vf_pulling_path *path = b->path;
  const vf_pulling_options *o = b->o;
  r->started_at_saddle = 1;
  vf_shape saddle0 = *saddle;
  vf_pulling_options down = b->po;
  down.callback = o->callback; /* the stable state comes at the end */
  down.callback_ctx = o->callback_ctx;
  down.length_max = 0.0; /* the default lower limit, L_p / 4 */
  down.pole_length_max = 0.0;
  int st = vf_pulling_follow(b->flow, &saddle0, b->rate, 0.0, -1, &down, path);
  if (st) return st;
  if (path->count < 2) return VF_ENOCONV;
  r->saddle = saddle0;
  r->length_saddle = path->points[0].length;
  r->weighted_saddle = path->points[0].weighted_length;
  r->e_saddle = path->points[0].e;
  largest_force(path, r);
  if (path->reason != 0) {
    double wmin = 0.0;
    for (int k = 0; k < path->count; ++k) wmin = fmin(wmin, path->points[k].work);
    r->barrier = -wmin; /* the work down from the saddle so far (a lower bound) */
    r->barrier_error = path->work_error;
    return VF_OK;
  }
  vf_shape st_shape = path->last_shape;
  double lp_s, w;
  st = path_end_state(b->flow, path, b->rate, &b->so, &b->po, &st_shape, &lp_s, &r->length_stable,
                      &w, &r->barrier_error);
  if (st) return st;
  vf_observables obs;
  st = vf_geometry_observables(&st_shape, 0, &obs);
  if (st) return st;
  r->barrier = -w;
  r->stable = st_shape;
  r->weighted_stable = lp_s;
  r->e_stable = obs.e;
  r->found = 1;
  return o->stable_callback ? o->stable_callback(o->stable_ctx, &r->stable, r->length_stable)
                            : VF_OK;
}

/* The state Newton reached is the stable state: the path has gone up in L from it until
 * the force returned to 0, at the saddle (or it stopped short of it: the barrier is then
 * the largest work met). */
static int barrier_to_saddle(barrier_run *b, const vf_shape *stable, vf_barrier_result *r) {
  vf_pulling_path *path = b->path;
  r->stable = *stable;
  r->length_stable = path->points[0].length;
  r->weighted_stable = path->points[0].weighted_length;
  r->e_stable = path->points[0].e;
  largest_force(path, r);
  double wmax = 0.0;
  for (int k = 0; k < path->count; ++k) wmax = fmax(wmax, path->points[k].work);
  if (path->reason != 0) {
    r->barrier = wmax;
    r->barrier_error = path->work_error;
    return VF_OK;
  }
  /* mu returned to 0 between the last two points: the saddle */
  vf_shape saddle = path->last_shape;
  double lp_s;
  int st = path_end_state(b->flow, path, b->rate, &b->so, &b->po, &saddle, &lp_s, &r->length_saddle,
                          &r->barrier, &r->barrier_error);
  if (st) return st;
  vf_observables obs;
  st = vf_geometry_observables(&saddle, 0, &obs);
  if (st) return st;
  r->weighted_saddle = lp_s;
  r->e_saddle = obs.e;
  r->saddle = saddle;
  r->found = 1;
  return VF_OK;
}

static int barrier_once(vf_flow *flow, const vf_shape *shape, double rate,
                        const vf_pulling_options *o, vf_pulling_path *path,
                        vf_barrier_result *res) {
  vf_barrier_result r;
  memset(&r, 0, sizeof r);
  const double saved = flow->pull_force;
  flow->pull_force = 0.0;
  barrier_run b;
  b.flow = flow;
  b.rate = rate;
  b.o = o;
  b.path = path;
  int st = barrier_options(&b, shape);
  vf_shape stable = *shape;
  stable_watch watch = {o, &stable, 0};
  b.po.callback = watch_stable;
  b.po.callback_ctx = &watch;
  if (!st) st = vf_stationary_solve(vf_flow_velocity, flow, &stable, rate, &b.so, NULL);
  if (!st) st = vf_pulling_follow(flow, &stable, rate, 0.0, +1, &b.po, path);
  if (st == VF__PULLING_STOP_SADDLE) st = VF_OK; /* one point, dmu < 0: below */
  if (!st && path->count < 1) st = VF_ENOCONV;
  if (!st) {
    const int odd = flow->pull_power % 2;
    if (odd) /* dF_s/ds = V0^2 dmu/dLambda (F_s = mu V0, s = Lambda/V0) */
      r.stiffness = path->points[0].dmu * b.po.volume * b.po.volume;
    if (path->points[0].dmu < 0.0 && odd) {
      /* the asymmetry: dF/ds < 0 at the state reached, which is unstable to the
       * asymmetric perturbation itself (past the crossing of its growth rate) */
      r.unstable_start = 1;
      r.stable = stable;
      r.length_stable = path->points[0].length;
      r.weighted_stable = path->points[0].weighted_length;
      r.e_stable = path->points[0].e;
    } else if (path->points[0].dmu < 0.0)
      st = barrier_from_saddle(&b, &stable, &r);
    else
      st = barrier_to_saddle(&b, &stable, &r);
  }
  flow->pull_force = saved;
  r.resolution_error = path->resolution_error;
  r.resolution_measured = path->resolution_measured;
  if (!st) *res = r;
  return st;
}

/* Near the fold (or the asymmetry's threshold) the saddle can lie within the
 * path's first few steps.  step_from_work_error holds those steps (its stencil is
 * short), and a path of under five points has no halving estimate: the work was
 * never held to work_tol, and its estimate (vf__pulling_path_integrate) is the lower rule's.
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
