/* vesiflow: force-extension paths, the continuation of the constrained states in the
 * length with N raised and the gauge moved along them (see pulling.h). */
#include "pulling_impl.h"
#include "vesiflow/dynamics.h"
#include "vesiflow/gauge.h"
#include "vesiflow/geometry.h"
#include "vesiflow/pulling.h"
#include "vesiflow/resolution.h"
#include "vesiflow/status.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct path_relay {
  vf__pulling_system *c;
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
  while (m < VF__PULLING_WORK_STENCIL && m <= k && pts[k - m].segment == pts[k].segment) ++m;
  if (m < 4) { /* no estimate yet: hold the step */
    if (bp->step < *bp->next_step) *bp->next_step = bp->step;
    return;
  }
  double error;
  vf__pulling_stencil_work(pts, k, k - m + 1, m, pts[k].weighted_length, &error);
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

static int path_reserve(vf_pulling_path *path) {
  if (path->count < path->capacity) return VF_OK;
  const int cap = path->capacity ? 2 * path->capacity : 64;
  vf_pull_point *q = realloc(path->points, (size_t)cap * sizeof *q);
  if (!q) return VF_ENOMEM;
  path->points = q;
  path->capacity = cap;
  return VF_OK;
}

/* pt's model_error where it replaces the point of the previous discrete model: the old
 * model's stretch, its points before this one (pulling.h, resolution_error). */
static void point_model_error(path_relay *r, vf_pull_point *pt) {
  vf_pulling_path *path = r->path;
  pt->model_error = 0.0;
  if (r->replacing) {
    const vf_pull_point *old = &r->replaced;
    int first = path->count;
    while (first > 0 && path->points[first - 1].segment == old->segment) --first;
    path->last_change = vf__pulling_model_change(old, pt);
    path->last_change_tail = old->tail;
    pt->model_error = vf__pulling_stretch_error(path->points, first, path->count - 1,
                                                pt->weighted_length, old->tail, path->last_change);
  }
  r->replacing = 0;
}

/* After the point pt (of shape s) is recorded: the next step from the work's error, and
 * whether the path stops there (a stop code) or goes on (VF_OK). */
static int stop_after_point(path_relay *r, const vf_branch_point *bp, const vf_pull_point *pt,
                            const vf_shape *shape) {
  const vf_pulling_path *path = r->path;
  const vf__pulling_system *c = r->c;
  const double L = pt->length;
  if (r->o->stop_at_zero_force) { /* on the applied force (the sign of mu) */
    /* between the stable state and the saddle the holding force is positive
     * whichever way the path runs; the stop is where it comes back through 0 */
    if (pt->force_applied > 0.0 && path->count > 1) r->positive_seen = 1;
    if (r->positive_seen && pt->force_applied <= 0.0) return VF__PULLING_STOP_ZERO;
  }
  if (bp->next_step && r->o->work_tol > 0.0) step_from_work_error(r, bp);
  if (bp->next_step) r->next_step = *bp->next_step;
  if (r->direction * (bp->lambda - r->length_max) > 0.0) return VF__PULLING_STOP_LENGTH;
  if (r->o->pole_length_max > 0.0 && r->direction * (L - r->o->pole_length_max) > 0.0)
    return VF__PULLING_STOP_LENGTH;
  const double tail = pt->tail;
  if (r->o->refine_tail > 0.0 && tail > r->o->refine_tail &&
      shape->n_harmonics < (r->o->max_harmonics > 0 ? r->o->max_harmonics : VF_MAX_HARMONICS))
    return VF__PULLING_STOP_REFINE;
  /* (not on the first point of a model: that is the point just placed) */
  if (following_neck(r->o, c->flow) && path->count > 1 &&
      path->points[path->count - 2].segment == r->segment) {
    vf_gauge_profile g;
    if (neck_profile(c->flow, shape, &g) == VF_OK && profile_drifted(c->flow, &g))
      return VF__PULLING_STOP_REGAUGE;
  }
  if (r->o->tail_max > 0.0 && tail > r->o->tail_max) return VF__PULLING_STOP_TAIL;
  if (path->count > 10) {
    const vf_pull_point *q = &path->points[path->count - 11];
    if (fabs(pt->weighted_length - q->weighted_length) < 1e-7 * fabs(pt->weighted_length) &&
        fabs(pt->mu) > fabs(q->mu))
      return VF__PULLING_STOP_STALL;
  }
  return VF_OK;
}

