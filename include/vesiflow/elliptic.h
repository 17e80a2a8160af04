/* vesiflow: complete elliptic integrals of the first and second kind.
 *
 * Parameter convention: m = k^2 (NOT the modulus k that GSL's
 * gsl_sf_ellint_Kcomp takes), m1 = 1 - m the complementary parameter:
 *   K(m) = int_0^{pi/2} dphi / sqrt(1 - m sin^2 phi),
 *   E(m) = int_0^{pi/2} sqrt(1 - m sin^2 phi) dphi.
 *
 * Logarithmic split at m -> 1 (Abramowitz & Stegun 17.3.34 and 17.3.36):
 *   K(m) = K_reg(m1) - K_log(m1) ln(m1),  K_log(m1) = K(m1)/pi,
 *   E(m) = E_reg(m1) - E_log(m1) ln(m1),  E_log(m1) = (K(m1) - E(m1))/pi,
 * with K_reg, E_reg, K_log, E_log analytic at m1 = 0 (power series in m1).
 * The ring Stokeslet's only singularity is this ln(m1) (m1 ~ squared distance
 * between field point and ring), so singular quadrature works from this split.
 *
 * K_log = K(m1)/pi is itself log-singular at m1 = 1 (the symmetry axis).  The
 * "truncated" split replaces K_log and E_log by their power series cut after
 * VF_SPLIT_TERMS terms (polynomials, analytic for all m1) and defines the
 * regular parts by K_reg = K + K_log ln(m1); for m1 <= 0.2 the truncated and
 * exact splits agree to round-off (the neglected terms are below 1e-17), and
 * near m1 = 0 the truncated regular parts differ from analytic ones only by
 * O(m1^24 ln m1).  The singular quadrature uses the truncated split.
 *
 * All functions are pure, thread-safe and accurate to a few ulp relative over
 * the whole range (tested against GSL), including m1 down to 1e-300. */
#ifndef VESIFLOW_ELLIPTIC_H
#define VESIFLOW_ELLIPTIC_H

#include "vesiflow/export.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VF_SPLIT_TERMS 24

/* K(m) and E(m) for m in [0, 1) (either output may be NULL).  The
 * complementary parameter m1 = 1 - m is taken as a separate argument so that
 * values of 1 - m below the spacing of doubles near 1 are representable:
 * vf_elliptic_ke_complementary(m1, ...) evaluates at m = 1 - m1, m1 in (0, 1]. */
VF_EXPORT int vf_elliptic_ke(double m, double *K, double *E);
VF_EXPORT int vf_elliptic_ke_complementary(double m1, double *K, double *E);

/* The exact log split at complementary parameter m1 in (0, 1). */
VF_EXPORT int vf_elliptic_ke_split(double m1, double *K_reg, double *K_log, double *E_reg,
                                   double *E_log);

/* The truncated log split (polynomial log coefficients), m1 in (0, 1]. */
VF_EXPORT int vf_elliptic_ke_split_truncated(double m1, double *K_reg, double *K_log, double *E_reg,
                                             double *E_log);

#ifdef __cplusplus
}
#endif
#endif
