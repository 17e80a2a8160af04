/* The analytic Jacobian of the Stokes core (velocity.h) against central
 * differences, and the single layer's shape derivative (quadrature.h) against
 * finite differences, exact identities and a finer resolution. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* max |a - b| / max |b| over m x m */
static double rel_diff(const double *a, const double *b, int m) {
  double e = 0.0, s = 0.0;
  for (int k = 0; k < m * m; ++k) {
    e = fmax(e, fabs(a[k] - b[k]));
    s = fmax(s, fabs(b[k]));
  }
  return e / s;
}

/* worst column: max_c max_r |a - b| / max_r |b| */
static double col_diff(const double *a, const double *b, int m) {
  double worst = 0.0;
  for (int c = 0; c < m; ++c) {
    double e = 0.0, s = 0.0;
    for (int r = 0; r < m; ++r) {
      e = fmax(e, fabs(a[r * m + c] - b[r * m + c]));
      s = fmax(s, fabs(b[r * m + c]));
    }
    if (s > 0.0) worst = fmax(worst, e / s);
  }
  return worst;
}

/* The analytic Jacobian against central differences at steps h and h/2: the
 * differences must fall like h^2 (the analytic Jacobian is their limit) and
 * agree with their Richardson extrapolation (4 J(h/2) - J(h)) / 3. */
static void compare_at(const char *what, vf_flow *flow, const vf_shape *shape, double rate,
                       double tol, double col_tol, double h) {
  const int m = vf_dynamics_unknowns(shape);
  const size_t mm = (size_t)m * m;
  double *Ja = malloc(mm * sizeof *Ja), *J1 = malloc(mm * sizeof *J1);
  double *J2 = malloc(mm * sizeof *J2), *JR = malloc(mm * sizeof *JR);
  double *fa = malloc((size_t)m * sizeof *fa), *ff = malloc((size_t)m * sizeof *ff);
  flow->jacobian_differences = 0;
  double t0 = now();
  int st = vf_flow_jacobian(flow, shape, rate, 0.0, fa, Ja);
  const double ta = now() - t0;
  t0 = now();
  st |= vf_dynamics_jacobian(vf_flow_velocity, flow, shape, rate, h, ff, J1);
  const double tf = now() - t0;
  st |= vf_dynamics_jacobian(vf_flow_velocity, flow, shape, rate, h / 2, NULL, J2);
  for (size_t k = 0; k < mm; ++k) JR[k] = (4.0 * J2[k] - J1[k]) / 3.0;
  double df = 0.0;
  for (int k = 0; k < m; ++k) df = fmax(df, fabs(fa[k] - ff[k]));
  const double e1 = rel_diff(Ja, J1, m), e2 = rel_diff(Ja, J2, m);
  const double er = rel_diff(Ja, JR, m), ec = col_diff(Ja, JR, m);
  const double order = log2(e1 / e2);
  printf("# %s: %d unknowns, analytic %.3g s, one central-difference Jacobian %.3g s\n", what, m,
         ta, tf);
  tap_ok(st == 0 && df == 0.0 && fabs(order - 2.0) < 0.2,
         "%s: central differences approach the analytic Jacobian at order %.3f (%.2e, %.2e)", what,
         order, e1, e2);
  tap_ok(st == 0 && er < tol && ec < col_tol,
         "%s: analytic = extrapolated central differences to %.2e (worst column %.2e)", what, er,
         ec);
  free(Ja);
  free(J1);
  free(J2);
  free(JR);
  free(fa);
  free(ff);
}

static void compare(const char *what, vf_flow *flow, const vf_shape *shape, double rate,
                    double tol) {
  compare_at(what, flow, shape, rate, tol, 10 * tol, 2e-5);
}

