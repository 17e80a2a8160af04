/* vesiflow: stationary shapes in flow, continuation in the strain rate, folds.
 *
 * A stationary state is a zero of F(y, rate) = d(coefficients)/dt, the packed
 * rate of change of the shape from the velocity provider (dynamics.h).  The
 * exact dynamics conserves area A and volume V, so F is degenerate twice over:
 * the stationary states form a two-parameter family in (A, V), and the range
 * of dF/dy is orthogonal to grad A and grad V.  Newton is therefore applied to
 * the bordered square system
 *   G(y, mu, rate) = [ F(y, rate) + mu_A grad A + mu_V grad V ;
 *                      A(y) - A0 ;  V(y) - V0 ]
 * whose multipliers mu vanish at a solution (they absorb the O(round-off)
 * inconsistency of the discrete invariants).  In the general (not up-down
 * symmetric) space at zero strain rate the translation along z is neutral; a
 * third constraint fixes the volume centroid with its multiplier then.
 * The tangential gauge is fixed by the gauge rule inside F: a stationary state
 * must also be stationary in its parametrisation.  dF/dy by central
 * differences of the one velocity evaluation; dF/drate exactly (F is affine in
 * the rate at a fixed shape: v_ext and the tension source are linear in it). */
#ifndef VESIFLOW_STATIONARY_H
#define VESIFLOW_STATIONARY_H

#include "vesiflow/continuation.h"
#include "vesiflow/dynamics.h"
#include "vesiflow/export.h"
#include "vesiflow/shape.h"
#define VF_FOLD_SOLVE_ONLY /* vf_fold_solve's types, not the fold in N, built on this */
#include "vesiflow/fold.h"
#undef VF_FOLD_SOLVE_ONLY

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vf_stationary_options {
  vf_newton_options newton; /* tol applies to max |G| */
  double fd_step;           /* relative central-difference step (default 1e-5) */
  vf_jacobian_fn jacobian;  /* the provider's Jacobian (NULL: vf_dynamics_jacobian) */
  double area, volume;      /* constraint values (0: those of the initial shape) */
} vf_stationary_options;

VF_EXPORT void vf_stationary_options_default(vf_stationary_options *options);

typedef struct vf_stationary_report {
  vf_newton_report newton;
  double max_normal_velocity; /* at the solution */
  double multipliers[3];
} vf_stationary_report;

/* Newton from `shape` at fixed `rate`; on success `shape` is the stationary state. */
VF_EXPORT int vf_stationary_solve(vf_velocity_fn velocity, void *velocity_ctx, vf_shape *shape,
                                  double rate, const vf_stationary_options *options,
                                  vf_stationary_report *report);

/* Newton on the stationary states at a fixed half-length L = (z(0) - z(1)) / 2 with the
 * rate free (its multiplier, in a sense: the rate at which that length is stationary),
 * from `shape` at *rate.  L is a regular parameter through a fold of the rate, so this
 * reaches either side of a fold from the fold itself.  On success shape and *rate are
 * the stationary state. */
VF_EXPORT int vf_stationary_solve_length(vf_velocity_fn velocity, void *velocity_ctx,
                                         vf_shape *shape, double *rate, double length,
                                         const vf_stationary_options *options,
                                         vf_stationary_report *report);

/* The stationary state of half-length `length` with the rate free, reached from
 * `shape` (a stationary state at *rate, or near one) by walking along its branch in the
 * half-length: fixed-length states with the rate free, each from a predictor along the
 * tangent dX/dL, in steps of at most 2 % of the start's L, halved while Newton fails
 * (five times at most).  Where Newton from the shape alone cannot reach a length far
 * from its own, the walk can; where the branch does not reach it (its L tends to a
 * limit as the rate grows, as for v > v_c), the walk stops there: VF_EDOMAIN where the
 * rate passed through infinity to the other sign (the opposite flow's states), else
 * Newton's status.  On success `shape` and *rate are the state; on failure they are
 * unchanged and the report says how far the walk came. */
typedef struct vf_stationary_walk_report {
  int length_steps;           /* fixed-length solves */
  double reached_length;      /* the last state's half-length, and */
  double reached_rate;        /* its rate */
  double max_normal_velocity; /* at the state (on success) */
} vf_stationary_walk_report;

VF_EXPORT int vf_stationary_walk_length(vf_velocity_fn velocity, void *velocity_ctx,
                                        vf_shape *shape, double *rate, double length,
                                        const vf_stationary_options *options,
                                        vf_stationary_walk_report *report);

/* The fold of the stationary states solved for directly, from a stationary state or a
 * shape near one (a located fold resampled to another N, where it may be far from the
 * new fold: 0.9 in L at v = 0.4 from N = 96 to 144).  First a walk along the branch in
 * the half-length L = (z(0) - z(1)) / 2, which is a regular parameter through the fold
 * (it is linear in the coefficients): stationary states at fixed L with the rate free,
 * each from a predictor along the tangent dX/dL, and secant steps on the slope
 * d rate / d L, which vanishes at the fold (the rate's maximum on the branch); steps
 * of at most 2 % of L, halved while Newton fails.  Within 0.2 % of L the fold's own
 * Newton (vf_fold_solve) finishes on the bordered system above, with the centroid
 * pinned in the general space as along a branch.  On success `shape` and *rate are the
 * fold, to rate_tol relative in the rate (0: 1e-10). */
