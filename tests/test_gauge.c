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
    sym = fmax(sym, fabs(vf_gauge_psi(&g, x) - vf_gauge_psi(&g, -x)));
    sym = fmax(sym, fabs(vf_gauge_psi(&g, 1.0 - x) - vf_gauge_psi(&g, 1.0 + x)));
    sym = fmax(sym, fabs(vf_gauge_psi(&g, x) - vf_gauge_psi(&g, 1.0 - x)));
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
    form = fmax(form, fabs(1.0 / vf_gauge_psi(&g, x) - 1.0 / graded - 1.5 * D));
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
    for (int k = 0; k < 20000; ++k) total += vf_gauge_psi(&g, (k + 0.5) / 20000) / 20000;
    d = fmax(d, fabs(slope - vf_gauge_psi(&g, t[i]) / total));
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
  vf_gauge_profile g = {0.5, 2.5, 0.2, 0.06};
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

int main(void) {
  profile_tests();
  reparametrise_tests();
  neck_tests();
  return tap_done();
}
