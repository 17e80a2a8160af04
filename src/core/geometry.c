/* vesiflow: curvatures, bending force, integrals and observables (paper appendix A). */
#include "vesiflow/geometry.h"
#include "geometry_impl.h"
#include "vesiflow/status.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define GEOMETRY_FIELDS 16

int vf_geometry_alloc(vf_geometry *g, int n) {
  if (!g || n < 1) return VF_EINVAL;
  memset(g, 0, sizeof *g);
  double *b = calloc((size_t)GEOMETRY_FIELDS * (size_t)n, sizeof *b);
  if (!b) return VF_ENOMEM;
  g->n = n;
  double **fields[GEOMETRY_FIELDS] = {&g->rho,
                                      &g->z,
                                      &g->rho_tau,
                                      &g->z_tau,
                                      &g->speed,
                                      &g->normal_rho,
                                      &g->normal_z,
                                      &g->c1,
                                      &g->c2,
                                      &g->mean_curvature,
                                      &g->gaussian_curvature,
                                      &g->mean_curvature_s,
                                      &g->laplacian_h,
                                      &g->bending_force,
                                      &g->surface_weight,
                                      NULL};
  for (int k = 0; k < GEOMETRY_FIELDS - 1; ++k) *fields[k] = b + (size_t)k * n;
  return VF_OK;
}

int vf_geometry_grid_alloc(vf_grid *grid, vf_geometry *geometry, int n) {
  if (!grid || !geometry) return VF_EINVAL;
  int st = vf_grid_alloc(grid, n);
  if (st) return st;
  st = vf_geometry_alloc(geometry, n);
  if (st) vf_grid_free(grid);
  return st;
}

void vf_geometry_free(vf_geometry *g) {
  if (!g) return;
  free(g->rho);
  memset(g, 0, sizeof *g);
}

int vf_geometry_default_nodes(int n_harmonics) {
  int n = 4 * n_harmonics;
  if (n < 64) n = 64;
  if (n > VF_MAX_NODES) n = VF_MAX_NODES;
  return n;
}

int vf_geometry_compute(const vf_shape *shape, const vf_grid *grid, vf_geometry *g) {
  if (!shape || !grid || !g || g->n < grid->n) return VF_EINVAL;
  if (!vf_shape_is_finite(shape)) return VF_ENONFINITE;
  const int n = grid->n;
  if (shape->n_harmonics >= n) return VF_EINVAL;
  vf_shape_curve c;
  int st = vf_shape_curve_alloc(&c, n);
  if (st) return st;
  st = vf_shape_eval(shape, grid->tau, n, 2, &c);
  if (!st) st = vf_geometry_from_curve(&c, grid, g);
  vf_shape_curve_free(&c);
  return st;
}

/* The pointwise fields of the curve, up to the mean curvature, and the integrals. */
int vf__geometry_pointwise(const vf_shape_curve *curve, const vf_grid *grid, vf_geometry *g) {
  const int n = grid->n;
  const vf_shape_curve c = *curve;
  double area = 0.0, volume = 0.0, energy = 0.0;
  for (int i = 0; i < n; ++i) {
    const double p = c.rho[0][i], p1 = c.rho[1][i], p2 = c.rho[2][i];
    const double z1 = c.z[1][i], z2 = c.z[2][i];
    const double s = hypot(p1, z1);
    if (!(p > 0.0) || !(s > 0.0)) return VF_EBADSHAPE;
    g->rho[i] = p;
    g->z[i] = c.z[0][i];
    g->rho_tau[i] = p1;
    g->z_tau[i] = z1;
    g->speed[i] = s;
    g->normal_rho[i] = -z1 / s;
    g->normal_z[i] = p1 / s;
    g->c1[i] = (z1 * p2 - p1 * z2) / (s * s * s);
    g->c2[i] = -z1 / (p * s); /* interior node: p and z1 both carry sin(theta), no cancellation */
    g->mean_curvature[i] = g->c1[i] + g->c2[i];
    g->gaussian_curvature[i] = g->c1[i] * g->c2[i];
    g->surface_weight[i] = 2.0 * M_PI * p * s * grid->weight[i];
    area += g->surface_weight[i];
    volume -= M_PI * grid->weight[i] * p * p * z1; /* Z decreases with tau */
    energy += 0.5 * g->mean_curvature[i] * g->mean_curvature[i] * g->surface_weight[i];
  }
  g->area = area;
  g->volume = volume;
  g->energy = energy;
  g->e = energy / (8.0 * M_PI);
  g->reduced_volume = volume / (4.0 * M_PI / 3.0 * pow(area / (4.0 * M_PI), 1.5));
  return isfinite(area) && isfinite(volume) && isfinite(energy) ? VF_OK : VF_ENONFINITE;
}