typedef struct vf_stationary_fold_report {
  vf_fold_report fold;        /* the fold's Newton at the end of the walk */
  int length_steps;           /* fixed-length solves of the walk */
  double max_normal_velocity; /* at the fold */
} vf_stationary_fold_report;

VF_EXPORT int vf_stationary_fold(vf_velocity_fn velocity, void *velocity_ctx, vf_shape *shape,
                                 double *rate, const vf_stationary_options *options,
                                 double rate_tol, vf_stationary_fold_report *report);

/* A point on a branch of stationary states, for the callback. */
typedef struct vf_stationary_point {
  double rate;
  const vf_shape *shape;
  double drate_ds; /* rate-component of the unit tangent: changes sign at a fold */
  int is_fold;
  /* dF/dy (n x n, packed unknowns) at this point when the continuation evaluated
   * it there (it does for the tangent of every regular point), else NULL: the
   * spectrum of the point takes it instead of a new evaluation. */
  const double *jacobian;
} vf_stationary_point;

typedef int (*vf_stationary_callback)(void *ctx, const vf_stationary_point *point);

typedef struct vf_stationary_branch_options {
  vf_stationary_options stationary;
  vf_continuation_options continuation; /* lambda = rate */
  /* Resolution that follows the branch: when a regular point's coefficient tail
   * (vf_dynamics_tail, top fifth) exceeds refine_tail, the continuation restarts
   * from that point at the N where its tail is predicted at a tenth of refine_tail
   * (vf_resolution_predict: between 1.125 N and 1.5 N; exact zero padding, Newton at its rate), in
   * the direction its tangent had, up to max_harmonics (0: VF_MAX_HARMONICS).  The refined start is
   * not passed to the callback again; points, folds and the fold count of stop_after_folds run on
   * across restarts.  0: fixed N. */
  double refine_tail;
  int max_harmonics;
  /* Called at each refined restart with the resampled shape, before Newton there:
   * it may change the velocity provider's gauge and reparametrise the shape to it
   * (the workbench moves the gauge's neck term to the shape's neck, gauge.h), so
   * that the gauge follows a shape that changes along the branch.  A non-zero
   * return stops the continuation with that status.  NULL (default): none. */
  int (*restart)(void *ctx, vf_shape *shape);
  void *restart_ctx;
  /* Called (with restart_ctx) at each regular point after the first of a segment,
   * when refine_tail > 0 and restart is set: non-zero asks for a restart from this
   * point at the same N through `restart` (the workbench asks when the shape's neck
   * has moved from the gauge's by a quarter of the neck term's width: along a branch
   * the neck drifts between raises of N).  NULL (default): restarts at raises only. */
  int (*restart_wanted)(void *ctx, const vf_shape *shape);
  /* 0 (default): the continuation starts towards continuation.lambda_end; +1 / -1:
   * towards increasing / decreasing rate whatever lambda_end is, and still stops where
   * the rate crosses lambda_end (from just past a fold, back through it to a rate on
   * the other branch) */
  int direction;
} vf_stationary_branch_options;

VF_EXPORT void vf_stationary_branch_options_default(vf_stationary_branch_options *options);

/* Pseudo-arclength continuation in the rate from the stationary state `shape`
 * at *rate towards continuation.lambda_end (or past folds, see the options). */
VF_EXPORT int vf_stationary_continue(vf_velocity_fn velocity, void *velocity_ctx, vf_shape *shape,
                                     double *rate, const vf_stationary_branch_options *options,
                                     vf_stationary_callback callback, void *callback_ctx,
                                     vf_continuation_report *report);

/* The branch from `shape`, stationary at `from`, to the rate `to`, by the continuation of
 * vf_stationary_continue with `options` (its continuation.lambda_end, stop_after_folds
 * and direction are set here; the walk takes up to continuation.max_points, 1000 if 2 or fewer).
 * One step towards `to` says which branch the shape is on: on the stable one the length follows the
 * rate, past a fold (a largest rate) on the unstable one it runs against it.  With `to` below, the
 * continuation then goes up in the rate, back through the fold and down the stable branch to `to`;
 * with `to` above, between the shape's rate and the fold, the unstable branch reaches it first (the
 * state there is the saddle).  stop_at_fold: a fold met first stops the walk with
 * VF_EDOMAIN and its rate in *fold_rate (may be NULL).  VF_ENOCONV where the branch stops
 * short of `to`.  `shape` holds the state at `to` on success and is unchanged otherwise. */
VF_EXPORT int vf_stationary_branch_to(vf_velocity_fn velocity, void *velocity_ctx, vf_shape *shape,
                                      double from, double to,
                                      const vf_stationary_branch_options *options, int stop_at_fold,
                                      double *fold_rate);

#ifdef __cplusplus
}
#endif
#endif
