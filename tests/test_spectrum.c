/* Spectra against independent results:
 *  1. Quasi-spherical limit.  A vesicle close to a sphere of radius a relaxes
 *     in its axisymmetric mode l (Y_l0) at the small-deformation rate
 *       lambda_l = -(kappa / (eta a^3)) (l - 1)(l + 2) l (l + 1) [l(l + 1) + sigma_bar]
 *                  / ((2l + 1)(2l^2 + 2l - 1))
 *     for equal inner and outer viscosities (Milner and Safran, Phys. Rev. A 36,
 *     4371 (1987); Seifert, Eur. Phys. J. B 8, 405 (1999), eq. 31 with viscosity
 *     ratio 1), sigma_bar = sigma a^2 / kappa.  At fixed excess area the l = 2
 *     amplitude is finite, which requires l = 2 to be marginal: sigma_bar -> -6.
 *     The l = 2 mode itself changes the area and is not a mode here.  Deviations of
 *     the prolate equilibrium from the sphere are O(sqrt(1 - v)), so the spectrum at
 *     v = 0.999 and 0.9999, extrapolated linearly in sqrt(1 - v), must give the
 *     formula (l = 3, 5: antisymmetric; l = 4, 6: symmetric).
 *  2. Invariance: the spectrum of a stationary state in flow does not change when
 *     N grows by 50 % (a resolution change) nor with the gauge relaxation rate. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <math.h>
#include <stdlib.h>

static double quasi_spherical_rate(int l) {
  const double L = l * (l + 1.0);
  return -(l - 1.0) * (l + 2.0) * L * (L - 6.0) / ((2.0 * l + 1.0) * (2.0 * L - 1.0));
}

/* The leading `count` shape modes of one parity, scaled by time_unit, with the
 * gauge-dependent modes removed by comparison with a second provider `compare`
 * (another gauge rate), as the workbench does. */
static int shape_modes(vf_flow *flow, vf_flow *compare, const vf_shape *shape, double rate,
                       int parity, double *lambda, int count, double time_unit) {
  vf_spectrum *sp = malloc(sizeof *sp);
  vf_spectrum_options o;
  vf_spectrum_options_default(&o);
  o.jacobian = vf_flow_jacobian;
  o.parity = parity;
  o.gauge_rate = flow->gauge_rate;
  o.compare_ctx = compare;
  o.compare_gauge_rate = compare->gauge_rate;
  vf_shape g = *shape;
  g.symmetric = parity == VF_PARITY_SYM;
  int st = vf_spectrum_compute(vf_flow_velocity, flow, &g, rate, &o, sp);
  int k = 0;
  for (int i = 0; !st && i < sp->count && k < count; ++i)
    if (sp->modes[i].kind == VF_MODE_SHAPE) lambda[k++] = sp->modes[i].re * time_unit;
  free(sp);
  return st ? st : (k == count ? VF_OK : VF_EDOMAIN);
}