/* A thin tube between two bulbs (the shape of a v = 0.4 vesicle near its fold): the
 * radius of the tube, 0.06, is far below the scale |R_tau| / (2 pi) ~ 0.5 of the
 * parametrisation, so the geometry is nonlinear in the harmonics on the scale of the
 * radius.  With steps set by |R_tau| alone the Jacobian was off by 8e-7 of itself (7e-6
 * in its worst column).  The worst column is allowed 3e-7: the touching panels of the
 * single layer follow rho / |R_tau| (quadrature.c), and the derivative of the
 * quadrature error through that layout, not in the analytic Jacobian, is 1e-7 of the
 * smallest column here (it is below 1e-9 on the resolved v = 0.4 states). */
static void thin_tube_test(void) {
  enum { M = 1201 };
  double rho[M], z[M];
  for (int i = 0; i < M; ++i) {
    const double th = M_PI * i / (M - 1), c = cos(th);
    rho[i] = sin(th) * (0.06 + 1.2 * pow(c, 8)); /* bulbs of radius ~0.3 at |z| ~ 2.8 */
    z[i] = 3.0 * c;
  }
  vf_shape tube;
  int st = vf_shape_fit_contour(&tube, rho, z, M, 40, 1);
  vf_flow flow;
  vf_flow_alloc(&flow, 0);
  flow.gauge.grading = 0.5;
  if (!st)
    compare_at("thin tube between bulbs (radius 0.06, half-length 3), N=40", &flow, &tube, 0.5,
               1e-9, 3e-7, 5e-6);
  else
    tap_ok(0, "thin tube fitted (status %d)", st);
  vf_flow_free(&flow);
}

/* The single layer's shape derivative at a fixed density on one shape. */
typedef struct sl_case {
  vf_grid grid;
  vf_quadrature quad;
  vf_geometry geo;
  double *f, *A, *Dr, *Dz;
  int n, N;
} sl_case;

static int sl_setup(sl_case *c, const vf_shape *shape, int n) {
  memset(c, 0, sizeof *c);
  c->n = n;
  c->N = shape->n_harmonics;
  const size_t w = (size_t)c->N + 1;
  int st = vf_grid_alloc(&c->grid, n);
  st |= vf_quadrature_alloc(&c->quad, &c->grid);
  st |= vf_geometry_alloc(&c->geo, n);
  st |= vf_geometry_compute(shape, &c->grid, &c->geo);
  c->f = malloc(2 * (size_t)n * sizeof *c->f);
  c->A = malloc(4 * (size_t)n * n * sizeof *c->A);
  c->Dr = malloc(2 * (size_t)n * w * sizeof *c->Dr);
  c->Dz = malloc(2 * (size_t)n * w * sizeof *c->Dz);
  /* a smooth density with normal and tangential parts: f = f_kappa n + cos(theta) e_tau */
  for (int i = 0; i < n; ++i) {
    const double t = cos(c->grid.theta[i]) / c->geo.speed[i];
    c->f[i] = c->geo.bending_force[i] * c->geo.normal_rho[i] + t * c->geo.rho_tau[i];
    c->f[n + i] = c->geo.bending_force[i] * c->geo.normal_z[i] + t * c->geo.z_tau[i];
  }
  st |= vf_quadrature_shape_derivative(&c->quad, &c->grid, shape, &c->geo, c->f, c->Dr, c->Dz);
  return st;
}

static void sl_free(sl_case *c) {
  vf_grid_free(&c->grid);
  vf_quadrature_free(&c->quad);
  vf_geometry_free(&c->geo);
  free(c->f);
  free(c->A);
  free(c->Dr);
  free(c->Dz);
}

/* A(shape) applied to the density whose q = f |R_tau| is that of the base shape */
static int sl_apply(sl_case *c, const vf_shape *shape, double *v) {
  const int n = c->n;
  vf_geometry g;
  int st = vf_geometry_alloc(&g, n);
  st |= vf_geometry_compute(shape, &c->grid, &g);
  st |= vf_quadrature_single_layer(&c->quad, &c->grid, shape, &g, c->A);
  double *q = malloc(2 * (size_t)n * sizeof *q);
  for (int i = 0; i < n; ++i) {
    q[i] = c->f[i] * c->geo.speed[i] / g.speed[i];
    q[n + i] = c->f[n + i] * c->geo.speed[i] / g.speed[i];
  }
  for (int r = 0; r < 2 * n; ++r) {
    double a = 0.0;
    for (int k = 0; k < 2 * n; ++k) a += c->A[(size_t)r * 2 * n + k] * q[k];
    v[r] = a;
  }
  free(q);
  vf_geometry_free(&g);
  return st;
}

