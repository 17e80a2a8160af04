/* The single-layer matrix's near/far layout (quadrature.h) against an independent
 * reference: GSL's adaptive QAGS of the same integral, the band-limited interpolant
 * of the node density against the exact ring Stokeslet on the exact Fourier shape,
 * on 2n pieces of [0, pi] split at the target.  The shape is the thin tube between
 * two bulbs of test_jacobian_analytic.c (tube radius 0.06 over |R_theta| ~ 3, so
 * the kernel's complex singularities are ~0.04 from the target while a global panel
 * is 0.2 long at n = 88): a near region too small or a far panel too close to a
 * singularity shows up here at 1e-10 or more, where the rule reaches 1e-14. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct target {
  const vf_shape *shape;
  const vf_quadrature *quad;
  double rho, z;
  int comp;         /* velocity component: 0 rho, 1 z */
  int col;          /* >= 0: the cardinal function of that column; -1: the density below */
  const double *qb; /* sine coefficients of q_rho (k = 1..n) */
  const double *qa; /* cosine coefficients of q_z (k = 0..n-1) */
} target;

static double integrand(double th, void *p) {
  const target *t = p;
  const int n = t->quad->n;
  double rho1, z1, rt, zt, S[4];
  vf_shape_point(t->shape, th / M_PI, &rho1, &z1, &rt, &zt);
  if (vf_kernel_ring_stokeslet(t->rho, t->z, rho1, z1, S)) return 0.0;
  double qr = 0.0, qz = 0.0;
  if (t->col >= 0) { /* one column of A: the node value 1 at one node of one component */
    const int c = t->col % n;
    if (t->col < n)
      for (int k = 1; k <= n; ++k) qr += sin(k * th) * t->quad->sin_coef[(size_t)(k - 1) * n + c];
    else
      for (int k = 0; k < n; ++k) qz += cos(k * th) * t->quad->cos_coef[(size_t)k * n + c];
  } else {
    for (int k = 1; k <= n; ++k) qr += t->qb[k - 1] * sin(k * th);
    for (int k = 0; k < n; ++k) qz += t->qa[k] * cos(k * th);
  }
  return (S[2 * t->comp] * qr + S[2 * t->comp + 1] * qz) / (8.0 * M_PI * M_PI);
}

static double reference(target *t, double th_i, gsl_integration_workspace *w) {
  gsl_function F = {integrand, t};
  const int m = 2 * t->quad->n;
  double sum = 0.0;
  for (int k = 0; k < m; ++k) {
    const double a = M_PI * k / m, b = M_PI * (k + 1) / m;
    double v, e;
    if (th_i > a && th_i < b) {
      gsl_integration_qags(&F, a, th_i, 1e-19, 1e-13, 1000, w, &v, &e);
      sum += v;
      gsl_integration_qags(&F, th_i, b, 1e-19, 1e-13, 1000, w, &v, &e);
      sum += v;
    } else {
      gsl_integration_qags(&F, a, b, 1e-19, 1e-13, 1000, w, &v, &e);
      sum += v;
    }
  }
  return sum;
}

static void tube(vf_shape *t, int asymmetric) {
  enum { M = 1201 };
  static double rho[M], z[M];
  for (int i = 0; i < M; ++i) {
    const double th = M_PI * i / (M - 1), c = cos(th);
    rho[i] = sin(th) * (0.06 + 1.2 * pow(c, 8));
    z[i] = 3.0 * c;
  }
  if (vf_shape_fit_contour(t, rho, z, M, 40, 1)) {
    tap_ok(0, "thin tube fitted");
    return;
  }
  if (asymmetric) { /* the general path: every target row integrated */
    t->symmetric = 0;
    t->rho[2] = 0.01;
    t->z[2] = 0.02;
  }
}

