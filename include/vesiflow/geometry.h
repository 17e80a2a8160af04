/* vesiflow: geometry of an axisymmetric shape on a node grid (paper appendix A).
 *
 * With S = |R_tau| and the outward normal n = (-Z_tau, P_tau)/S:
 *   c1 = (Z_tau P_tautau - P_tau Z_tautau)/S^3          (meridional curvature)
 *   c2 = -Z_tau/(P S)                                   (azimuthal curvature)
 *   H = c1 + c2 (= 2/R on a sphere), K = c1 c2,
 *   Lap_s H = (1/(P S)) d/dtau (P H_tau / S),
 *   f_kappa = kappa n (H^3/2 - 2 H K + Lap_s H)         (paper eq. force_hel),
 * with kappa = 1.  f_kappa is the force density the membrane exerts on the fluid,
 * so that for any perturbation dR, dE = - int f_kappa . dR dS.
 *
 * Poles: the 0/0 in c2 and in the P_tau H_tau / P term of Lap_s H is removed
 * analytically.  P and Z_tau are sine series, so P/sin(theta) and Z_tau/sin(theta)
 * are sums of Chebyshev polynomials U_{j-1}(cos theta), evaluated without
 * cancellation at any tau including the poles (where U_{j-1}(+-1) = (+-1)^{j-1} j);
 * the same holds for H_tau/sin(theta) from the cosine series of H. */
#ifndef VESIFLOW_GEOMETRY_H
#define VESIFLOW_GEOMETRY_H

#include "vesiflow/export.h"
#include "vesiflow/grid.h"
#include "vesiflow/shape.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vf_geometry {
  int n;
  double *rho, *z, *rho_tau, *z_tau;
  double *speed;                 /* S = |R_tau| */
  double *normal_rho, *normal_z; /* outward unit normal */
  double *c1, *c2;               /* principal curvatures */
  double *mean_curvature;        /* H = c1 + c2 */
  double *gaussian_curvature;    /* K = c1 c2 */
  double *mean_curvature_s;      /* dH/ds (arc length s increases with tau) */
  double *laplacian_h;           /* Laplace-Beltrami of H */
  double *bending_force;         /* f_kappa . n (the force is normal), kappa = 1 */
  double *surface_weight;        /* dS_i = 2 pi P S weight_i: int f dS ~= sum f_i dS_i */
  double area, volume, energy;   /* energy E = (1/2) int H^2 dS (kappa = 1) */
  double reduced_volume;         /* V / ((4/3) pi (A/(4 pi))^{3/2}) */
  double e;                      /* E / (8 pi) */
} vf_geometry;

VF_EXPORT int vf_geometry_alloc(vf_geometry *geometry, int n);
VF_EXPORT void vf_geometry_free(vf_geometry *geometry);

/* A grid of n nodes (vf_grid_alloc) and a geometry allocated for it: both or,
 * on failure, neither.  Released by vf_geometry_free and vf_grid_free. */
VF_EXPORT int vf_geometry_grid_alloc(vf_grid *grid, vf_geometry *geometry, int n);

/* All node quantities and totals of `shape` on `grid`.  `geometry` must be
 * allocated for grid->n nodes.  Fails with VF_EBADSHAPE if rho <= 0 at a node
 * or S = 0, and with VF_ENONFINITE on non-finite input. */
VF_EXPORT int vf_geometry_compute(const vf_shape *shape, const vf_grid *grid,
                                  vf_geometry *geometry);

/* The same from a curve already evaluated at the grid's nodes to order 2
 * (vf_shape_eval at grid->tau): for callers that perturb the curve directly. */
VF_EXPORT int vf_geometry_from_curve(const vf_shape_curve *curve, const vf_grid *grid,
                                     vf_geometry *geometry);

/* The arc length from the upper pole, s(tau) = int_0^tau S dtau', at the m points tau[i]
 * in [0, 1] (poles included), from the speed S of `geometry` computed on `grid`.  S is even
 * in tau: its cosine series on the nodes, S = sum_k a_k cos(k pi tau), integrates term by
 * term to s = a_0 tau + sum_{k>=1} a_k sin(k pi tau) / (k pi), so that s(1) = a_0, the node
 * mean of S: the meridian length of the gauge (velocity.h). */
VF_EXPORT int vf_geometry_arc_length(const vf_grid *grid, const vf_geometry *geometry,
                                     const double *tau, int m, double *s);

/* Principal curvatures at one point tau in [0, 1], poles included. */
VF_EXPORT int vf_geometry_curvatures_at(const vf_shape *shape, double tau, double *c1, double *c2);

/* The default node count for a shape with N harmonics (4N, at least 64). */
VF_EXPORT int vf_geometry_default_nodes(int n_harmonics);

typedef struct vf_observables {
  double area, volume, reduced_volume;
  double energy, e;
  double half_length;    /* L: half the extent of the shape along z */
  double central_radius; /* R: radius where the meridian crosses the mid-plane (outermost) */
  double max_radius;     /* Rmax */
  double asymmetry;      /* skewness of the volume distribution along z (0 if up-down symmetric) */
  double z_centroid;     /* volume centroid */
  double z_max, z_min;
  int n_harmonics, n_nodes;
} vf_observables;

/* Observables of docs/design.md section 3 computed on a grid of n_nodes (0: default). */
VF_EXPORT int vf_geometry_observables(const vf_shape *shape, int n_nodes, vf_observables *obs);

/* The largest distance of the meridian from the prolate spheroid with the same
 * volume and reduced volume (aligned with z, centred at the volume centroid),
 * over n_nodes Fejer nodes and the poles (0: the default count), relative to
 * a = (3V/(4 pi))^(1/3).  Stationary shapes of v > v_c tend to this spheroid as
 * the strain rate grows (Narsimhan et al. 2014; the paper's appendix C). */
VF_EXPORT int vf_geometry_spheroid_distance(const vf_shape *shape, int n_nodes, double *distance);

/* The bulbs and necks of a meridian: the local maxima and the interior local minima of
 * rho along it from the upper pole (tau = 0) to the lower (tau = 1), or to the mid-plane
 * (tau = 1/2) for an up-down symmetric shape, in order, each with its tau, rho and z.
 * Located on 16 (N + 8) points and refined by golden-section search in tau to 1e-12.
 * A neck is a minimum between two bulbs; the pole's rho = 0 is not one.  At most `cap`
 * of each are stored; *n_bulbs and *n_necks count them all. */
typedef struct vf_meridian_extremum {
  double tau, rho, z;
} vf_meridian_extremum;
VF_EXPORT int vf_geometry_bulbs_and_necks(const vf_shape *shape, vf_meridian_extremum *bulbs,
                                          int *n_bulbs, vf_meridian_extremum *necks, int *n_necks,
                                          int cap);

/* Shift Z_0 so that the volume centroid is at z = 0. */
VF_EXPORT int vf_geometry_centre(vf_shape *shape);

#ifdef __cplusplus
}
#endif
#endif
