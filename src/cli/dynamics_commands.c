/* vesiflow workbench: the dynamics commands -- step, run and relax -- and the history
 * of the states they reach (table history, autosave and load). */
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

static int on_history(void *ctx, const vf_history_row *row) {
  vf_physics *p = ctx;
  if (!p->history) p->history = malloc(HISTORY_MAX * sizeof *p->history);
  if (!p->history) return VF_OK;
  if (p->n_history < HISTORY_MAX)
    p->history[p->n_history++] = *row;
  else if (!p->history_full) {
    /* bounded: a long run keeps its first HISTORY_MAX rows (about 20 MB) */
    p->history_full = 1;
    char msg[128];
    snprintf(msg, sizeof msg, "history full (%d rows): later rows are not kept", HISTORY_MAX);
    cli_diag(p->session, "note", msg);
  }
  return progress_history(p->session, row);
}

/* The state a history starts from, as its first row (the dynamics reports only the
 * states it reaches).  Only for an empty history: a later run continues from its last
 * row, and an interrupted one from a state between outputs, which is not an output. */
static void history_start(vf_session *s, const vf_scene *scene, vf_physics *p,
                          const vf_dynamics_options *o) {
  if (p->n_history > 0) return;
  vf_observables ob;
  vf_flow_info info;
  if (vf_geometry_observables(&scene->shape, 0, &ob) != VF_OK ||
      physics_velocity(s, scene, &info) != VF_OK)
    return;
  const double a0 = o->reference_area > 0.0 ? o->reference_area : ob.area;
  const double v0 = o->reference_volume > 0.0 ? o->reference_volume : ob.volume;
  vf_history_row row = {scene->t,
                        ob.half_length,
                        ob.central_radius,
                        ob.max_radius,
                        ob.e,
                        info.tension_midplane,
                        fabs(ob.area - a0) / a0,
                        fabs(ob.volume - v0) / v0,
                        info.max_normal_velocity,
                        0.0, /* no step taken yet */
                        scene->shape.n_harmonics,
                        (vf_method)scene->method};
  on_history(p, &row);
}
static void dynamics_options(const vf_scene *scene, vf_dynamics_options *o) {
  vf_dynamics_options_default(o);
  o->jacobian = vf_flow_jacobian;
  o->stepper.method = (vf_method)scene->method;
  o->stepper.rtol = scene->tol;
  o->stepper.atol = 1e-2 * scene->tol;
  o->stepper.cancel = (volatile int *)&vf_interrupted;
  o->tail_tol = scene_tail_tolerance(scene);
  o->max_harmonics = scene->max_harmonics;
  o->min_harmonics = 8;
  /* drift is measured against the reference shape of the scene */
  vf_observables ref;
  if (vf_geometry_observables(&scene->reference, 0, &ref) == VF_OK) {
    o->reference_area = ref.area;
    o->reference_volume = ref.volume;
  }
}
/* Where a run stops because N cannot follow the shape, what the shape has become: bulbs
 * joined by necks (a tube pulled out of the ends and pinching into balls, the paper's
 * v = 0.77 end state) is the usual reason, and the thinnest neck is the scale the series
 * must resolve. */
