/* vesiflow: Newton's method and pseudo-arclength continuation with fold
 * detection, for square systems G(y, lambda) = 0, y in R^n, lambda a scalar.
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

#ifdef __cplusplus
extern "C" {
#endif

typedef int (*vf_residual_fn)(void *ctx, const double *y, double lambda, double *g);
/* jy: n x n row-major dG/dy; jl: n-vector dG/dlambda (may be NULL when only jy is needed). */
typedef int (*vf_residual_jacobian_fn)(void *ctx, const double *y, double lambda, double *jy,
                                       double *jl);

typedef struct vf_residual_system {
  int n;
  vf_residual_fn residual;
  vf_residual_jacobian_fn jacobian;
  void *ctx;
} vf_residual_system;

#define VF_NEWTON_HISTORY 64

/* Newton also stops converged when no step reduces max |G| any more (the roundoff
 * floor) and max |G| <= VF_NEWTON_FLOOR tol after a step below step_tol or one that cut
 * max |G| tenfold. */
#define VF_NEWTON_FLOOR 100.0

typedef struct vf_newton_options {
  double tol;         /* converged when max |G| <= tol and the last step is small */
  double step_tol;    /* and max |dy| <= step_tol (0: 1e3 tol) */
  int max_iterations; /* default 30 */
  volatile int *cancel;
  /* 1: simplified (chord) Newton: the last Jacobian's factors are kept while a step
   * with them cuts max |G| tenfold, and the Jacobian is evaluated again where one
   * does not; 0 (default): a Jacobian at every iterate (quadratic convergence). */
  int chord;
} vf_newton_options;

typedef struct vf_newton_report {
  int iterations;
  double residual[VF_NEWTON_HISTORY]; /* max |G| before each iteration, then at the end */
  int n_residuals;
  double final_residual;
  int jacobians;      /* Jacobian evaluations */
  int chord_rejected; /* chord steps that did not cut max |G| tenfold */
} vf_newton_report;

void vf_newton_options_default(vf_newton_options *options);

/* Newton on G(y, lambda) = 0 at fixed lambda; y in/out (unchanged on failure). */
int vf_newton_solve(const vf_residual_system *system, double lambda, double *y,
                    const vf_newton_options *options, vf_newton_report *report);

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

void vf_continuation_options_default(vf_continuation_options *options);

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
int vf_continuation_run(const vf_residual_system *system, double *y, double *lambda, int direction,
                        const vf_continuation_options *options, vf_branch_callback callback,
                        void *ctx, vf_continuation_report *report);

/* A fold (limit point) solved for directly: Newton on the minimally augmented system
 * (Govaerts 2000, ch. 4; Govaerts and Kuznetsov's MATCONT)
 *   G(y, lambda) = 0,   g(y, lambda) = 0,
 * where g is the last entry of the solution of the bordered system
 *   [[G_y, b], [c^T, 0]] [v; g] = [0; 1]
 * and vanishes exactly where G_y is singular (b, c: the latest left and right null
 * vectors, normalised; at the start b = G_lambda, which lies outside the range of G_y
 * at a regular fold, and c = `direction` or G_y^{-1} G_lambda).  The derivatives of g
 * come from the transposed system [[G_y^T, c], [b^T, 0]] [w; g] = [0; 1]:
 *   g_y = -w^T G_yy(v, .),   g_lambda = -w^T G_ylambda v,
 * and G_yy(v, .) = d/de G_y(y + e v) by symmetry of the second derivatives, so an
 * iteration costs two Jacobians: at (y, lambda) and at (y + h v, lambda) (a forward
 * difference of step h = fd_step max(1, max|y|) / max|v|; its error only slows the
 * convergence, the solution is the zero of G and g at the Jacobian's own point).
 * Converged when max |G| <= newton.tol, max |dy| <= newton.step_tol and
 * |dlambda| <= lambda_tol |lambda|.  On success y, *lambda hold the fold and
 * null_vector (n values, may be NULL) the right null vector v of G_y, scaled to
 * max |v| = 1; on failure they are unchanged. */
