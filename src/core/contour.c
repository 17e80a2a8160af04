/* vesiflow: a shape from points along a meridian (contour.h). */
#include "vesiflow/contour.h"
#include "vesiflow/geometry.h"
#include "vesiflow/status.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Segments [a, b] and [c, d] cross (proper intersection; touching ends do not count). */
static int segments_cross(const double *a, const double *b, const double *c, const double *d) {
  const double d1 = (d[0] - c[0]) * (a[1] - c[1]) - (d[1] - c[1]) * (a[0] - c[0]);
  const double d2 = (d[0] - c[0]) * (b[1] - c[1]) - (d[1] - c[1]) * (b[0] - c[0]);
  const double d3 = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
  const double d4 = (b[0] - a[0]) * (d[1] - a[1]) - (b[1] - a[1]) * (d[0] - a[0]);
  return ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) &&
         ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0));
}

int vf_contour_fit(const double *rho_in, const double *z_in, int m, vf_shape *shape,
                   vf_contour_info *info, int *bad_point) {
  int bad = -1;
  if (bad_point) *bad_point = -1;
  if (!rho_in || !z_in || !shape || !info) return VF_EINVAL;
  if (m < 8) return VF_EINVAL;
  for (int k = 0; k < m; ++k)
    if (!isfinite(rho_in[k]) || !isfinite(z_in[k]) || rho_in[k] < 0.0) {
      if (bad_point) *bad_point = k;
      return VF_ENONFINITE;
    }
  memset(info, 0, sizeof *info);
  /* from the top pole down (the meridian's orientation, design.md) */
  info->reversed = z_in[0] < z_in[m - 1];
  double *buf = malloc(4 * (size_t)m * sizeof *buf);
  if (!buf) return VF_ENOMEM;
  double *rho = buf, *z = buf + m, *zc = buf + 2 * m;
  double rmax = 0.0, zmin = INFINITY, zmax = -INFINITY;
  for (int k = 0; k < m; ++k) {
    const int src = info->reversed ? m - 1 - k : k;
    rho[k] = rho_in[src];
    z[k] = z_in[src];
    rmax = fmax(rmax, rho[k]);
    zmin = fmin(zmin, z[k]);
    zmax = fmax(zmax, z[k]);
  }
  const double size = fmax(rmax, zmax - zmin);
  int st = VF_OK;
  if (!(rmax > 0.0) || rho[0] > 0.25 * rmax || rho[m - 1] > 0.25 * rmax) st = VF_EINVAL;
  for (int i = 0; i + 1 < m && !st; ++i)
    for (int j = i + 2; j + 1 < m && !st; ++j) {
      const double a[2] = {rho[i], z[i]}, b[2] = {rho[i + 1], z[i + 1]};
      const double c[2] = {rho[j], z[j]}, d[2] = {rho[j + 1], z[j + 1]};
      if (segments_cross(a, b, c, d)) {
        st = VF_EINVAL;
        bad = i;
      }
    }
  /* the ladder of N over general fits */
  static const int ladder[] = {8, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256, 384, 512};
  const int rungs = (int)(sizeof ladder / sizeof ladder[0]);
  vf_shape *fits = malloc(sizeof ladder / sizeof ladder[0] * sizeof *fits);
  double res[sizeof ladder / sizeof ladder[0]];
  if (!fits) st = VF_ENOMEM;
  int done = 0;
  for (int r = 0; r < rungs && !st; ++r) {
    const int N = ladder[r];
    if (2 * (N + 1) > m || N > VF_MAX_HARMONICS) break;
    st = vf_shape_fit_points(&fits[r], rho, z, m, N, 0, r > 0 ? &fits[r - 1] : NULL, &res[r]);
    if (st) break;
    done = r + 1;
    if (res[r] <= 1e-13 * size) break;
    if (r >= 2 && res[r] > 0.5 * res[r - 2]) break; /* no gain by half over two rungs */
  }
  if (!st && done == 0) st = VF_EINVAL; /* too few points for N = 8 */
  int pick = 0;
  if (!st) {
    double best = INFINITY;
    for (int r = 0; r < done; ++r) best = fmin(best, res[r]);
    while (pick < done - 1 && res[pick] > 2.0 * best) ++pick;
  }
  vf_shape fit;
  double fit_res = 0.0;
  int symmetric = 0;
  if (!st) {
    fit = fits[pick];
    fit_res = res[pick];
    /* the mirror-symmetric fit of the points centred between the poles */
    double zt, zb, dummy;
    vf_shape_point(&fit, 0.0, &dummy, &zt, NULL, NULL);
    vf_shape_point(&fit, 1.0, &dummy, &zb, NULL, NULL);
    const double mid = 0.5 * (zt + zb);
    for (int k = 0; k < m; ++k) zc[k] = z[k] - mid;
    vf_shape sym, from;
    double sres;
    /* from the general fit's symmetric part, shifted likewise */
    vf_shape_init(&from, fit.n_harmonics, 1);
    for (int j = 1; j <= fit.n_harmonics; j += 2) from.rho[j] = fit.rho[j], from.z[j] = fit.z[j];
    if (vf_shape_fit_points(&sym, rho, zc, m, ladder[pick], 1, &from, &sres) == VF_OK &&
        sres <= 1.5 * fit_res + 1e-14 * size) {
      fit = sym;
      fit_res = sres;
      symmetric = 1;
    }
  }
  vf_observables o;
  double e_prev = NAN;
  if (!st) st = vf_geometry_observables(&fit, 0, &o);
  if (!st && done > 1) { /* e at the neighbouring rung: below, or above the first */
    vf_observables op;
    if (vf_geometry_observables(&fits[pick > 0 ? pick - 1 : 1], 0, &op) == VF_OK) e_prev = op.e;
  }
  if (!st) {
    const double a = cbrt(3.0 * o.volume / (4.0 * M_PI));
    if (!(a > 0.0) || !isfinite(a)) st = VF_ENONFINITE;
    if (!st) st = vf_shape_scale(&fit, 1.0 / a);
    if (!st && !symmetric) st = vf_geometry_centre(&fit);
    if (symmetric) fit.z[0] = 0.0;
    if (!st) {
      info->n_harmonics = fit.n_harmonics;
      info->symmetric = symmetric;
      info->residual = fit_res / a;
      info->scale = a;
      info->e = o.e;
      info->e_error = isfinite(e_prev) ? fabs(o.e - e_prev) : NAN;
      *shape = fit;
    }
  }
  free(buf);
  free(fits);
  if (bad_point) *bad_point = bad;
  return st;
}
