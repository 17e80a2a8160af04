/* vesiflow workbench: continue, the branch of stationary states in the strain rate,
 * with its table and folds, the resolution and gauge that follow it, and the branch walked
 * to a rate for the other commands (stationary, barrier). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"
#include "diagnostics.h"
#include "physics.h"
#include "physics_commands.h"
#include "progress.h"
#include "progress_display.h"
#include "scene.h"
#include "session.h"

typedef struct continue_ctx {
  vf_session *s;
  vf_physics *p;
  int with_asym;
  double u;
  /* beyond=W: stop at the first point after `folds` folds with |1 - rate/rate_c| >= W */
  double beyond;
  int folds, folds_seen, stopped;
  /* with N following the branch: its tail goal and nmax; once N is at nmax and the tail
   * above the goal the points are under-resolved, which is said once, where it starts */
  double refine_tail;
  int max_harmonics, unresolved_said;
} continue_ctx;

static int on_branch_point(void *ctx, const vf_stationary_point *pt) {
  continue_ctx *c = ctx;
  vf_physics *p = c->p;
  if (!p->branch) p->branch = malloc(BRANCH_MAX * sizeof *p->branch);
  if (!p->branch || p->n_branch >= BRANCH_MAX) return VF_OK;
  vf_observables o;
  int st = vf_geometry_observables(pt->shape, 0, &o);
  if (st) return st;
  branch_row r;
  memset(&r, 0, sizeof r);
  r.rate = pt->rate;
  r.L = o.half_length;
  r.R = o.central_radius;
  r.Rmax = o.max_radius;
  r.e = o.e;
  r.is_fold = pt->is_fold;
  r.harmonics = pt->shape->n_harmonics;
  vf_flow_info info;
  vf_shape ds;
  if (vf_flow_velocity(&p->flow, pt->shape, pt->rate, &ds, &info) == VF_OK)
    r.sigma0 = info.tension_midplane;
  r.have_sym =
      leading_rate(p, pt->shape, pt->rate, VF_PARITY_SYM, pt->jacobian, &r.lambda_sym) == VF_OK;
  if (c->with_asym)
    r.have_asym =
        leading_rate(p, pt->shape, pt->rate, VF_PARITY_ASYM, pt->jacobian, &r.lambda_asym) == VF_OK;
  p->branch[p->n_branch++] = r;
  progress_branch(c->s, pt->shape, r.rate, r.L, r.R, r.e, r.sigma0);
  /* beyond=W: a further fold before W means the branch is not a single saddle-node
   * there (at low N the unstable branch can wiggle): keep the fold asked for, stop */
  const int extra_fold = c->beyond > 0.0 && pt->is_fold && c->folds_seen >= c->folds;
  if (pt->is_fold && !extra_fold) {
    p->fold_row = p->n_branch - 1;
    p->fold_rate = r.rate;
    p->fold_L = r.L;
    p->fold_R = r.R;
    p->fold_harmonics = pt->shape->n_harmonics;
    p->fold_shape = *pt->shape;
    p->fold_gauge = p->flow.gauge;
    p->have_fold = 1;
    /* the newest point with 1 - rate/rate_c >= 0.05 (or the oldest kept): far enough
     * back that the fold is still ahead at the second resolution and Newton there
     * (from the resampled shape) is well inside its basin */
    const int kept = p->n_recent < BRANCH_RECENT ? p->n_recent : BRANCH_RECENT;
    int pick = -1;
    for (int k = 0; k < kept; ++k) {
      const int i = (p->n_recent - 1 - k) % BRANCH_RECENT;
      pick = i;
      if (1.0 - p->recent_rate[i] / r.rate >= 0.05) break;
    }
    if (pick >= 0) {
      p->before_fold = p->recent[pick];
      p->before_fold_rate = p->recent_rate[pick];
    } else {
      p->before_fold = *pt->shape;
      p->before_fold_rate = pt->rate;
    }
  } else {
    p->recent[p->n_recent % BRANCH_RECENT] = *pt->shape;
    p->recent_rate[p->n_recent % BRANCH_RECENT] = pt->rate;
    p->n_recent++;
  }
  char b1[32], b2[32];
  const double u = c->u;
  if (c->refine_tail > 0.0 && !c->unresolved_said && pt->shape->n_harmonics >= c->max_harmonics &&
      vf_dynamics_tail(pt->shape, 0.2) > c->refine_tail) {
    char msg[320];
    snprintf(msg, sizeof msg,
             "continue: from rate=%s (L = %s) on the points are under-resolved: coefficient "
             "tail %.3g at N=%d (nmax), above its goal %.1e, so their values carry errors of "
             "about that size (set nmax, up to %d)",
             fmt_num(c->s->scene.digits, r.rate * u * u * u, b1),
             fmt_num(c->s->scene.digits, r.L / u, b2), vf_dynamics_tail(pt->shape, 0.2),
             pt->shape->n_harmonics, c->refine_tail, VF_MAX_HARMONICS);
    cli_diag(c->s, "warning", msg);
    c->unresolved_said = 1;
  }
  if (!c->s->quiet)
    fprintf(c->s->out, "%s rate=%s L=%s%s\n", pt->is_fold ? "fold" : "point",
            fmt_num(c->s->scene.digits, r.rate * u * u * u, b1),
            fmt_num(c->s->scene.digits, r.L / u, b2),
            /* at the fold the leading symmetric rate is zero: its computed sign is noise */
            pt->is_fold                        ? " (marginal)"
            : r.have_sym && r.lambda_sym > 0.0 ? " (unstable)"
                                               : "");
  fflush(c->s->out); /* progress of a long continuation, also when piped */
  if (c->beyond > 0.0) {
    if (extra_fold) {
      c->stopped = 2;
      return VF_ECANCELLED; /* a stop, not a failure: cmd_continue tells them apart */
    }
    if (pt->is_fold)
      c->folds_seen++;
    else if (c->folds_seen >= c->folds && fabs(1.0 - r.rate / p->fold_rate) >= c->beyond) {
      c->stopped = 1;
      return VF_ECANCELLED;
    }
  }
  return VF_OK;
}

