/* Single-layer operator: incompressibility (single layer of the normal
 * vanishes), Stokes drag, spectral convergence, up-down symmetry. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <stdlib.h>
#include <time.h>

typedef struct setup {
  int n;
  vf_grid grid;
  vf_geometry geo;
  vf_quadrature quad;
  double *A;
} setup;

static int setup_make(setup *s, const vf_shape *shape, int n) {
  s->n = n;
  if (vf_grid_alloc(&s->grid, n) || vf_geometry_alloc(&s->geo, n)) return 1;
  if (vf_geometry_compute(shape, &s->grid, &s->geo)) return 1;
  if (vf_quadrature_alloc(&s->quad, &s->grid)) return 1;
  s->A = malloc(4 * (size_t)n * n * sizeof *s->A);
  return vf_quadrature_single_layer(&s->quad, &s->grid, shape, &s->geo, s->A);
}

static void setup_free(setup *s) {
  vf_grid_free(&s->grid);
  vf_geometry_free(&s->geo);
  vf_quadrature_free(&s->quad);
  free(s->A);
}

static void apply(const setup *s, const double *f, double *v) {
  const int n2 = 2 * s->n;
  for (int r = 0; r < n2; ++r) {
    double a = 0.0;
    for (int c = 0; c < n2; ++c) a += s->A[(size_t)r * n2 + c] * f[c];
    v[r] = a;
  }
}

static void peanut(vf_shape *s, int N) {
  vf_shape_init(s, N, 0);
  s->rho[1] = 0.5;
  s->z[1] = 0.9;
  s->rho[3] = 0.12;
  for (int j = 2; j <= N; ++j) {
    s->rho[j] += 0.05 * exp(-0.6 * j) * ((j % 3) ? 1 : -1);
    s->z[j] += 0.05 * exp(-0.6 * j) * ((j % 2) ? 1 : -1);
  }
}

/* A smooth test force density f = exp(z/2) n + (0, 0.3 z + 0.2 rho^2). */
static void test_force(const vf_geometry *g, double *f) {
  const int n = g->n;
  for (int i = 0; i < n; ++i) {
    const double a = exp(0.5 * g->z[i]);
    f[i] = a * g->normal_rho[i];
    f[n + i] = a * g->normal_z[i] + 0.3 * g->z[i] + 0.2 * g->rho[i] * g->rho[i];
  }
}

/* v at fixed tau by the band-limited interpolants (sine for v_rho, cosine for v_z). */
static void interp(const setup *s, const double *v, int m, const double *tau, double *out) {
  const int n = s->n;
  for (int p = 0; p < m; ++p) {
    const double th = M_PI * tau[p];
    double vr = 0.0, vz = 0.0;
    for (int k = 0; k < n; ++k) {
      double a = 0.0, b = 0.0;
      for (int j = 0; j < n; ++j) {
        a += s->quad.cos_coef[(size_t)k * n + j] * v[n + j];
        b += s->quad.sin_coef[(size_t)k * n + j] * v[j];
      }
      vz += a * cos(k * th);
      vr += b * sin((k + 1) * th);
    }
    out[2 * p] = vr;
    out[2 * p + 1] = vz;
  }
}

static void test_normal(const char *name, const vf_shape *shape, int n, double tol) {
  setup s;
  int st = setup_make(&s, shape, n);
  double *f = malloc(4 * (size_t)n * sizeof *f), *v = f + 2 * n;
  for (int i = 0; i < n; ++i) {
    f[i] = s.geo.normal_rho[i];
    f[n + i] = s.geo.normal_z[i];
  }
  apply(&s, f, v);
  double mx = 0.0;
  for (int i = 0; i < 2 * n; ++i) mx = fmax(mx, fabs(v[i]));
  tap_ok(st == 0 && mx < tol, "%s n=%d: single layer of the normal vanishes: max |v| %.3g", name, n,
         mx);
  free(f);
  setup_free(&s);
}

