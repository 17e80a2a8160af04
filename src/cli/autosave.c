/* vesiflow workbench: the autosave of long commands and what `load` restores from it.
 *
 * An autosave is a state file (vesiflow(1), FILES) with the parameters of `save`,
 * the settings that change the integration (method, symmetry, grading), the command
 * to resume (resume = run|step|relax|continue and its target, internal units), and
 * the history of run and relax as a table "history", and the reference shape (which
 * fixes the units and the drift) as a table "reference" of j P_j Z_j (format
 * version 2).  It is
 * written atomically, so an interrupted write leaves the previous autosave. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "autosave.h"

#include "args.h"
#include "diagnostics.h"
#include "physics.h"
#include "progress_display.h"
#include "scene.h"
#include "session.h"

#define COMMA , /* AUTOSAVE_HISTORY_NUMBERS' separator in an initializer */
static const char *const history_columns[] = {AUTOSAVE_HISTORY_NUMBERS(COMMA), "method"};
#define HISTORY_COLUMNS ((int)(sizeof history_columns / sizeof *history_columns))

static int set_num(vf_state *st, const char *key, double x) {
  char num[64];
  snprintf(num, sizeof num, "%.17g", isfinite(x) ? x : 0.0);
  return vf_state_set(st, key, num);
}

/* The local profile's coefficients (gauge.h), four to a key: gauge.modes = n and
 * gauge.log_psi.J = the modes 4 J .. 4 J + 3; nothing for a graded profile. */
static int put_local_profile(vf_state *st, const vf_gauge_profile *g) {
  if (g->n_modes <= 0) return VF_OK;
  int r = set_num(st, "gauge.modes", g->n_modes);
  for (int j = 0; 4 * j < g->n_modes && !r; ++j) {
    char key[32], val[VF_STATE_VALUE_MAX];
    size_t n = 0;
    for (int k = 4 * j; k < 4 * j + 4 && k < g->n_modes; ++k)
      n += (size_t)snprintf(val + n, sizeof val - n, "%s%.17g", n ? " " : "", g->log_psi[k]);
    snprintf(key, sizeof key, "gauge.log_psi.%d", j);
    r = vf_state_set(st, key, val);
  }
  return r;
}

static int get_local_profile(vf_session *s, const vf_state *st, const char *path,
                             vf_gauge_profile *g) {
  double n = 0.0;
  const int have = state_number(s, st, path, "gauge.modes", &n);
  if (have < 0) return CMD_ERROR;
  g->n_modes = 0;
  if (!have) return CMD_OK;
  if (!(n >= 1.0 && n <= VF_GAUGE_MODES && n == floor(n)))
    return cli_error(s, "%s: gauge.modes must be an integer in [1, %d]", path, VF_GAUGE_MODES);
  for (int j = 0; 4 * j < (int)n; ++j) {
    char key[32];
    snprintf(key, sizeof key, "gauge.log_psi.%d", j);
    const char *v = vf_state_get(st, key);
    if (!v) return cli_error(s, "%s: %s missing (gauge.modes = %d)", path, key, (int)n);
    for (int k = 4 * j; k < 4 * j + 4 && k < (int)n; ++k) {
      char *end;
      g->log_psi[k] = strtod(v, &end);
      if (end == v || !isfinite(g->log_psi[k]))
        return cli_error(s, "%s: %s: expected %d numbers", path, key,
                         (int)n - 4 * j < 4 ? (int)n - 4 * j : 4);
      v = end;
    }
  }
  g->n_modes = (int)n;
  return CMD_OK;
}

/* The shape's settings, shared by save and autosave: what defines the discrete problem
 * (the gauge's grading, N's limit, the symmetry) as well as the rate, time and units, so
 * that a loaded stationary state is stationary for the same equations. */
int state_number(vf_session *s, const vf_state *st, const char *path, const char *key, double *x) {
  const char *v = vf_state_get(st, key);
  if (!v) return 0;
  const char *why;
  if (!parse_number(v, x, &why)) {
    cli_error(s, "%s: %s = %.40s: %s", path, key, v, why);
    return -1;
  }
  return 1;
}

