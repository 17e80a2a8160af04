/* Geometry and bending force against closed forms, the variational identity
 * dE = -int f_kappa . dR dS, and geometric convergence in N. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <stdlib.h>

/* Closed-form spheroid with semi-axes a (equatorial), c (polar). */
static double spheroid_area(double a, double c) {
  if (c > a) {
    double e = sqrt(1 - a * a / (c * c));
    return 2 * M_PI * a * a * (1 + c / (a * e) * asin(e));
  }
  if (c < a) {
    double e = sqrt(1 - c * c / (a * a));
    return 2 * M_PI * a * a * (1 + (1 - e * e) / e * atanh(e));
  }
  return 4 * M_PI * a * a;
}

static void test_spheroids(void) {
  const double ratios[] = {0.1, 0.2, 0.5, 0.9, 1.0, 1.1, 2.0, 5.0, 10.0};
  for (size_t k = 0; k < sizeof ratios / sizeof *ratios; ++k) {
    const double q = ratios[k], a = 0.8, c = q * a;
    vf_shape s;
    vf_shape_init(&s, 1, 1);
    s.rho[1] = a / 2;
    s.z[1] = c / 2;
    /* Extreme aspect ratios need more nodes for 1e-13 (the integrand's nearest
     * complex singularity approaches the real axis like the aspect ratio). */
    vf_observables o;
    int st = vf_geometry_observables(&s, q < 0.3 || q > 3 ? 512 : 128, &o);
    tap_ok(st == VF_OK, "spheroid q=%g observables", q);
    const double A = spheroid_area(a, c), V = 4 * M_PI / 3 * a * a * c;
    char what[64];
    snprintf(what, sizeof what, "spheroid q=%g area", q);
    TAP_CLOSE(o.area / A, 1.0, 1e-13, what);
    snprintf(what, sizeof what, "spheroid q=%g volume", q);
    TAP_CLOSE(o.volume / V, 1.0, 1e-13, what);
    snprintf(what, sizeof what, "spheroid q=%g reduced volume", q);
    TAP_CLOSE(o.reduced_volume, V / (4 * M_PI / 3 * pow(A / (4 * M_PI), 1.5)), 1e-13, what);
    snprintf(what, sizeof what, "spheroid q=%g half-length", q);
    TAP_CLOSE(o.half_length, c, 1e-14, what);
    snprintf(what, sizeof what, "spheroid q=%g central radius", q);
    TAP_CLOSE(o.central_radius, a, 1e-13, what);
    snprintf(what, sizeof what, "spheroid q=%g Rmax", q);
    TAP_CLOSE(o.max_radius, a, 1e-14, what);
    tap_ok(fabs(o.asymmetry) < 1e-12, "spheroid q=%g asymmetry %.3g", q, o.asymmetry);
    /* Principal curvatures at many points, poles included. */
    double worst = 0.0;
    for (int i = 0; i <= 40; ++i) {
      const double tau = i / 40.0, th = M_PI * tau;
      const double d = a * a * cos(th) * cos(th) + c * c * sin(th) * sin(th);
      const double k1 = a * c / pow(d, 1.5), k2 = c / (a * sqrt(d));
      double c1, c2;
      vf_geometry_curvatures_at(&s, tau, &c1, &c2);
      double e1 = fabs(c1 - k1) / k1, e2 = fabs(c2 - k2) / k2;
      if (e1 > worst) worst = e1;
      if (e2 > worst) worst = e2;
    }
    tap_ok(worst < 1e-13, "spheroid q=%g curvatures at 41 points incl. poles: rel err %.3g", q,
           worst);
  }
}