/* Continuation settings of the workbench: the provider's Jacobian, folds to 1e-9
 * in the rate, Ctrl-C, steps from ds up to 20 ds, constraints A and V. */
void branch_options(double ds, double area, double volume, double lambda_end, int folds,
                    vf_stationary_branch_options *o) {
  vf_stationary_branch_options_default(o);
  o->stationary.jacobian = vf_flow_jacobian;
  o->stationary.area = area;
  o->stationary.volume = volume;
  o->continuation.ds = ds;
  o->continuation.ds_max = 20 * ds;
  o->continuation.lambda_end = lambda_end;
  o->continuation.stop_after_folds = folds;
  o->continuation.fold_tol = 1e-9;
  o->continuation.plain_chord = 1; /* (refine_options: Broyden's updates) */
  o->continuation.newton.cancel = (volatile int *)&vf_interrupted;
  o->stationary.newton.cancel = (volatile int *)&vf_interrupted;
}

/* set neck auto with continue ... refine: at each raise of N, and at a point where the
 * neck has drifted by a quarter of the term's width since it was placed, the gauge's
 * neck term moves to the neck of the shape (gauge.h), which drifts in tau as the tube
 * lengthens, and the shape is reparametrised to it; a shape without a neck keeps the
 * term where it was. */

int follow_neck(void *ctx, vf_shape *shape) {
  neck_follow *nf = ctx;
  vf_flow *f = &nf->p->flow;
  vf_gauge_profile g = f->gauge;
  vf_shape re = *shape;
  if (vf_gauge_locate_neck(shape, &g, NULL) != VF_OK || vf_shape_reparametrise_profile(&re, &g))
    return VF_OK;
  flow_set_gauge(f, &g);
  flow_set_gauge(&nf->p->flow_compare, &g);
  *shape = re;
  nf->moves++;
  return VF_OK;
}

/* The neck has drifted from the gauge's neck term by a quarter of its width in tau:
 * time to place it again (vf_stationary_branch_options.restart_wanted). */
static int neck_drifted(void *ctx, const vf_shape *shape) {
  const vf_flow *f = &((neck_follow *)ctx)->p->flow;
  vf_gauge_profile g = f->gauge;
  return vf_gauge_locate_neck(shape, &g, NULL) == VF_OK &&
         fabs(g.neck_position - f->gauge.neck_position) > 0.25 * g.neck_width;
}

/* With the gauge chosen by the program (set grading auto), along a branch whose N
 * follows the tail: at each raise of N the gauge takes the local profile of the shape
 * (gauge.h) when that needs a tenth fewer harmonics than the present one
 * (vf_resolution_prefer_local), and a local profile is measured again at each raise and
 * at a point where it has moved by a fifth in the node density; the shape is
 * reparametrised to it.  The nodes then follow the necks and the tube as it lengthens.
 * A graded profile that stays keeps its neck term following the neck. */
