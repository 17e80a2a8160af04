/* vesiflow workbench: the settings of `set`, in one table.
 *
 * Each setting has its name, the kind and the values it takes (for help and
 * completion), its default and unit (for help), a line of help, a setter (parse,
 * check, store into the scene; errors name the setting and the value as typed), and a
 * getter: the text `show` prints and, for a numeric setting, the number `print`
 * sees.  `set`, `show`, `print`, `help set`, the completion of the prompt and
 * `vesiflow --list-settings` all read this table; the man page's SETTINGS list is
 * checked against it (tests/test_man.sh).  The names computed from the shape (v, e,
 * L, rate_c, resolution, ...) are scene.c's. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "settings.h"

#include "args.h"
#include "diagnostics.h"
#include "scene.h"
#include "session.h"

/* ---- setters: CMD_OK, or an error naming `label` (the setting and value as typed) ---- */

static int number(vf_session *s, const char *value, const char *label, double *x) {
  const char *why;
  if (parse_number(value, x, &why)) return 0;
  cli_error(s, "%s: %s", label, why);
  return -1;
}

static int set_rate(vf_session *s, vf_scene *scene, const char *value, const char *label) {
  double x;
  if (number(s, value, label, &x) < 0) return CMD_ERROR;
  /* stored in internal units; typed in those of `set units` */
  char err[256];
  double u;
  int st = scene_length_unit(scene, &u, err, sizeof err);
  if (st) return cli_error(s, "rate: %s", err);
  scene->rate = x / (u * u * u);
  return CMD_OK;
}

static int set_tol(vf_session *s, vf_scene *scene, const char *value, const char *label) {
  double x;
  if (number(s, value, label, &x) < 0) return CMD_ERROR;
  if (!(x > 0.0 && x < 1.0)) return cli_error(s, "%s: tolerance must be in (0, 1)", label);
  scene->tol = x;
  return CMD_OK;
}

static int set_units(vf_session *s, vf_scene *scene, const char *value, const char *label) {
  if (strcmp(value, "a") == 0)
    scene->units = UNITS_A;
  else if (strcmp(value, "R0") == 0)
    scene->units = UNITS_R0;
  else
    return cli_error(s, "%s: expected a or R0", label);
  return CMD_OK;
}

static int set_method(vf_session *s, vf_scene *scene, const char *value, const char *label) {
  vf_method m;
  if (vf_stepper_method_parse(value, &m))
    return cli_error(s, "%s: unknown method (radau5, semi-implicit or dopri5)", label);
  scene->method = (int)m;
  return CMD_OK;
}

static int set_on_off(vf_session *s, int *off, const char *value, const char *label) {
  if (strcmp(value, "on") && strcmp(value, "off"))
    return cli_error(s, "%s: expected on or off", label);
  *off = strcmp(value, "off") == 0;
  return CMD_OK;
}

static int set_symmetry(vf_session *s, vf_scene *scene, const char *value, const char *label) {
  return set_on_off(s, &scene->symmetry_off, value, label);
}

static int set_bending(vf_session *s, vf_scene *scene, const char *value, const char *label) {
  return set_on_off(s, &scene->bending_off, value, label);
}

static int set_grading(vf_session *s, vf_scene *scene, const char *value, const char *label) {
  if (strcmp(value, "auto") == 0) { /* the resolution policy chooses the whole gauge */
    scene->gauge_auto = 1;
    scene->resolution_chosen = 0;
    return CMD_OK;
  }
  double x;
  const char *why;
  if (!parse_number(value, &x, &why)) return cli_error(s, "%s: %s (or auto)", label, why);
  if (!(x >= 0.0 && x < 1.0)) return cli_error(s, "%s: grading must be in [0, 1)", label);
  scene->gauge.grading = x;
  scene->gauge.n_modes = 0; /* a profile set by hand is the graded one */
  scene->gauge_auto = 0;
  return CMD_OK;
}

