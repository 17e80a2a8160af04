/* Length-constrained stationary states and the pulling work (pulling.h):
 * (a) at rate 0 the pulling work is the bending energy change (an exact
 *     variational identity for the conjugate pair mu, Lambda), with the
 *     Hermite rule's error shrinking as the steps are halved;
 * (b) the energy and the force against the pole half-length for two profile
 *     powers p (the profile's width, about 1/p of the length);
 * (b') a path that raises N from the coefficient tail gives the work of a
 *     fixed fine N;
 * (c) a constrained solve at the L_p of a free stationary state in flow
 *     returns zero force and that state. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* E(L) on a rate-0 path by the cubic Hermite interpolant with dE/dL = 2F. */
static int energy_at(const vf_pulling_path *p, double L, double *E, double *F) {
  for (int k = 1; k < p->count; ++k) {
    const vf_pull_point *a = &p->points[k - 1], *b = &p->points[k];
    if ((L - a->length) * (L - b->length) > 0.0) continue;
    const double h = b->length - a->length, t = (L - a->length) / h, t2 = t * t, t3 = t2 * t;
    *E = a->energy * (2 * t3 - 3 * t2 + 1) + h * 2 * a->force * (t3 - 2 * t2 + t) +
         b->energy * (-2 * t3 + 3 * t2) + h * 2 * b->force * (t3 - t2);
    *F = a->force + t * (b->force - a->force);
    return 0;
  }
  return 1;
}

static int run_path(vf_flow *flow, const vf_shape *s, double rate, double dl, double ds_max,
                    vf_pulling_path *path) {
  vf_pulling_options o;
  vf_pulling_options_default(&o);
  double lp;
  int st = vf_pulling_moment(flow, s, 0.0, NULL, &lp, NULL);
  if (st) return st;
  flow->pull_scale = lp; /* vf_pulling_follow sets it too; here for the start value */
  o.length_max = lp + dl;
  o.stop_at_zero_force = 0;
  o.continuation.ds = 0.5 * ds_max;
  o.continuation.ds_max = ds_max;
  o.work_tol = 0.0; /* steps of ds_max: the rule's convergence in the step */
  return vf_pulling_follow(flow, s, rate, 0.0, +1, &o, path);
}