int follow_gauge(void *ctx, vf_shape *shape) {
  neck_follow *nf = ctx;
  const vf_gauge_profile now = nf->p->flow.gauge;
  vf_gauge_profile g = now;
  if (now.n_modes > 0) {
    if (vf_gauge_profile_local(shape, &g) != VF_OK) return VF_OK;
  } else {
    if (nf->neck_auto && g.neck_density > 1.0 && vf_gauge_locate_neck(shape, &g, NULL) != VF_OK)
      g = now;
    vf_gauge_profile local;
    int prefer = 0;
    if (vf_resolution_prefer_local(shape, &g, nf->tail, &local, &prefer) == VF_OK && prefer)
      g = local;
    if (g.n_modes == 0 && g.neck_position == now.neck_position) return VF_OK;
  }
  vf_shape re = *shape;
  if (vf_shape_reparametrise_profile(&re, &g)) return VF_OK;
  flow_set_gauge(&nf->p->flow, &g);
  flow_set_gauge(&nf->p->flow_compare, &g);
  *shape = re;
  if (g.n_modes > 0)
    nf->local_moves++;
  else
    nf->moves++;
  return VF_OK;
}

static int gauge_drifted(void *ctx, const vf_shape *shape) {
  const neck_follow *nf = ctx;
  const vf_flow *f = &nf->p->flow;
  if (f->gauge.n_modes == 0)
    return nf->neck_auto && f->gauge.neck_density > 1.0 && neck_drifted(ctx, shape);
  vf_gauge_profile g;
  return vf_gauge_profile_local(shape, &g) == VF_OK &&
         vf_gauge_profile_distance(&g, &f->gauge) > 0.2;
}

int physics_branch_to(const vf_scene *scene, vf_flow *flow, vf_shape *shape, double from,
                      double to) {
  return branch_to(scene, flow, shape, from, to, 0, NULL);
}

/* N follows the branch (the tail rule of run), and the predictor is the Hermite cubic
 * through the last two points: between the restarts at raises of N a branch in the rate is
 * smooth, and the corrector starting O(ds^4) from the point lets the steps grow, its
 * iterations made superlinear by Broyden's updates (docs/performance.md).  A branch at
 * fixed N keeps the tangent predictor and plain chord iterations, whose counts set its
 * steps, and so its denser points near a fold, which the fits of `fit fold` use. */
static void refine_options(const vf_scene *scene, vf_stationary_branch_options *o) {
  o->refine_tail = scene_tail_tolerance(scene);
  o->max_harmonics = scene->max_harmonics;
  o->continuation.predictor = 1;
  o->continuation.plain_chord = 0;
}

/* stop_at_fold: the branch from the shape only (no way back through a fold): a fold met
 * before `to` means no state at `to` on this branch, VF_EDOMAIN with *fold_rate. */
int branch_to(const vf_scene *scene, vf_flow *flow, vf_shape *shape, double from, double to,
              int stop_at_fold, double *fold_rate) {
  if (!isfinite(from) || !isfinite(to) || from == to) return VF_EINVAL;
  vf_observables ref;
  if (vf_geometry_observables(&scene->reference, 0, &ref) != VF_OK) ref.area = ref.volume = 0.0;
  vf_stationary_branch_options o;
  branch_options(0.5, ref.area, ref.volume, to, 0, &o);
  refine_options(scene, &o);
  vf_shape s = gauge_start(flow, shape, from);
  const int st =
      vf_stationary_branch_to(vf_flow_velocity, flow, &s, from, to, &o, stop_at_fold, fold_rate);
  if (!st) *shape = s;
  return st;
}

/* continue rate TO [ds=D] [folds=K] [beyond=W] [asym] [refine|fixed], as read. */
typedef struct continue_args {
  const char *to; /* the target rate as typed */
  double target;  /* its value, in the scene's units */
  double ds, beyond;
  int folds, asym, refine;
  int default_stop; /* neither folds= nor beyond=: stop past the first fold */
} continue_args;