static double conv_error(const vf_shape *shape, int n, const double *ref, int m, const double *tau,
                         double *out) {
  setup s;
  setup_make(&s, shape, n);
  double *f = malloc(4 * (size_t)n * sizeof *f), *v = f + 2 * n;
  test_force(&s.geo, f);
  apply(&s, f, v);
  interp(&s, v, m, tau, out);
  double e = 0.0;
  if (ref)
    for (int p = 0; p < 2 * m; ++p) e = fmax(e, fabs(out[p] - ref[p]));
  free(f);
  setup_free(&s);
  return e;
}

static void test_convergence(const char *name, const vf_shape *shape, const int *ns, int count,
                             int nref, double floor_tol, double slope_tol) {
  enum { M = 7 };
  const double tau[M] = {0.03, 0.11, 0.27, 0.5, 0.62, 0.85, 0.97};
  double ref[2 * M], out[2 * M], err[16];
  conv_error(shape, nref, NULL, M, tau, ref);
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int used = 0;
  for (int k = 0; k < count; ++k) {
    err[k] = conv_error(shape, ns[k], ref, M, tau, out);
    printf("# %s n=%d max err %.3g (tau:", name, ns[k], err[k]);
    for (int p = 0; p < 2 * M; ++p) printf(" %.1e", fabs(out[p] - ref[p]));
    printf(")\n");
    if (err[k] > 1e-13) {
      const double x = ns[k], y = log10(err[k]);
      sx += x, sy += y, sxx += x * x, sxy += x * y, ++used;
    }
  }
  const double slope = used > 1 ? (used * sxy - sx * sy) / (used * sxx - sx * sx) : -1.0;
  tap_ok(slope < slope_tol, "%s: log10(err) falls linearly in n (spectral): slope %.3g per node",
         name, slope);
  tap_ok(err[count - 1] < floor_tol, "%s: error at n=%d vs n=%d: %.3g", name, ns[count - 1], nref,
         err[count - 1]);
}

