/* vesiflow workbench: shared types of the command line (scene, arguments, commands, session). */
#ifndef VF_CLI_H
#define VF_CLI_H

#include <signal.h>
#include <stddef.h>
#include <stdio.h>

#include "vesiflow/vesiflow.h"

/* Exit statuses (vesiflow(1) EXIT STATUS). */
enum { VF_EXIT_OK = 0, VF_EXIT_SCRIPT = 1, VF_EXIT_USAGE = 2, VF_EXIT_NUMERIC = 3 };

/* What a command handler returns. */
enum {
  CMD_OK = 0,      /* success: the working scene is committed */
  CMD_ERROR = 1,   /* bad input (unknown name, bad argument, missing file): script error */
  CMD_NUMERIC = 3, /* a numerical failure of the core */
  CMD_QUIT = 100   /* success, and end the session */
};

#define VF_SOURCE_DEPTH_MAX 16
#define VF_LINE_MAX (1 << 20) /* longest accepted input line, in bytes */
#define VF_DEFAULT_HARMONICS 16
/* set digits: 17 significant digits are enough for any double to read back exactly */
#define VF_DIGITS_DEFAULT 10
#define VF_DIGITS_FULL 17

typedef enum { UNITS_A = 0, UNITS_R0 = 1 } vf_units;

/* Everything a script can change.  A plain value: a command works on a copy
 * and the session commits it only when the command succeeds. */
typedef struct vf_scene {
  int have_shape;
  vf_shape shape;        /* the current shape, internal units (kappa = eta = 1) */
  vf_shape reference;    /* the shape the scene started from (defines R0) */
  double reference_rate; /* the strain rate of the reference shape: 0 for shapes made at
                          * rest, a loaded state's own rate, NaN when not known */
  double r0;             /* central radius of the reference shape, internal units */
  char branch[32];       /* sphere, prolate, oblate, or what a loaded file says */
  double rate;           /* strain rate, internal units */
  double t;              /* time, internal units */
  double tol;            /* requested relative tolerance */
  vf_units units;        /* reporting units */
  char terminal[64];     /* gnuplot terminal for `plot` without `to` */
  int method;            /* vf_method of the time integrator (set method) */
  int symmetry_off;      /* 1: follow asymmetric perturbations (set symmetry off) */
  int bending_off;       /* 1: the bending force left out of the velocity (set bending off) */
  /* the tangential gauge's target profile (gauge.h): node grading towards the poles in
   * [0, 1), the neck term (density factor, 1: off; position and width in tau), or the
   * local profile measured on the shape (n_modes > 0) */
  vf_gauge_profile gauge;
  int gauge_neck_auto; /* set neck auto: continue ... refine places the neck again at each raise of
                          N */
  double autosave;     /* wall-clock seconds between autosaves of long commands (0: off) */
  char autosave_file[128];
  double kappa_kT;   /* kappa/(k_B T) for barriers in k_B T (set kT), 0: not set */
  int model;         /* 0: full computation, 1: slender model (set model) */
  int max_harmonics; /* the largest N a run may raise the resolution to (set nmax) */
  int digits;        /* significant digits of show, print and tables (set digits) */
  /* The resolution policy (resolution.h): with gauge_auto the commands that make or
   * follow a state choose the gauge's profile and N for a shape no command has resolved
   * yet (resolution_chosen 0: a new equilibrium, spheroid or sphere); set grading and
   * set neck are overrides, resample fixes N. */
  int gauge_auto;
  int resolution_chosen;
  int harmonics_fixed;       /* resample set N: stationary does not raise it */
  char resolution_note[200]; /* what was chosen and why (show resolution) */
  /* the rate at which the shape is known to be a stationary state (an equilibrium: 0;
   * after stationary, continue, relax); NAN when not known.  stationary follows the
   * branch from it where Newton from the shape alone fails. */
  double stationary_rate;
} vf_scene;

void scene_init(vf_scene *scene);

/* Observables on a node grid refined until they meet scene->tol. */
int scene_observables(const vf_scene *scene, vf_observables *out);

/* Length unit for reports, in internal units: a = (3V/4pi)^(1/3) or R0. */
int scene_length_unit(const vf_scene *scene, double *unit, char *err, size_t esz);
/* The same, kept in the session for the next value of the same reference (scene.c). */
struct vf_session;
int scene_cached_length_unit(struct vf_session *s, const vf_scene *scene, double *unit, char *err,
                             size_t esz);
