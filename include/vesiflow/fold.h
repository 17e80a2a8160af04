/* vesiflow: the fold of the stationary states converged in the resolution.
 *
 * A fold located along a branch (vf_stationary_continue) carries the truncation error of
 * the branch's N, which near a fold is large: the tube's necks need more harmonics than
 * the coefficient tail asked for along the way.  vf_fold_refine solves for the fold
 * again (vf_stationary_fold) on a ladder of resolutions until two successive ones agree
 * in the rate, and gives the last fold with the difference from the one before as its
 * error estimate; or it solves for it at one given N, with the fold at 1.5 N as the
 * estimate.  Then vf_fold_branch_maximum says whether the branch's own points lie above
 * the located fold (a fold biased by the Jacobian it was located with). */
#ifndef VESIFLOW_FOLD_H
#define VESIFLOW_FOLD_H

#include "vesiflow/continuation.h"
#include "vesiflow/dynamics.h"
#include "vesiflow/shape.h"
#include "vesiflow/stationary.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One resolution of the ladder: the fold solved for at n_harmonics. */
typedef struct vf_fold_rung {
  int n_harmonics;
  double rate, half_length, central_radius; /* the fold's rate, L and R (observables) */
  double max_normal_velocity;               /* max |v.n| at the fold */
  int length_steps;                         /* fixed-length solves of vf_stationary_fold */
  int fold_iterations;                      /* iterations of its Newton on the fold */
} vf_fold_rung;

/* Rungs kept in the report: a ladder raises N by at least a quarter from 4 harmonics
 * to VF_MAX_HARMONICS, at most 24 rungs. */
#define VF_FOLD_RUNGS_MAX 32

typedef struct vf_fold_refine_options {
  /* Newton of every solve: the provider's Jacobian, the area and volume, and
   * newton.cancel, which the ladder also polls between rungs */
  vf_stationary_options stationary;
  double tol;        /* the ladder stops where rate_c changes by at most tol (relative)
                        between two successive rungs (default 1e-6) */
  int harmonics;     /* > 0: one rung at this N instead of the ladder (tol unused) */
  int max_harmonics; /* the largest N a rung may take (0: VF_MAX_HARMONICS) */
  double rate_tol;   /* of each rung's vf_stationary_fold (default 1e-11) */
  /* With `harmonics`, the error estimate: the fold at 1.5 N solved for from the rung's
   * fold resampled, to estimate_rate_tol (default 1e-10); should that fail, found by
   * continuation from `before` (a stationary state short of the fold on its branch, at
   * before_rate; NULL: no such second try) resampled to 1.5 N, with the steps of
   * `continuation` up to its first fold (its stop_after_folds and lambda_end are
   * those of the function, 1 and +infinity; default max_points 200). */
  double estimate_rate_tol;
  const vf_shape *before;
  double before_rate;
  vf_continuation_options continuation;
  /* Called at each rung with the shape resampled to the rung's N, before its solve: it
   * may change the velocity provider's gauge and reparametrise the shape to it (the
   * workbench carries the gauge's profile or neck term to the shape, as along a
   * branch).  A non-zero return stops the ladder with that status.  NULL: none. */
  int (*regauge)(void *ctx, vf_shape *shape);
  /* Called after each rung solved, with the rung and its fold (progress; the workbench
   * also records the provider's gauge there).  A non-zero return stops the ladder with
   * that status.  NULL: none. */
  int (*rung)(void *ctx, const vf_fold_rung *rung, const vf_shape *shape);
  void *ctx; /* of regauge and rung */
} vf_fold_refine_options;

void vf_fold_refine_options_default(vf_fold_refine_options *options);