/* set neck off | auto | TAU: the neck term of the gauge profile (gauge.h).  auto places
 * it at the neck of the current shape and turns it on with the default density. */
static int set_neck(vf_session *s, vf_scene *scene, const char *value, const char *label) {
  if (strcmp(value, "off") == 0) {
    scene->gauge.neck_density = 1.0;
    scene->gauge_neck_auto = 0;
    scene->gauge_auto = 0, scene->gauge.n_modes = 0;
    return CMD_OK;
  }
  vf_gauge_profile g;
  scene_gauge_profile(scene, &g);
  if (g.neck_density == 1.0) g.neck_density = VF_GAUGE_NECK_DENSITY;
  if (strcmp(value, "auto") == 0) {
    if (!scene->have_shape) return cli_error(s, "%s: no shape yet to find the neck on", label);
    double arc;
    const int st = vf_gauge_locate_neck(&scene->shape, &g, &arc);
    if (st == VF_EDOMAIN)
      return cli_error(s,
                       "%s: the shape has no neck (its meridian curvature keeps the sign "
                       "of the pole's on the upper half)",
                       label);
    if (st) return cli_numeric(s, st, "%s", label);
    char b1[32], b2[32];
    double u = 1.0;
    char err[256];
    if (scene_length_unit(scene, &u, err, sizeof err)) u = 1.0;
    if (!s->quiet)
      fprintf(s->out, "neck = %s (tau; at arc length %s from the pole), density %g, width %g\n",
              fmt_num(scene->digits, g.neck_position, b1), fmt_num(scene->digits, arc / u, b2),
              g.neck_density, g.neck_width);
  } else {
    const char *why;
    double x;
    if (!parse_number(value, &x, &why)) return cli_error(s, "%s: %s (or off, auto)", label, why);
    if (!(x > 0.0 && x < 0.5))
      return cli_error(s, "%s: the neck's position in tau must be in (0, 0.5)", label);
    g.neck_position = x;
  }
  scene->gauge.neck_density = g.neck_density;
  scene->gauge.neck_position = g.neck_position;
  scene->gauge_neck_auto = strcmp(value, "auto") == 0;
  scene->gauge_auto = 0, scene->gauge.n_modes = 0;
  return CMD_OK;
}

static int set_neck_density(vf_session *s, vf_scene *scene, const char *value, const char *label) {
  double x;
  if (number(s, value, label, &x) < 0) return CMD_ERROR;
  if (!(x >= 1.0 && x <= 10.0))
    return cli_error(s, "%s: the neck's node density factor must be in [1, 10] (1: off)", label);
  scene->gauge.neck_density = x;
  scene->gauge.n_modes = 0;
  scene->gauge_auto = 0;
  return CMD_OK;
}

static int set_neck_width(vf_session *s, vf_scene *scene, const char *value, const char *label) {
  double x;
  if (number(s, value, label, &x) < 0) return CMD_ERROR;
  if (!(x > 0.0 && x <= 0.2))
    return cli_error(s, "%s: the neck's width in tau must be in (0, 0.2]", label);
  scene->gauge.neck_width = x;
  scene->gauge.n_modes = 0;
  scene->gauge_auto = 0;
  return CMD_OK;
}

static int set_terminal(vf_session *s, vf_scene *scene, const char *value, const char *label) {
  (void)label;
  size_t n = strlen(value);
  if (n == 0 || n >= sizeof scene->terminal)
    return cli_error(s, "terminal: bad name '%.60s'", value);
  for (size_t i = 0; i < n; ++i)
    if (!(value[i] == '_' || (value[i] >= 'a' && value[i] <= 'z') ||
          (value[i] >= '0' && value[i] <= '9')))
      return cli_error(s, "terminal: bad name '%.60s'", value);
  snprintf(scene->terminal, sizeof scene->terminal, "%s", value);
  return CMD_OK;
}

