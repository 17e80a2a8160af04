/* vesiflow workbench: the command table, the handlers of the commands on the scene and
 * the session, and those that run another command from the table: `watch CMD` (with the
 * dashboard, or the line mode where there is none) and `resume` (the interrupted
 * command, with its remaining target).
 *
 * A handler has the signature
 *   int handler(vf_session *s, vf_scene *scene, vf_args *args);
 * where `scene` is a copy of the session's scene: the handler changes it freely and
 * the dispatcher commits it only when the handler returns CMD_OK.  Arguments are read
 * with the arg_* getters (args.c), which report precise errors, and arg_finish()
 * rejects anything left over.  Errors are reported with cli_error() (bad input,
 * CMD_ERROR) or cli_numeric() (a failure of the core, CMD_NUMERIC). */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "commands.h"

#include "args.h"
#include "autosave.h"
#include "barrier.h"
#include "dashboard.h"
#include "diagnostics.h"
#include "expr.h"
#include "physics.h"
#include "physics_commands.h"
#include "plot.h"
#include "progress.h"
#include "progress_display.h"
#include "record.h"
#include "scene.h"
#include "session.h"
#include "settings.h"
#include "values.h"

static int need_shape(vf_session *s, const vf_scene *scene) {
  if (scene->have_shape) return 0;
  cli_error(s, "no shape yet (use sphere, spheroid or load)");
  return -1;
}

static int get_harmonics(vf_session *s, vf_args *a, int *n) {
  return arg_int_range(s, a, "N", 1, VF_MAX_HARMONICS, "number of harmonics", n);
}

static int cmd_sphere(vf_session *s, vf_scene *scene, vf_args *a) {
  int n = VF_DEFAULT_HARMONICS;
  if (get_harmonics(s, a, &n) < 0 || arg_finish(s, a) < 0) return CMD_ERROR;
  vf_shape sh;
  int st = vf_shape_sphere(&sh, 1.0, n);
  if (st) return cli_numeric(s, st, "sphere");
  return scene_new_shape(s, scene, &sh, "sphere");
}

static int cmd_spheroid(vf_session *s, vf_scene *scene, vf_args *a) {
  double v = 0.0;
  int n = VF_DEFAULT_HARMONICS;
  int r = arg_double_range(s, a, "v", 0.0, 1, 1.0, 0, "reduced volume", &v);
  if (r < 0) return CMD_ERROR;
  int oblate = arg_flag(s, a, "oblate"), prolate = arg_flag(s, a, "prolate");
  if (get_harmonics(s, a, &n) < 0 || arg_finish(s, a) < 0) return CMD_ERROR;
  if (r == 0) return cli_error(s, "missing v=X (the reduced volume, 0 < X <= 1)");
  if (oblate && prolate) return cli_error(s, "give either oblate or prolate, not both");
  vf_shape sh;
  double q;
  int st = vf_shape_spheroid(&sh, v, oblate, n, &q);
  if (st) return cli_numeric(s, st, "spheroid v=%.10g", v);
  return scene_new_shape(s, scene, &sh, oblate ? "oblate" : "prolate");
}

/* The current shape carried with another number of harmonics: zero padding is
 * exact, truncation drops the tail (its size is reported). */
static int cmd_resample(vf_session *s, vf_scene *scene, vf_args *a) {
  int n = 0;
  const int r = get_harmonics(s, a, &n);
  if (r < 0 || arg_finish(s, a) < 0) return CMD_ERROR;
  if (r == 0) return cli_error(s, "missing N=n (the number of harmonics, 1..%d)", VF_MAX_HARMONICS);
  if (!scene->have_shape) return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  vf_shape sh = scene->shape;
  double dropped = 0.0, largest = 0.0;
  for (int j = 1; j <= sh.n_harmonics; ++j) {
    const double c = fmax(fabs(sh.rho[j]), fabs(sh.z[j]));
    largest = fmax(largest, c);
    if (j > n) dropped = fmax(dropped, c);
  }
  int st = vf_shape_resample(&sh, n);
  if (st) return cli_numeric(s, st, "resample N=%d", n);
  scene->shape = sh;
  scene->resolution_chosen = 1;
  scene->harmonics_fixed = 1;
  snprintf(scene->resolution_note, sizeof scene->resolution_note, "N=%d by resample", n);
  fprintf(s->out, "resample: N=%d, largest dropped coefficient %.2e (relative), tail %.2e\n", n,
          largest > 0.0 ? dropped / largest : 0.0, vf_dynamics_tail(&sh, 0.2));
  return CMD_OK;
}

static void show_line(vf_session *s, const char *name, const char *value) {
  fprintf(s->out, "%s = %s\n", name, value);
}

/* The unit `show` prints after the number of `name` ("" for none) in the scene's units
 * (docs/design.md section 3: kappa = eta = 1, lengths in a or R0, time eta u^3/kappa);
 * "@" stands for the length unit. */
static void show_unit(const vf_scene *scene, const char *name, char *buf, size_t n) {
  static const char *const units[][2] = {{"area", "@^2"},
                                         {"volume", "@^3"},
                                         {"L", "@"},
                                         {"R", "@"},
                                         {"Rmax", "@"},
                                         {"L_c", "@"},
                                         {"R_c", "@"},
                                         {"sigma0", "kappa/@^2"},
                                         {"vn", "kappa/(eta @^2)"},
                                         {"t", "eta @^3/kappa"},
                                         {"rate_c", "kappa/(eta @^3)"}};
  const vf_setting *st = setting_find(name);
  if (st) {
    setting_unit(st, scene, buf, n);
    return;
  }
  buf[0] = 0;
  for (size_t i = 0; i < sizeof units / sizeof *units; ++i)
    if (strcmp(name, units[i][0]) == 0) {
      size_t k = 0;
      for (const char *c = units[i][1]; *c && k + 3 < n; ++c)
        if (*c == '@')
          k += (size_t)snprintf(buf + k, n - k, "%s", scene->units == UNITS_R0 ? "R0" : "a");
        else
          buf[k++] = *c;
      buf[k] = 0;
    }
}

