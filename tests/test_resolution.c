/* The resolution policy (resolution.h): the coarsest N for a coefficient tail, against a
 * series whose answer is known in closed form; the chosen gauge against the spheroid's
 * closed-form area and volume, with the error falling as the tail tolerance does. */
#include "tap.h"

#include "vesiflow/vesiflow.h"
#include <stdlib.h>
#include <string.h>

/* The N of vf_resolution_harmonics for |c_j| = q^j on every j, from its definition: the
 * smallest M with q^(M+1) < tol (the largest dropped) and q^ceil(0.8 M) < tol (the
 * largest of the top fifth of the truncated series), the largest being q. */
static int geometric_harmonics(double q, double tol, int nmin) {
  for (int M = nmin;; ++M) {
    const int first = (int)ceil(0.8 * M);
    if (pow(q, M + 1) / q < tol && pow(q, first) / q < tol) return M;
  }
}

int main(void) {
  /* a series with a known answer: rho_j = q^j, z_j = 0 */
  const double qs[] = {0.5, 0.8, 0.9};
  for (int k = 0; k < 3; ++k) {
    vf_shape s;
    vf_shape_init(&s, 400, 0);
    for (int j = 1; j <= 400; ++j) s.rho[j] = pow(qs[k], j);
    const double tol = 1e-9;
    int n = 0, met = 0;
    const int st = vf_resolution_harmonics(&s, tol, 8, &n, &met);
    const int want = geometric_harmonics(qs[k], tol, 8);
    tap_ok(st == VF_OK && met && n == want, "geometric series q=%g: N=%d, from the definition %d",
           qs[k], n, want);
  }
  {
    vf_shape s;
    vf_shape_init(&s, 20, 0);
    for (int j = 1; j <= 20; ++j) s.rho[j] = pow(0.9, j);
    int n = 0, met = 1;
    const int st = vf_resolution_harmonics(&s, 1e-9, 8, &n, &met);
    tap_ok(st == VF_OK && n == 20 && !met,
           "a series too short for the tail: its own N (%d) and not met", n);
    tap_ok(vf_resolution_harmonics(&s, 0.0, 8, &n, &met) == VF_EINVAL, "tail tolerance 0 rejected");
  }

  /* vf_resolution_predict on |c_j| = q^j truncated at N: the N' whose tail first falls
   * below the target, from the definition of the tail (its first harmonic ceil(0.8 N')) */
  {
    const double qs[] = {0.8, 0.85, 0.9};
    const double targets[] = {1e-6, 1e-5, 2e-3};
    for (int k = 0; k < 3; ++k) {
      const int N = 60;
      vf_shape s;
      vf_shape_init(&s, N, 0);
      for (int j = 1; j <= N; ++j) s.rho[j] = pow(qs[k], j);
      int want = N;
      while (pow(qs[k], ceil(0.8 * want)) / qs[k] >= targets[k]) ++want;
      int n = 0;
      const int st = vf_resolution_predict(&s, targets[k], 0, &n);
      tap_ok(st == VF_OK && abs(n - want) <= 1 && want > N + N / 8 && want < 3 * N / 2,
             "predicted N for q=%g, tail %.0e: %d, from the definition %d", qs[k], targets[k], n,
             want);
    }
    vf_shape s;
    vf_shape_init(&s, 40, 0);
    for (int j = 1; j <= 40; ++j) s.rho[j] = 1.0;
    int n = 0, st = vf_resolution_predict(&s, 1e-7, 0, &n);
    tap_ok(st == VF_OK && n == 60, "coefficients that do not fall: 3 N / 2 = %d", n);
    st = vf_resolution_predict(&s, 1e-7, 50, &n);
    tap_ok(st == VF_OK && n == 50, "capped at nmax: %d", n);
    for (int j = 1; j <= 40; ++j) s.rho[j] = pow(0.5, j);
    st = vf_resolution_predict(&s, 1e-3, 0, &n);
    tap_ok(st == VF_OK && n == 45, "a tail already below the target: the least raise, N + 5 = %d",
           n);
    tap_ok(vf_resolution_predict(&s, 0.0, 0, &n) == VF_EINVAL, "target 0 rejected");
  }

  /* The spheroid v = 0.8 (exact with one harmonic in its own parametrisation) carried to
   * the uniform arc-length gauge: area and volume against the closed forms, A = 4 pi
   * v^(-2/3) and V = 4 pi / 3 at a = 1, converging as the tail tolerance falls. */
  const double v = 0.8, area = 4.0 * M_PI * pow(v, -2.0 / 3.0), volume = 4.0 * M_PI / 3.0;
  const double tols[] = {1e-4, 1e-6, 1e-8, 1e-10};
  double errs[4];
  int ns[4];
  for (int k = 0; k < 4; ++k) {
    vf_shape s;
    vf_shape_spheroid(&s, v, 0, 64, NULL);
    vf_resolution_options o;
    vf_resolution_options_default(&o);
    o.tail_tol = tols[k];
    o.choose_gauge = 0;
    vf_resolution r;
    const int st = vf_resolution_choose(&s, &o, &r);
    vf_observables ob;
    vf_geometry_observables(&s, VF_MAX_NODES, &ob);
    double pe = 1.0;
    vf_shape_parametrisation_error(&s, 0.0, &pe);
    errs[k] = fmax(fabs(ob.area - area) / area, fabs(ob.volume - volume) / volume);
    ns[k] = r.n_harmonics;
    tap_ok(st == VF_OK && r.met && r.tail < tols[k] && r.n_harmonics == s.n_harmonics &&
               errs[k] < 10.0 * tols[k] && pe < 100.0 * tols[k],
           "spheroid v=0.8, uniform gauge, tail %.0e: N=%d, tail %.2g, area/volume error %.2g, "
           "parametrisation off by %.2g",
           tols[k], r.n_harmonics, r.tail, errs[k], pe);
  }
  tap_ok(ns[0] < ns[1] && ns[1] < ns[2] && ns[2] < ns[3], "N grows as the tail falls: %d %d %d %d",
         ns[0], ns[1], ns[2], ns[3]);
  /* spectral: the error follows the tail, two orders of magnitude per two of the tail */
  tap_ok(errs[3] < 1e-3 * errs[1] + 1e-14, "error falls with the tail: %.2g at 1e-6, %.2g at 1e-10",
         errs[1], errs[3]);

  /* The chosen gauge needs no more harmonics than the uniform one (it is a candidate) and
   * keeps the curve. */
  {
    vf_shape s;
    vf_shape_spheroid(&s, v, 0, 64, NULL);
    vf_resolution_options o;
    vf_resolution_options_default(&o);
    o.tail_tol = 1e-8;
    vf_resolution r;
    const int st = vf_resolution_choose(&s, &o, &r);
    vf_observables ob;
    vf_geometry_observables(&s, VF_MAX_NODES, &ob);
    const double e = fmax(fabs(ob.area - area) / area, fabs(ob.volume - volume) / volume);
    tap_ok(st == VF_OK && r.met && r.n_harmonics <= ns[2] && r.candidates >= 6 && e < 1e-7,
           "spheroid, gauge chosen: grading %.2g, N=%d (uniform %d), %d profiles, error %.2g",
           r.profile.grading, r.n_harmonics, ns[2], r.candidates, e);
  }

  /* An equilibrium with a tube (v = 0.4): the choice needs fewer harmonics than the
   * equilibrium carries, finds its neck profile or grading, and keeps area, volume and
   * energy to the tolerance. */
  {
    vf_equilibrium_options eo;
    vf_equilibrium_options_default(&eo);
    vf_equilibrium eq;
    int st = vf_equilibrium_solve(0.4, VF_BRANCH_PROLATE, &eo, NULL, &eq);
    vf_shape s = eq.shape;
    vf_resolution_options o;
    vf_resolution_options_default(&o);
    vf_resolution r;
    if (!st) st = vf_resolution_choose(&s, &o, &r);
    vf_observables a, b;
    vf_geometry_observables(&eq.shape, VF_MAX_NODES, &a);
    vf_geometry_observables(&s, VF_MAX_NODES, &b);
    const double e = fmax(fabs(a.area - b.area) / a.area,
                          fmax(fabs(a.volume - b.volume) / a.volume, fabs(a.e - b.e) / a.e));
    tap_ok(st == VF_OK && r.met && r.n_harmonics < eq.n_harmonics && e < 1e-6,
           "v=0.4 equilibrium: N=%d from %d, grading %.2g, neck %d, tail %.2g, change %.2g",
           r.n_harmonics, eq.n_harmonics, r.profile.grading, r.neck, r.tail, e);
    /* on failure the shape is unchanged */
    vf_shape t = s;
    o.tail_tol = -1.0;
    tap_ok(vf_resolution_choose(&t, &o, &r) == VF_EINVAL && memcmp(&t, &s, sizeof t) == 0,
           "bad tolerance rejected, shape unchanged");
  }
  return tap_done();
}