static int set_autosave(vf_session *s, vf_scene *scene, const char *value, const char *label) {
  double x;
  if (number(s, value, label, &x) < 0) return CMD_ERROR;
  if (!(x >= 0.0 && x <= 1e9))
    return cli_error(s, "%s: seconds must be in [0, 1e9] (0: off)", label);
  scene->autosave = x;
  return CMD_OK;
}

static int set_autosave_file(vf_session *s, vf_scene *scene, const char *value, const char *label) {
  (void)label;
  size_t n = strlen(value);
  if (n == 0) return cli_error(s, "autosave_file: empty file name");
  if (n > 100) return cli_error(s, "autosave_file: name longer than 100 bytes");
  snprintf(scene->autosave_file, sizeof scene->autosave_file, "%s", value);
  return CMD_OK;
}

static int set_nmax(vf_session *s, vf_scene *scene, const char *value, const char *label) {
  double x;
  if (number(s, value, label, &x) < 0) return CMD_ERROR;
  if (!(x >= 8.0 && x <= VF_MAX_HARMONICS) || x != floor(x))
    return cli_error(s, "%s: nmax must be an integer in [8, %d]", label, VF_MAX_HARMONICS);
  scene->max_harmonics = (int)x;
  return CMD_OK;
}

static int set_digits(vf_session *s, vf_scene *scene, const char *value, const char *label) {
  double x;
  const char *why;
  if (!parse_number(value, &x, &why))
    return cli_error(s, "%s: %s (digits must be an integer in [1, %d])", label, why,
                     VF_DIGITS_FULL);
  if (!(x >= 1.0 && x <= VF_DIGITS_FULL) || x != floor(x))
    return cli_error(s, "%s: digits must be an integer in [1, %d]", label, VF_DIGITS_FULL);
  scene->digits = (int)x;
  return CMD_OK;
}

static int set_kT(vf_session *s, vf_scene *scene, const char *value, const char *label) {
  double x;
  if (number(s, value, label, &x) < 0) return CMD_ERROR;
  if (!(x > 0.0)) return cli_error(s, "%s: kappa/(k_B T) must be positive", label);
  scene->kappa_kT = x;
  return CMD_OK;
}

static int set_model(vf_session *s, vf_scene *scene, const char *value, const char *label) {
  if (strcmp(value, "full") == 0)
    scene->model = 0;
  else if (strcmp(value, "slender") == 0)
    scene->model = 1;
  else
    return cli_error(s, "%s: expected full or slender", label);
  return CMD_OK;
}

static int set_viscosity_ratio(vf_session *s, vf_scene *scene, const char *value,
                               const char *label) {
  (void)scene;
  /* The inner-to-outer viscosity ratio enters through the double-layer potential,
   * which is not implemented: the model is that of ratio 1. */
  double x;
  if (number(s, value, label, &x) < 0) return CMD_ERROR;
  if (!(x > 0.0)) return cli_error(s, "%s: the viscosity ratio must be positive", label);
  if (x != 1.0)
    return cli_error(s,
                     "%s: only 1 is implemented (a ratio other than 1 needs the double-layer "
                     "term, which is not); stationary states do not depend on the ratio, "
                     "dynamics and spectra do",
                     label);
  return CMD_OK;
}

/* ---- getters: the number of a numeric setting (1, or -1 after an error) ---- */

static int num_rate(vf_session *s, const vf_scene *scene, double *x) {
  char err[256];
  double u;
  if (scene_cached_length_unit(s, scene, &u, err, sizeof err)) {
    cli_error(s, "rate: %s", err);
    return -1;
  }
  *x = scene->rate * u * u * u;
  if (!isfinite(*x)) {
    cli_error(s, "rate: the value is not finite (the shape is invalid)");
    return -1;
  }
  return 1;
}

static int num_tol(vf_session *s, const vf_scene *scene, double *x) {
  (void)s;
  *x = scene->tol;
  return 1;
}