/* One `show` entry into buf; returns 1, or -1 after an error. */
static int show_value(vf_session *s, const vf_scene *scene, const char *name, char *buf, size_t n) {
  const vf_setting *st = setting_find(name);
  if (st) return setting_show(s, scene, st, buf, n);
  if (strcmp(name, "branch") == 0)
    snprintf(buf, n, "%s", scene->branch);
  else if (strcmp(name, "resolution") == 0)
    snprintf(buf, n, "%s",
             scene->resolution_note[0] ? scene->resolution_note
             : !scene->have_shape      ? "no shape yet"
             : scene->gauge_auto ? "not chosen yet: the next command that makes or follows a state "
                                   "chooses the gauge and N for tol"
                                 : "not chosen yet: the next command chooses N for tol in the "
                                   "gauge set by hand");
  else {
    double x;
    int r = scene_value(s, scene, name, &x);
    if (r < 0) return -1;
    if (r == 0) {
      cli_error(s, "unknown name '%.60s' (see 'help show')", name);
      return -1;
    }
    char nb[32];
    if (strcmp(name, "N") == 0 || strcmp(name, "symmetric") == 0)
      snprintf(buf, n, "%d", (int)x);
    else
      snprintf(buf, n, "%s", fmt_num(scene->digits, x, nb));
  }
  return 1;
}

static int cmd_show(vf_session *s, vf_scene *scene, vf_args *a) {
  static const char *const all_settings[] = {"branch", "units",    "rate",    "t",        "tol",
                                             "method", "symmetry", "grading", "terminal", NULL};
  static const char *const all_shape[] = {"N", "symmetric", "v",    "area", "volume", "e",
                                          "L", "R",         "Rmax", "asym", NULL};
  const char *names[VF_ARGS_MAX + 32];
  int k = 0;
  for (int i = 0; i < a->argc; ++i) {
    if (a->argv[i].key) return cli_error(s, "unexpected argument '%s'", a->argv[i].text);
    names[k++] = a->argv[i].value;
  }
  if (k == 0) {
    for (int i = 0; all_settings[i]; ++i) names[k++] = all_settings[i];
    if (scene->have_shape)
      for (int i = 0; all_shape[i]; ++i) names[k++] = all_shape[i];
  }
  /* Compute everything first: a failing show prints nothing. */
  char(*vals)[256] = calloc((size_t)k, sizeof *vals);
  if (!vals) return cli_error(s, "out of memory");
  for (int i = 0; i < k; ++i)
    if (show_value(s, scene, names[i], vals[i], sizeof vals[i]) < 0) {
      free(vals);
      return CMD_ERROR;
    }
  for (int i = 0; i < k; ++i) {
    /* a number carries its unit; words (auto, unset, prolate) do not */
    char unit[64], line[340];
    double x;
    const char *why;
    show_unit(scene, names[i], unit, sizeof unit);
    if (unit[0] && parse_number(vals[i], &x, &why)) {
      snprintf(line, sizeof line, "%s %s", vals[i], unit);
      show_line(s, names[i], line);
    } else
      show_line(s, names[i], vals[i]);
  }
  if (a->argc == 0 && !scene->have_shape) show_line(s, "shape", "none");
  free(vals);
  return CMD_OK;
}

static int cmd_set(vf_session *s, vf_scene *scene, vf_args *a) {
  const char *name = NULL, *value = NULL;
  char label[128];
  if (a->argc >= 1 && a->argv[0].key) { /* set NAME=VALUE */
    name = a->argv[0].key;
    value = a->argv[0].value;
    a->argv[0].used = 1;
    snprintf(label, sizeof label, "%.100s", a->argv[0].text);
  } else {
    char names[400], what[440];
    setting_names_list(names, sizeof names);
    snprintf(what, sizeof what, "NAME (one of %s)", names);
    if (arg_word(s, a, what, 1, &name) < 0) return CMD_ERROR;
    if (arg_word(s, a, "VALUE", 1, &value) < 0) return CMD_ERROR;
    snprintf(label, sizeof label, "%.20s %.80s", name, value);
  }
  if (arg_finish(s, a) < 0) return CMD_ERROR;
  return setting_set(s, scene, name, value, label);
}

/* ---- files ---- */

static int cmd_save(vf_session *s, vf_scene *scene, vf_args *a) {
  const char *path;
  if (arg_word(s, a, "FILE", 1, &path) < 0 || arg_finish(s, a) < 0) return CMD_ERROR;
  if (need_shape(s, scene) < 0) return CMD_ERROR;
  if (!*path) return cli_error(s, "empty file name");
  vf_state st;
  int r = vf_state_init(&st, &scene->shape);
  r = r ? r : state_put_settings(&st, scene);
  if (r) return cli_numeric(s, r, "save %s", path);
  char err[VF_STATE_ERROR_MAX];
  r = vf_state_save(path, &st, err, sizeof err);
  if (r == VF_ENONFINITE) return cli_numeric(s, r, "%s", path);
  if (r) return cli_error(s, "%s", err);
  return CMD_OK;
}

