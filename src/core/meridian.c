/* vesiflow: validity of the meridian (see meridian.h). */
#include "vesiflow/meridian.h"
#include "vesiflow/status.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void vf_meridian_limits_default(vf_meridian_limits *limits) {
  limits->pinch = 1e-3;
  limits->crowding = 1e3;
}

/* Orientation of the triangle (a, b, c): > 0 counter-clockwise. */
static double orient(const double *a, const double *b, const double *c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/* Proper crossing of segments pq and rs (each strictly crosses the other's line). */
static int segments_cross(const double *p, const double *q, const double *r, const double *s) {
  const double d1 = orient(r, s, p), d2 = orient(r, s, q);
  const double d3 = orient(p, q, r), d4 = orient(p, q, s);
  return ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) &&
         ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0));
}

int vf_meridian_check_geometry(const vf_geometry *g, const vf_grid *grid,
                               const vf_meridian_limits *limits, vf_meridian_check *check) {
  if (!g || !grid || !check || g->n < 3 || grid->n != g->n) return VF_EINVAL;
  vf_meridian_limits lim;
  vf_meridian_limits_default(&lim);
  if (limits) lim = *limits;
  const int n = g->n, m = n + 2; /* the nodes and the two poles */
  memset(check, 0, sizeof *check);
  check->neck_ratio = 1.0;
  /* Pinching: interior local minima of rho(tau). Near the poles rho grows from 0
   * monotonically, so those are no minima. */
  double rmax = 0.0;
  for (int i = 0; i < n; ++i) rmax = fmax(rmax, g->rho[i]);
  for (int i = 1; i + 1 < n; ++i)
    if (g->rho[i] <= g->rho[i - 1] && g->rho[i] <= g->rho[i + 1]) {
      /* the neck between nodes: vertex of the parabola through the three nodes */
      const double h = grid->tau[i + 1] - grid->tau[i];
      const double a = g->rho[i - 1], b = g->rho[i], c = g->rho[i + 1];
      const double curv = a - 2.0 * b + c;
      double x = 0.0, r = b;
      if (curv > 0.0) {
        x = 0.5 * (a - c) / curv; /* in node spacings, |x| <= 1/2 */
        r = b - 0.25 * (a - c) * x;
      }
      if (!(r > 0.0)) r = 0.0;
      r /= rmax;
      if (r < check->neck_ratio) {
        check->neck_ratio = r;
        check->tau_a = grid->tau[i] + x * h;
      }
    }
  /* The polygon: top pole, nodes, bottom pole, the poles closing it horizontally
   * onto the axis (the caps between a pole and its nearest node are flat to
   * O(h^2); only the crossing test uses them). */
  double *pt = malloc(2 * (size_t)m * sizeof *pt);
  if (!pt) return VF_ENOMEM;
  pt[0] = 0.0;
  pt[1] = g->z[0];
  for (int i = 0; i < n; ++i) {
    pt[2 * (i + 1)] = g->rho[i];
    pt[2 * (i + 1) + 1] = g->z[i];
  }
  pt[2 * (m - 1)] = 0.0;
  pt[2 * (m - 1) + 1] = g->z[n - 1];
  double smin = INFINITY, smax = 0.0;
  for (int i = 0; i + 1 < n; ++i) {
    const double d = hypot(g->rho[i + 1] - g->rho[i], g->z[i + 1] - g->z[i]);
    smin = fmin(smin, d);
    smax = fmax(smax, d);
  }
  check->spacing_ratio = smin > 0.0 ? smax / smin : INFINITY;
  /* Self-intersection: every pair of non-adjacent segments (O(m^2), m <= 1026:
   * well below one velocity evaluation), with a bounding-box rejection first. */
  int found = 0;
  for (int a = 0; a + 1 < m && !found; ++a) {
    const double *p = pt + 2 * a, *q = p + 2;
    const double xl = fmin(p[0], q[0]), xh = fmax(p[0], q[0]);
    const double yl = fmin(p[1], q[1]), yh = fmax(p[1], q[1]);
    for (int b = a + 2; b + 1 < m; ++b) {
      const double *r = pt + 2 * b, *s = r + 2;
      if (fmax(r[0], s[0]) < xl || fmin(r[0], s[0]) > xh || fmax(r[1], s[1]) < yl ||
          fmin(r[1], s[1]) > yh)
        continue;
      if (segments_cross(p, q, r, s)) {
        found = 1;
        check->tau_a = a == 0 ? 0.0 : grid->tau[a - 1];
        check->tau_b = b == 0 ? 0.0 : grid->tau[b - 1];
        break;
      }
    }
  }
  free(pt);
  if (found)
    check->fault = VF_MERIDIAN_SELF_INTERSECTION;
  else if (check->neck_ratio < lim.pinch)
    check->fault = VF_MERIDIAN_PINCHING;
  else if (!(check->spacing_ratio <= lim.crowding))
    check->fault = VF_MERIDIAN_NODE_CROWDING;
  return check->fault == VF_MERIDIAN_OK ? VF_OK : VF_EBADSHAPE;
}

int vf_meridian_describe(const vf_meridian_check *c, char *text, size_t size) {
  if (!c || !text || size == 0) return VF_EINVAL;
  switch (c->fault) {
  case VF_MERIDIAN_OK: snprintf(text, size, "valid meridian"); break;
  case VF_MERIDIAN_PINCHING:
    if (c->neck_ratio > 0.0)
      snprintf(text, size, "pinching: the neck at tau=%.3g has %.2e of the largest radius",
               c->tau_a, c->neck_ratio);
    else
      snprintf(text, size, "pinching: the neck at tau=%.3g closed", c->tau_a);
    break;
  case VF_MERIDIAN_SELF_INTERSECTION:
    snprintf(text, size, "self-intersecting meridian: the pieces at tau=%.3g and tau=%.3g cross",
             c->tau_a, c->tau_b);
    break;
  case VF_MERIDIAN_NODE_CROWDING:
    snprintf(text, size, "node crowding: node spacings differ by a factor %.3g", c->spacing_ratio);
    break;
  }
  return VF_OK;
}
