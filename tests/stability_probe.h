/* Stability of the time integrators on the vesicle itself, shared by
 * tests/test_stability.c and tests/bench_integrators.c (static functions).
 *
 * The v = 0.9 prolate equilibrium at rest, carried with N harmonics and made
 * stationary at that N, has its coefficients perturbed by 1e-7 (relative).  A
 * method is stable at the fixed step h when 100 steps stay within twice the
 * perturbation of an accurate solution from the same start (see stable_at); the
 * largest stable step is found by bisection in log h. */
#ifndef VESIFLOW_TESTS_STABILITY_PROBE_H
#define VESIFLOW_TESTS_STABILITY_PROBE_H

#include "vesiflow/vesiflow.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

/* The state after `steps` fixed steps of h (h_fixed > 0) or, with h_fixed = 0,
 * after the same time by Radau IIA at rtol 1e-10 (the reference). */
static int advance(vf_flow *flow, const vf_shape *from, vf_method m, double h, int steps,
                   double h_fixed, vf_shape *to) {
  vf_dynamics_options o;
  vf_dynamics_options_default(&o);
  o.jacobian = vf_flow_jacobian;
  o.stepper.method = h_fixed > 0.0 ? m : VF_METHOD_RADAU5;
  o.stepper.h_fixed = h_fixed;
  if (h_fixed <= 0.0) o.stepper.rtol = 1e-10, o.stepper.atol = 1e-12;
  o.tail_tol = 0.0;
  o.drift_tol = 1.0;
  *to = *from;
  double t = 0.0;
  vf_dynamics_report rep;
  return vf_dynamics_run(vf_flow_velocity, flow, to, 0.0, &t, steps * h, 0.0, &o, NULL, NULL, &rep);
}

static double distance(const vf_shape *a, const vf_shape *b) {
  double d = 0.0;
  for (int j = 0; j <= a->n_harmonics; ++j)
    d = fmax(d, fmax(fabs(a->rho[j] - b->rho[j]), fabs(a->z[j] - b->z[j])));
  return d;
}

/* 1 if 100 fixed steps of h from the perturbed equilibrium stay within twice the
 * perturbation of the accurate solution: an A-stable method can be off by at most
 * that much (|R^100 - e^(100 h lambda)| <= 2 for every decaying mode), an explicit
 * method beyond its stability limit is off by |R|^100 >> 2. */
static int stable_at(vf_flow *flow, const vf_shape *eq, const vf_shape *perturbed, vf_method m,
                     double h) {
  const int steps = 100;
  vf_shape a, ref;
  int st = advance(flow, perturbed, m, h, steps, h, &a);
  if (!st) st = advance(flow, perturbed, m, h, steps, 0.0, &ref);
  const double d0 = distance(perturbed, eq), d1 = st ? INFINITY : distance(&a, &ref);
  if (getenv("VF_BENCH_DEBUG"))
    fprintf(stderr, "%s h %.3g: %s d0 %.3g err %.3g\n", vf_stepper_method_name(m), h,
            vf_status_string(st), d0, d1);
  return isfinite(d1) && d1 <= 2.0 * d0;
}

typedef struct stability_probe {
  vf_flow flow;
  vf_shape equilibrium, perturbed;
} stability_probe;

/* The stationary v = 0.9 prolate with N harmonics and its perturbed copy. */
static int stability_probe_init(stability_probe *p, const vf_shape *equilibrium, int N) {
  vf_flow_alloc(&p->flow, 0);
  p->equilibrium = *equilibrium;
  int st = vf_shape_resample(&p->equilibrium, N);
  if (st) return st;
  /* the resampled shape is not exactly stationary: solve it at this N so that the
   * perturbation, not the residual motion, is what is measured */
  vf_stationary_options so;
  vf_stationary_options_default(&so);
  vf_stationary_report sr;
  st = vf_stationary_solve(vf_flow_velocity, &p->flow, &p->equilibrium, 0.0, &so, &sr);
  if (st) return st;
  const vf_shape *e = &p->equilibrium;
  p->perturbed = *e;
  unsigned seed = 7u;
  for (int j = 1; j <= e->n_harmonics; ++j) {
    seed = seed * 1103515245u + 12345u;
    const double u = ((seed >> 8) / 16777216.0 - 0.5) * 2e-7;
    if (e->symmetric && j % 2 == 0) continue;
    p->perturbed.rho[j] += u * (fabs(e->rho[1]) + fabs(e->z[1]));
    p->perturbed.z[j] += u * (fabs(e->rho[1]) + fabs(e->z[1]));
  }
  return VF_OK;
}

static void stability_probe_free(stability_probe *p) { vf_flow_free(&p->flow); }

static int stability_probe_stable(stability_probe *p, vf_method m, double h) {
  return stable_at(&p->flow, &p->equilibrium, &p->perturbed, m, h);
}

/* The largest stable step in [lo, hi] by `iterations` bisections in log h (lo if
 * unstable everywhere tried). */
static double stability_probe_largest_step(stability_probe *p, vf_method m, double lo, double hi,
                                           int iterations) {
  double a = log(lo), b = log(hi);
  for (int it = 0; it < iterations; ++it) {
    const double mid = 0.5 * (a + b);
    if (stability_probe_stable(p, m, exp(mid)))
      a = mid;
    else
      b = mid;
  }
  return exp(a);
}

#endif
