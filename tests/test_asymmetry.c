/* The asymmetric escape (pulling.h with an odd power, paper appendix C), on the
 * v = 0.7 prolate in the general space:
 * (a) at rate 0 the work of holding the asymmetry s is the bending energy
 *     change (the variational identity for the conjugate pair mu, Lambda,
 *     centroid term included), converging with the step like the Hermite rule;
 * (b) at rate 4.5 the path from the symmetric state finds F_s back at zero at
 *     an asymmetric stationary state, which the spectrum (an independent
 *     computation) finds unstable to one asymmetric mode while the symmetric
 *     state is stable; the barrier is the same from N = 48;
 * (c) the stiffness dF_s/ds at s = 0 vanishes at the rate where the spectrum's
 *     leading asymmetric growth rate crosses zero;
 * (d) the barrier vanishes there as (1 - rate/rate_a)^2 (appendix C's form,
 *     barrier ~ (1 - rate/rate_a)^2 / (rate/rate_a)). */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The path of s from the state `s0` at rate 0 up to s = smax with steps ds. */
static int rate0_path(vf_flow *flow, const vf_shape *s0, double smax, double ds,
                      vf_pulling_path *path) {
  vf_pulling_options o;
  vf_pulling_options_default(&o);
  o.length_max = smax;
  o.stop_at_zero_force = 0;
  o.continuation.ds = 0.5 * ds;
  o.continuation.ds_max = ds;
  o.work_tol = 0.0; /* steps of ds_max: the rule's convergence in the step */
  return vf_pulling_follow(flow, s0, 0.0, 0.0, +1, &o, path);
}

/* The leading asymmetric shape growth rate of the stationary state `s`. */
static int leading_asymmetric(vf_flow *flow, const vf_shape *s, double rate, double *lambda) {
  vf_spectrum *sp = malloc(sizeof *sp);
  if (!sp) return VF_ENOMEM;
  vf_spectrum_options o;
  vf_spectrum_options_default(&o);
  o.jacobian = vf_flow_jacobian;
  o.parity = VF_PARITY_ASYM;
  vf_shape g = *s;
  g.symmetric = 0;
  int st = vf_spectrum_compute(vf_flow_velocity, flow, &g, rate, &o, sp);
  int found = 0;
  for (int k = 0; !st && k < sp->count && !found; ++k)
    if (sp->modes[k].kind == VF_MODE_SHAPE) *lambda = sp->modes[k].re, found = 1;
  free(sp);
  return st ? st : found ? VF_OK : VF_EDOMAIN;
}

static int barrier_at(vf_flow *flow, const vf_shape *s, double rate, vf_barrier_result *res) {
  vf_pulling_options o;
  vf_pulling_options_default(&o);
  o.length_max = 0.5;
  o.continuation.ds = 0.005;
  o.continuation.ds_max = 0.01;
  o.refine_tail = 0.0; /* N fixed: the resolution check compares two */
  vf_pulling_path path;
  vf_pulling_path_alloc(&path);
  int st = vf_pulling_barrier(flow, s, rate, &o, &path, res);
  vf_pulling_path_free(&path);
  return st;
}

