/* The target profile of the tangential gauge (gauge.h): its symmetries, its
 * cumulative against the closed form of the graded profile and against its own
 * derivative, the reparametrisation of a curve to it, and the neck finder. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

/* Psi of the graded profile in closed form: (t - G (t/2 + sin(2 pi t)/(4 pi))) / (1 - G/2) */
static double graded_cumulative(double G, double t) {
  return (t - G * (0.5 * t + sin(2.0 * M_PI * t) / (4.0 * M_PI))) / (1.0 - 0.5 * G);
}

static void profile_tests(void) {
  vf_gauge_profile g;
  vf_gauge_profile_graded(&g, 0.7);
  double t[9], c[9], e = 0.0;
  for (int i = 0; i < 9; ++i) t[i] = (i + 0.37) / 9.4;
  int st = vf_gauge_cumulative(&g, t, 9, c);
  for (int i = 0; i < 9; ++i) e = fmax(e, fabs(c[i] - graded_cumulative(0.7, t[i])));
  tap_ok(st == 0 && e < 1e-14, "graded profile: Psi equals its closed form to %.1e", e);

  g.neck_density = 2.5;
  g.neck_position = 0.17;
  g.neck_width = 0.06;
  /* even about both poles and about the equator; the density at the neck raised by f */
  double sym = 0.0;
  for (int i = 0; i <= 50; ++i) {
    const double x = i / 100.0;
    sym = fmax(sym, fabs(vf_gauge_profile_density(&g, x) - vf_gauge_profile_density(&g, -x)));
    sym = fmax(sym,
               fabs(vf_gauge_profile_density(&g, 1.0 - x) - vf_gauge_profile_density(&g, 1.0 + x)));
    sym = fmax(sym, fabs(vf_gauge_profile_density(&g, x) - vf_gauge_profile_density(&g, 1.0 - x)));
  }
  /* 1/psi - 1/graded = (f - 1) sum of sech^2 over the images, here summed over |k| <= 6 */
  double form = 0.0;
  for (int i = 0; i <= 40; ++i) {
    const double x = i / 40.0, cx = cos(M_PI * x), graded = 1.0 - 0.7 * cx * cx;
    double D = 0.0;
    for (int k = -6; k <= 6; ++k) {
      const double cs[4] = {0.17, -0.17, 0.83, 1.17};
      for (int j = 0; j < 4; ++j) D += pow(1.0 / cosh((x - cs[j] - 2.0 * k) / 0.06), 2);
    }
    form = fmax(form, fabs(1.0 / vf_gauge_profile_density(&g, x) - 1.0 / graded - 1.5 * D));
  }
  tap_ok(sym < 1e-14 && form < 1e-12,
         "necks: psi even about the poles and the equator (%.1e), 1/psi = 1/graded + (f - 1) D "
         "to %.1e",
         sym, form);
  /* Psi' = psi / int psi by a fourth-order difference; Psi(1/2) = 1/2 by symmetry */
  double h = 2e-4, d = 0.0, half;
  for (int i = 0; i < 9; ++i) {
    double x[4] = {t[i] - 2 * h, t[i] - h, t[i] + h, t[i] + 2 * h}, y[4];
    if (x[0] < 0.0 || x[3] > 1.0) continue;
    st |= vf_gauge_cumulative(&g, x, 4, y);
    const double slope = (y[0] - 8 * y[1] + 8 * y[2] - y[3]) / (12 * h);
    double total;
    /* int_0^1 psi by the midpoint rule on 20000 cells (spectral for a periodic, even psi) */
    total = 0.0;
    for (int k = 0; k < 20000; ++k)
      total += vf_gauge_profile_density(&g, (k + 0.5) / 20000) / 20000;
    d = fmax(d, fabs(slope - vf_gauge_profile_density(&g, t[i]) / total));
  }
  const double mid = 0.5;
  st |= vf_gauge_cumulative(&g, &mid, 1, &half);
  tap_ok(st == 0 && d < 1e-10 && fabs(half - 0.5) < 1e-15,
         "necks: Psi' = psi / int psi to %.1e (h = 2e-4, 4th order), Psi(1/2) - 1/2 = %.1e", d,
         half - 0.5);
  vf_gauge_profile bad = g;
  bad.neck_density = 0.5;
  int e1 = vf_gauge_profile_check(&bad);
  bad = g;
  bad.neck_width = 0.3;
  int e2 = vf_gauge_profile_check(&bad);
  bad = g;
  bad.neck_position = 0.5;
  tap_ok(e1 == VF_EINVAL && e2 == VF_EINVAL && vf_gauge_profile_check(&bad) == VF_EINVAL &&
             vf_gauge_profile_check(&g) == VF_OK,
         "profile check rejects f < 1, w > 0.2, tau_n = 1/2 and accepts the neck profile");
}