/* The fields that need the tau-derivatives of H (h_tau, h_tautau, h_tau / sin(theta)
 * at the nodes, from its cosine series): the Laplacian of H and the bending force. */
void vf__geometry_finish(const vf_shape_curve *curve, const vf_grid *grid, const double *h_tau,
                         const double *h_tautau, const double *h_tau_over_sin, vf_geometry *g) {
  const int n = grid->n;
  const vf_shape_curve c = *curve;
  for (int i = 0; i < n; ++i) {
    const double s = g->speed[i], p1 = c.rho[1][i], z1 = c.z[1][i];
    const double s_tau = (p1 * c.rho[2][i] + z1 * c.z[2][i]) / s;
    const double p_over_sin = g->rho[i] / sin(grid->theta[i]);
    /* Lap H = (1/S^2) [H_tt + P_t H_t / P - S_t H_t / S], with H_t/P = (H_t/sin)/(P/sin). */
    g->laplacian_h[i] =
        (h_tautau[i] + p1 * h_tau_over_sin[i] / p_over_sin - s_tau * h_tau[i] / s) / (s * s);
    g->mean_curvature_s[i] = h_tau[i] / s;
    const double h = g->mean_curvature[i];
    g->bending_force[i] = 0.5 * h * h * h - 2.0 * h * g->gaussian_curvature[i] + g->laplacian_h[i];
  }
}

int vf_geometry_arc_length(const vf_grid *grid, const vf_geometry *g, const double *tau, int m,
                           double *s) {
  if (!grid || !g || !tau || !s || m < 0 || g->n < grid->n) return VF_EINVAL;
  const int n = grid->n;
  double *a = malloc((size_t)n * sizeof *a);
  if (!a) return VF_ENOMEM;
  int st = vf_grid_cosine_coefficients(grid, g->speed, a);
  for (int i = 0; i < m && !st; ++i) {
    if (!(tau[i] >= 0.0 && tau[i] <= 1.0)) {
      st = VF_EINVAL;
      break;
    }
    double sum = a[0] * tau[i];
    for (int k = 1; k < n; ++k) sum += a[k] * sin(k * M_PI * tau[i]) / (k * M_PI);
    s[i] = sum;
    if (!isfinite(sum)) st = VF_ENONFINITE;
  }
  free(a);
  return st;
}

int vf_geometry_from_curve(const vf_shape_curve *curve, const vf_grid *grid, vf_geometry *g) {
  if (!curve || !grid || !g || g->n < grid->n || curve->n < grid->n || curve->max_order < 2)
    return VF_EINVAL;
  const int n = grid->n;
  double *work = malloc(4 * (size_t)n * sizeof *work);
  if (!work) return VF_ENOMEM;
  double *h_tau = work + n, *h_tautau = work + 2 * n, *h_tau_over_sin = work + 3 * n;
  int st = vf__geometry_pointwise(curve, grid, g);
  if (st == VF_OK || st == VF_ENONFINITE) {
    /* H is even in tau: spectral derivatives from its cosine series. */
    vf_grid_derivatives(grid, g->mean_curvature, h_tau, h_tautau, h_tau_over_sin, work);
    vf__geometry_finish(curve, grid, h_tau, h_tautau, h_tau_over_sin, g);
  }
  free(work);
  return st;
}

/* P/sin(theta) and Z_tau/sin(theta) as Chebyshev U sums: finite at the poles. */
static void sine_quotients(const vf_shape *shape, double tau, double *p_over_sin,
                           double *ztau_over_sin) {
  const double x = cos(M_PI * tau);
  double u_prev = 0.0, u = 1.0; /* U_{-1} = 0, U_0 = 1 */
  double ps = 0.0, zs = 0.0;
  for (int j = 1; j <= shape->n_harmonics; ++j) {
    /* u = U_{j-1}(x) = sin(j theta)/sin(theta) */
    ps += 2.0 * shape->rho[j] * u;
    zs -= 2.0 * M_PI * j * shape->z[j] * u;
    const double next = 2.0 * x * u - u_prev;
    u_prev = u;
    u = next;
  }
  *p_over_sin = ps;
  *ztau_over_sin = zs;
}

