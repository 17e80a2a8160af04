/* Work-precision and stability of the time integrators on the vesicle (not a test).
 *
 * wp: the v = 0.4 prolate equilibrium carried with N = 48 harmonics (node grading
 *     0.8), in a flow of strain rate 4 (seven times its critical rate, so that it
 *     elongates), integrated to T = 0.05 with N held fixed (no resolution changes,
 *     so every method solves the same ODE).  For each method and tolerance: the
 *     error of the half-length L(T) against a Radau IIA reference at rtol 1e-12,
 *     the largest area/volume drift, and the wall time.  A run that fails (step
 *     collapse, invalid shape) is listed with its status.
 * stability: the v = 0.9 equilibrium at rest with N = 12 ... 48 harmonics, its
 *     coefficients perturbed by 1e-7 (relative); a method is stable at the fixed
 *     step h when 100 steps stay within twice the perturbation of an accurate
 *     solution from the same start (see stable_at).  The largest stable h is found
 *     by bisection in log h on [1e-8, 1]; the implicit methods are tried at
 *     h = 1e-4, 1e-2 and 1 first and reported as ">=1" when stable at all three.
 * Output, tab-separated:
 *   wp         method  rtol  L_error  drift  wall_s  steps  status
 *   stability  method  N     h_max_stable  wall_s
 * Usage: bench_integrators [wp|stability]...   (OMP_NUM_THREADS: threads of the
 * Jacobian; scripts/plot-integrators charts the output) */
#include "stability_probe.h"
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

typedef struct drift_track {
  double max_drift;
} drift_track;

static int on_row(void *ctx, const vf_history_row *row) {
  drift_track *d = ctx;
  d->max_drift = fmax(d->max_drift, fmax(row->area_drift, row->volume_drift));
  return VF_OK;
}

/* One run of the wp scene; returns the status, L(T) in *L. */
static int wp_run(const vf_shape *start, vf_method method, double rtol, double *L, double *drift,
                  double *wall, long *steps) {
  vf_flow flow;
  vf_flow_alloc(&flow, 0);
  flow.gauge.grading = 0.8;
  vf_dynamics_options o;
  vf_dynamics_options_default(&o);
  o.jacobian = vf_flow_jacobian;
  o.stepper.method = method;
  o.stepper.rtol = rtol;
  o.stepper.atol = 1e-2 * rtol;
  o.tail_tol = 0.0;  /* N fixed */
  o.drift_tol = 1.0; /* measured, not enforced: the chart shows it */
  vf_shape s = *start;
  double t = 0.0;
  vf_dynamics_report rep;
  drift_track d = {0.0};
  const double t0 = now();
  int st = vf_dynamics_run(vf_flow_velocity, &flow, &s, 4.0, &t, 0.05, 0.01, &o, on_row, &d, &rep);
  *wall = now() - t0;
  *steps = rep.stats.steps;
  *drift = d.max_drift;
  vf_observables ob;
  if (!st) st = vf_geometry_observables(&s, 0, &ob);
  *L = st ? NAN : ob.half_length;
  vf_flow_free(&flow);
  return st;
}

static int bench_wp(void) {
  vf_equilibrium eq;
  int st = vf_equilibrium_solve(0.4, VF_BRANCH_PROLATE, NULL, NULL, &eq);
  if (st) return st;
  vf_shape start = eq.shape;
  st = vf_shape_resample(&start, 48);
  if (st) return st;
  double Lref, dref, wref;
  long sref;
  st = wp_run(&start, VF_METHOD_RADAU5, 1e-12, &Lref, &dref, &wref, &sref);
  if (st) {
    fprintf(stderr, "bench_integrators: reference run failed: %s\n", vf_status_string(st));
    return st;
  }
  printf("wp\treference radau5\t1e-12\t%.15g\t%.3g\t%.3f\t%ld\tok\n", Lref, dref, wref, sref);
  static const struct {
    vf_method m;
    double tol[6];
  } runs[] = {{VF_METHOD_RADAU5, {1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-10}},
              {VF_METHOD_SEMI_IMPLICIT, {1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 0}},
              {VF_METHOD_DOPRI5, {1e-4, 1e-6, 1e-8, 0, 0, 0}}};
  for (size_t r = 0; r < sizeof runs / sizeof runs[0]; ++r)
    for (int k = 0; k < 6 && runs[r].tol[k] > 0.0; ++k) {
      double L, drift, wall;
      long steps;
      int s = wp_run(&start, runs[r].m, runs[r].tol[k], &L, &drift, &wall, &steps);
      printf("wp\t%s\t%.0e\t%.3e\t%.3g\t%.3f\t%ld\t%s\n", vf_stepper_method_name(runs[r].m),
             runs[r].tol[k], s ? NAN : fabs(L - Lref) / Lref, drift, wall, steps,
             s ? vf_status_string(s) : "ok");
      fflush(stdout);
    }
  return VF_OK;
}

static int bench_stability(void) {
  vf_equilibrium eq;
  int st = vf_equilibrium_solve(0.9, VF_BRANCH_PROLATE, NULL, NULL, &eq);
  if (st) return st;
  static const int Ns[] = {12, 16, 24, 32, 48};
  static const vf_method methods[] = {VF_METHOD_DOPRI5, VF_METHOD_SEMI_IMPLICIT, VF_METHOD_RADAU5};
  for (size_t k = 0; k < sizeof Ns / sizeof Ns[0]; ++k) {
    stability_probe p;
    if ((st = stability_probe_init(&p, &eq.shape, Ns[k]))) {
      stability_probe_free(&p);
      return st;
    }
    for (size_t m = 0; m < sizeof methods / sizeof methods[0]; ++m) {
      const double t0 = now();
      if (methods[m] != VF_METHOD_DOPRI5 && stability_probe_stable(&p, methods[m], 1e-4) &&
          stability_probe_stable(&p, methods[m], 1e-2) &&
          stability_probe_stable(&p, methods[m], 1.0)) {
        printf("stability\t%s\t%d\t>=1\t%.2f\n", vf_stepper_method_name(methods[m]), Ns[k],
               now() - t0);
        fflush(stdout);
        continue;
      }
      const double h = stability_probe_largest_step(&p, methods[m], 1e-8, 1.0, 14);
      printf("stability\t%s\t%d\t%.3e\t%.2f\n", vf_stepper_method_name(methods[m]), Ns[k], h,
             now() - t0);
      fflush(stdout);
    }
    stability_probe_free(&p);
  }
  return VF_OK;
}

int main(int argc, char **argv) {
  gsl_set_error_handler_off();
  int st = VF_OK;
  const int all = argc < 2;
  for (int i = 1; i <= (all ? 1 : argc - 1); ++i) {
    const char *what = all ? NULL : argv[i];
    if (all || strcmp(what, "stability") == 0) st |= bench_stability();
    if (all || strcmp(what, "wp") == 0) st |= bench_wp();
    if (!all && strcmp(what, "stability") && strcmp(what, "wp")) {
      fprintf(stderr, "bench_integrators: unknown part '%s' (wp or stability)\n", what);
      return 2;
    }
  }
  if (st) fprintf(stderr, "bench_integrators: %s\n", vf_status_string(st));
  return st ? 1 : 0;
}