static int num_grading(vf_session *s, const vf_scene *scene, double *x) {
  (void)s;
  *x = scene->gauge.grading;
  return 1;
}

static int num_neck(vf_session *s, const vf_scene *scene, double *x) {
  if (scene->gauge.neck_density == 1.0) {
    cli_error(s, "neck: off, so it has no position (set neck TAU or auto)");
    return -1;
  }
  *x = scene->gauge.neck_position;
  return 1;
}

static int num_neck_density(vf_session *s, const vf_scene *scene, double *x) {
  (void)s;
  *x = scene->gauge.neck_density;
  return 1;
}

static int num_neck_width(vf_session *s, const vf_scene *scene, double *x) {
  (void)s;
  *x = scene->gauge.neck_width;
  return 1;
}

static int num_autosave(vf_session *s, const vf_scene *scene, double *x) {
  (void)s;
  *x = scene->autosave;
  return 1;
}

static int num_nmax(vf_session *s, const vf_scene *scene, double *x) {
  (void)s;
  *x = scene->max_harmonics;
  return 1;
}

static int num_digits(vf_session *s, const vf_scene *scene, double *x) {
  (void)s;
  *x = scene->digits;
  return 1;
}

static int num_kT(vf_session *s, const vf_scene *scene, double *x) {
  if (!(scene->kappa_kT > 0.0)) {
    cli_error(s, "kT: unset, so it has no value (set kT X)");
    return -1;
  }
  *x = scene->kappa_kT;
  return 1;
}

static int num_viscosity_ratio(vf_session *s, const vf_scene *scene, double *x) {
  (void)s, (void)scene;
  *x = 1.0; /* the only ratio implemented */
  return 1;
}

/* ---- getters: the text of `show` (1, or -1 after an error); a numeric setting without
 * one is shown as its number, %d for an integer, %.10g otherwise ---- */

static int show_rate(vf_session *s, const vf_scene *scene, char *buf, size_t n) {
  double x;
  char nb[32];
  if (num_rate(s, scene, &x) < 0) return -1;
  snprintf(buf, n, "%s", fmt_num(scene->digits, x, nb));
  return 1;
}

static int show_tol(vf_session *s, const vf_scene *scene, char *buf, size_t n) {
  (void)s;
  char nb[32];
  snprintf(buf, n, "%s", fmt_num(scene->digits, scene->tol, nb));
  return 1;
}

static int show_units(vf_session *s, const vf_scene *scene, char *buf, size_t n) {
  (void)s;
  snprintf(buf, n, "%s", scene->units == UNITS_R0 ? "R0" : "a");
  return 1;
}

static int show_method(vf_session *s, const vf_scene *scene, char *buf, size_t n) {
  (void)s;
  snprintf(buf, n, "%s", vf_stepper_method_name((vf_method)scene->method));
  return 1;
}

static int show_symmetry(vf_session *s, const vf_scene *scene, char *buf, size_t n) {
  (void)s;
  snprintf(buf, n, "%s", scene->symmetry_off ? "off" : "on");
  return 1;
}

static int show_bending(vf_session *s, const vf_scene *scene, char *buf, size_t n) {
  (void)s;
  snprintf(buf, n, "%s", scene->bending_off ? "off" : "on");
  return 1;
}

static int show_grading(vf_session *s, const vf_scene *scene, char *buf, size_t n) {
  (void)s;
  if (scene->gauge.n_modes > 0)
    snprintf(buf, n, "%s",
             scene->gauge_auto ? "auto (the local profile of the shape)"
                               : "the local profile of a shape");
  else if (scene->gauge_auto)
    snprintf(buf, n, "auto (%.10g)", scene->gauge.grading);
  else
    snprintf(buf, n, "%.10g", scene->gauge.grading);
  return 1;
}