int vf_geometry_curvatures_at(const vf_shape *shape, double tau, double *c1, double *c2) {
  if (!shape || !(tau >= 0.0 && tau <= 1.0)) return VF_EINVAL;
  double buf[11];
  vf_shape_curve c = {.n = 1, .tau = buf};
  for (int k = 0; k < 5; ++k) {
    c.rho[k] = buf + 1 + k;
    c.z[k] = buf + 6 + k;
  }
  int st = vf_shape_eval(shape, &tau, 1, 2, &c);
  if (st) return st;
  const double p1 = c.rho[1][0], p2 = c.rho[2][0], z1 = c.z[1][0], z2 = c.z[2][0];
  const double s = hypot(p1, z1);
  if (!(s > 0.0)) return VF_EBADSHAPE;
  double ps, zs;
  sine_quotients(shape, tau, &ps, &zs);
  if (ps == 0.0) return VF_EBADSHAPE;
  if (c1) *c1 = (z1 * p2 - p1 * z2) / (s * s * s);
  if (c2) *c2 = -zs / (ps * s);
  return VF_OK;
}

int vf_geometry_centre(vf_shape *shape) {
  if (!shape) return VF_EINVAL;
  vf_observables o;
  int st = vf_geometry_observables(shape, 0, &o);
  if (st) return st;
  shape->z[0] -= o.z_centroid;
  return VF_OK;
}

/* Distance of (r, z) from the ellipse (A sin t, C cos t), t in [0, pi]: Newton on
 * the stationarity condition g(t) = 0 of the squared distance, from the point's
 * elliptic angle. */
static double ellipse_distance(double A, double C, double r, double z) {
  double t = atan2(r / A, z / C);
  for (int it = 0; it < 40; ++it) {
    const double s = sin(t), c = cos(t);
    const double g = -A * r * c + C * z * s + (A * A - C * C) * s * c;
    const double dg = A * r * s + C * z * c + (A * A - C * C) * (c * c - s * s);
    if (!(dg > 0.0)) break; /* not at a minimum: keep the angle guess */
    double tn = t - g / dg;
    if (tn < 0.0) tn = 0.0;
    if (tn > M_PI) tn = M_PI;
    const double step = fabs(tn - t);
    t = tn;
    if (step < 1e-15) break;
  }
  return hypot(r - A * sin(t), z - C * cos(t));
}

int vf_geometry_spheroid_distance(const vf_shape *shape, int n_nodes, double *distance) {
  if (!shape || !distance) return VF_EINVAL;
  vf_observables o;
  int st = vf_geometry_observables(shape, n_nodes, &o);
  if (st) return st;
  vf_shape spheroid;
  double ratio; /* polar over equatorial semi-axis */
  st = vf_shape_spheroid(&spheroid, fmin(o.reduced_volume, 1.0), 0, 1, &ratio);
  if (st) return st;
  const double a = cbrt(3.0 * o.volume / (4.0 * M_PI));
  const double A = a / cbrt(ratio), C = A * ratio; /* A^2 C = a^3 */
  vf_grid grid;
  st = vf_grid_alloc(&grid, o.n_nodes);
  if (st) return st;
  double d = 0.0;
  for (int i = -1; i <= grid.n; ++i) {
    const double tau = i < 0 ? 0.0 : i == grid.n ? 1.0 : grid.tau[i];
    double r, z;
    st = vf_shape_point(shape, tau, &r, &z, NULL, NULL);
    if (st) break;
    d = fmax(d, ellipse_distance(A, C, fabs(r), z - o.z_centroid));
  }
  vf_grid_free(&grid);
  if (st) return st;
  *distance = d / a;
  return VF_OK;
}

/* Newton refinement of a stationary point of component `comp` (0: rho, 1: z) of the
 * meridian near tau0, kept inside [lo, hi]; returns the refined tau. */
static double refine_extremum(const vf_shape *shape, int comp, double tau0, double lo, double hi) {
  double buf[11];
  vf_shape_curve c = {.n = 1, .tau = buf};
  for (int k = 0; k < 5; ++k) {
    c.rho[k] = buf + 1 + k;
    c.z[k] = buf + 6 + k;
  }
  double t = tau0;
  for (int it = 0; it < 30; ++it) {
    vf_shape_eval(shape, &t, 1, 2, &c);
    const double d1 = comp ? c.z[1][0] : c.rho[1][0], d2 = comp ? c.z[2][0] : c.rho[2][0];
    if (d2 == 0.0) break;
    double tn = t - d1 / d2;
    if (tn < lo) tn = lo;
    if (tn > hi) tn = hi;
    if (fabs(tn - t) < 1e-15) {
      t = tn;
      break;
    }
    t = tn;
  }
  return t;
}

