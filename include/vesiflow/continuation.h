/* vesiflow: pseudo-arclength continuation with fold detection, for square systems
 * G(y, lambda) = 0, y in R^n, lambda a scalar (Newton: newton.h; folds solved for
 * directly: fold.h).
 *
 * The physics layers (stationary states in flow, length-constrained states)
 * put their extra scalar constraints and the conjugate multipliers (tension
 * modes, pressure, a pulling force) inside y and G, so one solver serves all
 * of them.  Continuation follows Keller's pseudo-arclength method (Keller 1977;
 * Govaerts, Numerical methods for bifurcations of dynamical equilibria, SIAM
 * 2000, ch. 2): predictor along the unit tangent t of the branch in (y, lambda),
 * corrector Newton on [G(x); t . (x - x_pred)] = 0 with the bordered Jacobian
 * [[G_y, G_lambda]; t^T], as chord iterations on the Jacobian of the previous
 * point (refreshed when the contraction is poor), so that a point costs about
 * one Jacobian: the one that gives its tangent.  A fold (limit point) is where the lambda-component
 * of the tangent changes sign; it is located by the secant method on that component and the branch
 * continues past it onto the other (unstable) side. */
#ifndef VESIFLOW_CONTINUATION_H
#define VESIFLOW_CONTINUATION_H

#include "vesiflow/export.h"
#include "vesiflow/newton.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vf_branch_point {
  double lambda;
  const double *y;       /* n values, valid during the callback only */
  const double *tangent; /* n + 1 values (dy/ds, dlambda/ds) */
  int is_fold;           /* 1 for a located fold point */
  int newton_iterations;
  const double *jacobian; /* n x n G_y at this point when the run evaluated it there, else NULL */
  double step;            /* the arclength step that reached this point (0 at the start) */
  double predictor_distance; /* weighted distance from the predictor to this point (0 at the
                                start and at folds): O(step^2) for the tangent predictor,
                                O(step^4) for the Hermite one */
  /* the step proposed for the next point (from the corrector's iterations); the
   * callback may change it, e.g. from an error estimate of its own, and the run
   * keeps it within [ds_min, ds_max].  NULL where the step is not the callback's
   * to set (the start, folds, the end at lambda_end). */
  double *next_step;
} vf_branch_point;

/* Called at each point on the branch; non-zero stops with that status. */
typedef int (*vf_branch_callback)(void *ctx, const vf_branch_point *point);

typedef struct vf_continuation_options {
  double ds; /* initial arclength step (in the scaled (y, lambda) metric) */
  double ds_min, ds_max;
  double lambda_weight; /* weight of lambda in the arclength metric (default 1) */
  double lambda_end;    /* stop when lambda crosses this value ... */
  int max_points;       /* ... or after this many points */
  int stop_after_folds; /* stop when this many folds have been passed (0: never) */
  double fold_tol;      /* relative accuracy of the fold's lambda (default 1e-10) */
  /* 0 (default): the predictor x0 + ds t0 along the tangent; 1: the cubic Hermite
   * extrapolation through the last two points and their tangents (error O(ds^4)),
   * for long smooth branches where the step is set by an accuracy of the caller's */
  int predictor;
  /* 0 (default): the corrector's iterations start on the Jacobian of the last point,
   * a step away, unless (without plain_chord) the first step of a recent point's
   * corrector failed to halve the residual: then on a Jacobian evaluated at the
   * predicted point.  1: always on one at the predicted point (with the Hermite predictor within
   * O(ds^4) of the solution), for strongly nonlinear systems (fine resolutions) where
   * the last point's Jacobian is no contraction at the step the caller's accuracy
   * allows: a second Jacobian per point, and two to four iterations instead of six to
   * ten with a refresh. */
  int corrector_jacobian;
  /* 0 (default): between Jacobians the corrector updates the factored one by
   * Broyden's secant rule (superlinear where chord iterations contract only
   * linearly); 1: plain chord iterations on the factored Jacobian, whose counts, which
   * set the steps, then stay those of a chord. */
  int plain_chord;
  vf_newton_options newton;
} vf_continuation_options;

VF_EXPORT void vf_continuation_options_default(vf_continuation_options *options);

typedef struct vf_continuation_report {
  int points, folds;
  double fold_lambda[8];
  double lambda_last;
  int reason;    /* 0: reached lambda_end, 1: max_points, 2: fold count, 3: step collapse */
  int jacobians; /* Jacobian evaluations of the run (the start's Newton not counted) */
} vf_continuation_report;

/* Continue from a solution (y, lambda) of G = 0, initially in the direction of
 * increasing lambda when direction > 0 (decreasing when < 0).  On return y and
 * *lambda hold the last point reached. */
VF_EXPORT int vf_continuation_run(const vf_residual_system *system, double *y, double *lambda,
                                  int direction, const vf_continuation_options *options,
                                  vf_branch_callback callback, void *ctx,
                                  vf_continuation_report *report);

#ifdef __cplusplus
}
#endif
#endif