int main(void) {
  vf_shape sphere, pro, obl, pea, cigar;
  vf_shape_sphere(&sphere, 1.0, 1);
  double q;
  vf_shape_spheroid(&pro, 0.6, 0, 1, &q);
  vf_shape_spheroid(&obl, 0.7, 1, 1, NULL);
  peanut(&pea, 12);
  vf_shape_init(&cigar, 1, 1);
  cigar.rho[1] = 0.5;
  cigar.z[1] = 5.0; /* q = 10 spheroid */
  vf_shape_resample(&sphere, 3);
  vf_shape_resample(&pro, 3);
  vf_shape_resample(&obl, 3);
  vf_shape_resample(&cigar, 3);

  test_normal("sphere", &sphere, 32, 1e-13);
  test_normal("prolate v=0.6", &pro, 64, 1e-12);
  test_normal("oblate v=0.7", &obl, 64, 1e-12);
  test_normal("peanut", &pea, 64, 1e-11);
  test_normal("q=10 spheroid", &cigar, 128, 1e-10);

  /* Stokes drag: uniform f = (0, 1) on the unit sphere, F = 4 pi, U = F/(6 pi) = 2/3. */
  {
    setup s;
    const int n = 32;
    setup_make(&s, &sphere, n);
    double f[4 * 32], *v = f + 2 * n;
    for (int i = 0; i < n; ++i) f[i] = 0.0, f[n + i] = 1.0;
    apply(&s, f, v);
    double er = 0.0, ez = 0.0;
    for (int i = 0; i < n; ++i) {
      er = fmax(er, fabs(v[i]));
      ez = fmax(ez, fabs(v[n + i] - 2.0 / 3.0));
    }
    tap_ok(er < 1e-14 && ez < 1e-14,
           "sphere under uniform axial traction moves rigidly at U = F/(6 pi eta a): |v_rho| %.3g, "
           "|v_z - 2/3| %.3g",
           er, ez);
    /* up-down symmetry of a symmetric problem: f = (1 + z^2/2) n + (0, 0.3 z) */
    for (int i = 0; i < n; ++i) {
      const double a = 1.0 + 0.5 * s.geo.z[i] * s.geo.z[i];
      f[i] = a * s.geo.normal_rho[i];
      f[n + i] = a * s.geo.normal_z[i] + 0.3 * s.geo.z[i];
    }
    apply(&s, f, v);
    double sym = 0.0, sc = 0.0;
    for (int i = 0; i < n; ++i) {
      sym = fmax(sym, fabs(v[i] - v[n - 1 - i]));
      sym = fmax(sym, fabs(v[n + i] + v[2 * n - 1 - i]));
      sc = fmax(sc, fabs(v[i]) + fabs(v[n + i]));
    }
    tap_ok(sym < 1e-14 * sc, "symmetric shape and force give mirror-symmetric velocity: %.3g",
           sym / sc);
    setup_free(&s);
  }

  /* The mirrored assembly of a symmetric shape (rows of the lower half from the upper
   * half) against the same matrix integrated row by row (the shape in the general
   * space with Z_0 = 1e-300, which moves no node but is not mirror-symmetric), for an
   * even and an odd node count (the middle row is its own mirror image). */
  {
    const vf_shape *shapes[2] = {&pro, &cigar};
    const int nodes[2] = {64, 127};
    for (int c = 0; c < 2; ++c) {
      vf_shape full = *shapes[c];
      full.symmetric = 0;
      full.z[0] = 1e-300;
      setup a, b;
      const int sa = setup_make(&a, shapes[c], nodes[c]), sb = setup_make(&b, &full, nodes[c]);
      double d = 0.0, big = 0.0;
      for (size_t k = 0; k < 4 * (size_t)nodes[c] * nodes[c]; ++k) {
        d = fmax(d, fabs(a.A[k] - b.A[k]));
        big = fmax(big, fabs(b.A[k]));
      }
      tap_ok(sa == 0 && sb == 0 && d <= 1e-13 * big,
             "%s, n = %d: mirrored single-layer matrix = integrated one to %.2g (relative)",
             c ? "q=10 spheroid" : "prolate v=0.6", nodes[c], d / big);
      /* the folded matrix (odd modes only) against the fold of the integrated one:
       * As(i, j) = A(i, j) + A(i, j') on f_rho, A(i, n+j) - A(i, n+j') on f_z, j' = n-1-j */
      {
        const int n = nodes[c], h = (n + 1) / 2;
        double *As = malloc(4 * (size_t)h * h * sizeof *As);
        const int sf =
            vf_quadrature_single_layer_symmetric(&a.quad, &a.grid, shapes[c], &a.geo, As);
        double df = 0.0;
        for (int r = 0; r < 2 * h; ++r) {
          const size_t row = (size_t)(r < h ? r : n + r - h) * 2 * n;
          for (int j = 0; j < h; ++j) {
            const int jm = n - 1 - j;
            const double fr = b.A[row + j] + (jm != j ? b.A[row + jm] : 0.0);
            const double fz = b.A[row + n + j] - (jm != j ? b.A[row + n + jm] : 0.0);
            df = fmax(df, fabs(As[(size_t)r * 2 * h + j] - fr));
            if (jm != j) df = fmax(df, fabs(As[(size_t)r * 2 * h + h + j] - fz));
          }
        }
        tap_ok(sf == 0 && df <= 1e-13 * big,
               "and the folded matrix of the odd modes = the fold of the integrated one to %.2g",
               df / big);
        tap_ok(vf_quadrature_single_layer_symmetric(&b.quad, &b.grid, &full, &b.geo, As) ==
                   VF_EINVAL,
               "the folded matrix refuses a shape that is not mirror-symmetric");
        free(As);
      }
      /* its shape derivative at the symmetric density f = (1 + z^2/2) n + (0, 0.3 z),
       * every harmonic (odd: symmetric, even and Z_0: antisymmetric perturbations) */
      const int n = nodes[c], w = shapes[c]->n_harmonics + 1;
      double *f = malloc((2 * (size_t)n + 8 * (size_t)n * w) * sizeof *f);
      double *dra = f + 2 * n, *dza = dra + 2 * (size_t)n * w, *drb = dza + 2 * (size_t)n * w,
             *dzb = drb + 2 * (size_t)n * w;
      for (int i = 0; i < n; ++i) {
        const double g = 1.0 + 0.5 * a.geo.z[i] * a.geo.z[i];
        f[i] = g * a.geo.normal_rho[i];
        f[n + i] = g * a.geo.normal_z[i] + 0.3 * a.geo.z[i];
      }
      const int ta =
          vf_quadrature_shape_derivative(&a.quad, &a.grid, shapes[c], &a.geo, f, dra, dza);
      const int tb = vf_quadrature_shape_derivative(&b.quad, &b.grid, &full, &b.geo, f, drb, dzb);
      d = big = 0.0;
      for (size_t k = 0; k < 2 * (size_t)n * w; ++k) {
        d = fmax(d, fmax(fabs(dra[k] - drb[k]), fabs(dza[k] - dzb[k])));
        big = fmax(big, fmax(fabs(drb[k]), fabs(dzb[k])));
      }
      double worst_col = 0.0; /* the worst column relative to its own size */
      for (int col = 0; col < 2 * w; ++col) {
        const double *x = col < w ? dra : dza, *y = col < w ? drb : dzb;
        double dc = 0.0, bc = 0.0;
        for (int r = 0; r < 2 * n; ++r) {
          dc = fmax(dc, fabs(x[(size_t)r * w + col % w] - y[(size_t)r * w + col % w]));
          bc = fmax(bc, fabs(y[(size_t)r * w + col % w]));
        }
        if (bc > 1e-8 * big) worst_col = fmax(worst_col, dc / bc);
      }
      /* the derivative itself is accurate to ~3e-11 (kernel gradients by differences,
       * tests/test_jacobian_analytic): the two agree to that, a wrong sign would be O(1) */
      tap_ok(ta == 0 && tb == 0 && d <= 1e-10 * big && worst_col < 1e-9,
             "and its mirrored shape derivative = the integrated one to %.2g (relative; worst "
             "column %.2g)",
             d / big, worst_col);
      /* the symmetric subspace's variant: the odd harmonics of the same, the even ones 0 */
      {
        double *drs = malloc(4 * (size_t)n * w * sizeof *drs), *dzs = drs + 2 * (size_t)n * w;
        const int ts = vf_quadrature_shape_derivative_symmetric(&a.quad, &a.grid, shapes[c], &a.geo,
                                                                f, drs, dzs);
        double dodd = 0.0, even = 0.0;
        for (int r = 0; r < 2 * n; ++r)
          for (int j = 0; j < w; ++j) {
            const size_t k = (size_t)r * w + j;
            if (j % 2)
              dodd = fmax(dodd, fmax(fabs(drs[k] - dra[k]), fabs(dzs[k] - dza[k])));
            else
              even = fmax(even, fmax(fabs(drs[k]), fabs(dzs[k])));
          }
        tap_ok(ts == 0 && dodd <= 1e-13 * big && even == 0.0,
               "its odd-harmonic variant = the odd columns to %.2g, the even columns %.2g",
               dodd / big, even);
        free(drs);
      }
      free(f);
      setup_free(&a);
      setup_free(&b);
    }
  }

  const int ns1[] = {8, 12, 16, 20, 24};
  test_convergence("sphere", &sphere, ns1, 5, 64, 1e-13, -0.5);
  const int ns2[] = {16, 24, 32, 40, 48, 56, 64};
  test_convergence("prolate v=0.6", &pro, ns2, 7, 128, 1e-9, -0.1);
  const int ns3[] = {32, 48, 64, 80, 96};
  test_convergence("q=10 spheroid", &cigar, ns3, 5, 192, 1e-7, -0.05);
  return tap_done();
}
