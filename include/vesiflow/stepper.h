/* vesiflow: time integrators behind one interface (issue: dynamics).
 *
 * The system is dy/dt = F(t, y) with an optional Jacobian J = dF/dy.  Bending
 * makes the vesicle problem stiff (the fastest relaxation rates grow like the
 * cube of the wave number), so the default is an implicit method:
 *   VF_METHOD_RADAU5  Radau IIA, 3 stages, order 5, stiffly accurate (Hairer &
 *                     Wanner, Solving ODEs II, sec. IV.8), simplified Newton on
 *                     I - h A (x) J with J frozen over the step; embedded error
 *                     estimate of order 3 filtered by (I/(gamma h) - J)^-1 (ibid.
 *                     eq. IV.8.19-20), step control err^-1/4.
 *   VF_METHOD_SEMI_IMPLICIT  linearly implicit Euler y1 = y0 + h (I - h J)^-1 F(y0)
 *                     with the Jacobian of the current state (the stiff bending
 *                     part implicit on the current geometry, as in Veerapaneni et
 *                     al., J. Comput. Phys. 228 (2009) 7233), with Richardson
 *                     extrapolation over two half steps: order 2, error estimate.
 *   VF_METHOD_DOPRI5  explicit Dormand-Prince 5(4) (Hairer, Norsett & Wanner,
 *                     Solving ODEs I, sec. II.5), the non-stiff baseline.
 * Error control: the scaled RMS norm with sc_i = atol + rtol |y0_i| (y0 the state
 * at the start of the step).
 * A step observer may stop the run (cancel, drift checks) after each accepted step. */
#ifndef VESIFLOW_STEPPER_H
#define VESIFLOW_STEPPER_H

#include "vesiflow/export.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef int (*vf_ode_rhs)(void *ctx, double t, const double *y, double *dydt);
/* Jacobian dF/dy, n x n row-major: jac[i*n + j] = dF_i/dy_j. */
typedef int (*vf_ode_jacobian)(void *ctx, double t, const double *y, double *jac);
/* Called after each accepted step; a non-zero return stops the integration
 * with that status (the accepted state is kept). */
typedef int (*vf_ode_observer)(void *ctx, double t, const double *y, double h);

typedef struct vf_ode_system {
  int n;
  vf_ode_rhs rhs;
  vf_ode_jacobian jacobian; /* required by the implicit methods */
  vf_ode_observer observer; /* may be NULL */
  void *ctx;
} vf_ode_system;

typedef enum vf_method {
  VF_METHOD_RADAU5 = 0,
  VF_METHOD_SEMI_IMPLICIT = 1,
  VF_METHOD_DOPRI5 = 2
} vf_method;

/* Name <-> method ("radau5", "semi-implicit", "dopri5"). */
VF_EXPORT const char *vf_stepper_method_name(vf_method method);
VF_EXPORT int vf_stepper_method_parse(const char *name, vf_method *method);

typedef struct vf_stepper_options {
  vf_method method;
  double rtol, atol;    /* tolerances of the local error */
  double h_initial;     /* first step (0: chosen from F) */
  double h_min;         /* below this the step size has collapsed: VF_ENOCONV */
  double h_max;         /* 0: no limit */
  double h_fixed;       /* > 0: fixed steps of this size, no error control (for order tests) */
  long max_steps;       /* 0: no limit */
  volatile int *cancel; /* polled between steps: non-zero -> VF_ECANCELLED */
  /* Radau keeps the Jacobian for the next step only if the last step's simplified
   * Newton iteration contracted by at most this (0: 1e-3, Hairer and Wanner's
   * default, right when a Jacobian costs a few evaluations, as the analytic one
   * does; about 0.1 when it costs many, as central differences do). */
  double jacobian_reuse_theta;
} vf_stepper_options;

typedef struct vf_stepper_stats {
  long steps, rejected, rhs_evaluations, jacobian_evaluations, decompositions;
  long newton_failures;
  double h_last; /* last accepted step */
  double h_next; /* proposed next step */
  double error_last;
} vf_stepper_stats;

/* Sensible defaults: Radau IIA, rtol = atol = 1e-8. */
VF_EXPORT void vf_stepper_options_default(vf_stepper_options *options);

/* Integrate from *t to t_end.  y (length n) is the state at *t on entry and at
 * the returned *t on exit.  On success *t == t_end.  On failure (step-size
 * collapse VF_ENOCONV, a failing F VF_ENONFINITE/other, observer or cancel
 * status) *t and y hold the last accepted step.  stats may be NULL; when not,
 * stats->h_next on entry (if > 0) is used as the first step, so successive
 * calls continue with the step size reached. */
VF_EXPORT int vf_stepper_integrate(const vf_ode_system *system, const vf_stepper_options *options,
                                   double *t, double t_end, double *y, vf_stepper_stats *stats);

/* What a call leaves for the next one that continues from where it ended (same t,
 * the same y bit for bit, the same n and method): F at the end state, the Jacobian
 * and whether it may be kept, and Radau's last stage values for the next starting
 * values.  A run with output times calls the stepper once per output interval; without
 * the cache each interval began with a new F, a new Jacobian and zero starting
 * values.  Zero-initialise it; vf_stepper_cache_free releases it. */
typedef struct vf_stepper_cache {
  int n; /* 0: empty */
  vf_method method;
  double t;
  double *y, *f, *jac, *z_last; /* n, n, n x n, 3n */
  double h_last, theta;
  double h_newton; /* Radau: the step the Newton iteration last failed at (0: none) */
  int have_jac, jac_current;
} vf_stepper_cache;
VF_EXPORT void vf_stepper_cache_free(vf_stepper_cache *cache);

/* vf_stepper_integrate that starts from `cache` when it continues it, and fills it
 * at the end (cache may be NULL). */
VF_EXPORT int vf_stepper_integrate_cached(const vf_ode_system *system,
                                          const vf_stepper_options *options, double *t,
                                          double t_end, double *y, vf_stepper_stats *stats,
                                          vf_stepper_cache *cache);

#ifdef __cplusplus
}
#endif
#endif