static void shape_derivative_tests(void) {
  vf_shape sh;
  vf_shape_spheroid(&sh, 0.7, 0, 1, NULL);
  vf_shape_resample(&sh, 10);
  sh.symmetric = 0;
  sh.rho[2] = 0.03;
  sh.z[3] += 0.02;
  sh.z[0] = 0.2;
  const int n = 40, N = sh.n_harmonics;
  const size_t w = (size_t)N + 1;
  sl_case c;
  int st = sl_setup(&c, &sh, n);
  tap_ok(st == 0, "shape derivative of the single layer computed (N = %d, n = %d)", N, n);
  /* exact: a rigid translation along z moves nothing (the kernel depends on z1 - z) */
  double et = 0.0, sc = 0.0;
  for (int r = 0; r < 2 * n; ++r) {
    et = fmax(et, fabs(c.Dz[(size_t)r * w]));
    for (size_t j = 0; j < w; ++j)
      sc = fmax(sc, fmax(fabs(c.Dr[r * w + j]), fabs(c.Dz[r * w + j])));
  }
  tap_ok(et < 1e-12 * sc, "translation along z: dv/dZ_0 = 0 to %.2e (scale %.3g)", et / sc, sc);
  /* exact: S(lambda x, lambda y) = S(x, y), so the derivative along the shape itself vanishes */
  double es = 0.0;
  for (int r = 0; r < 2 * n; ++r) {
    double d = c.Dz[(size_t)r * w] * sh.z[0];
    for (int j = 1; j <= N; ++j) d += c.Dr[r * w + j] * sh.rho[j] + c.Dz[r * w + j] * sh.z[j];
    es = fmax(es, fabs(d));
  }
  tap_ok(es < 1e-11 * sc, "dilation: sum_j x_j dv/dx_j = 0 to %.2e", es / sc);
  /* against fourth-order differences of the matrix itself, every coefficient */
  double *vp = malloc(2 * (size_t)n * sizeof *vp), *vm = malloc(2 * (size_t)n * sizeof *vm);
  double *vp2 = malloc(2 * (size_t)n * sizeof *vp2), *vm2 = malloc(2 * (size_t)n * sizeof *vm2);
  double ef = 0.0;
  const double h = 1e-3 / N;
  for (int comp = 0; comp < 2; ++comp)
    for (int j = comp ? 0 : 1; j <= N; ++j) {
      vf_shape s = sh;
      double *x = comp ? &s.z[j] : &s.rho[j];
      const double keep = *x;
      *x = keep + h;
      st |= sl_apply(&c, &s, vp);
      *x = keep - h;
      st |= sl_apply(&c, &s, vm);
      *x = keep + 2 * h;
      st |= sl_apply(&c, &s, vp2);
      *x = keep - 2 * h;
      st |= sl_apply(&c, &s, vm2);
      const double *D = comp ? c.Dz : c.Dr;
      for (int r = 0; r < 2 * n; ++r) {
        const double fd = (8.0 * (vp[r] - vm[r]) - (vp2[r] - vm2[r])) / (12.0 * h);
        ef = fmax(ef, fabs(fd - D[r * w + j]));
      }
    }
  tap_ok(st == 0 && ef < 1e-8 * sc,
         "every column against fourth-order differences of the single-layer matrix: %.2e", ef / sc);
  free(vp);
  free(vm);
  free(vp2);
  free(vm2);
  sl_free(&c);
}

/* Convergence in the node count: the Jacobian in coefficient space does not
 * depend on the nodes, so its difference to a fine reference measures the
 * quadrature and interpolation error of the linearisation. */