static int cmd_load(vf_session *s, vf_scene *scene, vf_args *a) {
  const char *path;
  if (arg_word(s, a, "FILE", 1, &path) < 0) return CMD_ERROR;
  if (!strcmp(path, "contour") && a->argc > 1) { /* load contour FILE: points of a meridian */
    if (arg_word(s, a, "FILE", 1, &path) < 0 || arg_finish(s, a) < 0) return CMD_ERROR;
    return contour_load(s, scene, path);
  }
  if (arg_finish(s, a) < 0) return CMD_ERROR;
  vf_state *st = malloc(sizeof *st);
  if (!st) return cli_error(s, "out of memory");
  char err[VF_STATE_ERROR_MAX];
  int r = vf_state_load(path, st, err, sizeof err);
  if (r) {
    free(st);
    return cli_error(s, "%s", err);
  }
  vf_scene next = *scene;
  double rate = 0.0, t = 0.0, tol = scene->tol, r0 = 0.0;
  if (state_number(s, st, path, "rate", &rate) < 0 || state_number(s, st, path, "t", &t) < 0 ||
      state_number(s, st, path, "tol", &tol) < 0 || state_number(s, st, path, "R0", &r0) < 0) {
    free(st);
    return CMD_ERROR;
  }
  if (!(tol > 0.0 && tol < 1.0)) {
    free(st);
    return cli_error(s, "%s: tol must be in (0, 1)", path);
  }
  const char *units = vf_state_get(st, "units");
  if (units && strcmp(units, "a") && strcmp(units, "R0")) {
    free(st);
    return cli_error(s, "%s: units = %.40s: expected a or R0", path, units);
  }
  const char *branch = vf_state_get(st, "branch");
  r = scene_new_shape(s, &next, &st->shape, branch ? branch : "loaded");
  if (r) {
    free(st);
    return r;
  }
  next.rate = rate;
  next.reference_rate = rate; /* the loaded shape is the reference, at its rate */
  next.t = t;
  next.tol = tol;
  if (units) next.units = strcmp(units, "R0") == 0 ? UNITS_R0 : UNITS_A;
  if (r0 > 0.0) next.r0 = r0;
  vf_task resume;
  r = autosave_load_extras(s, &next, st, path, &resume); /* settings, history, resume */
  if (r) {
    free(st);
    return r;
  }
  progress_set_resume(s, resume.kind != VF_TASK_NONE ? &resume : NULL);
  /* the saved resolution is kept until a command that makes or follows a state checks it */
  snprintf(next.resolution_note, sizeof next.resolution_note,
           "N=%d as loaded from %.60s; the next command that makes or follows a state "
           "checks it against tol",
           next.shape.n_harmonics, path);
  *scene = next;
  free(st);
  return CMD_OK;
}

static int cmd_source(vf_session *s, vf_scene *scene, vf_args *a) {
  const char *path;
  if (arg_word(s, a, "FILE", 1, &path) < 0) return CMD_ERROR;
  /* The remaining words are the script's $1..$9. */
  char *argv[10];
  int argc = 0;
  argv[argc++] = (char *)path;
  for (int i = 0; i < a->argc; ++i)
    if (!a->argv[i].used) {
      if (argc == 10) return cli_error(s, "more than 9 script arguments");
      a->argv[i].used = 1;
      argv[argc++] = a->argv[i].text;
    }
  int r = s->run_file(s, path, argc, argv);
  /* Commands of the script committed to the session as they ran. */
  *scene = s->scene;
  return r;
}

static int cmd_echo(vf_session *s, vf_scene *scene, vf_args *a) {
  (void)scene;
  for (int i = 0; i < a->argc; ++i) fprintf(s->out, "%s%s", i ? " " : "", a->argv[i].text);
  fputc('\n', s->out);
  return CMD_OK;
}

static int cmd_print(vf_session *s, vf_scene *scene, vf_args *a) {
  if (!*a->rest) return cli_error(s, "missing EXPR");
  double x;
  if (expr_eval(s, scene, a->rest, &x) < 0) return CMD_ERROR;
  char nb[32];
  fprintf(s->out, "%s\n", fmt_num(scene->digits, x, nb));
  return CMD_OK;
}

static int cmd_cd(vf_session *s, vf_scene *scene, vf_args *a) {
  (void)scene;
  const char *dir = NULL;
  if (arg_word(s, a, "DIR", 0, &dir) < 0 || arg_finish(s, a) < 0) return CMD_ERROR;
  if (!dir) dir = getenv("HOME");
  if (!dir) return cli_error(s, "missing DIR (and HOME is not set)");
  if (chdir(dir) != 0) return cli_error(s, "%s: %s", dir, strerror(errno));
  return CMD_OK;
}

static int cmd_pwd(vf_session *s, vf_scene *scene, vf_args *a) {
  (void)scene;
  if (arg_finish(s, a) < 0) return CMD_ERROR;
  char *d = getcwd(NULL, 0);
  if (!d) return cli_error(s, "%s", strerror(errno));
  fprintf(s->out, "%s\n", d);
  free(d);
  return CMD_OK;
}

/* "  TITLE: a, b, c." wrapped to 80 columns. */
static void help_names(vf_session *s, const char *title, const char *(*name)(int)) {
  int col = fprintf(s->out, "  %s:", title);
  for (int i = 0; name(i); ++i) {
    const int w = (int)strlen(name(i)) + 2; /* the name, its comma or full stop, a space */
    if (col + w > 80) {
      fprintf(s->out, "\n ");
      col = 1;
    }
    col += fprintf(s->out, " %s%s", name(i), name(i + 1) ? "," : ".");
  }
  fputc('\n', s->out);
}

/* One line a setting, from the settings table: "  NAME  VALUES (default D UNIT): HELP",
 * the help wrapped at 80 columns under the values. */
static void help_settings(vf_session *s, const vf_scene *scene) {
  enum { INDENT = 19, WIDTH = 80 };
  for (int i = 0; setting_at(i); ++i) {
    const vf_setting *st = setting_at(i);
    char unit[64], line[512];
    setting_unit(st, scene, unit, sizeof unit);
    snprintf(line, sizeof line, "  %-*s %s (default %s%s%s): %s", INDENT - 3, st->name, st->values,
             st->fallback, *unit ? " " : "", unit, st->help);
    const char *p = line;
    int indent = 0;
    while ((int)strlen(p) + indent > WIDTH) {
      int cut = WIDTH - indent;
      while (cut > 0 && p[cut] != ' ') --cut;
      if (cut <= 0) break;
      fprintf(s->out, "%*s%.*s\n", indent, "", cut, p);
      p += cut + 1;
      indent = INDENT;
    }
    fprintf(s->out, "%*s%s\n", indent, "", p);
  }
}