static int show_neck(vf_session *s, const vf_scene *scene, char *buf, size_t n) {
  (void)s;
  if (scene->gauge.neck_density == 1.0)
    snprintf(buf, n, "off");
  else
    snprintf(buf, n, "%.10g", scene->gauge.neck_position);
  return 1;
}

static int show_terminal(vf_session *s, const vf_scene *scene, char *buf, size_t n) {
  (void)s;
  snprintf(buf, n, "%s", scene->terminal);
  return 1;
}

static int show_autosave_file(vf_session *s, const vf_scene *scene, char *buf, size_t n) {
  (void)s;
  snprintf(buf, n, "%.100s", scene->autosave_file);
  return 1;
}

static int show_kT(vf_session *s, const vf_scene *scene, char *buf, size_t n) {
  (void)s;
  if (scene->kappa_kT > 0.0)
    snprintf(buf, n, "%.10g", scene->kappa_kT);
  else
    snprintf(buf, n, "unset");
  return 1;
}

static int show_model(vf_session *s, const vf_scene *scene, char *buf, size_t n) {
  (void)s;
  snprintf(buf, n, "%s", scene->model ? "slender" : "full");
  return 1;
}

/* ---- the table ---- */

static const char *const units_words[] = {"a", "R0", NULL};
static const char *const method_words[] = {"radau5", "semi-implicit", "dopri5", NULL};
static const char *const on_off_words[] = {"on", "off", NULL};
static const char *const grading_words[] = {"auto", NULL};
static const char *const neck_words[] = {"off", "auto", NULL};
static const char *const model_words[] = {"full", "slender", NULL};

#define STR_(x) #x
#define STR(x) STR_(x)

/* In the order of `help set` and of the lists in messages.  A unit's "@" stands for
 * the length unit of `set units`. */
static const vf_setting settings[] = {
    {"rate", VF_SETTING_NUMBER, "number", NULL, "0", "kappa/(eta @^3)", "extensional strain rate",
     set_rate, show_rate, num_rate},
    {"tol", VF_SETTING_NUMBER, "0 < X < 1", NULL, "1e-8", "", "requested relative tolerance",
     set_tol, show_tol, num_tol},
    {"units", VF_SETTING_WORD, "a|R0", units_words, "a", "",
     "length unit: a = (3V/(4 pi))^(1/3) or R0", set_units, show_units, NULL},
    {"method", VF_SETTING_WORD, "radau5|semi-implicit|dopri5", method_words, "radau5", "",
     "time integrator", set_method, show_method, NULL},
    {"symmetry", VF_SETTING_ON_OFF, "on|off", on_off_words, "on", "",
     "off: follow asymmetric perturbations too", set_symmetry, show_symmetry, NULL},
    {"bending", VF_SETTING_ON_OFF, "on|off", on_off_words, "on", "",
     "off: no bending force in the velocity", set_bending, show_bending, NULL},
    {"grading", VF_SETTING_NUMBER, "auto|0 <= G < 1", grading_words, "auto", "",
     "node grading to the poles", set_grading, show_grading, num_grading},
    {"neck", VF_SETTING_NUMBER, "off|auto|0 < P < 0.5", neck_words, "off", "",
     "extra nodes at the necks", set_neck, show_neck, num_neck},
    {"neck_density", VF_SETTING_NUMBER, "1 <= F <= 10", NULL, "1", "",
     "node density at the necks, 1: off", set_neck_density, NULL, num_neck_density},
    {"neck_width", VF_SETTING_NUMBER, "0 < W <= 0.2", NULL, "0.06", "",
     "the neck term's width in tau", set_neck_width, NULL, num_neck_width},
    {"terminal", VF_SETTING_TEXT, "dumb|window|NAME", NULL, "dumb", "", "gnuplot terminal of plot",
     set_terminal, show_terminal, NULL},
    {"autosave", VF_SETTING_NUMBER, "0 <= S <= 1e9", NULL, "300", "s",
     "time between autosaves, 0: off", set_autosave, NULL, num_autosave},
    {"autosave_file", VF_SETTING_TEXT, "FILE", NULL, "vesiflow-autosave.vf", "",
     "the autosave file", set_autosave_file, show_autosave_file, NULL},
    {"nmax", VF_SETTING_INTEGER, "8 <= N <= " STR(VF_MAX_HARMONICS), NULL, "400", "",
     "the largest N a run may raise to", set_nmax, NULL, num_nmax},
    {"digits", VF_SETTING_INTEGER, "1 <= D <= " STR(VF_DIGITS_FULL), NULL, STR(VF_DIGITS_DEFAULT),
     "", "significant digits of the output", set_digits, NULL, num_digits},
    {"kT", VF_SETTING_NUMBER, "K > 0", NULL, "unset", "", "kappa/(k_B T): barriers also in k_B T",
     set_kT, show_kT, num_kT},
    {"model", VF_SETTING_WORD, "full|slender", model_words, "full", "",
     "the model barrier computes", set_model, show_model, NULL},
    {"viscosity_ratio", VF_SETTING_NUMBER, "1", NULL, "1", "",
     "inner/outer viscosity: only 1 is implemented", set_viscosity_ratio, NULL,
     num_viscosity_ratio},
};
enum { N_SETTINGS = sizeof settings / sizeof *settings };

