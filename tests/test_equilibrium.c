/* Equilibrium shapes against independent results: the small-deformation limit, the shape
 * equation at the nodes (geometry.c's bending force, not used by the solver), resolution
 * independence, the dilation identity, the long-tube limit, the literature's branch
 * crossings and the paper's elongations. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <string.h>

static int solve(double v, int branch, vf_equilibrium *r) {
  return vf_equilibrium_solve(v, branch, NULL, NULL, r);
}

static void test_errors(void) {
  vf_equilibrium r;
  memset(&r, 0, sizeof r);
  r.e = 42.0;
  tap_ok(solve(0.0, VF_BRANCH_PROLATE, &r) == VF_EINVAL, "v = 0 rejected");
  tap_ok(solve(1.2, VF_BRANCH_PROLATE, &r) == VF_EINVAL, "v = 1.2 rejected");
  tap_ok(solve(NAN, VF_BRANCH_PROLATE, &r) == VF_EINVAL, "v = NaN rejected");
  tap_ok(solve(0.5, 7, &r) == VF_EINVAL, "unknown branch rejected");
  tap_ok(solve(0.45, VF_BRANCH_OBLATE, &r) == VF_EDOMAIN,
         "oblate v = 0.45 (beyond self-contact of the dimples): no shape");
  tap_ok(solve(0.9, VF_BRANCH_STOMATOCYTE, &r) == VF_EDOMAIN, "stomatocyte v = 0.9: no shape");
  tap_ok(r.e == 42.0, "result unchanged by failures");
  int b = -1;
  tap_ok(vf_equilibrium_branch_parse("oblate", &b) == VF_OK && b == VF_BRANCH_OBLATE,
         "branch names");
  tap_ok(vf_equilibrium_branch_parse("discus", &b) == VF_EINVAL, "unknown branch name rejected");
}

/* Near the sphere, r = 1 + sum u_lm Y_lm at fixed volume 4 pi/3: the excess area is
 *   Delta = A - 4 pi = (1/2) sum (l - 1)(l + 2) |u_lm|^2
 * and the bending energy E - 8 pi = (1/2) sum (l - 1) l (l + 1)(l + 2) |u_lm|^2, so at
 * fixed Delta the minimum is all in l = 2: E - 8 pi = 6 Delta.  With A = 4 pi v^(-2/3):
 *   e - 1 = (E - 8 pi)/(8 pi) = 3 (v^(-2/3) - 1)  + O((1 - v)^(3/2)),
 * the correction (prolate below oblate) being odd in the amplitude u ~ sqrt(1 - v). */
static void test_sphere_limit(void) {
  const double vs[3] = {0.99, 0.999, 0.9999};
  double err[3];
  for (int k = 0; k < 3; ++k) {
    vf_equilibrium r;
    int st = solve(vs[k], VF_BRANCH_PROLATE, &r);
    const double want = 3.0 * (pow(vs[k], -2.0 / 3.0) - 1.0);
    err[k] = fabs((r.e - 1.0) / want - 1.0);
    tap_ok(st == VF_OK && err[k] < 5.0 * sqrt(1.0 - vs[k]),
           "v=%g: (e-1) = %.10g vs l=2 limit 3(v^-2/3 - 1) = %.10g: rel diff %.3g < 5 sqrt(1-v)",
           vs[k], r.e - 1.0, want, err[k]);
    /* Shape -> sphere of radius 1: largest |r(tau) - 1| on the meridian. */
    double dev = 0.0;
    for (int i = 0; i <= 200; ++i) {
      double rho, z;
      vf_shape_point(&r.shape, i / 200.0, &rho, &z, NULL, NULL);
      dev = fmax(dev, fabs(hypot(rho, z) - 1.0));
    }
    tap_ok(dev < 3.0 * sqrt(1.0 - vs[k]), "v=%g: max |r - 1| = %.3g (~ sqrt(1-v) = %.3g)", vs[k],
           dev, sqrt(1.0 - vs[k]));
  }
  tap_ok(err[1] < 0.5 * err[0] && err[2] < 0.5 * err[1],
         "the deviation from the l=2 limit shrinks as v -> 1: %.3g, %.3g, %.3g", err[0], err[1],
         err[2]);
  vf_equilibrium r;
  int st = solve(1.0, VF_BRANCH_PROLATE, &r);
  tap_ok(st == VF_OK && fabs(r.e - 1.0) < 1e-14, "v = 1: the sphere, e = %.17g", r.e);
}

/* The dilation identity: E(lambda R) = E(R), A -> lambda^2 A, V -> lambda^3 V, so at a
 * stationary point of E + sigma A - p V:  0 = d/dlambda = 2 sigma A - 3 p V. */
static void check_identity(const char *name, const vf_equilibrium *r) {
  const double lhs = 2.0 * r->tension * r->area, rhs = 3.0 * r->pressure * r->volume;
  const double rel = fabs(lhs - rhs) / fmax(fabs(lhs), 1e-300);
  tap_ok(rel < 1e-8, "%s: 2 sigma A = %.12g, 3 p V = %.12g, rel diff %.3g", name, lhs, rhs, rel);
}