static void convergence_test(void) {
  vf_shape sh;
  vf_shape_spheroid(&sh, 0.8, 0, 1, NULL);
  vf_shape_resample(&sh, 12);
  const int m = vf_dynamics_unknowns(&sh);
  const int nodes[] = {32, 48, 64, 80}, nref = 128;
  double *J = malloc((size_t)m * m * sizeof *J), *Jr = malloc((size_t)m * m * sizeof *Jr);
  vf_flow flow;
  vf_flow_alloc(&flow, nref);
  int st = vf_flow_jacobian(&flow, &sh, 1.0, 0.0, NULL, Jr);
  vf_flow_free(&flow);
  double err[4];
  for (int k = 0; k < 4; ++k) {
    vf_flow_alloc(&flow, nodes[k]);
    st |= vf_flow_jacobian(&flow, &sh, 1.0, 0.0, NULL, J);
    vf_flow_free(&flow);
    err[k] = rel_diff(J, Jr, m);
    printf("# v=0.8 spheroid, N=12: n=%d, Jacobian error against n=%d: %.3e\n", nodes[k], nref,
           err[k]);
  }
  /* geometric: log10(err) linear in n, slope < -0.1 per node and each step a gain */
  const double slope = (log10(err[3]) - log10(err[0])) / (nodes[3] - nodes[0]);
  int falls = 1;
  for (int k = 1; k < 4; ++k) falls = falls && err[k] < 0.5 * err[k - 1];
  tap_ok(st == 0 && falls && slope < -0.1 && err[3] < 1e-8,
         "Jacobian converges geometrically in the node count: slope %.3f per node, %.2e at n=%d",
         slope, err[3], nodes[3]);
  free(J);
  free(Jr);
}

/* The evaluation is affine in the gauge rate: a second provider at another gauge
 * rate takes its Jacobian from the first one's (gauge_partner) and must get the
 * Jacobian it would compute itself. */
static void gauge_partner_test(const vf_shape *shape) {
  const int m = vf_dynamics_unknowns(shape);
  double *J1 = malloc((size_t)m * m * sizeof *J1), *J2 = malloc((size_t)m * m * sizeof *J2);
  double *f1 = malloc((size_t)m * sizeof *f1), *f2 = malloc((size_t)m * sizeof *f2);
  vf_flow a, b, c;
  vf_flow_alloc(&a, 48);
  vf_flow_alloc(&b, 48);
  vf_flow_alloc(&c, 48);
  a.gauge.grading = b.gauge.grading = c.gauge.grading = 0.5;
  b.gauge_rate = c.gauge_rate = 2.5;
  b.gauge_partner = &a;
  int st = vf_flow_jacobian(&a, shape, 0.9, 0.0, NULL, J1);
  double t0 = now();
  st |= vf_flow_jacobian(&b, shape, 0.9, 0.0, f1, J1);
  const double tb = now() - t0;
  st |= vf_flow_jacobian(&c, shape, 0.9, 0.0, f2, J2);
  double df = 0.0, sf = 0.0;
  for (int k = 0; k < m; ++k) {
    df = fmax(df, fabs(f1[k] - f2[k]));
    sf = fmax(sf, fabs(f2[k]));
  }
  const double e = rel_diff(J1, J2, m);
  tap_ok(st == 0 && e < 1e-12 && df <= 1e-12 * sf && b.n_nodes == 0,
         "another gauge rate from the partner's Jacobian (no evaluation, %.2g s): J to %.2e, F to "
         "%.2e",
         tb, e, df / sf);
  /* a different shape is not taken from the partner */
  vf_shape other = *shape;
  other.rho[1] *= 1.0 + 1e-9;
  st = vf_flow_jacobian(&b, &other, 0.9, 0.0, NULL, J1);
  tap_ok(st == 0 && b.n_nodes == 48, "another shape: the provider evaluates its own Jacobian");
  vf_flow_free(&a);
  vf_flow_free(&b);
  vf_flow_free(&c);
  free(J1);
  free(J2);
  free(f1);
  free(f2);
}

