/* vesiflow workbench: the state of a session and of its scene, and the statuses of a command --
 * the types every layer shares (docs/design.md section 4). */
#ifndef VF_SESSION_H
#define VF_SESSION_H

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
typedef struct vf_progress_hook vf_progress_hook;

struct vf_session;
/* Frees what a module keeps in the session (session_on_free). */
typedef void (*vf_cleanup_fn)(struct vf_session *s);
#define VF_CLEANUP_MAX 16 /* one entry per module that keeps state in the session */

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
  int syntax_only;                  /* --syntax-only: split and look up the commands, run none */
  vf_progress *progress;            /* progress of the long command being run (progress.c) */
  struct vf_barrier_state *barrier; /* the last pulling path (barrier.c) */
  struct vf_value_cache *values;    /* scene_value's last unit and observables (scene.c) */
  const struct vf_progress_hook *display; /* the display of the long command being run */
  /* `source`: runs a file as a nested input (the input layer's run_file) */
  int (*run_file)(struct vf_session *s, const char *path, int argc, char **argv);
  vf_cleanup_fn cleanups[VF_CLEANUP_MAX]; /* run by session_free, the last first */
  int n_cleanups;
} vf_session;

#endif