static int parse_continue_args(vf_session *s, vf_args *a, continue_args *c) {
  const char *what = NULL;
  c->to = NULL;
  c->ds = 0.5, c->beyond = 0.0, c->folds = 0;
  if (arg_word(s, a, "parameter (rate)", 1, &what) < 0) return CMD_ERROR;
  if (strcmp(what, "rate") != 0)
    return cli_error(s, "can only continue in 'rate', not '%.40s'", what);
  if (arg_word(s, a, "target rate TO", 1, &c->to) < 0) return CMD_ERROR;
  c->asym = arg_flag(s, a, "asym");
  /* N follows the branch by the tail rule unless `fixed` (`refine` is the default) */
  const int fixed = arg_flag(s, a, "fixed");
  const int refine = arg_flag(s, a, "refine");
  if (fixed && refine) return cli_error(s, "give refine or fixed, not both");
  c->refine = !fixed;
  const int rf = arg_int_range(s, a, "folds", 0, 8, "number of folds to pass", &c->folds);
  const int rb = arg_double_range(s, a, "beyond", 0.0, 1, 1.0, 0,
                                  "distance past the fold in 1 - rate/rate_c", &c->beyond);
  if (arg_double_range(s, a, "ds", 0.0, 1, 10.0, 0, "arclength step", &c->ds) < 0 || rf < 0 ||
      rb < 0 || arg_finish(s, a) < 0)
    return CMD_ERROR;
  /* Past a fold the branch turns back in the rate and cannot reach a target beyond it:
   * without folds= or beyond= the continuation stops at the first point past the first
   * fold (the fold bracketed, its unstable side seen; the way down the unstable branch,
   * over ever longer tubes, costs more than the branch up to the fold: docs/performance.md). */
  c->default_stop = rf == 0 && rb == 0;
  if (c->default_stop) c->folds = 1;
  if (c->beyond > 0.0 && c->folds < 1)
    c->folds = 1; /* beyond the first fold unless told otherwise */
  const char *why;
  if (!parse_number(c->to, &c->target, &why))
    return cli_error(s, "target rate '%.40s': %s", c->to, why);
  return CMD_OK;
}

/* The branch's options: the workbench's continuation to the target and, with N following
 * the branch, the tail rule of run and the gauge that follows the shape (in *nf). */
static void continue_options(const vf_scene *scene, const continue_args *c, double u,
                             vf_stationary_branch_options *o, neck_follow *nf) {
  vf_observables ref;
  if (vf_geometry_observables(&scene->reference, 0, &ref) != VF_OK) ref.area = ref.volume = 0.0;
  /* with beyond=, the stop after the folds is the callback's */
  branch_options(c->ds, ref.area, ref.volume, c->target / (u * u * u),
                 c->beyond > 0.0 ? 0 : c->folds, o);
  if (!c->refine) return;
  refine_options(scene, o);
  nf->tail = o->refine_tail;
  nf->neck_auto = scene->gauge_neck_auto;
  if (scene->gauge_auto) {
    o->restart = follow_gauge;
    o->restart_wanted = gauge_drifted;
    o->restart_ctx = nf;
  } else if (scene->gauge_neck_auto && scene->gauge.neck_density > 1.0) {
    o->restart = follow_neck;
    o->restart_wanted = neck_drifted;
    o->restart_ctx = nf;
  }
}

/* N raised along the branch up to nmax: the largest N's arrays before the first point;
 * the growth rates of each point (asym: in the general space) peak below it. */
static int check_branch_memory(vf_session *s, const vf_scene *scene,
                               const vf_stationary_branch_options *o, const continue_args *c) {
  const int n0 = scene->shape.n_harmonics;
  const int big = c->refine && o->max_harmonics > n0 ? o->max_harmonics : n0;
  const int sym = scene->shape.symmetric && !c->asym;
  char need_what[96];
  snprintf(need_what, sizeof need_what, "N=%d (%s, %s subspace)", big,
           big > n0 ? "nmax" : "the shape's", sym ? "symmetric" : "general");
  return physics_memory_check_bytes(s, vf_memory_estimate(big, sym), need_what,
                                    big > n0
                                        ? "lower nmax (set nmax), hold N (fixed) or raise the limit"
                                        : "lower N (resample) or raise the limit");
}

/* How the gauge followed the shape along the branch; the scene takes it. */
static void report_gauge_follow(vf_session *s, vf_scene *scene, const vf_physics *p,
                                const neck_follow *nf) {
  if (nf->local_moves > 0) { /* the scene's gauge is the one of its shape */
    scene->gauge = p->flow.gauge;
    scene->gauge_neck_auto = 0;
    snprintf(scene->resolution_note, sizeof scene->resolution_note,
             "N=%d, the local profile of the shape (measured again %d time%s along the branch)",
             scene->shape.n_harmonics, nf->local_moves, nf->local_moves == 1 ? "" : "s");
    if (!s->quiet)
      fprintf(s->out,
              "continue: the gauge took the local profile of the shape %d time%s along "
              "the branch\n",
              nf->local_moves, nf->local_moves == 1 ? "" : "s");
  } else if (nf->moves > 0) {
    scene->gauge.neck_position = p->flow.gauge.neck_position;
    if (!s->quiet)
      fprintf(s->out,
              "continue: the neck of the gauge moved %d time%s along the branch, now neck = %.6g\n",
              nf->moves, nf->moves == 1 ? "" : "s", scene->gauge.neck_position);
  }
}

