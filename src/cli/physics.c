/* vesiflow workbench: the physics commands on the core API -- equilibrium shapes,
 * dynamics (step, run, relax), stationary states and continuation in the strain
 * rate (stationary, continue, fold), spectra, and the tables they fill.
 *
 * The tables (equilibria, history, branch, spectrum) live in the session, not in
 * the scene: they are records of what was computed.  Long commands poll the
 * interrupt flag through the core's cancel pointers and keep the last good state:
 * a run that fails or is interrupted commits the state it reached and says why. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

#define HISTORY_MAX 200000
#define BRANCH_MAX 20000
#define EQUILIBRIA_MAX 10000

typedef struct branch_row {
  double rate, L, R, Rmax, e, sigma0, lambda_sym, lambda_asym;
  int have_sym, have_asym, is_fold;
  int harmonics; /* N of the point: with continue ... refine it changes along the branch */
} branch_row;

/* branch points kept for the second-resolution fold: enough to step back to
 * 1 - rate/rate_c >= 0.05 on a branch that approaches the fold with small steps */
#define BRANCH_RECENT 48

struct vf_physics {
  vf_flow flow, flow_compare; /* the velocity provider; a second gauge for spectra */
  vf_history_row *history;
  int n_history, history_full;
  branch_row *branch;
  int n_branch;
  double fold_rate, fold_L, fold_R;
  int have_fold;
  /* for the fold's error estimate: the branch point before the fold and the
   * continuation settings, and the fold found again at a second resolution */
  vf_shape recent[BRANCH_RECENT], before_fold; /* the last branch points, a ring */
  vf_shape fold_shape;                         /* the located fold */
  vf_gauge_profile fold_gauge;                 /* the gauge of fold_shape */
  double recent_rate[BRANCH_RECENT], before_fold_rate, fold_ds, fold_area, fold_volume;
  int n_recent;
  double fold2_rate, fold2_L, fold2_R;
  int fold2_harmonics, have_fold2;
  int fold_harmonics; /* N at the fold (continue refine may raise it along the branch) */
  int fold_row;       /* its row in the branch table */
  vf_equilibrium *equilibria;
  int n_equilibria;
  vf_equilibrium last_eq;
  int have_last_eq;
  vf_spectrum *spectrum;
  double spectrum_rate;
  vf_shape spectrum_shape; /* what the last spectrum was computed on (for table mode) */
  vf_spectrum_options spectrum_options;
  vf_gauge_profile spectrum_gauge; /* the gauge of the last spectrum */
  /* the error column of the last spectrum (|lambda(N) - lambda(N2)|, NAN: none) and
   * its second resolution N2 (0: none, noerror or not found) */
  double spectrum_error[VF_SPECTRUM_MAX];
  int spectrum_error_harmonics;
  vf_session *session; /* for the progress reports of the callbacks */
};

static int branch_to(const vf_scene *scene, vf_flow *flow, vf_shape *shape, double from, double to,
                     int stop_at_fold, double *fold_rate);

static vf_physics *physics(vf_session *s) {
  if (!s->physics) {
    vf_physics *p = calloc(1, sizeof *p);
    if (!p) return NULL;
    vf_flow_init(&p->flow, 0);
    vf_flow_init(&p->flow_compare, 0);
    p->flow_compare.gauge_rate = 2.5;
    p->flow_compare.gauge_partner = &p->flow; /* its Jacobians from the flow's (same shape) */
    p->session = s;
    s->physics = p;
  }
  return s->physics;
}

/* A provider's gauge profile (grading and neck term) set to g. */
static void flow_set_gauge(vf_flow *flow, const vf_gauge_profile *g) { flow->gauge = *g; }

/* The session's provider set up for the scene: the target profile of the gauge. */
static vf_physics *physics_for(vf_session *s, const vf_scene *scene) {
  vf_physics *p = physics(s);
  if (p) {
    vf_gauge_profile g;
    scene_gauge_profile(scene, &g);
    flow_set_gauge(&p->flow, &g);
    flow_set_gauge(&p->flow_compare, &g);
    p->flow.bending = p->flow_compare.bending = scene->bending_off ? 0.0 : 1.0;
  }
  return p;
}

void physics_free(vf_session *s) {
  vf_physics *p = s->physics;
  if (!p) return;
  vf_flow_free(&p->flow);
  vf_flow_free(&p->flow_compare);
  free(p->history);
  free(p->branch);
  free(p->equilibria);
  free(p->spectrum);
  free(p);
  s->physics = NULL;
}

/* A new shape resets the records that belong to the old one. */
void physics_new_shape(vf_session *s) {
  vf_physics *p = s->physics;
  if (!p) return;
  p->n_history = p->history_full = 0;
  p->n_branch = 0;
  p->have_fold = p->have_fold2 = p->n_recent = 0;
}

static int units(vf_session *s, const vf_scene *scene, double *u) {
  char err[256];
  if (scene_length_unit(scene, u, err, sizeof err)) return cli_error(s, "%s", err);
  return CMD_OK;
}

/* The resolution policy (resolution.h) on a shape no command has resolved yet: the
 * gauge's profile (unless set grading or set neck chose it) and the coarsest N that
 * meets the scene's coefficient tail (10 tol), padded first so that the new
 * parametrisation has room.  The providers are set to the chosen gauge.  Along a run,
 * a branch or a path the tail rule then raises N as the shape asks. */
static int scene_resolve_shape(vf_session *s, vf_scene *scene, const char *what);

/* The resolution, then the memory it needs against the machine's limit (memory.h): a
 * command that cannot fit is refused before it starts, the scene unchanged. */
static int scene_resolve(vf_session *s, vf_scene *scene, const char *what) {
  int r = scene_resolve_shape(s, scene, what);
  if (r != CMD_OK || !scene->have_shape) return r;
  return physics_memory_check(s, scene->shape.n_harmonics, scene->shape.symmetric, what);
}

int physics_memory_check(vf_session *s, int n_harmonics, int symmetric, const char *what) {
  char err[256];
  if (vf_memory_check(n_harmonics, symmetric, err, sizeof err) == VF_OK) return CMD_OK;
  (void)what; /* the command's name prefixes the message */
  return cli_numeric_text(s, "%s; scene kept", err);
}

static int scene_resolve_shape(vf_session *s, vf_scene *scene, const char *what) {
  if (scene->resolution_chosen || !scene->have_shape) return CMD_OK;
  vf_resolution_options o;
  vf_resolution_options_default(&o);
  o.tail_tol = scene_tail_tolerance(scene);
  o.max_harmonics = scene->max_harmonics;
  /* the modes of the spectrum (the stability of every branch point) need more harmonics
   * than the shape's tail asks for a nearly round shape: a floor (docs/performance.md) */
  o.min_harmonics = scene->max_harmonics < 32 ? scene->max_harmonics : 32;
  o.choose_gauge = scene->gauge_auto;
  scene_gauge_profile(scene, &o.profile);
  vf_shape sh = scene->shape;
  if (scene->symmetry_off) sh.symmetric = 0;
  vf_resolution r;
  const int st = vf_resolution_choose(&sh, &o, &r);
  if (st) return cli_numeric(s, st, "%s: choosing the resolution", what);
  if (!r.met) {
    snprintf(scene->resolution_note, sizeof scene->resolution_note,
             "N=%d kept: no profile meets the coefficient tail %.1e within nmax = %d", r.n_before,
             o.tail_tol, scene->max_harmonics);
    scene->resolution_chosen = 1;
    if (!s->quiet) fprintf(s->out, "%s: resolution %s\n", what, scene->resolution_note);
    return CMD_OK;
  }
  scene->shape = sh;
  if (scene->gauge_auto) {
    scene->gauge = r.profile;
    scene->gauge_neck_auto = r.neck; /* the neck term follows the neck along a branch */
  }
  scene->resolution_chosen = 1;
  char neck[64] = "";
  if (r.profile.neck_density > 1.0)
    snprintf(neck, sizeof neck, ", neck term at tau = %.4g", r.profile.neck_position);
  char grading[48];
  if (r.local)
    snprintf(grading, sizeof grading, "the local profile of the shape");
  else
    snprintf(grading, sizeof grading, "grading %g", r.profile.grading);
  char how[48];
  if (scene->gauge_auto)
    snprintf(how, sizeof how, "the best of %d profiles", r.candidates);
  else
    snprintf(how, sizeof how, "set by hand");
  snprintf(scene->resolution_note, sizeof scene->resolution_note,
           "N=%d (from %d), %s%s (%s): the coarsest with coefficient tail %.1e below %.1e",
           r.n_harmonics, r.n_before, grading, neck, how, r.tail, o.tail_tol);
  if (!s->quiet) fprintf(s->out, "%s: resolution %s\n", what, scene->resolution_note);
  physics_for(s, scene);
  return CMD_OK;
}

/* The velocity of the scene's shape at its rate (for show vn, sigma0, table profile). */
static int physics_velocity(vf_session *s, const vf_scene *scene, vf_flow_info *info) {
  vf_physics *p = physics_for(s, scene);
  if (!p) return VF_ENOMEM;
  vf_shape ds;
  return vf_flow_velocity(&p->flow, &scene->shape, scene->rate, &ds, info);
}

/* ---- equilibrium ---- */

/* The smallest v the prolate branch is resolved at with the default options (at v = 0.1
 * it needs N = 339 of the 340 harmonics the equilibrium allows). */
#define PROLATE_REACH 0.1