int main(void) {
  gsl_set_error_handler_off();
  vf_flow flow, compare;
  vf_flow_alloc(&flow, 0);
  vf_flow_alloc(&compare, 0);
  compare.gauge_rate = 2.5;

  /* 1. quasi-spherical limit */
  const double vs[2] = {0.999, 0.9999};
  double sym[2][2], asym[2][2];
  vf_equilibrium eq;
  for (int k = 0; k < 2; ++k) {
    int st = vf_equilibrium_solve(vs[k], VF_BRANCH_PROLATE, NULL, k ? &eq : NULL, &eq);
    vf_observables ob;
    if (!st) st = vf_geometry_observables(&eq.shape, 0, &ob);
    const double a = cbrt(3.0 * ob.volume / (4.0 * M_PI));
    if (!st)
      st = shape_modes(&flow, &compare, &eq.shape, 0.0, VF_PARITY_ASYM, asym[k], 2, a * a * a);
    if (!st) st = shape_modes(&flow, &compare, &eq.shape, 0.0, VF_PARITY_SYM, sym[k], 2, a * a * a);
    tap_ok(st == VF_OK, "v=%g: equilibrium (N=%d) and its spectrum", vs[k], eq.n_harmonics);
    printf("# v=%g: l=3 %.6f l=4 %.6f l=5 %.6f l=6 %.6f (kappa/(eta a^3))\n", vs[k], asym[k][0],
           sym[k][0], asym[k][1], sym[k][1]);
  }
  const double x0 = sqrt(1.0 - vs[0]), x1 = sqrt(1.0 - vs[1]);
  for (int l = 3; l <= 6; ++l) {
    const double *m0 = l % 2 ? asym[0] : sym[0], *m1 = l % 2 ? asym[1] : sym[1];
    const int q = (l - 3) / 2;
    const double exact = quasi_spherical_rate(l);
    const double extrapolated = m1[q] - (m0[q] - m1[q]) * x1 / (x0 - x1);
    const double e0 = fabs(m0[q] / exact - 1.0), e1 = fabs(m1[q] / exact - 1.0);
    const double ee = fabs(extrapolated / exact - 1.0);
    tap_ok(e1 < 0.6 * e0 && e1 < 0.03,
           "l=%d: deviation from the quasi-spherical rate falls towards v=1: %.3g -> %.3g", l, e0,
           e1);
    tap_ok(ee < 3e-3, "l=%d: extrapolated to v=1 %.5f against %.5f (rel. %.2g)", l, extrapolated,
           exact, ee);
  }

  /* 2. invariance under N and the gauge at a stationary state in flow */
  int st = vf_equilibrium_solve(0.9, VF_BRANCH_PROLATE, NULL, NULL, &eq);
  const double rate = 1.5;
  vf_shape s = eq.shape;
  vf_shape_resample(&s, 24);
  vf_stationary_options so;
  vf_stationary_options_default(&so);
  so.jacobian = vf_flow_jacobian;
  vf_stationary_report rep;
  if (!st) st = vf_stationary_solve(vf_flow_velocity, &flow, &s, rate, &so, &rep);
  tap_ok(st == VF_OK, "stationary state v=0.9 rate=%g at N=24", rate);
  vf_shape s36 = s;
  vf_shape_resample(&s36, 36);
  if (!st) st = vf_stationary_solve(vf_flow_velocity, &flow, &s36, rate, &so, &rep);
  double a24[3], a36[3], ag[3];
  if (!st) st = shape_modes(&flow, &compare, &s, rate, VF_PARITY_SYM, a24, 3, 1.0);
  if (!st) st = shape_modes(&flow, &compare, &s36, rate, VF_PARITY_SYM, a36, 3, 1.0);
  /* another gauge rule altogether: rates 3 and 1.7, nodes graded towards the poles */
  vf_flow other, other_compare;
  vf_flow_alloc(&other, 0);
  vf_flow_alloc(&other_compare, 0);
  other.gauge_rate = 3.0;
  other_compare.gauge_rate = 1.7;
  other.gauge.grading = other_compare.gauge.grading = 0.5;
  vf_shape sg = s; /* the same shape in the graded parametrisation: stationary again */
  if (!st) st = vf_stationary_solve(vf_flow_velocity, &other, &sg, rate, &so, &rep);
  if (!st) st = shape_modes(&other, &other_compare, &sg, rate, VF_PARITY_SYM, ag, 3, 1.0);
  tap_ok(st == VF_OK, "spectra at N=24, N=36 and with another gauge rule");
  double dn = 0.0, dg = 0.0;
  for (int k = 0; k < 3; ++k) {
    dn = fmax(dn, fabs(a36[k] - a24[k]) / fmax(1.0, fabs(a24[k])));
    dg = fmax(dg, fabs(ag[k] - a24[k]) / fmax(1.0, fabs(a24[k])));
  }
  printf("# leading symmetric rates N=24: %.10f %.10f %.10f\n", a24[0], a24[1], a24[2]);
  printf("# N=36: %.10f %.10f %.10f; gauge 3: %.10f %.10f %.10f\n", a36[0], a36[1], a36[2], ag[0],
         ag[1], ag[2]);
  tap_ok(dn < 1e-6, "leading 3 symmetric growth rates unchanged from N=24 to N=36: %.2g", dn);
  tap_ok(dg < 1e-6, "and unchanged under another gauge rule (rates 3, 1.7, grading 0.5): %.2g", dg);
  vf_flow_free(&other);
  vf_flow_free(&other_compare);
  vf_flow_free(&compare);
  vf_flow_free(&flow);
  return tap_done();
}