int state_put_settings(vf_state *st, const vf_scene *scene) {
  int r = vf_state_set(st, "branch", scene->branch);
  r = r ? r : set_num(st, "rate", scene->rate);
  r = r ? r : set_num(st, "t", scene->t);
  r = r ? r : set_num(st, "tol", scene->tol);
  r = r ? r : vf_state_set(st, "units", scene->units == UNITS_R0 ? "R0" : "a");
  r = r ? r : set_num(st, "R0", scene->r0);
  r = r ? r : vf_state_set(st, "method", vf_stepper_method_name((vf_method)scene->method));
  r = r ? r : vf_state_set(st, "symmetry", scene->symmetry_off ? "off" : "on");
  r = r ? r : vf_state_set(st, "bending", scene->bending_off ? "off" : "on");
  r = r ? r : set_num(st, "grading", scene->gauge.grading);
  r = r ? r : set_num(st, "neck.density", scene->gauge.neck_density);
  r = r ? r : set_num(st, "neck.position", scene->gauge.neck_position);
  r = r ? r : set_num(st, "neck.width", scene->gauge.neck_width);
  r = r ? r : set_num(st, "neck.auto", scene->gauge_neck_auto);
  r = r ? r : put_local_profile(st, &scene->gauge);
  r = r ? r : set_num(st, "nmax", scene->max_harmonics);
  r = r ? r : set_num(st, "reference.symmetric", scene->reference.symmetric ? 1 : 0);
  return r;
}

int autosave_write(vf_session *s, const vf_scene *scene, const vf_task *task, char *err,
                   size_t esz) {
  vf_state *st = malloc(sizeof *st);
  if (!st) {
    snprintf(err, esz, "out of memory");
    return CMD_ERROR;
  }
  int r = vf_state_init(st, &scene->shape);
  r = r ? r : state_put_settings(st, scene);
  if (!r && task) {
    switch (task->kind) {
    case VF_TASK_STEP:
    case VF_TASK_RUN:
      r = vf_state_set(st, "resume", task->kind == VF_TASK_RUN ? "run" : "step");
      r = r ? r : set_num(st, "resume.t_end", task->t_end);
      r = r ? r : set_num(st, "resume.every", task->every);
      break;
    case VF_TASK_RELAX:
      r = vf_state_set(st, "resume", "relax");
      r = r ? r : set_num(st, "resume.vn_tol", task->vn_tol);
      r = r ? r : set_num(st, "resume.t_max", task->t_max);
      break;
    case VF_TASK_CONTINUE:
      r = vf_state_set(st, "resume", "continue");
      r = r ? r : set_num(st, "resume.rate_end", task->rate_end);
      r = r ? r : set_num(st, "resume.ds", task->ds);
      r = r ? r : set_num(st, "resume.folds", task->folds);
      r = r ? r : set_num(st, "resume.asym", task->asym);
      r = r ? r : set_num(st, "resume.refine", task->refine);
      break;
    default: break;
    }
  }
  if (r) {
    snprintf(err, esz, "%s: %s", scene->autosave_file, vf_status_string(r));
    free(st);
    return CMD_ERROR;
  }
  const vf_history_row *rows;
  const int n = physics_history(s, &rows);
  vf_state_table tabs[2];
  memset(tabs, 0, sizeof tabs);
  vf_state_table *ref = &tabs[1];
  snprintf(ref->name, sizeof ref->name, "reference");
  ref->n_columns = 3;
  snprintf(ref->columns[0], sizeof ref->columns[0], "j");
  snprintf(ref->columns[1], sizeof ref->columns[1], "P");
  snprintf(ref->columns[2], sizeof ref->columns[2], "Z");
  double refv[3 * (VF_MAX_HARMONICS + 1)];
  const vf_shape *rs = &scene->reference;
  ref->n_rows =
      rs->n_harmonics >= 1 && rs->n_harmonics <= VF_MAX_HARMONICS ? rs->n_harmonics + 1 : 0;
  for (long j = 0; j < ref->n_rows; ++j) {
    refv[3 * j] = (double)j;
    refv[3 * j + 1] = j ? rs->rho[j] : 0.0;
    refv[3 * j + 2] = rs->z[j];
  }
  ref->values = refv;
  vf_state_table *h0 = &tabs[0];
  snprintf(h0->name, sizeof h0->name, "history");
  h0->n_columns = HISTORY_COLUMNS;
  for (int k = 0; k < HISTORY_COLUMNS; ++k)
    snprintf(h0->columns[k], sizeof h0->columns[k], "%s", history_columns[k]);
  h0->values = n > 0 ? malloc((size_t)n * HISTORY_COLUMNS * sizeof(double)) : NULL;
  if (n > 0 && !h0->values) {
    snprintf(err, esz, "out of memory");
    free(st);
    return CMD_ERROR;
  }
  long m = 0;
  for (int i = 0; i < n; ++i) {
    const vf_history_row *h = &rows[i];
    const double v[HISTORY_COLUMNS] = {
        h->t,           h->half_length,   h->central_radius, h->max_radius,          h->e,
        h->sigma0,      h->area_drift,    h->volume_drift,   h->max_normal_velocity, h->dt,
        h->n_harmonics, (double)h->method};
    int finite = 1;
    for (int k = 0; k < HISTORY_COLUMNS; ++k) finite &= isfinite(v[k]) != 0;
    if (!finite) continue; /* a row the file cannot hold; `table history` shows it as - */
    memcpy(h0->values + m * HISTORY_COLUMNS, v, sizeof v);
    ++m;
  }
  h0->n_rows = m;
  r = vf_state_save_tables(scene->autosave_file, st, tabs, ref->n_rows > 0 ? 2 : 1, err, esz);
  free(h0->values);
  free(st);
  return r ? CMD_ERROR : CMD_OK;
}