static int record_point(void *p, const vf_branch_point *bp) {
  path_relay *r = p;
  vf__pulling_system *c = r->c;
  vf_pulling_path *path = r->path;
  const int n = c->n, pw = c->flow->pull_power;
  if (bp->is_fold)
    return VF__PULLING_STOP_FOLD; /* L_p passes a fold: mu(Lambda) is not single valued */
  const double dl = bp->tangent[n + c->m];
  if (!(fabs(dl) > 0.0)) return VF__PULLING_STOP_FOLD;
  if (r->probe) {
    r->probe_slope = fabs(bp->tangent[n + 2] / dl);
    return VF__PULLING_STOP_PROBE;
  }
  vf_shape s = c->shape;
  vf_dynamics_unpack(bp->y, &s);
  vf_observables obs;
  double lam, lp, axial, L;
  int st = vf_geometry_observables(&s, 0, &obs);
  if (!st)
    st = vf__pulling_moments_eval(&c->mom, &s, pw, c->flow->pull_scale, c->volume0, &lam, &lp,
                                  &axial, NULL);
  if (!st) st = vf_pulling_length(&s, &L);
  if (st) return st;
  st = path_reserve(path);
  if (st) return st;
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
  point_model_error(r, pt);
  pt->work = path->count ? path->points[path->count - 1].work +
                               vf__pulling_step_work(path->points, path->count, path->count,
                                                     pt->weighted_length, NULL)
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
  return stop_after_point(r, bp, pt, &s);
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
  *change = vf__pulling_model_change(last, &now_pt);
  return VF_OK;
}

/* One call of vf_pulling_follow: the constrained system and its unknowns, the relay of
 * the path's points, and where the continuation goes on from. */
typedef struct path_run {
  vf_flow *flow;
  double rate;
  int direction;
  const vf_pulling_options *o;
  vf_pulling_path *path;
  vf__pulling_system c;
  double *x; /* the unknowns of c */
  path_relay relay;
  double lambda; /* L_p where the continuation (re)starts */
  vf_continuation_options run;
} path_run;

static int run_continuation(path_run *r, const vf_continuation_options *co) {
  vf_residual_system sys = {r->c.n + r->c.m, vf__pulling_residual, vf__pulling_jacobian, &r->c};
  return vf_continuation_run(&sys, r->x, &r->lambda, r->direction, co, record_point, &r->relay,
                             &r->path->continuation);
}

/* The profile's scale flow->pull_scale: L_p of the start, so that (z/l)^p is O(1) at the
 * ends; for the asymmetry the pole half-length of the start (s is O(1) for a shape with
 * all its volume at one end).  And the start's L_p (odd p: s) and axial force per unit
 * mu in that profile. */
static int start_scale(path_run *r, const vf_shape *shape, double *lp0, double *axial) {
  vf_flow *flow = r->flow;
  const int p = flow->pull_power;
  int st;
  if (p % 2) {
    st = vf_pulling_length(shape, lp0);
    if (!st && !(*lp0 > 0.0)) st = VF_EBADSHAPE;
    if (st) return st;
    flow->pull_scale = *lp0;
    return vf__pulling_moments_eval(&r->c.mom, shape, p, flow->pull_scale, r->c.volume0, NULL, lp0,
                                    axial, NULL);
  }
  st = vf__pulling_moments_eval(&r->c.mom, shape, p, 1.0, r->c.volume0, NULL, lp0, NULL, NULL);
  if (st) return st;
  flow->pull_scale = *lp0;
  return vf__pulling_moments_eval(&r->c.mom, shape, p, *lp0, r->c.volume0, NULL, NULL, axial, NULL);
}

/* The unknowns of the system at `shape` with the force density mu (after c.mu_scale is
 * set). */
static int pack_unknowns(path_run *r, const vf_shape *shape, double mu) {
  free(r->x);
  r->x = calloc((size_t)r->c.n + r->c.m, sizeof *r->x);
  if (!r->x) return VF_ENOMEM;
  vf_dynamics_pack(shape, r->x);
  r->x[r->c.n + 2] = mu / r->c.mu_scale;
  return VF_OK;
}