static void test_stationarity(void) {
  const struct {
    double v;
    int branch;
  } cases[] = {{0.9, VF_BRANCH_PROLATE}, {0.6, VF_BRANCH_PROLATE}, {0.4, VF_BRANCH_PROLATE},
               {0.2, VF_BRANCH_PROLATE}, {0.7, VF_BRANCH_OBLATE},  {0.56, VF_BRANCH_OBLATE}};
  for (size_t k = 0; k < sizeof cases / sizeof *cases; ++k) {
    vf_equilibrium r;
    const char *bn = vf_equilibrium_branch_name(cases[k].branch);
    int st = solve(cases[k].v, cases[k].branch, &r);
    tap_ok(st == VF_OK, "%s v=%g: %s (N=%d, %d iterations)", bn, cases[k].v, vf_status_string(st),
           r.n_harmonics, r.iterations);
    tap_ok(r.residual < 1e-8, "%s v=%g: shape-equation residual %.3g < 1e-8", bn, cases[k].v,
           r.residual);
    char what[96];
    snprintf(what, sizeof what, "%s v=%g: reduced volume", bn, cases[k].v);
    TAP_CLOSE(r.reduced_volume, cases[k].v, 1e-12, what);
    snprintf(what, sizeof what, "%s v=%g", bn, cases[k].v);
    check_identity(what, &r);
    /* Raise N by 50 % and re-solve from the padded shape. */
    vf_equilibrium big = r;
    int n2 = (3 * r.n_harmonics) / 2;
    if (n2 % 2 == 0) ++n2;
    vf_shape_resample(&big.shape, n2);
    vf_equilibrium r2;
    st = vf_equilibrium_solve(cases[k].v, cases[k].branch, NULL, &big, &r2);
    tap_ok(st == VF_OK && r2.n_harmonics >= n2, "%s v=%g: re-solved at N=%d", bn, cases[k].v,
           r2.n_harmonics);
    snprintf(what, sizeof what, "%s v=%g: energy at N=%d vs N=%d (rel)", bn, cases[k].v,
             r2.n_harmonics, r.n_harmonics);
    TAP_CLOSE(r2.energy / r.energy, 1.0, 1e-10, what);
  }
}

/* Long tubes: far from the ends the shape is a cylinder of radius R with A ~ 4 pi R L and
 * V ~ 2 pi R^2 L (L the half-length), so R = 2V/A = (2/3) v^(2/3).  On a cylinder
 * f_n = H^3/2 = 1/(2 R^3), and with the dilation identity p = 2 sigma A/(3V) = 4 sigma/(3R)
 * the shape equation gives sigma = -3/(2 R^2), p = -2/R^3 = -(27/4) v^-2: the ends only add
 * exponentially small corrections (the tube's deviations decay along it). */
static void test_tube_limit(void) {
  vf_equilibrium r;
  int st = solve(0.2, VF_BRANCH_PROLATE, &r);
  const double R = 2.0 / 3.0 * pow(0.2, 2.0 / 3.0);
  tap_ok(st == VF_OK, "prolate v=0.2 solved");
  TAP_CLOSE(r.pressure * 0.04, -27.0 / 4.0, 1e-8, "v=0.2: p v^2 vs the tube limit -27/4");
  TAP_CLOSE(r.central_radius / R, 1.0, 1e-6, "v=0.2: central radius vs (2/3) v^(2/3)");
}

static void test_branch_energies(void) {
  /* Prolate branch by continuation: e grows monotonically and smoothly as v decreases. */
  double vs[14];
  vf_equilibrium rows[14];
  for (int k = 0; k < 14; ++k) vs[k] = 0.975 - 0.05 * k; /* 0.975 .. 0.325 */
  int done = 0;
  int st = vf_equilibrium_table(VF_BRANCH_PROLATE, vs, 14, NULL, rows, &done);
  tap_ok(st == VF_OK && done == 14, "prolate table 0.975..0.325: %d rows", done);
  int monotone = 1, smooth = 1;
  for (int k = 1; k < done; ++k) monotone &= rows[k].e > rows[k - 1].e;
  /* Smoothness: the second difference is small next to the first (no jumps or kinks). */
  double worst = 0.0;
  for (int k = 1; k + 1 < done; ++k) {
    const double d1 = rows[k + 1].e - rows[k - 1].e;
    const double d2 = rows[k + 1].e - 2.0 * rows[k].e + rows[k - 1].e;
    worst = fmax(worst, fabs(d2 / d1));
  }
  smooth = worst < 0.3;
  tap_ok(monotone, "prolate e(v) decreases monotonically with v");
  tap_ok(smooth, "prolate e(v) smooth: max |second difference / central difference| = %.3g", worst);
}