static int cmd_help(vf_session *s, vf_scene *scene, vf_args *a) {
  const char *name = NULL;
  if (arg_word(s, a, "COMMAND", 0, &name) < 0 || arg_finish(s, a) < 0) return CMD_ERROR;
  if (!name) {
    fprintf(s->out, "Commands (help COMMAND for details; man vesiflow-commands):\n");
    for (int i = 0; i < vf_n_commands; ++i) {
      char syn[96];
      snprintf(syn, sizeof syn, "%s %s", vf_commands[i].name, vf_commands[i].synopsis);
      if (strlen(syn) > 34)
        fprintf(s->out, "  %s\n  %-34s %s\n", syn, "", vf_commands[i].summary);
      else
        fprintf(s->out, "  %-34s %s\n", syn, vf_commands[i].summary);
    }
    return CMD_OK;
  }
  const vf_command *c = command_find(name);
  if (!c) return cli_error(s, "no command '%.60s' (type 'help' for the list)", name);
  fprintf(s->out, "%s %s\n  %s\n%s", c->name, c->synopsis, c->summary, c->help);
  /* the names from the lists show and set use, so the help cannot fall behind */
  if (strcmp(c->name, "show") == 0) help_names(s, "Names", show_name);
  if (strcmp(c->name, "set") == 0) help_settings(s, scene);
  return CMD_OK;
}

static int cmd_quit(vf_session *s, vf_scene *scene, vf_args *a) {
  (void)scene;
  if (arg_finish(s, a) < 0) return CMD_ERROR;
  return CMD_QUIT;
}

static int cmd_record(vf_session *s, vf_scene *scene, vf_args *a) {
  (void)scene;
  const char *path;
  if (arg_word(s, a, "FILE or stop", 1, &path) < 0 || arg_finish(s, a) < 0) return CMD_ERROR;
  if (strcmp(path, "stop") == 0) {
    if (!s->record) return cli_error(s, "not recording");
    return record_stop(s);
  }
  if (!*path) return cli_error(s, "empty file name");
  return record_start(s, path);
}

/* ---- the table ---- */

/* ---- watch CMD ARGS... ---- */

/* Runs the handler of `name` with the arguments of `a` after the first `skip` words. */
static int run_inner(vf_session *s, vf_scene *scene, vf_args *a, int skip, const char *name) {
  const vf_command *c = command_find(name);
  if (!c) return cli_error(s, "unknown command '%.40s'", name);
  vf_args *in = calloc(1, sizeof *in);
  if (!in) return cli_error(s, "out of memory");
  in->command = c->name;
  const char *rest = a->rest;
  for (int k = 0; k < skip; ++k) {
    while (*rest && *rest != ' ' && *rest != '\t') ++rest;
    while (*rest == ' ' || *rest == '\t') ++rest;
  }
  in->rest = rest;
  for (int i = skip; i < a->argc; ++i) {
    in->argv[in->argc++] = a->argv[i];
    in->argv[in->argc - 1].used = 0;
    a->argv[i].used = 1;
  }
  int r = c->handler(s, scene, in);
  free(in);
  if (r != CMD_OK && s->err_set) {
    /* name the inner command: "watch: run: ..." */
    char tmp[sizeof s->err];
    snprintf(tmp, sizeof tmp, "%.20s: %.1000s", c->name, s->err);
    snprintf(s->err, sizeof s->err, "%s", tmp);
  }
  return r;
}

/* Why the dashboard cannot be used here, or NULL. */
static const char *no_dashboard(vf_session *s) {
#ifndef HAVE_CURSES
  (void)s;
  return "built without curses";
#else
  const char *term = getenv("TERM");
  if (!isatty(STDOUT_FILENO)) return "standard output is not a terminal";
  if (!isatty(STDIN_FILENO)) return "standard input is not a terminal";
  if (!term || !*term || strcmp(term, "dumb") == 0) return "TERM is unset or dumb";
  if (!s->input || !s->input->interactive) return "not an interactive session";
  return NULL;
#endif
}

static int cmd_watch(vf_session *s, vf_scene *scene, vf_args *a) {
  if (a->argc == 0 || a->argv[0].key)
    return cli_error(s, "missing CMD (run, relax, continue, step, stationary or resume)");
  const char *name = a->argv[0].value;
  a->argv[0].used = 1;
  const vf_command *c = command_find(name);
  if (!c || !(c->flags & VF_CMD_WATCHABLE))
    return cli_error(s, "cannot watch '%.40s' (run, relax, continue, step, stationary or resume)",
                     name);
  if (!scene->have_shape) return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  const char *why = no_dashboard(s);
  const vf_progress_hook *hook = &vf_line_progress;
#ifdef HAVE_CURSES
  if (!why) {
    hook = dashboard_hook(s, &why);
    if (!hook) hook = &vf_line_progress;
  }
#endif
  progress_line_note(why);
  const vf_progress_hook *before = s->display;
  progress_set_hook(s, hook);
  int r = run_inner(s, scene, a, 1, name);
  progress_line_note(NULL);
  /* the dashboard leaves the screen in its end hook; make sure on any path */
#ifdef HAVE_CURSES
  dashboard_leave(s);
#endif
  progress_set_hook(s, before);
  return r;
}

/* ---- resume ---- */

