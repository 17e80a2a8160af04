/* vesiflow: the Fourier shape of an axisymmetric vesicle (docs/design.md section 2).
 *
 * The meridian R(tau) = (P(tau), Z(tau)), tau in [0,1], in the (rho, z) half plane:
 *   P(tau) = sum_{j=1..N} P_j 2 sin(pi j tau),
 *   Z(tau) = Z_0 + sum_{j=1..N} Z_j 2 cos(pi j tau)      (paper eq. finite_series).
 * Orientation: tau = 0 is the top pole, tau = 1 the bottom pole, so that the
 * normal n = (-Z_tau, P_tau)/|R_tau| points out of the vesicle.  Up-down (z -> -z)
 * symmetric shapes have only odd j (and Z_0 = 0 when centred); `symmetric` marks
 * a shape restricted to that subspace, and every operation keeps it there.
 *
 * A vf_shape is a plain value: it owns no memory and may be copied by assignment.
 * Lengths are in the scene's internal unit (kappa = eta = 1; a = 1 by default). */
#ifndef VESIFLOW_SHAPE_H
#define VESIFLOW_SHAPE_H

#include "vesiflow/export.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VF_MAX_HARMONICS 512

typedef struct vf_shape {
  int n_harmonics;                  /* N */
  int symmetric;                    /* 1: only odd j are used (up-down symmetric subspace) */
  double rho[VF_MAX_HARMONICS + 1]; /* P_j, j = 1..N (rho[0] is unused and kept 0) */
  double z[VF_MAX_HARMONICS + 1];   /* Z_j, j = 0..N */
} vf_shape;

/* Values and tau-derivatives of P and Z at n points.  rho[k][i] is
 * d^k P/d tau^k at tau[i], for k = 0..max_order (max_order <= 4). */
typedef struct vf_shape_curve {
  int n;
  int max_order;
  double *tau;
  double *rho[5];
  double *z[5];
} vf_shape_curve;

/* An empty shape with N harmonics (all coefficients zero). */
VF_EXPORT int vf_shape_init(vf_shape *shape, int n_harmonics, int symmetric);

/* The sphere of radius `radius` centred at the origin: P_1 = Z_1 = radius/2. */
VF_EXPORT int vf_shape_sphere(vf_shape *shape, double radius, int n_harmonics);

/* The spheroid of reduced volume v in (0, 1] with volume-equivalent radius 1,
 * prolate (oblate = 0) or oblate (oblate = 1).  The axis ratio is solved from
 * the closed-form area and volume to round-off; the shape is exact with one
 * harmonic: P = a sin(pi tau), Z = c cos(pi tau).  On success *axis_ratio
 * (may be NULL) is c/a. */
VF_EXPORT int vf_shape_spheroid(vf_shape *shape, double reduced_volume, int oblate, int n_harmonics,
                                double *axis_ratio);

/* Least-squares fit of N harmonics to m sampled contour points (rho[k], z[k]) ordered
 * from the top pole to the bottom pole, parametrised by normalised chord length. */
VF_EXPORT int vf_shape_fit_contour(vf_shape *shape, const double *rho, const double *z, int m,
                                   int n_harmonics, int symmetric);

/* The same by geometric least squares: the parameter of each point on the curve is an
 * unknown too (a foot-point iteration: the linear fit at fixed parameters, then each
 * parameter moved to the nearest point of the fitted curve, until the rms distance
 * settles), so the fit does not depend on how the points are spaced along the meridian,
 * and the poles need not be among them (the series puts them on the axis).  rho >= 0
 * (VF_ENONFINITE otherwise, or for a point that is not finite).  residual: the rms
 * distance of the points from the fitted curve (may be NULL).  start: a fit of the same
 * points at another N (resampled; the geometric problem has local minima, and this
 * continues one, so that a larger N starts no worse), or NULL: the linear fit at the
 * points' chord length mapped to the graded parametrisation. */
VF_EXPORT int vf_shape_fit_points(vf_shape *shape, const double *rho, const double *z, int m,
                                  int n_harmonics, int symmetric, const vf_shape *start,
                                  double *residual);

/* Change the number of harmonics: truncation (N' < N) or zero padding (N' > N). */
VF_EXPORT int vf_shape_resample(vf_shape *shape, int n_harmonics);

/* The same curve in the parametrisation that the tangential gauge of the velocity
 * core holds stationary (velocity.h): relative speed |R_tau| / L proportional to
 * 1 - grading cos^2(pi tau), grading in [0, 1) (0: uniform in arc length).  The
 * curve is sampled at the new parameter values (arc length by Gauss-Legendre,
 * inverted by Newton) and projected on the same N harmonics, so the change of the
 * curve is of the size of its coefficient tail; a curve already within
 * VF_REPARAMETRISE_THRESHOLD of it is returned unchanged.  A stationary state is found from
 * here by Newton without having to move its nodes along the curve first. */
VF_EXPORT int vf_shape_reparametrise(vf_shape *shape, double grading);

/* The same for any target profile of the gauge (gauge.h); vf_shape_reparametrise is
 * this with the graded profile. */
struct vf_gauge_profile;
VF_EXPORT int vf_shape_reparametrise_profile(vf_shape *shape,
                                             const struct vf_gauge_profile *profile);

/* Curves whose relative speed is within this of the target are left unchanged by
 * vf_shape_reparametrise (its own output is at the level of the coefficient tail). */
#define VF_REPARAMETRISE_THRESHOLD 1e-3

/* max over tau of | |R_tau| / (L psi(tau)) - 1 |, psi = (1 - grading cos^2(pi tau)) /
 * (1 - grading/2), L the meridian length: how far the curve is from the gauge's
 * stationary parametrisation (tau at the midpoints of M = 8N + 64 equal cells, L by
 * 8-point Gauss-Legendre on each). */
VF_EXPORT int vf_shape_parametrisation_error(const vf_shape *shape, double grading, double *error);
VF_EXPORT int vf_shape_parametrisation_error_profile(const vf_shape *shape,
                                                     const struct vf_gauge_profile *profile,
                                                     double *error);

/* Scale all lengths by `factor` > 0. */
VF_EXPORT int vf_shape_scale(vf_shape *shape, double factor);

/* Evaluate P, Z and their derivatives up to max_order at the n points tau[].
 * `curve` must have been allocated with vf_shape_curve_alloc for at least n points. */
VF_EXPORT int vf_shape_eval(const vf_shape *shape, const double *tau, int n, int max_order,
                            vf_shape_curve *curve);

/* P(tau) and Z(tau) and their first derivatives at one point. */
VF_EXPORT int vf_shape_point(const vf_shape *shape, double tau, double *rho, double *z,
                             double *rho_tau, double *z_tau);

/* 1 if every coefficient is finite. */
VF_EXPORT int vf_shape_is_finite(const vf_shape *shape);

VF_EXPORT int vf_shape_curve_alloc(vf_shape_curve *curve, int n);
VF_EXPORT void vf_shape_curve_free(vf_shape_curve *curve);

#ifdef __cplusplus
}
#endif
#endif
