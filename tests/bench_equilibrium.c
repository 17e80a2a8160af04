/* Benchmark (not part of make check's TESTS): prolate equilibria at v = 0.9, 0.6, 0.4,
 * 0.2 from a cold start and by continuation from the previous v, at the default energy
 * tolerance 1e-10.  Tab-separated: scene, settings, result, error estimate, wall seconds.
 * The error estimate is the larger of the relative energy change against a solve with
 * N raised by 50 % and the normalised shape-equation residual. */
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <math.h>
#include <stdio.h>
#include <time.h>

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

static double energy_check(const vf_equilibrium *r) {
  vf_equilibrium big = *r, r2;
  int n2 = (3 * r->n_harmonics) / 2;
  if (n2 % 2 == 0) ++n2;
  if (vf_shape_resample(&big.shape, n2)) return NAN;
  if (vf_equilibrium_solve(r->reduced_volume, r->branch, NULL, &big, &r2)) return NAN;
  return fabs(r2.energy / r->energy - 1.0);
}

static void row(const char *scene, const char *mode, double v, int st, const vf_equilibrium *r,
                double seconds) {
  if (st) {
    printf("%s\tv=%g %s tol=1e-10\tfailed: %s\t-\t%.3f\n", scene, v, mode, vf_status_string(st),
           seconds);
    return;
  }
  const double de = energy_check(r);
  printf("%s\tv=%g %s tol=1e-10 N=%d iterations=%d\te=%.15g L/R=%.10g sigma=%.12g p=%.12g\t"
         "dE/E(1.5N)=%.2e residual=%.2e\t%.3f\n",
         scene, v, mode, r->n_harmonics, r->iterations, r->e, r->half_length / r->central_radius,
         r->tension, r->pressure, de, r->residual, seconds);
}

int main(void) {
  gsl_set_error_handler_off();
  const double vs[4] = {0.9, 0.6, 0.4, 0.2};
  printf("scene\tsettings\tresult\terror estimate\twall seconds\n");
  for (int k = 0; k < 4; ++k) {
    vf_equilibrium r;
    const double t0 = now();
    int st = vf_equilibrium_solve(vs[k], VF_BRANCH_PROLATE, NULL, NULL, &r);
    row("equilibrium prolate", "cold", vs[k], st, &r, now() - t0);
  }
  /* Work-precision: the same scenes at looser energy tolerances (cold). */
  for (int k = 0; k < 4; ++k)
    for (double tol = 1e-4; tol > 1e-9; tol *= 1e-2) {
      vf_equilibrium_options o;
      vf_equilibrium_options_default(&o);
      o.tolerance = tol;
      vf_equilibrium r;
      const double t0 = now();
      int st = vf_equilibrium_solve(vs[k], VF_BRANCH_PROLATE, &o, NULL, &r);
      const double dt = now() - t0;
      if (st) {
        printf("equilibrium prolate\tv=%g cold tol=%g\tfailed: %s\t-\t%.3f\n", vs[k], tol,
               vf_status_string(st), dt);
        continue;
      }
      printf("equilibrium prolate\tv=%g cold tol=%g N=%d iterations=%d\te=%.15g\t"
             "residual=%.2e\t%.3f\n",
             vs[k], tol, r.n_harmonics, r.iterations, r.e, r.residual, dt);
    }
  vf_equilibrium prev;
  int have = 0;
  for (int k = 0; k < 4; ++k) {
    vf_equilibrium r;
    const double t0 = now();
    int st = vf_equilibrium_solve(vs[k], VF_BRANCH_PROLATE, NULL, have ? &prev : NULL, &r);
    row("equilibrium prolate", have ? "continued-from-previous" : "cold", vs[k], st, &r,
        now() - t0);
    if (!st) {
      prev = r;
      have = 1;
    }
  }
  return 0;
}
