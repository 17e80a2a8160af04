/* vesiflow workbench: the physics command families -- equilibrium_commands.c,
 * dynamics_commands.c (step, run, relax), stationary_commands.c, continue_commands.c
 * (branches and the gauge that follows them), fold_commands.c, spectrum_commands.c,
 * table_commands.c (table, fit), field.c (table field, table line), contour.c (load
 * contour): their handlers and what they share. */
#ifndef VF_PHYSICS_COMMANDS_H
#define VF_PHYSICS_COMMANDS_H

#include "args.h"
#include "physics.h"

/* The gauge followed along a branch, a path or a run (follow_gauge). */
typedef struct neck_follow {
  vf_physics *p;
  int moves;
  double tail;     /* the branch's tail goal (follow_gauge) */
  int neck_auto;   /* the neck term follows the neck (set neck auto or chosen so) */
  int local_moves; /* times the gauge took the shape's local profile */
} neck_follow;

/* contour.c: `load contour FILE` (the scene replaced on success only) */
int contour_load(vf_session *s, vf_scene *scene, const char *path);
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
/* Write table `what` (equilibria, profile, history, branch, spectrum, or mode with
 * `arg` = K) to f, tab-separated with one header line after a comment line of the units: the writer
 * of both `table` and `plot`.  Errors are reported; returns CMD_*. */
int physics_table(vf_session *s, vf_scene *scene, const char *what, const char *arg,
                  const field_request *field, FILE *f);
/* the arguments of table field (line 0) or table line into q, -1 after an error (field.c) */
int field_args(vf_session *s, vf_args *a, int line, field_request *q);
/* table field's rows on `flow` (the scene's provider), lengths in the unit u (field.c) */
int field_table(vf_session *s, vf_scene *scene, vf_flow *flow, const field_request *q, FILE *f,
                double u);
int cmd_fit(vf_session *s, vf_scene *scene, vf_args *a);

/* ---- continue_commands.c ---- */

/* Continuation settings of the workbench (folds to 1e-9 in the rate, Ctrl-C, steps from
 * ds up to 20 ds, constraints A and V). */
void branch_options(double ds, double area, double volume, double lambda_end, int folds,
                    vf_stationary_branch_options *o);
/* The branch from `shape`, stationary at `from`, to `to` (physics_branch_to); with
 * stop_at_fold a fold before `to` is VF_EDOMAIN with its rate in *fold_rate. */
int branch_to(const vf_scene *scene, vf_flow *flow, vf_shape *shape, double from, double to,
              int stop_at_fold, double *fold_rate);
/* The restart callbacks of a branch (ctx: neck_follow): the gauge's profile follows the
 * shape (set grading auto), or its neck term follows the neck (set neck auto). */
int follow_gauge(void *ctx, vf_shape *shape);
int follow_neck(void *ctx, vf_shape *shape);

#endif
