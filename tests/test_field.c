/* The flow field off the membrane (field.h) against exact results: the single
 * layer of a uniform normal density vanishes everywhere; a uniform axial
 * density on a sphere gives the translating-sphere flow (uniform inside);
 * continuity onto the membrane velocity; convergence in the node count; the
 * far field of a force-free vesicle; bad input. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* The field of the density f = c0 n + F e_z on `shape` at n nodes. */
static int density_field(const vf_shape *shape, int n, double c0, double F, double rate,
                         vf_field *field, vf_geometry *geo_out) {
  vf_grid grid;
  vf_geometry geo;
  int st = vf_geometry_grid_alloc(&grid, &geo, n);
  if (st) return st;
  st = vf_geometry_compute(shape, &grid, &geo);
  double *f = malloc(2 * (size_t)n * sizeof *f);
  for (int i = 0; i < n && !st; ++i) {
    f[i] = c0 * geo.normal_rho[i];
    f[n + i] = c0 * geo.normal_z[i] + F;
  }
  if (!st) st = vf_field_from_density(field, shape, n, f, NULL, rate);
  free(f);
  if (geo_out && !st) {
    *geo_out = geo;
  } else {
    vf_geometry_free(&geo);
  }
  vf_grid_free(&grid);
  return st;
}

/* Points inside, outside and near (distance d along the normal at node i) a meridian. */
static int test_points(const vf_geometry *g, double *rho, double *z) {
  static const double d[] = {-0.3, -1e-2, -1e-4, -1e-7, 1e-7, 1e-4, 1e-2, 0.3, 2.0};
  const int nd = (int)(sizeof d / sizeof d[0]);
  int m = 0;
  for (int k = 0; k < 3; ++k) {
    const int i = (k + 1) * g->n / 5 + k; /* three nodes, off the mid-plane */
    for (int j = 0; j < nd; ++j) {
      rho[m] = g->rho[i] + d[j] * g->normal_rho[i];
      z[m] = g->z[i] + d[j] * g->normal_z[i];
      m++;
    }
  }
  rho[m] = 0.0; /* the centre, and on the axis beyond the top pole */
  z[m++] = 0.0;
  rho[m] = 0.0;
  z[m++] = g->z[0] + 1e-3;
  rho[m] = 5.0;
  z[m++] = -3.0;
  return m;
}

static double max_abs2(const double *a, const double *b, int m) {
  double e = 0.0;
  for (int k = 0; k < m; ++k) e = fmax(e, hypot(a[k], b[k]));
  return e;
}

/* The exterior flow of a sphere of radius a translating with U e_z (Stokeslet plus
 * source doublet), which is the single layer of the uniform density F e_z with
 * U = 2 a F / 3 (eta = 1). */
static void sphere_flow(double a, double U, double rho, double z, double *ur, double *uz) {
  const double r2 = rho * rho + z * z, r = sqrt(r2);
  if (r <= a) {
    *ur = 0.0;
    *uz = U;
    return;
  }
  const double xu = z * U, r3 = r2 * r, r5 = r3 * r2;
  const double c1 = 0.75 * a, c2 = 0.25 * a * a * a;
  *ur = c1 * rho * xu / r3 - 3.0 * c2 * rho * xu / r5;
  *uz = c1 * (U / r + z * xu / r3) + c2 * (U / r3 - 3.0 * z * xu / r5);
}