/* The coefficient tail above which a run, a branch (continue refine) or a barrier path
 * raises N: 10 tol, within [1e-10, 1e-6]. */
double scene_tail_tolerance(const vf_scene *scene);

/* ---- arguments ---- */

#define VF_ARGS_MAX 64

typedef struct vf_arg {
  char *text;  /* the whole word, as typed (after quote removal) */
  char *key;   /* key of key=value, or NULL for a plain word */
  char *value; /* value of key=value, or the word */
  int used;
} vf_arg;

typedef struct vf_args {
  const char *command; /* the command name as typed */
  const char *rest;    /* the raw text after the command name (for echo, print) */
  int argc;
  vf_arg argv[VF_ARGS_MAX];
} vf_args;

struct vf_session;

/* Argument getters.  Each returns 1 when the argument is present and valid, 0 when it
 * is absent (the output is then unchanged), and -1 after reporting an error that names
 * the argument. */
int arg_double(struct vf_session *s, vf_args *a, const char *key, double *out);
/* A double in [lo, hi] (lo_open/hi_open make the ends open); `what` names it in words. */
int arg_double_range(struct vf_session *s, vf_args *a, const char *key, double lo, int lo_open,
                     double hi, int hi_open, const char *what, double *out);
int arg_int_range(struct vf_session *s, vf_args *a, const char *key, long lo, long hi,
                  const char *what, int *out);
/* A plain word equal to `word` (a flag such as `oblate`). */
int arg_flag(struct vf_session *s, vf_args *a, const char *word);
/* The next unused plain word (positional argument); `what` names it for errors when
 * `required`. */
int arg_word(struct vf_session *s, vf_args *a, const char *what, int required, const char **out);
/* Error for the first argument no getter used. Returns 0 when all were used, -1 otherwise. */
int arg_finish(struct vf_session *s, vf_args *a);

/* Parse a number token (finite, whole token); on failure a reason in words. */
int parse_number(const char *text, double *out, const char **reason);

/* ---- commands ---- */

typedef int (*vf_handler)(struct vf_session *s, vf_scene *scene, vf_args *args);

typedef struct vf_command {
  const char *name;
  const char *synopsis; /* argument synopsis, e.g. "v=X [oblate] [N=n]" */
  const char *summary;  /* one line */
  const char *help;     /* long help, several lines */
  vf_handler handler;
  int completion; /* what to complete after the name: COMPLETE_* */
  int no_record;  /* not written by `record` */
} vf_command;

enum { COMPLETE_NONE = 0, COMPLETE_FILE, COMPLETE_COMMAND, COMPLETE_NAME, COMPLETE_SET };

extern const vf_command vf_commands[];
extern const int vf_n_commands;
const vf_command *command_find(const char *name);

/* ---- settings (settings.c): the table that `set`, `show`, `print`, `help set`, the
 * completion and --list-settings read ---- */

typedef enum {
  VF_SETTING_NUMBER,  /* a real number (some also take words: grading auto, neck off) */
  VF_SETTING_INTEGER, /* an integer */
  VF_SETTING_WORD,    /* one of `words` */
  VF_SETTING_ON_OFF,  /* on or off */
  VF_SETTING_TEXT     /* a free word or file name */
} vf_setting_kind;

typedef struct vf_setting {
  const char *name;
  vf_setting_kind kind;
  const char *values;       /* the values it takes, for help: "0 < X < 1", "a|R0" */
  const char *const *words; /* the words among them (completion), NULL-terminated, or NULL */
  const char *fallback;     /* the default, as text */
  const char *unit;         /* "" for none; "@" stands for the length unit (a or R0) */
  const char *help;         /* one line */
  /* parse, check and store `value`: CMD_OK, or CMD_ERROR (CMD_NUMERIC) after an error
   * that names `label`, the setting and the value as typed */
  int (*set)(struct vf_session *s, vf_scene *scene, const char *value, const char *label);
  /* the text of `show` (NULL: the number's): 1, or -1 after an error */
  int (*show)(struct vf_session *s, const vf_scene *scene, char *buf, size_t n);
  /* the number of `print` (NULL: not numeric): 1, or -1 after an error */
  int (*number)(struct vf_session *s, const vf_scene *scene, double *x);
} vf_setting;

