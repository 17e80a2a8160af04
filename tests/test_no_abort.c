/* libvesiflow never reaches GSL's error handler, whatever the caller did about it.
 * GSL's default handler aborts; this program installs one that records the call and
 * returns (so a call is a failed test, not a crash), and drives the public API through
 * its failure paths: singular and degenerate linear systems, a Newton without a root,
 * NaN and inf shape coefficients, bad reduced volumes, a non-finite Jacobian.  Every
 * call must return a status, and the handler must never have been called.  It ends
 * with an equilibrium and its spectrum, which must succeed. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static int handler_calls = 0;
static char handler_reason[256];

static void record_handler(const char *reason, const char *file, int line, int gsl_errno) {
  if (handler_calls++ == 0)
    snprintf(handler_reason, sizeof handler_reason, "%s (%s:%d, %d)", reason, file, line,
             gsl_errno);
}

/* A call is checked for the handler staying silent and for its status: want 1 a
 * failure, 0 success, -1 either (a degenerate input the library may still accept). */
#define CHECK(expr, want, what)                                                                    \
  do {                                                                                             \
    const int before_ = handler_calls;                                                             \
    const int st_ = (expr);                                                                        \
    tap_ok(handler_calls == before_ && (want < 0 || (want ? st_ != VF_OK : st_ == VF_OK)),         \
           "%s: status %d (%s)%s%s", what, st_, vf_status_string(st_),                             \
           handler_calls == before_ ? "" : ", GSL's handler called: ",                             \
           handler_calls == before_ ? "" : handler_reason);                                        \
  } while (0)

/* G(y) = y^2 + 1: no real root, a zero Jacobian at y = 0. */
static int no_root(void *ctx, const double *y, double lambda, double *g) {
  (void)ctx, (void)lambda;
  g[0] = y[0] * y[0] + 1.0;
  return VF_OK;
}
static int no_root_jacobian(void *ctx, const double *y, double lambda, double *jy, double *jl) {
  (void)ctx, (void)lambda;
  jy[0] = 2.0 * y[0];
  if (jl) jl[0] = 0.0;
  return VF_OK;
}

/* G(y) = (y0 + y1 - 1, 2 y0 + 2 y1 - 3): a singular, inconsistent system. */
static int rank_one(void *ctx, const double *y, double lambda, double *g) {
  (void)ctx, (void)lambda;
  g[0] = y[0] + y[1] - 1.0;
  g[1] = 2.0 * y[0] + 2.0 * y[1] - 3.0;
  return VF_OK;
}
static int rank_one_jacobian(void *ctx, const double *y, double lambda, double *jy, double *jl) {
  (void)ctx, (void)y, (void)lambda;
  jy[0] = 1.0, jy[1] = 1.0, jy[2] = 2.0, jy[3] = 2.0;
  if (jl) jl[0] = jl[1] = 0.0;
  return VF_OK;
}

/* G = 0 everywhere with a zero Jacobian in y and lambda: every bordered system is singular. */
static int flat(void *ctx, const double *y, double lambda, double *g) {
  (void)ctx, (void)y, (void)lambda;
  g[0] = g[1] = 0.0;
  return VF_OK;
}
static int flat_jacobian(void *ctx, const double *y, double lambda, double *jy, double *jl) {
  (void)ctx, (void)y, (void)lambda;
  memset(jy, 0, 4 * sizeof *jy);
  if (jl) jl[0] = jl[1] = 0.0;
  return VF_OK;
}