int main(void) {
  gsl_set_error_handler_off();
  const int N = 24;
  vf_equilibrium eq;
  int st = vf_equilibrium_solve(0.9, VF_BRANCH_PROLATE, NULL, NULL, &eq);
  tap_ok(st == VF_OK, "equilibrium v = 0.9");
  vf_shape s0 = eq.shape;
  vf_shape_resample(&s0, N);
  vf_flow flow;
  vf_flow_alloc(&flow, 0);

  /* (a) work = energy change at rate 0, p = 8, steps ds_max and ds_max / 2 */
  double err[2] = {0, 0}, est[2] = {0, 0}, Wend = 0.0, dEend = 0.0;
  vf_pulling_path pa;
  vf_pulling_path_alloc(&pa);
  for (int r = 0; r < 2; ++r) {
    st = run_path(&flow, &s0, 0.0, 0.02, r ? 0.002 : 0.004, &pa);
    const vf_pull_point *last = &pa.points[pa.count - 1];
    /* the largest difference along the path relative to the end's energy change (the
     * work's scale, as for the estimate): relative to each point's own dE the first
     * point, where dE is 1e-4, would show the constrained states' Newton error
     * (about 3e-11) instead of the rule's */
    double maxabs = 0.0;
    for (int k = 1; k < pa.count; ++k) {
      const double dE = pa.points[k].energy - pa.points[0].energy;
      maxabs = fmax(maxabs, fabs(pa.points[k].work - dE));
    }
    err[r] = maxabs / (last->energy - pa.points[0].energy);
    est[r] = pa.work_error / last->work;
    Wend = last->work;
    dEend = last->energy - pa.points[0].energy;
    tap_ok(st == VF_OK && pa.count > 4 && pa.reason == 1,
           "rate 0 path, ds_max %g: %d points, L %.6f -> %.6f, F_end %.6f, F_applied_end %.6f "
           "(at the end F_eff - (E - E0) = %.2e)",
           r ? 0.002 : 0.004, pa.count, pa.points[0].length, last->length, last->force,
           last->force_applied, Wend - dEend);
    if (r == 1) break;
    vf_pulling_path_free(&pa);
  }
  tap_ok(err[1] < 1e-6 && err[1] < 0.5 * err[0],
         "F_eff = E - E0 at rate 0: max relative difference %.2e (steps halved: %.2e)", err[1],
         err[0]);
  tap_ok(est[1] < 1e-6 && est[1] > 0.0 && err[1] < 10.0 * est[1],
         "halving estimate of the work error %.2e relative, within 10x of the true error (F_eff = "
         "%.10f, E - E0 = %.10f)",
         est[1], Wend, dEend);
  /* 2 int F dL with the trapezoid on the points is the same work to O(h^2) */
  double w2 = 0.0;
  for (int k = 1; k < pa.count; ++k)
    w2 += (pa.points[k].force + pa.points[k - 1].force) *
          (pa.points[k].length - pa.points[k - 1].length);
  tap_ok(fabs(w2 - Wend) < 1e-2 * Wend, "2 int F dL (trapezoid) %.8f vs F_eff %.8f", w2, Wend);

  /* (a') paths of two to ten points, too short for the halving at full order: the
   * estimate is the rule of one point fewer against the rule used, summed over the
   * steps (on two points the work itself), or the halving if larger; it must be
   * there, and at least the true error. */
  const double ds_list[] = {0.2, 0.06, 0.03, 0.02, 0.016, 0.013, 0.011, 0.009, 0.007};
  for (int q = 0; q < 9; ++q) {
    vf_pulling_path ps;
    vf_pulling_path_alloc(&ps);
    const double dl = 0.02, ds_max = ds_list[q];
    st = run_path(&flow, &s0, 0.0, dl, ds_max, &ps);
    const vf_pull_point *a = &ps.points[0], *b = &ps.points[ps.count - 1];
    const double dE = b->energy - a->energy, e = fabs(b->work - dE) / dE,
                 r = ps.work_error / b->work;
    tap_ok(st == VF_OK && ps.count <= 10 && r > 0.0 && e <= r && r <= 1.0,
           "rate 0, %d points (ds_max %.4f): work error estimate %.2e relative, true error "
           "%.2e",
           ps.count, ds_max, r, e);
    vf_pulling_path_free(&ps);
  }

  /* (a'') the halving on longer paths, at N = 32, where the rate-0 identity holds to
   * about 1e-11 (at N = 24 the work and the energy change part at 5e-9, above the
   * rule's error on 47 points): the estimate within a factor 2.5 of the true error */
  {
    vf_shape s32 = eq.shape;
    vf_shape_resample(&s32, 32);
    for (int q = 0; q < 2; ++q) {
      vf_pulling_path ph;
      vf_pulling_path_alloc(&ph);
      const double ds_max = q ? 0.001 : 0.002;
      st = run_path(&flow, &s32, 0.0, 0.02, ds_max, &ph);
      const vf_pull_point *a = &ph.points[0], *b = &ph.points[ph.count - 1];
      const double e = fabs(b->work - (b->energy - a->energy)), r = ph.work_error;
      tap_ok(st == VF_OK && ph.count > 20 && r > 0.0 && e < 2.5 * r && r < 2.5 * e,
             "rate 0, N = 32, %d points (ds_max %g): halving estimate %.2e, true error %.2e",
             ph.count, ds_max, r, e);
      vf_pulling_path_free(&ph);
    }
  }

  /* (b) profile powers 16 and 32 against 8: E(L) and F(L) at the same pole
   * half-length, each against the next power up (N = 16, short paths) */
  vf_shape s16 = eq.shape;
  vf_shape_resample(&s16, 16);
  vf_pulling_path pp[3];
  const int powers[3] = {8, 16, 32};
  for (int q = 0; q < 3; ++q) {
    vf_pulling_path_alloc(&pp[q]);
    flow.pull_power = powers[q];
    st = run_path(&flow, &s16, 0.0, 0.012, 0.004, &pp[q]);
    tap_ok(st == VF_OK && pp[q].count > 3, "rate 0 path with p = %d: %d points, L_end %.6f",
           powers[q], pp[q].count, pp[q].points[pp[q].count - 1].length);
  }
  flow.pull_power = 8;
  double dE[2] = {0, 0}, dF[2] = {0, 0};
  for (int q = 0; q < 2; ++q) {
    const vf_pulling_path *lo = &pp[q], *hi = &pp[q + 1];
    for (int k = 1; k < hi->count; ++k) {
      double E, F;
      if (energy_at(lo, hi->points[k].length, &E, &F)) continue;
      dE[q] = fmax(dE[q],
                   fabs(hi->points[k].energy - E) / (hi->points[k].energy - hi->points[0].energy));
      dF[q] = fmax(dF[q], fabs(hi->points[k].force - F) / fabs(F));
    }
  }
  tap_ok(dE[0] > 0.0 && dE[1] < 0.75 * dE[0],
         "rate 0, E(L) - E0 at equal pole half-length: p = 8 vs 16 differ by %.2e relative, "
         "16 vs 32 by %.2e (F: %.2e, %.2e): the constrained shapes depend on the profile and "
         "converge as it narrows",
         dE[0], dE[1], dF[0], dF[1]);
  for (int q = 0; q < 3; ++q) vf_pulling_path_free(&pp[q]);
  vf_pulling_path_free(&pa);

  /* (b') resolution that follows the path (refine_tail): from N = 12 (tail 5e-7) the
   * path raises N by half whenever the tail passes 1e-9; the work to the same L_p
   * is that of a fixed N = 36 path, which the N = 12 path misses by 3e-4 */
  double wr[6] = {0}, er[6] = {0}, res[6] = {0};
  int refinements = 0, n_end = 0, monotone = 1, measured[6] = {0};
  const int n_start[6] = {12, 12, 36, 12, 12, 12};
  const double refine[6] = {1e-9, 0.0, 0.0, 1e-7, 1e-6, 0.0};
  for (int q = 0; q < 6; ++q) {
    vf_shape sq = eq.shape;
    vf_shape_resample(&sq, n_start[q]);
    /* path 5: the N = 12 start padded to N = 36 (the same curve, area, volume and
     * profile scale as the refined paths' start: the same functional L_p) */
    if (q == 5) vf_shape_resample(&sq, 36);
    vf_pulling_options o;
    vf_pulling_options_default(&o);
    double lp;
    vf_pulling_moment(&flow, &sq, 0.0, NULL, &lp, NULL);
    o.length_max = 1e300;
    o.continuation.lambda_end = lp + 0.02; /* the last point lands on it by Newton */
    o.stop_at_zero_force = 0;
    o.continuation.ds = 0.001;
    o.continuation.ds_max = 0.002;
    o.refine_tail = refine[q];
    o.max_harmonics = 64;
    vf_pulling_path pr;
    vf_pulling_path_alloc(&pr);
    st = vf_pulling_follow(&flow, &sq, 0.0, 0.0, +1, &o, &pr);
    if (st || pr.count < 2 || pr.reason != 4) {
      tap_ok(0, "rate 0 path from N = %d (refine_tail %g): status %d, reason %d", n_start[q],
             refine[q], st, pr.reason);
      vf_pulling_path_free(&pr);
      continue;
    }
    wr[q] = pr.points[pr.count - 1].work;
    er[q] = pr.points[pr.count - 1].energy;
    res[q] = pr.resolution_error;
    measured[q] = pr.resolution_measured;
    if (q == 0) {
      refinements = pr.refinements;
      n_end = pr.points[pr.count - 1].harmonics;
      for (int k = 1; k < pr.count; ++k)
        if (pr.points[k].harmonics < pr.points[k - 1].harmonics) monotone = 0;
    }
    vf_pulling_path_free(&pr);
  }
  tap_ok(refinements >= 2 && n_end > 27 && monotone,
         "refine_tail 1e-9 from N = 12: %d refinements, N = %d at the end, never lowered",
         refinements, n_end);
  tap_ok(fabs(wr[0] - wr[2]) < 1e-5 * wr[2] && fabs(wr[0] - wr[2]) < 0.05 * fabs(wr[1] - wr[2]) &&
             fabs(er[0] - er[2]) < 1e-7 * er[2],
         "work to L_p + 0.02: refined %.10f, fixed N = 36 %.10f, fixed N = 12 %.10f (relative "
         "errors %.1e, %.1e); energies agree to %.1e",
         wr[0], wr[2], wr[1], fabs(wr[0] - wr[2]) / wr[2], fabs(wr[1] - wr[2]) / wr[2],
         fabs(er[0] - er[2]) / er[2]);

  /* the resolution's error estimate (pulling.h, resolution_error) of paths refined by
   * coarser tail rules, against their true error: the difference to the fixed N = 36
   * path from the same start (the quadrature's error is about 2e-11).  At rate 0 the
   * work is an energy difference, second order in the shape's error while g is first
   * order: the estimate is 1.0 and 21 times the error at 1e-7 and 1e-6 (in flow it
   * is within a few times of it: tests/test_cli_physics.sh) */
  for (int q = 3; q < 5; ++q) {
    const double e = fabs(wr[q] - wr[5]);
    tap_ok(measured[q] && res[q] >= 0.5 * e && res[q] <= 50.0 * e,
           "refine_tail %g: resolution error estimate %.2e, true error %.2e", refine[q], res[q], e);
  }
  tap_ok(!measured[1] && !measured[2] && !measured[5],
         "fixed N: the resolution's error is not measured");

  /* (c) zero force at a free stationary state in flow */
  const double rate = 2.0;
  vf_shape free_state = s0;
  vf_stationary_options so;
  vf_stationary_options_default(&so);
  so.jacobian = vf_flow_jacobian;
  st = vf_stationary_solve(vf_flow_velocity, &flow, &free_state, rate, &so, NULL);
  double lp_free, L_free;
  vf_pulling_length(&free_state, &L_free);
  flow.pull_scale = 1.0;
  if (!st) st = vf_pulling_moment(&flow, &free_state, 0.0, NULL, &lp_free, NULL);
  vf_shape c = s0; /* from the rest shape, force guess 0 */
  double mu = 0.0;
  vf_pulling_options o;
  vf_pulling_options_default(&o);
  vf_pulling_report rep;
  if (!st) st = vf_pulling_solve(&flow, &c, rate, lp_free, &mu, &o, &rep);
  double dmax = 0.0;
  for (int j = 1; j <= N; ++j)
    dmax = fmax(dmax, fmax(fabs(c.rho[j] - free_state.rho[j]), fabs(c.z[j] - free_state.z[j])));
  tap_ok(st == VF_OK && fabs(rep.force) < 1e-8 && dmax < 1e-9,
         "rate %g: constrained state at L_p = %.10f (L = %.8f) has F = %.2e, shape within %.2e of "
         "the free stationary state (%d Newton iterations)",
         rate, lp_free, L_free, rep.force, dmax, rep.newton.iterations);
  tap_ok(flow.pull_force == 0.0, "the provider's pulling force is restored");
  vf_flow_free(&flow);

  /* (d) the slender model: closed forms against quadrature and their limits */
  vf_slender_model m;
  st = vf_slender_init(&m, eq.area, eq.volume, eq.half_length, eq.central_radius, 8 * M_PI * eq.e);
  double rc, B, Ls = 0.0, Lu = 0.0;
  vf_slender_barrier(&m, 1.0, NULL, NULL, NULL, &rc);
  const double rate_s = 0.5 * rc;
  st = st ? st : vf_slender_barrier(&m, rate_s, &B, &Ls, &Lu, NULL);
  double Fs, Fu, Wq = 0.0;
  vf_slender_eval(&m, rate_s, Ls, &Fs, NULL);
  vf_slender_eval(&m, rate_s, Lu, &Fu, NULL);
  /* 2 int F dL by the 3-point Gauss rule, exact for the quadratic F */
  const double gx[3] = {-sqrt(0.6), 0.0, sqrt(0.6)}, gw[3] = {5.0 / 9, 8.0 / 9, 5.0 / 9};
  for (int i = 0; i < 3; ++i) {
    double F;
    vf_slender_eval(&m, rate_s, 0.5 * (Ls + Lu) + 0.5 * (Lu - Ls) * gx[i], &F, NULL);
    Wq += gw[i] * F * (Lu - Ls);
  }
  double Wc;
  vf_slender_eval(&m, rate_s, Lu, NULL, &Wc);
  tap_ok(st == VF_OK && fabs(Fs) < 1e-9 * m.stiffness * Ls && fabs(Fu) < 1e-9 * m.stiffness * Lu &&
             fabs(Wq - B) < 1e-12 * B && fabs(Wc - B) < 1e-10 * B,
         "slender model at rate_c/2 = %.6f: F(L_s) = F(L_u) = 0, barrier %.10f = 2 int F dL "
         "(Gauss %.10f, antiderivative %.10f)",
         rate_s, B, Wq, Wc);
  /* near the fold: barrier / (1 - rate/rate_c)^(3/2) -> (16/3) k L0^2 */
  const double cfold = 16.0 / 3.0 * m.stiffness * m.length0 * m.length0;
  double B1, B2;
  vf_slender_barrier(&m, rc * (1 - 1e-3), &B1, NULL, NULL, NULL);
  vf_slender_barrier(&m, rc * (1 - 1e-6), &B2, NULL, NULL, NULL);
  B1 /= pow(1e-3, 1.5);
  B2 /= pow(1e-6, 1.5);
  tap_ok(fabs(B2 / cfold - 1) < 1e-5 && fabs(B1 / cfold - 1) < 1e-2 &&
             fabs(B2 / cfold - 1) < fabs(B1 / cfold - 1),
         "slender barrier at the fold: (16/3) k L0^2 (1 - rate/rate_c)^(3/2), ratio %.8f at "
         "1e-3, %.8f at 1e-6 (the paper's square root is not what a saddle-node gives)",
         B1 / cfold, B2 / cfold);
  /* small rates: barrier rate^2 -> k^3 Lambda^2 / (3 pi^2), L_u rate -> k Lambda / pi */
  const double csmall = pow(m.stiffness, 3) * m.log_factor * m.log_factor / (3 * M_PI * M_PI);
  const double clu = m.stiffness * m.log_factor / M_PI;
  double B3, Lu3;
  vf_slender_barrier(&m, 1e-4 * rc, &B3, NULL, &Lu3, NULL);
  tap_ok(fabs(B3 * 1e-8 * rc * rc / csmall - 1) < 1e-3 && fabs(Lu3 * 1e-4 * rc / clu - 1) < 1e-3,
         "slender model at rate_c/1e4: barrier rate^2 / (k^3 Lambda^2 / (3 pi^2)) = %.6f, "
         "L_u rate / (k Lambda / pi) = %.6f",
         B3 * 1e-8 * rc * rc / csmall, Lu3 * 1e-4 * rc / clu);
  tap_ok(vf_slender_barrier(&m, 1.01 * rc, &B3, NULL, NULL, NULL) == VF_EDOMAIN,
         "slender model above rate_c = %.6f: no stationary state", rc);
  return tap_done();
}