int vf_geometry_observables(const vf_shape *shape, int n_nodes, vf_observables *o) {
  if (!shape || !o) return VF_EINVAL;
  if (!vf_shape_is_finite(shape)) return VF_ENONFINITE;
  const int n = n_nodes > 0 ? n_nodes : vf_geometry_default_nodes(shape->n_harmonics);
  vf_grid grid;
  vf_geometry g;
  int st = vf_geometry_grid_alloc(&grid, &g, n);
  if (st) return st;
  st = vf_geometry_compute(shape, &grid, &g);
  if (st) goto done;
  vf_observables r;
  memset(&r, 0, sizeof r);
  r.area = g.area;
  r.volume = g.volume;
  r.reduced_volume = g.reduced_volume;
  r.energy = g.energy;
  r.e = g.e;
  r.n_harmonics = shape->n_harmonics;
  r.n_nodes = n;
  /* Volume moments about the centroid: int (z - zc)^k dV = -pi int P^2 (Z - zc)^k Z_tau dtau. */
  double m1 = 0.0;
  for (int i = 0; i < n; ++i)
    m1 -= M_PI * grid.weight[i] * g.rho[i] * g.rho[i] * g.z[i] * g.z_tau[i];
  r.z_centroid = m1 / g.volume;
  double m2 = 0.0, m3 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double dz = g.z[i] - r.z_centroid;
    const double w = -M_PI * grid.weight[i] * g.rho[i] * g.rho[i] * g.z_tau[i];
    m2 += w * dz * dz;
    m3 += w * dz * dz * dz;
  }
  r.asymmetry = m2 > 0.0 ? m3 / pow(m2, 1.5) : 0.0;
  /* Extent along z and largest radius: best sample (nodes and poles), then Newton. */
  double zt, zb;
  vf_shape_point(shape, 0.0, NULL, &zt, NULL, NULL);
  vf_shape_point(shape, 1.0, NULL, &zb, NULL, NULL);
  r.z_max = zt > zb ? zt : zb;
  r.z_min = zt < zb ? zt : zb;
  int imax = -1, imin = -1, irho = 0;
  for (int i = 0; i < n; ++i) {
    if (g.z[i] > r.z_max) r.z_max = g.z[i], imax = i;
    if (g.z[i] < r.z_min) r.z_min = g.z[i], imin = i;
    if (g.rho[i] > g.rho[irho]) irho = i;
  }
  const double h = 1.0 / n;
  if (imax >= 0) {
    double t = refine_extremum(shape, 1, grid.tau[imax], grid.tau[imax] - h, grid.tau[imax] + h);
    double z;
    vf_shape_point(shape, t, NULL, &z, NULL, NULL);
    if (z > r.z_max) r.z_max = z;
  }
  if (imin >= 0) {
    double t = refine_extremum(shape, 1, grid.tau[imin], grid.tau[imin] - h, grid.tau[imin] + h);
    double z;
    vf_shape_point(shape, t, NULL, &z, NULL, NULL);
    if (z < r.z_min) r.z_min = z;
  }
  {
    double t = refine_extremum(shape, 0, grid.tau[irho], grid.tau[irho] - h, grid.tau[irho] + h);
    double p;
    vf_shape_point(shape, t, &p, NULL, NULL, NULL);
    r.max_radius = p > g.rho[irho] ? p : g.rho[irho];
  }
  r.half_length = 0.5 * (r.z_max - r.z_min);
  /* Central radius: outermost crossing of the mid-plane z = (z_max + z_min)/2. */
  const double zmid = 0.5 * (r.z_max + r.z_min);
  double best = -1.0;
  double tprev = 0.0, fprev = zt - zmid;
  for (int i = 0; i <= n; ++i) {
    const double tcur = i < n ? grid.tau[i] : 1.0;
    const double fcur = (i < n ? g.z[i] : zb) - zmid;
    if (fprev == 0.0 || fprev * fcur < 0.0 || (fcur == 0.0 && i == n)) {
      double a = tprev, b = tcur, fa = fprev;
      for (int it = 0; it < 100 && b - a > 1e-16; ++it) { /* bisection: robust, 1e-16 in tau */
        const double m = 0.5 * (a + b);
        double zm;
        vf_shape_point(shape, m, NULL, &zm, NULL, NULL);
        if ((zm - zmid) * fa <= 0.0)
          b = m;
        else
          a = m, fa = zm - zmid;
      }
      double p;
      vf_shape_point(shape, 0.5 * (a + b), &p, NULL, NULL, NULL);
      if (p > best) best = p;
    }
    tprev = tcur;
    fprev = fcur;
  }
  r.central_radius = best > 0.0 ? best : 0.0;
  *o = r;
