/* Complete elliptic integrals against GSL and 360-digit references, and the
 * log split identities K = K_reg - K_log ln m1, K_log = K(m1)/pi,
 * E_log = (K(m1) - E(m1))/pi. */
#include "tap.h"
#include "vesiflow/elliptic.h"
#include "vesiflow/status.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_sf_ellint.h>

static double relerr(double a, double b) { return fabs(a - b) / fabs(b); }

int main(void) {
  gsl_set_error_handler_off();
  /* k = j / 2^20 makes m = k*k exact, so GSL (modulus k) and ours (parameter m)
   * see the same point; m1 = 1 - m goes down to about 2e-6 here. */
  double ek = 0.0, ee = 0.0, worst_m = 0.0;
  const int J = 1 << 20;
  for (int j = 0; j < J; j += 97) {
    const double k = (double)j / J, m = k * k;
    double K, E;
    if (vf_elliptic_ke(m, &K, &E) != VF_OK) {
      ek = INFINITY;
      break;
    }
    const double Kg = gsl_sf_ellint_Kcomp(k, GSL_PREC_DOUBLE);
    const double Eg = gsl_sf_ellint_Ecomp(k, GSL_PREC_DOUBLE);
    if (relerr(K, Kg) > ek) ek = relerr(K, Kg), worst_m = m;
    if (relerr(E, Eg) > ee) ee = relerr(E, Eg);
  }
  tap_ok(ek < 1.5e-15, "K(m) vs GSL over [0,1): max rel err %.3g (at m=%.6g)", ek, worst_m);
  /* GSL's Ecomp (Carlson RF, RD) is itself off by up to ~2e-15 near m = 1
   * (checked against mpmath at the worst points; ours is within 2e-16 there),
   * hence the looser bound; the 360-digit table below is the tight test. */
  tap_ok(ee < 3e-15, "E(m) vs GSL over [0,1): max rel err %.3g", ee);

  /* 360-digit references (mpmath) down to 1 - m = 1e-300. */
  static const double ref[][3] = {{1e-300, 346.77405831022674322, 1.0},
                                  {1e-200, 231.64480366052445902, 1.0},
                                  {1e-100, 116.51554901082217482, 1.0},
                                  {1e-50, 58.950921685971032719, 1.0},
                                  {1e-30, 35.925070756030575879, 1.0},
                                  {1e-20, 24.412145291060347459, 1.0000000000000000001},
                                  {1e-16, 19.806975105072256561, 1.0000000000000009653},
                                  {1e-12, 15.201804919087715174, 1.0000000000073509025},
                                  {1e-8, 10.59663475708766032, 1.0000000504831738439},
                                  {1e-4, 5.9915893405069964024, 1.0002745824306629652},
                                  {0.01, 3.6956373629898746778, 1.0159935450252239356},
                                  {0.1, 2.5780921133481731882, 1.1047747327040733261},
                                  {0.2, 2.2572053268208536551, 1.178489924327838523},
                                  {0.5, 1.8540746773013719184, 1.3506438810476755025},
                                  {0.9, 1.6124413487202193982, 1.5307576368977632025},
                                  {1.0, 1.5707963267948966192, 1.5707963267948966192}};
  double er = 0.0;
  for (size_t i = 0; i < sizeof ref / sizeof *ref; ++i) {
    double K, E;
    vf_elliptic_ke_complementary(ref[i][0], &K, &E);
    er = fmax(er, fmax(relerr(K, ref[i][1]), relerr(E, ref[i][2])));
  }
  tap_ok(er < 1e-15, "K, E vs 360-digit references, 1-m from 1e-300 to 1: max rel err %.3g", er);

  /* Split identities, exact and truncated. */
  double es = 0.0, el = 0.0, et = 0.0;
  for (int i = 1; i < 400; ++i) {
    const double m1 = i < 200 ? pow(10.0, -300.0 + 1.5 * i) : (i - 199) / 201.0;
    double kr, kl, er2, el2;
    vf_elliptic_ke_split(m1, &kr, &kl, &er2, &el2);
    double K, E;
    vf_elliptic_ke_complementary(m1, &K, &E);
    const double l = log(m1);
    es = fmax(es, fmax(relerr(kr - kl * l, K), relerr(er2 - el2 * l, E)));
    if (m1 < 1.0) {
      double Kc, Ec;
      vf_elliptic_ke(m1, &Kc, &Ec);
      el = fmax(el, relerr(kl, Kc / M_PI));
      /* K(m1) - E(m1) cancels for small m1: measure E_log against K_log's scale */
      el = fmax(el, fabs(el2 - (Kc - Ec) / M_PI) / (Kc / M_PI));
    }
    double tr, tl, ter, tel;
    vf_elliptic_ke_split_truncated(m1, &tr, &tl, &ter, &tel);
    et = fmax(et, fmax(relerr(tr - tl * l, K), relerr(ter - tel * l, E)));
    if (m1 <= 0.2) et = fmax(et, fmax(relerr(tl, kl), relerr(tr, kr)));
  }
  tap_ok(es < 2e-15, "K_reg - K_log ln m1 = K, E likewise: max rel err %.3g", es);
  tap_ok(el < 2e-15, "K_log = K(m1)/pi, E_log = (K(m1)-E(m1))/pi: max rel err %.3g", el);
  tap_ok(et < 2e-15, "truncated split reproduces K, E and the exact split below m1=0.2: %.3g", et);
  tap_ok(vf_elliptic_ke(1.0, NULL, NULL) == VF_EDOMAIN, "m = 1 is a domain error");
  tap_ok(vf_elliptic_ke(-0.1, NULL, NULL) == VF_EDOMAIN, "m < 0 is a domain error");
  return tap_done();
}