static void test_sphere(void) {
  vf_shape s;
  vf_shape_sphere(&s, 1.7, 8);
  vf_grid grid;
  vf_geometry g;
  vf_grid_alloc(&grid, 64);
  vf_geometry_alloc(&g, 64);
  int st = vf_geometry_compute(&s, &grid, &g);
  tap_ok(st == VF_OK, "sphere geometry");
  TAP_CLOSE(g.e, 1.0, 1e-14, "sphere e");
  TAP_CLOSE(g.reduced_volume, 1.0, 1e-14, "sphere reduced volume");
  double fmax = 0.0, hmax = 0.0;
  for (int i = 0; i < g.n; ++i) {
    if (fabs(g.bending_force[i]) > fmax) fmax = fabs(g.bending_force[i]);
    if (fabs(g.mean_curvature[i] - 2 / 1.7) > hmax) hmax = fabs(g.mean_curvature[i] - 2 / 1.7);
  }
  tap_ok(fmax < 1e-11, "sphere bending force zero: max |f| = %.3g", fmax);
  tap_ok(hmax < 1e-14, "sphere H = 2/R: max err %.3g", hmax);
  vf_geometry_free(&g);
  vf_grid_free(&grid);
}

/* dE/deps at eps = 0 for R + eps dR by a 4th-order central difference, against
 * - int f_kappa . dR dS. */
static void test_variational(const char *name, const vf_shape *base, unsigned seed) {
  const int N = 24, n = 128;
  vf_shape d;
  vf_shape_init(&d, N, 0);
  srand(seed);
  for (int j = 1; j <= N; ++j) {
    double amp = 0.02 * exp(-0.35 * j);
    d.rho[j] = amp * (2.0 * rand() / RAND_MAX - 1);
    d.z[j] = amp * (2.0 * rand() / RAND_MAX - 1);
  }
  vf_shape s = *base;
  vf_shape_resample(&s, N);
  s.symmetric = 0;
  vf_grid grid;
  vf_geometry g;
  vf_grid_alloc(&grid, n);
  vf_geometry_alloc(&g, n);
  vf_geometry_compute(&s, &grid, &g);
  /* - int f . dR dS with f = f_n n */
  vf_shape_curve c;
  vf_shape_curve_alloc(&c, n);
  vf_shape_eval(&d, grid.tau, n, 0, &c);
  double work = 0.0;
  for (int i = 0; i < n; ++i)
    work -= g.bending_force[i] * (g.normal_rho[i] * c.rho[0][i] + g.normal_z[i] * c.z[0][i]) *
            g.surface_weight[i];
  double E[4];
  const double h = 1e-3, eps[4] = {-2 * h, -h, h, 2 * h};
  for (int k = 0; k < 4; ++k) {
    vf_shape t = s;
    for (int j = 0; j <= N; ++j) {
      t.rho[j] += eps[k] * d.rho[j];
      t.z[j] += eps[k] * d.z[j];
    }
    vf_geometry_compute(&t, &grid, &g);
    E[k] = g.energy;
  }
  const double dE = (E[0] - 8 * E[1] + 8 * E[2] - E[3]) / (12 * h);
  char what[96];
  snprintf(what, sizeof what, "%s: -int f.dR dS vs finite-difference dE (rel)", name);
  TAP_CLOSE(work / dE, 1.0, 1e-8, what);
  vf_shape_curve_free(&c);
  vf_geometry_free(&g);
  vf_grid_free(&grid);
}

/* A smooth shape with geometrically decaying harmonics, non-convex (peanut). */
static void smooth_shape(vf_shape *s, int N) {
  vf_shape_init(s, N, 0);
  s->rho[1] = 0.5;
  s->z[1] = 0.9;
  s->rho[3] = 0.12;
  for (int j = 2; j <= N; ++j) {
    s->rho[j] += 0.05 * exp(-0.6 * j) * ((j % 3) ? 1 : -1);
    s->z[j] += 0.05 * exp(-0.6 * j) * ((j % 2) ? 1 : -1);
  }
}

