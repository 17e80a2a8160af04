/* vesiflow: complete elliptic integrals K(m), E(m) and their log split. */
#include "vesiflow/elliptic.h"
#include "elliptic_impl.h"
#include "vesiflow/status.h"

#include <math.h>

int vf_elliptic_ke_complementary(double m1, double *K, double *E) {
  if (!(m1 > 0.0 && m1 <= 1.0)) return VF_EDOMAIN;
  double k, e;
  vf__ke(1.0 - m1, m1, &k, &e);
  if (K) *K = k;
  if (E) *E = e;
  return VF_OK;
}

int vf_elliptic_ke(double m, double *K, double *E) {
  if (!(m >= 0.0 && m < 1.0)) return VF_EDOMAIN;
  double k, e;
  vf__ke(m, 1.0 - m, &k, &e);
  if (K) *K = k;
  if (E) *E = e;
  return VF_OK;
}

int vf_elliptic_ke_split(double m1, double *K_reg, double *K_log, double *E_reg, double *E_log) {
  if (!(m1 > 0.0 && m1 < 1.0)) return VF_EDOMAIN;
  double kr, kl, er, el;
  if (m1 <= VF__SERIES_M1) {
    vf__split_series(m1, &kr, &kl, &er, &el);
  } else {
    /* K_log = K(m1)/pi and E_log = (K(m1) - E(m1))/pi: the complementary integrals. */
    double k, e, kc, ec;
    vf__ke(1.0 - m1, m1, &k, &e);
    vf__ke(m1, 1.0 - m1, &kc, &ec);
    const double l = log(m1);
    kl = kc / M_PI;
    el = (kc - ec) / M_PI;
    kr = k + kl * l;
    er = e + el * l;
  }
  if (K_reg) *K_reg = kr;
  if (K_log) *K_log = kl;
  if (E_reg) *E_reg = er;
  if (E_log) *E_log = el;
  return VF_OK;
}

int vf_elliptic_ke_split_truncated(double m1, double *K_reg, double *K_log, double *E_reg,
                                   double *E_log) {
  if (!(m1 > 0.0 && m1 <= 1.0)) return VF_EDOMAIN;
  double k, e, kr, kl, er, el;
  vf__split_truncated(m1, &k, &e, &kr, &kl, &er, &el);
  if (K_reg) *K_reg = kr;
  if (K_log) *K_log = kl;
  if (E_reg) *E_reg = er;
  if (E_log) *E_log = el;
  return VF_OK;
}
