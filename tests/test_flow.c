/* Physics on the full velocity: equilibria at rest, stationary states in flow
 * by Newton (quadratic convergence, independence of the start), the spectrum
 * there (the translation mode at exactly the strain rate, independence of the
 * gauge rate), and relaxation at rest to the equilibrium of the equilibrium
 * solver (an independent computation: Newton on the bending energy). */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <stdlib.h>
#include <string.h>

static int n_rows = 0, monotone = 1;
static double last_e = INFINITY;
static int on_row(void *ctx, const vf_history_row *r) {
  (void)ctx;
  if (r->e > last_e + 1e-12) monotone = 0;
  last_e = r->e;
  n_rows++;
  return 0;
}

int main(void) {
  gsl_set_error_handler_off();
  vf_flow flow;
  vf_flow_alloc(&flow, 0);

  /* 1. An equilibrium at rest does not move; its tension is the Lagrange multiplier. */
  vf_equilibrium eq;
  int st = vf_equilibrium_solve(0.9, VF_BRANCH_PROLATE, NULL, NULL, &eq);
  tap_ok(st == VF_OK, "equilibrium v=0.9 (N=%d)", eq.n_harmonics);
  vf_shape ds;
  vf_flow_info info;
  st = vf_flow_velocity(&flow, &eq.shape, 0.0, &ds, &info);
  double sig_dev = 0.0;
  for (int i = 0; i < flow.result.n; ++i)
    sig_dev = fmax(sig_dev, fabs(flow.result.sigma[i] - eq.tension));
  tap_ok(st == VF_OK && info.max_normal_velocity < 1e-9,
         "equilibrium at rate 0: max |v.n| = %.2e < 1e-9", info.max_normal_velocity);
  tap_ok(sig_dev < 1e-7 * fabs(eq.tension),
         "tension uniform and equal to the multiplier %.10f: max deviation %.2e", eq.tension,
         sig_dev);

  /* 2. Stationary state in flow by Newton, from the equilibrium. */
  const double rate = 2.0;
  const int N = 24;
  vf_shape s1 = eq.shape;
  vf_shape_resample(&s1, N);
  vf_stationary_options so;
  vf_stationary_options_default(&so);
  vf_stationary_report rep;
  st = vf_stationary_solve(vf_flow_velocity, &flow, &s1, rate, &so, &rep);
  int quadratic = rep.newton.n_residuals >= 4;
  char seq[400] = "";
  for (int i = 0; i < rep.newton.n_residuals; ++i) {
    size_t len = strlen(seq);
    snprintf(seq + len, sizeof seq - len, " %.1e", rep.newton.residual[i]);
    /* once in the basin (residual < 1e-2), r_{k+1} <= C r_k^2 with C = O(10) */
    if (i > 0 && rep.newton.residual[i - 1] < 1e-2 && rep.newton.residual[i] > 1e-13)
      quadratic &=
          rep.newton.residual[i] < 50.0 * rep.newton.residual[i - 1] * rep.newton.residual[i - 1];
  }
  tap_ok(st == VF_OK && quadratic, "stationary v=0.9 rate=%g N=%d: Newton residuals%s", rate, N,
         seq);
  vf_observables o1, o2;
  vf_geometry_observables(&s1, 0, &o1);
  /* from another start: the spheroid of the same reduced volume */
  vf_shape s2;
  vf_shape_spheroid(&s2, eq.reduced_volume, 0, N, NULL);
  vf_shape_scale(&s2, pow(eq.volume / (4 * M_PI / 3), 1.0 / 3.0));
  so.area = o1.area;
  so.volume = o1.volume;
  st = vf_stationary_solve(vf_flow_velocity, &flow, &s2, rate, &so, &rep);
  vf_geometry_observables(&s2, 0, &o2);
  tap_ok(st == VF_OK && fabs(o1.half_length - o2.half_length) < 1e-8 &&
             fabs(o1.central_radius - o2.central_radius) < 1e-8,
         "same stationary state from the spheroid: L %.12f vs %.12f, R %.12f vs %.12f",
         o1.half_length, o2.half_length, o1.central_radius, o2.central_radius);
  tap_ok(o1.half_length > eq.half_length, "flow elongates: L %.6f > L0 %.6f", o1.half_length,
         eq.half_length);

  /* 3. Spectrum at the stationary state in the general space. */
  vf_shape g = s1;
  g.symmetric = 0;
  vf_spectrum *sp1 = malloc(sizeof *sp1), *sp2 = malloc(sizeof *sp2);
  vf_spectrum_options po;
  vf_spectrum_options_default(&po);
  st = vf_spectrum_compute(vf_flow_velocity, &flow, &g, rate, &po, sp1);
  int ntrans = 0, near = 0, all_negative = 1;
  double trans = NAN;
  for (int k = 0; k < sp1->count; ++k) {
    const vf_mode *m = &sp1->modes[k];
    if (m->kind == VF_MODE_TRANSLATION)
      ntrans++, trans = m->re;
    else {
      if (fabs(m->re - rate) < 0.1 * rate) near++;
      if (m->re >= 0.0) all_negative = 0;
    }
  }
  tap_ok(st == VF_OK && ntrans == 1 && fabs(trans - rate) < 1e-6 * rate && near == 0,
         "translation listed once, growth rate %.10f = strain rate %g; no shape mode near it",
         trans, rate);
  tap_ok(all_negative, "v=0.9 at rate %g: every shape mode decays (leading %.6f)", rate,
         sp1->count > 1 ? sp1->modes[1].re : NAN);
  /* The physical spectrum does not depend on the gauge: modes kept by comparing
   * gauge rates 1 and 2.5 against those kept with 4 and 8. */
  vf_flow f1, f2, f3;
  vf_flow_alloc(&f1, 0);
  vf_flow_alloc(&f2, 0);
  vf_flow_alloc(&f3, 0);
  f1.gauge_rate = 2.5;
  f2.gauge_rate = 4.0;
  f3.gauge_rate = 8.0;
  g = s1;
  g.symmetric = 0;
  po.compare_ctx = &f1;
  po.compare_gauge_rate = 2.5;
  st = vf_spectrum_compute(vf_flow_velocity, &flow, &g, rate, &po, sp1);
  vf_spectrum_options po2 = po;
  po2.gauge_rate = 4.0;
  po2.compare_ctx = &f3;
  po2.compare_gauge_rate = 8.0;
  st |= vf_spectrum_compute(vf_flow_velocity, &f2, &g, rate, &po2, sp2);
  double worst = 0.0;
  int same_count = sp1->count == sp2->count;
  for (int k = 0; k < sp1->count && k < sp2->count; ++k)
    worst = fmax(worst,
                 hypot(sp1->modes[k].re - sp2->modes[k].re, sp1->modes[k].im - sp2->modes[k].im) /
                     fmax(1.0, fabs(sp1->modes[k].re)));
  tap_ok(st == VF_OK && same_count && sp1->count > 6 && worst < 1e-6,
         "gauge-invariant spectrum: %d modes, gauge pairs (1, 2.5) and (4, 8) agree to %.1e; "
         "leading shape modes %.8f %.8f",
         sp1->count, worst, sp1->modes[1].re, sp1->modes[2].re);
  vf_flow_free(&f1);
  vf_flow_free(&f2);
  vf_flow_free(&f3);
  po.compare_ctx = NULL;
  flow.gauge_rate = 1.0;

  /* 4. At rest every shape mode of an equilibrium decays. */
  vf_shape e24 = eq.shape;
  vf_shape_resample(&e24, N);
  so.area = so.volume = 0.0;
  vf_stationary_solve(vf_flow_velocity, &flow, &e24, 0.0, &so, &rep);
  po.gauge_rate = 1.0;
  st = vf_spectrum_compute(vf_flow_velocity, &flow, &e24, 0.0, &po, sp1);
  tap_ok(st == VF_OK && sp1->count > 3 && sp1->modes[0].re < 0.0,
         "equilibrium at rest: all %d symmetric modes decay, slowest %.6f", sp1->count,
         sp1->modes[0].re);
  free(sp1);
  free(sp2);

  /* 5. Relaxation at rest from the spheroid of v = 0.8 ends on the equilibrium. */
  vf_equilibrium eq8;
  vf_equilibrium_solve(0.8, VF_BRANCH_PROLATE, NULL, NULL, &eq8);
  vf_shape r;
  vf_shape_spheroid(&r, 0.8, 0, 32, NULL);
  vf_dynamics_options dop;
  vf_dynamics_options_default(&dop);
  dop.stepper.rtol = 1e-7;
  dop.stepper.atol = 1e-9;
  double t = 0.0;
  vf_dynamics_report drep;
  st = vf_dynamics_run(vf_flow_velocity, &flow, &r, 0.0, &t, 4.0, 0.25, &dop, on_row, NULL, &drep);
  vf_observables orl;
  vf_geometry_observables(&r, 0, &orl);
  tap_ok(st == VF_OK && drep.area_drift < 1e-7 && drep.volume_drift < 1e-7,
         "relaxation at rest to t=4: %ld steps, drift area %.1e volume %.1e", drep.stats.steps,
         drep.area_drift, drep.volume_drift);
  tap_ok(n_rows == 16 && monotone, "energy decreases monotonically over %d outputs", n_rows);
  tap_ok(fabs(orl.e - eq8.e) < 1e-7 * eq8.e && fabs(orl.half_length - eq8.half_length) < 1e-5 &&
             fabs(orl.central_radius - eq8.central_radius) < 1e-5,
         "relaxed shape = equilibrium: e %.10f vs %.10f, L %.8f vs %.8f, R %.8f vs %.8f", orl.e,
         eq8.e, orl.half_length, eq8.half_length, orl.central_radius, eq8.central_radius);
  vf_flow_free(&flow);
  return tap_done();
}