/* The i-th setting, or NULL past the end. */
const vf_setting *setting_at(int i);
const vf_setting *setting_find(const char *name);
/* The i-th setting's name, or NULL past the end. */
const char *setting_name(int i);
/* The i-th name `show` knows (the computed names, then the settings), or NULL. */
const char *show_name(int i);
/* "rate, tol, ...": every setting's name, into buf. */
void setting_names_list(char *buf, size_t n);
/* The setting's unit in the scene's units ("" for none). */
void setting_unit(const vf_setting *st, const vf_scene *scene, char *buf, size_t n);
/* set NAME VALUE: the setter of NAME; an error for a computed or unknown name. */
int setting_set(struct vf_session *s, vf_scene *scene, const char *name, const char *value,
                const char *label);
/* The text `show` prints for the setting into buf: 1, or -1 after an error. */
int setting_show(struct vf_session *s, const vf_scene *scene, const vf_setting *st, char *buf,
                 size_t n);
/* The number of setting NAME: 1, 0 when NAME is no setting or not numeric, -1 after an
 * error. */
int setting_number(struct vf_session *s, const vf_scene *scene, const char *name, double *x);

/* The names `show` computes from the scene (scene.c), NULL-terminated. */
extern const char *const vf_computed_names[];

/* ---- session ---- */

typedef struct vf_input {
  const char *name; /* file name, "-e", "<stdin>" */
  long line;
  int interactive;
  struct vf_input *parent;
  int argc; /* script arguments $1..$9 */
  char **argv;
} vf_input;

typedef struct vf_define {
  char *name, *value;
} vf_define;

typedef struct vf_plot vf_plot;
typedef struct vf_physics vf_physics;
typedef struct vf_progress vf_progress;

typedef struct vf_session {
  vf_scene scene;
  vf_input *input; /* innermost input being read */
  int depth;
  int keep_going, quiet;
  int worst; /* worst exit status so far */
  int quit;
  int ndefines;
  vf_define *defines;
  char err[1024]; /* the message of the last error */
  int err_set;
  FILE *out;
  /* record */
  FILE *record;
  char *record_path;
  char *record_buf; /* open_memstream buffer of the recorded commands */
  size_t record_len;
  int record_depth;         /* only commands at this nesting depth are recorded */
  const char *current_line; /* the command text being run, for record */
  vf_plot *plot;
  vf_physics *physics;              /* tables and the velocity provider (physics.c) */
  int fuzz_safe;                    /* dispatch, but do not run, long or file-touching commands */
  vf_progress *progress;            /* progress of the long command being run (progress.c) */
  struct vf_barrier_state *barrier; /* the last pulling path (barrier.c) */
  struct vf_value_cache *values;    /* scene_value's last unit and observables (scene.c) */
} vf_session;

extern volatile sig_atomic_t vf_interrupted;

void session_init(vf_session *s);
void session_free(vf_session *s);
void scene_value_cache_free(vf_session *s);

/* Report an error of the current command (formatted with location by the caller of
 * the command).  Always returns CMD_ERROR; use session_numeric for CMD_NUMERIC. */