/* The force unknown scaled by the start's slope |dF/dL_p|, from the tangent at the first
 * point (the probe), so that all unknowns change at O(1) per unit L_p (the arclength
 * metric of continuation.h weighs them equally). */
static int probe_force_scale(path_run *r, double lp0) {
  vf_continuation_options co = r->o->continuation;
  co.max_points = 1;
  r->lambda = lp0;
  const int st = run_continuation(r, &co);
  if (st != VF__PULLING_STOP_PROBE) return st ? st : VF_ENOCONV;
  const double k = fmin(1e4, fmax(1e-2, r->relay.probe_slope));
  r->c.mu_scale *= k;
  r->x[r->c.n + 2] /= k;
  r->relay.probe = 0;
  return VF_OK;
}

/* The last point's shape in the next discrete model: at 1.5 N when `refining` (zero
 * padding is exact), in the gauge with the neck placed at its neck (follow_neck; a raise
 * places the neck too), or with its local profile (follow_local).  The shape is the same
 * curve to its coefficient tail (shape.h). */
static int next_model_shape(path_run *r, int refining, vf_shape *s) {
  const vf_pulling_options *o = r->o;
  vf_flow *flow = r->flow;
  if (refining) {
    const int cap = o->max_harmonics > 0 ? o->max_harmonics : VF_MAX_HARMONICS;
    int n2 = (3 * s->n_harmonics + 1) / 2;
    if (n2 > cap) n2 = cap;
    const int st = vf_shape_resample(s, n2);
    if (st) return st;
    r->path->refinements++;
  }
  vf_gauge_profile g;
  int prefer = 0, regauge = 0;
  if (refining && o->follow_local && flow->gauge.n_modes == 0 &&
      vf_resolution_prefer_local(s, &flow->gauge, o->refine_tail > 0.0 ? o->refine_tail : 1e-7, &g,
                                 &prefer) == VF_OK &&
      prefer)
    regauge = 1;
  else if (following_neck(o, flow) && neck_profile(flow, s, &g) == VF_OK)
    regauge = 1;
  if (regauge) {
    const int st = vf_shape_reparametrise_profile(s, &g);
    if (st) return st;
    flow->gauge = g;
    r->path->neck_moves++;
  }
  return VF_OK;
}

/* The last point solved again in the next discrete model (next_model_shape), replacing
 * it on the path; the continuation resumes from there.  Area, volume, the profile and
 * the force's scale are those of the start. */
static int resume_in_next_model(path_run *r, int refining) {
  vf_pulling_path *path = r->path;
  const vf_pull_point last = path->points[path->count - 1];
  vf_shape s = path->last_shape;
  int st = next_model_shape(r, refining, &s);
  if (st) return st;
  r->relay.segment++;
  const double mu_scale = r->c.mu_scale;
  vf_pulling_options ro = *r->o;
  ro.area = r->c.area0;
  ro.volume = r->c.volume0;
  vf__pulling_system_free(&r->c);
  st = vf__pulling_system_init(&r->c, r->flow, &s, r->rate, &ro);
  if (st) return st;
  r->c.mu_scale = mu_scale;
  st = pack_unknowns(r, &s, last.mu);
  if (st) return st;
  path->count--;
  r->relay.replacing = 1;
  r->relay.replaced = last;
  r->lambda = last.weighted_length;
  /* resume with the step the path had reached, not the first step: the start's
   * small steps are for the quadratic work there, and growing back from them by
   * 1.5 per point cost about ten points per raise.  (The arclength metric is
   * that of the packed coefficients, which the zero padding leaves unchanged.) */
  if (r->relay.next_step > 0.0)
    r->run.ds = fmin(fmax(r->relay.next_step, r->run.ds_min), r->run.ds_max);
  /* the padded point is within the truncation error of the solution at 1.5 N:
   * chord steps on one Jacobian get there */
  r->run.newton.chord = 1;
  return VF_OK;
}

/* path->reason from the status the continuation stopped with, and the status of the
 * path: VF_OK for every reason a path may stop at. */
