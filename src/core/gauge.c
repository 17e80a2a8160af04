/* vesiflow: the target profile of the tangential gauge (gauge.h). */
#include "vesiflow/gauge.h"
#include "gauss_impl.h"
#include "vesiflow/status.h"

#include <math.h>
#include <stdlib.h>

void vf_gauge_profile_graded(vf_gauge_profile *profile, double grading) {
  if (!profile) return;
  profile->grading = grading;
  profile->neck_density = 1.0;
  profile->neck_position = 0.25;
  profile->neck_width = VF_GAUGE_NECK_WIDTH;
}

int vf_gauge_profile_check(const vf_gauge_profile *g) {
  if (!g) return VF_EINVAL;
  if (!(g->grading >= 0.0 && g->grading < 1.0)) return VF_EINVAL;
  if (!(g->neck_density >= 1.0 && g->neck_density <= 10.0)) return VF_EINVAL;
  if (!(g->neck_width > 0.0 && g->neck_width <= 0.2)) return VF_EINVAL;
  if (g->neck_density > 1.0 && !(g->neck_position > 0.0 && g->neck_position < 0.5))
    return VF_EINVAL;
  return VF_OK;
}

double vf_gauge_psi(const vf_gauge_profile *g, double tau) {
  const double c = cos(M_PI * tau), graded = 1.0 - g->grading * c * c;
  if (g->neck_density == 1.0) return graded;
  const double tn = g->neck_position, w = g->neck_width;
  /* the centres +-tau_n and 1 +- tau_n and their images shifted by 2 k, |k| <= 2: the
   * nearest image left out is 3 from [0, 1], 4 exp(-6 / w) < 1e-12 for w <= 0.2 */
  const double centres[4] = {tn, -tn, 1.0 - tn, 1.0 + tn};
  double bump = 0.0;
  for (int k = -2; k <= 2; ++k)
    for (int m = 0; m < 4; ++m) {
      const double x = (tau - centres[m] - 2.0 * k) / w;
      if (fabs(x) < 40.0) {
        const double h = 1.0 / cosh(x);
        bump += h * h;
      }
    }
  return 1.0 / (1.0 / graded + (g->neck_density - 1.0) * bump);
}

/* int_a^b psi by 8-point Gauss-Legendre */
static double psi_integral(const vf_gauge_profile *g, double a, double b) {
  double s = 0.0;
  for (int q = 0; q < 8; ++q)
    s += gauss_w[q] * vf_gauge_psi(g, a + (b - a) * 0.5 * (1.0 + gauss_x[q]));
  return 0.5 * (b - a) * s;
}

int vf_gauge_cumulative(const vf_gauge_profile *g, const double *t, int m, double *psi_cum) {
  if (vf_gauge_profile_check(g) || !t || !psi_cum || m < 1) return VF_EINVAL;
  for (int i = 0; i < m; ++i)
    if (!(t[i] >= 0.0 && t[i] <= 1.0)) return VF_EINVAL;
  const int M = 8 * m + 256;
  double *cells = malloc(((size_t)M + 1) * sizeof *cells);
  if (!cells) return VF_ENOMEM;
  cells[0] = 0.0;
  for (int k = 0; k < M; ++k)
    cells[k + 1] = cells[k] + psi_integral(g, (double)k / M, (k + 1.0) / M);
  const double total = cells[M];
  for (int i = 0; i < m; ++i) {
    int k = (int)(t[i] * M);
    if (k > M - 1) k = M - 1;
    psi_cum[i] = (cells[k] + psi_integral(g, (double)k / M, t[i])) / total;
  }
  free(cells);
  return isfinite(total) && total > 0.0 ? VF_OK : VF_ENONFINITE;
}

int vf_gauge_locate_neck(const vf_shape *shape, vf_gauge_profile *profile, double *arc_length) {
  if (!shape || vf_gauge_profile_check(profile)) return VF_EINVAL;
  if (!vf_shape_is_finite(shape)) return VF_ENONFINITE;
  /* the signed meridian curvature (rho' z'' - z' rho'') / S^3 at the midpoints of M
   * cells on [0, 1], the arc length by Gauss on each cell */
  const int M = 8 * shape->n_harmonics + 64;
  vf_curve cv;
  double *tau = malloc(((size_t)M * 9 + 2 * ((size_t)M + 1)) * sizeof *tau);
  if (!tau) return VF_ENOMEM;
  double *s = tau + 9 * (size_t)M, *kappa = s + M + 1;
  for (int k = 0; k < M; ++k)
    for (int q = 0; q < 8; ++q) tau[(size_t)k * 9 + q] = (k + 0.5 + 0.5 * gauss_x[q]) / M;
  for (int k = 0; k < M; ++k) tau[(size_t)k * 9 + 8] = (k + 0.5) / M;
  int st = vf_curve_alloc(&cv, 9 * M);
  if (st) {
    free(tau);
    return st;
  }
  st = vf_shape_eval(shape, tau, 9 * M, 2, &cv);
  s[0] = 0.0;
  for (int k = 0; k < M && !st; ++k) {
    double a = 0.0;
    for (int q = 0; q < 8; ++q) {
      const size_t i = (size_t)k * 9 + q;
      a += gauss_w[q] * hypot(cv.rho[1][i], cv.z[1][i]);
    }
    s[k + 1] = s[k] + 0.5 * a / M;
    const size_t i = (size_t)k * 9 + 8;
    const double rt = cv.rho[1][i], zt = cv.z[1][i], sp = hypot(rt, zt);
    kappa[k] = (rt * cv.z[2][i] - zt * cv.rho[2][i]) / (sp * sp * sp);
  }
  const double L = s[M];
  double sn = -1.0;
  if (!st) {
    /* the pole's sign, then the largest curvature of the other sign on the upper half */
    const double pole = kappa[0] >= 0.0 ? 1.0 : -1.0;
    double best = 0.0;
    for (int k = 0; k < M / 2; ++k)
      if (-pole * kappa[k] > best) {
        best = -pole * kappa[k];
        sn = 0.5 * (s[k] + s[k + 1]);
      }
    if (sn < 0.0) st = VF_EDOMAIN;
  }
  vf_curve_free(&cv);
  free(tau);
  if (st) return st;
  if (!(L > 0.0 && isfinite(L))) return VF_EBADSHAPE;
  /* Psi(tau; tau_n = tau) - s_n / L changes sign on (0, 1/2): bisection */
  vf_gauge_profile g = *profile;
  double lo = 1e-6, hi = 0.5 - 1e-6;
  for (int it = 0; it < 60 && !st; ++it) {
    const double mid = 0.5 * (lo + hi);
    double f;
    g.neck_position = mid;
    st = vf_gauge_cumulative(&g, &mid, 1, &f);
    if (f > sn / L)
      hi = mid;
    else
      lo = mid;
  }
  if (st) return st;
  profile->neck_position = 0.5 * (lo + hi);
  if (arc_length) *arc_length = sn;
  return VF_OK;
}
