/* vesiflow: what the files of the pulling module (pulling.h) share: the moment
 * functionals, the constrained system, the path's work rule and the stop codes of
 * the path's callback.  Internal to the core.
 *   pulling.c          the moments and the constrained states (vf_pulling_solve)
 *   pulling_work.c     the work along a path, its quadrature and resolution errors
 *   pulling_path.c     the force-extension path (vf_pulling_follow)
 *   pulling_barrier.c  the barrier between the stable state and the saddle */
#ifndef VESIFLOW_PULLING_IMPL_H
#define VESIFLOW_PULLING_IMPL_H

#include "vesiflow/dynamics.h"
#include "vesiflow/geometry.h"
#include "vesiflow/grid.h"
#include "vesiflow/pulling.h"

/* Private stop codes of the path callback (not vf_status values): the path's own
 * (pulling_path.c), and the barrier's watch of its first point (pulling_barrier.c). */
enum {
  VF__PULLING_STOP_ZERO = 1000,
  VF__PULLING_STOP_LENGTH = 1001,
  VF__PULLING_STOP_FOLD = 1002,
  VF__PULLING_STOP_PROBE = 1003,
  VF__PULLING_STOP_TAIL = 1004,
  VF__PULLING_STOP_STALL = 1005,
  VF__PULLING_STOP_REFINE = 1006,
  VF__PULLING_STOP_REGAUGE = 1007,
  /* vf_pulling_barrier: the path's first point is not the stable state */
  VF__PULLING_STOP_SADDLE = 1008
};

/* The moment functionals on a grid (see pulling.h):
 *   Lambda = int_V (z/l)^p dV = -pi int_0^1 P^2 (Z/l)^p Z_tau dtau,
 *   axial  = int_{z>0} p z^(p-1)/l^p dV = -(pi/2) int_0^1 P^2 p |Z|^(p-1)/l^p Z_tau dtau
 * (symmetric shapes; the integrands are odd in tau, so the node rule of grid.h
 * is spectral for Lambda; |Z|^(p-1) has a kink of order p-1 at the mid-plane,
 * which leaves an O(n^-p) error in `axial`, a reported quantity only), and
 * the gradient of L_p = l (Lambda/V0)^(1/p) from dLambda = int (z/l)^p n.dR dS,
 * n.dR dS = 2 pi P (-Z_tau dP + P_tau dZ) dtau. */
typedef struct vf__pulling_moments {
  vf_grid grid;
  vf_geometry geo;
  double *h; /* n: the functional's normal density at the nodes */
  int ready;
} vf__pulling_moments;

int vf__pulling_moments_alloc(vf__pulling_moments *m, int n);
void vf__pulling_moments_free(vf__pulling_moments *m);

/* Lambda, L_p, the axial force per unit mu and the gradient of L_p of `s` (any output
 * may be NULL) with the profile (z/l)^p; for an odd p the asymmetry s = Lambda / V0, the
 * factor V0 and the gradient of s in their place.  volume 0 takes the shape's. */
int vf__pulling_moments_eval(vf__pulling_moments *m, const vf_shape *s, int p, double l,
                             double volume, double *lam, double *lp, double *axial,
                             double *grad_lp);

/* The constrained system of pulling.h, G(x; L_target) with x = (packed y, mu_A, mu_V,
 * mu / mu_scale[, the centroid's multiplier]), for vf_residual_system. */
typedef struct vf__pulling_system {
  vf_flow *flow;
  vf_shape shape;
  double rate;
  int n; /* packed shape unknowns; x has n + m */
  int m; /* 3 (mu_A, mu_V, mu) or 4 (+ the centroid's multiplier: general shapes at rate 0,
            where the translation is neutral, as in stationary.c) */
  double area0, volume0, fd_step;
  double mu_scale; /* mu = mu_scale x[n + 2] */
  vf__pulling_moments mom;
  vf_dynamics_invariants_work invariants; /* the constraints' grid, kept between residuals */
  double *f0, *f1, *xs, *gA, *gV, *gL, *gM, *jac;
} vf__pulling_system;

/* The system at `rate` from `shape` (the constraints' values from `o`, or the shape's);
 * vf__pulling_system_free releases it, also after a failure. */
int vf__pulling_system_init(vf__pulling_system *c, vf_flow *flow, const vf_shape *shape,
                            double rate, const vf_pulling_options *o);
void vf__pulling_system_free(vf__pulling_system *c);
int vf__pulling_residual(void *p, const double *x, double target, double *g);
int vf__pulling_jacobian(void *p, const double *x, double target, double *jy, double *jl);

/* The work's rule (pulling_work.c): the points of the stencil of each step */
#define VF__PULLING_WORK_STENCIL 6

/* The work over step k (from point k - 1 to x) with the m-point stencil from `first`,
 * and its difference to the rule of one point fewer (may be NULL). */
double vf__pulling_stencil_work(const vf_pull_point *pts, int k, int first, int m, double x,
                                double *error);
/* The same with the stencil as centred on the step as the points 0 .. last allow. */
double vf__pulling_step_work(const vf_pull_point *pts, int k, int last, double x, double *error);
/* The work error of the stretch of points first .. last of one discrete model whose
 * integrand is off by `change` at L_p = end_lp, where the tail is end_tail. */
double vf__pulling_stretch_error(const vf_pull_point *pts, int first, int last, double end_lp,
                                 double end_tail, double change);
/* The change of the work's integrand from `old` to `now_pt`, the same L_p solved in the
 * next discrete model. */
double vf__pulling_model_change(const vf_pull_point *old, const vf_pull_point *now_pt);
/* The works of all points with the centred stencils, the path's work_error and its
 * resolution_error. */
void vf__pulling_path_integrate(vf_pulling_path *p);

#endif