static int path_reason(vf_pulling_path *path, int st) {
  switch (st) {
  case VF__PULLING_STOP_ZERO: path->reason = 0; return VF_OK;
  case VF__PULLING_STOP_LENGTH: path->reason = 1; return VF_OK;
  case VF__PULLING_STOP_FOLD: path->reason = 5; return VF_OK;
  case VF__PULLING_STOP_TAIL: path->reason = 6; return VF_OK;
  case VF__PULLING_STOP_STALL: path->reason = 7; return VF_OK;
  case VF_OK: path->reason = path->continuation.reason == 0 ? 4 : 2; return VF_OK;
  }
  if (st == VF_ENOCONV && path->continuation.reason == 3 && path->count >= 2) {
    path->reason = 3;
    return VF_OK;
  }
  return st;
}

static void path_reset(vf_pulling_path *path) {
  path->count = 0;
  path->refinements = 0;
  path->neck_moves = 0;
  path->work_error = 0.0;
  path->end_change = path->last_change = path->last_change_tail = 0.0;
}

int vf_pulling_follow(vf_flow *flow, const vf_shape *shape, double rate, double mu, int direction,
                      const vf_pulling_options *o, vf_pulling_path *path) {
  if (!flow || !shape || !o || !path || !isfinite(rate) || !isfinite(mu)) return VF_EINVAL;
  const double saved = flow->pull_force, saved_scale = flow->pull_scale;
  path_run r;
  memset(&r, 0, sizeof r);
  r.flow = flow;
  r.rate = rate;
  direction = direction >= 0 ? 1 : -1;
  r.direction = direction;
  r.o = o;
  r.path = path;
  double lp0 = 0.0, axial = 0.0;
  int st = vf__pulling_system_init(&r.c, flow, shape, rate, o);
  flow->pull_scale = 1.0;
  if (!st) st = start_scale(&r, shape, &lp0, &axial);
  /* force unknown: first in units of the axial force, then scaled by the start's slope
   * (probe_force_scale) */
  r.c.mu_scale = axial > 0.0 ? 1.0 / axial : 1.0;
  if (!st) st = pack_unknowns(&r, shape, mu);
  if (st) goto done;
  path_reset(path);
  r.relay = (path_relay){&r.c, path, o, 0.0, direction, 0, 1, 0.0, 0.0, 0, 0, {.length = 0.0}};
  if (flow->pull_power % 2) /* |s| up to length_max (default 1/2) */
    r.relay.length_max = direction * (o->length_max > 0.0 ? o->length_max : 0.5);
  else
    r.relay.length_max =
        o->length_max > 0.0 ? o->length_max : (direction > 0 ? 4.0 * lp0 : 0.25 * lp0);
  st = probe_force_scale(&r, lp0);
  if (st) goto done;
  r.lambda = lp0;
  r.run = o->continuation;
  for (;;) {
    st = run_continuation(&r, &r.run);
    /* the last point's coefficient tail is above refine_tail, or its neck has moved */
    if (st != VF__PULLING_STOP_REFINE && st != VF__PULLING_STOP_REGAUGE) break;
    st = resume_in_next_model(&r, st == VF__PULLING_STOP_REFINE);
    if (st) break;
  }
  /* the last stretch's model change (resolution_error) when no raise measured one: the
   * last point at 1.5 N (a failed probe leaves it unmeasured).  After a raise the last
   * change, scaled by the tail, serves, and the solve at 1.5 N is saved
   * (docs/performance.md, "Barriers: what a path point costs"). */
  if ((st == VF__PULLING_STOP_ZERO || st == VF__PULLING_STOP_LENGTH ||
       st == VF__PULLING_STOP_FOLD || st == VF__PULLING_STOP_TAIL || st == VF__PULLING_STOP_STALL ||
       st == VF_OK) &&
      o->refine_tail > 0.0 && path->count > 0 && !(path->last_change > 0.0))
    end_model_change(flow, path, rate, r.c.area0, r.c.volume0, o, &path->end_change);
  st = path_reason(path, st);
  vf__pulling_path_integrate(path);
done:
  flow->pull_force = saved;
  if (st) flow->pull_scale = saved_scale;
  free(r.x);
  vf__pulling_system_free(&r.c);
  return st;
}