/* A spheroid reparametrised to the neck profile: the same ellipse, and its speed
 * on the profile (the error falls with N: the map is analytic, not polynomial). */
static void reparametrise_tests(void) {
  vf_gauge_profile g = {
      .grading = 0.5, .neck_density = 2.5, .neck_position = 0.2, .neck_width = 0.06};
  double prev = INFINITY, last = 0.0, shape_err = 0.0;
  int st = 0, falls = 1;
  for (int N = 24; N <= 96; N += 24) {
    vf_shape s;
    double ratio;
    st |= vf_shape_spheroid(&s, 0.8, 0, N, &ratio);
    const double a = 2.0 * s.rho[1], c = 2.0 * s.z[1];
    st |= vf_shape_reparametrise_profile(&s, &g);
    double err;
    st |= vf_shape_parametrisation_error_profile(&s, &g, &err);
    if (N == 96)
      for (int i = 0; i <= 200; ++i) {
        double r, z;
        vf_shape_point(&s, i / 200.0, &r, &z, NULL, NULL);
        shape_err = fmax(shape_err, fabs(hypot(r / a, z / c) - 1.0));
      }
    printf("# spheroid v = 0.8 on the neck profile, N = %d: parametrisation error %.2e\n", N, err);
    if (!(err < prev / 5)) falls = 0;
    prev = err;
    last = err;
  }
  tap_ok(st == 0 && falls && last < 1e-6,
         "reparametrised spheroid: parametrisation error falls at least 5x per 24 harmonics, "
         "%.1e at N = 96",
         last);
  tap_ok(shape_err < 1e-9, "  and it is the same ellipse to %.1e", shape_err);
}

/* The neck of a dumbbell meridian rho(z) on z in [-1, 1] (bulbs at the ends, a waist
 * in the middle third): located between the bulb's widest point and the waist, and
 * tau_n solves Psi(tau_n) = s_n / L for its own profile. */
static void neck_tests(void) {
  vf_shape sph;
  vf_shape_spheroid(&sph, 0.9, 0, 16, NULL);
  vf_gauge_profile g;
  vf_gauge_profile_graded(&g, 0.5);
  g.neck_density = 2.5;
  tap_ok(vf_gauge_locate_neck(&sph, &g, NULL) == VF_EDOMAIN,
         "a convex spheroid has no neck (VF_EDOMAIN)");
  enum { M = 801 };
  double rho[M], z[M];
  for (int i = 0; i < M; ++i) {
    const double th = M_PI * i / (M - 1), zz = cos(th);
    /* rho = sin(th) (0.35 + 0.65 zz^4): the widest points near |z| = 0.8, a waist of 0.35 */
    rho[i] = sin(th) * (0.35 + 0.65 * zz * zz * zz * zz);
    z[i] = 2.0 * zz;
  }
  vf_shape dumb;
  int st = vf_shape_fit_contour(&dumb, rho, z, M, 48, 1);
  double sn = 0.0;
  if (!st) st = vf_gauge_locate_neck(&dumb, &g, &sn);
  /* arc length from the top pole to z = 2 cos(th) along the fitted curve, and the
   * neck's z there */
  double s = 0.0, zn = 0.0, r0, z0, r1, z1;
  vf_shape_point(&dumb, 0.0, &r0, &z0, NULL, NULL);
  for (int i = 1; i <= 20000 && s < sn; ++i) {
    vf_shape_point(&dumb, i / 20000.0, &r1, &z1, NULL, NULL);
    s += hypot(r1 - r0, z1 - z0);
    r0 = r1;
    z0 = z1;
    zn = z1;
  }
  double L = 0.0, frac;
  vf_shape_point(&dumb, 0.0, &r0, &z0, NULL, NULL);
  for (int i = 1; i <= 20000; ++i) {
    vf_shape_point(&dumb, i / 20000.0, &r1, &z1, NULL, NULL);
    L += hypot(r1 - r0, z1 - z0);
    r0 = r1;
    z0 = z1;
  }
  st |= vf_gauge_cumulative(&g, &g.neck_position, 1, &frac);
  printf("# dumbbell: neck at tau_n = %.6f, arc length %.6f of %.6f, z = %.4f\n", g.neck_position,
         sn, L, zn);
  tap_ok(st == 0 && zn > 0.2 && zn < 1.6,
         "dumbbell: the neck lies between the widest point and "
         "the waist (z = %.3f)",
         zn);
  tap_ok(st == 0 && fabs(frac - sn / L) < 1e-6,
         "  and Psi(tau_n) = s_n / L to %.1e (L by 20000 chords)", fabs(frac - sn / L));
}

/* Harmonics the shape needs for a coefficient tail below tol once carried to profile g
 * (padded to 2 N first, as the resolution policy does). */
