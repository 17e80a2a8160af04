/* vesiflow workbench: the session's physics -- its tables and velocity provider (struct
 * vf_physics), the state, units, the resolution policy, Newton's options and start
 * (physics.c).  The command families (physics_commands.h) and the services below them
 * (autosave, values) use it. */
#ifndef VF_PHYSICS_H
#define VF_PHYSICS_H

#include "session.h"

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
   * continuation settings */
  vf_shape recent[BRANCH_RECENT], before_fold; /* the last branch points, a ring */
  vf_shape fold_shape;                         /* the located fold */
  vf_gauge_profile fold_gauge;                 /* the gauge of fold_shape */
  double recent_rate[BRANCH_RECENT], before_fold_rate, fold_ds, fold_area, fold_volume;
  int n_recent;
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

/* ---- physics.c ---- */

/* The session's tables and provider, made on first use (NULL: out of memory). */
vf_physics *physics(vf_session *s);
/* The same with the providers set up for the scene: the target profile of its gauge and
 * its bending setting. */
vf_physics *physics_for(vf_session *s, const vf_scene *scene);
/* A provider's gauge profile (grading and neck term) set to g. */
void flow_set_gauge(vf_flow *flow, const vf_gauge_profile *g);
/* The length unit of the reports into *u: CMD_OK, or CMD_ERROR after an error. */
int units(vf_session *s, const vf_scene *scene, double *u);
/* The resolution policy on a shape no command has resolved yet, then the memory check:
 * CMD_OK, or the status of the error reported. */
int scene_resolve(vf_session *s, vf_scene *scene, const char *what);
/* The velocity of the scene's shape at its rate (for show vn, sigma0, table profile). */
int physics_velocity(vf_session *s, const vf_scene *scene, vf_flow_info *info);
/* The shape in the subspace the scene asks for. */
void apply_symmetry(vf_scene *scene);
/* Newton options of the session for the stationary problem. */
void stationary_options(const vf_scene *scene, vf_stationary_options *o);
/* The scene's shape as the start of Newton (gauge_start on the session's provider). */
vf_shape newton_start(vf_physics *p, const vf_scene *scene);
/* Leading growth rate of one parity at a stationary state (VF_EDOMAIN: none). */
int leading_rate(vf_physics *p, const vf_shape *shape, double rate, int parity,
                 const double *jacobian, double *lambda);
/* An error estimate with three digits, "-" when there is none. */
const char *err_num(double x, char buf[32]);

/* Install `shape` as the new current and reference shape of the scene. */
int scene_new_shape(vf_session *s, vf_scene *scene, const vf_shape *shape, const char *branch);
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
int physics_memory_check_bytes(vf_session *s, size_t need, const char *what, const char *remedy);
/* history of run and relax, for autosave and load (rows in internal units) */
int physics_history(vf_session *s, const vf_history_row **rows);
int physics_set_history(vf_session *s, const vf_history_row *rows, int n);
/* A table's comment line before its header, "# units: NAME UNIT, ..." from `spec` with "@"
 * the length unit of the scene. */
void table_units(FILE *f, const vf_scene *scene, const char *spec);

#endif