done:
  vf_geometry_free(&g);
  vf_grid_free(&grid);
  return st;
}

/* rho at tau (the series; no derivative needed) */
static double meridian_rho(const vf_shape *shape, double tau, double *z) {
  double rho = 0.0, zz = 0.0;
  vf_shape_point(shape, tau, &rho, &zz, NULL, NULL);
  if (z) *z = zz;
  return rho;
}

/* The extremum of rho bracketed by [a, c] around b (sign +1: a maximum, -1: a minimum),
 * by golden-section search to 1e-12 in tau. */
static vf_meridian_extremum meridian_extremum(const vf_shape *shape, double a, double c,
                                              double sign) {
  const double g = 0.5 * (3.0 - sqrt(5.0));
  double x1 = a + g * (c - a), x2 = c - g * (c - a);
  double f1 = sign * meridian_rho(shape, x1, NULL), f2 = sign * meridian_rho(shape, x2, NULL);
  while (c - a > 1e-12) {
    if (f1 > f2) {
      c = x2, x2 = x1, f2 = f1;
      x1 = a + g * (c - a);
      f1 = sign * meridian_rho(shape, x1, NULL);
    } else {
      a = x1, x1 = x2, f1 = f2;
      x2 = c - g * (c - a);
      f2 = sign * meridian_rho(shape, x2, NULL);
    }
  }
  vf_meridian_extremum e;
  e.tau = 0.5 * (a + c);
  e.rho = meridian_rho(shape, e.tau, &e.z);
  return e;
}

int vf_geometry_bulbs_and_necks(const vf_shape *shape, vf_meridian_extremum *bulbs, int *n_bulbs,
                                vf_meridian_extremum *necks, int *n_necks, int cap) {
  if (!shape || !n_bulbs || !n_necks || cap < 0 || (cap > 0 && (!bulbs || !necks)))
    return VF_EINVAL;
  if (!vf_shape_is_finite(shape)) return VF_EBADSHAPE;
  const int m = 16 * (shape->n_harmonics + 8);
  const double end = shape->symmetric ? 0.5 : 1.0;
  *n_bulbs = *n_necks = 0;
  /* samples at tau_k = end k / m; an interior extremum lies where the differences
   * change sign, and the mid-plane of a symmetric shape is one by symmetry */
  double prev = meridian_rho(shape, 0.0, NULL), cur = meridian_rho(shape, end / m, NULL);
  int last_was_bulb = 0;
  for (int k = 1; k <= m; ++k) {
    const double next = k < m ? meridian_rho(shape, end * (k + 1) / m, NULL) : prev;
    const int at_end = k == m && shape->symmetric;
    if (k == m && !shape->symmetric) break;
    const double d0 = cur - prev, d1 = next - cur;
    const double a = end * (k - 1) / m, c = k < m ? end * (k + 1) / m : end;
    if (at_end) {
      /* the mid-plane: a bulb if rho rises into it, a neck if it falls (between the
       * last bulb and its mirror image) */
      vf_meridian_extremum e;
      e.tau = 0.5;
      e.rho = meridian_rho(shape, 0.5, &e.z);
      if (d0 > 0.0) {
        if (*n_bulbs < cap) bulbs[*n_bulbs] = e;
        ++*n_bulbs;
      } else if (last_was_bulb) {
        if (*n_necks < cap) necks[*n_necks] = e;
        ++*n_necks;
      }
    } else if (d0 > 0.0 && d1 <= 0.0) {
      if (*n_bulbs < cap) bulbs[*n_bulbs] = meridian_extremum(shape, a, c, 1.0);
      ++*n_bulbs;
      last_was_bulb = 1;
    } else if (d0 < 0.0 && d1 >= 0.0 && last_was_bulb) {
      /* a neck only after a bulb: a minimum before any maximum is not one */
      vf_meridian_extremum e = meridian_extremum(shape, a, c, -1.0);
      if (*n_necks < cap) necks[*n_necks] = e;
      ++*n_necks;
      last_was_bulb = 0;
    }
    prev = cur, cur = next;
  }
  return VF_OK;
}