static int harmonics_for(const vf_shape *shape, const vf_gauge_profile *g, double tol) {
  vf_shape s = *shape;
  int n = 2 * s.n_harmonics < VF_MAX_HARMONICS ? 2 * s.n_harmonics : VF_MAX_HARMONICS, met;
  if (vf_shape_resample(&s, n) || vf_shape_reparametrise_profile(&s, g) ||
      vf_resolution_harmonics(&s, tol, 8, &n, &met) || !met)
    return VF_MAX_HARMONICS + 1;
  return n;
}

static void local_profile_tests(void) {
  /* a sphere: one length scale everywhere, so the local profile is uniform */
  vf_shape sph;
  vf_gauge_profile g, uniform;
  vf_shape_sphere(&sph, 1.0, 8);
  sph.symmetric = 1;
  vf_gauge_profile_graded(&uniform, 0.0);
  int st = vf_gauge_profile_local(&sph, &g);
  double odd = 0.0;
  for (int k = 1; k < g.n_modes; k += 2) odd = fmax(odd, fabs(g.log_psi[k]));
  const double d = st ? 1.0 : vf_gauge_profile_distance(&g, &uniform);
  tap_ok(st == 0 && g.n_modes == VF_GAUGE_MODES && d < 1e-12 && odd == 0.0,
         "local profile of a sphere: uniform to %.1e, no odd modes in the symmetric subspace", d);

  /* v = 0.5 at rate 1.02, just below its fold: a tube of radius 0.09 a between end
   * bulbs, saved in its local profile at N = 197 */
  const char *top = getenv("top_srcdir");
  char path[1024];
  snprintf(path, sizeof path, "%s/tests/data/v05-rate1.02.vf", top ? top : ".");
  vf_state state;
  char err[VF_STATE_ERROR_MAX];
  st = vf_state_load(path, &state, err, sizeof err);
  tap_ok(st == 0, "load %s (%s)", path, st ? err : "ok");
  if (st) return;
  const vf_shape tube = state.shape;
  st = vf_gauge_profile_local(&tube, &g);
  int best = VF_MAX_HARMONICS + 1;
  double best_grading = 0.0;
  static const double gradings[] = {0.0, 0.3, 0.5, 0.65, 0.8, 0.9};
  for (int i = 0; i < 6; ++i)
    for (int neck = 0; neck < 2; ++neck) {
      vf_gauge_profile b;
      vf_gauge_profile_graded(&b, gradings[i]);
      if (neck) {
        b.neck_density = VF_GAUGE_NECK_DENSITY;
        if (vf_gauge_locate_neck(&tube, &b, NULL)) continue;
      }
      const int n = harmonics_for(&tube, &b, 1e-9);
      if (n < best) best = n, best_grading = gradings[i];
    }
  const int n7 = harmonics_for(&tube, &g, 1e-7), n9 = harmonics_for(&tube, &g, 1e-9),
            n11 = harmonics_for(&tube, &g, 1e-11);
  tap_ok(st == 0 && n9 < 0.6 * best,
         "v = 0.5 tube: N = %d for a tail of 1e-9 in its local profile, %d in the best graded "
         "profile with or without the neck term (grading %g)",
         n9, best, best_grading);
  /* geometric convergence: equal steps in N per two decades of the tail */
  tap_ok(n11 <= VF_MAX_HARMONICS && n9 - n7 > 0 && abs((n11 - n9) - (n9 - n7)) < 0.5 * (n9 - n7),
         "  the tail falls geometrically: N = %d, %d, %d for 1e-7, 1e-9, 1e-11", n7, n9, n11);
  /* the same curve: carried to a graded profile and back, its invariants unchanged */
  vf_shape there = tube, back;
  vf_observables o0, o1;
  vf_gauge_profile graded;
  vf_gauge_profile_graded(&graded, 0.3);
  st = vf_shape_resample(&there, VF_MAX_HARMONICS);
  st = st ? st : vf_shape_reparametrise_profile(&there, &graded);
  back = there;
  st = st ? st : vf_shape_reparametrise_profile(&back, &g);
  st = st ? st : vf_geometry_observables(&tube, 0, &o0);
  st = st ? st : vf_geometry_observables(&back, 0, &o1);
  const double dv = st ? 1.0
                       : fmax(fabs(o1.area / o0.area - 1.0),
                              fmax(fabs(o1.volume / o0.volume - 1.0), fabs(o1.e / o0.e - 1.0)));
  double dp = 1.0;
  if (!st) vf_shape_parametrisation_error_profile(&back, &g, &dp);
  tap_ok(st == 0 && dv < 1e-10 && dp < 1e-6,
         "  carried to grading 0.3 and back: area, volume and e to %.1e, in the local profile to "
         "%.1e",
         dv, dp);
}

int main(void) {
  profile_tests();
  reparametrise_tests();
  neck_tests();
  local_profile_tests();
  return tap_done();
}
