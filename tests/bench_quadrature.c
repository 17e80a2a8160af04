/* Work-precision of the single layer (not a test): error of the velocity
 *     v(x_i) = (1 / (8 pi)) int S(x_i, x1) f(x1) dl(x1)
 * at the n nodes of a prolate spheroid (v = 0.6, or argv[1]) for the smooth density
 * f = n / (1.5 - cos 2 theta) (analytic in a strip |Im theta| < 0.48), against an independent
 * reference (GSL's adaptive QAGS on both sides of each target, relative tolerance 1e-13), and its
 * CPU time:
 *  - "panel": the workbench's rule (quadrature.h), matrix assembly + product
 *    with the node values, n = 12 ... 160;
 *  - "refined": a local rule on a refined grid, the paper's approach: M = r n
 *    midpoint cells (r = 2 ... 512) at the n = 32 nodes, with the log term of the
 *    kernel integrated exactly cell by cell (singularity subtraction).
 * Output, tab-separated: method  n  M  max_relative_error  cpu_seconds  v.
 * Usage: bench_quadrature [v]   (scripts/plot-work-precision charts it) */
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double cpu(void) { return (double)clock() / CLOCKS_PER_SEC; }

typedef struct target {
  const vf_shape *shape;
  double rho, z, theta;
  int comp; /* 0: v_rho, 1: v_z */
} target;

/* Density and geometry at theta: q = f |R_theta| (force per unit meridian angle). */
static void density(const vf_shape *s, double theta, double *rho, double *z, double *q) {
  double rt, zt;
  vf_shape_point(s, theta / M_PI, rho, z, &rt, &zt);
  const double sp = hypot(rt, zt); /* |R_tau| */
  const double amp = 1.0 / (1.5 - cos(2.0 * theta));
  q[0] = -zt / sp * amp * sp / M_PI; /* f_rho |R_theta| */
  q[1] = rt / sp * amp * sp / M_PI;
}

static double integrand(double theta, void *p) {
  const target *t = p;
  double rho1, z1, q[2], S[4];
  density(t->shape, theta, &rho1, &z1, q);
  vf_kernel_ring_stokeslet(t->rho, t->z, rho1, z1, S);
  return (S[2 * t->comp] * q[0] + S[2 * t->comp + 1] * q[1]) / (8.0 * M_PI);
}

static double reference(const vf_shape *s, double theta_i, int comp, gsl_integration_workspace *w) {
  target t = {s, 0, 0, theta_i, comp};
  double q[2];
  density(s, theta_i, &t.rho, &t.z, q);
  gsl_function F = {integrand, &t};
  double a, b, ea, eb;
  gsl_integration_qags(&F, 0.0, theta_i, 1e-15, 1e-13, 2000, w, &a, &ea);
  gsl_integration_qags(&F, theta_i, M_PI, 1e-15, 1e-13, 2000, w, &b, &eb);
  return a + b;
}

/* int over [a, b] of ln((theta - c)^2) */
static double log_cell(double a, double b, double c) {
  const double x = b - c, y = a - c;
  const double fx = x == 0.0 ? 0.0 : x * log(fabs(x)) - x;
  const double fy = y == 0.0 ? 0.0 : y * log(fabs(y)) - y;
  return 2.0 * (fx - fy);
}

/* The refined-grid rule at target theta_i with M midpoint cells and singularity
 * subtraction: S = S_reg + S_log ln m1, ln m1 = ln(m1 / (theta - theta_i)^2) +
 * ln (theta - theta_i)^2; the smooth parts by the midpoint rule, the last term by
 * product midpoint (S_log q at the midpoint times the exact cell integral of the
 * log).  Second order, up to logarithms. */
static void refined(const vf_shape *s, double theta_i, int M, double v[2]) {
  double rho_i, z_i, qi[2];
  density(s, theta_i, &rho_i, &z_i, qi);
  const double h = M_PI / M;
  v[0] = v[1] = 0.0;
  for (int c = 0; c < M; ++c) {
    const double th = (c + 0.5) * h;
    double rho1, z1, q[2], Sr[4], Sl[4], m1;
    density(s, th, &rho1, &z1, q);
    vf_kernel_ring_stokeslet_split(rho_i, z_i, rho1, z1, Sr, Sl, &m1);
    const double d2 = (th - theta_i) * (th - theta_i), lc = log_cell(c * h, (c + 1) * h, theta_i);
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        const int k = 2 * a + b;
        v[a] += (h * (Sr[k] + Sl[k] * log(m1 / d2)) + Sl[k] * lc) * q[b];
      }
  }
  v[0] /= 8.0 * M_PI;
  v[1] /= 8.0 * M_PI;
}

