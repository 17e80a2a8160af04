/* vesiflow: one velocity evaluation (docs/design.md section 2, paper 1.1.3-1.2.4).
 *
 * Given a shape and a strain rate: the bending force f_kappa n, the tension
 * (tension.h), the membrane velocity v = v_ext + SL[f_kappa n + f_sigma] at the
 * nodes (quadrature.h; v_ext = rate (-rho/2, z), eta = kappa = 1), the normal
 * velocity v.n, and the rates of the Fourier coefficients.
 *
 * Tangential gauge (paper 2.2.1): the shape moves with dR/dt = (v.n) n + u e_tau,
 * where the tangential velocity u (u = 0 at the poles) sets the evolution of the
 * relative speed |R_tau| / L of the parametrisation (L the meridian length):
 * d/dt ln(S/L) = c1 v_n + du/ds - <c1 v_n>.  The rule
 *     du/ds = <c1 v_n> - c1 v_n + gamma (q - <q>),   q = ln(psi L / S),
 * (<.> the arc-length mean) makes S/L relax at the rate gamma = gauge_rate to a
 * target profile psi (uniform in arc length by default, graded towards the poles
 * with gauge.grading and denser at two necks with gauge.neck_density; gauge.h), so that nodes
 * follow the shape as it elongates and a stationary shape has one parametrisation: the gauge modes
 * decay at -gamma instead of being neutral.  gamma = 0 freezes S/L instead.  A rigid translation is
 * reproduced exactly (u = U e_z . e_tau plus the unchanged gauge term), so translation is an exact
 * mode of the Jacobian.  The rates are the least-squares (here: discrete orthogonal) projection of
 * dR/dt at the nodes onto the sine/cosine basis: dP_j/dt = (1/n) sum_i (dR/dt)_rho,i sin(pi j
 * tau_i), dZ_j/dt = (1/n) sum_i (dR/dt)_z,i cos(pi j tau_i),  dZ_0/dt = (1/n) sum_i (dR/dt)_z,i.
 *
 * A workspace holds the grid, the shape-independent quadrature tables and the
 * last shape's geometry and single-layer matrix (reused if the same shape comes
 * again, e.g. at another strain rate).  A workspace is used by one thread at a
 * time; separate workspaces share nothing. */
#ifndef VESIFLOW_VELOCITY_H
#define VESIFLOW_VELOCITY_H

