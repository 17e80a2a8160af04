/* vesiflow: length-constrained stationary states, force-extension paths and
 * energy barriers (paper section 2.2, eq. effective_energy).
 *
 * The pulling force is the normal density f = mu (z/l)^p n of velocity.h
 * (p = flow->pull_power even, l = flow->pull_scale, concentrated near the two
 * ends, outward), conjugate to the shape functional
 *   Lambda(y) = int_V (z/l)^p dV :     int f . dR dS = mu dLambda   exactly.
 * The length coordinate held fixed is the p-th volume moment of |z|,
 *   L_p = l (Lambda / V0)^(1/p)      (a length; L_p -> the half-length as p grows),
 * a smooth function of the shape (the pole position itself is not the
 * conjugate of any smooth force density; an axial density attached to the
 * parameter tau does work on the reparametrisation as well, so its work is
 * not an exact differential).  Unknowns x = (packed y, mu_A, mu_V, mu/mu_s),
 *   G = [ F(y; mu) + mu_A grad A + mu_V grad V ;
 *         (A - A0)/A0 ; (V - V0)/V0 ; L_p(y) - L_target ],
 * F(y; mu) the packed coefficient rate of the provider vf_flow_velocity;
 * dG/dy from vf_flow_jacobian, dG/dmu by one difference quotient, exact up to
 * round-off because the velocity is affine in the force density.  mu_s scales
 * the force unknown to the branch (from the tangent at the start).  Up-down
 * symmetric subspace only.
 *
 * Reported per point: the pole half-length L = (Z(0) - Z(1))/2 = 2 sum_{j odd}
 * Z_j; the force conjugate to it along the path, F = (1/2) dF_eff/dL (so that
 * F_eff = 2 int F dL: two end forces F, each end moving by dL), and the applied
 * axial force on each half, mu int_{z>0} (z/l)^p n_z dS = mu int_{z>0}
 * p z^(p-1)/l^p dV (divergence theorem; (z/l)^p = 0 at z = 0).  The two
 * differ because the tips do not move rigidly (at v = 0.9 the pole moves
 * about twice as far as the force-weighted surface); both vanish exactly at
 * the stationary states.
 *
 * The reversible work from the first point of the path,
 *   F_eff = int mu dLambda              (kappa units; both ends together),
 * is the paper's F_kappa + F_eta with the whole vesicle's energy; at rate 0 it
 * is E - E_start exactly (the constrained states are then equilibria of
 * E - mu Lambda at fixed A, V), a check of the whole chain.  The
 * quadrature is the cubic Hermite rule in Lambda with dmu/dLambda from the
 * branch tangent,
 *   int_a^b mu dLambda = h (mu_a + mu_b)/2 + h^2 (mu'_a - mu'_b)/12 + O(h^5),
 * and its error is estimated by halving (the rule on every other point,
 * difference / 15).
 *
 * The asymmetric escape (paper appendix C): an odd p (3 by default in the
 * workbench) holds instead the asymmetry coordinate
 *   s = Lambda / V0,   Lambda = int_V (zeta/l)^p dV,   zeta = z - z_c,
 * the p-th volume moment about the volume centroid z_c, with l the pole
 * half-length of the start (s = 0 for every up-down symmetric shape; s > 0
 * when the volume sits further out on the z > 0 side).  Its conjugate density
 * (velocity.h) is the variation of Lambda with the centroid's own variation,
 * translation invariant and free of a net force, so the work is again exact:
 * dF_eff = mu dLambda = F_s ds with the force F_s = mu V0 (kappa; reported as
 * force and force_applied, and the path's weighted_length is s).  The shape
 * is in the general space (symmetric = 0); at rate 0 the centroid is pinned by
 * a fourth multiplier, as in stationary.c.  By the mirror symmetry F_s(-s) =
 * -F_s(s), so paths go towards s > 0 only.  The barrier runs from the
 * symmetric stationary state (s = 0, F_s = 0) until F_s returns to 0 at the
 * asymmetric saddle; dF_s/ds < 0 at s = 0 means the symmetric state is itself
 * unstable to the asymmetry (barrier result unstable_start). */
