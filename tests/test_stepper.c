/* Time integrators: convergence order, error control, stiffness (stable step
 * against the stiffness k^3 of a bending-like spectrum), failure reporting. */
#include "tap.h"
#include "vesiflow/stepper.h"
#include "vesiflow/vesiflow.h"

#include <stdlib.h>
#include <string.h>

/* y0' = -y0^2 (y0 = 1/(1+t)), (y1, y2) a harmonic oscillator: exact solution. */
static int smooth_rhs(void *ctx, double t, const double *y, double *f) {
  (void)ctx, (void)t;
  f[0] = -y[0] * y[0];
  f[1] = y[2];
  f[2] = -y[1];
  return 0;
}
static int smooth_jac(void *ctx, double t, const double *y, double *J) {
  (void)ctx, (void)t;
  memset(J, 0, 9 * sizeof *J);
  J[0] = -2 * y[0];
  J[1 * 3 + 2] = 1;
  J[2 * 3 + 1] = -1;
  return 0;
}
static double smooth_error(const double *y, double t) {
  double e0 = y[0] - 1 / (1 + t), e1 = y[1] - cos(t), e2 = y[2] + sin(t);
  return sqrt(e0 * e0 + e1 * e1 + e2 * e2);
}

static double run_smooth(vf_method m, double h, double tol, long *nrhs) {
  vf_ode_system sys = {3, smooth_rhs, smooth_jac, NULL, NULL};
  vf_stepper_options o;
  vf_stepper_options_default(&o);
  o.method = m;
  o.h_fixed = h;
  o.rtol = o.atol = tol;
  double y[3] = {1, 1, 0}, t = 0;
  vf_stepper_stats st = {0};
  int s = vf_stepper_integrate(&sys, &o, &t, 2.0, y, &st);
  if (nrhs) *nrhs = st.rhs_evaluations;
  return s == VF_OK && t == 2.0 ? smooth_error(y, t) : 1.0;
}

static void test_orders(void) {
  const struct {
    vf_method m;
    double order;
  } cases[] = {{VF_METHOD_RADAU5, 5}, {VF_METHOD_DOPRI5, 5}, {VF_METHOD_SEMI_IMPLICIT, 2}};
  for (int c = 0; c < 3; ++c) {
    /* at a fixed step the tolerance only ends the implicit iterations: 1e-14 keeps
     * their error (~0.03 tol per step) below the finest step's 2.7e-12 */
    const double hs[3] = {0.1, 0.05, 0.025};
    double e[3];
    for (int k = 0; k < 3; ++k) e[k] = run_smooth(cases[c].m, hs[k], 1e-14, NULL);
    double p1 = log2(e[0] / e[1]), p2 = log2(e[1] / e[2]);
    tap_ok(fabs(p1 - cases[c].order) < 0.4 && fabs(p2 - cases[c].order) < 0.4,
           "%s fixed-step order %.0f: observed %.2f, %.2f (errors %.2e %.2e %.2e)",
           vf_stepper_method_name(cases[c].m), cases[c].order, p1, p2, e[0], e[1], e[2]);
  }
}

static void test_error_control(void) {
  for (int m = 0; m < 3; ++m) {
    double prev = 1.0;
    int ok = 1;
    char buf[200] = "";
    for (int k = 4; k <= 10; k += 3) {
      const double tol = pow(10.0, -k);
      double e = run_smooth((vf_method)m, 0.0, tol, NULL);
      /* global error within a modest factor of the tolerance, and falling with it */
      ok &= e < 100 * tol && e < prev;
      prev = e;
      size_t len = strlen(buf);
      snprintf(buf + len, sizeof buf - len, " tol %.0e err %.1e;", tol, e);
    }
    tap_ok(ok, "%s adaptive error control:%s", vf_stepper_method_name((vf_method)m), buf);
  }
}

/* A bending-like stiff linear system: y' = -A y with eigenvalues k^3, k = 1..M,
 * coupled by an orthogonal change of basis so that no component is decoupled. */