int cmd_equilibrium(vf_session *s, vf_scene *scene, vf_args *a) {
  vf_physics *p = physics_for(s, scene);
  if (!p) return cli_error(s, "out of memory");
  double v = 0.0, aspect = 0.0, tol = 1e-10;
  const char *branch_name = NULL;
  int rv = arg_double_range(s, a, "v", 0.0, 1, 1.0, 0, "reduced volume", &v);
  int ra = arg_double_range(s, a, "aspect", 1.0, 1, 1e3, 0, "aspect ratio L0/R0", &aspect);
  int rt = arg_double_range(s, a, "tol", 0.0, 1, 1e-2, 0, "energy tolerance", &tol);
  for (int i = 0; i < a->argc; ++i)
    if (a->argv[i].key && strcmp(a->argv[i].key, "branch") == 0) {
      branch_name = a->argv[i].value;
      a->argv[i].used = 1;
    }
  if (rv < 0 || ra < 0 || rt < 0 || arg_finish(s, a) < 0) return CMD_ERROR;
  if (rv == 0 && ra == 0) return cli_error(s, "missing v=X (reduced volume) or aspect=Y (L0/R0)");
  if (rv && ra) return cli_error(s, "give either v=X or aspect=Y, not both");
  int branch = VF_BRANCH_PROLATE;
  if (branch_name && vf_branch_parse(branch_name, &branch))
    return cli_error(s, "unknown branch '%.40s' (prolate, oblate or stomatocyte)", branch_name);
  if (ra && branch != VF_BRANCH_PROLATE)
    return cli_error(s, "aspect=Y is defined on the prolate branch only");
  vf_equilibrium_options o;
  vf_equilibrium_options_default(&o);
  o.tolerance = tol;
  /* Zeroed: on a failure the solver fills it only when it reached a shape at v. */
  vf_equilibrium eq;
  memset(&eq, 0, sizeof eq);
  const vf_equilibrium *start =
      p->have_last_eq && p->last_eq.branch == branch && rv ? &p->last_eq : NULL;
  int st =
      ra ? vf_equilibrium_aspect(aspect, &o, &eq) : vf_equilibrium_solve(v, branch, &o, start, &eq);
  if (st == VF_ENOCONV && eq.n_harmonics > 0 && isfinite(eq.residual))
    return cli_numeric(s, st, "%s v=%.10g: no converged shape (best residual %.3g at N=%d)",
                       vf_branch_name(branch), rv ? v : eq.reduced_volume, eq.residual,
                       eq.n_harmonics);
  if (st == VF_ENOCONV && rv && branch == VF_BRANCH_PROLATE && v < PROLATE_REACH)
    return cli_numeric_text(s,
                            "no converged prolate shape for v = %.10g: below v = %g, the smallest "
                            "reduced volume the equilibrium's resolution (N <= %d harmonics) "
                            "reaches; thinner tubes need more harmonics",
                            v, PROLATE_REACH, o.max_harmonics);
  if (st == VF_ENOCONV)
    return cli_numeric_text(s,
                            "no converged %s shape for %s = %.10g: following the branch from the "
                            "sphere, the continuation stalled before reaching it (at most N = %d "
                            "harmonics)",
                            vf_branch_name(branch), rv ? "v" : "aspect", rv ? v : aspect,
                            o.max_harmonics);
  if (st == VF_EDOMAIN)
    return cli_error(s, "no %s shape at %s=%.10g", vf_branch_name(branch), rv ? "v" : "aspect",
                     rv ? v : aspect);
  if (st) return cli_numeric(s, st, "%s", vf_branch_name(branch));
  int r = scene_new_shape(s, scene, &eq.shape, vf_branch_name(branch));
  if (r != CMD_OK) return r;
  scene->stationary_rate = 0.0;
  double u;
  if (units(s, scene, &u)) return CMD_ERROR;
  p->last_eq = eq;
  p->have_last_eq = 1;
  if (!p->equilibria) p->equilibria = malloc(EQUILIBRIA_MAX * sizeof *p->equilibria);
  if (p->equilibria && p->n_equilibria < EQUILIBRIA_MAX) p->equilibria[p->n_equilibria++] = eq;
  char b1[32], b2[32], b3[32], b4[32];
  fprintf(s->out,
          "equilibrium %s v=%.10g: N=%d nodes=%d iterations=%d residual=%.3g e=%s "
          "(error %.1e) sigma=%s p=%s L/R=%s\n",
          vf_branch_name(branch), eq.reduced_volume, eq.n_harmonics, eq.n_nodes, eq.iterations,
          eq.residual, fmt_num(scene->digits, eq.e, b1), eq.energy_error,
          fmt_num(scene->digits, eq.tension * u * u, b2),
          fmt_num(scene->digits, eq.pressure * u * u * u, b3),
          fmt_num(scene->digits, eq.half_length / eq.central_radius, b4));
  return CMD_OK;
}

/* ---- dynamics ---- */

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
  if (vf_observables_compute(&scene->shape, 0, &ob) != VF_OK ||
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

/* The gauge followed along a branch, a path or a run (follow_gauge below). */
typedef struct neck_follow {
  vf_physics *p;
  int moves;
  double tail;     /* the branch's tail goal (follow_gauge) */
  int neck_auto;   /* the neck term follows the neck (set neck auto or chosen so) */
  int local_moves; /* times the gauge took the shape's local profile */
} neck_follow;
static int follow_gauge(void *ctx, vf_shape *shape);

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
  if (vf_observables_compute(&scene->reference, 0, &ref) == VF_OK) {
    o->reference_area = ref.area;
    o->reference_volume = ref.volume;
  }
}

/* The shape in the subspace the scene asks for. */
static void apply_symmetry(vf_scene *scene) {
  if (scene->symmetry_off) scene->shape.symmetric = 0;
}

/* Where a run stops because N cannot follow the shape, what the shape has become: bulbs
 * joined by necks (a tube pulled out of the ends and pinching into balls, the paper's
 * v = 0.77 end state) is the usual reason, and the thinnest neck is the scale the series
 * must resolve. */
