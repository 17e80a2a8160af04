/* Fourier shape: constructors, evaluation, resampling, contour fit. */
#include "tap.h"

#include "vesiflow/vesiflow.h"
#include <string.h>

int main(void) {
  vf_shape s;
  tap_ok(vf_shape_sphere(&s, 2.0, 4) == VF_OK, "sphere");
  /* Derivatives against the exact sphere: P = 2 sin(pi t), Z = 2 cos(pi t). */
  double tau[3] = {0.0, 0.3, 1.0};
  vf_shape_curve c;
  vf_shape_curve_alloc(&c, 3);
  vf_shape_eval(&s, tau, 3, 4, &c);
  double err = 0.0;
  for (int i = 0; i < 3; ++i) {
    double th = M_PI * tau[i], k = 1.0;
    const double sv[4] = {sin(th), cos(th), -sin(th), -cos(th)};
    const double cv[4] = {cos(th), -sin(th), -cos(th), sin(th)};
    for (int m = 0; m <= 4; ++m) {
      err = fmax(err, fabs(c.rho[m][i] - 2 * k * sv[m & 3]) / (2 * k));
      err = fmax(err, fabs(c.z[m][i] - 2 * k * cv[m & 3]) / (2 * k));
      k *= M_PI;
    }
  }
  tap_ok(err < 1e-15, "sphere derivatives 0..4 exact: err %.3g", err);
  vf_shape_curve_free(&c);

  /* Spheroid: the solved axis ratio reproduces v. */
  const double vs[] = {0.99, 0.9, 0.6, 0.3, 0.15};
  for (int k = 0; k < 5; ++k)
    for (int ob = 0; ob < 2; ++ob) {
      double q;
      int st = vf_shape_spheroid(&s, vs[k], ob, 1, &q);
      vf_observables o;
      /* v = 0.15 is a q ~ 92 spheroid: the quadrature needs the most nodes there. */
      vf_geometry_observables(&s, VF_MAX_NODES, &o);
      char what[64];
      snprintf(what, sizeof what, "%s spheroid v=%g (q=%.6g)", ob ? "oblate" : "prolate", vs[k], q);
      tap_ok(st == VF_OK && (ob ? q < 1 : q > 1), "%s solved", what);
      TAP_CLOSE(o.reduced_volume, vs[k], 2e-14, what);
      TAP_CLOSE(o.volume, 4 * M_PI / 3, 1e-13, "spheroid volume-equivalent radius 1");
    }
  tap_ok(vf_shape_spheroid(&s, 1.5, 0, 1, NULL) == VF_EINVAL, "spheroid v>1 rejected");
  tap_ok(vf_shape_spheroid(&s, 0.0, 0, 1, NULL) == VF_EINVAL, "spheroid v=0 rejected");
  tap_ok(vf_shape_spheroid(&s, NAN, 0, 1, NULL) == VF_EINVAL, "spheroid v=nan rejected");
  tap_ok(vf_shape_init(&s, VF_MAX_HARMONICS + 1, 0) == VF_ERANGE, "N beyond limit rejected");

  /* Resample: padding then truncation is the identity. */
  vf_shape a, b;
  vf_shape_init(&a, 6, 0);
  for (int j = 1; j <= 6; ++j) a.rho[j] = 1.0 / (j * j), a.z[j] = 0.5 / j;
  a.rho[1] = 1;
  b = a;
  vf_shape_resample(&b, 40);
  vf_shape_resample(&b, 6);
  int same = 1;
  for (int j = 0; j <= 6; ++j) same &= a.rho[j] == b.rho[j] && a.z[j] == b.z[j];
  tap_ok(same, "resample up and down is exact");

  /* Contour fit: a spheroid sampled uniformly in chord length is recovered with
   * geometric convergence in N (its chord-length parametrisation is not a
   * single harmonic, so we compare geometry, not coefficients). */
  const int m = 400;
  double rho[400], z[400];
  for (int k = 0; k < m; ++k) {
    double th = M_PI * k / (m - 1);
    rho[k] = 0.6 * sin(th);
    z[k] = 1.5 * cos(th);
  }
  double A = 0, prevA = 0;
  for (int N = 8; N <= 32; N += 12) {
    int st = vf_shape_fit_contour(&s, rho, z, m, N, 1);
    vf_observables o;
    vf_geometry_observables(&s, 256, &o);
    prevA = A;
    A = o.volume;
    tap_ok(st == VF_OK, "contour fit N=%d", N);
  }
  TAP_CLOSE(A, 4 * M_PI / 3 * 0.36 * 1.5, 2e-4, "contour fit volume (400 chord samples)");
  tap_ok(fabs(A - 4 * M_PI / 3 * 0.36 * 1.5) < fabs(prevA - 4 * M_PI / 3 * 0.36 * 1.5),
         "contour fit improves with N");
  /* Geometric least squares (vf_shape_fit_points) on 100 unevenly spaced points of the
   * same spheroid, no pole among them: the rms distance falls geometrically with N
   * (the parameters of the points are unknowns, so the series need not follow their
   * spacing), and the volume and the bending energy reach the closed forms. */
  {
    const int mp = 100;
    double pr[100], pz[100];
    for (int k = 0; k < mp; ++k) {
      const double th = M_PI * (k + 0.5 + 0.3 * sin(1.7 * k)) / mp;
      pr[k] = 0.6 * sin(th);
      pz[k] = 1.5 * cos(th);
    }
    double res[5], e24 = 0.0, v24 = 0.0;
    int st = 0;
    vf_shape f, prev;
    for (int q = 0; q < 5; ++q) { /* each N from the last one's fit */
      st |= vf_shape_fit_points(&f, pr, pz, mp, 8 + 4 * q, 1, q ? &prev : NULL, &res[q]);
      prev = f;
      vf_observables o;
      st |= vf_geometry_observables(&f, 0, &o);
      e24 = o.e;
      v24 = o.volume;
    }
    /* slope of log10(res) over N = 8..24 by least squares */
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (int q = 0; q < 5; ++q) {
      const double x = 8 + 4 * q, y = log10(res[q]);
      sx += x, sy += y, sxx += x * x, sxy += x * y;
    }
    const double slope = (5 * sxy - sx * sy) / (5 * sxx - sx * sx);
    int falling = 1;
    for (int q = 1; q < 5; ++q) falling = falling && res[q] < 0.5 * res[q - 1];
    tap_ok(st == 0 && falling && slope < -0.2,
           "geometric fit of 100 uneven points: rms distance %.1e, %.1e, %.1e, %.1e, %.1e at N = "
           "8..24 (slope %.3f per harmonic)",
           res[0], res[1], res[2], res[3], res[4], slope);
    /* the closed forms of the 0.6 x 1.5 spheroid: V = 4 pi/3 0.36 1.5; e for its
     * eccentricity from vf_shape_spheroid's exact N = 1 series of the same axes */
    vf_shape ex;
    vf_shape_init(&ex, 1, 1);
    ex.rho[1] = 0.3;
    ex.z[1] = 0.75;
    vf_observables oe;
    vf_geometry_observables(&ex, 0, &oe);
    TAP_CLOSE(v24, 4 * M_PI / 3 * 0.36 * 1.5, 1e-9, "  and at N = 24 the volume");
    TAP_CLOSE(e24, oe.e, 1e-8, "  and the bending energy (against the exact N = 1 series)");
  }
  /* Reparametrisation to the gauge's node distribution (S / L proportional to
   * 1 - G cos^2(pi tau)): the sphere in arc length is left as it is; a prolate is
   * the same curve afterwards (area, volume, L) with the target relative speed. */
  {
    vf_shape sp, sp0;
    vf_shape_sphere(&sp, 1.3, 8);
    sp0 = sp;
    int st = vf_shape_reparametrise(&sp, 0.0);
    double d = 0.0;
    for (int j = 0; j <= 8; ++j)
      d = fmax(d, fmax(fabs(sp.rho[j] - sp0.rho[j]), fabs(sp.z[j] - sp0.z[j])));
    tap_ok(st == VF_OK && d < 1e-14,
           "reparametrise: a sphere is uniform in arc length already (%.2e)", d);
    vf_shape pr;
    vf_shape_spheroid(&pr, 0.7, 0, 1, NULL);
    vf_shape_resample(&pr, 48);
    vf_observables o0, o1;
    vf_geometry_observables(&pr, 0, &o0);
    const double G = 0.8;
    st = vf_shape_reparametrise(&pr, G);
    vf_geometry_observables(&pr, 0, &o1);
    /* relative speed against the target on a fine set of points */
    double len = 0.0, e = 0.0;
    const int m = 400;
    double sp_[400];
    for (int i = 0; i < m; ++i) {
      double pt, zt;
      vf_shape_point(&pr, (i + 0.5) / m, NULL, NULL, &pt, &zt);
      sp_[i] = hypot(pt, zt);
      len += sp_[i] / m;
    }
    for (int i = 0; i < m; ++i) {
      const double c = cos(M_PI * (i + 0.5) / m);
      e = fmax(e, fabs(sp_[i] / len - (1.0 - G * c * c) / (1.0 - 0.5 * G)));
    }
    const double da = fabs(o1.area - o0.area) / o0.area,
                 dv = fabs(o1.volume - o0.volume) / o0.volume;
    const double dl = fabs(o1.half_length - o0.half_length) / o0.half_length;
    tap_ok(st == VF_OK && e < 1e-4 && da < 1e-8 && dv < 1e-8 && dl < 1e-8,
           "reparametrise a v = 0.7 spheroid (N = 48) to grading 0.8: relative speed on target to "
           "%.2e, area, volume, L unchanged to %.1e, %.1e, %.1e",
           e, da, dv, dl);
    tap_ok(vf_shape_reparametrise(&pr, 1.0) == VF_EINVAL, "reparametrise: grading 1 refused");
    /* idempotent: the output is within VF_REPARAMETRISE_THRESHOLD of its target, so a
     * second call leaves it alone (resampling again would only add truncation error) */
    vf_shape again = pr;
    double dev = 1.0;
    st = vf_shape_parametrisation_error(&pr, G, &dev) || vf_shape_reparametrise(&again, G);
    tap_ok(st == VF_OK && dev < VF_REPARAMETRISE_THRESHOLD && !memcmp(&again, &pr, sizeof pr),
           "reparametrise twice: the second call is the identity (deviation %.2e)", dev);
    /* the exact deviation of the uniformly parametrised sphere from the graded target:
     * speed pi against pi (1 - G cos^2(pi tau))/(1 - G/2), largest at the midpoint
     * tau = 1/(2M) nearest the pole (M = 8N + 64 cells, shape.h) */
    vf_shape sphere;
    vf_shape_sphere(&sphere, 1.0, 8);
    st = vf_shape_parametrisation_error(&sphere, G, &dev);
    const double c1 = cos(M_PI / (2.0 * (8 * 8 + 64)));
    const double exact = (1.0 - 0.5 * G) / (1.0 - G * c1 * c1) - 1.0;
    tap_ok(st == VF_OK && fabs(dev - exact) < 1e-12,
           "parametrisation error of the uniform sphere against grading 0.8: %.12f, exact %.12f",
           dev, exact);
  }
  return tap_done();
}