typedef struct stiff {
  int M;
  double *A;
} stiff;
static int stiff_rhs(void *ctx, double t, const double *y, double *f) {
  (void)t;
  const stiff *s = ctx;
  for (int i = 0; i < s->M; ++i) {
    double a = 0;
    for (int j = 0; j < s->M; ++j) a -= s->A[i * s->M + j] * y[j];
    f[i] = a;
  }
  return 0;
}
static int stiff_jac(void *ctx, double t, const double *y, double *J) {
  (void)t, (void)y;
  const stiff *s = ctx;
  for (int i = 0; i < s->M * s->M; ++i) J[i] = -s->A[i];
  return 0;
}
static void stiff_make(stiff *s, int M) {
  s->M = M;
  s->A = calloc((size_t)M * M, sizeof *s->A);
  /* A = Q diag(k^3) Q^T with Q the orthonormal DCT-II matrix */
  for (int i = 0; i < M; ++i)
    for (int j = 0; j < M; ++j) {
      double a = 0;
      for (int k = 0; k < M; ++k) {
        double qi = cos(M_PI * k * (i + 0.5) / M) * sqrt((k ? 2.0 : 1.0) / M);
        double qj = cos(M_PI * k * (j + 0.5) / M) * sqrt((k ? 2.0 : 1.0) / M);
        a += qi * qj * pow(k + 1.0, 3);
      }
      s->A[i * M + j] = a;
    }
}
/* Bounded after 200 fixed steps from a unit vector? */
static int stable_at(stiff *s, vf_method m, double h) {
  vf_ode_system sys = {s->M, stiff_rhs, stiff_jac, NULL, s};
  vf_stepper_options o;
  vf_stepper_options_default(&o);
  o.method = m;
  o.h_fixed = h;
  double *y = malloc((size_t)s->M * sizeof *y), t = 0;
  for (int i = 0; i < s->M; ++i) y[i] = 1.0 / sqrt(s->M);
  int st = vf_stepper_integrate(&sys, &o, &t, 200 * h, y, NULL);
  double nrm = 0;
  for (int i = 0; i < s->M; ++i) nrm += y[i] * y[i];
  free(y);
  return st == VF_OK && isfinite(nrm) && nrm < 1.0 + 1e-9;
}
static double largest_stable_step(stiff *s, vf_method m) {
  double lo = 1e-6, hi = 10.0;
  if (stable_at(s, m, hi)) return hi;
  for (int it = 0; it < 40; ++it) {
    double mid = sqrt(lo * hi);
    if (stable_at(s, m, mid))
      lo = mid;
    else
      hi = mid;
  }
  return lo;
}

static void test_stiffness(void) {
  stiff s8, s16;
  stiff_make(&s8, 8);
  stiff_make(&s16, 16);
  double e8 = largest_stable_step(&s8, VF_METHOD_DOPRI5);
  double e16 = largest_stable_step(&s16, VF_METHOD_DOPRI5);
  double expo = log(e8 / e16) / log(16.0 / 8.0);
  tap_ok(fabs(expo - 3.0) < 0.2,
         "dopri5 largest stable step falls like M^-3: h(8)=%.3g h(16)=%.3g exponent %.2f", e8, e16,
         expo);
  for (int m = 0; m < 2; ++m) {
    double i16 = largest_stable_step(&s16, (vf_method)m);
    tap_ok(i16 >= 10.0, "%s stable at h = 10 with stiffness 16^3 (h found %.3g)",
           vf_stepper_method_name((vf_method)m), i16);
  }
  /* Adaptive implicit stepping through a stiff transient to a long time: few steps. */
  vf_ode_system sys = {16, stiff_rhs, stiff_jac, NULL, &s16};
  vf_stepper_options o;
  vf_stepper_options_default(&o);
  o.rtol = o.atol = 1e-8;
  double y[16], t = 0;
  for (int i = 0; i < 16; ++i) y[i] = 0.25;
  vf_stepper_stats st = {0};
  int r = vf_stepper_integrate(&sys, &o, &t, 20.0, y, &st);
  tap_ok(r == VF_OK && st.steps < 200,
         "radau5 adaptive on stiff system to t=20: %ld steps, %ld rejected", st.steps, st.rejected);
  free(s8.A);
  free(s16.A);
}

/* Finite-time blow-up y' = y^2, y(0) = 1 (y = 1/(1-t)): step-size collapse
 * reported near t = 1, and the state kept is the last accepted one, finite. */
static int blow_rhs(void *ctx, double t, const double *y, double *f) {
  (void)ctx, (void)t;
  f[0] = y[0] * y[0];
  return 0;
}
static int blow_jac(void *ctx, double t, const double *y, double *J) {
  (void)ctx, (void)t;
  J[0] = 2 * y[0];
  return 0;
}
static void test_failure(void) {
  for (int m = 0; m < 3; ++m) {
    vf_ode_system sys = {1, blow_rhs, blow_jac, NULL, NULL};
    vf_stepper_options o;
    vf_stepper_options_default(&o);
    o.method = (vf_method)m;
    o.h_min = 1e-10;
    o.max_steps = 100000;
    double y[1] = {1}, t = 0;
    int r = vf_stepper_integrate(&sys, &o, &t, 2.0, y, NULL);
    tap_ok(r != VF_OK && fabs(t - 1.0) < 1e-5 && isfinite(y[0]),
           "%s blow-up at t = 1: failure '%s' reported at t=%.12g, last state finite",
           vf_stepper_method_name((vf_method)m), vf_status_string(r), t);
  }
}