int main(void) {
  gsl_set_error_handler_off();
  vf_equilibrium eq;
  int st = vf_equilibrium_solve(0.7, VF_BRANCH_PROLATE, NULL, NULL, &eq);
  tap_ok(st == VF_OK, "equilibrium v = 0.7");
  vf_flow flow;
  vf_flow_alloc(&flow, 0);
  flow.pull_power = 3;

  /* (a) rate 0: F_eff = E - E0 */
  vf_shape s24 = eq.shape;
  vf_shape_resample(&s24, 24);
  s24.symmetric = 0;
  double err[2] = {0.0, 0.0}, end[2] = {0.0, 0.0}, dE = 0.0;
  for (int r = 0; r < 2; ++r) {
    vf_pulling_path p;
    vf_pulling_path_alloc(&p);
    st = rate0_path(&flow, &s24, 0.04, r ? 0.01 : 0.02, &p);
    const vf_pull_point *last = p.count ? &p.points[p.count - 1] : NULL;
    if (last) {
      dE = last->energy - p.points[0].energy;
      for (int k = 1; k < p.count; ++k)
        err[r] = fmax(err[r], fabs(p.points[k].work - (p.points[k].energy - p.points[0].energy)));
      err[r] /= dE;
      end[r] = fabs(last->work - dE) / dE;
    }
    tap_ok(st == VF_OK && last && p.reason == 1 && last->weighted_length >= 0.02 &&
               fabs(p.points[0].weighted_length) < 1e-12,
           "rate 0 asymmetry path, ds_max %g: %d points, s 0 -> %.5f, F_s %.6f, L %.6f",
           r ? 0.01 : 0.02, p.count, last ? last->weighted_length : 0.0, last ? last->force : 0.0,
           last ? last->length : 0.0);
    vf_pulling_path_free(&p);
  }
  /* the largest difference is made in the first steps, where the step grows; the
   * rule (six-point stencils, O(h^6) over the path) must gain at least 8x when the
   * steps are halved, as a third-order rule would.  The steps are long enough
   * (s up to 0.04 in steps of 0.02 and 0.01) for the rule's error to stand above
   * that of the constrained states (Newton to 1e-10: about 2e-11 in the work) */
  tap_ok(err[1] < 5e-9 && err[1] < err[0] / 8.0 && end[1] < end[0] / 8.0,
         "F_eff = E - E0 at rate 0 (E - E0 = %.8f): largest difference %.2e of it (%.2e with steps "
         "twice as long), at the end %.2e (%.2e)",
         dE, err[1], err[0], end[1], end[0]);

  /* (b) rate 4.5: the asymmetric saddle */
  vf_shape s32 = eq.shape;
  vf_shape_resample(&s32, 32);
  s32.symmetric = 0;
  vf_barrier_result res;
  st = barrier_at(&flow, &s32, 4.5, &res);
  tap_ok(st == VF_OK && res.found && res.barrier > 0.0 && res.weighted_saddle > 0.0 &&
             !res.unstable_start && res.stiffness > 0.0,
         "rate 4.5: barrier %.10f +- %.1e kappa, s_saddle %.6f, stiffness %.4f, L %.6f -> %.6f",
         res.barrier, res.barrier_error, res.weighted_saddle, res.stiffness, res.length_stable,
         res.length_saddle);
  double lam_stable = 0.0, lam_saddle = 0.0, asym_saddle = 0.0;
  int s1 = leading_asymmetric(&flow, &res.stable, 4.5, &lam_stable);
  int s2 = leading_asymmetric(&flow, &res.saddle, 4.5, &lam_saddle);
  for (int j = 2; j <= res.saddle.n_harmonics; j += 2)
    asym_saddle = fmax(asym_saddle, fabs(res.saddle.z[j]));
  tap_ok(s1 == VF_OK && s2 == VF_OK && lam_stable < 0.0 && lam_saddle > 0.0 && asym_saddle > 1e-3,
         "spectrum: leading asymmetric growth rate %.5f at the symmetric state, %.5f at the "
         "saddle (largest even Z_j %.2e)",
         lam_stable, lam_saddle, asym_saddle);
  vf_shape s48 = res.stable; /* the stable state at N = 32, padded */
  vf_shape_resample(&s48, 48);
  vf_barrier_result r48;
  st = barrier_at(&flow, &s48, 4.5, &r48);
  const double dres = fabs(r48.barrier - res.barrier);
  tap_ok(st == VF_OK && r48.found && dres < 1e-4 * res.barrier &&
             fabs(r48.weighted_saddle - res.weighted_saddle) < 1e-5,
         "N = 48 against 32: barrier %.10f (differs by %.1e relative), s_saddle %.8f", r48.barrier,
         dres / res.barrier, r48.weighted_saddle);

  /* (c) the stiffness vanishes where the asymmetric growth rate does */
  const double rates[3] = {4.0, 5.0, 5.1};
  double bar[3], k[3];
  int ok = 1;
  for (int i = 0; i < 3; ++i) {
    vf_barrier_result r;
    st = barrier_at(&flow, &res.stable, rates[i], &r);
    ok = ok && st == VF_OK && r.found;
    bar[i] = r.barrier;
    k[i] = r.stiffness;
  }
  const double rate_k = rates[2] + (rates[2] - rates[1]) * k[2] / (k[1] - k[2]);
  double lam[2] = {0.0, 0.0};
  const double lr[2] = {5.1, 5.2};
  for (int i = 0; i < 2 && ok; ++i) {
    vf_shape g = res.stable;
    vf_stationary_options so;
    vf_stationary_options_default(&so);
    so.jacobian = vf_flow_jacobian;
    flow.pull_force = 0.0;
    ok = vf_stationary_solve(vf_flow_velocity, &flow, &g, lr[i], &so, NULL) == VF_OK &&
         leading_asymmetric(&flow, &g, lr[i], &lam[i]) == VF_OK;
  }
  const double rate_l = lr[0] + (lr[1] - lr[0]) * lam[0] / (lam[0] - lam[1]);
  tap_ok(ok && lam[0] < 0.0 && lam[1] > 0.0 && fabs(rate_k - rate_l) < 2e-3 * rate_l,
         "rate_a: stiffness zero %.5f (from rates 5.0, 5.1), asymmetric growth rate zero %.5f "
         "(spectrum at 5.1, 5.2: %.5f, %.5f)",
         rate_k, rate_l, lam[0], lam[1]);
  /* (d) appendix C: barrier rate/rate_a ~ (1 - rate/rate_a)^2 */
  const double y0 = bar[0] * rates[0] / rate_k, y1 = bar[1] * rates[1] / rate_k;
  const double beta = log(y1 / y0) / log((1.0 - rates[1] / rate_k) / (1.0 - rates[0] / rate_k));
  tap_ok(ok && fabs(beta - 2.0) < 0.05,
         "barrier x rate/rate_a ~ (1 - rate/rate_a)^beta between rates 4 and 5: beta = %.4f "
         "(appendix C: 2)",
         beta);
  vf_flow_free(&flow);
  return tap_done();
}