static void test_convergence(void) {
  vf_shape ref;
  smooth_shape(&ref, 120);
  vf_observables oref;
  vf_geometry_observables(&ref, 960, &oref);
  const int Ns[] = {8, 12, 16, 20, 24, 28};
  double lx[6], ly[3][6];
  for (int k = 0; k < 6; ++k) {
    vf_shape s;
    smooth_shape(&s, Ns[k]);
    vf_observables o;
    vf_geometry_observables(&s, 0, &o);
    lx[k] = Ns[k];
    ly[0][k] = log(fabs(o.area - oref.area) + 1e-300);
    ly[1][k] = log(fabs(o.volume - oref.volume) + 1e-300);
    ly[2][k] = log(fabs(o.energy - oref.energy) + 1e-300);
  }
  const char *names[3] = {"area", "volume", "energy"};
  for (int q = 0; q < 3; ++q) {
    /* least-squares slope of log(error) against N; coefficients decay like e^{-0.6 j} */
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (int k = 0; k < 6; ++k) {
      sx += lx[k];
      sy += ly[q][k];
      sxx += lx[k] * lx[k];
      sxy += lx[k] * ly[q][k];
    }
    double slope = (6 * sxy - sx * sy) / (6 * sxx - sx * sx);
    tap_ok(slope < -0.45 && slope > -1.5,
           "%s error falls geometrically with N: log-slope %.3f (harmonics decay at -0.6)",
           names[q], slope);
  }
}

/* Bulbs and necks of rho = 0.75 sin t + 0.25 sin 3t = sin t (1 + cos 2t / 2), z = 1.5 cos t
 * (t = pi tau): rho = (3/2) s - s^3 in s = sin t has its maximum 1/sqrt 2 at s = 1/sqrt 2
 * (t = pi/4, z = 1.5/sqrt 2) and the neck 1/2 at the mid-plane. */
static void test_bulbs_and_necks(void) {
  for (int symmetric = 1; symmetric >= 0; --symmetric) {
    vf_shape sh;
    vf_shape_init(&sh, 5, symmetric);
    sh.rho[1] = 0.375, sh.rho[3] = 0.125, sh.z[1] = 0.75;
    vf_meridian_extremum b[4], k[4];
    int nb = -1, nn = -1;
    int st = vf_geometry_bulbs_and_necks(&sh, b, &nb, k, &nn, 4);
    const int want_b = symmetric ? 1 : 2;
    tap_ok(st == VF_OK && nb == want_b && nn == 1, "peanut (%s): %d bulbs, %d neck",
           symmetric ? "symmetric, to the mid-plane" : "general", nb, nn);
    if (st || nb != want_b || nn != 1) continue;
    TAP_CLOSE(b[0].rho, 1.0 / sqrt(2.0), 1e-13, "  the bulb's radius 1/sqrt 2");
    TAP_CLOSE(b[0].tau, 0.25, 1e-7,
              "  at tau = 1/4 (golden section to 1e-12 in tau; rho flat there)");
    TAP_CLOSE(b[0].z, 1.5 / sqrt(2.0), 1e-6, "  and z = 1.5/sqrt 2");
    TAP_CLOSE(k[0].rho, 0.5, 1e-13, "  the neck's radius 1/2 at the mid-plane");
    if (!symmetric)
      TAP_CLOSE(b[1].z, -1.5 / sqrt(2.0), 1e-6, "  the second bulb at z = -1.5/sqrt 2");
  }
  vf_shape sphere;
  vf_shape_sphere(&sphere, 1.0, 8);
  int nb = -1, nn = -1;
  vf_meridian_extremum b[2], k[2];
  int st = vf_geometry_bulbs_and_necks(&sphere, b, &nb, k, &nn, 2);
  tap_ok(st == VF_OK && nb == 1 && nn == 0 && fabs(b[0].rho - 1.0) < 1e-14,
         "sphere: one bulb of radius 1 (%.16g), no neck", nb ? b[0].rho : 0.0);
  tap_ok(vf_geometry_bulbs_and_necks(&sphere, b, &nb, k, NULL, 2) == VF_EINVAL,
         "vf_geometry_bulbs_and_necks: NULL counts refused");
}

/* Arc length from the upper pole: the sphere's s = pi R tau, and the spheroid's meridian
 * length 2 c E(1 - a^2/c^2) (2 a E(1 - c^2/a^2) when oblate), its quarter at the equator;
 * the full length is the node mean of the speed. */
