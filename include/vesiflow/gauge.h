/* vesiflow: the target profile of the tangential gauge (velocity.h): where the
 * nodes of a stationary shape sit along its meridian.
 *
 * The gauge holds the relative speed |R_tau| / L of the parametrisation at
 * psi(tau) / int_0^1 psi (L the meridian length), with
 *     1 / psi(tau) = 1 / (1 - G cos^2(pi tau)) + (f - 1) D(tau),
 *     D(tau) = sum_k sum_c sech^2((tau - c - 2 k) / w),   c = +-tau_n, 1 +- tau_n.
 * G (grading) crowds the nodes towards the poles, as for tubes with bulbous ends.
 * The second term adds f - 1 times the uniform density (f = neck_density) to the
 * node density 1/psi at tau_n and 1 - tau_n (neck_position), the two necks where a
 * tube meets its end bulbs, over a width w in tau (neck_width): where the graded
 * profile is near 1 the density is raised by the factor f.  The images at -tau_n,
 * 1 + tau_n and the shifts by 2 k (|k| <= 2; those left out contribute below 1e-12)
 * make psi even about both poles and the equator, as a profile of the even,
 * pole-regular speed must be.
 *
 * Why a bump in the density and not a dip in psi: the map from arc length to tau is
 * then analytic out to the poles of sech^2, pi w / 2 off the real axis, while a
 * dip 1 - A sech^2 puts zeros of psi (singularities of the inverse map) much closer.
 * On the v = 0.4 prolate near its fold, whose coefficients are limited by the necks
 * (they fall as exp(-0.058 j) with the pole grading alone), G = 0.5, f = 2.5,
 * w = 0.06 brings the coefficient tail to 1e-7 at j = 97 instead of j = 170.
 * f = 1 (the default) is the plain graded profile.
 *
 * The local profile (n_modes > 0; vf_gauge_profile_local) replaces both terms by a
 * profile measured on the shape, as in the method this project builds on (Shishkin
 * 2026, arXiv:2604.14926): the node density per arc length follows 1 / l(s), l the
 * local length scale, here the meridian's radius of curvature capped at 0.3 L and
 * limited to grow by at most its own distance from a smaller scale (|dl/ds| <= 1), so
 * that the nodes crowd at the necks and spread along a tube by a geometric law: the
 * harmonics a tube with end bulbs needs then grow like ln(L / r) rather than L / r.
 *     ln psi(tau) = sum_{k < n_modes} log_psi[k] cos(pi k tau)
 * is that l as a function of the new tau, its cosine coefficients tapered by
 * exp(-(k / 25)^2): the taper keeps psi analytic in a wide strip, which is what the
 * series of the reparametrised shape needs (docs/method.md, "The local profile"). */
#ifndef VESIFLOW_GAUGE_H
#define VESIFLOW_GAUGE_H

#include "vesiflow/export.h"
#include "vesiflow/shape.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VF_GAUGE_MODES 64

typedef struct vf_gauge_profile {
  double grading;       /* G in [0, 1) */
  double neck_density;  /* f in [1, 10]; 1: no neck term */
  double neck_position; /* tau_n in (0, 1/2) (unused when f = 1) */
  double neck_width;    /* w in (0, 0.2] */
  /* the local profile: 0 (default) for the graded profile with its neck term above */
  int n_modes;                    /* 0 or 1..VF_GAUGE_MODES */
  double log_psi[VF_GAUGE_MODES]; /* ln psi = sum_k log_psi[k] cos(pi k tau) */
} vf_gauge_profile;

/* Defaults of the neck term (vf_gauge_profile_graded; `set neck auto`). */
#define VF_GAUGE_NECK_DENSITY 2.5
#define VF_GAUGE_NECK_WIDTH 0.06

/* The profile with grading G and no neck term (f = 1, tau_n = 1/4, w = 0.06, n_modes 0). */
VF_EXPORT void vf_gauge_profile_graded(vf_gauge_profile *profile, double grading);

/* VF_OK if every parameter is in its range, VF_EINVAL otherwise. */
VF_EXPORT int vf_gauge_profile_check(const vf_gauge_profile *profile);

/* psi(tau), not normalised (a valid profile gives 0 < psi <= 1). */
VF_EXPORT double vf_gauge_profile_density(const vf_gauge_profile *profile, double tau);

/* Psi(t) = int_0^t psi / int_0^1 psi at the m points t[] (each in [0, 1], any order),
 * by 8-point Gauss-Legendre on 8 m + 256 equal cells (exact to round-off: the cells
 * are far smaller than the distance pi w / 2 of psi's poles from the real axis). */
VF_EXPORT int vf_gauge_cumulative(const vf_gauge_profile *profile, const double *t, int m,
                                  double *psi_cum);

/* The local profile of `shape` (above): n_modes = VF_GAUGE_MODES, grading 0, no neck
 * term; the odd modes are 0 for a shape of the symmetric subspace.  VF_EBADSHAPE for a
 * meridian without length or with a point of no curvature everywhere. */
VF_EXPORT int vf_gauge_profile_local(const vf_shape *shape, vf_gauge_profile *profile);

/* max over tau of |ln psi_a(tau) / psi_b(tau)| after each is normalised to a unit
 * integral: how far apart two profiles place the nodes (0 for the same profile). */
VF_EXPORT double vf_gauge_profile_distance(const vf_gauge_profile *a, const vf_gauge_profile *b);

/* Place the neck of `profile` (its density and width as they are) at the neck of
 * `shape`: the point of the upper half (tau_old in (0, 1/2)) where the meridian
 * curvature is largest with the sign opposite to that at the pole (the concave
 * waist between the end bulb and the tube), at arc length s_n from the top pole.
 * tau_n is then the solution of Psi(tau_n) = s_n / L for the profile with that
 * tau_n (bisection: Psi depends on tau_n).  VF_EDOMAIN if the curvature keeps the
 * pole's sign on the whole upper half (no neck).  On success *arc_length (may be
 * NULL) is s_n. */
VF_EXPORT int vf_gauge_locate_neck(const vf_shape *shape, vf_gauge_profile *profile,
                                   double *arc_length);

#ifdef __cplusplus
}
#endif
#endif
