/* Stiffness on the vesicle itself (tests/stability_probe.h): the largest stable
 * step of the explicit Dormand-Prince method falls like N^-3 (bending: growth
 * rates ~ k^3), while Radau IIA and the linearly implicit scheme stay stable at
 * h = 1 (eta a^3/kappa, thousands of times the explicit limit).  The same probe at
 * N = 12 ... 48 makes the stability chart of docs/validation.md (scripts/plot-integrators):
 * slope -3.28 there. */
#include "stability_probe.h"
#include "tap.h"

#include <gsl/gsl_errno.h>

int main(void) {
  gsl_set_error_handler_off();
  vf_equilibrium eq;
  int st = vf_equilibrium_solve(0.9, VF_BRANCH_PROLATE, NULL, NULL, &eq);
  tap_ok(st == VF_OK, "v = 0.9 equilibrium");
  static const int Ns[] = {12, 24};
  double h[2] = {0, 0};
  int implicit_stable[2] = {1, 1};
  for (int k = 0; k < 2; ++k) {
    stability_probe p;
    st = stability_probe_init(&p, &eq.shape, Ns[k]);
    tap_ok(st == VF_OK, "stationary at N = %d, perturbed by 1e-7", Ns[k]);
    /* 10 bisections on [1e-4, 1]: h to 1.0 % */
    h[k] = stability_probe_largest_step(&p, VF_METHOD_DOPRI5, 1e-4, 1.0, 10);
    /* just below and just above the limit: stable, then not */
    tap_ok(stability_probe_stable(&p, VF_METHOD_DOPRI5, 0.97 * h[k]) &&
               !stability_probe_stable(&p, VF_METHOD_DOPRI5, 1.1 * h[k]),
           "N = %d: Dormand-Prince stable at 0.97 h_max, unstable at 1.1 h_max (h_max = %.4g)",
           Ns[k], h[k]);
    implicit_stable[k] = stability_probe_stable(&p, VF_METHOD_RADAU5, 1.0) &&
                         stability_probe_stable(&p, VF_METHOD_SEMI_IMPLICIT, 1.0);
    tap_ok(implicit_stable[k], "N = %d: Radau IIA and the linearly implicit scheme stable at h = 1",
           Ns[k]);
    stability_probe_free(&p);
  }
  const double slope = log(h[1] / h[0]) / log((double)Ns[1] / Ns[0]);
  tap_ok(slope < -2.7 && slope > -3.7,
         "explicit h_max ~ N^%.2f between N = 12 and 24 (bending: -3; -3.28 over 12..48)", slope);
  tap_ok(implicit_stable[1] && 1.0 / h[1] > 100.0,
         "implicit step 1 is %.0f times the explicit limit at N = 24", 1.0 / h[1]);
  return tap_done();
}