static void describe_necks(vf_session *s, const vf_scene *scene, const char *what, double u) {
  enum { CAP = 16 };
  vf_meridian_extremum bulbs[CAP], necks[CAP];
  int nb = 0, nn = 0;
  if (vf_geometry_bulbs_and_necks(&scene->shape, bulbs, &nb, necks, &nn, CAP) || nn == 0) return;
  const int sym = scene->shape.symmetric;
  /* a symmetric shape's list runs to the mid-plane: count the mirror images */
  const int mid_bulb = sym && nb > 0 && bulbs[nb - 1].tau == 0.5;
  const int mid_neck = sym && nn > 0 && necks[nn - 1].tau == 0.5;
  const int total_b = sym ? 2 * nb - mid_bulb : nb, total_n = sym ? 2 * nn - mid_neck : nn;
  double thin = INFINITY, thin_z = 0.0, big = 0.0;
  for (int k = 0; k < nn && k < CAP; ++k)
    if (necks[k].rho < thin) thin = necks[k].rho, thin_z = necks[k].z;
  char list[256] = "", b0[32], b1[32], b2[32];
  for (int k = 0; k < nb && k < CAP; ++k) {
    size_t len = strlen(list);
    snprintf(list + len, sizeof list - len, "%s%s", k ? ", " : "",
             fmt_num(6, bulbs[k].rho / u, b0));
    if (bulbs[k].rho > big) big = bulbs[k].rho;
  }
  fprintf(s->out,
          "%s: the shape has become %d bulbs (radii %s%s) joined by %d neck%s, the thinnest of "
          "radius %s at z = %s%s (%s of the largest bulb): the series cannot follow it further\n",
          what, total_b, list, sym ? " from the pole to the mid-plane" : "", total_n,
          total_n == 1 ? "" : "s", fmt_num(scene->digits, thin / u, b1),
          sym && thin_z != 0.0 ? "+-" : "", fmt_num(scene->digits, fabs(thin_z) / u, b2),
          fmt_num(2, thin / big, b0));
}

static int finish_run(vf_session *s, vf_scene *scene, int st, const vf_dynamics_report *rep,
                      const char *what) {
  double u = 1.0;
  units(s, scene, &u);
  char b1[32];
  if (st == VF_OK) {
    /* the work: velocity evaluations and Jacobians, the two costs of a step */
    fprintf(
        s->out,
        "%s: t=%s steps=%ld rejected=%ld newton_failures=%ld evaluations=%ld jacobians=%ld N=%d "
        "drift area=%.1e volume=%.1e vn=%.3g\n",
        what, fmt_num(scene->digits, scene->t / (u * u * u), b1), rep->stats.steps,
        rep->stats.rejected, rep->stats.newton_failures, rep->stats.rhs_evaluations,
        rep->stats.jacobian_evaluations, scene->shape.n_harmonics, rep->area_drift,
        rep->volume_drift, rep->max_normal_velocity * u * u * u / u);
    if (rep->floor_raises > 0)
      fprintf(s->out,
              "%s: N raised by half %d time%s where max |v.n| stopped falling above the "
              "tolerance (the floor of the truncated series)\n",
              what, rep->floor_raises, rep->floor_raises == 1 ? "" : "s");
    if (rep->drift_refinements > 0)
      fprintf(s->out,
              "%s: %d output interval%s done again at a quarter more harmonics: the drift "
              "outran its budget (%s)\n",
              what, rep->drift_refinements, rep->drift_refinements == 1 ? "" : "s",
              strcmp(what, "relax") ? "half of 1e-7 over the run, in proportion to time"
                                    : "what is left of half of 1e-7, spread over the "
                                      "relaxation ahead");
    return CMD_OK;
  }
  /* keep the last good state: commit it to the session, then report the failure */
  s->scene = *scene;
  if (st == VF_ERESOLUTION) describe_necks(s, scene, what, u);
  if ((st == VF_EBADSHAPE || st == VF_ERESOLUTION) && rep->fault[0])
    return cli_numeric_text(s, "stopped at t=%s (last good state kept): %s",
                            fmt_num(scene->digits, scene->t / (u * u * u), b1), rep->fault);
  return cli_numeric(s, st, "stopped at t=%s (last good state kept)",
                     fmt_num(scene->digits, scene->t / (u * u * u), b1));
}

/* After a run whose gauge took the local profile at a change of N: the scene's gauge
 * is that of its shape. */