typedef struct vf_fold_refine_report {
  /* the fold of the last rung solved, and its shape; before any rung is solved, the
   * fold the ladder started from (its observables, no solve counts) */
  vf_fold_rung fold;
  vf_shape shape;
  /* the other resolution of the error estimate: the rung before the last one (the
   * start before the second), or with `harmonics` the fold at 1.5 N; where that failed
   * (estimate_status) only its n_harmonics, 0 when N is VF_MAX_HARMONICS already, and
   * the errors NAN */
  vf_fold_rung compare;
  double rate_error, length_error, radius_error; /* |fold - compare| */
  double change;                                 /* rate_error / fold.rate */
  int estimate_status;  /* with `harmonics`: the status of the fold at 1.5 N */
  int failed_harmonics; /* the N of the rung whose solve (or regauge) failed, 0: none */
  int raise_blocked;    /* VF_ERESOLUTION: 1 when N cannot be raised by a quarter within
                           max_harmonics, 0 when a rung reached it with the change above
                           tol */
  int n_rungs;          /* rungs solved (rung 0 of the ladder: the start's own N) */
  vf_fold_rung rungs[VF_FOLD_RUNGS_MAX]; /* the first VF_FOLD_RUNGS_MAX of them */
} vf_fold_refine_report;

/* The fold converged in N, from `shape`, a fold (or a shape near one) at *rate: the
 * located fold of a branch, or the fold of an earlier ladder.
 *
 * The ladder: rung 0 solves for the fold at the shape's own N (so that every
 * difference is between two solved folds), then N is raised by half a rung, each fold
 * found from the last one resampled, until rate_c changes by at most tol between two
 * rungs.  Once two differences between raised rungs are known (from rung 4 on), where
 * they predict (by their geometric fall in N) a change of at most tol / 4 at the next
 * rung, N is raised by a quarter only, enough to confirm it.  A rung that would come
 * within a quarter of max_harmonics stops at 0.8 max_harmonics while that is still a
 * raise by a quarter, and the last rung may be max_harmonics itself, no less than a
 * quarter above N.
 *
 * Returns VF_OK with the fold in shape and *rate (in the provider's gauge after the
 * last regauge) and the report; VF_EINVAL for a missing argument or neither tol > 0
 * nor harmonics >= 4; VF_ERANGE when harmonics is above max_harmonics (nothing done);
 * VF_ERESOLUTION when the ladder cannot reach tol within max_harmonics (raise_blocked
 * says how); VF_ECANCELLED when stationary.newton.cancel was raised between rungs;
 * the status of the rung not solved (failed_harmonics) or of a callback otherwise.
 * On failure shape and *rate are unchanged and report->fold and report->shape hold the
 * fold of the last rung solved.  With `harmonics` the error estimate's failure is no
 * failure of the function: report->estimate_status says it. */
int vf_fold_refine(vf_velocity_fn velocity, void *velocity_ctx, vf_shape *shape, double *rate,
                   const vf_fold_refine_options *options, vf_fold_refine_report *report);

/* The largest N at which vf_fold_refine with these options solves, from a shape of
 * n_start harmonics: the ladder's last possible rung (max_harmonics, or n_start above
 * it), or with `harmonics` the fold at 1.5 N of its error estimate; so that the
 * memory of that rung (memory.h) is checked before the first. */
int vf_fold_refine_max_harmonics(const vf_fold_refine_options *o, int n_start);

/* A point of a branch of stationary states, for vf_fold_branch_maximum. */
typedef struct vf_fold_branch_point {
  double rate, half_length;
  int n_harmonics;
} vf_fold_branch_point;

/* The largest rate among the n branch points at n_harmonics (in branch order), which
 * solve the residual and do not depend on the Jacobian (a located fold, a zero of the
 * tangent's rate component, does).  *kind = 2 with the vertex of the parabola rate(L)
 * through the highest point and its two neighbours when both are at n_harmonics and the
 * vertex lies between them, 1 with the highest point itself otherwise (the last point,
 * a neighbour at another N, no maximum of the parabola there), 0 when no point is at
 * n_harmonics (rate and length then unchanged).  VF_EINVAL for a missing argument. */
int vf_fold_branch_maximum(const vf_fold_branch_point *points, int n, int n_harmonics, double *rate,
                           double *length, int *kind);

#ifdef __cplusplus
}
#endif
#endif
