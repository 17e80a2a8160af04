/* vesiflow: Newton's method for square systems G(y, lambda) = 0 at fixed lambda, y in
 * R^n, and the residual system that Newton, continuation (continuation.h) and the fold
 * solve (fold.h) share. */
#ifndef VESIFLOW_NEWTON_H
#define VESIFLOW_NEWTON_H

#include "vesiflow/export.h"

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

VF_EXPORT void vf_newton_options_default(vf_newton_options *options);

/* Newton on G(y, lambda) = 0 at fixed lambda; y in/out (unchanged on failure). */
VF_EXPORT int vf_newton_solve(const vf_residual_system *system, double lambda, double *y,
                              const vf_newton_options *options, vf_newton_report *report);

#ifdef __cplusplus
}
#endif
#endif