#include "vesiflow/export.h"
#include "vesiflow/gauge.h"
#include "vesiflow/geometry.h"
#include "vesiflow/grid.h"
#include "vesiflow/quadrature.h"
#include "vesiflow/shape.h"
#include "vesiflow/tension.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vf_velocity_workspace {
  int n;       /* nodes */
  int n_sigma; /* Ns: tension modes k = 0..Ns */
  /* Adaptive gauge (see vf_velocity_evaluate): the relative speed S/L of the
   * parametrisation relaxes at rate gauge_rate towards the target profile
   * psi(tau) of `gauge` (gauge.h): proportional to 1 - grading cos^2(pi tau) (grading 0:
   * uniform in arc length; towards 1: nodes crowd at the poles, for tubes with bulbous
   * ends), with the node density raised by neck_density at neck_position and
   * 1 - neck_position over neck_width in tau (the necks of a tube with end bulbs), or
   * the local profile measured on a shape.  gauge_rate = 0 freezes the distribution
   * instead.  Defaults: 1 and vf_gauge_profile_graded(0) (uniform). */
  double gauge_rate;
  vf_gauge_profile gauge;
  /* Pulling force (length-constrained states, pulling.h): an external force
   * density per unit membrane area
   *   f_pull = pull_force (z / pull_scale)^pull_power n       (kappa / a^3 for pull_force)
   * with p = pull_power even (2..64), z measured from z = 0 (the centre of an
   * up-down symmetric shape, whose net force then vanishes: int f_pull dS =
   * pull_force int_V d/dz (z/l)^p dV e_z = 0) and n the outward normal, added to the
   * bending force before the single layer and the tension solve, so that the
   * membrane stays inextensible under it.  It is outward at both ends and
   * concentrated on the outer 1/p or so of the length on each side (relative
   * weight 0.17 at |z| = 0.8 L, 4e-3 at |z| = L/2 for p = 8), so near the poles
   * it is nearly axial; pull_force > 0 extends.  A normal force density that
   * is the variational derivative of a shape functional is the only kind whose
   * work is an exact differential (a tangential or axial density at fixed
   * parameter tau works also on the reparametrisation): here
   *   int f_pull . dR dS = pull_force dLambda,  Lambda = int_V (z / pull_scale)^p dV,
   * so the pulling work along a path of constrained states is exact.
   * Defaults: pull_force 0 (the evaluation is then unchanged), pull_power 8,
   * pull_scale 1.
   * An odd p (3..63) selects the asymmetry density instead (general shapes,
   * pulling.h): f_pull = pull_force ((zeta/l)^p - c zeta/l) n, zeta = z - z_c
   * from the volume centroid z_c, c = p int_V (zeta/l)^(p-1) dV / V, the
   * variation of Lambda = int_V (zeta/l)^p dV including the centroid's own
   * (translation invariant, no net force); it pushes one end out and the other
   * in. */
  double pull_force;
  int pull_power;
  double pull_scale;
  /* The factor of the bending force kappa (...) n in the membrane's force density (default
   * 1).  0 leaves it out: the membrane then moves under the tension alone, which still keeps
   * it inextensible, and the flow is that of the tension's force (the paper shows the flow
   * around its prepared v = 0.77 state so).  Evaluation, force density and Jacobian alike. */
  double bending;
  vf_grid grid;
  vf_quadrature quad;
  double *d_even;                   /* n x n: node values of an even field -> d/dtau at nodes */
  double *d_odd;                    /* n x n: the same for an odd field (sine series) */
  double *d_fold_odd, *d_fold_even; /* h x h, h = (n + 1) / 2: both folded for fields of
                                     * the symmetric subspace (rho even, z odd about the
                                     * equator), onto the upper half of the nodes */
  /* cache of the last shape */
  int have_shape;
  vf_shape shape;
  vf_geometry geo;
  double *A;                 /* 2n x 2n single-layer matrix of `shape`; in the symmetric subspace
                              * (shape.symmetric) the folded 2h x 2h one (quadrature.h) */
  vf_tension_factor tension; /* the last evaluation's tension QR (its Jacobian reuses it) */
  double *scratch;           /* per-call scratch */
  double *gauge_integral;    /* n x n: node values of g -> of int_0^tau g dtau (the gauge) */
} vf_velocity_workspace;

typedef struct vf_velocity_result {
  int n, n_sigma;
  double *v_rho, *v_z; /* membrane velocity at the nodes */
  double *v_n;         /* v . n */
  double *u_t;         /* tangential gauge velocity of the nodes */
  double *sigma;       /* tension at the nodes */
  double *sigma_coef;  /* sigma_k, k = 0..Ns */
  double sigma0;       /* tension where the meridian crosses the mid-plane between the poles */
  double max_vn;       /* max |v.n| over the nodes */
  double div_rms;      /* rms of div_s v over the nodes (inextensibility residual) */
  vf_tension_info tension;
  vf_shape rate; /* d(coefficients)/dt: rate.rho[j] = dP_j/dt, rate.z[j] = dZ_j/dt */
} vf_velocity_result;

/* A workspace for n nodes (8 <= n <= VF_MAX_NODES) and tension modes
 * k = 0..n_sigma (n_sigma = 0 picks n - 1; n_sigma < n).  With n_sigma = n - 1
 * the tension has as many modes as the node fields and the least-squares
 * problem is square (collocation of div_s v = 0); its condition number stays
 * near 10 n (measured: 620 at n = 64, 1340 at n = 128 for a v = 0.6 spheroid),
 * while n_sigma = n/2 leaves an inextensibility residual of O(1) on shapes with
 * sharp tips (the tension varies there on the node scale). */