static int cmd_resume(vf_session *s, vf_scene *scene, vf_args *a) {
  if (arg_finish(s, a) < 0) return CMD_ERROR;
  vf_task task;
  if (!progress_resume_task(s, &task))
    return cli_error(s, "nothing to resume (no interrupted run, step, relax or continue; load an "
                        "autosave file)");
  if (!scene->have_shape) return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  char err[256];
  double u;
  if (scene_length_unit(scene, &u, err, sizeof err)) return cli_error(s, "%s", err);
  const double u3 = u * u * u;
  char w[4][64];
  vf_args *in = calloc(1, sizeof *in);
  if (!in) return cli_error(s, "out of memory");
  const char *name = "run";
  int r;
  switch (task.kind) {
  case VF_TASK_STEP:
  case VF_TASK_RUN:
    if (!(task.t_end > scene->t)) {
      free(in);
      return cli_error(s, "the %s already reached its end (t = %.10g)",
                       progress_task_name(task.kind), task.t_end / u3);
    }
    snprintf(w[0], sizeof w[0], "%.17g", (task.t_end - scene->t) / u3);
    in->argv[in->argc++] = (vf_arg){.text = w[0], .value = w[0]};
    if (task.every > 0.0) {
      snprintf(w[1], sizeof w[1], "every=%.17g", task.every / u3);
      in->argv[in->argc++] = (vf_arg){.text = w[1], .key = "every", .value = w[1] + 6};
    }
    break;
  case VF_TASK_RELAX:
    name = "relax";
    snprintf(w[0], sizeof w[0], "tol=%.17g", task.vn_tol * u * u);
    in->argv[in->argc++] = (vf_arg){.text = w[0], .key = "tol", .value = w[0] + 4};
    if (task.t_max > scene->t) {
      snprintf(w[1], sizeof w[1], "tmax=%.17g", (task.t_max - scene->t) / u3);
      in->argv[in->argc++] = (vf_arg){.text = w[1], .key = "tmax", .value = w[1] + 5};
    }
    break;
  case VF_TASK_CONTINUE:
    name = "continue";
    in->argv[in->argc++] = (vf_arg){.text = "rate", .value = "rate"};
    snprintf(w[0], sizeof w[0], "%.17g", task.rate_end * u3);
    in->argv[in->argc++] = (vf_arg){.text = w[0], .value = w[0]};
    snprintf(w[1], sizeof w[1], "ds=%.17g", task.ds);
    in->argv[in->argc++] = (vf_arg){.text = w[1], .key = "ds", .value = w[1] + 3};
    if (task.folds > 0) {
      snprintf(w[2], sizeof w[2], "folds=%d", task.folds);
      in->argv[in->argc++] = (vf_arg){.text = w[2], .key = "folds", .value = w[2] + 6};
    }
    if (task.asym) in->argv[in->argc++] = (vf_arg){.text = "asym", .value = "asym"};
    /* N follows the branch unless the continuation held it (`fixed`) */
    if (!task.refine) in->argv[in->argc++] = (vf_arg){.text = "fixed", .value = "fixed"};
    break;
  default: free(in); return cli_error(s, "nothing to resume");
  }
  const vf_command *c = command_find(name);
  in->command = c->name;
  in->rest = "";
  if (!s->quiet && isatty(STDERR_FILENO)) {
    char msg[300];
    int n = snprintf(msg, sizeof msg, "resuming: %s", name);
    for (int i = 0; i < in->argc && n > 0 && (size_t)n < sizeof msg; ++i)
      n += snprintf(msg + n, sizeof msg - (size_t)n, " %s", in->argv[i].text);
    cli_diag(s, "note", msg);
  }
  r = c->handler(s, scene, in);
  free(in);
  if (r != CMD_OK && s->err_set) {
    char tmp[sizeof s->err];
    snprintf(tmp, sizeof tmp, "%.20s: %.1000s", name, s->err);
    snprintf(s->err, sizeof s->err, "%s", tmp);
  }
  return r;
}