static void test_arc_length(void) {
  vf_grid grid;
  vf_geometry geo;
  if (vf_geometry_grid_alloc(&grid, &geo, 64) != VF_OK) {
    tap_ok(0, "arc length: grid");
    return;
  }
  const double tau[4] = {0.0, 0.3, 0.5, 1.0};
  double s[4];
  vf_shape sph;
  vf_shape_sphere(&sph, 1.7, 8);
  int st = vf_geometry_compute(&sph, &grid, &geo);
  st = st ? st : vf_geometry_arc_length(&grid, &geo, tau, 4, s);
  double worst = 0.0, mean = 0.0;
  for (int i = 0; i < 4; ++i) worst = fmax(worst, fabs(s[i] - M_PI * 1.7 * tau[i]));
  for (int i = 0; i < grid.n; ++i) mean += geo.speed[i] / grid.n;
  tap_ok(st == VF_OK && worst < 1e-13, "sphere R = 1.7: s = pi R tau at 0, 0.3, 0.5, 1 (err %.3g)",
         worst);
  TAP_CLOSE(s[3], mean, 1e-14, "sphere: s at the lower pole = the node mean of the speed");
  const double ratios[] = {0.5, 2.0};
  for (int k = 0; k < 2; ++k) {
    const double a = 0.8, c = ratios[k] * a, big = fmax(a, c), small = fmin(a, c);
    vf_shape sp;
    vf_shape_init(&sp, 1, 1);
    sp.rho[1] = a / 2;
    sp.z[1] = c / 2;
    double E;
    vf_elliptic_ke(1.0 - small * small / (big * big), NULL, &E);
    st = vf_geometry_compute(&sp, &grid, &geo);
    st = st ? st : vf_geometry_arc_length(&grid, &geo, tau, 4, s);
    char what[96];
    tap_ok(st == VF_OK && s[0] == 0.0, "spheroid c/a = %g: s = 0 at the upper pole", ratios[k]);
    snprintf(what, sizeof what,
             "spheroid c/a = %g: s at the lower pole = 2 big E(1 - small^2/big^2)", ratios[k]);
    TAP_CLOSE(s[3], 2.0 * big * E, 1e-12, what);
    snprintf(what, sizeof what, "spheroid c/a = %g: s at the equator = a quarter of the ellipse",
             ratios[k]);
    TAP_CLOSE(s[2], big * E, 1e-12, what);
  }
  const double bad = 1.5;
  tap_ok(vf_geometry_arc_length(&grid, &geo, &bad, 1, s) == VF_EINVAL, "tau = 1.5 refused");
  vf_geometry_free(&geo);
  vf_grid_free(&grid);
}

int main(void) {
  test_spheroids();
  test_bulbs_and_necks();
  test_sphere();
  test_arc_length();
  vf_shape base;
  vf_shape_spheroid(&base, 0.8, 0, 1, NULL);
  test_variational("prolate v=0.8", &base, 1);
  vf_shape_spheroid(&base, 0.7, 1, 1, NULL);
  test_variational("oblate v=0.7", &base, 2);
  smooth_shape(&base, 12);
  test_variational("non-convex peanut", &base, 3);
  test_convergence();
  {
    /* a grid and its geometry, both or neither */
    vf_grid grid;
    vf_geometry geo;
    const int bad = vf_geometry_grid_alloc(&grid, &geo, 0);
    const int good = vf_geometry_grid_alloc(&grid, &geo, 16);
    tap_ok(bad != VF_OK && good == VF_OK && grid.n == 16 && geo.n == 16,
           "vf_geometry_grid_alloc: n = 0 refused (%d), n = 16 gives both for 16 nodes", bad);
    if (good == VF_OK) {
      vf_shape_spheroid(&base, 0.8, 0, 1, NULL);
      const int st = vf_geometry_compute(&base, &grid, &geo);
      tap_ok(st == VF_OK && geo.area > 0.0, "and the geometry computes on it");
      vf_geometry_free(&geo);
      vf_grid_free(&grid);
    }
  }
  return tap_done();
}