VF_EXPORT int vf_velocity_workspace_alloc(vf_velocity_workspace *ws, int n, int n_sigma);
VF_EXPORT void vf_velocity_workspace_free(vf_velocity_workspace *ws);

VF_EXPORT int vf_velocity_result_alloc(vf_velocity_result *res, int n, int n_sigma);
VF_EXPORT void vf_velocity_result_free(vf_velocity_result *res);

/* The membrane velocity of `shape` in extensional flow of strain `rate`.
 * `result` must be allocated for the workspace's n and n_sigma.  Fails with the
 * geometry's status for invalid shapes, VF_EINVAL if N >= n. */
VF_EXPORT int vf_velocity_evaluate(vf_velocity_workspace *ws, const vf_shape *shape, double rate,
                                   vf_velocity_result *result);

/* The force density of the evaluation that produced `result` on `ws` (whose
 * cached shape must still be that evaluation's): the force per unit area that
 * the membrane exerts on the fluid, f = f_kappa n + grad_s sigma - sigma H n
 * (+ the pulling force), at the nodes, f[i] = f_rho, f[n + i] = f_z (2n).  The
 * membrane velocity is v_ext + A f with the workspace's single-layer matrix A;
 * the flow field (field.h) integrates the same f off the membrane.  VF_EINVAL
 * if the workspace holds no shape or the sizes differ. */
VF_EXPORT int vf_velocity_force_density(const vf_velocity_workspace *ws,
                                        const vf_velocity_result *result, double *f);

/* The Jacobian of the coefficient rates: jac[r count + c] = d rate_r / d x_c for
 * the `count` coefficients x_c = P_j (component[c] = 0, harmonic[c] = j >= 1) or
 * Z_j (component 1, j >= 0), rows in the same order (odd j only for a shape of the
 * symmetric subspace, VF_EINVAL otherwise); `result` receives the
 * evaluation at `shape`.  The linearisation of vf_velocity_evaluate, term by term:
 *  - the single layer's shape derivative at the fixed node force (quadrature.h:
 *    vf_quadrature_shape_derivative), plus the single layer of the force's
 *    change (bending and pulling force, tension force at fixed node values of
 *    sigma and sigma_tau, arc-length weight);
 *  - the tension's response from the same least-squares matrix (one QR for all
 *    columns, vf_tension_lsq_many): Gm dsigma = -d(div_s v)|_sigma;
 *  - the tangent of the gauge and of the projection on the Fourier basis.
 * The node geometry's derivatives (|R_tau|, n, e_tau, c1, H, f_kappa, div_s at
 * fixed v) come from fourth-order central differences of vf_geometry_compute,
 * which is O(n N) per call, so no new O(n^2) evaluation enters.  Checked against
 * central differences of the whole evaluation in tests/test_jacobian_analytic.
 * The evaluation is affine in the gauge rate gamma (velocity.h): jac_gauge
 * (count x count) and rate_gauge (count), each may be NULL, receive d jac/d gamma
 * and d rate/d gamma, so that the Jacobian and the rates at another gauge rate
 * cost no new evaluation (the spectra compare two gauges). */
VF_EXPORT int vf_velocity_jacobian(vf_velocity_workspace *ws, const vf_shape *shape, double rate,
                                   int count, const int *component, const int *harmonic,
                                   vf_velocity_result *result, double *jac, double *jac_gauge,
                                   double *rate_gauge);

/* The layers above take this Jacobian through the provider vf_flow_jacobian
 * (flow.h), in the packing of vf_dynamics_pack (dynamics.h). */

#ifdef __cplusplus
}
#endif
#endif