typedef struct vf_fold_options {
  vf_newton_options newton; /* tol, step_tol, max_iterations (default 30), cancel */
  double lambda_tol;        /* relative change of lambda at convergence (default 1e-10) */
  double fd_step;           /* relative step along v for G_yy (default 1e-6) */
} vf_fold_options;

void vf_fold_options_default(vf_fold_options *options);

typedef struct vf_fold_report {
  int iterations;
  int jacobians;
  double residual[VF_NEWTON_HISTORY];    /* max |G| before each iteration, then at the end */
  double lambda_step[VF_NEWTON_HISTORY]; /* |dlambda| of each iteration */
  int n_residuals;
  double test_function; /* g at the last Jacobian */
} vf_fold_report;

int vf_fold_solve(const vf_residual_system *system, double *y, double *lambda,
                  const double *direction, double *null_vector, const vf_fold_options *options,
                  vf_fold_report *report);

/* Least-squares fit of log|a - a_c| = log A + beta log x (x > 0): exponent beta,
 * its standard error, and the prefactor A.  Used for square-root laws near folds. */
int vf_fit_power_law(const double *x, const double *a, int m, double a_c, double *beta,
                     double *beta_error, double *prefactor);

/* The same with the corrections of a normal form: near a saddle-node,
 * a - a_c = +-A x^(1/2) + B x + O(x^(3/2)) on the two sides, so the plain fit is biased
 * by O(x^(1/2)) over the window.  Fits log|a - a_c| = log A + beta log x
 * + c sign(a - a_c) x^(1/2) (+ c' x when
 * there are 5 or more points) by linear least squares (GSL multifit); beta_error
 * combines the standard error of beta with its change between the two model
 * orders (the truncation error); correction = c.  Needs m >= 4 usable points. */
int vf_fit_power_law_corrected(const double *x, const double *a, int m, double a_c, double *beta,
                               double *beta_error, double *prefactor, double *correction);

/* The same for data whose corrections are even in x, a = A x^beta (1 + c x^2 + c' x^4):
 * pair means on the two sides of a fold at equal distance x from it (the odd orders
 * cancel).  Fits log|a| = log A + beta log x + c x^2 (+ c' x^4 with 5 or more points);
 * beta_error as in vf_fit_power_law_corrected.  Needs m >= 4 usable points. */
int vf_fit_power_law_even(const double *x, const double *a, int m, double *beta, double *beta_error,
                          double *prefactor);

/* The same for a power times a function regular in x, a = A x^beta (1 + c x + c' x^2):
 * the barrier near a saddle-node, where x = 1 - rate/rate_c unfolds the fold.  There
 * the force-extension curve is F = b (L - L_2)(L_1 - L)(1 + g (L - L_c) + ...) between
 * its roots L_1,2 = m +- s, s ~ x^(1/2), m ~ x, and its integral is (4/3) b s^3 (1 +
 * g m + ...): no half-integer orders beyond the leading x^(3/2).  Fits log|a| = log A
 * + beta log x + c x (+ c' x^2 with 5 or more points); beta_error as in
 * vf_fit_power_law_corrected.  Needs m >= 4 usable points. */
int vf_fit_power_law_regular(const double *x, const double *a, int m, double *beta,
                             double *beta_error, double *prefactor);

/* The half-width of a fold from its two sides, which needs neither a_c nor the even term:
 * near a saddle-node a = a_c +- A x^(1/2) + B x + O(x^(3/2)) (x = 1 - rate/rate_c), so
 * W(x) = |a_paired(x) - a_other(x)| / 2 = A x^(1/2) (1 + O(x)).  Each paired point is
 * matched with the other side at its x (the quadratic x(a) through the three points of
 * that side nearest in x: x is smooth in a through a fold, a(x) is not); points outside
 * the other side's range of x are skipped.  Fits log W = log A + beta log x, then with
 * + c x; beta_error as in vf_fit_power_law_corrected.  *pairs: points used (3 needed). */
int vf_fit_fold_width(const double *x_paired, const double *a_paired, int m_paired,
                      const double *x_other, const double *a_other, int m_other, double *beta,
                      double *beta_error, double *prefactor, int *pairs);

#ifdef __cplusplus
}
#endif
#endif