const vf_command vf_commands[] = {
    {"sphere", "[N=n]", "make the unit sphere the current shape",
     "  The sphere of volume-equivalent radius a = 1 with N harmonics (default 16,\n"
     "  1..512), up-down symmetric. It becomes the reference shape (R0 = 1) and t = 0.\n",
     cmd_sphere, COMPLETE_NONE, 0},
    {"spheroid", "v=X [oblate|prolate] [N=n]", "make a spheroid of reduced volume X",
     "  A spheroid of reduced volume 0 < X <= 1 and volume-equivalent radius a = 1,\n"
     "  prolate unless `oblate` is given, exact with one harmonic and carried with N\n"
     "  harmonics (default 16). It becomes the reference shape and t = 0.\n",
     cmd_spheroid, COMPLETE_NONE, 0},
    {"equilibrium", "v=X | aspect=Y [branch=prolate|oblate|stomatocyte] [tol=X]",
     "the least-bending-energy shape at reduced volume X",
     "  Newton on the Karush-Kuhn-Tucker system of E + sigma A - p V over the Fourier\n"
     "  coefficients, N chosen from the coefficient tail so that the energy is converged\n"
     "  to tol (default 1e-10). aspect=Y finds the prolate with L0/R0 = Y. A second call\n"
     "  on the same branch continues from the previous equilibrium. Prints N, the\n"
     "  iterations, the shape-equation residual, e, sigma and p = p_in - p_out.\n",
     cmd_equilibrium, COMPLETE_NONE, VF_CMD_HEAVY},
    {"resample", "N=n", "carry the current shape with n harmonics",
     "  Zero padding (exact) or truncation of the Fourier series of the current shape;\n"
     "  prints the largest dropped coefficient and the tail of the result. The shape\n"
     "  keeps its place as the scene's shape; t and the reference are unchanged.\n",
     cmd_resample, COMPLETE_NONE, 0},
    {"step", "DT", "advance the dynamics by DT",
     "  Integrates dR/dt . n = v . n over DT (current units) with `set method` and\n"
     "  error control `set tol`. Area and volume drift above 1e-7 stop the run.\n",
     cmd_step, COMPLETE_NONE, VF_CMD_HEAVY | VF_CMD_WATCHABLE},
    {"run", "T [every=DT]", "advance the dynamics by T, recording the history",
     "  As step, with a history row (table history) every DT and at the end. N follows\n"
     "  the coefficient tail, and an interval whose area/volume drift outruns its budget\n"
     "  (half of 1e-7 over the run) is done again at more harmonics. Ctrl-C interrupts\n"
     "  between steps and keeps the state. Where N would pass nmax, the run stops at the\n"
     "  last good output and says what bulbs and necks the shape has become.\n",
     cmd_run, COMPLETE_NONE, VF_CMD_HEAVY | VF_CMD_WATCHABLE},
    {"relax", "[tol=X] [tmax=T]", "run until the shape stops changing",
     "  Runs until max |v.n| <= X (default 1e-6, current units) or until T more time\n"
     "  (default 1000) has passed, which is reported as a failure. Where max |v.n|\n"
     "  stops falling above X (the floor of the truncated series), N is raised by half.\n",
     cmd_relax, COMPLETE_NONE, VF_CMD_HEAVY | VF_CMD_WATCHABLE},
    {"stationary", "[length=L]", "Newton on the stationary problem at the current rate",
     "  v.n = 0 with area and volume held at the reference values and the gauge fixed;\n"
     "  prints the residual sequence (quadratic convergence) and max |v.n|. length=L:\n"
     "  the half-length held at L with the rate free (a regular parameter through a\n"
     "  fold: from `fold keep` it reaches either side); the scene's rate becomes it.\n"
     "  Where Newton from the shape fails at L, the branch is walked in the half-length\n"
     "  from the shape's own (steps of 2 %), and past the branch's reach (L -> a limit\n"
     "  as the rate grows, v > v_c) it says so: `pull length=L` holds a shape there.\n"
     "  Where Newton from the shape fails, the branch is followed from the rate at\n"
     "  which the shape is known to be stationary (0 for an equilibrium), as continue\n"
     "  does. At the solution N is raised by half until max |v.n| <= tol (kappa/(eta\n"
     "  a^2)) and the coefficient tail is below 10 tol, up to nmax (else a warning).\n",
     cmd_stationary, COMPLETE_NONE, VF_CMD_HEAVY | VF_CMD_WATCHABLE},
    {"continue", "rate TO [ds=X] [folds=K] [beyond=W] [asym] [fixed]",
     "follow the stationary branch in the rate",
     "  Pseudo-arclength continuation from the current stationary state towards rate TO,\n"
     "  past folds (located to 1e-9 in the rate) onto the unstable branch; stops after K\n"
     "  folds if folds=K, or with beyond=W at the first point after them with\n"
     "  |1 - rate/rate_c| >= W (both sides for fit fold). Each point gets its leading\n"
     "  symmetric growth rate (and the\n"
     "  asymmetric one with `asym`): see table branch (stability stable_sym: only the\n"
     "  symmetric modes were computed). N is raised by half whenever a point's\n"
     "  coefficient tail passes 10 tol (the rule of run), up to nmax; `fixed` holds N.\n"
     "  Without folds= or beyond=, a branch that turns back at a fold stops at the\n"
     "  first point past it, on the unstable side. ds defaults to 0.5.\n",
     cmd_continue, COMPLETE_NONE, VF_CMD_HEAVY | VF_CMD_WATCHABLE},
    {"fold", "[N=K | tol=T] [keep]", "print the fold of the last branch with an error estimate",
     "  rate_c, L_c and R_c of the last fold found by continue (also `show rate_c`),\n"
     "  converged in N to tol=T (default: set tol), each with an error estimate, the\n"
     "  difference of the last two resolutions. N=K: the fold solved at K harmonics\n"
     "  becomes the fold, its error from the fold again at 1.5 K (a walk along\n"
     "  the branch at fixed half-length, then Newton on the fold's own equations). tol=T:\n"
     "  the fold solved at its own N, then N raised by half at a time (by a quarter\n"
     "  once the last two differences predict the error within T/4) until two\n"
     "  successive rate_c agree to T (relative), up to nmax. keep: the scene becomes\n"
     "  the fold (shape, rate, the neck's place).\n"
     "  When branch points lie above the fold located by continue by more than its\n"
     "  error estimate, it says so and prints their largest rate.\n",
     cmd_fold, COMPLETE_NONE, VF_CMD_HEAVY},
    {"fit", "fold [window=W] | fold lengths [d=D] [n=K] [asym]",
     "fit the square-root laws at the last fold",
     "  Fits |L - L_c| and |lambda - lambda_c| (the leading symmetric growth rate)\n"
     "  against 1 - rate/rate_c over the branch points on both sides of the fold with\n"
     "  1 - rate/rate_c <= W (default 0.1): plain log-log, then with the normal form's\n"
     "  corrections; exponents with their errors: 1/2 for a saddle-node, against a\n"
     "  power-law divergence of L. Only the points at the fold's N enter (refine).\n"
     "  With points on both sides (continue ... beyond=W), also the half-width between\n"
     "  them at equal rate, which needs neither L_c nor lambda_c.\n"
     "  lengths: instead solves K (default 6) pairs of stationary states at fixed\n"
     "  half-length L_c (1 -+ d), d = D 2^k (D default 0.001), at the fold's N, and fits\n"
     "  the pair means (the odd orders of the normal form cancel; the rate differences\n"
     "  remove rate_c): exponents of L - L_c and of lambda_sym against 1 - rate/rate_c\n"
     "  with their errors. asym: also the leading asymmetric growth rate on the stable\n"
     "  side.\n",
     cmd_fit, COMPLETE_NONE, VF_CMD_HEAVY},
    {"spectrum", "[sym|asym|all] [n=K] [noerror]", "growth rates of normal perturbations",
     "  The leading K (default 8) growth rates of the linearised dynamics at the current\n"
     "  stationary state, in the space of normal displacements (gauge and area/volume\n"
     "  changing perturbations removed), as a table k re im parity kind error. The\n"
     "  translation along z (growth rate = rate) is labelled. Equal inner and outer\n"
     "  viscosity. error: |lambda(N) - lambda(1.5 N)|, the spectrum again at the\n"
     "  stationary state of 1.5 N harmonics; noerror leaves it out (a third of the cost).\n",
     cmd_spectrum, COMPLETE_NONE, VF_CMD_HEAVY},
    {"barrier", "[asym] [rate=X] [Lmax=Y] [p=K] [ds=X] [smax=S] | sweep FROM TO [n=K] [asym]",
     "energy barrier of the stationary state",
     "  From the stationary state at rate X (default: the current rate), continues in\n"
     "  the length held by a pulling force until the force returns to zero at the\n"
     "  saddle (the unstable stationary state), and prints barrier = F_eff(L_saddle),\n"
     "  the reversible pulling work (the paper's effective free energy, section 2.2)\n"
     "  in kappa, in k_B T with `set kT`, with L_stable, L_saddle and the resolution;\n"
     "  barrier_error is the quadrature's error plus the resolution's (the work's\n"
     "  integrand solved again where N was raised, over each stretch by the\n"
     "  coefficient tail). The force\n"
     "  density is (z/l)^K n (K even, default 8), Lmax limits the half-length (default\n"
     "  10 L_stable), ds the\n"
     "  continuation step. N follows the path by the tail rule up to nmax; with\n"
     "  `set neck auto` the gauge's neck follows the stretched tube (placed again at\n"
     "  each raise of N and where it drifted). Where Newton from the shape finds no\n"
     "  stationary state at X (just past a fold, where `continue ... folds=1` stops),\n"
     "  its branch is followed to X first, back through the fold to the stable state\n"
     "  (also from a state at a rate too far from X, and for asym: the symmetric branch).\n"
     "  With `set model slender`: the closed forms of the slender model (paper 2.1).\n"
     "  The path is kept for `table path`.\n"
     "  `sweep FROM TO n=K`:\n"
     "  K rates (default 10), a table of barrier, L_stable, L_saddle, and power-law fits\n"
     "  against 1 - rate/rate_c and rate_c/rate beside the paper's laws (rate_c from the\n"
     "  last fold of `continue`, or the slender model's). Each rate starts from the\n"
     "  previous stable state; on T threads (OMP_NUM_THREADS) T rates run side by side,\n"
     "  one core each, the next starting as soon as Newton has the previous stable\n"
     "  state; rows print in order as they are done (progress lines then name their\n"
     "  rate). The scene is left at the last rate's stable state (and that rate).\n"
     "  asym: the asymmetric escape (paper appendix C). Holds the asymmetry\n"
     "  s = <((z - z_c)/l)^K> (volume mean about the centroid, l = L_stable, K odd,\n"
     "  default 3) by its conjugate force F_s (kappa) in the general space, up to\n"
     "  |s| = smax (default 0.5), and prints barrier, s_saddle, L_stable, L_saddle and\n"
     "  stiffness = dF_s/ds at s = 0 (zero where the leading asymmetric growth rate\n"
     "  crosses zero). `sweep ... asym`: rate barrier barrier_error s_saddle L_stable\n"
     "  stiffness, rate_a where the stiffness vanishes, and the fits of appendix C.\n",
     cmd_barrier, COMPLETE_NONE, VF_CMD_HEAVY},
    {"pull", "length=L [rate=X] [p=K]", "hold the shape at half-length L by a pulling force",
     "  Follows the pulling path of barrier (force density (z/l)^K n, K even, default\n"
     "  8) from the current shape at rate X (default: the current rate) to the\n"
     "  half-length L (current units), and makes the state held there the scene's\n"
     "  shape, printing the force that holds it. step, run and relax then release it:\n"
     "  a shape pulled past the saddle of the rate elongates (the paper's prepared\n"
     "  v = 0.77 state). N follows the path by the tail rule up to nmax. Stops with\n"
     "  the shape kept where the path cannot reach L (a fold of the path in L).\n",
     cmd_pull, COMPLETE_NONE, VF_CMD_HEAVY},
    {"table", "equilibria|profile|history|branch|spectrum|mode K|path|field|line [FILE]",
     "print or write a table",
     "  Tab-separated with one header line, to FILE (atomically) or to the output.\n"
     "  profile: tau rho z H sigma v_rho v_z v_n s (arc length from the top pole) at the\n"
     "  nodes of the current shape.\n"
     "  mode K: tau normal_displacement of mode K (the k column) of the last spectrum,\n"
     "  normalised to max |n.dR| = 1.\n"
     "  path: L F F_eff e R Rmax along the last barrier path (barrier asym:\n"
     "  s F_s F_eff e L R Rmax).\n"
     "  field [n=K] [rmax=X] [zmax=Y] [psi]: rho z u_rho u_z speed vz_over_z [psi] inside,\n"
     "  the fluid velocity of the current state and rate on K x K cell centres of\n"
     "  [0, X] x [0, Y] ([-Y, Y] without up-down symmetry; K = 40, X = 1.5 Rmax,\n"
     "  Y = 1.3 L by default), psi the Stokes stream function (slower).\n"
     "  line rho|z at=X [from=A] [to=B] [n=K] [psi]: the same columns on K points\n"
     "  (default 201) along rho at z = X, or along z at rho = X, from A to B (the\n"
     "  ends included; defaults the extent of field): a profile of the flow.\n",
     cmd_table, COMPLETE_FILE, VF_CMD_HEAVY},
    {"show", "[NAME...]", "print observables and settings as NAME = VALUE",
     "  Without names, the whole scene. Among the names: v (reduced volume),\n"
     "  e (E/(8 pi kappa)), L (half-length), R (central radius), Rmax (largest radius),\n"
     "  asym (up-down asymmetry), sigma0 (mid-plane tension), vn (max |v.n|),\n"
     "  resolution (what the policy chose for the shape and why), and every setting\n"
     "  of `set`; man vesiflow-commands describes each.\n"
     "  Lengths, areas, volumes, times and rates are in the units of `set units`, each\n"
     "  number followed by its unit (area = 12.56637061 a^2); print gives it bare.\n",
     cmd_show, COMPLETE_NAME, 0},
    {"set", "NAME VALUE", "change a setting (help set lists them)",
     "  set NAME=VALUE is the same; man vesiflow-commands describes each setting.\n"
     "  Settings: NAME VALUES (default DEFAULT UNIT): WHAT\n",
     cmd_set, COMPLETE_SET, 0},
    {"save", "FILE", "write the scene to a state file",
     "  Writes the shape and the scene parameters (branch, rate, t, tol, units, R0,\n"
     "  method, symmetry, grading, nmax) to FILE in the vesiflow state format (see\n"
     "  vesiflow(1), FILES), atomically.\n"
     "  Numbers are written with 17 digits: `load` restores them bit for bit.\n",
     cmd_save, COMPLETE_FILE, VF_CMD_HEAVY},
    {"load", "FILE | contour FILE", "read a state file, or a meridian given as points",
     "  Replaces the scene's shape and parameters by those in FILE. A malformed file\n"
     "  is rejected with its line number and the scene is left unchanged.\n"
     "  load contour FILE reads a meridian as points rho z, one per line (blanks, tabs or\n"
     "  commas between; # comments; a header line naming the columns rho and z picks\n"
     "  them, as in the output of `table profile`), from one pole to the other (the poles\n"
     "  need not be among them), in any unit of length. The Fourier meridian is fitted by\n"
     "  geometric least squares (each point's place on the curve an unknown too), N\n"
     "  raised until the distance stops falling, symmetric when the mirror-symmetric fit\n"
     "  is as close; the shape is scaled to a = 1 and centred. It prints N, the rms\n"
     "  distance of the points from the fit, a in the file's units and e with its error\n"
     "  (the change from the neighbouring N). Too few points, ends off the axis, a\n"
     "  self-crossing or a point that is not a number are refused with the scene kept.\n",
     cmd_load, COMPLETE_FILE, VF_CMD_HEAVY},
    {"source", "FILE [ARG...]", "run the commands in FILE",
     "  Runs FILE as a script; ARGs are its $1..$9. Scripts may source others, up to\n"
     "  16 deep. An error stops the script (unless -k was given).\n",
     cmd_source, COMPLETE_FILE, VF_CMD_HEAVY},
    {"echo", "[TEXT...]", "print the words",
     "  Prints its arguments separated by single blanks (variables substituted).\n", cmd_echo,
     COMPLETE_NONE, 0},
    {"print", "EXPR", "evaluate an arithmetic expression",
     "  Numbers, the observables of `show` (v, area, volume, e, L, R, Rmax, asym, t,\n"
     "  rate, N, tol), pi, + - * / ^ and parentheses, and the functions sqrt, exp,\n"
     "  log, sin, cos, tan, abs. Example: print 2*pi*R/L\n",
     cmd_print, COMPLETE_NAME, 0},
    {"plot", "KIND [ARGS] [to FILE.png|svg|pdf] [script FILE.gp]", "plot with gnuplot",
     "  Kinds (the data are those of `table`, in the current units):\n"
     "    shape [half] [with STATE...]\n"
     "                            the meridian (equal aspect; half: z >= 0 only), with\n"
     "                            the shapes of state files\n"
     "    history X [Y...]        history columns Y... against X; one name: against t\n"
     "    equilibria              e against v, one curve per branch\n"
     "    profile Y... [against tau|s|z]\n"
     "                            per-node columns (rho z H sigma v_rho v_z v_n s)\n"
     "                            against tau, the arc length s from the top, or z\n"
     "    branch [Y]              L/L0 (or column Y) against rate: unstable part dashed,\n"
     "                            folds marked\n"
     "    spectrum [index] [n=K]  Re against Im of the leading K (8) growth rates, or Re\n"
     "                            against k; sym and asym apart, translation labelled\n"
     "    mode K                  normal displacement of mode K of the last spectrum\n"
     "    path [Y...]             F_eff (or columns F, e, R, Rmax) against L along the\n"
     "                            last barrier path\n"
     "    field [Q]               the fluid's Q = speed (default), vz_over_z, psi\n"
     "                            (streamlines), u_rho or u_z as a map, the membrane over it\n"
     "  One gnuplot process per session draws on `set terminal` or into FILE (type from\n"
     "  the extension); its errors are shown. `script FILE` writes a standalone gnuplot\n"
     "  script with the data (run it with gnuplot FILE). Without gnuplot, `to FILE`\n"
     "  writes FILE.gp and its data instead.\n",
     cmd_plot, COMPLETE_FILE, VF_CMD_HEAVY},
    {"cd", "[DIR]", "change the working directory", "  Without DIR, to $HOME.\n", cmd_cd,
     COMPLETE_FILE, VF_CMD_HEAVY},
    {"pwd", "", "print the working directory", "", cmd_pwd, COMPLETE_NONE, VF_CMD_NO_RECORD},
    {"watch", "CMD [ARG...]", "run a long command under a full-screen dashboard",
     "  CMD is run, step, relax, continue, stationary or resume. The terminal shows the\n"
     "  meridian, the observables with their trend, a progress bar with ETA and the last\n"
     "  messages. Keys: p pause/resume, i or Ctrl-C interrupt (the last good state is\n"
     "  kept), q leave the view (the command goes on with line-mode progress). Without a\n"
     "  terminal (or TERM dumb) one progress line per update goes to standard error.\n",
     cmd_watch, COMPLETE_COMMAND, VF_CMD_HEAVY},
    {"resume", "", "continue the interrupted command to its target",
     "  After a run, step, relax or continue was interrupted (Ctrl-C), or after `load` of\n"
     "  an autosave file, runs the command again from the current state to its original\n"
     "  target: the end time of run, the tolerance and time limit of relax, the target\n"
     "  rate of continue.\n",
     cmd_resume, COMPLETE_NONE, VF_CMD_HEAVY | VF_CMD_WATCHABLE},
    {"record", "FILE|stop", "record successful commands to a script",
     "  Starts writing every successful command to FILE, a script that replays the\n"
     "  session. The file is written atomically at `record stop` or at exit.\n",
     cmd_record, COMPLETE_FILE, VF_CMD_NO_RECORD | VF_CMD_HEAVY},
    {"help", "[COMMAND]", "list the commands or describe one", "", cmd_help, COMPLETE_COMMAND,
     VF_CMD_NO_RECORD},
    {"quit", "", "end the session", "  Also: exit, or end of input (Ctrl-D).\n", cmd_quit,
     COMPLETE_NONE, VF_CMD_NO_RECORD | VF_CMD_HEAVY},
    {"exit", "", "end the session (same as quit)", "", cmd_quit, COMPLETE_NONE,
     VF_CMD_NO_RECORD | VF_CMD_HEAVY},
};
const int vf_n_commands = sizeof vf_commands / sizeof *vf_commands;

const vf_command *command_find(const char *name) {
  for (int i = 0; i < vf_n_commands; ++i)
    if (strcmp(vf_commands[i].name, name) == 0) return &vf_commands[i];
  return NULL;
}