#ifndef VESIFLOW_PULLING_H
#define VESIFLOW_PULLING_H

#include "vesiflow/continuation.h"
#include "vesiflow/export.h"
#include "vesiflow/flow.h"
#include "vesiflow/shape.h"
#include "vesiflow/slender.h" /* the model the barrier is compared with, for pulling.h's users */

#ifdef __cplusplus
extern "C" {
#endif

struct vf_pull_point;
/* Called after each recorded path point; non-zero stops the path with that status. */
typedef int (*vf_pull_callback)(void *ctx, const struct vf_pull_point *point);

typedef struct vf_pulling_options {
  vf_newton_options newton;             /* tol applies to max |G| (default 1e-10) */
  double fd_step;                       /* relative Jacobian step (default 1e-5) */
  double area, volume;                  /* constraint values (0: those of the start shape) */
  vf_continuation_options continuation; /* lambda = L_p; ds_max default 1, Hermite predictor */
  /* the step of the path is also kept so that the local error of the work's rule
   * (vf_pulling_path_work_at; the rule with one point fewer against it, on the last
   * step) stays below work_tol S h / |lambda - lambda_0|, S the largest |work| +
   * |mu (Lambda - Lambda_0)| so far, h the step in lambda: the whole path's
   * quadrature error is then a few work_tol S at most.  0: no such control (steps
   * set by the corrector and ds_max alone).  Default 1e-8. */
  double work_tol;
  double length_max;      /* stop when L_p passes this (0: 4 L_p of the start going up, 1/4 going
                             down); odd p: when |s| passes it (0: 1/2) */
  double pole_length_max; /* and when the pole half-length L passes this (0: none) */
  double tail_max;        /* stop when the coefficient tail (dynamics.h, top fifth) exceeds this
                             (default 1e-3: the shapes are no longer resolved at this N) */
  double refine_tail;     /* raise N by half when the tail exceeds this (0: never), up to */
  int max_harmonics;      /* this N (0: VF_MAX_HARMONICS); tail_max then still stops */
  /* 1: with the flow's neck term on (gauge.neck_density > 1, gauge.h), the neck is
   * placed again on the path's shape (vf_gauge_locate_neck) at each raise of N and
   * whenever it has drifted by more than a quarter of its width in tau; the point is
   * reparametrised to the new profile and solved again at the same L_p, and the path
   * goes on from there.  A stretched tube's necks move towards the poles in tau as it
   * lengthens, and a neck term left where the start had its neck no longer helps.
   * The flow's neck position is left at the last placement: the path's shapes (and
   * the barrier's saddle) are stationary in that gauge.  With a local profile
   * (gauge.n_modes > 0) the profile is measured again on the path's shape instead, at
   * each raise of N and when it has moved by a fifth in the node density
   * (vf_gauge_profile_distance > 0.2).  0 (default): fixed gauge. */
  int follow_neck;
  /* 1: at each raise of N the gauge takes the local profile of the path's shape when it
   * needs a tenth fewer harmonics than the flow's (vf_resolution_prefer_local), and a
   * local profile is then followed as above.  0 (default): not. */
  int follow_local;
  int stop_at_zero_force;    /* 1: stop when F returns to <= 0 after being > 0 (the saddle) */
  vf_pull_callback callback; /* may be NULL */
  void *callback_ctx;
  /* vf_pulling_barrier only: called once with the stable state as soon as it is
   * known (after the path's first point when Newton reached it, at the end when
   * the path ran down from the saddle), before the path is done: a sweep over
   * rates starts the next rate from it while this path goes on.  Non-zero stops
   * the path with that status.  May be NULL; not called when the barrier fails. */
  int (*stable_callback)(void *ctx, const vf_shape *stable, double length);
  void *stable_ctx;
} vf_pulling_options;

VF_EXPORT void vf_pulling_options_default(vf_pulling_options *options);

/* The pole half-length L = (Z(0) - Z(1))/2 of a shape. */
VF_EXPORT int vf_pulling_length(const vf_shape *shape, double *length);

/* Lambda = int_V (z/l)^p dV, L_p = l (Lambda/volume)^(1/p) and the axial force
 * per unit mu on each half, of `shape` on n_nodes (0: the flow's rule) with
 * the profile of `flow` (p = flow->pull_power, l = flow->pull_scale); volume 0
 * takes the shape's.  Any output may be NULL. */
VF_EXPORT int vf_pulling_moment(const vf_flow *flow, const vf_shape *shape, double volume,
                                double *lambda, double *weighted_length, double *axial_per_mu);

typedef struct vf_pulling_report {
  vf_newton_report newton;
  double mu;             /* force density at the solution */
  double force;          /* axial force on each half */
  double multipliers[2]; /* mu_A, mu_V (vanish at a solution up to round-off) */
} vf_pulling_report;

/* Newton for the state with L_p = weighted_length at `rate` from `shape` and
 * the density guess *mu.  On success `shape` and *mu are the solution
 * (flow->pull_force is restored to its value on entry). */
VF_EXPORT int vf_pulling_solve(vf_flow *flow, vf_shape *shape, double rate, double weighted_length,
                               double *mu, const vf_pulling_options *options,
                               vf_pulling_report *report);

/* One point of a force-extension path. */
typedef struct vf_pull_point {
  double length;          /* L, pole half-length */
  double weighted_length; /* L_p, the continuation parameter */
  double force;           /* F = (1/2) dF_eff/dL along the path: F_eff = 2 int F dL */
  double force_applied;   /* the applied axial force on each half, mu int_{z>0} (z/l)^p n_z dS */
  double mu, moment;      /* force density and Lambda */
  double dmu;             /* dmu/dLambda from the branch tangent */
  double force_weighted;  /* mu dLambda/dL_p, the force conjugate to L_p: the work's integrand */
  double work;            /* F_eff = int mu dLambda from the first point */
  double energy;          /* E = (1/2) int H^2 dS, kappa = 1 (E = 8 pi e) */
  double e;               /* E / (8 pi) */
  double central_radius, max_radius;
  int harmonics; /* N of this point's shape */
  int segment;   /* points solved in the same discrete model (N and gauge) share it */
  double tail;   /* the shape's coefficient tail (vf_dynamics_tail, fraction 0.2) */
  /* where this point replaced the same L_p solved in the previous discrete model (a
   * raise of N or a move of the neck): the estimated error of the work over that
   * model's stretch of points (vf_pulling_path resolution_error); 0 elsewhere */
  double model_error;
} vf_pull_point;

typedef struct vf_pulling_path {
  int count, capacity;
  vf_pull_point *points;
  vf_shape last_shape;
  double work_error; /* estimate of the work's error at the last point (vf_pulling_path_work_at) */
  /* Estimate of the work's error from the discrete model (N and gauge), beside the
   * quadrature's work_error.  Where a point is solved again in the next model (a
   * raise of N, a move of the neck), the change of the work's integrand g there (at
   * equal L_p) is the old model's error at the end of its stretch; along the stretch
   * the error is taken to grow as the coefficient tail (the tail rule's premise), so
   * the stretch's work error is that change times the integral of tail / tail_end
   * over the stretch in L_p.  The last stretch's error is the last change measured,
   * scaled by the tail in the same way (at the cap of N its tail may grow beyond the
   * rule's threshold); on a path without a raise its last point is solved again at
   * 1.5 N for it (with refine_tail, below the cap).  The sum over the stretches;
   * resolution_measured = 0 when no change was measured (resolution_error 0 then
   * means unknown). */
  double resolution_error;
  double end_change;       /* the last point's change of g at 1.5 N (0: none) */
  double last_change;      /* the last change measured where a model took over (0: none) */
  double last_change_tail; /* and the replaced point's tail */
  int resolution_measured;
  int reason;      /* 0: F returned to 0, 1: length_max, 2: max_points, 3: step collapse,
                      4: lambda_end, 5: a fold in L_p, 6: coefficient tail above tail_max,
                      7: L_p stalls (10 points within 1e-7 relative while the force grows:
                      no longer shape at this N reaches further) */
  int refinements; /* times N was raised along the path (refine_tail) */
  int neck_moves;  /* times the gauge's neck was placed again (follow_neck) */
  vf_continuation_report continuation;
} vf_pulling_path;

/* An empty path, whose points are allocated as it grows; vf_pulling_path_free releases
 * them. */
VF_EXPORT void vf_pulling_path_alloc(vf_pulling_path *path);
VF_EXPORT void vf_pulling_path_free(vf_pulling_path *path);

/* Continue from a constrained state (`shape` with the density `mu`, e.g. 0 at
 * a stationary state) towards larger L_p (direction > 0) or smaller, recording
 * the points in `path` and integrating the work.  flow->pull_scale is set to
 * L_p of the start (restored on return).  On success path->reason says why it
 * stopped. */
VF_EXPORT int vf_pulling_follow(vf_flow *flow, const vf_shape *shape, double rate, double mu,
                                int direction, const vf_pulling_options *options,
                                vf_pulling_path *path);

/* The work from point 0 to L_p = weighted_length (between the first and the last
 * point; for odd p the asymmetry s) by the path's rule: on each step the
 * polynomial through the six nearest points of mu dLambda/dL_p against L_p,
 * integrated exactly (error O(h^6) over the path).  error (may be NULL): the
 * path's work_error, the halving estimate (the rule on every other point against
 * the rule on all, / 63); on paths of three to four points the sum over the steps
 * of the difference to the rule of one point fewer, and on two points the work
 * itself (the trapezoid has no estimate of its own). */
VF_EXPORT int vf_pulling_path_work_at(const vf_pulling_path *path, double weighted_length,
                                      double *work, double *error);

/* The root in Lambda of mu in the segment [k-1, k] (mu changes sign there). */
VF_EXPORT int vf_pulling_path_zero(const vf_pulling_path *path, int k, double *moment);

/* The barrier of the stationary state near `shape` at `rate` (solved first,
 * F = 0): the path from it towards larger L_p until F returns to 0, the saddle
 * (the unstable stationary state) refined by vf_stationary_solve from the
 * path's point past the zero, barrier = F_eff at the saddle (kappa).  found =
 * 0 when the path stopped without F returning to 0 (path->reason says why);
 * then barrier is the largest F_eff met.  The stiffness dF/dL at the start
 * tells which state Newton found: negative at the saddle, whereupon the path
 * runs the other way (see started_at_saddle). */
typedef struct vf_barrier_result {
  int found;
  int started_at_saddle;         /* the stationary state near `shape` was the saddle: the path went
                                    down in L to the stable state (barrier = minus the work there) */
  int unstable_start;            /* odd p: the state reached has dF/ds < 0 at s = 0, unstable to
                                    the asymmetry itself; no path, found = 0 */
  double stiffness;              /* odd p: dF_s/ds at the start (kappa), F_s = mu V0 the force
                                    conjugate to s; it vanishes where the leading asymmetric
                                    growth rate crosses zero */
  double barrier, barrier_error; /* kappa; error: the quadrature's estimate (work_error) */
  double resolution_error;       /* the discrete model's (vf_pulling_path resolution_error) */
  int resolution_measured;
  double length_stable, length_saddle; /* pole half-lengths */
  double weighted_stable, weighted_saddle;
  double force_max, length_force_max; /* largest applied axial force on the path */
  double e_stable, e_saddle;
  vf_shape stable, saddle;
} vf_barrier_result;

VF_EXPORT int vf_pulling_barrier(vf_flow *flow, const vf_shape *shape, double rate,
                                 const vf_pulling_options *options, vf_pulling_path *path,
                                 vf_barrier_result *result);

#ifdef __cplusplus
}
#endif
#endif