/* The settings that change the integration (method, symmetry, bending, the gauge, nmax)
 * from an autosave into the scene, each checked. */
static int load_integration_settings(vf_session *s, vf_scene *scene, const vf_state *st,
                                     const char *path) {
  const char *m = vf_state_get(st, "method");
  const char *sym = vf_state_get(st, "symmetry"), *bend = vf_state_get(st, "bending");
  double grading = scene->gauge.grading;
  if (m) {
    vf_method meth;
    if (vf_stepper_method_parse(m, &meth))
      return cli_error(s, "%s: method = %.40s: unknown method (radau5, semi-implicit or dopri5)",
                       path, m);
    scene->method = (int)meth;
  }
  if (sym) {
    if (strcmp(sym, "on") && strcmp(sym, "off"))
      return cli_error(s, "%s: symmetry = %.40s: expected on or off", path, sym);
    scene->symmetry_off = strcmp(sym, "off") == 0;
  }
  if (bend) {
    if (strcmp(bend, "on") && strcmp(bend, "off"))
      return cli_error(s, "%s: bending = %.40s: expected on or off", path, bend);
    scene->bending_off = strcmp(bend, "off") == 0;
  }
  int g = state_number(s, st, path, "grading", &grading);
  if (g < 0) return CMD_ERROR;
  if (g && !(grading >= 0.0 && grading < 1.0))
    return cli_error(s, "%s: grading must be in [0, 1)", path);
  vf_gauge_profile neck;
  scene_gauge_profile(scene, &neck);
  neck.grading = g ? grading : scene->gauge.grading;
  if (state_number(s, st, path, "neck.density", &neck.neck_density) < 0 ||
      state_number(s, st, path, "neck.position", &neck.neck_position) < 0 ||
      state_number(s, st, path, "neck.width", &neck.neck_width) < 0 ||
      get_local_profile(s, st, path, &neck) != CMD_OK)
    return CMD_ERROR;
  double neck_auto = scene->gauge_neck_auto;
  if (state_number(s, st, path, "neck.auto", &neck_auto) < 0) return CMD_ERROR;
  if (neck_auto != 0.0 && neck_auto != 1.0)
    return cli_error(s, "%s: neck.auto must be 0 or 1", path);
  if (vf_gauge_profile_check(&neck))
    return cli_error(s,
                     "%s: neck.density must be in [1, 10], neck.width in (0, 0.2], "
                     "neck.position in (0, 0.5) and gauge.log_psi below 50 in size",
                     path);
  double nmax = scene->max_harmonics;
  int have_nmax = state_number(s, st, path, "nmax", &nmax);
  if (have_nmax < 0) return CMD_ERROR;
  if (have_nmax && !(nmax >= 8.0 && nmax <= VF_MAX_HARMONICS && nmax == floor(nmax)))
    return cli_error(s, "%s: nmax must be an integer in [8, %d]", path, VF_MAX_HARMONICS);
  scene->gauge = neck;
  scene->gauge.grading = grading;
  scene->gauge_neck_auto = (int)neck_auto;
  scene->max_harmonics = (int)nmax;
  return CMD_OK;
}