int main(void) {
  /* GSL's default handler stays out: this one only records (and the library must not
   * depend on anything the caller did to the handler) */
  gsl_set_error_handler(record_handler);

  /* Newton: no root, a singular start, a singular inconsistent system */
  vf_newton_options no;
  vf_newton_options_default(&no);
  vf_residual_system s1 = {1, no_root, no_root_jacobian, NULL};
  double y1 = 0.0;
  CHECK(vf_newton_solve(&s1, 0.0, &y1, &no, NULL), 1, "Newton from a zero Jacobian");
  y1 = 0.5;
  CHECK(vf_newton_solve(&s1, 0.0, &y1, &no, NULL), 1, "Newton without a root");
  no.chord = 1;
  y1 = 0.5;
  CHECK(vf_newton_solve(&s1, 0.0, &y1, &no, NULL), 1, "chord Newton without a root");
  no.chord = 0;
  vf_residual_system s2 = {2, rank_one, rank_one_jacobian, NULL};
  double y2[2] = {0.0, 0.0};
  CHECK(vf_newton_solve(&s2, 0.0, y2, &no, NULL), 1, "Newton on a singular system");

  /* continuation and fold on a system singular in y and lambda */
  vf_residual_system s3 = {2, flat, flat_jacobian, NULL};
  vf_continuation_options co;
  vf_continuation_options_default(&co);
  co.lambda_end = 1.0;
  co.max_points = 5;
  double y3[2] = {0.0, 0.0}, lambda = 0.0;
  {
    const int before = handler_calls;
    const int st = vf_continuation_run(&s3, y3, &lambda, 1, &co, NULL, NULL, NULL);
    tap_ok(handler_calls == before, "continuation of a flat system: status %d (%s)", st,
           vf_status_string(st));
  }
  vf_fold_options fo;
  vf_fold_options_default(&fo);
  double y4[2] = {0.0, 0.0}, l4 = 0.0;
  CHECK(vf_fold_solve(&s3, y4, &l4, NULL, NULL, &fo, NULL), 1, "fold of a flat system");

  /* least squares on non-finite and on too few data */
  const double x[5] = {0.1, 0.05, 0.02, 0.01, 0.005}, bad[5] = {1.0, NAN, 0.5, INFINITY, 0.2};
  double beta, err, pre, corr;
  CHECK(vf_fit_power_law(x, bad, 5, 0.0, &beta, &err, &pre), -1, "power law through NaN data");
  CHECK(vf_fit_power_law_corrected(x, bad, 5, 0.0, &beta, &err, &pre, &corr), 1,
        "corrected power law through NaN data");
  CHECK(vf_fit_power_law_even(x, bad, 5, &beta, &err, &pre), 1, "even power law, NaN data");
  CHECK(vf_fit_power_law_regular(x, bad, 5, &beta, &err, &pre), 1, "regular power law, NaN data");
  CHECK(vf_fit_power_law(x, bad, 1, 0.0, &beta, &err, &pre), 1, "power law through one point");

  /* the tension's least squares on a zero and on a non-finite matrix */
  vf_tension_factor tf;
  vf_tension_factor_alloc(&tf);
  double G[12] = {0}, B[4] = {1, 2, 3, 4}, X[3];
  CHECK(vf_tension_factor_compute(&tf, G, 4, 3), 1, "tension factor of a zero matrix");
  G[5] = NAN;
  CHECK(vf_tension_factor_compute(&tf, G, 4, 3), 1, "tension factor of a NaN matrix");
  CHECK(vf_tension_factor_solve(&tf, B, 1, X), 1, "tension solve without a factor");
  vf_tension_factor_free(&tf);

  /* bad reduced volumes */
  vf_shape sh;
  double q;
  const double bad_v[5] = {0.0, -1.0, 1.5, NAN, INFINITY};
  vf_equilibrium eq;
  for (int i = 0; i < 5; ++i) {
    char what[64];
    snprintf(what, sizeof what, "spheroid v=%g", bad_v[i]);
    CHECK(vf_shape_spheroid(&sh, bad_v[i], 0, 16, &q), 1, what);
    snprintf(what, sizeof what, "equilibrium v=%g", bad_v[i]);
    CHECK(vf_equilibrium_solve(bad_v[i], VF_BRANCH_PROLATE, NULL, NULL, &eq), 1, what);
  }
  CHECK(vf_shape_spheroid(&sh, 1e-300, 1, 16, &q), -1, "oblate spheroid v=1e-300");
  CHECK(vf_equilibrium_aspect(NAN, NULL, &eq), 1, "equilibrium aspect=NaN");
  CHECK(vf_equilibrium_solve(0.01, VF_BRANCH_PROLATE, NULL, NULL, &eq), 1,
        "equilibrium v=0.01 (beyond the branch)");

  /* contours that cannot be fitted */
  double rho[8], z[8];
  for (int k = 0; k < 8; ++k) rho[k] = sin(M_PI * k / 7.0), z[k] = cos(M_PI * k / 7.0);
  rho[3] = NAN;
  CHECK(vf_shape_fit_contour(&sh, rho, z, 8, 3, 0), 1, "fit a contour through NaN");
  for (int k = 0; k < 8; ++k) rho[k] = 1e308 * sin(M_PI * k / 7.0), z[k] = 1e308 * (k % 2);
  CHECK(vf_shape_fit_contour(&sh, rho, z, 8, 3, 0), 1, "fit a contour whose length overflows");

  /* NaN and inf shape coefficients through the whole stack */
  vf_flow flow;
  vf_flow_alloc(&flow, 0);
  vf_stationary_options so;
  vf_stationary_options_default(&so);
  so.jacobian = vf_flow_jacobian;
  vf_spectrum_options po;
  vf_spectrum_options_default(&po);
  po.jacobian = vf_flow_jacobian;
  vf_spectrum *sp = malloc(sizeof *sp);
  const double poison[3] = {NAN, INFINITY, 0.0};
  for (int i = 0; i < 3; ++i) {
    vf_shape s;
    vf_shape_sphere(&s, 1.0, 8);
    if (i < 2)
      s.rho[1] = poison[i];
    else
      memset(s.rho, 0, sizeof s.rho), memset(s.z, 0, sizeof s.z); /* a point */
    const char *name = i == 0 ? "NaN" : i == 1 ? "inf" : "zero";
    char what[96];
    vf_observables ob;
    snprintf(what, sizeof what, "observables of a %s shape", name);
    CHECK(vf_geometry_observables(&s, 0, &ob), 1, what);
    vf_shape rate;
    snprintf(what, sizeof what, "velocity of a %s shape", name);
    CHECK(vf_flow_velocity(&flow, &s, 1.0, &rate, NULL), 1, what);
    vf_shape t = s;
    snprintf(what, sizeof what, "stationary state from a %s shape", name);
    CHECK(vf_stationary_solve(vf_flow_velocity, &flow, &t, 1.0, &so, NULL), 1, what);
    snprintf(what, sizeof what, "spectrum of a %s shape", name);
    CHECK(vf_spectrum_compute(vf_flow_velocity, &flow, &s, 1.0, &po, sp), 1, what);
    t = s;
    snprintf(what, sizeof what, "resample a %s shape", name);
    {
      const int before = handler_calls;
      const int st = vf_shape_resample(&t, 16);
      tap_ok(handler_calls == before, "%s: status %d", what, st);
    }
  }

  /* an equilibrium, and its spectrum with a poisoned Jacobian, then the real one */
  CHECK(vf_equilibrium_solve(0.9, VF_BRANCH_PROLATE, NULL, NULL, &eq), 0, "equilibrium v=0.9");
  const int n = vf_dynamics_unknowns(&eq.shape);
  double *jac = malloc((size_t)n * n * sizeof *jac);
  for (int i = 0; i < n * n; ++i) jac[i] = i == n + 1 ? NAN : 0.0;
  po.jacobian_matrix = jac;
  CHECK(vf_spectrum_compute(vf_flow_velocity, &flow, &eq.shape, 0.0, &po, sp), 1,
        "spectrum with a NaN Jacobian");
  for (int i = 0; i < n * n; ++i) jac[i] = 0.0;
  {
    const int before = handler_calls;
    const int st = vf_spectrum_compute(vf_flow_velocity, &flow, &eq.shape, 0.0, &po, sp);
    tap_ok(handler_calls == before, "spectrum with a zero Jacobian: status %d", st);
  }
  po.jacobian_matrix = NULL;
  CHECK(vf_spectrum_compute(vf_flow_velocity, &flow, &eq.shape, 0.0, &po, sp), 0,
        "spectrum of the equilibrium v=0.9");
  /* a stationary state far from any: rate 1e6 with few harmonics */
  vf_shape far = eq.shape;
  vf_shape_resample(&far, 8);
  so.newton.max_iterations = 4;
  {
    const int before = handler_calls;
    const int st = vf_stationary_solve(vf_flow_velocity, &flow, &far, 1e6, &so, NULL);
    tap_ok(handler_calls == before, "stationary state at rate 1e6, 4 iterations: status %d (%s)",
           st, vf_status_string(st));
  }
  free(jac);
  free(sp);
  vf_flow_free(&flow);
  tap_ok(handler_calls == 0, "GSL's error handler was never called (%d calls%s%s)", handler_calls,
         handler_calls ? ": first " : "", handler_calls ? handler_reason : "");
  return tap_done();
}