static void check_tube(int n, int asymmetric, int n_rows) {
  vf_shape sh;
  tube(&sh, asymmetric);
  vf_grid grid;
  vf_quadrature quad;
  vf_geometry geo;
  int st = vf_grid_alloc(&grid, n);
  st |= vf_quadrature_alloc(&quad, &grid);
  st |= vf_geometry_alloc(&geo, n);
  st |= vf_geometry_compute(&sh, &grid, &geo);
  double *A = malloc(4 * (size_t)n * n * sizeof *A), *f = malloc(2 * (size_t)n * sizeof *f);
  double *qn = malloc(2 * (size_t)n * sizeof *qn), *coef = malloc(2 * (size_t)n * sizeof *coef);
  if (st || !A || !f || !qn || !coef) {
    tap_ok(0, "set-up at n=%d (status %d)", n, st);
    return;
  }
  st = vf_quadrature_single_layer(&quad, &grid, &sh, &geo, A);
  tap_ok(st == VF_OK, "thin tube n=%d%s: single-layer matrix (status %d)", n,
         asymmetric ? " (asymmetric)" : "", st);
  /* a smooth density of the right parities (f_rho odd, f_z even in theta) */
  for (int i = 0; i < n; ++i) {
    const double th = grid.theta[i];
    f[i] = sin(th) * (0.3 + cos(3.0 * th) + 0.2 * cos(th));
    f[n + i] = cos(2.0 * th) + 0.1 * cos(th) - 0.05;
    qn[i] = f[i] * geo.speed[i];
    qn[n + i] = f[n + i] * geo.speed[i];
  }
  for (int k = 0; k < n; ++k) {
    double b = 0.0, a = 0.0;
    for (int j = 0; j < n; ++j) {
      b += quad.sin_coef[(size_t)k * n + j] * qn[j];
      a += quad.cos_coef[(size_t)k * n + j] * qn[n + j];
    }
    coef[k] = b;
    coef[n + k] = a;
  }
  gsl_integration_workspace *w = gsl_integration_workspace_alloc(1000);
  /* the velocity of the smooth density at every third node, both components */
  double err = 0.0, big = 0.0;
  int worst = -1;
  for (int i = 0; i < n; i += 3)
    for (int comp = 0; comp < 2; ++comp) {
      target t = {&sh, &quad, geo.rho[i], geo.z[i], comp, -1, coef, coef + n};
      const double ref = reference(&t, grid.theta[i], w);
      double v = 0.0;
      for (int c = 0; c < 2 * n; ++c) v += A[((size_t)comp * n + i) * 2 * n + c] * f[c];
      if (fabs(v - ref) > err) err = fabs(v - ref), worst = comp * n + i;
      big = fmax(big, fabs(ref));
    }
  tap_ok(err <= 1e-12 * big,
         "thin tube n=%d%s: A f against adaptive integration at every third node: %.3g of max "
         "|v| (row %d)",
         n, asymmetric ? " (asymmetric)" : "", err / big, worst);
  /* whole rows of A (every column's cardinal function) at targets in the tube */
  double amax = 0.0;
  for (size_t k = 0; k < 4 * (size_t)n * n; ++k) amax = fmax(amax, fabs(A[k]));
  const int rows[2] = {(int)(0.3 * n), (int)(0.55 * n)};
  for (int r = 0; r < n_rows; ++r)
    for (int comp = 0; comp < 2; ++comp) {
      const int i = rows[r];
      double e = 0.0;
      for (int c = 0; c < 2 * n; ++c) {
        target t = {&sh, &quad, geo.rho[i], geo.z[i], comp, c, NULL, NULL};
        const double ref = reference(&t, grid.theta[i], w) * geo.speed[c % n];
        e = fmax(e, fabs(A[((size_t)comp * n + i) * 2 * n + c] - ref));
      }
      tap_ok(e <= 1e-11 * amax,
             "thin tube n=%d%s: row v_%s at node %d (rho %.3g) entry by entry: %.3g of max |A|", n,
             asymmetric ? " (asymmetric)" : "", comp ? "z" : "rho", i, geo.rho[i], e / amax);
    }
  gsl_integration_workspace_free(w);
  free(A);
  free(f);
  free(qn);
  free(coef);
  vf_geometry_free(&geo);
  vf_quadrature_free(&quad);
  vf_grid_free(&grid);
}

/* The global layout: equal panels no longer than dmax covering [0, pi]. */
static void check_layout(void) {
  const int ns[4] = {4, 48, 88, 1024};
  for (int k = 0; k < 4; ++k) {
    vf_grid grid;
    vf_quadrature quad;
    int st = vf_grid_alloc(&grid, ns[k]);
    st |= vf_quadrature_alloc(&quad, &grid);
    if (st) {
      tap_ok(0, "quadrature at n=%d (status %d)", ns[k], st);
      continue;
    }
    const int P = quad.n_points;
    double wsum = 0.0;
    for (int p = 0; p < P; ++p) wsum += quad.weight_g[p];
    tap_ok(quad.n_panels * quad.q == P && quad.panel <= quad.dmax * (1.0 + 1e-14) &&
               quad.panel * quad.n_panels > M_PI * (1.0 - 1e-14) && fabs(wsum - M_PI) < 1e-13 &&
               quad.theta_g[0] > 0.0 && quad.theta_g[P - 1] < M_PI,
           "n=%d: %d global panels of %.4g (dmax %.4g), weights sum to pi - %.2g", ns[k],
           quad.n_panels, quad.panel, quad.dmax, M_PI - wsum);
    /* the Fourier tables at the last point, against direct evaluation */
    double e = 0.0;
    const double th = quad.theta_g[P - 1];
    for (int m = 1; m <= ns[k]; ++m) {
      e = fmax(e, fabs(quad.four_sin[(size_t)(P - 1) * ns[k] + m - 1] - sin(m * th)));
      if (m < ns[k]) e = fmax(e, fabs(quad.four_cos[(size_t)(P - 1) * ns[k] + m] - cos(m * th)));
    }
    tap_ok(e < 1e-12, "n=%d: Fourier tables at theta = %.6g agree with sin, cos to %.2g", ns[k], th,
           e);
    vf_quadrature_free(&quad);
    vf_grid_free(&grid);
  }
}

int main(void) {
  gsl_set_error_handler_off();
  check_layout();
  check_tube(88, 0, 2);
  check_tube(160, 0, 0);
  check_tube(120, 1, 1);
  return tap_done();
}
