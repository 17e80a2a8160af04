/* Paper appendix B: on a long cylindrical vesicle of radius R in extensional
 * flow (rate 1), away from the ends, v_z / z = rate / (4 ln(Ltilde / R) - 1)
 * on the membrane with Ltilde of the order of the length.  The shapes are long
 * cylinders with smooth ends, rho = R tanh(beta sin theta) / tanh(beta),
 * z = L cos theta (beta = 4: the radius is R to 1e-3 over the middle half). */
#include "tap.h"
#include "vesiflow/vesiflow.h"

static double centre_rate(double L, int n, double *flat) {
  const int N = 63, M = 8192;
  const double beta = 4.0;
  vf_shape sh;
  vf_shape_init(&sh, N, 1);
  sh.z[1] = 0.5 * L;
  for (int j = 1; j <= N; j += 2) {
    double a = 0.0;
    for (int i = 0; i < M; ++i) {
      const double t = (i + 0.5) * M_PI / M;
      a += tanh(beta * sin(t)) / tanh(beta) * sin(j * t);
    }
    sh.rho[j] = a / M;
  }
  vf_velocity_workspace ws;
  vf_velocity_result r;
  if (vf_velocity_workspace_alloc(&ws, n, 0) || vf_velocity_result_alloc(&r, n, 0)) return NAN;
  double k = NAN;
  if (vf_velocity_evaluate(&ws, &sh, 1.0, &r) == VF_OK) {
    double s = 0.0, lo = INFINITY, hi = -INFINITY;
    int c = 0;
    for (int i = 0; i < n; ++i) {
      const double z = ws.geo.z[i], q = r.v_z[i] / z;
      if (fabs(z) < L / 8) s += q, ++c;
      if (fabs(z) < L / 4) lo = fmin(lo, q), hi = fmax(hi, q);
    }
    k = s / c;
    *flat = (hi - lo) / k;
  }
  vf_velocity_result_free(&r);
  vf_velocity_workspace_free(&ws);
  return k;
}

/* Appendix B's profile across the middle of a long tube, half-length L = 100 R: v_z / (z rate)
 * = (3 - 2 x^2) / D inside, (1 + 4 ln x) / D outside, x = rho / R, D = 4 ln(Ltilde / R) - 1,
 * with D fitted (least squares over the profile).  The bending force left out (bending = 0):
 * the appendix's cylinder moves under its tension alone (on an exact cylinder the bending
 * force is a uniform pressure; on the smooth ends it is not).  Returns the largest
 * deviation from the fitted formula relative to its membrane value 1/D, and D (the
 * x = 10 end departs first: x R is no longer small against Ltilde). */
static double tube_profile(double *D_fit) {
  const int N = 127, M = 8192, n = 384;
  const double L = 100.0, beta = 8.0, z0 = 2.0;
  vf_shape sh;
  vf_shape_init(&sh, N, 1);
  sh.z[1] = 0.5 * L;
  for (int j = 1; j <= N; j += 2) {
    double a = 0.0;
    for (int i = 0; i < M; ++i) {
      const double t = (i + 0.5) * M_PI / M;
      a += tanh(beta * sin(t)) / tanh(beta) * sin(j * t);
    }
    sh.rho[j] = a / M;
  }
  static const double xs[] = {0.0, 0.2, 0.4, 0.6, 0.8, 1.25, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 10.0};
  enum { K = sizeof xs / sizeof xs[0] };
  double rho[K], z[K], ur[K], uz[K], g[K];
  for (int k = 0; k < K; ++k) {
    rho[k] = xs[k], z[k] = z0;
    g[k] = xs[k] < 1 ? 3 - 2 * xs[k] * xs[k] : 1 + 4 * log(xs[k]);
  }
  vf_velocity_workspace ws;
  vf_velocity_result r;
  vf_field field;
  if (vf_velocity_workspace_alloc(&ws, n, 0) || vf_velocity_result_alloc(&r, n, 0)) return NAN;
  ws.bending = 0.0;
  double dev = NAN;
  if (vf_velocity_evaluate(&ws, &sh, 1.0, &r) == VF_OK &&
      vf_field_alloc(&field, &ws, &r, 1.0) == VF_OK) {
    if (vf_field_velocity(&field, rho, z, K, NULL, ur, uz, NULL) == VF_OK) {
      double sqg = 0.0, sgg = 0.0;
      for (int k = 0; k < K; ++k) sqg += uz[k] / z0 * g[k], sgg += g[k] * g[k];
      const double b = sqg / sgg; /* 1/D */
      dev = 0.0;
      for (int k = 0; k < K; ++k) {
        printf("# x = %5.2f: v_z/z = %.6f, appendix B %.6f\n", xs[k], uz[k] / z0, b * g[k]);
        dev = fmax(dev, fabs(uz[k] / z0 - b * g[k]) / b);
      }
      *D_fit = 1.0 / b;
    }
    vf_field_free(&field);
  }
  vf_velocity_result_free(&r);
  vf_velocity_workspace_free(&ws);
  return dev;
}

int main(void) {
  const double Ls[3] = {10, 20, 40};
  double inv[3], lt[3];
  for (int i = 0; i < 3; ++i) {
    double flat;
    const double k = centre_rate(Ls[i], 192, &flat);
    inv[i] = 1.0 / k;
    lt[i] = exp(0.25 * (inv[i] + 1.0)); /* Ltilde / R from 1/k = 4 ln Ltilde - 1 */
    printf("# L/R = %g: v_z/z = %.8f, Ltilde/L = %.4f, spread over |z| < L/4 %.3g\n", Ls[i], k,
           lt[i] / Ls[i], flat);
    tap_ok(isfinite(k) && flat < 0.03, "L/R=%g: v_z/z uniform over the middle half: spread %.3g",
           Ls[i], flat);
    tap_ok(lt[i] / Ls[i] > 0.5 && lt[i] / Ls[i] < 2.0, "L/R=%g: Ltilde/L = %.4f is of order one",
           Ls[i], lt[i] / Ls[i]);
  }
  /* 1/v_z linear in ln L with the asymptotic slope 4, approached from below as
   * the ends' O(1/ln L) corrections fade */
  const double s1 = (inv[1] - inv[0]) / log(2.0), s2 = (inv[2] - inv[1]) / log(2.0);
  tap_ok(s1 > 3.0 && s2 > s1 && s2 < 4.0,
         "d(1/(v_z/z))/d ln L = %.3f (L 10->20), %.3f (20->40): tends to 4 from below", s1, s2);
  const double dev = fabs(inv[1] - 0.5 * (inv[0] + inv[2])) / (inv[2] - inv[0]);
  tap_ok(dev < 0.05, "1/(v_z/z) is linear in ln L to %.3g of its range over L/R = 10..40", dev);
  double D = NAN;
  const double dev_tube = tube_profile(&D);
  const double lt_tube = exp(0.25 * (D + 1.0)); /* Ltilde / R */
  tap_ok(dev_tube < 0.02,
         "L/R = 100: v_z/z across the tube at z = 2R is appendix B's profile to %.3g of "
         "its membrane value (D = %.4f fitted)",
         dev_tube, D);
  tap_ok(lt_tube / 100.0 > 0.5 && lt_tube / 100.0 < 2.0,
         "L/R = 100: the fitted Ltilde/L = %.4f is of order one", lt_tube / 100.0);
  return tap_done();
}
