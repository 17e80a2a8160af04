/* vesiflow: inline kernels of the complete elliptic integrals, shared by
 * elliptic.c and the ring Stokeslet (private to the library). */
#ifndef VESIFLOW_ELLIPTIC_IMPL_H
#define VESIFLOW_ELLIPTIC_IMPL_H

#include "vesiflow/elliptic.h"

#include <math.h>

/* Power-series coefficients in m1 of the log split (A&S 17.3.34, 17.3.36):
 *   K = sum_n a_n^2 m1^n [ln 4 - d_n] - ln(m1) sum_n (a_n^2/2) m1^n,
 *   E = 1 + sum_{n>=1} a_{n-1} a_n m1^n [ln 4 - d_{n-1} - 1/((2n-1) 2n)]
 *       - ln(m1) sum_{n>=1} (a_{n-1} a_n / 2) m1^n,
 * a_n = (1/2)_n / n!, d_n = 2 sum_{j<=n} [1/(2j-1) - 1/(2j)], computed in
 * 40-digit arithmetic. */
static const double k_reg_coef[VF_SPLIT_TERMS] = {
    1.38629436111989061883,    9.65735902799726547086e-2, 3.08851445324846182736e-2,
    1.49376003697809849122e-2, 8.76631219717606657342e-3, 5.75488768440011392447e-3,
    4.06465854999397593653e-3, 3.02254655034407634961e-3, 2.33515717034808470135e-3,
    1.85807027345618328412e-3, 1.51351157371957923637e-3, 1.2565911382975057151e-3,
    1.05992970678545180399e-3, 9.06059624492736402255e-4, 7.83411844443317346335e-4,
    6.84077887675687598693e-4, 6.02503193435171628418e-4, 5.34693880843831635454e-4,
    4.77718694887938616343e-4, 4.29386969683619284206e-4, 3.88034950473175038847e-4,
    3.52380725752378279202e-4, 3.21423701716405715532e-4, 2.94373648535402581118e-4};
static const double k_log_coef[VF_SPLIT_TERMS] = {5.0e-1,
                                                  1.25e-1,
                                                  7.03125e-2,
                                                  4.8828125e-2,
                                                  3.7384033203125e-2,
                                                  3.028106689453125e-2,
                                                  2.5444507598876953125e-2,
                                                  2.19393968582153320313e-2,
                                                  1.92826730199158191681e-2,
                                                  1.71996682183817028999e-2,
                                                  1.55227005670894868672e-2,
                                                  1.4143617665467900224e-2,
                                                  1.29895377517925680877e-2,
                                                  1.20095578326484542231e-2,
                                                  1.11670505867356162355e-2,
                                                  1.04349883816051702823e-2,
                                                  9.79299202609625843875e-3,
                                                  9.2254051180093645673e-3,
                                                  8.72000097959990092202e-3,
                                                  8.26709234146278695446e-3,
                                                  7.85890465710306184859e-3,
                                                  7.48912626337315587725e-3,
                                                  7.1525797835624820336e-3,
                                                  6.84497829003498398773e-3};
static const double e_reg_coef[VF_SPLIT_TERMS] = {1.0,
                                                  4.43147180559945309417e-1,
                                                  5.68051927099794910315e-2,
                                                  2.18313704437371818947e-2,
                                                  1.15445214173083617982e-2,
                                                  7.14200031339595991608e-3,
                                                  4.85474333716494818076e-3,
                                                  3.51468796378137609285e-3,
                                                  2.66223585299276429627e-3,
                                                  2.08639737063790827246e-3,
                                                  1.67916841869146560542e-3,
                                                  1.38057220232286494518e-3,
                                                  1.15512339064112387897e-3,
                                                  9.8073259453692091186e-4,
                                                  8.4306372506532118834e-4,
                                                  7.32482448324683176489e-4,
                                                  6.42319617002999763026e-4,
                                                  5.67839618496600389453e-4,
                                                  5.05604536749389761989e-4,
                                                  4.53069586601968069761e-4,
                                                  4.08318430014700318408e-4,
                                                  3.69885700340476923581e-4,
                                                  3.36635372209066834966e-4,
                                                  3.07675757554742375748e-4};