static void describe_necks(vf_session *s, const vf_scene *scene, const char *what, double u) {
  enum { CAP = 16 };
  vf_meridian_extremum bulbs[CAP], necks[CAP];
  int nb = 0, nn = 0;
  if (vf_shape_bulbs_and_necks(&scene->shape, bulbs, &nb, necks, &nn, CAP) || nn == 0) return;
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

static void stationary_options(const vf_scene *scene, vf_stationary_options *o);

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

/* ---- stationary states, continuation, fold ---- */

/* Newton options of the session for the stationary problem: the flow provider's
 * Jacobian, Ctrl-C, and the area and volume of the scene's reference shape. */
static void stationary_options(const vf_scene *scene, vf_stationary_options *o) {
  vf_stationary_options_default(o);
  o->jacobian = vf_flow_jacobian;
  o->newton.cancel = (volatile int *)&vf_interrupted;
  vf_observables ref;
  if (vf_observables_compute(&scene->reference, 0, &ref) == VF_OK) {
    o->area = ref.area;
    o->volume = ref.volume;
  }
}

/* Largest Fourier coefficient of a rate of change. */
static double coefficient_max(const vf_shape *d) {
  double m = fabs(d->z[0]);
  for (int j = 1; j <= d->n_harmonics; ++j) m = fmax(m, fmax(fabs(d->rho[j]), fabs(d->z[j])));
  return m;
}

/* The start of Newton or of a continuation: the curve in the gauge's own
 * parametrisation (Newton then has only the shape to find, not a large motion of
 * the nodes along it), unless the shape as it is has the smaller residual max |dR/dt|:
 * a stationary state of an under-resolved branch (near a fold) sits off the target
 * parametrisation by several per cent, and resampling it would throw it off the branch. */
vf_shape gauge_start(vf_flow *flow, const vf_shape *shape, double rate) {
  vf_shape re = *shape;
  const vf_gauge_profile g = flow->gauge;
  if (vf_shape_reparametrise_profile(&re, &g) != VF_OK) return *shape;
  vf_shape dr;
  vf_flow_info info;
  double r0 = INFINITY, r1 = INFINITY;
  if (vf_flow_velocity(flow, shape, rate, &dr, &info) == VF_OK) r0 = coefficient_max(&dr);
  if (vf_flow_velocity(flow, &re, rate, &dr, &info) == VF_OK) r1 = coefficient_max(&dr);
  return r1 < r0 ? re : *shape;
}

/* physics_for has set the provider's gauge to the scene's */
static vf_shape newton_start(vf_physics *p, const vf_scene *scene) {
  return gauge_start(&p->flow, &scene->shape, scene->rate);
}

/* Newton's residuals as text, for the report. */
static void residual_text(const vf_stationary_report *rep, char *seq, size_t n) {
  seq[0] = 0;
  for (int i = 0; i < rep->newton.n_residuals; ++i) {
    size_t len = strlen(seq);
    snprintf(seq + len, n - len, " %.2e", rep->newton.residual[i]);
  }
}

int cmd_stationary(vf_session *s, vf_scene *scene, vf_args *a) {
  if (!scene->have_shape) return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  vf_physics *p = physics_for(s, scene);
  if (!p) return cli_error(s, "out of memory");
  double length = 0.0, u = 1.0;
  if (arg_double_range(s, a, "length", 0.0, 1, INFINITY, 0, "half-length", &length) < 0 ||
      arg_finish(s, a) < 0)
    return CMD_ERROR;
  if (units(s, scene, &u)) return CMD_ERROR;
  apply_symmetry(scene);
  if (scene_resolve(s, scene, "stationary") != CMD_OK) return CMD_NUMERIC;
  vf_stationary_options o;
  stationary_options(scene, &o);
  vf_stationary_report rep;
  vf_shape sh = newton_start(p, scene);
  vf_task task = {.kind = VF_TASK_STATIONARY, .t0 = scene->t, .rate0 = scene->rate, .u = 1.0};
  units(s, scene, &task.u);
  vf_velocity_fn vel;
  void *vctx;
  progress_begin(s, scene, &task, &p->flow, &vel, &vctx, &o.jacobian);
  double rate = scene->rate;
  /* length=L: the half-length held (in the scene's unit), the rate free */
  int st = length > 0.0 ? vf_stationary_solve_length(vel, vctx, &sh, &rate, length * u, &o, &rep)
                        : vf_stationary_solve(vel, vctx, &sh, scene->rate, &o, &rep);
  char seq[512];
  residual_text(&rep, seq, sizeof seq);
  /* Newton from the shape alone fails far from the state (0.9 rate_c from the
   * equilibrium): the branch from the rate where the shape is known to be stationary
   * reaches it, by the continuation of `continue` with N following the tail. */
  int followed = 0;
  double from = scene->stationary_rate;
  if (st && st != VF_ECANCELLED && length == 0.0 && !isfinite(from)) {
    /* a shape of unknown history (loaded, or set by hand): the rate at which a state of
     * its half-length is stationary, by Newton with that length held (regular through a
     * fold), is where its branch is known */
    vf_shape b = scene->shape;
    double L, r0 = scene->rate;
    vf_stationary_report r2;
    if (vf_pulling_length(&b, &L) == VF_OK &&
        vf_stationary_solve_length(vel, vctx, &b, &r0, L, &o, &r2) == VF_OK && isfinite(r0))
      from = fabs(r0) < 1e-10 ? 0.0 : r0; /* a shape at rest: its rate is zero to round-off */
  }
  if (st && st != VF_ECANCELLED && length == 0.0 && isfinite(from) && from != scene->rate) {
    char b1[32], b2[32];
    if (!s->quiet)
      fprintf(s->out,
              "stationary: Newton from the shape failed after %d iterations (residuals%s); "
              "following the branch from rate %s to %s\n",
              rep.newton.iterations, seq, fmt_num(scene->digits, from * u * u * u, b1),
              fmt_num(scene->digits, scene->rate * u * u * u, b2));
    fflush(s->out);
    vf_shape b = scene->shape;
    double rate_c = NAN;
    st = branch_to(scene, &p->flow, &b, from, scene->rate, 1, &rate_c);
    if (st == VF_EDOMAIN) {
      progress_end(s, scene, st);
      return cli_numeric_text(s,
                              "no stationary state at rate %s on this branch: it turns back at "
                              "a fold at rate %s (shape kept)",
                              fmt_num(scene->digits, scene->rate * u * u * u, b2),
                              fmt_num(scene->digits, rate_c * u * u * u, b1));
    }
    if (!st) {
      sh = b;
      st = vf_stationary_solve(vel, vctx, &sh, scene->rate, &o, &rep);
      residual_text(&rep, seq, sizeof seq);
      followed = 1;
    }
  }
  if (st && st != VF_ECANCELLED && length > 0.0) {
    /* Newton at the far length from the shape alone fails: the branch walked in the
     * half-length from the shape's own, where the shape is (or is near) stationary */
    vf_shape b = scene->shape;
    double r0 = isfinite(scene->stationary_rate) ? scene->stationary_rate : scene->rate, L0;
    vf_pulling_length(&b, &L0);
    char b1[32], b2[32];
    if (!s->quiet)
      fprintf(s->out,
              "stationary: Newton from the shape failed after %d iterations; walking along the "
              "branch in the half-length from L = %s (rate %s)\n",
              rep.newton.iterations, fmt_num(scene->digits, L0 / u, b1),
              fmt_num(scene->digits, r0 * u * u * u, b2));
    fflush(s->out);
    vf_stationary_walk_report wr;
    st = vf_stationary_walk_length(vel, vctx, &b, &r0, length * u, &o, &wr);
    if (st == VF_EDOMAIN) {
      progress_end(s, scene, st);
      char b3[32], b4[32];
      return cli_numeric_text(
          s,
          "the walk in the half-length from L = %s reached L = %s at rate %s, where the rate "
          "grows without bound (the branch's L has a limit as the rate grows): no stationary "
          "state of this branch at L = %s (shape kept); to hold the shape there by a force: "
          "pull length=%s",
          fmt_num(scene->digits, L0 / u, b1), fmt_num(scene->digits, wr.reached_length / u, b2),
          fmt_num(scene->digits, wr.reached_rate * u * u * u, b3),
          fmt_num(scene->digits, length, b4), fmt_num(scene->digits, length, b4));
    }
    if (st && st != VF_ECANCELLED && !isfinite(wr.reached_length)) {
      progress_end(s, scene, st);
      return cli_numeric_text(
          s,
          "Newton found no stationary state at the shape's own half-length L = %s to walk from "
          "(a shape held by a force or far from any stationary state): no state at L = %s "
          "(shape kept)",
          fmt_num(scene->digits, L0 / u, b1), fmt_num(scene->digits, length, b2));
    }
    if (st && st != VF_ECANCELLED) {
      progress_end(s, scene, st);
      char b3[32], b4[32];
      return cli_numeric_text(
          s,
          "the walk in the half-length from L = %s reached L = %s at rate %s and no further "
          "(%d solves, the last step halved five times): no stationary state of this branch at "
          "L = %s (shape kept); to hold the shape there by a force: pull length=%s",
          fmt_num(scene->digits, L0 / u, b1), fmt_num(scene->digits, wr.reached_length / u, b2),
          fmt_num(scene->digits, wr.reached_rate * u * u * u, b3), wr.length_steps,
          fmt_num(scene->digits, length, b4), fmt_num(scene->digits, length, b4));
    }
    if (!st) {
      sh = b;
      rate = r0;
      followed = 1;
      memset(&rep, 0, sizeof rep);
      rep.newton.iterations = wr.length_steps; /* the walk's solves */
      rep.max_normal_velocity = wr.max_normal_velocity;
      seq[0] = 0;
    }
  }
  if (st) {
    progress_end(s, scene, st);
    if (followed || !isfinite(from) || from == scene->rate || length > 0.0)
      return cli_numeric(s, st, "Newton failed after %d iterations (residuals%s); shape kept",
                         rep.newton.iterations, seq);
    return cli_numeric(s, st,
                       "Newton failed, and so did the branch from the shape's own rate; "
                       "shape kept");
  }
  /* The resolution at the solution: Newton solved the discrete problem, in which the
   * area and volume multipliers absorb the velocity the truncated tension series does
   * not conserve, so max |v.n| (falling spectrally with N) and the coefficient tail say
   * whether N suffices.  N is raised by half and Newton run again until max |v.n| is
   * below tol (kappa/(eta a^2)) and the tail below the scene's tail tolerance. */
  const double vn_goal = scene->tol, tail_goal = scene_tail_tolerance(scene);
  const int nmax =
      scene->max_harmonics < VF_MAX_HARMONICS ? scene->max_harmonics : VF_MAX_HARMONICS;
  const int n_first = sh.n_harmonics;
  int raises = 0, unresolved = 0;
  double vn_before = INFINITY, tail_before = INFINITY;
  while (rep.max_normal_velocity > vn_goal || vf_dynamics_tail(&sh, 0.2) > tail_goal) {
    if (scene->harmonics_fixed) { /* resample chose N: an override, said when not enough */
      unresolved = 4;
      break;
    }
    if (sh.n_harmonics >= nmax) {
      unresolved = 1;
      break;
    }
    /* spectral convergence cuts both by far more than 4 a raise by half; where neither
     * falls so (long tubes near a fold: the floor of max |v.n| is set by more than the
     * series' truncation) more harmonics only cost */
    if (raises > 0 && rep.max_normal_velocity > 0.25 * vn_before &&
        vf_dynamics_tail(&sh, 0.2) > 0.25 * tail_before) {
      unresolved = 3;
      break;
    }
    vn_before = rep.max_normal_velocity, tail_before = vf_dynamics_tail(&sh, 0.2);
    int n2 = (3 * sh.n_harmonics + 1) / 2;
    if (n2 > nmax) n2 = nmax;
    vf_shape finer = sh;
    vf_stationary_report r2;
    double rate2 = rate;
    int st2 = vf_shape_resample(&finer, n2);
    if (!st2)
      st2 = length > 0.0
                ? vf_stationary_solve_length(vel, vctx, &finer, &rate2, length * u, &o, &r2)
                : vf_stationary_solve(vel, vctx, &finer, rate, &o, &r2);
    if (st2) {
      unresolved = 2;
      break;
    }
    sh = finer, rate = rate2, rep = r2;
    raises++;
  }
  progress_end(s, scene, VF_OK);
  residual_text(&rep, seq, sizeof seq);
  scene->shape = sh;
  fprintf(s->out, "stationary: %d iterations, residuals%s, max |v.n| = %.3g, N=%d\n",
          rep.newton.iterations, seq, rep.max_normal_velocity * u * u, sh.n_harmonics);
  if (raises > 0 && !s->quiet)
    fprintf(s->out,
            "stationary: N raised from %d to %d for max |v.n| below %.1e and tail below %.1e\n",
            n_first, sh.n_harmonics, vn_goal, tail_goal);
  if (length > 0.0) {
    char b1[32];
    scene->rate = rate;
    fprintf(s->out, "stationary: at L = %.10g the rate is %s\n", length,
            fmt_num(scene->digits, rate * u * u * u, b1));
  }
  scene->stationary_rate = scene->rate;
  if (unresolved) {
    char msg[256];
    snprintf(msg, sizeof msg,
             "stationary: max |v.n| = %.2g and coefficient tail %.2g at N=%d, above %.1e and "
             "%.1e: the state is under-resolved (%s)",
             rep.max_normal_velocity, vf_dynamics_tail(&sh, 0.2), sh.n_harmonics, vn_goal,
             tail_goal,
             unresolved == 1   ? "N is at nmax: set nmax"
             : unresolved == 2 ? "Newton failed at 1.5 N"
             : unresolved == 4 ? "N was set by resample: raise it, or let stationary choose "
                                 "after a new shape"
                               : "they no longer fall as N is raised");
    cli_diag(s, "warning", msg);
  }
  return CMD_OK;
}

/* Leading growth rate of one parity at a stationary state, or 0 if none. */
static int leading_rate(vf_physics *p, const vf_shape *shape, double rate, int parity,
                        const double *jacobian, double *lambda) {
  vf_spectrum *sp = malloc(sizeof *sp);
  if (!sp) return VF_ENOMEM;
  vf_spectrum_options o;
  vf_spectrum_options_default(&o);
  o.jacobian = vf_flow_jacobian;
  o.parity = parity;
  o.gauge_rate = p->flow.gauge_rate;
  o.compare_ctx = &p->flow_compare;
  o.compare_gauge_rate = p->flow_compare.gauge_rate;
  vf_shape g = *shape;
  if (parity == VF_PARITY_ASYM) g.symmetric = 0;
  if (g.symmetric == shape->symmetric) o.jacobian_matrix = jacobian; /* same unknowns */
  int st = vf_spectrum_compute(vf_flow_velocity, &p->flow, &g, rate, &o, sp);
  int found = 0;
  for (int k = 0; !st && k < sp->count; ++k)
    if (sp->modes[k].kind == VF_MODE_SHAPE) {
      *lambda = sp->modes[k].re;
      found = 1;
      break;
    }
  free(sp);
  if (!st && !found) st = VF_EDOMAIN;
  return st;
}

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
  int st = vf_observables_compute(pt->shape, 0, &o);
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
    p->have_fold2 = 0;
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
static void branch_options(double ds, double area, double volume, double lambda_end, int folds,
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

static int follow_neck(void *ctx, vf_shape *shape) {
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
static int follow_gauge(void *ctx, vf_shape *shape) {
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
static int branch_to(const vf_scene *scene, vf_flow *flow, vf_shape *shape, double from, double to,
                     int stop_at_fold, double *fold_rate) {
  if (!isfinite(from) || !isfinite(to) || from == to) return VF_EINVAL;
  vf_observables ref;
  if (vf_observables_compute(&scene->reference, 0, &ref) != VF_OK) ref.area = ref.volume = 0.0;
  vf_stationary_branch_options o;
  branch_options(0.5, ref.area, ref.volume, to, 0, &o);
  refine_options(scene, &o);
  vf_shape s = gauge_start(flow, shape, from);
  double rate = from, L0, L1;
  vf_continuation_report rep;
  /* One step towards `to` says which branch the shape is on: on the stable one the
   * length follows the rate, past a fold (a largest rate) on the unstable one it runs
   * against it.  With `to` below, the continuation then goes up in the rate, back
   * through the fold and down the stable branch to `to`: its tubes are shorter and
   * cheaper than the unstable one's, and the path starts from its state as usual.
   * (With `to` above, between the shape's rate and the fold, the unstable branch
   * reaches it first: the state there is the saddle, and the path runs down from it.) */
  o.continuation.max_points = 2;
  int st = vf_pulling_length(&s, &L0);
  if (!st) st = vf_stationary_continue(vf_flow_velocity, flow, &s, &rate, &o, NULL, NULL, &rep);
  if (!st) st = vf_pulling_length(&s, &L1);
  if (st) return st;
  if (rep.reason != 0) { /* not there yet */
    o.continuation.max_points = 1000;
    if (stop_at_fold)
      o.continuation.stop_after_folds = 1;
    else if ((L1 - L0) * (rate - from) < 0.0 && to < rate)
      o.direction = +1;
    st = vf_stationary_continue(vf_flow_velocity, flow, &s, &rate, &o, NULL, NULL, &rep);
    if (!st && stop_at_fold && rep.reason == 2) {
      if (fold_rate) *fold_rate = rep.fold_lambda[0];
      return VF_EDOMAIN;
    }
    if (!st && rep.reason != 0) st = VF_ENOCONV; /* stopped short of `to` */
  }
  if (!st) *shape = s;
  return st;
}

int cmd_continue(vf_session *s, vf_scene *scene, vf_args *a) {
  if (!scene->have_shape) return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  vf_physics *p = physics_for(s, scene);
  if (!p) return cli_error(s, "out of memory");
  const char *what = NULL, *to = NULL;
  double ds = 0.5, u;
  int folds = 0;
  double beyond = 0.0;
  if (arg_word(s, a, "parameter (rate)", 1, &what) < 0) return CMD_ERROR;
  if (strcmp(what, "rate") != 0)
    return cli_error(s, "can only continue in 'rate', not '%.40s'", what);
  if (arg_word(s, a, "target rate TO", 1, &to) < 0) return CMD_ERROR;
  int asym = arg_flag(s, a, "asym");
  /* N follows the branch by the tail rule unless `fixed` (`refine` is the default) */
  const int fixed = arg_flag(s, a, "fixed");
  int refine = arg_flag(s, a, "refine");
  if (fixed && refine) return cli_error(s, "give refine or fixed, not both");
  refine = !fixed;
  const int rf = arg_int_range(s, a, "folds", 0, 8, "number of folds to pass", &folds);
  const int rb = arg_double_range(s, a, "beyond", 0.0, 1, 1.0, 0,
                                  "distance past the fold in 1 - rate/rate_c", &beyond);
  if (arg_double_range(s, a, "ds", 0.0, 1, 10.0, 0, "arclength step", &ds) < 0 || rf < 0 ||
      rb < 0 || arg_finish(s, a) < 0)
    return CMD_ERROR;
  /* Past a fold the branch turns back in the rate and cannot reach a target beyond it:
   * without folds= or beyond= the continuation stops at the first point past the first
   * fold (the fold bracketed, its unstable side seen; the way down the unstable branch,
   * over ever longer tubes, cost a third of the v = 0.4 fold from the equilibrium). */
  const int default_stop = rf == 0 && rb == 0;
  if (default_stop) folds = 1;
  if (beyond > 0.0 && folds < 1) folds = 1; /* beyond the first fold unless told otherwise */
  double target;
  const char *why;
  if (!parse_number(to, &target, &why)) return cli_error(s, "target rate '%.40s': %s", to, why);
  if (units(s, scene, &u)) return CMD_ERROR;
  apply_symmetry(scene);
  if (scene_resolve(s, scene, "continue") != CMD_OK) return CMD_NUMERIC;
  vf_observables ref;
  if (vf_observables_compute(&scene->reference, 0, &ref) != VF_OK) ref.area = ref.volume = 0.0;
  vf_stationary_branch_options o;
  /* with beyond=, the stop after the folds is the callback's */
  branch_options(ds, ref.area, ref.volume, target / (u * u * u), beyond > 0.0 ? 0 : folds, &o);
  neck_follow nf = {p, 0, 0.0, 0, 0};
  if (refine) { /* N follows the branch, by the tail rule of run */
    refine_options(scene, &o);
    nf.tail = o.refine_tail;
    nf.neck_auto = scene->gauge_neck_auto;
    if (scene->gauge_auto) {
      o.restart = follow_gauge;
      o.restart_wanted = gauge_drifted;
      o.restart_ctx = &nf;
    } else if (scene->gauge_neck_auto && scene->gauge.neck_density > 1.0) {
      o.restart = follow_neck;
      o.restart_wanted = neck_drifted;
      o.restart_ctx = &nf;
    }
  }
  p->n_branch = 0;
  p->have_fold = p->have_fold2 = p->n_recent = 0;
  p->fold_ds = ds;
  p->fold_area = o.stationary.area;
  p->fold_volume = o.stationary.volume;
  continue_ctx c = {s, p, asym, u, beyond, folds, 0, 0, o.refine_tail, o.max_harmonics, 0};
  double rate = scene->rate;
  vf_continuation_report rep;
  vf_task task = {.kind = VF_TASK_CONTINUE,
                  .t0 = scene->t,
                  .rate0 = rate,
                  .rate_end = o.continuation.lambda_end,
                  .ds = ds,
                  .folds = folds,
                  .asym = asym,
                  .refine = refine,
                  .u = u};
  vf_velocity_fn vel;
  void *vctx;
  progress_begin(s, scene, &task, &p->flow, &vel, &vctx, &o.stationary.jacobian);
  const vf_shape start = scene->shape;
  scene->shape = newton_start(p, scene);
  int st = vf_stationary_continue(vel, vctx, &scene->shape, &rate, &o, on_branch_point, &c, &rep);
  char b1[32];
  if (nf.local_moves > 0) { /* the scene's gauge is the one of its shape */
    scene->gauge = p->flow.gauge;
    scene->gauge_neck_auto = 0;
    snprintf(scene->resolution_note, sizeof scene->resolution_note,
             "N=%d, the local profile of the shape (measured again %d time%s along the branch)",
             scene->shape.n_harmonics, nf.local_moves, nf.local_moves == 1 ? "" : "s");
    if (!s->quiet)
      fprintf(s->out,
              "continue: the gauge took the local profile of the shape %d time%s along "
              "the branch\n",
              nf.local_moves, nf.local_moves == 1 ? "" : "s");
  } else if (nf.moves > 0) {
    scene->gauge.neck_position = p->flow.gauge.neck_position;
    if (!s->quiet)
      fprintf(s->out,
              "continue: the neck of the gauge moved %d time%s along the branch, now neck = %.6g\n",
              nf.moves, nf.moves == 1 ? "" : "s", scene->gauge.neck_position);
  }
  if (st == VF_ECANCELLED && c.stopped) st = VF_OK; /* beyond= reached, or a further fold */
  if (!st && default_stop && rep.reason == 2 && !s->quiet)
    fprintf(s->out,
            "continue: the branch turned back at a fold and does not reach rate %s; stopped at "
            "the first point past it (beyond=W or folds=K to go on)\n",
            to);
  if (c.stopped == 2)
    fprintf(s->out,
            "continue: another fold at rate=%s before 1 - rate/rate_c = %g: the branch is not "
            "a single saddle-node there (raise N); stopped\n",
            fmt_num(scene->digits, rate * u * u * u, b1), beyond);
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
  /* Above v_c ~ 0.75 there is no fold and the stationary shape tends to the
   * spheroid of the same v as the rate grows (Narsimhan et al. 2014): say how far
   * the last point is from it. */
  vf_observables ob;
  double d;
  if (rep.folds == 0 && rate > 0.0 && vf_observables_compute(&scene->shape, 0, &ob) == VF_OK &&
      ob.reduced_volume > 0.75 && vf_shape_spheroid_distance(&scene->shape, 0, &d) == VF_OK)
    fprintf(s->out,
            "continue: no fold (v = %.4g > v_c ~ 0.75); distance from the large-rate limit, "
            "the spheroid of the same v: spheroid_distance = %.3g a\n",
            ob.reduced_volume, d);
  return CMD_OK;
}

static int fold_observables(void *ctx, const vf_stationary_point *pt) {
  return pt->is_fold ? vf_observables_compute(pt->shape, 0, ctx) : VF_OK;
}

/* The fold found again at 1.5 N: solved for directly (vf_stationary_fold) from the
 * located fold resampled, and, should that fail, by continuation from the branch point
 * before it.  The difference is the error estimate of the fold at N. */
static int fold_again(vf_physics *p, int *harmonics) {
  const int n1 = p->fold_harmonics;
  int n2 = (3 * n1 + 1) / 2;
  if (n2 > VF_MAX_HARMONICS) n2 = VF_MAX_HARMONICS;
  if (n2 <= n1) return VF_ERANGE;
  *harmonics = n2;
  vf_stationary_branch_options o;
  branch_options(0.25 * p->fold_ds, p->fold_area, p->fold_volume, INFINITY, 1, &o);
  vf_observables ob;
  memset(&ob, 0, sizeof ob);
  vf_shape s = p->fold_shape;
  double rate = p->fold_rate;
  int st = vf_shape_resample(&s, n2);
  if (!st) {
    vf_stationary_fold_report fr;
    st = vf_stationary_fold(vf_flow_velocity, &p->flow, &s, &rate, &o.stationary, 1e-10, &fr);
    if (!st) st = vf_observables_compute(&s, 0, &ob);
  }
  if (st) { /* by continuation from the point before the fold */
    s = p->before_fold;
    rate = p->before_fold_rate;
    st = vf_shape_resample(&s, n2);
    if (st) return st;
    o.continuation.ds_max = 20 * p->fold_ds;
    o.continuation.max_points = 200;
    vf_continuation_report rep;
    st = vf_stationary_continue(vf_flow_velocity, &p->flow, &s, &rate, &o, fold_observables, &ob,
                                &rep);
    if (st) return st;
    if (rep.folds < 1) return VF_ENOCONV;
    rate = rep.fold_lambda[0];
  }
  if (!(ob.half_length > 0.0)) return VF_ENOCONV;
  p->fold2_rate = rate;
  p->fold2_L = ob.half_length;
  p->fold2_R = ob.central_radius;
  p->fold2_harmonics = n2;
  p->have_fold2 = 1;
  return VF_OK;
}

/* The largest rate among the branch points at the fold's N, which solve the residual
 * and do not depend on the Jacobian (the located fold, a zero of the tangent's rate
 * component, does).  Returns 2 with the vertex of the parabola rate(L) through the
 * highest point and its two neighbours in branch order, 1 with the highest point
 * itself when it has no neighbour on one side (the last point), 0 without points. */
static int branch_rate_maximum(const vf_physics *p, double *rate, double *L) {
  int k = -1;
  for (int i = 0; i < p->n_branch; ++i)
    if (p->branch[i].harmonics == p->fold_harmonics &&
        (k < 0 || p->branch[i].rate > p->branch[k].rate))
      k = i;
  if (k < 0) return 0;
  *rate = p->branch[k].rate;
  *L = p->branch[k].L;
  if (k == 0 || k == p->n_branch - 1 || p->branch[k - 1].harmonics != p->fold_harmonics ||
      p->branch[k + 1].harmonics != p->fold_harmonics)
    return 1;
  const double x0 = p->branch[k - 1].L, y0 = p->branch[k - 1].rate, x1 = p->branch[k].L,
               y1 = p->branch[k].rate, x2 = p->branch[k + 1].L, y2 = p->branch[k + 1].rate;
  /* divided differences: y = y1 + d1 (x - x1) + d2 (x - x1)(x - x0) */
  const double d01 = (y1 - y0) / (x1 - x0), d12 = (y2 - y1) / (x2 - x1);
  const double d2 = (d12 - d01) / (x2 - x0);
  if (!(d2 < 0.0) || !isfinite(d2)) return 1;
  /* y = y1 + d01 (x - x1) + d2 (x - x1)(x - x0): y' = d01 + d2 (2x - x1 - x0) = 0 */
  const double xm = 0.5 * (x0 + x1) - d01 / (2.0 * d2);
  if (!(xm >= fmin(x0, x2) && xm <= fmax(x0, x2))) return 1;
  *L = xm;
  *rate = y1 + d01 * (xm - x1) + d2 * (xm - x1) * (xm - x0);
  return 2;
}

/* The fold solved for directly at N harmonics (vf_stationary_fold) from `shape` (the
 * fold at another N, resampled), at the rate *rate; with set neck auto the gauge's neck
 * is placed on the resampled shape first (the providers keep that gauge).  On success
 * shape and *rate are the fold at N and ob its observables. */
static int fold_at_harmonics(vf_physics *p, const vf_scene *scene, int N, vf_shape *shape,
                             double *rate, vf_observables *ob, vf_stationary_fold_report *fr) {
  vf_shape sh = *shape;
  int st = vf_shape_resample(&sh, N);
  if (st) return st;
  if (scene->gauge_auto) {
    neck_follow nf = {p, 0, scene_tail_tolerance(scene), scene->gauge_neck_auto, 0};
    st = follow_gauge(&nf, &sh);
    if (st) return st;
  } else if (scene->gauge_neck_auto && scene->gauge.neck_density > 1.0) {
    neck_follow nf = {p, 0, 0.0, 0, 0};
    st = follow_neck(&nf, &sh);
    if (st) return st;
  }
  vf_stationary_branch_options o;
  branch_options(p->fold_ds, p->fold_area, p->fold_volume, INFINITY, 1, &o);
  double r = *rate;
  st = vf_stationary_fold(vf_flow_velocity, &p->flow, &sh, &r, &o.stationary, 1e-11, fr);
  if (!st) st = vf_observables_compute(&sh, 0, ob);
  if (st) return st;
  *shape = sh;
  *rate = r;
  return VF_OK;
}

/* fold N=K and fold tol=T: the located fold solved for again at K harmonics, or at N
 * raised by half at a time until two successive resolutions agree to T (relative) in
 * the rate.  The fold of the last resolution becomes the fold (show rate_c), with the
 * previous one (tol=) or the one at 1.5 K (N=) as its error estimate. */
/* Returns CMD_OK, or the command status of the failure. */
static int fold_refine(vf_session *s, const vf_scene *scene, vf_physics *p, int target, double tol,
                       double u) {
  vf_shape sh = p->fold_shape;
  double rate = p->fold_rate, prev_rate = p->fold_rate, prev_L = p->fold_L, prev_R = p->fold_R;
  int N = p->fold_harmonics, prev_N = N;
  const int nmax =
      scene->max_harmonics < VF_MAX_HARMONICS ? scene->max_harmonics : VF_MAX_HARMONICS;
  char b1[32], b2[32], b3[32];
  /* the last two differences of rate_c between rungs (relative) and their raises of N */
  double diff_prev = NAN, diff_last = NAN;
  int raise_prev = 0, raise_last = 0;
  for (int k = 0;; ++k) {
    /* (each rung places the neck term on its own shape) */
    /* with tol=, the located fold (a zero of the tangent's rate component) is first solved
     * for at its own N, so that every difference is between two solved folds */
    int next = target > 0 ? target : k == 0 ? N : (3 * N + 1) / 2;
    /* Spectral convergence makes the error fall geometrically in N, e(N) ~ C q^N, so the
     * two last differences (each the error of its coarser rung once the finer one is far
     * smaller) predict the error of the current rung: e(N) ~ diff_last (diff_last /
     * diff_prev)^(raise_last / raise_prev).  When that prediction is a quarter of tol or
     * less the next rung only has to confirm it: a raise by a quarter, the least that
     * still leaves the finer error well below the coarser one.  The stop is still the
     * measured difference; a prediction that was too low costs one more rung. */
    if (target == 0 && raise_prev > 0 && diff_last < 0.5 * diff_prev) {
      const double predicted =
          diff_last * pow(diff_last / diff_prev, (double)raise_last / raise_prev);
      if (predicted <= 0.25 * tol) next = (5 * N + 3) / 4;
    }
    /* a rung within a quarter of nmax would leave no room for the raise that checks it:
     * stop it at 0.8 nmax while that is still a raise by a quarter */
    if (target == 0 && k > 0 && 5 * next > 4 * nmax && next < nmax && 4 * (4 * nmax / 5) >= 5 * N)
      next = 4 * nmax / 5;
    if (next > nmax) {
      if (target > 0) return cli_error(s, "N=%d is above nmax = %d (set nmax)", next, nmax);
      /* a smaller raise than a quarter would compare two nearly equal discretisations
       * and understate the error */
      if (4 * nmax < 5 * N) {
        if (k <= 1) /* no two resolutions yet */
          return cli_error(s, "N=%d cannot be raised by a quarter within nmax = %d (set nmax)", N,
                           nmax);
        return cli_error(s,
                         "rate_c changed by %.2g (relative) between N=%d and %d, and N "
                         "cannot be raised by a quarter within nmax = %d (set nmax); the fold "
                         "at N=%d is kept",
                         fabs(p->fold_rate - p->fold2_rate) / p->fold_rate, prev_N, N, nmax, N);
      }
      next = nmax;
    }
    vf_observables ob;
    vf_stationary_fold_report fr;
    const int st = fold_at_harmonics(p, scene, next, &sh, &rate, &ob, &fr);
    if (st)
      return cli_numeric(s, st, "not solved at N=%d (the fold at N=%d is kept)", next,
                         p->fold_harmonics);
    fprintf(s->out,
            "fold at N=%d: rate_c = %s, L_c = %s, R_c = %s, max |v.n| = %.2g (%d fixed-length "
            "solves, %d fold iterations)\n",
            next, fmt_num(scene->digits, rate * u * u * u, b1),
            fmt_num(scene->digits, ob.half_length / u, b2),
            fmt_num(scene->digits, ob.central_radius / u, b3), p->flow.result.max_vn * u * u,
            fr.length_steps, fr.fold.iterations);
    fflush(s->out);
    prev_N = N;
    N = next;
    p->fold2_rate = prev_rate, p->fold2_L = prev_L, p->fold2_R = prev_R;
    p->fold2_harmonics = prev_N;
    p->fold_rate = rate, p->fold_L = ob.half_length, p->fold_R = ob.central_radius;
    p->fold_harmonics = N;
    p->fold_shape = sh;
    p->fold_gauge = p->flow.gauge;
    p->have_fold2 = 1;
    prev_rate = rate, prev_L = ob.half_length, prev_R = ob.central_radius;
    /* rung 0 is the located fold solved for at its own N (no raise), the branch's coarse
     * N: its difference from rung 1 is left out of the prediction too (at v = 0.4 it
     * falls 36-fold from N = 48 to 72 against 72 to 108, and then barely to 162) */
    if (k > 1) {
      diff_prev = diff_last, raise_prev = raise_last;
      diff_last = fabs(p->fold_rate - p->fold2_rate) / p->fold_rate, raise_last = N - prev_N;
    }
    if (target > 0) {
      p->have_fold2 = 0; /* the error from 1.5 K, by cmd_fold */
      return CMD_OK;
    }
    if (k == 0) continue; /* the same N again */
    if (fabs(p->fold_rate - p->fold2_rate) <= tol * p->fold_rate) return CMD_OK;
    if (N >= nmax)
      return cli_error(s,
                       "N reached nmax = %d with rate_c still changing by %.2g (relative) "
                       "between N=%d and %d (set nmax)",
                       nmax, fabs(p->fold_rate - p->fold2_rate) / p->fold_rate, prev_N, N);
    if (vf_interrupted) return cli_numeric(s, VF_ECANCELLED, "interrupted at N=%d", N);
  }
}

int cmd_fold(vf_session *s, vf_scene *scene, vf_args *a) {
  vf_physics *p = physics_for(s, scene);
  if (!p) return cli_error(s, "out of memory");
  int target = 0;
  double tol = 0.0;
  const int keep = arg_flag(s, a, "keep");
  if (arg_int_range(s, a, "N", 4, VF_MAX_HARMONICS, "harmonics of the fold", &target) < 0 ||
      arg_double_range(s, a, "tol", 0.0, 1, 1e-2, 0, "relative change of rate_c", &tol) < 0 ||
      arg_finish(s, a) < 0)
    return CMD_ERROR;
  if (target > 0 && tol > 0.0) return cli_error(s, "give N=K or tol=T, not both");
  if (!p->have_fold) return cli_error(s, "no fold on the last branch (use continue rate TO)");
  /* by default the fold is converged in N to the scene's tolerance, upwards from the
   * branch's N: that N meets only 10 tol in the coefficient tail, too coarse for a
   * check below it to confirm the fold (docs/performance.md) */
  if (target == 0 && tol == 0.0) tol = scene->tol < 1e-2 ? scene->tol : 1e-2;
  double u;
  if (units(s, scene, &u)) return CMD_ERROR;
  char b1[32], b2[32], b3[32], e1[32], e2[32], e3[32];
  if (target > 0 || tol > 0.0) {
    /* CMD_ERROR for a limit (nmax), CMD_NUMERIC for a fold that was not solved */
    const int r = fold_refine(s, scene, p, target, tol, u);
    if (r != CMD_OK) {
      physics_for(s, scene); /* the scene's gauge again */
      return r;
    }
  }
  const int N = p->fold_harmonics;
  int n2 = 0, st = VF_OK;
  if (!p->have_fold2) st = fold_again(p, &n2);
  physics_for(s, scene);
  if (st) {
    fprintf(s->out, "rate_c = %s\nL_c = %s\nR_c = %s\n",
            fmt_num(scene->digits, p->fold_rate * u * u * u, b1),
            fmt_num(scene->digits, p->fold_L / u, b2), fmt_num(scene->digits, p->fold_R / u, b3));
    return cli_numeric(s, st, "fold at N=%d: no error estimate (the fold at N=%d failed)", N, n2);
  }
  fprintf(s->out, "rate_c = %s +- %s\nL_c = %s +- %s\nR_c = %s +- %s\n",
          fmt_num(scene->digits, p->fold_rate * u * u * u, b1),
          fmt_num(scene->digits, fabs(p->fold2_rate - p->fold_rate) * u * u * u, e1),
          fmt_num(scene->digits, p->fold_L / u, b2),
          fmt_num(scene->digits, fabs(p->fold2_L - p->fold_L) / u, e2),
          fmt_num(scene->digits, p->fold_R / u, b3),
          fmt_num(scene->digits, fabs(p->fold2_R - p->fold_R) / u, e3));
  fprintf(s->out, "  (N=%d; the errors are the differences from the fold at N=%d)\n", N,
          p->fold2_harmonics);
  fprintf(s->out, "  at N=%d: rate_c = %s, L_c = %s, R_c = %s\n", p->fold2_harmonics,
          fmt_num(scene->digits, p->fold2_rate * u * u * u, b1),
          fmt_num(scene->digits, p->fold2_L / u, b2), fmt_num(scene->digits, p->fold2_R / u, b3));
  /* The fold is located where the tangent's rate component vanishes, which depends on
   * the Jacobian; next to a fold the smallest singular value of G_y is ~1e-8 of its
   * norm, and at v = 0.4 the analytic Jacobian is off by more than that (docs/method.md): say so
   * when branch points lie above the located fold by more than its error estimate. */
  double rmax, Lmax;
  const int how = branch_rate_maximum(p, &rmax, &Lmax);
  const double excess = rmax - p->fold_rate;
  if (how && excess > fmax(fabs(p->fold2_rate - p->fold_rate), 1e-9 * p->fold_rate)) {
    if (how == 2)
      fprintf(s->out,
              "  but the branch points rise above it: largest rate %s at L = %s (the parabola "
              "through the three highest points at N=%d), %.3g above rate_c; the located fold "
              "is biased\n",
              fmt_num(scene->digits, rmax * u * u * u, b1), fmt_num(scene->digits, Lmax / u, b2), N,
              excess * u * u * u);
    else
      fprintf(s->out,
              "  but the branch point at L = %s lies %.3g above it and is the highest so far: "
              "the located fold is biased (continue ... beyond=W for the points past it)\n",
              fmt_num(scene->digits, Lmax / u, b2), excess * u * u * u);
  }
  if (keep) { /* the fold becomes the scene's state, in its own gauge */
    scene->shape = p->fold_shape;
    scene->rate = p->fold_rate;
    scene->stationary_rate = p->fold_rate;
    if (scene->gauge_auto)
      scene->gauge = p->fold_gauge;
    else if (scene->gauge.neck_density > 1.0)
      scene->gauge.neck_position = p->fold_gauge.neck_position;
    fprintf(s->out, "fold: the scene is the fold at N=%d, rate=%s\n", N,
            fmt_num(scene->digits, p->fold_rate * u * u * u, b1));
  }
  return CMD_OK;
}

int physics_value(vf_session *s, const vf_scene *scene, const char *name, double u, double *x) {
  vf_physics *p = physics(s);
  if (!p) return -1;
  if (strcmp(name, "rate_c") == 0 || strcmp(name, "L_c") == 0 || strcmp(name, "R_c") == 0) {
    if (!p->have_fold) {
      cli_error(s, "%s: no fold on the last branch (use continue rate TO)", name);
      return -1;
    }
    *x = name[0] == 'r' ? p->fold_rate * u * u * u : (name[0] == 'L' ? p->fold_L : p->fold_R) / u;
    return 1;
  }
  if (strcmp(name, "vn") == 0 || strcmp(name, "sigma0") == 0) {
    vf_flow_info info;
    int st = physics_velocity(s, scene, &info);
    if (st) {
      cli_error(s, "%s: velocity evaluation failed: %s", name, vf_status_string(st));
      return -1;
    }
    *x = name[0] == 'v' ? info.max_normal_velocity * u * u : info.tension_midplane * u * u;
    return 1;
  }
  return 0;
}

/* ---- spectrum ---- */

static const char *num(int digits, double x, char buf[32]);
static const char *err_num(double x, char buf[32]);

/* The error estimate of each growth rate of `sp`: the spectrum again at 1.5 N, at
 * the stationary state of that resolution (Newton from the resampled shape, the
 * reference area and volume), each mode matched to the nearest one of its parity
 * there; err[i] = |lambda_i(N) - lambda_match(1.5 N)|, NAN when not available.
 * Returns the second N, or 0 if the second resolution could not be computed. */
static int spectrum_errors(vf_physics *p, const vf_scene *scene, const vf_shape *g,
                           const vf_spectrum_options *o, const vf_spectrum *sp, double *err) {
  for (int i = 0; i < sp->count; ++i) err[i] = NAN;
  int n2 = (3 * g->n_harmonics + 1) / 2;
  if (n2 > VF_MAX_HARMONICS) n2 = VF_MAX_HARMONICS;
  vf_shape g2 = *g;
  if (n2 <= g->n_harmonics || vf_shape_resample(&g2, n2) != VF_OK) return 0;
  vf_stationary_options so;
  stationary_options(scene, &so);
  /* the resampled state is within the truncation error of the solution: chord
   * steps with its Jacobian converge there, one Jacobian instead of two or three */
  so.newton.chord = 1;
  vf_stationary_report sr;
  if (vf_stationary_solve(vf_flow_velocity, &p->flow, &g2, scene->rate, &so, &sr) != VF_OK)
    return 0;
  vf_spectrum *sp2 = malloc(sizeof *sp2);
  if (!sp2) return 0;
  vf_spectrum_options o2 = *o;
  o2.jacobian_matrix = NULL;
  int st = vf_spectrum_compute(vf_flow_velocity, &p->flow, &g2, scene->rate, &o2, sp2);
  if (!st)
    for (int i = 0; i < sp->count; ++i) {
      const vf_mode *m = &sp->modes[i];
      for (int j = 0; j < sp2->count; ++j) {
        const vf_mode *q = &sp2->modes[j];
        if (q->parity != m->parity || q->kind != m->kind) continue;
        const double d = hypot(q->re - m->re, q->im - m->im);
        if (!(d >= err[i])) err[i] = d; /* NAN compares false: the first match */
      }
    }
  free(sp2);
  return st ? 0 : n2;
}

int cmd_spectrum(vf_session *s, vf_scene *scene, vf_args *a) {
  if (!scene->have_shape) return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  vf_physics *p = physics_for(s, scene);
  if (!p) return cli_error(s, "out of memory");
  int k = 8, parity = -1;
  const char *which = NULL;
  /* The error column is the default (each growth rate with its estimate from a
   * second resolution); `noerror` skips the second resolution, `error` is
   * accepted for scripts written when it was opt-in. */
  const int error_word = arg_flag(s, a, "error"), no_error = arg_flag(s, a, "noerror");
  if (error_word < 0 || no_error < 0) return CMD_ERROR;
  if (error_word && no_error) return cli_error(s, "give either error or noerror, not both");
  const int with_error = !no_error;
  if (arg_word(s, a, "parity", 0, &which) < 0 ||
      arg_int_range(s, a, "n", 1, VF_SPECTRUM_MAX, "number of modes", &k) < 0 ||
      arg_finish(s, a) < 0)
    return CMD_ERROR;
  if (which && strcmp(which, "sym") == 0)
    parity = VF_PARITY_SYM;
  else if (which && strcmp(which, "asym") == 0)
    parity = VF_PARITY_ASYM;
  else if (which && strcmp(which, "all") != 0)
    return cli_error(s, "unknown parity '%.40s' (sym, asym or all)", which);
  {
    /* the error column solves again at 1.5 N; the asymmetric modes are in the general space */
    const int n = with_error ? (3 * scene->shape.n_harmonics + 1) / 2 : scene->shape.n_harmonics;
    const int r =
        physics_memory_check(s, n, parity == VF_PARITY_SYM && scene->shape.symmetric, "spectrum");
    if (r != CMD_OK) return r;
  }
  double u;
  if (units(s, scene, &u)) return CMD_ERROR;
  if (!p->spectrum) p->spectrum = malloc(sizeof *p->spectrum);
  if (!p->spectrum) return cli_error(s, "out of memory");
  vf_spectrum_options o;
  vf_spectrum_options_default(&o);
  o.jacobian = vf_flow_jacobian;
  o.parity = parity;
  o.gauge_rate = p->flow.gauge_rate;
  o.compare_ctx = &p->flow_compare;
  o.compare_gauge_rate = p->flow_compare.gauge_rate;
  vf_shape g = scene->shape;
  if (parity != VF_PARITY_SYM) g.symmetric = 0;
  vf_flow_info info;
  vf_shape ds;
  int st = vf_flow_velocity(&p->flow, &g, scene->rate, &ds, &info);
  /* At a stationary state of the discrete problem the area and volume multipliers
   * absorb what the truncated tension series fails to conserve, so max |v.n| there
   * measures the resolution; far from one, it measures the distance. */
  if (!st && info.max_normal_velocity > 1e-6)
    fprintf(s->out,
            "# warning: max |v.n| = %.3g: not a stationary state (run stationary), or one that "
            "N = %d does not resolve (raise N with resample)\n",
            info.max_normal_velocity * u * u, g.n_harmonics);
  if (!st) st = vf_spectrum_compute(vf_flow_velocity, &p->flow, &g, scene->rate, &o, p->spectrum);
  if (st) return cli_numeric(s, st, "at rate %g", scene->rate);
  p->spectrum_rate = scene->rate;
  p->spectrum_shape = g;
  p->spectrum_options = o;
  scene_gauge_profile(scene, &p->spectrum_gauge);
  double *err = p->spectrum_error;
  for (int i = 0; i < VF_SPECTRUM_MAX; ++i) err[i] = NAN;
  int n2 = 0;
  if (with_error) {
    n2 = spectrum_errors(p, scene, &g, &o, p->spectrum, err);
    if (n2)
      fprintf(s->out, "# error: |lambda(N=%d) - lambda(N=%d)| at the stationary state of each\n",
              g.n_harmonics, n2);
    else
      fprintf(s->out, "# warning: no second resolution (the stationary state at 1.5 N was not "
                      "found): no error estimate\n");
  }
  p->spectrum_error_harmonics = n2;
  if (p->spectrum->count == 0) {
    /* An empty table needs its reason: every eigen-direction was dropped as a gauge
     * mode, either without normal displacement or moving with the tangential gauge. */
    vf_observables ob;
    const int sphere = vf_observables_compute(&g, 0, &ob) == VF_OK && ob.reduced_volume > 1 - 1e-9;
    if (sphere)
      fprintf(s->out,
              "# no modes: at the sphere (v = 1) every perturbation keeps area and volume to "
              "first order, so the linearisation leaves the tension undetermined; its %d "
              "eigen-directions either move no surface normally or change with the tangential "
              "gauge, and all were dropped as gauge modes.  A near-sphere has modes: "
              "spheroid v=0.99; stationary; spectrum\n",
              p->spectrum->gauge_modes_removed);
    else
      fprintf(s->out,
              "# no modes: all %d eigen-directions were dropped as gauge modes (no normal "
              "displacement, or a growth rate that changes with the tangential gauge)%s\n",
              p->spectrum->gauge_modes_removed, parity >= 0 ? " or are of the other parity" : "");
  }
  fprintf(s->out, "k\tre\tim\tparity\tkind%s\n", with_error ? "\terror" : "");
  char b1[32], b2[32], b3[32];
  for (int i = 0; i < p->spectrum->count && i < k; ++i) {
    const vf_mode *m = &p->spectrum->modes[i];
    fprintf(s->out, "%d\t%s\t%s\t%s\t%s", i, fmt_num(scene->digits, m->re * u * u * u, b1),
            fmt_num(scene->digits, m->im * u * u * u, b2),
            m->parity == VF_PARITY_SYM ? "sym" : "asym",
            m->kind == VF_MODE_TRANSLATION ? "translation" : "shape");
    if (with_error) fprintf(s->out, "\t%s", err_num(err[i] * u * u * u, b3));
    fputc('\n', s->out);
  }
  return CMD_OK;
}

/* ---- tables ---- */

static const char *num(int digits, double x, char buf[32]) {
  return isfinite(x) ? fmt_num(digits, x, buf) : "-";
}

/* An error estimate: three digits are all it carries ("-" when there is none). */
static const char *err_num(double x, char buf[32]) {
  if (!isfinite(x)) return "-";
  snprintf(buf, 32, "%.3g", x);
  return buf;
}

static int table_equilibria(vf_physics *p, FILE *f, double u, int digits) {
  fprintf(f, "branch\tv\te\tsigma\tp\tL\tR\tRmax\tL/R\tN\tresidual\n");
  char b[9][32];
  for (int i = 0; i < p->n_equilibria; ++i) {
    const vf_equilibrium *q = &p->equilibria[i];
    fprintf(f, "%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%d\t%.3g\n", vf_branch_name(q->branch),
            num(digits, q->reduced_volume, b[0]), num(digits, q->e, b[1]),
            num(digits, q->tension * u * u, b[2]), num(digits, q->pressure * u * u * u, b[3]),
            num(digits, q->half_length / u, b[4]), num(digits, q->central_radius / u, b[5]),
            num(digits, q->max_radius / u, b[6]),
            num(digits, q->half_length / q->central_radius, b[7]), q->n_harmonics, q->residual);
  }
  return CMD_OK;
}

static int table_history(vf_physics *p, FILE *f, double u, int digits) {
  const double t3 = u * u * u;
  fprintf(f, "t\tL\tR\tRmax\te\tsigma0\tarea_drift\tvolume_drift\tvn\tN\tdt\tmethod\n");
  char b[9][32];
  for (int i = 0; i < p->n_history; ++i) {
    const vf_history_row *r = &p->history[i];
    fprintf(f, "%s\t%s\t%s\t%s\t%s\t%s\t%.3e\t%.3e\t%s\t%d\t%s\t%s\n", num(digits, r->t / t3, b[0]),
            num(digits, r->half_length / u, b[1]), num(digits, r->central_radius / u, b[2]),
            num(digits, r->max_radius / u, b[3]), num(digits, r->e, b[4]),
            num(digits, r->sigma0 * u * u, b[5]), r->area_drift, r->volume_drift,
            num(digits, r->max_normal_velocity * u * u, b[6]), r->n_harmonics,
            num(digits, r->dt / t3, b[7]), vf_method_name(r->method));
  }
  return CMD_OK;
}

static int table_branch(vf_physics *p, FILE *f, double u, int digits) {
  const double r3 = u * u * u;
  fprintf(f, "rate\tL\tR\tRmax\te\tsigma0\tlambda_sym\tlambda_asym\tstability\tpoint\tN\n");
  char b[8][32];
  for (int i = 0; i < p->n_branch; ++i) {
    const branch_row *r = &p->branch[i];
    const int unstable =
        (r->have_sym && r->lambda_sym > 0.0) || (r->have_asym && r->lambda_asym > 0.0);
    const int known = r->have_sym;
    fprintf(f, "%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%d\n", num(digits, r->rate * r3, b[0]),
            num(digits, r->L / u, b[1]), num(digits, r->R / u, b[2]),
            num(digits, r->Rmax / u, b[3]), num(digits, r->e, b[4]),
            num(digits, r->sigma0 * u * u, b[5]),
            r->have_sym ? num(digits, r->lambda_sym * r3, b[6]) : "-",
            r->have_asym ? num(digits, r->lambda_asym * r3, b[7]) : "-",
            /* a fold is marginal (its leading symmetric rate is zero, the computed
             * sign noise) unless an asymmetric mode grows there */
            !known                                                  ? "-"
            : r->is_fold && !(r->have_asym && r->lambda_asym > 0.0) ? "marginal"
            : unstable                                              ? "unstable"
            /* without asym only the symmetric modes were computed: say so */
            : r->have_asym ? "stable"
                           : "stable_sym",
            r->is_fold ? "fold" : "regular", r->harmonics);
  }
  return CMD_OK;
}

static int table_spectrum(vf_physics *p, FILE *f, double u, int digits) {
  /* error: |lambda(N) - lambda(N2)| of the spectrum command, "-" without one */
  fprintf(f, "k\tre\tim\tparity\tkind\terror\n");
  if (!p->spectrum) return CMD_OK;
  char b1[32], b2[32], b3[32];
  const double r3 = u * u * u;
  for (int i = 0; i < p->spectrum->count; ++i) {
    const vf_mode *m = &p->spectrum->modes[i];
    fprintf(f, "%d\t%s\t%s\t%s\t%s\t%s\n", i, num(digits, m->re * r3, b1),
            num(digits, m->im * r3, b2), m->parity == VF_PARITY_SYM ? "sym" : "asym",
            m->kind == VF_MODE_TRANSLATION ? "translation" : "shape",
            p->spectrum_error_harmonics ? err_num(p->spectrum_error[i] * r3, b3) : "-");
  }
  return CMD_OK;
}

static int table_profile(vf_session *s, vf_scene *scene, vf_physics *p, FILE *f, double u) {
  vf_flow_info info;
  int st = physics_velocity(s, scene, &info);
  if (st) return cli_numeric(s, st, "profile: velocity evaluation");
  const vf_velocity_result *r = &p->flow.result;
  const vf_velocity_workspace *w = &p->flow.workspace;
  const int digits = scene->digits;
  fprintf(f, "tau\trho\tz\tH\tsigma\tv_rho\tv_z\tv_n\n");
  char b[8][32];
  for (int i = 0; i < r->n; ++i)
    fprintf(f, "%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n", num(digits, w->grid.tau[i], b[0]),
            num(digits, w->geo.rho[i] / u, b[1]), num(digits, w->geo.z[i] / u, b[2]),
            num(digits, w->geo.mean_curvature[i] * u, b[3]), num(digits, r->sigma[i] * u * u, b[4]),
            num(digits, r->v_rho[i] * u * u, b[5]), num(digits, r->v_z[i] * u * u, b[6]),
            num(digits, r->v_n[i] * u * u, b[7]));
  return CMD_OK;
}

/* Normal displacement of mode K of the last spectrum (normalised to max |n.dR| = 1). */
static int table_mode(vf_session *s, vf_physics *p, const char *which, FILE *f, int digits) {
  double x;
  const char *why;
  if (!which) return cli_error(s, "missing mode number K (see the k column of spectrum)");
  if (!parse_number(which, &x, &why)) return cli_error(s, "mode %.40s: %s", which, why);
  if (!(x >= 0.0 && x <= VF_SPECTRUM_MAX && x == floor(x)))
    return cli_error(s, "mode %.40s: K must be a whole number >= 0", which);
  if (!p->spectrum || p->spectrum->count == 0)
    return cli_error(s, "no spectrum yet (use spectrum)");
  const int k = (int)x, n = 200;
  if (k >= p->spectrum->count)
    return cli_error(s, "mode %d: the last spectrum has %d mode%s (K = 0..%d)", k,
                     p->spectrum->count, p->spectrum->count == 1 ? "" : "s",
                     p->spectrum->count - 1);
  double *tau = malloc(2 * n * sizeof *tau);
  if (!tau) return cli_error(s, "out of memory");
  /* the provider as it was for the spectrum */
  const vf_gauge_profile now = p->flow.gauge;
  flow_set_gauge(&p->flow, &p->spectrum_gauge);
  flow_set_gauge(&p->flow_compare, &p->spectrum_gauge);
  int st = vf_spectrum_mode_profile(vf_flow_velocity, &p->flow, &p->spectrum_shape,
                                    p->spectrum_rate, &p->spectrum_options, k, n, tau, tau + n);
  flow_set_gauge(&p->flow, &now);
  flow_set_gauge(&p->flow_compare, &now);
  if (!st)
    for (int i = 0; i < n; ++i)
      if (!isfinite(tau[i]) || !isfinite(tau[n + i])) st = VF_ENONFINITE;
  if (st) {
    free(tau);
    return cli_numeric(s, st, "mode %d", k);
  }
  fprintf(f, "tau\tnormal_displacement\n");
  char b1[32], b2[32];
  for (int i = 0; i < n; ++i)
    fprintf(f, "%s\t%s\n", fmt_num(digits, tau[i], b1), fmt_num(digits, tau[n + i], b2));
  free(tau);
  return CMD_OK;
}

int physics_table(vf_session *s, vf_scene *scene, const char *what, const char *arg,
                  const field_request *field, FILE *f) {
  vf_physics *p = physics_for(s, scene);
  if (!p) return cli_error(s, "out of memory");
  double u;
  if (units(s, scene, &u)) return CMD_ERROR;
  if (strcmp(what, "profile") == 0 && !scene->have_shape)
    return cli_error(s, "table profile: no shape yet");
  if (strcmp(what, "equilibria") == 0) return table_equilibria(p, f, u, scene->digits);
  if (strcmp(what, "history") == 0) return table_history(p, f, u, scene->digits);
  if (strcmp(what, "branch") == 0) return table_branch(p, f, u, scene->digits);
  if (strcmp(what, "spectrum") == 0) return table_spectrum(p, f, u, scene->digits);
  if (strcmp(what, "profile") == 0) return table_profile(s, scene, p, f, u);
  if (strcmp(what, "mode") == 0) return table_mode(s, p, arg, f, scene->digits);
  if (strcmp(what, "path") == 0) return barrier_table(s, scene, f, u);
  if (strcmp(what, "field") == 0 || strcmp(what, "line") == 0)
    return field_table(s, scene, &p->flow, field, f, u);
  return cli_error(s,
                   "unknown table '%.40s' (equilibria, profile, history, branch, spectrum, mode, "
                   "path, field, line)",
                   what);
}

int cmd_table(vf_session *s, vf_scene *scene, vf_args *a) {
  const char *what = NULL, *k = NULL, *file = NULL;
  field_request fq = {.n = 40, .zmin = NAN, .from = NAN, .to = NAN};
  if (arg_word(s, a,
               "table name (equilibria, profile, history, branch, spectrum, mode, path, field, "
               "line)",
               1, &what) < 0 ||
      (strcmp(what, "mode") == 0 && arg_word(s, a, "mode number K", 0, &k) < 0))
    return CMD_ERROR;
  if ((strcmp(what, "field") == 0 || strcmp(what, "line") == 0) &&
      field_args(s, a, what[0] == 'l', &fq) < 0)
    return CMD_ERROR;
  if (arg_word(s, a, "file", 0, &file) < 0 || arg_finish(s, a) < 0) return CMD_ERROR;
  char *text = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&text, &len);
  if (!f) return cli_error(s, "out of memory");
  int r = physics_table(s, scene, what, k, &fq, f);
  fclose(f);
  if (r == CMD_OK) {
    if (file) {
      char err[256];
      if (vf_write_file_atomic(file, text, len, err, sizeof err) != VF_OK)
        r = cli_error(s, "table %s: %s", what, err);
    } else {
      fwrite(text, 1, len, s->out);
    }
  }
  free(text);
  return r;
}

/* ---- fit fold: the square-root laws of a saddle-node ---- */

/* The half-width between the two sides of the fold at equal rate (vf_fit_fold_width):
 * needs neither L_c nor lambda_c, so it does not inherit the error of the fold's own
 * location.  Each side is paired with the other's interpolant, both ways. */
static void fit_fold_width(vf_session *s, const double *x, const double *yl, const double *yg,
                           const int *after, int m, double u) {
  double *w = malloc((size_t)(m > 0 ? m : 1) * 6 * sizeof *w);
  if (!w) return;
  double *xa = w, *la = w + m, *ga = w + 2 * m, *xb = w + 3 * m, *lb = w + 4 * m, *gb = w + 5 * m;
  int na = 0, nb = 0;
  for (int i = 0; i < m; ++i)
    if (after[i])
      xa[na] = x[i], la[na] = yl[i], ga[na++] = yg ? yg[i] : NAN;
    else
      xb[nb] = x[i], lb[nb] = yl[i], gb[nb++] = yg ? yg[i] : NAN;
  if (na < 3 || nb < 3) {
    fprintf(s->out,
            "  (no half-width fit: %d and %d points on the two sides, need 3 each; "
            "continue ... beyond=W goes on past the fold)\n",
            nb, na);
    free(w);
    return;
  }
  char b1[32];
  const char *name[2] = {"|L_u - L_s|/2", "|lambda_u - lambda_s|/2"};
  for (int q = 0; q < (yg ? 2 : 1); ++q) {
    const double *ya = q ? ga : la, *yb = q ? gb : lb;
    double beta[2], err[2], pre[2];
    int pairs[2] = {0, 0};
    const int s0 = vf_fit_fold_width(xa, ya, na, xb, yb, nb, &beta[0], &err[0], &pre[0], &pairs[0]);
    const int s1 = vf_fit_fold_width(xb, yb, nb, xa, ya, na, &beta[1], &err[1], &pre[1], &pairs[1]);
    if (s0 && s1) continue;
    /* either side paired with the other one's interpolant: the mean, with half the
     * difference between the two added to the error (how much the pairing matters) */
    const double b = !s0 && !s1 ? 0.5 * (beta[0] + beta[1]) : (!s0 ? beta[0] : beta[1]);
    const double d = !s0 && !s1 ? 0.5 * fabs(beta[0] - beta[1]) : 0.0;
    const double e0 = !s0 && !s1 ? fmax(err[0], err[1]) : (!s0 ? err[0] : err[1]);
    const double e = sqrt(e0 * e0 + d * d);
    const double a = !s0 ? pre[0] : pre[1];
    fprintf(s->out,
            "half-width %s = %s (1 - rate/rate_c)^beta: beta = %.4f +- %.4f (%d and %d pairs; "
            "no %s_c needed)\n",
            name[q], fmt_num(s->scene.digits, q ? a * u * u * u : a / u, b1), b, e, pairs[0],
            pairs[1], q ? "lambda" : "L");
  }
  free(w);
}

/* fit fold lengths [d=D] [n=K] [asym]: the square-root laws from pairs of stationary
 * states at fixed half-length on the two sides of the fold, L = L_c (1 -+ d_k),
 * d_k = D 2^k (k < K), each solved with the rate free (vf_stationary_solve_length) at
 * the fold's N and gauge.  Near a saddle-node rate_c - rate = a dL^2 + b dL^3 + O(dL^4)
 * and lambda = c dL + e dL^2 + O(dL^3), so the pair means
 *   rate_k = (rate(+) + rate(-)) / 2 = rate_c - a dL^2 (1 + O(dL^2)),
 *   lambda_k = (lambda(+) - lambda(-)) / 2 = c dL (1 + O(dL^2))
 * cancel the odd orders that bias a fit along one branch, and the differences
 * rate_k - rate_(k+1) = 3 a dL_k^2 (1 + O(dL^2)) remove rate_c itself: a fold rate
 * that is off by 1e-9 would bend the smallest pairs (1 - rate/rate_c ~ 1e-6 there).
 * The slope beta of log(rate_k - rate_(k+1)) against log d gives the exponent of
 * |L - L_c| against 1 - rate/rate_c, 1/beta (1/2 at a saddle-node), and the slope of
 * log lambda_k over beta that of the growth rate (1/2).  From 5 points on the fits carry
 * the even corrections c d^2 + c' d^4 of the pair means, and each error combines the
 * standard error with the change of the exponent by the second of them; with fewer,
 * plain fits.  asym: also
 * the leading asymmetric growth rate of each stable-side state (the paper's claim that it stays
 * negative up to the fold). */
typedef struct length_pair {
  double d, L[2], rate[2], lambda[2], lambda_asym;
  int have_asym;
} length_pair;

/* The exponent of |y| against d over the first m pairs: with the even corrections of
 * the pair means and their truncation error from 5 points on (vf_fit_power_law_even;
 * with 4 its one degree of freedom would not measure the error), else the plain fit. */
static int pair_exponent(const double *x, const double *y, int m, double *beta, double *err,
                         double *pre) {
  if (m >= 5) return vf_fit_power_law_even(x, y, m, beta, err, pre);
  return vf_fit_power_law(x, y, m, 0.0, beta, err, pre);
}

static int fit_fold_lengths(vf_session *s, vf_physics *p, double d0, int K, int asym, double u) {
  length_pair pr[8];
  vf_stationary_branch_options o;
  branch_options(p->fold_ds, p->fold_area, p->fold_volume, INFINITY, 1, &o);
  flow_set_gauge(&p->flow, &p->fold_gauge); /* the gauge of the fold's shape */
  flow_set_gauge(&p->flow_compare, &p->fold_gauge);
  const double Lc = p->fold_L, rc = p->fold_rate;
  char b[7][32];
  fprintf(s->out,
          "fit fold lengths: pairs at L = L_c (1 -+ d) about the fold at N=%d (L_c = %s, "
          "rate_c = %s)\n",
          p->fold_harmonics, fmt_num(s->scene.digits, Lc / u, b[0]),
          fmt_num(s->scene.digits, rc * u * u * u, b[1]));
  fprintf(s->out,
          "d\tL_stable\trate_stable\tlambda_stable\tL_unstable\trate_unstable\t"
          "lambda_unstable%s\n",
          asym ? "\tlambda_asym_stable" : "");
  vf_shape prev[2] = {p->fold_shape, p->fold_shape}; /* the last state of each side */
  double prev_rate[2] = {rc, rc};
  for (int k = 0; k < K; ++k) {
    length_pair *q = &pr[k];
    q->d = d0 * ldexp(1.0, k);
    q->have_asym = 0;
    for (int side = 0; side < 2; ++side) { /* 0: the stable side, shorter */
      vf_shape sh = prev[side];
      double rate = prev_rate[side];
      q->L[side] = Lc * (side ? 1.0 + q->d : 1.0 - q->d);
      int st = vf_stationary_solve_length(vf_flow_velocity, &p->flow, &sh, &rate, q->L[side],
                                          &o.stationary, NULL);
      if (!st) st = leading_rate(p, &sh, rate, VF_PARITY_SYM, NULL, &q->lambda[side]);
      if (!st && asym && side == 0) {
        st = leading_rate(p, &sh, rate, VF_PARITY_ASYM, NULL, &q->lambda_asym);
        q->have_asym = !st;
      }
      if (st)
        return cli_numeric(s, st, "fit fold lengths: no stationary state at L = %s",
                           fmt_num(s->scene.digits, q->L[side] / u, b[0]));
      q->rate[side] = rate;
      prev[side] = sh;
      prev_rate[side] = rate;
    }
    fprintf(s->out, "%.6g\t%s\t%s\t%s\t%s\t%s\t%s", q->d,
            fmt_num(s->scene.digits, q->L[0] / u, b[0]),
            fmt_num(s->scene.digits, q->rate[0] * u * u * u, b[1]),
            fmt_num(s->scene.digits, q->lambda[0] * u * u * u, b[2]),
            fmt_num(s->scene.digits, q->L[1] / u, b[3]),
            fmt_num(s->scene.digits, q->rate[1] * u * u * u, b[4]),
            fmt_num(s->scene.digits, q->lambda[1] * u * u * u, b[5]));
    if (asym) fprintf(s->out, "\t%s", fmt_num(s->scene.digits, q->lambda_asym * u * u * u, b[6]));
    fputc('\n', s->out);
    fflush(s->out);
  }
  double d[8], dr[8], lam[8];
  for (int k = 0; k < K; ++k) {
    d[k] = pr[k].d;
    lam[k] = 0.5 * (pr[k].lambda[1] - pr[k].lambda[0]);
    if (k + 1 < K)
      dr[k] = 0.5 * (pr[k].rate[0] + pr[k].rate[1]) - 0.5 * (pr[k + 1].rate[0] + pr[k + 1].rate[1]);
    if (!(lam[k] > 0.0) || (k + 1 < K && !(dr[k] > 0.0)))
      return cli_numeric(s, VF_EDOMAIN,
                         "fit fold lengths: at d = %g the pairs do not straddle a fold (the mean "
                         "rate does not fall with d, or the growth rates are not of opposite "
                         "sign)",
                         pr[k].d);
  }
  double beta, err, pre, bl, el, pl;
  int st = pair_exponent(d, dr, K - 1, &beta, &err, &pre);
  if (!st) st = pair_exponent(d, lam, K, &bl, &el, &pl);
  if (st) return cli_numeric(s, st, "fit fold lengths: the fits");
  fprintf(s->out,
          "|L - L_c| ~ (1 - rate/rate_c)^nu from the pair means: nu = %.6f +- %.2g (rate "
          "differences ~ d^%.5f over %d pairs; saddle-node: 1/2)\n",
          1.0 / beta, err / (beta * beta), beta, K);
  const double mu = bl / beta, emu = mu * hypot(el / bl, err / beta);
  fprintf(s->out,
          "|lambda_sym| ~ (1 - rate/rate_c)^nu from the pair means: nu = %.6f +- %.2g "
          "(lambda ~ d^%.5f; saddle-node: 1/2)\n",
          mu, emu, bl);
  if (asym) {
    int negative = 0;
    for (int k = 0; k < K; ++k) negative += pr[k].have_asym && pr[k].lambda_asym < 0.0;
    fprintf(s->out, "lambda_asym < 0 at %d of the %d stable-side states\n", negative, K);
  }
  return CMD_OK;
}

int cmd_fit(vf_session *s, vf_scene *scene, vf_args *a) {
  vf_physics *p = physics_for(s, scene);
  if (!p) return cli_error(s, "out of memory");
  const char *what = NULL;
  double window = 0.1, d0 = 0.001;
  int K = 6;
  if (arg_word(s, a, "what to fit (fold)", 1, &what) < 0) return CMD_ERROR;
  const int lengths = arg_flag(s, a, "lengths"), asym = arg_flag(s, a, "asym");
  const int rw =
      arg_double_range(s, a, "window", 0.0, 1, 1.0, 0, "window in 1 - rate/rate_c", &window);
  const int rd = arg_double_range(s, a, "d", 0.0, 1, 0.05, 0, "relative half-length step", &d0);
  const int rn = arg_int_range(s, a, "n", 4, 8, "number of pairs", &K);
  if (rw < 0 || rd < 0 || rn < 0 || arg_finish(s, a) < 0) return CMD_ERROR;
  if (strcmp(what, "fold") != 0) return cli_error(s, "can only fit 'fold', not '%.40s'", what);
  if (!lengths && (rd > 0 || rn > 0 || asym))
    return cli_error(s, "d=, n= and asym apply to fit fold lengths only");
  if (lengths && rw > 0) return cli_error(s, "window= applies to the branch fit, not to lengths");
  if (!p->have_fold) return cli_error(s, "no fold on the last branch (use continue rate TO)");
  double u;
  if (units(s, scene, &u)) return CMD_ERROR;
  if (lengths) {
    if (d0 * ldexp(1.0, K - 1) >= 0.5)
      return cli_error(s, "d=%g with n=%d reaches beyond half of L_c", d0, K);
    return fit_fold_lengths(s, p, d0, K, asym, u);
  }
  /* points on both sides of the fold (stable and unstable branch) within the window,
   * at the fold's own N only: near the fold 1 - rate/rate_c is smaller than the
   * difference the resolution makes to the rate (at v = 0.4 the rate at N = 162 and at
   * N = 243 differ by 1e-7, as much as 1 - rate/rate_c one step from the fold), so
   * points of a branch whose N was raised along the way (continue ... refine) would
   * bend the fit */
  double x[BRANCH_MAX > 4096 ? 4096 : BRANCH_MAX], yl[4096], yg[4096];
  int m = 0, mg = 0, other_n = 0;
  double lam_c = NAN;
  const int fold_row = p->fold_row;
  if (p->branch[fold_row].have_sym) lam_c = p->branch[fold_row].lambda_sym;
  int after[4096]; /* the side of the fold: after it along the branch, or before */
  for (int i = 0; i < p->n_branch && m < 4096; ++i) {
    const branch_row *r = &p->branch[i];
    if (r->is_fold) continue;
    const double d = 1.0 - r->rate / p->fold_rate;
    if (!(d > 0.0 && d <= window)) continue;
    if (r->harmonics != p->fold_harmonics) {
      other_n++;
      continue;
    }
    x[m] = d;
    yl[m] = r->L;
    after[m] = i > fold_row;
    if (r->have_sym) yg[mg++] = r->lambda_sym;
    ++m;
  }
  if (m < 3 && other_n > 0)
    return cli_error(s,
                     "fit fold: %d branch points at the fold's N=%d within 1 - rate/rate_c <= %g "
                     "(need 3; %d more are at other N, which would bend the fit): continue "
                     "from the fold at fixed N (without refine) on both sides first",
                     m, p->fold_harmonics, window, other_n);
  if (m < 3)
    return cli_error(s,
                     "fit fold: %d branch points within 1 - rate/rate_c <= %g (need 3; "
                     "continue with a smaller ds or widen window=)",
                     m, window);
  double beta, err, pre, cb, ce, cc;
  int st = vf_fit_power_law(x, yl, m, p->fold_L, &beta, &err, &pre);
  if (st) return cli_numeric(s, st, "fit of L - L_c");
  char b1[32];
  fprintf(s->out,
          "|L - L_c| = %s (1 - rate/rate_c)^beta: beta = %.4f +- %.4f (%d points at N=%d; "
          "saddle-node: 1/2)\n",
          fmt_num(scene->digits, pre / u, b1), beta, err, m, p->fold_harmonics);
  if (other_n > 0)
    fprintf(s->out, "  (%d points at other N left out: only the fold's resolution is fitted)\n",
            other_n);
  if (m >= 4 && vf_fit_power_law_corrected(x, yl, m, p->fold_L, &cb, &ce, &pre, &cc) == VF_OK)
    fprintf(s->out, "  with the normal form's correction: beta = %.4f +- %.4f\n", cb, ce);
  if (mg == m && isfinite(lam_c)) {
    st = vf_fit_power_law(x, yg, mg, lam_c, &beta, &err, &pre);
    if (!st)
      fprintf(s->out, "|lambda - lambda_c| = %s (1 - rate/rate_c)^beta: beta = %.4f +- %.4f\n",
              fmt_num(scene->digits, pre * u * u * u, b1), beta, err);
    if (!st && mg >= 4 &&
        vf_fit_power_law_corrected(x, yg, mg, lam_c, &cb, &ce, &pre, &cc) == VF_OK)
      fprintf(s->out, "  with the normal form's correction: beta = %.4f +- %.4f\n", cb, ce);
  }
  fit_fold_width(s, x, yl, mg == m ? yg : NULL, after, m, u);
  return CMD_OK;
}

/* ---- the history for autosave and load ---- */

int physics_history(vf_session *s, const vf_history_row **rows) {
  vf_physics *p = s->physics;
  *rows = p ? p->history : NULL;
  return p && p->history ? p->n_history : 0;
}

int physics_set_history(vf_session *s, const vf_history_row *rows, int n) {
  vf_physics *p = physics(s);
  if (!p) return VF_ENOMEM;
  if (n > HISTORY_MAX) n = HISTORY_MAX;
  if (!p->history && n > 0) p->history = malloc(HISTORY_MAX * sizeof *p->history);
  if (!p->history && n > 0) return VF_ENOMEM;
  if (n > 0) memcpy(p->history, rows, (size_t)n * sizeof *rows);
  p->n_history = n;
  p->history_full = 0;
  return VF_OK;
}