const vf_setting *setting_at(int i) { return i >= 0 && i < N_SETTINGS ? &settings[i] : NULL; }

const vf_setting *setting_find(const char *name) {
  for (int i = 0; i < N_SETTINGS; ++i)
    if (strcmp(settings[i].name, name) == 0) return &settings[i];
  return NULL;
}

const char *setting_name(int i) { return i >= 0 && i < N_SETTINGS ? settings[i].name : NULL; }

const char *show_name(int i) {
  int n = 0;
  while (vf_computed_names[n]) ++n;
  if (i < 0) return NULL;
  return i < n ? vf_computed_names[i] : setting_name(i - n);
}

void setting_names_list(char *buf, size_t n) {
  size_t k = 0;
  buf[0] = 0;
  for (int i = 0; i < N_SETTINGS && k < n; ++i)
    k += (size_t)snprintf(buf + k, n - k, "%s%s", i ? ", " : "", settings[i].name);
}

void setting_unit(const vf_setting *st, const vf_scene *scene, char *buf, size_t n) {
  size_t k = 0;
  for (const char *p = st->unit; *p && k + 1 < n; ++p) {
    if (*p == '@')
      k += (size_t)snprintf(buf + k, n - k, "%s", scene->units == UNITS_R0 ? "R0" : "a");
    else
      buf[k++] = *p;
    if (k >= n) k = n - 1;
  }
  buf[k] = 0;
}

int setting_set(vf_session *s, vf_scene *scene, const char *name, const char *value,
                const char *label) {
  const vf_setting *st = setting_find(name);
  if (st) return st->set(s, scene, value, label);
  for (int i = 0; vf_computed_names[i]; ++i)
    if (strcmp(name, vf_computed_names[i]) == 0)
      return cli_error(s, "%s cannot be set (it is computed from the shape)", name);
  char list[400];
  setting_names_list(list, sizeof list);
  return cli_error(s, "unknown name '%.60s' (settable: %s)", name, list);
}

int setting_show(vf_session *s, const vf_scene *scene, const vf_setting *st, char *buf, size_t n) {
  if (st->show) return st->show(s, scene, buf, n);
  double x;
  if (st->number(s, scene, &x) < 0) return -1;
  if (st->kind == VF_SETTING_INTEGER)
    snprintf(buf, n, "%d", (int)x);
  else
    snprintf(buf, n, "%.10g", x);
  return 1;
}

int setting_number(vf_session *s, const vf_scene *scene, const char *name, double *x) {
  const vf_setting *st = setting_find(name);
  if (!st || !st->number) return 0;
  return st->number(s, scene, x);
}