/* e_a(v) - e_b(v) by secant on a bracket, each branch continued from its last point. */
static double crossing(int ba, int bb, double v0, double v1, const vf_equilibrium_options *ob,
                       int *ok) {
  vf_equilibrium a0, b0, a1, b1;
  *ok = 0;
  if (vf_equilibrium_solve(v0, ba, NULL, NULL, &a0) ||
      vf_equilibrium_solve(v0, bb, ob, NULL, &b0) || vf_equilibrium_solve(v1, ba, NULL, &a0, &a1) ||
      vf_equilibrium_solve(v1, bb, ob, &b0, &b1))
    return NAN;
  double f0 = a0.e - b0.e, f1 = a1.e - b1.e;
  if (f0 * f1 > 0.0) return NAN;
  for (int it = 0; it < 30 && fabs(v1 - v0) > 1e-9; ++it) {
    const double v = v1 - f1 * (v1 - v0) / (f1 - f0);
    vf_equilibrium a, b;
    if (vf_equilibrium_solve(v, ba, NULL, &a1, &a) || vf_equilibrium_solve(v, bb, ob, &b1, &b))
      return NAN;
    v0 = v1;
    f0 = f1;
    v1 = v;
    f1 = a.e - b.e;
    a1 = a;
    b1 = b;
  }
  *ok = 1;
  return v1;
}

static void test_crossings(void) {
  int ok;
  const double vpo = crossing(VF_BRANCH_PROLATE, VF_BRANCH_OBLATE, 0.67, 0.63, NULL, &ok);
  tap_ok(ok && fabs(vpo - 0.652) < 0.005,
         "prolate/oblate energy crossing at v = %.6f (Seifert, Berndl & Lipowsky 1991: 0.652)",
         vpo);
  /* Stomatocytes reach a shape-equation residual of ~1e-6 only (see equilibrium.c), with the
   * energy converged in N; the crossing uses them with a relaxed residual limit. */
  vf_equilibrium_options relaxed;
  vf_equilibrium_options_default(&relaxed);
  relaxed.residual_limit = 1e-4;
  vf_equilibrium s;
  int st = vf_equilibrium_solve(0.6, VF_BRANCH_STOMATOCYTE, &relaxed, NULL, &s);
  tap_ok(st == VF_OK, "stomatocyte v=0.6: %s (N=%d, residual %.3g, e=%.12g)", vf_status_string(st),
         s.n_harmonics, s.residual, s.e);
  if (st == VF_OK)
    check_identity("stomatocyte v=0.6", &s);
  else
    tap_ok(0, "stomatocyte identity not checked");
  const double vos = crossing(VF_BRANCH_OBLATE, VF_BRANCH_STOMATOCYTE, 0.61, 0.58, &relaxed, &ok);
  tap_ok(ok && fabs(vos - 0.592) < 0.005,
         "oblate/stomatocyte energy crossing at v = %.6f (Seifert, Berndl & Lipowsky 1991: 0.592)",
         vos);
}

/* The paper's equilibrium elongations L0/R0 ~ 13, 48, 53 at v ~ 0.4, 0.215, 0.2, quoted to
 * two figures with "approximately": accepted within 10 %. */
static void test_paper_elongations(void) {
  const double vs[3] = {0.4, 0.215, 0.2}, paper[3] = {13.0, 48.0, 53.0};
  for (int k = 0; k < 3; ++k) {
    vf_equilibrium r;
    int st = solve(vs[k], VF_BRANCH_PROLATE, &r);
    const double ar = r.half_length / r.central_radius;
    tap_ok(st == VF_OK && fabs(ar / paper[k] - 1.0) < 0.1,
           "v=%g: L0/R0 = %.8g vs the paper's ~%g (%.1f %%)", vs[k], ar, paper[k],
           100.0 * (ar / paper[k] - 1.0));
  }
  vf_equilibrium r;
  int st = vf_equilibrium_aspect(13.574915, NULL, &r);
  tap_ok(st == VF_OK && fabs(r.reduced_volume - 0.4) < 1e-6,
         "aspect L/R = 13.574915 -> v = %.10g (0.4 gives 13.574915)", r.reduced_volume);
}

/* A looser tolerance uses fewer harmonics and still meets it. */
static void test_tolerance(void) {
  vf_equilibrium ref, loose;
  vf_equilibrium_options o;
  vf_equilibrium_options_default(&o);
  o.tolerance = 1e-6;
  int st = solve(0.4, VF_BRANCH_PROLATE, &ref);
  int sl = vf_equilibrium_solve(0.4, VF_BRANCH_PROLATE, &o, NULL, &loose);
  tap_ok(st == VF_OK && sl == VF_OK && loose.n_harmonics < ref.n_harmonics,
         "v=0.4: tolerance 1e-6 uses N=%d < N=%d at 1e-10", loose.n_harmonics, ref.n_harmonics);
  TAP_CLOSE(loose.energy / ref.energy, 1.0, 1e-6, "v=0.4: energy at tolerance 1e-6");
}

int main(void) {
  gsl_set_error_handler_off();
  test_errors();
  test_sphere_limit();
  test_stationarity();
  test_tube_limit();
  test_branch_energies();
  test_crossings();
  test_paper_elongations();
  test_tolerance();
  return tap_done();
}
