/* vesiflow workbench: the physics commands on the core API -- the state they share
 * (physics.h) and its helpers; the commands themselves are in equilibrium_commands.c,
 * dynamics_commands.c, stationary_commands.c, continue_commands.c, fold_commands.c,
 * spectrum_commands.c and table_commands.c.
 *
 * The tables (equilibria, history, branch, spectrum) live in the session, not in
 * the scene: they are records of what was computed.  Long commands poll the
 * interrupt flag through the core's cancel pointers and keep the last good state:
 * a run that fails or is interrupted commits the state it reached and says why. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "physics.h"

#include "diagnostics.h"
#include "scene.h"
#include "session.h"

vf_physics *physics(vf_session *s) {
  if (!s->physics) {
    if (session_on_free(s, physics_free) != 0) return NULL;
    vf_physics *p = calloc(1, sizeof *p);
    if (!p) return NULL;
    vf_flow_alloc(&p->flow, 0);
    vf_flow_alloc(&p->flow_compare, 0);
    p->flow_compare.gauge_rate = 2.5;
    p->flow_compare.gauge_partner = &p->flow; /* its Jacobians from the flow's (same shape) */
    p->session = s;
    s->physics = p;
  }
  return s->physics;
}

/* A provider's gauge profile (grading and neck term) set to g. */
void flow_set_gauge(vf_flow *flow, const vf_gauge_profile *g) { flow->gauge = *g; }

/* The session's provider set up for the scene: the target profile of the gauge. */
vf_physics *physics_for(vf_session *s, const vf_scene *scene) {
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
  p->have_fold = p->n_recent = 0;
}

/* Install `shape` as the new current and reference shape of the scene. */
int scene_new_shape(vf_session *s, vf_scene *scene, const vf_shape *shape, const char *branch) {
  vf_observables o;
  scene->shape = *shape; /* the working copy: discarded on failure */
  int st = scene_observables(scene, &o);
  if (st) return cli_numeric(s, st, "the new shape");
  scene->reference = *shape;
  scene->reference_rate = 0.0; /* made at rest; load says otherwise */
  scene->r0 = o.central_radius;
  scene->have_shape = 1;
  scene->t = 0.0;
  scene->resolution_chosen = 0;
  scene->harmonics_fixed = 0;
  scene->resolution_note[0] = 0;
  scene->stationary_rate = NAN;
  snprintf(scene->branch, sizeof scene->branch, "%s", branch);
  physics_new_shape(s);
  return CMD_OK;
}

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

int units(vf_session *s, const vf_scene *scene, double *u) {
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
int scene_resolve(vf_session *s, vf_scene *scene, const char *what) {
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

/* An estimate of memory.h (the largest arrays of the command's largest N or grid) against
 * the limit: refused before the command starts, in words, the scene unchanged. */
int physics_memory_check_bytes(vf_session *s, size_t need, const char *what, const char *remedy) {
  char err[320];
  if (vf_memory_check_bytes(need, what, remedy, err, sizeof err) == VF_OK) return CMD_OK;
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
int physics_velocity(vf_session *s, const vf_scene *scene, vf_flow_info *info) {
  vf_physics *p = physics_for(s, scene);
  if (!p) return VF_ENOMEM;
  vf_shape ds;
  return vf_flow_velocity(&p->flow, &scene->shape, scene->rate, &ds, info);
}
/* The shape in the subspace the scene asks for. */
void apply_symmetry(vf_scene *scene) {
  if (scene->symmetry_off) scene->shape.symmetric = 0;
}
/* Newton options of the session for the stationary problem: the flow provider's
 * Jacobian, Ctrl-C, and the area and volume of the scene's reference shape. */
void stationary_options(const vf_scene *scene, vf_stationary_options *o) {
  vf_stationary_options_default(o);
  o->jacobian = vf_flow_jacobian;
  o->newton.cancel = (volatile int *)&vf_interrupted;
  vf_observables ref;
  if (vf_geometry_observables(&scene->reference, 0, &ref) == VF_OK) {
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
vf_shape newton_start(vf_physics *p, const vf_scene *scene) {
  return gauge_start(&p->flow, &scene->shape, scene->rate);
}
/* Leading growth rate of one parity at a stationary state, or 0 if none. */
int leading_rate(vf_physics *p, const vf_shape *shape, double rate, int parity,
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
/* An error estimate: three digits are all it carries ("-" when there is none). */
const char *err_num(double x, char buf[32]) {
  if (!isfinite(x)) return "-";
  snprintf(buf, 32, "%.3g", x);
  return buf;
}

void table_units(FILE *f, const vf_scene *scene, const char *spec) {
  const char *u = scene->units == UNITS_R0 ? "R0" : "a";
  fputs("# units: ", f);
  for (const char *c = spec; *c; ++c)
    if (*c == '@')
      fputs(u, f);
    else
      fputc(*c, f);
  fputc('\n', f);
}