/* The bending factor (velocity.h): the velocity is affine in it (the tension's least
 * squares is linear in its sources, the bending force and the imposed flow), so at 1/2 it is
 * the mean of the velocities at 0 and 1; at rest with the bending force left out nothing
 * drives the membrane, and it does not move. */
static void bending_tests(const vf_shape *shape) {
  vf_flow flow;
  vf_flow_alloc(&flow, 48);
  vf_shape r0 = *shape, r1 = *shape, rh = *shape;
  vf_flow_info info;
  int st = 0;
  flow.bending = 0.0;
  st |= vf_flow_velocity(&flow, shape, 1.3, &r0, &info);
  flow.bending = 1.0;
  st |= vf_flow_velocity(&flow, shape, 1.3, &r1, &info);
  flow.bending = 0.5;
  st |= vf_flow_velocity(&flow, shape, 1.3, &rh, &info);
  double e = 0.0, size = 0.0;
  for (int j = 0; j <= shape->n_harmonics; ++j) {
    e = fmax(e, fmax(fabs(rh.rho[j] - 0.5 * (r0.rho[j] + r1.rho[j])),
                     fabs(rh.z[j] - 0.5 * (r0.z[j] + r1.z[j]))));
    size = fmax(size, fmax(fabs(r1.rho[j]), fabs(r1.z[j])));
  }
  tap_ok(st == 0 && e < 1e-12 * size,
         "bending factor 1/2: the mean of the velocities at 0 and 1 to %.2e of their size",
         e / size);
  flow.bending = 0.0;
  st = vf_flow_velocity(&flow, shape, 0.0, &r0, &info);
  tap_ok(st == 0 && info.max_normal_velocity < 1e-13,
         "bending left out, at rest: max |v.n| = %.2e (nothing drives the membrane)",
         info.max_normal_velocity);
  vf_flow_free(&flow);
}

int main(void) {
  vf_shape sym;
  vf_shape_spheroid(&sym, 0.8, 0, 1, NULL);
  vf_shape_resample(&sym, 12);
  sym.rho[3] += 0.02;
  sym.z[5] -= 0.01;
  vf_shape gen = sym;
  gen.symmetric = 0;
  gen.rho[2] = 0.015;
  gen.z[2] = -0.01;
  gen.z[0] = 0.1;
  vf_flow flow;
  vf_flow_alloc(&flow, 48);
  compare("symmetric, v=0.8, N=12, n=48, rate 1.3", &flow, &sym, 1.3, 1e-9);
  compare("general, v=0.8, N=12, n=48, rate 1.3", &flow, &gen, 1.3, 1e-9);
  flow.gauge.grading = 0.6;
  flow.gauge_rate = 2.5;
  compare("general, graded gauge 0.6, rate 2.5", &flow, &gen, 0.7, 1e-9);
  flow.gauge_rate = 0.0;
  compare("general, frozen gauge", &flow, &gen, 0.7, 1e-9);
  /* the neck term of the profile (gauge.h) is a fixed function of tau as well */
  flow.gauge_rate = 1.5;
  flow.gauge.grading = 0.5;
  flow.gauge.neck_density = 3.0;
  flow.gauge.neck_position = 0.2;
  flow.gauge.neck_width = 0.08;
  compare("symmetric, graded gauge 0.5 with necks (f = 3 at tau = 0.2)", &flow, &sym, 0.9, 1e-9);
  flow.gauge.neck_density = 1.0;
  flow.gauge_rate = 1.0;
  flow.gauge.grading = 0.0;
  flow.pull_force = 0.3;
  compare("symmetric, pulling force 0.3", &flow, &sym, 0.5, 1e-9);
  flow.pull_force = 0.0;
  flow.bending = 0.0;
  compare("symmetric, bending force left out", &flow, &sym, 0.9, 1e-9);
  flow.bending = 1.0;
  vf_flow_free(&flow);
  bending_tests(&gen);
  gauge_partner_test(&gen);
  thin_tube_test();
  shape_derivative_tests();
  convergence_test();
  return tap_done();
}