static void run_gauge_note(vf_session *s, vf_scene *scene, vf_physics *p, const neck_follow *nf,
                           const char *what) {
  if (nf->local_moves == 0 && nf->moves == 0) return;
  scene->gauge = p->flow.gauge;
  if (nf->local_moves == 0) return;
  scene->gauge_neck_auto = 0;
  snprintf(scene->resolution_note, sizeof scene->resolution_note,
           "N=%d, the local profile of the shape (taken %d time%s at changes of N by %s)",
           scene->shape.n_harmonics, nf->local_moves, nf->local_moves == 1 ? "" : "s", what);
  if (!s->quiet)
    fprintf(s->out, "%s: the gauge took the local profile of the shape %d time%s at changes of N\n",
            what, nf->local_moves, nf->local_moves == 1 ? "" : "s");
}

static int cmd_run_common(vf_session *s, vf_scene *scene, double duration, double every,
                          const char *what) {
  vf_physics *p = physics_for(s, scene);
  if (!p) return cli_error(s, "out of memory");
  double u;
  if (units(s, scene, &u)) return CMD_ERROR;
  apply_symmetry(scene);
  if (scene_resolve(s, scene, what) != CMD_OK) return CMD_NUMERIC;
  vf_dynamics_options o;
  dynamics_options(scene, &o);
  vf_dynamics_report rep;
  double t = scene->t;
  scene->stationary_rate = NAN; /* the state moves */
  vf_task task = {.kind = strcmp(what, "step") ? VF_TASK_RUN : VF_TASK_STEP,
                  .t0 = t,
                  .t_end = t + duration * u * u * u,
                  .every = every * u * u * u,
                  .u = u};
  history_start(s, scene, p, &o);
  neck_follow nf = {p, 0, o.tail_tol, scene->gauge_neck_auto, 0};
  if (scene->gauge_auto) o.regauge = follow_gauge, o.regauge_ctx = &nf;
  vf_velocity_fn vel;
  void *vctx;
  progress_begin(s, scene, &task, &p->flow, &vel, &vctx, &o.jacobian);
  int st = vf_dynamics_run(vel, vctx, &scene->shape, scene->rate, &t, task.t_end, task.every, &o,
                           on_history, p, &rep);
  scene->t = t;
  run_gauge_note(s, scene, p, &nf, what);
  progress_end(s, scene, st);
  return finish_run(s, scene, st, &rep, what);
}

int cmd_step(vf_session *s, vf_scene *scene, vf_args *a) {
  if (!scene->have_shape) return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  const char *w = NULL;
  if (arg_word(s, a, "time step DT", 1, &w) < 0 || arg_finish(s, a) < 0) return CMD_ERROR;
  double dt;
  const char *why;
  if (!parse_number(w, &dt, &why)) return cli_error(s, "time step '%.40s': %s", w, why);
  if (!(dt > 0.0)) return cli_error(s, "time step '%.40s': must be positive", w);
  return cmd_run_common(s, scene, dt, 0.0, "step");
}

int cmd_run(vf_session *s, vf_scene *scene, vf_args *a) {
  if (!scene->have_shape) return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  const char *w = NULL;
  double every = 0.0;
  if (arg_word(s, a, "duration T", 1, &w) < 0) return CMD_ERROR;
  if (arg_double_range(s, a, "every", 0.0, 1, 1e12, 0, "output interval", &every) < 0 ||
      arg_finish(s, a) < 0)
    return CMD_ERROR;
  double T;
  const char *why;
  if (!parse_number(w, &T, &why)) return cli_error(s, "duration '%.40s': %s", w, why);
  if (!(T > 0.0)) return cli_error(s, "duration '%.40s': must be positive", w);
  return cmd_run_common(s, scene, T, every, "run");
}
typedef struct relax_finish_ctx {
  const vf_scene *scene;
  vf_velocity_fn velocity; /* the run's provider and Jacobian (progress may wrap them) */
  void *velocity_ctx;
  vf_jacobian_fn jacobian;
  double vn_tol;
} relax_finish_ctx;

/* relax's finish (dynamics.h): Newton on the stationary state, with N raised by half
 * (exact zero padding) while max |v.n| there is above the relaxation's tolerance, as
 * stationary does: the slow approach is left at the N the dynamics had */