int cli_error(vf_session *s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
int cli_numeric(vf_session *s, int status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
int cli_numeric_text(vf_session *s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* A number of a state file's key: 1 read, 0 absent, -1 malformed (error given, naming FILE). */
int state_number(vf_session *s, const vf_state *st, const char *path, const char *key, double *x);
/* Print a diagnostic with the current location ("FILE:LINE: " in scripts). */
void cli_diag(vf_session *s, const char *kind, const char *msg);

/* Run one line of input (several commands separated by ';'). Returns the worst
 * command status (CMD_*). */
int run_line(vf_session *s, const char *line);
/* Read and run a whole input; returns the worst status. */
int run_stream(vf_session *s, FILE *f, vf_input *in);
/* Run a file as a nested input (used by `source` and for the FILE argument). */
int run_file(vf_session *s, const char *path, int argc, char **argv);
/* The interactive loop (readline when available). */
int run_interactive(vf_session *s);

/* record */
int record_start(vf_session *s, const char *path);
int record_stop(vf_session *s);
void record_command(vf_session *s, const char *text);

/* print EXPR */
int expr_eval(vf_session *s, const vf_scene *scene, const char *text, double *out);
/* The value of observable `name` (one of vf_computed_names) in reporting units; 1 found,
 * 0 unknown, -1 error reported.  The settings' are setting_number's. */
int scene_value(vf_session *s, const vf_scene *scene, const char *name, double *out);

/* physics commands (physics.c and the *_commands.c files, physics.h) */
int scene_new_shape(vf_session *s, vf_scene *scene, const vf_shape *shape, const char *branch);
/* contour.c: `load contour FILE` (the scene replaced on success only) */
int contour_load(vf_session *s, vf_scene *scene, const char *path);
void physics_free(vf_session *s);
void physics_new_shape(vf_session *s);
/* vn, sigma0, rate_c, L_c, R_c in reporting units (u the length unit): 1 found, 0 not a
 * physics name, -1 error reported. */
int physics_value(vf_session *s, const vf_scene *scene, const char *name, double u, double *x);
/* `shape` reparametrised to the gauge profile of `flow`, or as it is when that has the
 * smaller residual at `rate` (a branch state off the target parametrisation). */
vf_shape gauge_start(vf_flow *flow, const vf_shape *shape, double rate);
/* CMD_OK, or the error that the computation on `shape` would not fit in memory */
int physics_memory_check(vf_session *s, int n_harmonics, int symmetric, const char *what);
/* Ctrl-C sets vf_interrupted (repl.c) */
void install_sigint(void);
/* The stationary branch continued from `shape`, a stationary state at rate `from`, to
 * rate `to` in `flow` (as `continue rate TO ds=0.5 refine`: N by the scene's tail
 * rule), from just past a fold on its unstable side back through the fold to the stable
 * state at a lower `to`; *shape becomes the state at `to`, unchanged on failure (a
 * status). */
int physics_branch_to(const vf_scene *scene, vf_flow *flow, vf_shape *shape, double from,
                      double to);
int cmd_equilibrium(vf_session *s, vf_scene *scene, vf_args *a);
int cmd_step(vf_session *s, vf_scene *scene, vf_args *a);
int cmd_run(vf_session *s, vf_scene *scene, vf_args *a);
int cmd_relax(vf_session *s, vf_scene *scene, vf_args *a);
int cmd_stationary(vf_session *s, vf_scene *scene, vf_args *a);
int cmd_continue(vf_session *s, vf_scene *scene, vf_args *a);
int cmd_fold(vf_session *s, vf_scene *scene, vf_args *a);
int cmd_spectrum(vf_session *s, vf_scene *scene, vf_args *a);
int cmd_table(vf_session *s, vf_scene *scene, vf_args *a);
/* Write table `what` (equilibria, profile, history, branch, spectrum, or mode with
 * `arg` = K) to f, tab-separated with one header line: the writer of both `table` and
 * `plot`.  Errors are reported; returns CMD_*. */
/* table field's grid: n x n cell centres on [rmin, rmax] x [zmin, zmax] (zmin NAN: 0, or
 * -zmax without up-down symmetry; rmax, zmax 0: 1.5 Rmax and 1.3 L), with the stream
 * function when psi */
typedef struct field_request {
  int n;
  double rmin, rmax, zmin, zmax;
  int psi;
  /* table line: 0 the grid above; 'r' n points along rho at z = at, 'z' along z at
   * rho = at, from `from` to `to` (NAN: the defaults of the grid's extent) */
  int line;
  double at, from, to;
} field_request;
int physics_table(vf_session *s, vf_scene *scene, const char *what, const char *arg,
                  const field_request *field, FILE *f);
/* A table's comment line before its header, "# units: NAME UNIT, ..." from `spec` with "@"
 * the length unit of the scene (table_commands.c). */
void table_units(FILE *f, const vf_scene *scene, const char *spec);
/* the arguments of table field (line 0) or table line into q, -1 after an error (field.c) */
int field_args(vf_session *s, vf_args *a, int line, field_request *q);
/* table field's rows on `flow` (the scene's provider), lengths in the unit u (field.c) */
int field_table(vf_session *s, vf_scene *scene, vf_flow *flow, const field_request *q, FILE *f,
                double u);
int cmd_fit(vf_session *s, vf_scene *scene, vf_args *a);

/* history of run and relax, for autosave and load (rows in internal units) */
int physics_history(vf_session *s, const vf_history_row **rows);
int physics_set_history(vf_session *s, const vf_history_row *rows, int n);

/* ---- progress of the long commands (progress.c) ----
 * run, step, relax, stationary and continue report to the session through these:
 * progress_begin when the computation starts (it hands back the velocity provider to
 * use, which lets the display poll its keys between updates), progress_history and
 * progress_branch at every history row or branch point, progress_end with the core's
 * status.  The progress layer writes the autosave and drives a display hook: the
 * line mode (one line per update on stderr) or the dashboard (dashboard.c). */
typedef enum {
  VF_TASK_NONE = 0,
  VF_TASK_STEP,
  VF_TASK_RUN,
  VF_TASK_RELAX,
  VF_TASK_STATIONARY,
  VF_TASK_CONTINUE
} vf_task_kind;

typedef struct vf_task { /* internal units */
  vf_task_kind kind;
  double t0, t_end, every;    /* step, run */
  double vn_tol, t_max;       /* relax */
  double rate0, rate_end, ds; /* continue */
  int folds, asym, refine;    /* continue */
  double u;                   /* length unit of the reports */
} vf_task;

typedef struct vf_progress_point { /* one update, internal units */
  double t, rate, L, R, e, sigma0, vn, drift;
  int N, have_vn;
  const vf_shape *shape;
} vf_progress_point;

typedef struct vf_progress_hook {
  void *ctx;
  void (*begin)(void *ctx, vf_session *s, const vf_task *task);
  void (*update)(void *ctx, vf_session *s, const vf_task *task, const vf_progress_point *pt);
  /* between updates, at most every few milliseconds: keys, redraw; the shape is the
   * latest one the velocity provider saw */
  void (*tick)(void *ctx, vf_session *s, const vf_task *task, const vf_shape *shape);
  void (*message)(void *ctx, vf_session *s, const char *msg);
  void (*end)(void *ctx, vf_session *s, const vf_task *task, int status);
} vf_progress_hook;

extern const vf_progress_hook vf_line_progress;

void progress_begin(vf_session *s, vf_scene *scene, const vf_task *task, vf_flow *flow,
                    vf_velocity_fn *velocity, void **velocity_ctx, vf_jacobian_fn *jacobian);
int progress_history(vf_session *s, const vf_history_row *row);
void progress_branch(vf_session *s, const vf_shape *shape, double rate, double L, double R,
                     double e, double sigma0);
void progress_end(vf_session *s, vf_scene *scene, int status);
/* A message for the display (the dashboard's message panel, or stderr in line mode);
 * nothing without a display. */
void progress_message(vf_session *s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* The display hook of the command being run (NULL: none). */
void progress_set_hook(vf_session *s, const vf_progress_hook *hook);
void progress_free(vf_session *s);
/* Seconds on a monotonic clock. */
double progress_clock(void);
int cmd_watch(vf_session *s, vf_scene *scene, vf_args *a);
int cmd_resume(vf_session *s, vf_scene *scene, vf_args *a);

/* autosave (autosave.c) */
int state_put_settings(vf_state *st, const vf_scene *scene);
int autosave_write(vf_session *s, const vf_scene *scene, const vf_task *task, char *err,
                   size_t esz);
/* After `load` parsed `state` from `path`: settings, history and the command to
 * resume recorded by an autosave, into `scene` and the session.  CMD_OK or an error. */
int autosave_load_extras(vf_session *s, vf_scene *scene, const vf_state *state, const char *path);
/* The interrupted command (set by progress_end, load): 1 when there is one. */
int progress_resume_task(vf_session *s, vf_task *task);
void progress_set_resume(vf_session *s, const vf_task *task);
/* barriers (barrier.c) */
int cmd_barrier(vf_session *s, vf_scene *scene, vf_args *a);
int cmd_pull(vf_session *s, vf_scene *scene, vf_args *a);
int barrier_table(vf_session *s, const vf_scene *scene, FILE *f, double u);
void barrier_free(vf_session *s);

/* plots */
void plot_close(vf_session *s);
/* An interactive session with a display plots in gnuplot's window (set terminal window). */
void plot_default_terminal(vf_session *s);

/* The target profile of the tangential gauge set for the scene (set grading, set neck). */
void scene_gauge_profile(const vf_scene *scene, vf_gauge_profile *g);
/* Format a number for output with `digits` significant digits (%.*g; the scene's
 * `set digits`, VF_DIGITS_FULL for data that must read back exactly), -0 printed as 0,
 * "undefined" when not finite. */
const char *fmt_num(int digits, double x, char buf[32]);

#endif