int main(int argc, char **argv) {
  gsl_set_error_handler_off();
  const double reduced_volume = argc > 1 ? atof(argv[1]) : 0.6;
  if (!(reduced_volume > 0.0 && reduced_volume <= 1.0)) return 2;
  vf_shape s;
  vf_shape_spheroid(&s, reduced_volume, 0, 4, NULL);
  gsl_integration_workspace *w = gsl_integration_workspace_alloc(2000);
  printf("method\tn\tM\tmax_relative_error\tcpu_seconds\tv\n");
  const int ns[] = {12, 16, 24, 32, 48, 64, 96, 128, 160};
  for (size_t k = 0; k < sizeof ns / sizeof *ns; ++k) {
    const int n = ns[k];
    vf_grid grid;
    vf_quadrature quad;
    vf_geometry g;
    vf_grid_alloc(&grid, n);
    vf_quadrature_alloc(&quad, &grid);
    vf_geometry_alloc(&g, n);
    double *A = malloc(4 * (size_t)n * n * sizeof *A), *f = malloc(2 * (size_t)n * sizeof *f);
    double *v = malloc(2 * (size_t)n * sizeof *v);
    int reps = 0;
    const double t0 = cpu();
    do { /* geometry, matrix and product: what a new shape costs */
      vf_geometry_compute(&s, &grid, &g);
      vf_quadrature_single_layer(&quad, &grid, &s, &g, A);
      for (int i = 0; i < n; ++i) {
        const double amp = 1.0 / (1.5 - cos(2.0 * M_PI * grid.tau[i]));
        f[i] = g.normal_rho[i] * amp;
        f[n + i] = g.normal_z[i] * amp;
      }
      for (int r = 0; r < 2 * n; ++r) {
        double acc = 0.0;
        for (int c = 0; c < 2 * n; ++c) acc += A[(size_t)r * 2 * n + c] * f[c];
        v[r] = acc;
      }
      ++reps;
    } while (cpu() - t0 < 0.2);
    const double t = (cpu() - t0) / reps;
    double err = 0.0, scale = 0.0;
    for (int i = 0; i < n; ++i)
      for (int a = 0; a < 2; ++a) {
        const double ref = reference(&s, M_PI * grid.tau[i], a, w);
        err = fmax(err, fabs(v[a * n + i] - ref));
        scale = fmax(scale, fabs(ref));
      }
    printf("panel\t%d\t-\t%.3e\t%.4g\t%g\n", n, err / scale, t, reduced_volume);
    fflush(stdout);
    free(A);
    free(f);
    free(v);
    vf_geometry_free(&g);
    vf_quadrature_free(&quad);
    vf_grid_free(&grid);
  }
  const int n = 32;
  double ref[2][32], scale = 0.0;
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < 2; ++a) {
      ref[a][i] = reference(&s, M_PI * (i + 0.5) / n, a, w);
      scale = fmax(scale, fabs(ref[a][i]));
    }
  for (int r = 2; r <= 512; r *= 2) {
    const int M = r * n;
    double err = 0.0;
    int reps = 0;
    const double t0 = cpu();
    do {
      err = 0.0;
      for (int i = 0; i < n; ++i) {
        double vi[2];
        refined(&s, M_PI * (i + 0.5) / n, M, vi);
        for (int a = 0; a < 2; ++a) err = fmax(err, fabs(vi[a] - ref[a][i]));
      }
      ++reps;
    } while (cpu() - t0 < 0.2);
    printf("refined\t%d\t%d\t%.3e\t%.4g\t%g\n", n, M, err / scale, (cpu() - t0) / reps,
           reduced_volume);
    fflush(stdout);
  }
  gsl_integration_workspace_free(w);
  return 0;
}