/* The command to resume (resume = run|step|relax|continue and its resume.* target) into
 * *task; a task of kind 0 without one. */
static int load_resume_task(vf_session *s, const vf_state *st, const char *path, vf_task *task) {
  memset(task, 0, sizeof *task);
  const char *what = vf_state_get(st, "resume");
  if (!what) return CMD_OK;
  double x[4] = {0, 0, 0, 0};
  int ok = 1;
  if (strcmp(what, "run") == 0 || strcmp(what, "step") == 0) {
    task->kind = what[0] == 'r' ? VF_TASK_RUN : VF_TASK_STEP;
    ok = state_number(s, st, path, "resume.t_end", &x[0]) == 1 &&
         state_number(s, st, path, "resume.every", &x[1]) >= 0;
    task->t_end = x[0];
    task->every = x[1] > 0.0 ? x[1] : 0.0;
  } else if (strcmp(what, "relax") == 0) {
    task->kind = VF_TASK_RELAX;
    ok = state_number(s, st, path, "resume.vn_tol", &x[0]) == 1 &&
         state_number(s, st, path, "resume.t_max", &x[1]) == 1 && x[0] > 0.0;
    task->vn_tol = x[0];
    task->t_max = x[1];
  } else if (strcmp(what, "continue") == 0) {
    task->kind = VF_TASK_CONTINUE;
    ok = state_number(s, st, path, "resume.rate_end", &x[0]) == 1 &&
         state_number(s, st, path, "resume.ds", &x[1]) == 1 &&
         state_number(s, st, path, "resume.folds", &x[2]) >= 0 &&
         state_number(s, st, path, "resume.asym", &x[3]) >= 0 && x[1] > 0.0 && x[1] <= 10.0 &&
         x[2] >= 0.0 && x[2] <= 8.0;
    task->rate_end = x[0];
    task->ds = x[1];
    task->folds = (int)x[2];
    task->asym = x[3] != 0.0;
    /* absent from files written before refine was kept: 0, N fixed */
    double refine = 0.0;
    if (ok && state_number(s, st, path, "resume.refine", &refine) < 0) ok = 0;
    task->refine = refine != 0.0;
  } else {
    return cli_error(s, "%s: resume = %.40s: expected run, step, relax or continue", path, what);
  }
  if (!ok) {
    if (s->err_set) return CMD_ERROR;
    return cli_error(s, "%s: incomplete resume.* parameters for '%s'", path, what);
  }
  return CMD_OK;
}

/* The table "reference" (j P_j Z_j) as the scene's reference shape. */
static int load_reference(vf_session *s, vf_scene *scene, const vf_state *st, const char *path,
                          const vf_state_table *reft) {
  double rsym = 0.0;
  const long m_ref = reft->n_rows;
  if (reft->n_columns != 3 || m_ref < 2 || m_ref > VF_MAX_HARMONICS + 1 ||
      state_number(s, st, path, "reference.symmetric", &rsym) < 0)
    return s->err_set ? CMD_ERROR : cli_error(s, "%s: bad table reference", path);
  vf_shape ref;
  vf_shape_init(&ref, (int)m_ref - 1, rsym != 0.0);
  for (long j = 0; j < m_ref; ++j) {
    ref.rho[j] = j ? reft->values[3 * j + 1] : 0.0;
    ref.z[j] = reft->values[3 * j + 2];
  }
  vf_observables o;
  if (vf_geometry_observables(&ref, 0, &o) != VF_OK || !(o.volume > 0.0))
    return cli_error(s, "%s: the reference shape is invalid", path);
  scene->reference = ref;
  scene->reference_rate = NAN; /* the file does not say at which rate it was */
  return CMD_OK;
}

