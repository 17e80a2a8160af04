/* vesiflow: least-squares power laws (the exponents of the laws near folds and of the
 * barriers) and the half-width of a fold from its two sides. */
#ifndef VESIFLOW_FIT_H
#define VESIFLOW_FIT_H

#include "vesiflow/export.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Least-squares fit of log|a - a_c| = log A + beta log x (x > 0): exponent beta,
 * its standard error, and the prefactor A.  Used for square-root laws near folds. */
VF_EXPORT int vf_fit_power_law(const double *x, const double *a, int m, double a_c, double *beta,
                               double *beta_error, double *prefactor);

/* The same with the corrections of a normal form: near a saddle-node,
 * a - a_c = +-A x^(1/2) + B x + O(x^(3/2)) on the two sides, so the plain fit is biased
 * by O(x^(1/2)) over the window.  Fits log|a - a_c| = log A + beta log x
 * + c sign(a - a_c) x^(1/2) (+ c' x when
 * there are 5 or more points) by linear least squares (GSL multifit); beta_error
 * combines the standard error of beta with its change between the two model
 * orders (the truncation error); correction = c.  Needs m >= 4 usable points. */
VF_EXPORT int vf_fit_power_law_corrected(const double *x, const double *a, int m, double a_c,
                                         double *beta, double *beta_error, double *prefactor,
                                         double *correction);

/* The same for data whose corrections are even in x, a = A x^beta (1 + c x^2 + c' x^4):
 * pair means on the two sides of a fold at equal distance x from it (the odd orders
 * cancel).  Fits log|a| = log A + beta log x + c x^2 (+ c' x^4 with 5 or more points);
 * beta_error as in vf_fit_power_law_corrected.  Needs m >= 4 usable points. */
VF_EXPORT int vf_fit_power_law_even(const double *x, const double *a, int m, double *beta,
                                    double *beta_error, double *prefactor);

/* The same for a power times a function regular in x, a = A x^beta (1 + c x + c' x^2):
 * the barrier near a saddle-node, where x = 1 - rate/rate_c unfolds the fold.  There
 * the force-extension curve is F = b (L - L_2)(L_1 - L)(1 + g (L - L_c) + ...) between
 * its roots L_1,2 = m +- s, s ~ x^(1/2), m ~ x, and its integral is (4/3) b s^3 (1 +
 * g m + ...): no half-integer orders beyond the leading x^(3/2).  Fits log|a| = log A
 * + beta log x + c x (+ c' x^2 with 5 or more points); beta_error as in
 * vf_fit_power_law_corrected.  Needs m >= 4 usable points. */
VF_EXPORT int vf_fit_power_law_regular(const double *x, const double *a, int m, double *beta,
                                       double *beta_error, double *prefactor);

/* The half-width of a fold from its two sides, which needs neither a_c nor the even term:
 * near a saddle-node a = a_c +- A x^(1/2) + B x + O(x^(3/2)) (x = 1 - rate/rate_c), so
 * W(x) = |a_paired(x) - a_other(x)| / 2 = A x^(1/2) (1 + O(x)).  Each paired point is
 * matched with the other side at its x (the quadratic x(a) through the three points of
 * that side nearest in x: x is smooth in a through a fold, a(x) is not); points outside
 * the other side's range of x are skipped.  Fits log W = log A + beta log x, then with
 * + c x; beta_error as in vf_fit_power_law_corrected.  *pairs: points used (3 needed). */
VF_EXPORT int vf_fit_fold_width(const double *x_paired, const double *a_paired, int m_paired,
                                const double *x_other, const double *a_other, int m_other,
                                double *beta, double *beta_error, double *prefactor, int *pairs);

#ifdef __cplusplus
}
#endif
#endif