int main(void) {
  gsl_set_error_handler_off();
  double rho[64], z[64], ur[64], uz[64];
  vf_field_info info;

  /* 1. int S . n dl = 0 over any closed meridian, at any point (Pozrikidis 1992,
   * eq. 2.3.x: the pressure of a uniform normal traction balances it). */
  vf_shape sph, sphd;
  vf_shape_sphere(&sph, 1.0, 3);
  vf_shape_spheroid(&sphd, 0.8, 0, 8, NULL);
  const vf_shape *shapes[2] = {&sph, &sphd};
  const char *names[2] = {"sphere", "prolate spheroid v=0.8"};
  const int nodes[2] = {32, 64};
  for (int s = 0; s < 2; ++s) {
    vf_field fd;
    vf_geometry geo;
    int st = density_field(shapes[s], nodes[s], 1.0, 0.0, 0.0, &fd, &geo);
    const int m = st ? 0 : test_points(&geo, rho, z);
    if (!st) st = vf_field_velocity(&fd, rho, z, m, NULL, ur, uz, &info);
    const double e = st ? INFINITY : max_abs2(ur, uz, m);
    tap_ok(st == 0 && e < 1e-11,
           "%s: single layer of the normal vanishes at %d points (inside, outside, down to "
           "1e-7 from the membrane): max |u| %.2e (%ld kernels)",
           names[s], m, e, info.kernel_evaluations);
    if (!st) vf_geometry_free(&geo);
    vf_field_free(&fd);
  }

  /* 2. The uniform density F e_z on a sphere: u = 2 a F / 3 inside (from the
   * mean of the Oseen tensor over a sphere, 16 pi a / 3), the translating
   * sphere's flow outside. */
  {
    const double a = 1.3, F = 0.7, U = 2.0 * a * F / 3.0;
    vf_shape sa;
    vf_shape_sphere(&sa, a, 3);
    vf_field fd;
    int st = density_field(&sa, 32, 0.0, F, 0.0, &fd, NULL);
    static const double rr[] = {0.0, 0.5, 0.9, 0.999, 0.99999, 1.00001, 1.001, 1.1, 1.5, 3.0, 10.0};
    static const double ang[] = {0.0, 0.4, 1.1, 1.9, 2.9};
    int m = 0;
    for (int i = 0; i < 11; ++i)
      for (int j = 0; j < 5; ++j) {
        rho[m] = a * rr[i] * sin(ang[j]);
        z[m] = a * rr[i] * cos(ang[j]);
        m++;
      }
    if (!st) st = vf_field_velocity(&fd, rho, z, m, NULL, ur, uz, &info);
    double ein = 0.0, eout = 0.0;
    for (int k = 0; k < m && !st; ++k) {
      double er, ez;
      sphere_flow(a, U, rho[k], z[k], &er, &ez);
      const double e = hypot(ur[k] - er, uz[k] - ez) / U;
      if (hypot(rho[k], z[k]) < a)
        ein = fmax(ein, e);
      else
        eout = fmax(eout, e);
    }
    tap_ok(st == 0 && ein < 1e-11, "sphere, uniform F e_z: u = 2aF/3 inside, max rel. error %.2e",
           ein);
    tap_ok(st == 0 && eout < 1e-11,
           "sphere, uniform F e_z: translating-sphere flow outside (r/a = 1.00001..10), max rel. "
           "error %.2e",
           eout);
    /* accuracy and cost against the distance from the membrane (outside, at
     * 40 degrees from the axis) */
    char line[400] = "";
    double eworst = 0.0;
    for (int j = 1; j <= 9 && !st; j += 2) {
      const double r = a * (1.0 + pow(10.0, -j)), x = r * sin(0.7), y = r * cos(0.7);
      double u, w, er, ez;
      st = vf_field_velocity(&fd, &x, &y, 1, NULL, &u, &w, &info);
      sphere_flow(a, U, x, y, &er, &ez);
      const double e = hypot(u - er, w - ez) / U;
      eworst = fmax(eworst, e);
      const size_t len = strlen(line);
      snprintf(line + len, sizeof line - len, " d/a = 1e-%d: %.0e, %ld;", j, e,
               info.kernel_evaluations);
    }
    tap_ok(st == 0 && eworst < 1e-11, "near the sphere (n = 32), error and kernels:%s", line);
    vf_field_free(&fd);
  }

  /* 3. A real state: the v = 0.8 spheroid at rate 1.  The field tends to the
   * membrane velocity from both sides, linearly in the distance. */
  vf_flow flow;
  vf_flow_alloc(&flow, 64);
  vf_shape ds;
  vf_flow_info finfo;
  int st = vf_flow_velocity(&flow, &sphd, 1.0, &ds, &finfo);
  vf_field fd;
  if (!st) st = vf_field_alloc(&fd, &flow.workspace, &flow.result, 1.0);
  tap_ok(st == 0, "field of the spheroid at rate 1 (n = %d)", flow.n_nodes);
  {
    const vf_geometry *g = &flow.workspace.geo;
    const vf_velocity_result *r = &flow.result;
    static const double dd[] = {1e-1, 1e-2, 1e-3, 1e-4, 1e-6, 1e-8};
    double err[2][6];
    int monotone = 1;
    for (int side = 0; side < 2; ++side)
      for (int j = 0; j < 6; ++j) {
        double e = 0.0;
        for (int i = 3; i < g->n; i += 9) {
          const double d = side ? dd[j] : -dd[j];
          double x = g->rho[i] + d * g->normal_rho[i], y = g->z[i] + d * g->normal_z[i], u, w;
          if (vf_field_velocity(&fd, &x, &y, 1, NULL, &u, &w, NULL)) e = INFINITY;
          e = fmax(e, hypot(u - r->v_rho[i], w - r->v_z[i]));
        }
        err[side][j] = e;
        if (j > 0 && !(e < err[side][j - 1])) monotone = 0;
      }
    const double lin0 = err[0][5] / dd[5] / (err[0][4] / dd[4]) - 1.0;
    const double lin1 = err[1][5] / dd[5] / (err[1][4] / dd[4]) - 1.0;
    tap_ok(st == 0 && monotone && err[0][5] < 1e-6 && err[1][5] < 1e-6,
           "continuity onto the membrane velocity: max |u - v| at d = 1e-1..1e-8 inside %.1e %.1e "
           "%.1e %.1e %.1e %.1e, outside %.1e %.1e %.1e %.1e %.1e %.1e",
           err[0][0], err[0][1], err[0][2], err[0][3], err[0][4], err[0][5], err[1][0], err[1][1],
           err[1][2], err[1][3], err[1][4], err[1][5]);
    tap_ok(fabs(lin0) < 1e-2 && fabs(lin1) < 1e-2,
           "the approach is linear in d: max |u - v| / d at d = 1e-8 against 1e-6: %.1e, %.1e "
           "relative",
           lin0, lin1);
    /* The jump of the normal derivative across a single layer is -f_t / eta (f_t
     * the tangential part of the force density: the traction jumps by -f, the
     * pressure by f . n), so (u(x0 + d n) + u(x0 - d n) - 2 v(x0)) / d -> -f_t. */
    double *f = malloc(2 * (size_t)g->n * sizeof *f), jerr[2] = {0.0, 0.0}, fscale = 0.0;
    st = vf_velocity_force_density(&flow.workspace, r, f);
    static const double dj[2] = {1e-4, 1e-6};
    for (int i = 2; i < g->n && !st; i += 5) {
      const double nr = g->normal_rho[i], nz = g->normal_z[i];
      const double fn = f[i] * nr + f[g->n + i] * nz;
      const double ftr = f[i] - fn * nr, ftz = f[g->n + i] - fn * nz;
      fscale = fmax(fscale, hypot(ftr, ftz));
      for (int k = 0; k < 2; ++k) {
        double x[2] = {g->rho[i] + dj[k] * nr, g->rho[i] - dj[k] * nr};
        double y[2] = {g->z[i] + dj[k] * nz, g->z[i] - dj[k] * nz}, u[2], w[2];
        st |= vf_field_velocity(&fd, x, y, 2, NULL, u, w, NULL);
        const double jr = (u[0] + u[1] - 2.0 * r->v_rho[i]) / dj[k];
        const double jz = (w[0] + w[1] - 2.0 * r->v_z[i]) / dj[k];
        jerr[k] = fmax(jerr[k], hypot(jr + ftr, jz + ftz));
      }
    }
    free(f);
    tap_ok(st == 0 && jerr[1] < 1e-4 * fscale && jerr[1] < 0.05 * jerr[0],
           "jump of du/dn across the membrane = -f_t: error %.2e at d = 1e-4, %.2e at d = 1e-6 "
           "(max |f_t| %.2f)",
           jerr[0], jerr[1], fscale);
    /* the same at points on the membrane (snapped) and the two-sided average */
    double x = g->rho[5], y = g->z[5], u, w;
    st = vf_field_velocity(&fd, &x, &y, 1, NULL, &u, &w, &info);
    tap_ok(st == 0 && info.snapped == 1 && hypot(u - r->v_rho[5], w - r->v_z[5]) < 1e-12,
           "a point on the membrane takes the node velocity: %.2e",
           hypot(u - r->v_rho[5], w - r->v_z[5]));
    /* the rule's own tolerance: tight against default near the membrane */
    vf_field_options tight;
    vf_field_options_default(&tight);
    tight.tolerance = 1e-14;
    const int m = test_points(g, rho, z);
    double ur2[64], uz2[64];
    st = vf_field_velocity(&fd, rho, z, m, NULL, ur, uz, &info);
    const long kdef = info.kernel_evaluations;
    if (!st) st = vf_field_velocity(&fd, rho, z, m, &tight, ur2, uz2, &info);
    double e = 0.0;
    for (int k = 0; k < m; ++k) e = fmax(e, hypot(ur[k] - ur2[k], uz[k] - uz2[k]));
    tap_ok(st == 0 && e < 1e-10 * fd.vscale,
           "tolerance 1e-10 against 1e-14 at %d points: max difference %.2e (%ld vs %ld kernels)",
           m, e, kdef, info.kernel_evaluations);
  }

  /* 4. Convergence in n at fixed points, against n = 160. */
  {
    static const int ns[] = {24, 32, 40, 48, 64};
    const double px[4] = {0.3, 0.75, 1.2, 0.0}, pz[4] = {0.2, 0.9, -0.4, 1.8};
    double ref_r[4], ref_z[4], diff[5] = {0};
    vf_flow fl;
    vf_flow_alloc(&fl, 160);
    vf_field fr;
    st = vf_flow_velocity(&fl, &sphd, 1.0, &ds, &finfo);
    if (!st) st = vf_field_alloc(&fr, &fl.workspace, &fl.result, 1.0);
    if (!st) st = vf_field_velocity(&fr, px, pz, 4, NULL, ref_r, ref_z, NULL);
    vf_field_free(&fr);
    vf_flow_free(&fl);
    int falling = st == 0;
    for (int k = 0; k < 5 && !st; ++k) {
      vf_flow_alloc(&fl, ns[k]);
      double a[4], b[4];
      st = vf_flow_velocity(&fl, &sphd, 1.0, &ds, &finfo);
      if (!st) st = vf_field_alloc(&fr, &fl.workspace, &fl.result, 1.0);
      if (!st) st = vf_field_velocity(&fr, px, pz, 4, NULL, a, b, NULL);
      diff[k] = 0.0;
      for (int j = 0; j < 4; ++j) diff[k] = fmax(diff[k], hypot(a[j] - ref_r[j], b[j] - ref_z[j]));
      if (k > 0 && !(diff[k] < 0.5 * diff[k - 1] || diff[k] < 1e-12)) falling = 0;
      vf_field_free(&fr);
      vf_flow_free(&fl);
    }
    tap_ok(st == 0 && falling && diff[4] < 2e-8,
           "convergence in n (against n = 160): n = 24 %.1e, 32 %.1e, 40 %.1e, 48 %.1e, 64 %.1e",
           diff[0], diff[1], diff[2], diff[3], diff[4]);
  }

  /* 5. Far field: force free, so the disturbance decays like 1/r^2. */
  {
    const vf_geometry *g = &flow.workspace.geo;
    double *f = malloc(2 * (size_t)g->n * sizeof *f), Fz = 0.0, Fabs = 0.0;
    st = vf_velocity_force_density(&flow.workspace, &flow.result, f);
    for (int i = 0; i < g->n; ++i) {
      Fz += f[g->n + i] * g->surface_weight[i];
      Fabs += hypot(f[i], f[g->n + i]) * g->surface_weight[i];
    }
    free(f);
    tap_ok(st == 0 && fabs(Fz) < 1e-10 * Fabs, "total force on the fluid %.2e (of int |f| = %.3f)",
           Fz, Fabs);
    const double R[4] = {10.0, 20.0, 40.0, 80.0}, th = 0.5;
    double dist[4];
    for (int k = 0; k < 4; ++k) {
      double x = R[k] * sin(th), y = R[k] * cos(th), u, w;
      st |= vf_field_velocity(&fd, &x, &y, 1, NULL, &u, &w, NULL);
      dist[k] = hypot(u + 0.5 * x, w - y) * R[k] * R[k];
    }
    tap_ok(st == 0 && fabs(dist[3] / dist[2] - 1.0) < 0.02 && fabs(dist[2] / dist[1] - 1.0) < 0.05,
           "r^2 |u - u_ext| at r = 10, 20, 40, 80: %.5f %.5f %.5f %.5f (tends to a constant)",
           dist[0], dist[1], dist[2], dist[3]);
  }

  /* 6. An equilibrium at rest: f is a uniform pressure's normal traction, so
   * the field vanishes everywhere (the membrane does not move). */
  {
    vf_equilibrium eq;
    vf_flow fl;
    vf_flow_alloc(&fl, 0);
    vf_field fe;
    st = vf_equilibrium_solve(0.7, VF_BRANCH_PROLATE, NULL, NULL, &eq);
    if (!st) st = vf_flow_velocity(&fl, &eq.shape, 0.0, &ds, &finfo);
    if (!st) st = vf_field_alloc(&fe, &fl.workspace, &fl.result, 0.0);
    const int m = st ? 0 : test_points(&fl.workspace.geo, rho, z);
    if (!st) st = vf_field_velocity(&fe, rho, z, m, NULL, ur, uz, &info);
    const double e = st ? INFINITY : max_abs2(ur, uz, m);
    tap_ok(st == 0 && e < 1e-8,
           "equilibrium v = 0.7 at rest (N = %d, n = %d): max |u| %.2e at %d points "
           "(membrane max |v.n| %.1e)",
           eq.n_harmonics, fl.n_nodes, e, m, finfo.max_normal_velocity);
    if (!st) vf_field_free(&fe);
    vf_flow_free(&fl);
  }

  /* 7. Cost per point. */
  {
    const int M = 400;
    double *x = malloc(4 * M * sizeof *x), *y = x + M, *u = y + M, *w = u + M;
    for (int k = 0; k < M; ++k) { /* a 20 x 20 map of [0, 2] x [-2, 2] */
      x[k] = 2.0 * (k % 20 + 0.5) / 20.0;
      y[k] = -2.0 + 4.0 * (k / 20 + 0.5) / 20.0;
    }
    const double t0 = now();
    st = vf_field_velocity(&fd, x, y, M, NULL, u, w, &info);
    const double t1 = now();
    tap_ok(st == 0, "cost: %.1f us per point of a 20 x 20 map at n = %d (%.0f kernels per point)",
           1e6 * (t1 - t0) / M, fd.n, (double)info.kernel_evaluations / M);
    free(x);
  }

  /* 8. The stream function: the translating sphere's plus rate rho^2 z / 2
   * (u_z = (1/rho) dpsi/drho, u_rho = -(1/rho) dpsi/dz), on lines that cross
   * the sphere and lines that do not; on a real state its derivatives against
   * the velocity. */
  {
    const double a = 1.3, F = 0.7, U = 2.0 * a * F / 3.0, rate = 0.5;
    vf_shape sa;
    vf_shape_sphere(&sa, a, 3);
    vf_field fs;
    st = density_field(&sa, 32, 0.0, F, rate, &fs, NULL);
    static const double pr[] = {0.0, 0.2, 0.9, 1.5, 3.0}, pz[] = {0.0, 0.5, -0.97, 1.2};
    double x[20], y[20], ps[20];
    int m = 0;
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 4; ++j) {
        x[m] = a * pr[i];
        y[m++] = a * pz[j];
      }
    if (!st) st = vf_field_stream_function(&fs, x, y, m, NULL, ps, &info);
    double e = 0.0;
    for (int k = 0; k < m && !st; ++k) {
      const double r2 = x[k] * x[k] + y[k] * y[k], r = sqrt(r2);
      double want = r <= a ? 0.5 * U * x[k] * x[k]
                           : 0.25 * U * x[k] * x[k] * (3.0 * a / r - a * a * a / (r2 * r));
      want += 0.5 * rate * x[k] * x[k] * y[k];
      e = fmax(e, fabs(ps[k] - want));
    }
    tap_ok(st == 0 && e < 1e-10,
           "stream function of the sphere (F e_z, rate 0.5) at %d points, inside and outside: max "
           "error %.2e (%ld kernels)",
           m, e, info.kernel_evaluations);
    vf_field_free(&fs);
    const double qx[4] = {0.3, 1.4, 0.5, 0.9}, qz[4] = {0.2, 0.3, 1.9, -0.8}, hs[2] = {1e-2, 1e-3};
    double eu[2] = {0.0, 0.0}, us = 0.0;
    for (int k = 0; k < 4 && !st; ++k)
      for (int j = 0; j < 2 && !st; ++j) {
        const double h = hs[j];
        double xs[4] = {qx[k] + h, qx[k] - h, qx[k], qx[k]};
        double ys[4] = {qz[k], qz[k], qz[k] + h, qz[k] - h}, p4[4], u = 0.0, w = 0.0;
        st = vf_field_stream_function(&fd, xs, ys, 4, NULL, p4, NULL);
        if (!st) st = vf_field_velocity(&fd, &qx[k], &qz[k], 1, NULL, &u, &w, &info);
        const double dz = (p4[0] - p4[1]) / (2.0 * h * qx[k]);
        const double dr = -(p4[2] - p4[3]) / (2.0 * h * qx[k]);
        eu[j] = fmax(eu[j], hypot(dz - w, dr - u));
        us = fmax(us, hypot(u, w));
      }
    tap_ok(st == 0 && eu[1] < 1e-5 * us && eu[1] < eu[0] / 30.0,
           "spheroid at rate 1: (1/rho) dpsi/drho = u_z and -(1/rho) dpsi/dz = u_rho by central "
           "differences: max error %.2e at h = 1e-2, %.2e at h = 1e-3 (O(h^2); max |u| %.2f)",
           eu[0], eu[1], us);
    double x2[2] = {-0.7, 0.7}, y2[2] = {0.4, 0.4}, p2[2] = {5.0, 5.0};
    int ok = vf_field_stream_function(&fd, x2, y2, 2, NULL, p2, NULL) == VF_OK && p2[0] == p2[1];
    x2[1] = NAN;
    p2[0] = p2[1] = 5.0;
    ok &= vf_field_stream_function(&fd, x2, y2, 2, NULL, p2, NULL) == VF_EINVAL;
    ok &= vf_field_stream_function(&fd, x2, y2, -1, NULL, p2, NULL) == VF_EINVAL;
    ok &= vf_field_stream_function(&fd, NULL, y2, 2, NULL, p2, NULL) == VF_EINVAL;
    ok &= p2[0] == 5.0 && p2[1] == 5.0;
    tap_ok(ok, "stream function: even in rho; bad input gives VF_EINVAL and writes nothing");
  }

  /* 8. Bad input: VF_EINVAL and nothing written. */
  {
    double x[2] = {0.1, NAN}, y[2] = {0.2, 0.3}, u[2] = {7.0, 7.0}, w[2] = {7.0, 7.0};
    int bad = vf_field_velocity(&fd, x, y, 2, NULL, u, w, NULL) == VF_EINVAL;
    x[1] = INFINITY;
    bad &= vf_field_velocity(&fd, x, y, 2, NULL, u, w, NULL) == VF_EINVAL;
    x[1] = 0.5;
    bad &= vf_field_velocity(&fd, x, y, -1, NULL, u, w, NULL) == VF_EINVAL;
    bad &= vf_field_velocity(&fd, NULL, y, 2, NULL, u, w, NULL) == VF_EINVAL;
    bad &= vf_field_velocity(&fd, x, y, 2, NULL, NULL, w, NULL) == VF_EINVAL;
    bad &= vf_field_velocity(NULL, x, y, 2, NULL, u, w, NULL) == VF_EINVAL;
    vf_field_options o;
    vf_field_options_default(&o);
    o.tolerance = 0.0;
    bad &= vf_field_velocity(&fd, x, y, 2, &o, u, w, NULL) == VF_EINVAL;
    bad &= u[0] == 7.0 && u[1] == 7.0 && w[0] == 7.0 && w[1] == 7.0;
    bad &= vf_field_velocity(&fd, x, y, 0, NULL, u, w, NULL) == VF_OK;
    vf_field ff;
    double fbad[16] = {0};
    fbad[3] = NAN;
    bad &= vf_field_from_density(&ff, &sph, 8, fbad, NULL, 0.0) == VF_EINVAL;
    bad &= vf_field_from_density(&ff, &sph, 4, fbad, NULL, 0.0) == VF_EINVAL;
    bad &= vf_field_alloc(&ff, &flow.workspace, &flow.result, NAN) == VF_EINVAL;
    /* mirror image across the axis */
    x[0] = -0.4;
    x[1] = 0.4;
    y[0] = y[1] = 0.5;
    int mir =
        vf_field_velocity(&fd, x, y, 2, NULL, u, w, NULL) == VF_OK && u[0] == -u[1] && w[0] == w[1];
    tap_ok(bad, "bad input gives VF_EINVAL and leaves the outputs untouched");
    tap_ok(mir, "rho < 0 is the mirror image (u_rho changes sign)");
  }
  vf_field_free(&fd);
  vf_flow_free(&flow);
  return tap_done();
}