/* The rows of the table "history", its columns found by name (a missing one other than t
 * reads as NAN); *rows is allocated, the caller frees it. */
static int load_history(vf_session *s, const vf_scene *scene, const char *path,
                        const vf_state_table *hist, vf_history_row **rows, int *n) {
  int col[HISTORY_COLUMNS];
  for (int k = 0; k < HISTORY_COLUMNS; ++k) {
    col[k] = -1;
    for (int c = 0; c < hist->n_columns; ++c)
      if (strcmp(hist->columns[c], history_columns[k]) == 0) col[k] = c;
  }
  if (col[0] < 0) return cli_error(s, "%s: table history has no column t", path);
  *rows = calloc((size_t)hist->n_rows, sizeof **rows);
  if (!*rows) return cli_error(s, "out of memory");
  for (long i = 0; i < hist->n_rows; ++i) {
    double v[HISTORY_COLUMNS];
    for (int k = 0; k < HISTORY_COLUMNS; ++k)
      v[k] = col[k] >= 0 ? hist->values[i * hist->n_columns + col[k]] : NAN;
    vf_history_row *h = &(*rows)[(*n)++];
    h->t = v[0], h->half_length = v[1], h->central_radius = v[2], h->max_radius = v[3];
    h->e = v[4], h->sigma0 = v[5], h->area_drift = v[6], h->volume_drift = v[7];
    h->max_normal_velocity = v[8], h->dt = v[9];
    h->n_harmonics = isfinite(v[10]) && fabs(v[10]) < 1e6 ? (int)v[10] : 0;
    h->method = isfinite(v[11]) && v[11] >= 0.0 && v[11] <= 2.0 ? (vf_method)(int)v[11]
                                                                : (vf_method)scene->method;
  }
  return CMD_OK;
}

/* The file's tables, read again: the reference shape into the scene, the history rows
 * into *rows (n of them). */
static int load_tables(vf_session *s, vf_scene *scene, const vf_state *st, const char *path,
                       vf_history_row **rows, int *n) {
  vf_state *tmp = malloc(sizeof *tmp);
  if (!tmp) return cli_error(s, "out of memory");
  vf_state_table tabs[2];
  int nt = 0;
  char err[VF_STATE_ERROR_MAX];
  int r = vf_state_load_tables(path, tmp, tabs, 2, &nt, err, sizeof err);
  free(tmp);
  if (r) return cli_error(s, "%s", err);
  const vf_state_table *hist = NULL, *reft = NULL;
  for (int i = 0; i < nt; ++i) {
    if (strcmp(tabs[i].name, "history") == 0) hist = &tabs[i];
    if (strcmp(tabs[i].name, "reference") == 0) reft = &tabs[i];
  }
  r = reft ? load_reference(s, scene, st, path, reft) : CMD_OK;
  if (r == CMD_OK && hist && hist->n_rows > 0) r = load_history(s, scene, path, hist, rows, n);
  vf_state_tables_free(tabs, nt);
  return r;
}

int autosave_load_extras(vf_session *s, vf_scene *scene, const vf_state *st, const char *path,
                         vf_task *resume) {
  int r = load_integration_settings(s, scene, st, path);
  if (r != CMD_OK) return r;
  /* a saved state is in the gauge and at the N it was saved with */
  scene->resolution_chosen = 1;
  vf_task task;
  if ((r = load_resume_task(s, st, path, &task)) != CMD_OK) return r;
  vf_history_row *rows = NULL;
  int n = 0;
  if ((r = load_tables(s, scene, st, path, &rows, &n)) != CMD_OK) {
    free(rows);
    return r;
  }
  /* commit: nothing below fails on input */
  r = physics_set_history(s, rows, n);
  free(rows);
  if (r) return cli_error(s, "out of memory");
  *resume = task;
  return CMD_OK;
}
