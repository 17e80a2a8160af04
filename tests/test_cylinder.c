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
  return tap_done();
}