static int relax_finish(void *ctx, vf_shape *shape, double rate, double *max_vn) {
  const relax_finish_ctx *c = ctx;
  vf_stationary_options o;
  stationary_options(c->scene, &o);
  o.jacobian = c->jacobian;
  vf_shape sh = *shape;
  for (;;) {
    vf_stationary_report rep;
    const int st = vf_stationary_solve(c->velocity, c->velocity_ctx, &sh, rate, &o, &rep);
    if (st) return st;
    *max_vn = rep.max_normal_velocity;
    const int N = sh.n_harmonics, nmax = c->scene->max_harmonics;
    if (rep.max_normal_velocity <= c->vn_tol || N >= nmax) break;
    const int n2 = (3 * N + 1) / 2 < nmax ? (3 * N + 1) / 2 : nmax;
    if (vf_shape_resample(&sh, n2) != VF_OK) break;
  }
  *shape = sh;
  return VF_OK;
}

int cmd_relax(vf_session *s, vf_scene *scene, vf_args *a) {
  if (!scene->have_shape) return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  vf_physics *p = physics_for(s, scene);
  if (!p) return cli_error(s, "out of memory");
  double tol = 1e-6, tmax = 1e3, u;
  if (arg_double_range(s, a, "tol", 0.0, 1, 1e3, 0, "velocity tolerance", &tol) < 0 ||
      arg_double_range(s, a, "tmax", 0.0, 1, 1e12, 0, "time limit", &tmax) < 0 ||
      arg_finish(s, a) < 0)
    return CMD_ERROR;
  if (units(s, scene, &u)) return CMD_ERROR;
  apply_symmetry(scene);
  if (scene_resolve(s, scene, "relax") != CMD_OK) return CMD_NUMERIC;
  vf_dynamics_options o;
  dynamics_options(scene, &o);
  vf_dynamics_report rep;
  double t = scene->t;
  scene->stationary_rate = NAN;
  /* velocities in units u/t_u = u / (u^3) = 1/u^2 */
  vf_task task = {.kind = VF_TASK_RELAX,
                  .t0 = t,
                  .vn_tol = tol / (u * u),
                  .t_max = t + tmax * u * u * u,
                  .u = u};
  history_start(s, scene, p, &o);
  neck_follow nf = {p, 0, o.tail_tol, scene->gauge_neck_auto, 0};
  if (scene->gauge_auto) o.regauge = follow_gauge, o.regauge_ctx = &nf;
  vf_velocity_fn vel;
  void *vctx;
  progress_begin(s, scene, &task, &p->flow, &vel, &vctx, &o.jacobian);
  relax_finish_ctx fc = {scene, vel, vctx, o.jacobian, task.vn_tol};
  o.finish = relax_finish;
  o.finish_ctx = &fc;
  int st = vf_dynamics_relax(vel, vctx, &scene->shape, scene->rate, &t, task.vn_tol, task.t_max,
                             0.5 * u * u * u, &o, on_history, p, &rep);
  scene->t = t;
  run_gauge_note(s, scene, p, &nf, "relax");
  progress_end(s, scene, st);
  if (st == VF_OK && rep.finished && !s->quiet)
    fprintf(s->out,
            "relax: the approach slowed at t=%.6g (max |v.n| falling at %.3g per unit time, a soft "
            "mode): the stationary state it approaches solved for by Newton\n",
            rep.finish_t / (u * u * u), rep.finish_decay * u * u * u);
  if (st == VF_ENOCONV && t >= scene->t) {
    s->scene = *scene;
    return cli_numeric(s, st, "max |v.n| = %.3g still above %.3g at the time limit (state kept)",
                       rep.max_normal_velocity * u * u, tol);
  }
  if (st == VF_OK) scene->stationary_rate = scene->rate;
  return finish_run(s, scene, st, &rep, "relax");
}
