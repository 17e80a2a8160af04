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
  profile->n_modes = 0;
  for (int k = 0; k < VF_GAUGE_MODES; ++k) profile->log_psi[k] = 0.0;
}

int vf_gauge_profile_check(const vf_gauge_profile *g) {
  if (!g) return VF_EINVAL;
  if (!(g->grading >= 0.0 && g->grading < 1.0)) return VF_EINVAL;
  if (!(g->neck_density >= 1.0 && g->neck_density <= 10.0)) return VF_EINVAL;
  if (!(g->neck_width > 0.0 && g->neck_width <= 0.2)) return VF_EINVAL;
  if (g->neck_density > 1.0 && !(g->neck_position > 0.0 && g->neck_position < 0.5))
    return VF_EINVAL;
  if (g->n_modes < 0 || g->n_modes > VF_GAUGE_MODES) return VF_EINVAL;
  for (int k = 0; k < g->n_modes; ++k)
    if (!isfinite(g->log_psi[k]) || fabs(g->log_psi[k]) > 50.0) return VF_EINVAL;
  return VF_OK;
}

double vf_gauge_profile_density(const vf_gauge_profile *g, double tau) {
  if (g->n_modes > 0) { /* the local profile: cos(pi k tau) by the Chebyshev recurrence */
    const double c1 = cos(M_PI * tau);
    double prev = 1.0, cur = c1, sum = g->log_psi[0];
    for (int k = 1; k < g->n_modes; ++k) {
      sum += g->log_psi[k] * cur;
      const double next = 2.0 * c1 * cur - prev;
      prev = cur;
      cur = next;
    }
    return exp(sum);
  }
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
    s += gauss_w[q] * vf_gauge_profile_density(g, a + (b - a) * 0.5 * (1.0 + gauss_x[q]));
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

/* The arc length s at the ends of M equal cells of tau (8-point Gauss on each) and the
 * signed meridian curvature (rho' z'' - z' rho'') / S^3 at their midpoints: s has M + 1
 * entries, kappa M.  Shared by the neck finder and the local profile. */
static int meridian_samples(const vf_shape *shape, int M, double *s, double *kappa) {
  double *tau = malloc((size_t)M * 9 * sizeof *tau);
  if (!tau) return VF_ENOMEM;
  for (int k = 0; k < M; ++k) {
    for (int q = 0; q < 8; ++q) tau[(size_t)k * 9 + q] = (k + 0.5 + 0.5 * gauss_x[q]) / M;
    tau[(size_t)k * 9 + 8] = (k + 0.5) / M;
  }
  vf_shape_curve cv;
  int st = vf_shape_curve_alloc(&cv, 9 * M);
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
  vf_shape_curve_free(&cv);
  free(tau);
  return st;
}

int vf_gauge_locate_neck(const vf_shape *shape, vf_gauge_profile *profile, double *arc_length) {
  if (!shape || vf_gauge_profile_check(profile)) return VF_EINVAL;
  if (!vf_shape_is_finite(shape)) return VF_ENONFINITE;
  const int M = 8 * shape->n_harmonics + 64;
  double *s = malloc((2 * (size_t)M + 1) * sizeof *s);
  if (!s) return VF_ENOMEM;
  double *kappa = s + M + 1;
  int st = meridian_samples(shape, M, s, kappa);
  const double L = st ? 0.0 : s[M];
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
  free(s);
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

/* The local length scale l(s) (gauge.h) at the midpoints of M cells of tau, the arc
 * length at the cell ends, then ln l projected on cos(pi k tau_new), tau_new(s) the
 * integral of ds / l normalised.  The projection is the midpoint rule in tau_new: its
 * coefficients are those of a profile close to l, which is all a target profile needs
 * to be (any smooth positive psi is a valid gauge); the taper makes it smooth. */
int vf_gauge_profile_local(const vf_shape *shape, vf_gauge_profile *profile) {
  if (!shape || !profile) return VF_EINVAL;
  if (!vf_shape_is_finite(shape)) return VF_ENONFINITE;
  const int M = 8 * shape->n_harmonics + 64 > 4000 ? 8 * shape->n_harmonics + 64 : 4000;
  const double growth = 1.0, cap = 0.3, taper = 25.0;
  double *s = malloc(3 * ((size_t)M + 1) * sizeof *s);
  if (!s) return VF_ENOMEM;
  double *ell = s + M + 1, *u = ell + M + 1;
  int st = meridian_samples(shape, M, s, ell);
  for (int k = 0; k < M && !st; ++k) /* the radius of curvature from the curvature */
    ell[k] = fabs(ell[k]) > 0.0 ? 1.0 / fabs(ell[k]) : INFINITY;
  const double L = st ? 0.0 : s[M];
  if (!st && !(L > 0.0 && isfinite(L))) st = VF_EBADSHAPE;
  if (!st) {
    for (int k = 0; k < M; ++k)
      if (!(ell[k] < cap * L)) ell[k] = cap * L;
    /* |dl/ds| <= growth: the lower envelope of the cones l_j + growth |s - s_j| */
    for (int k = 1; k < M; ++k)
      ell[k] = fmin(ell[k], ell[k - 1] + growth * 0.5 * (s[k + 1] - s[k - 1]));
    for (int k = M - 2; k >= 0; --k)
      ell[k] = fmin(ell[k], ell[k + 1] + growth * 0.5 * (s[k + 2] - s[k]));
    u[0] = 0.0;
    for (int k = 0; k < M; ++k) u[k + 1] = u[k] + (s[k + 1] - s[k]) / ell[k];
    const double U = u[M];
    if (!(U > 0.0 && isfinite(U))) st = VF_EBADSHAPE;
    vf_gauge_profile g;
    vf_gauge_profile_graded(&g, 0.0);
    g.n_modes = VF_GAUGE_MODES;
    for (int j = 0; j < VF_GAUGE_MODES && !st; ++j) {
      if (shape->symmetric && j % 2) continue; /* even about the equator */
      double a = 0.0;
      for (int k = 0; k < M; ++k) {
        const double t = 0.5 * (u[k] + u[k + 1]) / U, dt = (u[k + 1] - u[k]) / U;
        a += log(ell[k] / L) * cos(M_PI * j * t) * dt;
      }
      g.log_psi[j] = (j ? 2.0 : 1.0) * a * exp(-(j / taper) * (j / taper));
    }
    if (!st) st = vf_gauge_profile_check(&g);
    if (!st) *profile = g;
  }
  free(s);
  return st;
}

double vf_gauge_profile_distance(const vf_gauge_profile *a, const vf_gauge_profile *b) {
  enum { M = 1024 };
  double la = 0.0, lb = 0.0, d = 0.0;
  for (int i = 0; i < M; ++i) { /* the midpoint rule: spectral for an even, periodic psi */
    const double t = (i + 0.5) / M;
    la += vf_gauge_profile_density(a, t) / M;
    lb += vf_gauge_profile_density(b, t) / M;
  }
  const double shift = log(la / lb);
  for (int i = 0; i <= 256; ++i) {
    const double t = i / 256.0;
    d = fmax(d, fabs(log(vf_gauge_profile_density(a, t) / vf_gauge_profile_density(b, t)) - shift));
  }
  return d;
}