static volatile int cancel_flag = 0;
static int cancel_observer(void *ctx, double t, const double *y, double h) {
  (void)ctx, (void)y, (void)h;
  if (t > 0.5) cancel_flag = 1;
  return 0;
}
static void test_cancel(void) {
  vf_ode_system sys = {3, smooth_rhs, smooth_jac, cancel_observer, NULL};
  vf_stepper_options o;
  vf_stepper_options_default(&o);
  o.cancel = &cancel_flag;
  double y[3] = {1, 1, 0}, t = 0;
  int r = vf_stepper_integrate(&sys, &o, &t, 2.0, y, NULL);
  tap_ok(r == VF_ECANCELLED && t > 0.5 && t < 2.0 && smooth_error(y, t) < 1e-6,
         "cancel flag stops between steps with the accepted state (t=%.3g)", t);
}

/* Radau's simplified Newton iterations start from the last step's collocation
 * polynomial, extrapolated: on the smooth trajectory at tol 1e-10 a step then needs
 * two iterations (7 evaluations with the one at the new point); from zero starting
 * values it needed four (12.3 evaluations per step). */
static void test_starting_values(void) {
  vf_ode_system sys = {3, smooth_rhs, smooth_jac, NULL, NULL};
  vf_stepper_options o;
  vf_stepper_options_default(&o);
  o.rtol = o.atol = 1e-10;
  double y[3] = {1, 1, 0}, t = 0;
  vf_stepper_stats st = {0};
  const int s = vf_stepper_integrate(&sys, &o, &t, 2.0, y, &st);
  const double per_step = (double)st.rhs_evaluations / (double)(st.steps + st.rejected);
  tap_ok(s == VF_OK && per_step < 8.0 && smooth_error(y, t) < 1e-11,
         "radau5 from extrapolated starting values: %.2f evaluations per step (%ld steps, %ld "
         "Jacobians), error %.1e",
         per_step, st.steps, st.jacobian_evaluations, smooth_error(y, t));
}

/* A run with output times: the same trajectory in 20 calls of 0.1 with the cache
 * (F, the Jacobian and the stage values carried over) against 20 cold calls: the same
 * accuracy, at least the F of each of the 19 continued calls fewer, and fewer
 * Jacobians (a cold call evaluates one at its start). */
static void test_cache(void) {
  vf_ode_system sys = {3, smooth_rhs, smooth_jac, NULL, NULL};
  vf_stepper_options o;
  vf_stepper_options_default(&o);
  o.rtol = o.atol = 1e-10;
  long rhs[2] = {0, 0}, jac[2] = {0, 0};
  double err[2];
  int ok = 1;
  for (int warm = 0; warm < 2; ++warm) {
    double y[3] = {1, 1, 0}, t = 0;
    vf_stepper_stats st = {0};
    vf_stepper_cache cache = {0};
    for (int k = 1; k <= 20 && ok; ++k) {
      ok &=
          vf_stepper_integrate_cached(&sys, &o, &t, 0.1 * k, y, &st, warm ? &cache : NULL) == VF_OK;
      rhs[warm] += st.rhs_evaluations, jac[warm] += st.jacobian_evaluations;
    }
    err[warm] = smooth_error(y, t);
    vf_stepper_cache_free(&cache);
  }
  tap_ok(ok && err[1] < 1e-11 && err[0] < 1e-11 && rhs[1] + 19 <= rhs[0] && jac[1] < jac[0],
         "radau5 over 20 output intervals: %ld evaluations and %ld Jacobians with the cache, "
         "%ld and %ld without; errors %.1e and %.1e",
         rhs[1], jac[1], rhs[0], jac[0], err[1], err[0]);
}

int main(void) {
  test_orders();
  test_cache();
  test_error_control();
  test_starting_values();
  test_stiffness();
  test_failure();
  test_cancel();
  vf_method m;
  tap_ok(vf_stepper_method_parse("radau5", &m) == VF_OK && m == VF_METHOD_RADAU5 &&
             vf_stepper_method_parse("bogus", &m) == VF_EINVAL,
         "method names");
  return tap_done();
}