static const double e_log_coef[VF_SPLIT_TERMS] = {0.0,
                                                  2.5e-1,
                                                  9.375e-2,
                                                  5.859375e-2,
                                                  4.2724609375e-2,
                                                  3.36456298828125e-2,
                                                  2.77576446533203125e-2,
                                                  2.36270427703857421875e-2,
                                                  2.05681845545768737793e-2,
                                                  1.82114134076982736588e-2,
                                                  1.63396848074626177549e-2,
                                                  1.48171232685854192823e-2,
                                                  1.3554300262740071048e-2,
                                                  1.2489940145954392392e-2,
                                                  1.15806450529110094294e-2,
                                                  1.0794815567177762361e-2,
                                                  1.0108894994680008711e-2,
                                                  9.50496284885813319055e-3,
                                                  8.96914386473132666265e-3,
                                                  8.49052726961042984512e-3,
                                                  8.0604150329262172806e-3,
                                                  7.67178787955298894743e-3,
                                                  7.31891884829649324368e-3,
                                                  6.99708891870242807634e-3};

/* The four split polynomials at m1 (Horner). */
static inline void vf__split_series(double m1, double *kr, double *kl, double *er, double *el) {
  double a = k_reg_coef[VF_SPLIT_TERMS - 1], b = k_log_coef[VF_SPLIT_TERMS - 1];
  double c = e_reg_coef[VF_SPLIT_TERMS - 1], d = e_log_coef[VF_SPLIT_TERMS - 1];
  for (int n = VF_SPLIT_TERMS - 2; n >= 0; --n) {
    a = a * m1 + k_reg_coef[n];
    b = b * m1 + k_log_coef[n];
    c = c * m1 + e_reg_coef[n];
    d = d * m1 + e_log_coef[n];
  }
  *kr = a;
  *kl = b;
  *er = c;
  *el = d;
}

/* Below this m1 the series are used: the first neglected term is < 1e-17. */
#define VF__SERIES_M1 0.2

/* K and E at parameter m with complement m1 = 1 - m (both given, so that
 * tiny m1 are exact).  AGM (A&S 17.6) for m1 > 0.2: K = pi / (2 AGM(1, sqrt(m1))),
 * E = K (1 - sum_n 2^(n-1) c_n^2), c_0^2 = m; the log series otherwise. */
static inline void vf__ke(double m, double m1, double *K, double *E) {
  if (m1 > VF__SERIES_M1) {
    double a = 1.0, b = sqrt(m1), p = 0.5, s = 0.5 * m;
    for (int it = 0; it < 10; ++it) {
      const double c = 0.5 * (a - b);
      const double an = 0.5 * (a + b);
      b = sqrt(a * b);
      a = an;
      p *= 2.0;
      s += p * c * c;
      if (c < 1e-8 * a) break; /* quadratic convergence: the next c is below 1e-16 a */
    }
    const double k = M_PI / (2.0 * a);
    *K = k;
    *E = k * (1.0 - s);
  } else {
    double kr, kl, er, el;
    vf__split_series(m1, &kr, &kl, &er, &el);
    const double l = log(m1);
    *K = kr - kl * l;
    *E = er - el * l;
  }
}

/* Truncated split (see elliptic.h); also returns K and E at m = 1 - m1. */
static inline void vf__split_truncated(double m1, double *K, double *E, double *kr, double *kl,
                                       double *er, double *el) {
  if (m1 > VF__SERIES_M1) {
    double k, e;
    vf__ke(1.0 - m1, m1, &k, &e);
    vf__split_series(m1, kr, kl, er, el);
    const double l = log(m1);
    *kr = k + *kl * l;
    *er = e + *el * l;
    *K = k;
    *E = e;
  } else {
    vf__split_series(m1, kr, kl, er, el);
    const double l = log(m1);
    *K = *kr - *kl * l;
    *E = *er - *el * l;
  }
}

#endif