/* Above v_c ~ 0.75 there is no fold and the stationary shape tends to the spheroid of
 * the same v as the rate grows (Narsimhan et al. 2014): how far the last point is from
 * it. */
static void report_large_rate_limit(vf_session *s, const vf_scene *scene, double rate,
                                    const vf_continuation_report *rep) {
  vf_observables ob;
  double d;
  if (rep->folds == 0 && rate > 0.0 && vf_geometry_observables(&scene->shape, 0, &ob) == VF_OK &&
      ob.reduced_volume > 0.75 && vf_geometry_spheroid_distance(&scene->shape, 0, &d) == VF_OK)
    fprintf(s->out,
            "continue: no fold (v = %.4g > v_c ~ 0.75); distance from the large-rate limit, "
            "the spheroid of the same v: spheroid_distance = %.3g a\n",
            ob.reduced_volume, d);
}

int cmd_continue(vf_session *s, vf_scene *scene, vf_args *a) {
  if (!scene->have_shape) return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  vf_physics *p = physics_for(s, scene);
  if (!p) return cli_error(s, "out of memory");
  continue_args c;
  double u;
  if (parse_continue_args(s, a, &c) != CMD_OK || units(s, scene, &u)) return CMD_ERROR;
  apply_symmetry(scene);
  if (scene_resolve(s, scene, "continue") != CMD_OK) return CMD_NUMERIC;
  vf_stationary_branch_options o;
  neck_follow nf = {p, 0, 0.0, 0, 0};
  continue_options(scene, &c, u, &o, &nf);
  const int r = check_branch_memory(s, scene, &o, &c);
  if (r != CMD_OK) return r;
  p->n_branch = 0;
  p->have_fold = p->n_recent = 0;
  p->fold_ds = c.ds;
  p->fold_area = o.stationary.area;
  p->fold_volume = o.stationary.volume;
  continue_ctx cc = {s, p, c.asym, u, c.beyond, c.folds, 0, 0, o.refine_tail, o.max_harmonics, 0};
  double rate = scene->rate;
  vf_continuation_report rep;
  vf_task task = {.kind = VF_TASK_CONTINUE,
                  .t0 = scene->t,
                  .rate0 = rate,
                  .rate_end = o.continuation.lambda_end,
                  .ds = c.ds,
                  .folds = c.folds,
                  .asym = c.asym,
                  .refine = c.refine,
                  .u = u};
  vf_velocity_fn vel;
  void *vctx;
  progress_begin(s, scene, &task, &p->flow, &vel, &vctx, &o.stationary.jacobian);
  const vf_shape start = scene->shape;
  scene->shape = newton_start(p, scene);
  int st = vf_stationary_continue(vel, vctx, &scene->shape, &rate, &o, on_branch_point, &cc, &rep);
  report_gauge_follow(s, scene, p, &nf);
  char b1[32];
  if (st == VF_ECANCELLED && cc.stopped) st = VF_OK; /* beyond= reached, or a further fold */
  if (!st && c.default_stop && rep.reason == 2 && !s->quiet)
    fprintf(s->out,
            "continue: the branch turned back at a fold and does not reach rate %s; stopped at "
            "the first point past it (beyond=W or folds=K to go on)\n",
            c.to);
  if (cc.stopped == 2)
    fprintf(s->out,
            "continue: another fold at rate=%s before 1 - rate/rate_c = %g: the branch is not "
            "a single saddle-node there (raise N); stopped\n",
            fmt_num(scene->digits, rate * u * u * u, b1), c.beyond);
  scene->rate = rate;
  progress_end(s, scene, st);
  if (st && rep.points == 0) scene->shape = start; /* nothing found: the scene as it was */
  if (!(st && rep.points == 0)) scene->stationary_rate = rate;
  if (st) {
    s->scene = *scene;
    return cli_numeric(s, st, "stopped at rate=%s after %d points (last point kept)",
                       fmt_num(scene->digits, rate * u * u * u, b1), rep.points);
  }
  fprintf(s->out, "continue: %d points, %d fold%s, rate=%s\n", rep.points, rep.folds,
          rep.folds == 1 ? "" : "s", fmt_num(scene->digits, rate * u * u * u, b1));
  report_large_rate_limit(s, scene, rate, &rep);
  return CMD_OK;
}
