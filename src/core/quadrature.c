/* vesiflow: panel product integration for the log-singular single layer. */
#include "vesiflow/quadrature.h"
#include "blas_impl.h"
#include "kernel_impl.h"
#include "vesiflow/status.h"

#include <gsl/gsl_cblas.h>
#include <gsl/gsl_integration.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

void vf_quadrature_free(vf_quadrature *quad) {
  if (!quad) return;
  free(quad->u);
  free(quad->cos_coef);
  free(quad->theta_g);
  free(quad->four_sin);
  free(quad->four_sin_odd);
  memset(quad, 0, sizeof *quad);
}

/* The global far-field layout (quadrature.h): n_panels equal panels of [0, pi] no
 * longer than dmax, their Gauss points and the Fourier modes there.  The modes
 * m = 16 a + b come from sin/cos(16 a theta) and sin/cos(b theta) by the addition
 * theorem, both factors by rotation recurrences in long double (where it is wider
 * than double; 16 + n / 16 steps per point), so that sin(m theta_p) for m up to
 * n ~ 1000 is good to a few ulp without a serial chain of n rotations. */
static int global_layout(vf_quadrature *quad) {
  enum { B = 16 };
  const int n = quad->n, q = quad->q;
  const int np = (int)ceil(M_PI / quad->dmax * (1.0 - 1e-12));
  const int P = np * q;
  quad->theta_g = malloc(2 * (size_t)P * sizeof(double));
  quad->four_sin = malloc(2 * (size_t)P * n * sizeof(double));
  if (!quad->theta_g || !quad->four_sin) return VF_ENOMEM;
  quad->n_panels = np;
  quad->n_points = P;
  quad->panel = M_PI / np;
  quad->weight_g = quad->theta_g + P;
  quad->four_cos = quad->four_sin + (size_t)P * n;
  for (int k = 0; k < np; ++k)
    for (int j = 0; j < q; ++j) {
      const int p = k * q + j;
      const double th = k * quad->panel + quad->panel * quad->u[j];
      quad->theta_g[p] = th;
      quad->weight_g[p] = quad->panel * quad->w[j];
      double cb[B], sb[B]; /* cos, sin (b theta), b < B */
      long double c = 1.0L, s = 0.0L;
      const long double c1 = cosl(th), s1 = sinl(th), cB = cosl(B * (long double)th),
                        sB = sinl(B * (long double)th);
      for (int b = 0; b < B; ++b) {
        cb[b] = (double)c;
        sb[b] = (double)s;
        const long double cn = c * c1 - s * s1;
        s = s * c1 + c * s1;
        c = cn;
      }
      double *fs = quad->four_sin + (size_t)p * n, *fc = quad->four_cos + (size_t)p * n;
      c = 1.0L;
      s = 0.0L;
      for (int m0 = 0; m0 <= n; m0 += B) { /* block m0 = B a: c, s = cos, sin(m0 theta) */
        const double ca = (double)c, sa = (double)s;
        const int top = m0 + B - 1 < n ? m0 + B - 1 : n;
        for (int m = m0; m <= top; ++m) {
          const int b = m - m0;
          if (m >= 1) fs[m - 1] = sa * cb[b] + ca * sb[b];
          if (m < n) fc[m] = ca * cb[b] - sa * sb[b];
        }
        const long double cn = c * cB - s * sB;
        s = s * cB + c * sB;
        c = cn;
      }
    }
  return VF_OK;
}

/* The odd modes' tables (quadrature.h), copied out of the full ones: the far-field
 * modes 2m + 1 at the global points, and the folded analysis on the upper half of
 * the nodes, where a node and its mirror image carry equal shares of an odd mode
 * (twice the weight, the middle node of an odd n once). */
static int odd_layout(vf_quadrature *quad) {
  const int n = quad->n, h = (n + 1) / 2, P = quad->n_points;
  quad->n_half = h;
  quad->four_sin_odd = malloc((2 * (size_t)P * h + 2 * (size_t)h * h) * sizeof(double));
  if (!quad->four_sin_odd) return VF_ENOMEM;
  quad->four_cos_odd = quad->four_sin_odd + (size_t)P * h;
  quad->sin_odd_coef = quad->four_cos_odd + (size_t)P * h;
  quad->cos_odd_coef = quad->sin_odd_coef + (size_t)h * h;
  for (int p = 0; p < P; ++p)
    for (int m = 0; m < h; ++m) {
      const int k = 2 * m + 1; /* sine column k - 1, cosine column k */
      quad->four_sin_odd[(size_t)p * h + m] = quad->four_sin[(size_t)p * n + k - 1];
      quad->four_cos_odd[(size_t)p * h + m] = k < n ? quad->four_cos[(size_t)p * n + k] : 0.0;
    }
  for (int m = 0; m < h; ++m)
    for (int j = 0; j < h; ++j) {
      const int k = 2 * m + 1;
      const double twice = j == n - 1 - j ? 1.0 : 2.0;
      quad->sin_odd_coef[(size_t)m * h + j] = twice * quad->sin_coef[(size_t)(k - 1) * n + j];
      quad->cos_odd_coef[(size_t)m * h + j] =
          k < n ? twice * quad->cos_coef[(size_t)k * n + j] : 0.0;
    }
  return VF_OK;
}

int vf_quadrature_alloc(vf_quadrature *quad, const vf_grid *grid) {
  if (!quad || !grid || grid->n < 4) return VF_EINVAL;
  const int n = grid->n, q = VF_QUAD_POINTS;
  memset(quad, 0, sizeof *quad);
  quad->u = malloc(3 * (size_t)q * sizeof(double));
  quad->cos_coef = malloc(2 * (size_t)n * n * sizeof(double));
  gsl_integration_glfixed_table *t = gsl_integration_glfixed_table_alloc(q);
  if (!quad->u || !quad->cos_coef || !t) {
    if (t) gsl_integration_glfixed_table_free(t);
    vf_quadrature_free(quad);
    return VF_ENOMEM;
  }
  quad->n = n;
  quad->q = q;
  quad->w = quad->u + q;
  quad->logc = quad->u + 2 * q;
  quad->sin_coef = quad->cos_coef + (size_t)n * n;
  quad->dmax = fmin(6.0 * M_PI / n, M_PI / 4.0);
  for (int j = 0; j < q; ++j) {
    gsl_integration_glfixed_point(0.0, 1.0, (size_t)j, &quad->u[j], &quad->w[j], t);
  }
  gsl_integration_glfixed_table_free(t);
  /* Product weights for ln u: interpolate at the Gauss points in Legendre
   * polynomials P_k(2u - 1) (coefficients (2k+1) sum_j w_j P_k(t_j) f_j) and
   * integrate each against ln u exactly. */
  for (int j = 0; j < q; ++j) {
    const double tj = 2.0 * quad->u[j] - 1.0;
    double p0 = 1.0, p1 = tj, om = -1.0; /* k = 0 term: (2*0+1) mu_0 P_0 = -1 */
    for (int k = 1; k < q; ++k) {
      const double mu = (k % 2 ? 1.0 : -1.0) / ((double)k * (k + 1));
      om += (2.0 * k + 1.0) * mu * p1;
      const double p2 = ((2.0 * k + 1.0) * tj * p1 - k * p0) / (k + 1.0);
      p0 = p1;
      p1 = p2;
    }
    quad->logc[j] = quad->w[j] * om - quad->w[j] * log(quad->u[j]);
  }
  /* Discrete cosine / sine analysis on the midpoint nodes theta_j:
   * a_k = (2/n) sum_j f_j cos(k theta_j) (a_0 with 1/n), k < n;
   * b_k = (2/n) sum_j f_j sin(k theta_j) (b_n with 1/n), 1 <= k <= n. */
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j) {
      const double c = grid->cos_table[(size_t)j * n + k];
      quad->cos_coef[(size_t)k * n + j] = (k == 0 ? 1.0 : 2.0) / n * c;
      const int kk = k + 1;
      const long m = ((long)(2 * j + 1) * kk) % (4L * n);
      const double s = sin(m * M_PI / (2.0 * n));
      quad->sin_coef[(size_t)k * n + j] = (kk == n ? 1.0 : 2.0) / n * s;
    }
  if (global_layout(quad) || odd_layout(quad)) {
    vf_quadrature_free(quad);
    return VF_ENOMEM;
  }
  return VF_OK;
}

/* rho and z of the shape at the q points theta[] of a panel: rotation
 * recurrences for sin/cos(j theta), run across the points (independent chains
 * that vectorise) rather than along j for one point (a serial dependency). */
static void shape_at_points(const vf_shape *sh, const double *theta, double *rho, double *z) {
  double c1[VF_QUAD_POINTS], s1[VF_QUAD_POINTS], c[VF_QUAD_POINTS], s[VF_QUAD_POINTS];
  for (int p = 0; p < VF_QUAD_POINTS; ++p) {
    c1[p] = cos(theta[p]);
    s1[p] = sin(theta[p]);
    c[p] = 1.0;
    s[p] = 0.0;
    rho[p] = 0.0;
    z[p] = sh->z[0];
  }
  for (int j = 1; j <= sh->n_harmonics; ++j) {
    const double pj = 2.0 * sh->rho[j], zj = 2.0 * sh->z[j];
#ifdef _OPENMP
#pragma omp simd
#endif
    for (int p = 0; p < VF_QUAD_POINTS; ++p) {
      const double cn = c[p] * c1[p] - s[p] * s1[p];
      s[p] = s[p] * c1[p] + c[p] * s1[p];
      c[p] = cn;
      rho[p] += pj * s[p];
      z[p] += zj * c[p];
    }
  }
}

/* rho(theta) - rho(theta_i) and z(theta) - z(theta_i) without cancellation:
 * sin a - sin b = 2 cos((a+b)/2) sin((a-b)/2), cos a - cos b = -2 sin((a+b)/2) sin((a-b)/2). */
static void shape_diff(const vf_shape *sh, double theta, double theta_i, double *drho, double *dz) {
  const double al = 0.5 * (theta + theta_i), be = 0.5 * (theta - theta_i);
  const double ca = cos(al), sa = sin(al), cb = cos(be), sb = sin(be);
  double c = 1.0, s = 0.0, cc = 1.0, ss = 0.0, dr = 0.0, dzz = 0.0;
  for (int j = 1; j <= sh->n_harmonics; ++j) {
    const double cn = c * ca - s * sa;
    s = s * ca + c * sa;
    c = cn;
    const double ccn = cc * cb - ss * sb;
    ss = ss * cb + cc * sb;
    cc = ccn;
    dr += 4.0 * sh->rho[j] * c * ss;
    dzz -= 4.0 * sh->z[j] * s * ss;
  }
  *drho = dr;
  *dz = dzz;
}

/* Log coefficient S_log of the ring kernel at g (truncated split). */
static void ring_log(const vf__ring_geom *g, double S_log[4]) {
  double kr, kl, er, el;
  vf__split_series(g->m1, &kr, &kl, &er, &el);
  double F11, F31;
  vf__f_direct(g->m, g->m1, -kl, -el, &F11, &F31);
  vf__ring_near(g, -kl, -el, F11, F31, S_log);
}

/* One side of the near region of a target, of length len: the distances from
 * theta_i of the panel ends, outward.  The touching panel is at most d0 long, the
 * others double up to dmax; a short remainder is merged into the last panel only
 * where that panel stays at least half its length away from theta_i (else it is a
 * panel of its own, which is farther away than it is long). */
static int side_panels(double len, double d0, double dmax, double *ends, int cap) {
  int np = 0;
  double at = 0.0, d = d0;
  while (at < len && np < cap) {
    double next = at + d;
    const double dn = fmin(2.0 * d, dmax);
    if (next >= len || (np > 0 && len - next < 0.5 * dn && len - at <= 2.0 * at)) next = len;
    ends[np++] = next;
    at = next;
    d = dn;
  }
  return np;
}

/* The near region of the target at th_i: the global panels k0..k1 (the one that
 * holds th_i and its neighbours), [lo, hi] in theta.  Every other global panel is
 * then at least its own length away from th_i, and farther still from the mirror
 * images -th_i, 2 pi - th_i and from the kernel's complex singularities (within
 * ~ 2 rho_i / |R_theta| of th_i, which the near region holds or which are closer to
 * th_i than the panel): the Gauss rule on it converges like (3 + sqrt 8)^(-2q). */
static void near_region(const vf_quadrature *quad, double th_i, int *k0, int *k1, double *lo,
                        double *hi) {
  const int np = quad->n_panels;
  int c = (int)(th_i / quad->panel);
  if (c > np - 1) c = np - 1;
  if (c < 0) c = 0;
  *k0 = c > 0 ? c - 1 : 0;
  *k1 = c < np - 1 ? c + 1 : np - 1;
  *lo = *k0 > 0 ? *k0 * quad->panel : 0.0;
  *hi = *k1 < np - 1 ? (*k1 + 1) * quad->panel : M_PI;
}

/* rho and z of the shape at the global points: the Fourier tables times the
 * coefficients (2 P_j, Z_0, 2 Z_j; N < n). */
static void global_shape(const vf_quadrature *quad, const vf_shape *sh, double *rho, double *z) {
  const int N = sh->n_harmonics, n = quad->n, P = quad->n_points;
  double cr[VF_MAX_HARMONICS + 1], cz[VF_MAX_HARMONICS + 1];
  for (int j = 1; j <= N; ++j) cr[j - 1] = 2.0 * sh->rho[j], cz[j] = 2.0 * sh->z[j];
  cz[0] = sh->z[0];
  cblas_dgemv(CblasRowMajor, CblasNoTrans, P, N, 1.0, quad->four_sin, n, cr, 1, 0.0, rho, 1);
  cblas_dgemv(CblasRowMajor, CblasNoTrans, P, N + 1, 1.0, quad->four_cos, n, cz, 1, 0.0, z, 1);
}

/* Target rows per block of the far-field products: enough blocks to share among
 * the threads, enough rows for BLAS to run near its peak. */
static int block_rows(int h) {
  int nt = 1;
#ifdef _OPENMP
  nt = omp_get_max_threads();
#endif
  int b = (h + 2 * nt - 1) / (2 * nt);
  return b < 8 ? 8 : b > 128 ? 128 : b;
}

/* Pair geometry of the field point (rho, .) and the ring at offsets dr = rho1 - rho,
 * dz = z1 - z: the same arithmetic as vf__ring_geom_set, with r^2 from the offsets
 * (cancellation-free when they come from shape_diff). */
static inline void pair_geom(double rho, double rho1, double dr, double dz, vf__ring_geom *g) {
  g->s = rho1;
  g->s0 = rho;
  g->dz = dz;
  const double sp = rho1 + rho;
  g->rp2 = dz * dz + sp * sp;
  g->r2 = dz * dz + dr * dr;
  g->rp = sqrt(g->rp2);
  g->m = 4.0 * rho * rho1 / g->rp2;
  g->m1 = g->r2 / g->rp2;
}

/* The Gauss points of one panel of target i: theta, the plain weight d w_j, the
 * log weight 2 d c_j (panels touching the target only, else 0), the ring radius
 * and the offsets of ring from target. */
typedef struct panel_points {
  double th[VF_QUAD_POINTS], wq[VF_QUAD_POINTS], wl[VF_QUAD_POINTS];
  double rho1[VF_QUAD_POINTS], dr[VF_QUAD_POINTS], dz[VF_QUAD_POINTS];
  double c1[VF_QUAD_POINTS], s1[VF_QUAD_POINTS]; /* cos, sin of theta */
} panel_points;

static void panel_fill(const vf_quadrature *quad, const vf_shape *sh, double th_i, double rho_i,
                       double z_i, double sgn, double start, double d, int touching,
                       panel_points *P) {
  const int q = quad->q;
  for (int j = 0; j < q; ++j) {
    P->th[j] = th_i + sgn * (start + d * quad->u[j]);
    P->wq[j] = d * quad->w[j];
    P->wl[j] = touching ? 2.0 * d * quad->logc[j] : 0.0;
    P->c1[j] = cos(P->th[j]);
    P->s1[j] = sin(P->th[j]);
  }
  if (touching) {
    for (int j = 0; j < q; ++j) {
      shape_diff(sh, P->th[j], th_i, &P->dr[j], &P->dz[j]);
      P->rho1[j] = rho_i + P->dr[j];
    }
  } else {
    double z1[VF_QUAD_POINTS];
    shape_at_points(sh, P->th, P->rho1, z1);
    for (int j = 0; j < q; ++j) {
      P->dr[j] = P->rho1[j] - rho_i;
      P->dz[j] = z1[j] - z_i;
    }
  }
}

/* Length of the two panels touching target i: half the distance to the poles and
 * to the kernel's complex singularities (~ rho_i / |R_theta| away), which keeps
 * m1 <= 1/16 on them, where the log split is analytic and of moderate size in a
 * complex neighbourhood. */
static double touching_length(const vf_quadrature *quad, const vf_grid *grid,
                              const vf_geometry *geo, int i) {
  const double th_i = grid->theta[i], speed_theta = geo->speed[i] / M_PI; /* |R_theta| */
  return fmin(0.5 * fmin(th_i, M_PI - th_i), fmin(quad->dmax, 0.5 * geo->rho[i] / speed_theta));
}

/* Moments of one panel against the Fourier modes, the rotation recurrence run
 * across the panel's points so that it vectorises:
 *   S0[k-1] += sum_j ws0_j sin(k th_j), S1 likewise (k = 1..ks),
 *   C0[k] += sum_j wc0_j cos(k th_j), C1 likewise (k = 0..kc). */
static void panel_moments(const panel_points *P, const double *ws0, const double *ws1,
                          const double *wc0, const double *wc1, int ks, int kc, double *S0,
                          double *S1, double *C0, double *C1) {
  double cq[VF_QUAD_POINTS], sq[VF_QUAD_POINTS];
  double a0 = 0.0, a1 = 0.0;
  for (int j = 0; j < VF_QUAD_POINTS; ++j) {
    cq[j] = 1.0;
    sq[j] = 0.0;
    a0 += wc0[j];
    a1 += wc1[j];
  }
  C0[0] += a0;
  C1[0] += a1;
  const int kmax = ks > kc ? ks : kc;
  for (int k = 1; k <= kmax; ++k) {
    double b0 = 0.0, b1 = 0.0, b2 = 0.0, b3 = 0.0;
#ifdef _OPENMP
#pragma omp simd reduction(+ : b0, b1, b2, b3)
#endif
    for (int j = 0; j < VF_QUAD_POINTS; ++j) {
      const double cn = cq[j] * P->c1[j] - sq[j] * P->s1[j];
      sq[j] = sq[j] * P->c1[j] + cq[j] * P->s1[j];
      cq[j] = cn;
      b0 += ws0[j] * sq[j];
      b1 += ws1[j] * sq[j];
      b2 += wc0[j] * cq[j];
      b3 += wc1[j] * cq[j];
    }
    if (k <= ks) {
      S0[k - 1] += b0;
      S1[k - 1] += b1;
    }
    if (k <= kc) {
      C0[k] += b2;
      C1[k] += b3;
    }
  }
}

/* The same against the odd modes k = 2m + 1 only (m = 0..h-1, stored at m), the
 * recurrence stepping by 2 theta: S0[m] += sum_j ws0_j sin(k th_j), C0[m] likewise. */
static void panel_moments_odd(const panel_points *P, const double *ws0, const double *ws1,
                              const double *wc0, const double *wc1, int h, double *S0, double *S1,
                              double *C0, double *C1) {
  double cq[VF_QUAD_POINTS], sq[VF_QUAD_POINTS], c2[VF_QUAD_POINTS], s2[VF_QUAD_POINTS];
  for (int j = 0; j < VF_QUAD_POINTS; ++j) {
    cq[j] = P->c1[j];
    sq[j] = P->s1[j];
    c2[j] = P->c1[j] * P->c1[j] - P->s1[j] * P->s1[j];
    s2[j] = 2.0 * P->s1[j] * P->c1[j];
  }
  for (int m = 0; m < h; ++m) {
    double b0 = 0.0, b1 = 0.0, b2 = 0.0, b3 = 0.0;
#ifdef _OPENMP
#pragma omp simd reduction(+ : b0, b1, b2, b3)
#endif
    for (int j = 0; j < VF_QUAD_POINTS; ++j) {
      b0 += ws0[j] * sq[j];
      b1 += ws1[j] * sq[j];
      b2 += wc0[j] * cq[j];
      b3 += wc1[j] * cq[j];
      const double cn = cq[j] * c2[j] - sq[j] * s2[j];
      sq[j] = sq[j] * c2[j] + cq[j] * s2[j];
      cq[j] = cn;
    }
    S0[m] += b0;
    S1[m] += b1;
    C0[m] += b2;
    C1[m] += b3;
  }
}

/* Moments of the near region of target i: M[a][b][k], a velocity comp, b force comp,
 * b = rho: sin(k theta), k = 1..n stored at k-1; b = z: cos(k theta), k = 0..n-1; or,
 * with `odd`, the odd modes alone (h of each, panel_moments_odd). */
static void target_moments(const vf_quadrature *quad, const vf_shape *sh, const vf_geometry *geo,
                           const vf_grid *grid, int i, int odd, double *Mrr, double *Mzr,
                           double *Mrz, double *Mzz) {
  const int n = odd ? quad->n_half : quad->n, q = quad->q;
  const double th_i = grid->theta[i], rho_i = geo->rho[i], z_i = geo->z[i];
  int k0, k1;
  double lo, hi;
  near_region(quad, th_i, &k0, &k1, &lo, &hi);
  const double d0 = touching_length(quad, grid, geo, i);
  memset(Mrr, 0, (size_t)n * sizeof *Mrr);
  memset(Mzr, 0, (size_t)n * sizeof *Mzr);
  memset(Mrz, 0, (size_t)n * sizeof *Mrz);
  memset(Mzz, 0, (size_t)n * sizeof *Mzz);
  const double pref = 1.0 / (8.0 * M_PI * M_PI);
  double ends[256];
  for (int side = 0; side < 2; ++side) {
    const double len = side ? hi - th_i : th_i - lo, sgn = side ? 1.0 : -1.0;
    const int np = side_panels(len, d0, quad->dmax, ends, 256);
    double start = 0.0;
    for (int p = 0; p < np; ++p) {
      const double d = ends[p] - start;
      panel_points P;
      panel_fill(quad, sh, th_i, rho_i, z_i, sgn, start, d, p == 0, &P);
      double wS[4][VF_QUAD_POINTS];
      for (int j = 0; j < q; ++j) {
        double S[4], L[4] = {0.0, 0.0, 0.0, 0.0};
        vf__ring_geom g;
        pair_geom(rho_i, P.rho1[j], P.dr[j], P.dz[j], &g);
        vf__ring_stokeslet(&g, S);
        if (p == 0) ring_log(&g, L);
        for (int k = 0; k < 4; ++k)
          wS[k][j] =
              p == 0 ? pref * (P.wq[j] * S[k] + P.wl[j] * L[k]) : pref * d * quad->w[j] * S[k];
      }
      if (odd)
        panel_moments_odd(&P, wS[0], wS[2], wS[1], wS[3], n, Mrr, Mzr, Mrz, Mzz);
      else
        panel_moments(&P, wS[0], wS[2], wS[1], wS[3], n, n - 1, Mrr, Mzr, Mrz, Mzz);
      start = ends[p];
    }
  }
}

/* Weighted kernel values of target i at the global points of its far panels (zero
 * on the near panels k0..k1): W_k[p] = w_p S_k / (8 pi^2). */
static void far_row_matrix(const vf_quadrature *quad, double rho_i, double z_i, int k0, int k1,
                           const double *rho_g, const double *z_g, double *W0, double *W1,
                           double *W2, double *W3) {
  const int q = quad->q;
  const double pref = 1.0 / (8.0 * M_PI * M_PI);
  for (int k = 0; k < quad->n_panels; ++k) {
    const int p0 = k * q;
    if (k >= k0 && k <= k1) {
      for (int p = p0; p < p0 + q; ++p) W0[p] = W1[p] = W2[p] = W3[p] = 0.0;
      continue;
    }
    for (int p = p0; p < p0 + q; ++p) {
      double S[4];
      vf__ring_geom g;
      pair_geom(rho_i, rho_g[p], rho_g[p] - rho_i, z_g[p] - z_i, &g);
      vf__ring_stokeslet(&g, S);
      const double wp = pref * quad->weight_g[p];
      W0[p] = wp * S[0];
      W1[p] = wp * S[1];
      W2[p] = wp * S[2];
      W3[p] = wp * S[3];
    }
  }
}

/* dS/dx at a pair in the directions x = rho1 (0), z1 (1) and the field point's rho
 * (2), by the analytic gradient (vf__ring_stokeslet_gradient; rho1 > 0 at every
 * Gauss point); the field point's z is -d/dz1.  With `with_log`, the same for the log
 * coefficient S_log by fourth-order central differences: S_log is analytic at
 * coincidence (radius ~rho), and a step below r/4 keeps the stencil off the pair
 * (truncation ~(h/rho)^4, rounding ~eps rho/h relative). */
static void kernel_gradient(double rho, double rho1, double dr, double dz, int with_log,
                            double dS[3][4], double dL[3][4]) {
  vf__ring_geom g;
  double S[4];
  pair_geom(rho, rho1, dr, dz, &g);
  vf__ring_stokeslet_gradient(&g, dr, S, dS);
  for (int dir = 0; dir < 3; ++dir)
    for (int k = 0; k < 4; ++k) dL[dir][k] = 0.0;
  if (!with_log) return;
  const double r = sqrt(dr * dr + dz * dz), hl = fmin(0.25 * r, 1e-3 * fmin(rho, rho1));
  static const double off[4] = {1.0, -1.0, 2.0, -2.0}, wt[4] = {8.0, -8.0, -1.0, 1.0};
  for (int dir = 0; dir < 3; ++dir) {
    for (int o = 0; o < 4; ++o) {
      const double e = off[o] * hl;
      if (dir == 0)
        pair_geom(rho, rho1 + e, dr + e, dz, &g);
      else if (dir == 1)
        pair_geom(rho, rho1, dr, dz + e, &g);
      else
        pair_geom(rho + e, rho1, dr - e, dz, &g);
      ring_log(&g, S);
      for (int k = 0; k < 4; ++k) dL[dir][k] += wt[o] * S[k];
    }
    for (int k = 0; k < 4; ++k) dL[dir][k] /= 12.0 * hl;
  }
}

/* The band-limited interpolants of the node density at a panel's points:
 * qr = sum_{k=1..n} b_k sin(k th), qz = sum_{k<n} a_k cos(k th). */
static void density_at_points(const panel_points *P, const double *b, const double *a, int n,
                              double *qr, double *qz) {
  double cq[VF_QUAD_POINTS], sq[VF_QUAD_POINTS];
  for (int j = 0; j < VF_QUAD_POINTS; ++j) {
    cq[j] = 1.0;
    sq[j] = 0.0;
    qr[j] = 0.0;
    qz[j] = a[0];
  }
  for (int k = 1; k <= n; ++k) {
    const double bk = b[k - 1], ak = k < n ? a[k] : 0.0;
#ifdef _OPENMP
#pragma omp simd
#endif
    for (int j = 0; j < VF_QUAD_POINTS; ++j) {
      const double cn = cq[j] * P->c1[j] - sq[j] * P->s1[j];
      sq[j] = sq[j] * P->c1[j] + cq[j] * P->s1[j];
      cq[j] = cn;
      qr[j] += bk * sq[j];
      qz[j] += ak * cq[j];
    }
  }
}

/* Shape derivative of the near region of target i (see quadrature.h): rows a = rho, z
 * of the columns dP_j (j = 1..N) and dZ_j (j = 0..N), the Z_0 column still doubled;
 * targ[a][c] collects the integrand's derivative with respect to the target's own
 * coordinate c = rho, z (over all points: the far part adds its share). */
static void target_shape_derivative(const vf_quadrature *quad, const vf_shape *sh,
                                    const vf_geometry *geo, const vf_grid *grid, int i,
                                    const double *b, const double *a, int N, int odd,
                                    double *Dr_rho, double *Dr_z, double *Dz_rho, double *Dz_z,
                                    double targ[2][2]) {
  const int n = quad->n, q = quad->q;
  const double th_i = grid->theta[i], rho_i = geo->rho[i], z_i = geo->z[i];
  const double d0 = touching_length(quad, grid, geo, i);
  int k0, k1;
  double lo, hi;
  near_region(quad, th_i, &k0, &k1, &lo, &hi);
  memset(Dr_rho, 0, (size_t)(N + 1) * sizeof *Dr_rho);
  memset(Dr_z, 0, (size_t)(N + 1) * sizeof *Dr_z);
  memset(Dz_rho, 0, (size_t)(N + 1) * sizeof *Dz_rho);
  memset(Dz_z, 0, (size_t)(N + 1) * sizeof *Dz_z);
  const double pref = 1.0 / (8.0 * M_PI * M_PI);
  targ[0][0] = targ[0][1] = targ[1][0] = targ[1][1] = 0.0; /* [velocity comp][target coord] */
  /* with `odd`, the moments of the odd harmonics j = 2m + 1 (m < ho) at m first */
  const int ho = (N + 1) / 2;
  double ends[256];
  for (int side = 0; side < 2; ++side) {
    const double len = side ? hi - th_i : th_i - lo, sgn = side ? 1.0 : -1.0;
    const int np = side_panels(len, d0, quad->dmax, ends, 256);
    double start = 0.0;
    for (int p = 0; p < np; ++p) {
      const double d = ends[p] - start;
      panel_points P;
      panel_fill(quad, sh, th_i, rho_i, z_i, sgn, start, d, p == 0, &P);
      double qr[VF_QUAD_POINTS], qz[VF_QUAD_POINTS];
      density_at_points(&P, b, a, n, qr, qz);
      /* weighted dS q: [velocity comp][source coordinate rho1, z1] at the points */
      double w[2][2][VF_QUAD_POINTS];
      for (int j = 0; j < q; ++j) {
        double dS[3][4], dL[3][4];
        kernel_gradient(rho_i, P.rho1[j], P.dr[j], P.dz[j], p == 0, dS, dL);
        double c[3][2]; /* (w dS + wl dL) q per direction and velocity comp */
        for (int dir = 0; dir < 3; ++dir)
          for (int al = 0; al < 2; ++al) {
            const double *s = dS[dir] + 2 * al, *l = dL[dir] + 2 * al;
            c[dir][al] = pref * (P.wq[j] * (s[0] * qr[j] + s[1] * qz[j]) +
                                 P.wl[j] * (l[0] * qr[j] + l[1] * qz[j]));
          }
        for (int al = 0; al < 2; ++al) {
          w[al][0][j] = 2.0 * c[0][al]; /* the perturbation 2 sin(j theta) of P_j */
          w[al][1][j] = c[1][al];
          targ[al][0] += c[2][al];
          targ[al][1] -= c[1][al]; /* d/dz = -d/dz1 */
        }
      }
      /* Z_j moves z by 2 cos(j theta) (j >= 1) and Z_0 by 1 (halved in target_finish) */
      double wz[2][VF_QUAD_POINTS];
      for (int j = 0; j < q; ++j) wz[0][j] = 2.0 * w[0][1][j], wz[1][j] = 2.0 * w[1][1][j];
      if (odd)
        panel_moments_odd(&P, w[0][0], w[1][0], wz[0], wz[1], ho, Dr_rho, Dr_z, Dz_rho, Dz_z);
      else
        panel_moments(&P, w[0][0], w[1][0], wz[0], wz[1], N, N, Dr_rho + 1, Dr_z + 1, Dz_rho, Dz_z);
      start = ends[p];
    }
  }
  if (odd) /* spread m -> j = 2m + 1, the even harmonics 0 (from the top: j >= m) */
    for (int m = ho - 1; m >= 0; --m) {
      const int j = 2 * m + 1;
      Dr_rho[j] = Dr_rho[m], Dr_z[j] = Dr_z[m], Dz_rho[j] = Dz_rho[m], Dz_z[j] = Dz_z[m];
      Dr_rho[j - 1] = Dr_z[j - 1] = Dz_rho[j - 1] = Dz_z[j - 1] = 0.0;
    }
}

/* The far part of the shape derivative of target i: the weighted integrand at the
 * global points of its far panels (zero on k0..k1) for the moments against
 * 2 sin(j theta) (W_rho, velocity comp a) and 2 cos(j theta) (W_z), and its share
 * of targ (see target_shape_derivative). */
static void far_row_shape_derivative(const vf_quadrature *quad, double rho_i, double z_i, int k0,
                                     int k1, const double *rho_g, const double *z_g,
                                     const double *qr_g, const double *qz_g, double *Wr0,
                                     double *Wr1, double *Wz0, double *Wz1, double targ[2][2]) {
  const int q = quad->q;
  const double pref = 1.0 / (8.0 * M_PI * M_PI);
  for (int k = 0; k < quad->n_panels; ++k) {
    const int p0 = k * q;
    if (k >= k0 && k <= k1) {
      for (int p = p0; p < p0 + q; ++p) Wr0[p] = Wr1[p] = Wz0[p] = Wz1[p] = 0.0;
      continue;
    }
    for (int p = p0; p < p0 + q; ++p) {
      double dS[3][4], dL[3][4];
      kernel_gradient(rho_i, rho_g[p], rho_g[p] - rho_i, z_g[p] - z_i, 0, dS, dL);
      const double wp = pref * quad->weight_g[p];
      double c[3][2];
      for (int dir = 0; dir < 3; ++dir)
        for (int al = 0; al < 2; ++al) {
          const double *s = dS[dir] + 2 * al;
          c[dir][al] = wp * (s[0] * qr_g[p] + s[1] * qz_g[p]);
        }
      Wr0[p] = 2.0 * c[0][0];
      Wr1[p] = 2.0 * c[0][1];
      Wz0[p] = 2.0 * c[1][0];
      Wz1[p] = 2.0 * c[1][1];
      for (int al = 0; al < 2; ++al) {
        targ[al][0] += c[2][al];
        targ[al][1] -= c[1][al];
      }
    }
  }
}

/* The last terms of target i's shape derivative, once near and far moments are in. */
static void target_finish(double th_i, int N, const double targ[2][2], double *Dr_rho, double *Dr_z,
                          double *Dz_rho, double *Dz_z) {
  Dz_rho[0] *= 0.5; /* the moments took 2 cos(0 theta) for Z_0 */
  Dz_z[0] *= 0.5;
  /* the target's own displacement: d rho_i = sum 2 dP_j sin(j theta_i), d z_i likewise */
  for (int j = 0; j <= N; ++j) {
    const double sj = 2.0 * sin(j * th_i), cj = j ? 2.0 * cos(j * th_i) : 1.0;
    if (j > 0) {
      Dr_rho[j] += targ[0][0] * sj;
      Dr_z[j] += targ[1][0] * sj;
    }
    Dz_rho[j] += targ[0][1] * cj;
    Dz_z[j] += targ[1][1] * cj;
  }
  Dr_rho[0] = Dr_z[0] = 0.0;
}

/* Up-down symmetry of the curve itself (P(1 - tau) = P(tau), Z(1 - tau) = -Z(tau)):
 * the symmetric subspace, or a general shape whose even harmonics and Z_0 are zero
 * (the spectrum's general space at a symmetric state). */
static int mirror_symmetric(const vf_shape *s) {
  if (s->symmetric) return 1;
  if (s->z[0] != 0.0) return 0;
  for (int j = 2; j <= s->n_harmonics; j += 2)
    if (s->rho[j] != 0.0 || s->z[j] != 0.0) return 0;
  return 1;
}

/* A node density of the symmetric kind: f_rho even and f_z odd under tau -> 1 - tau,
 * to 1e-12 of its size (the force of a mirror-symmetric shape is, to round-off). */
static int density_mirror_symmetric(const double *f, int n) {
  double big = 0.0, odd = 0.0;
  for (int i = 0; i < n; ++i) {
    big = fmax(big, fmax(fabs(f[i]), fabs(f[n + i])));
    odd = fmax(odd, fmax(fabs(f[i] - f[n - 1 - i]), fabs(f[n + i] + f[2 * n - 1 - i])));
  }
  return odd <= 1e-12 * big;
}

/* What every target block of shape_derivative shares: the shape, the density's
 * interpolation coefficients, the shape and q at the global points, the outputs. */
typedef struct sd_job {
  const vf_quadrature *quad;
  const vf_grid *grid;
  const vf_shape *shape;
  const vf_geometry *geometry;
  double *coef;                            /* 2n: sine and cosine coefficients of q */
  double *qn;                              /* 2n: q at the nodes */
  double *glob;                            /* 4P: rho, z, q_rho, q_z at the global points */
  const double *rho_g, *z_g, *qr_g, *qz_g; /* P each: at the global points */
  int n, N, P, ho, hq, odd, bt;            /* bt: targets per block */
  size_t w;                                /* N + 1: the row length of the outputs */
  double *d_rho, *d_z;
} sd_job;

static void sd_job_free(sd_job *jb) {
  free(jb->coef);
  free(jb->qn);
  free(jb->glob);
}

/* The job of shape_derivative: its buffers, the interpolation coefficients of
 * q = f |R_tau|, and the shape and q at the global points (shared by all targets). */
static int sd_job_init(sd_job *jb, const vf_quadrature *quad, const vf_grid *grid,
                       const vf_shape *shape, const vf_geometry *geometry, const double *density,
                       int odd, double *d_rho, double *d_z) {
  const int n = grid->n, N = shape->n_harmonics, P = quad->n_points;
  memset(jb, 0, sizeof *jb);
  jb->quad = quad;
  jb->grid = grid;
  jb->shape = shape;
  jb->geometry = geometry;
  jb->n = n;
  jb->N = N;
  jb->P = P;
  jb->ho = (N + 1) / 2;
  jb->hq = quad->n_half;
  jb->odd = odd;
  jb->w = (size_t)N + 1;
  jb->d_rho = d_rho;
  jb->d_z = d_z;
  double *coef = malloc(2 * (size_t)n * sizeof *coef), *qn = calloc(2 * (size_t)n, sizeof *qn);
  double *glob = malloc(4 * (size_t)P * sizeof *glob);
  jb->coef = coef;
  jb->qn = qn;
  jb->glob = glob;
  if (!coef || !qn || !glob) {
    sd_job_free(jb);
    return VF_ENOMEM;
  }
  for (int j = 0; j < n; ++j) {
    qn[j] = density[j] * geometry->speed[j];
    qn[n + j] = density[n + j] * geometry->speed[j];
  }
  cblas_dgemv(CblasRowMajor, CblasNoTrans, n, n, 1.0, quad->sin_coef, n, qn, 1, 0.0, coef, 1);
  cblas_dgemv(CblasRowMajor, CblasNoTrans, n, n, 1.0, quad->cos_coef, n, qn + n, 1, 0.0, coef + n,
              1);
  double *rho_g = glob, *z_g = glob + P, *qr_g = glob + 2 * P, *qz_g = glob + 3 * P;
  global_shape(quad, shape, rho_g, z_g);
  cblas_dgemv(CblasRowMajor, CblasNoTrans, P, n, 1.0, quad->four_sin, n, coef, 1, 0.0, qr_g, 1);
  cblas_dgemv(CblasRowMajor, CblasNoTrans, P, n, 1.0, quad->four_cos, n, coef + n, 1, 0.0, qz_g, 1);
  jb->rho_g = rho_g;
  jb->z_g = z_g;
  jb->qr_g = qr_g;
  jb->qz_g = qz_g;
  return VF_OK;
}

/* Targets i0 .. i0 + rows - 1: the near region of each by its own panels (into the
 * outputs and targ), the weighted integrands of the far part (W: four blocks of bt x P). */
static void block_targets(const sd_job *jb, int i0, int rows, double *W, double (*targ)[2][2]) {
  const vf_quadrature *quad = jb->quad;
  const vf_grid *grid = jb->grid;
  const vf_geometry *geometry = jb->geometry;
  const int n = jb->n, N = jb->N, P = jb->P, bt = jb->bt;
  const size_t w = jb->w;
  double *d_rho = jb->d_rho, *d_z = jb->d_z;
  double *W0 = W, *W1 = W + (size_t)bt * P, *W2 = W + 2 * (size_t)bt * P,
         *W3 = W + 3 * (size_t)bt * P;
  for (int r = 0; r < rows; ++r) {
    const int i = i0 + r;
    int k0, k1;
    double lo, hi;
    near_region(quad, grid->theta[i], &k0, &k1, &lo, &hi);
    target_shape_derivative(quad, jb->shape, geometry, grid, i, jb->coef, jb->coef + n, N, jb->odd,
                            d_rho + i * w, d_rho + (n + i) * w, d_z + i * w, d_z + (n + i) * w,
                            targ[r]);
    const size_t o = (size_t)r * P;
    far_row_shape_derivative(quad, geometry->rho[i], geometry->z[i], k0, k1, jb->rho_g, jb->z_g,
                             jb->qr_g, jb->qz_g, W0 + o, W1 + o, W2 + o, W3 + o, targ[r]);
  }
}

/* The far part of the block's targets: the products of the weighted integrands with the
 * Fourier tables (columns 1..N of four_sin: sin(j theta), j = 1..N; 0..N of four_cos),
 * added to the outputs. */
static void block_far_moments(const sd_job *jb, int i0, int rows, double *W) {
  const vf_quadrature *quad = jb->quad;
  const int n = jb->n, N = jb->N, P = jb->P, bt = jb->bt, ho = jb->ho, hq = jb->hq;
  const size_t w = jb->w;
  double *d_rho = jb->d_rho, *d_z = jb->d_z;
  double *W0 = W, *W1 = W + (size_t)bt * P, *W2 = W + 2 * (size_t)bt * P,
         *W3 = W + 3 * (size_t)bt * P;
  if (jb->odd) { /* the odd harmonics' moments, then spread to the columns j = 2m + 1 */
    double *G = W + 4 * (size_t)bt * P;
    const double *Wk[4] = {W0, W1, W2, W3};
    for (int c = 0; c < 4; ++c)
      cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, rows, ho, P, 1.0, Wk[c], P,
                  c < 2 ? quad->four_sin_odd : quad->four_cos_odd, hq, 0.0, G + (size_t)c * bt * ho,
                  ho);
    for (int r = 0; r < rows; ++r) {
      const size_t i = (size_t)(i0 + r);
      for (int m = 0; m < ho; ++m) {
        const size_t j = 2 * (size_t)m + 1, o = (size_t)r * ho + m;
        d_rho[i * w + j] += G[o];
        d_rho[(n + i) * w + j] += G[(size_t)bt * ho + o];
        d_z[i * w + j] += G[2 * (size_t)bt * ho + o];
        d_z[(n + i) * w + j] += G[3 * (size_t)bt * ho + o];
      }
    }
  } else {
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, rows, N, P, 1.0, W0, P, quad->four_sin,
                n, 1.0, d_rho + i0 * w + 1, (int)w);
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, rows, N, P, 1.0, W1, P, quad->four_sin,
                n, 1.0, d_rho + (n + i0) * w + 1, (int)w);
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, rows, N + 1, P, 1.0, W2, P,
                quad->four_cos, n, 1.0, d_z + i0 * w, (int)w);
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, rows, N + 1, P, 1.0, W3, P,
                quad->four_cos, n, 1.0, d_z + (n + i0) * w, (int)w);
  }
}

/* The block's targets finished: their own displacements (target_finish). */
static void block_finish(const sd_job *jb, int i0, int rows, double (*targ)[2][2]) {
  const int n = jb->n, N = jb->N;
  const size_t w = jb->w;
  double *d_rho = jb->d_rho, *d_z = jb->d_z;
  for (int r = 0; r < rows; ++r) {
    const int i = i0 + r;
    target_finish(jb->grid->theta[i], N, (const double(*)[2])targ[r], d_rho + i * w,
                  d_rho + (n + i) * w, d_z + i * w, d_z + (n + i) * w);
    if (jb->odd) /* the target's own displacement of the even harmonics is not asked for */
      for (int j = 0; j <= N; j += 2)
        d_rho[i * w + j] = d_rho[(n + i) * w + j] = d_z[i * w + j] = d_z[(n + i) * w + j] = 0.0;
  }
}

/* The targets h..n-1 as the mirror images of n-1-i (see shape_derivative), and the
 * outputs checked finite. */
static int mirror_targets(int n, int h, size_t w, double *d_rho, double *d_z) {
  for (int i = h; i < n; ++i) {
    const int i0 = n - 1 - i;
    for (size_t j = 0; j < w; ++j) {
      const double sj = j % 2 ? 1.0 : -1.0;
      d_rho[i * w + j] = sj * d_rho[i0 * w + j];
      d_z[i * w + j] = sj * d_z[i0 * w + j];
      d_rho[(n + i) * w + j] = -sj * d_rho[(n + i0) * w + j];
      d_z[(n + i) * w + j] = -sj * d_z[(n + i0) * w + j];
    }
  }
  int st = VF_OK;
  for (size_t k = 0; k < 2 * (size_t)n * w; ++k)
    if (!isfinite(d_rho[k]) || !isfinite(d_z[k])) st = VF_ENONFINITE;
  return st;
}

/* vf_quadrature_shape_derivative, or with `odd` (a mirror-symmetric shape and a
 * density of the symmetric kind) its odd harmonics alone, the even columns 0. */
static int shape_derivative(const vf_quadrature *quad, const vf_grid *grid, const vf_shape *shape,
                            const vf_geometry *geometry, const double *density, int odd,
                            double *d_rho, double *d_z) {
  if (!quad || !grid || !shape || !geometry || !density || !d_rho || !d_z) return VF_EINVAL;
  const int n = grid->n, N = shape->n_harmonics, P = quad->n_points, ho = (N + 1) / 2;
  if (quad->n != n || geometry->n < n || N >= n || N < 1) return VF_EINVAL;
  if (odd && !mirror_symmetric(shape)) return VF_EINVAL;
  sd_job job;
  int st = sd_job_init(&job, quad, grid, shape, geometry, density, odd, d_rho, d_z);
  if (st) return st;
  /* A mirror-symmetric shape and density: the targets of the lower half are mirror
   * images (see vf_quadrature_single_layer), and the harmonic j moves the curve
   * symmetrically for odd j and antisymmetrically for even j (Z_0 included), so
   * dv_a(tau_{n-1-i})/dc_j = s_a (-1)^(j+1) dv_a(tau_i)/dc_j with s_rho = 1, s_z = -1. */
  const int h =
      odd || (mirror_symmetric(shape) && density_mirror_symmetric(density, n)) ? (n + 1) / 2 : n;
  /* Targets in blocks: the near region of each by its own panels, the far part as
   * products of the block's weighted integrands with the Fourier tables. */
  const int bt = block_rows(h), nblk = (h + bt - 1) / bt;
  job.bt = bt;
#ifdef _OPENMP
#pragma omp parallel
#endif
  {
    double *W = malloc((4 * (size_t)bt * P + (odd ? 4 * (size_t)bt * ho : 0)) * sizeof *W);
    double(*targ)[2][2] = malloc((size_t)bt * sizeof *targ);
    if (!W || !targ) {
#ifdef _OPENMP
#pragma omp critical(vf_quadrature_status)
#endif
      st = VF_ENOMEM;
    }
#ifdef _OPENMP
#pragma omp for schedule(dynamic, 1)
#endif
    for (int blk = 0; blk < nblk; ++blk) {
      if (!W || !targ) continue;
      const int i0 = blk * bt, rows = i0 + bt < h ? bt : h - i0;
      block_targets(&job, i0, rows, W, targ);
      block_far_moments(&job, i0, rows, W);
      block_finish(&job, i0, rows, targ);
    }
    free(W);
    free(targ);
  }
  sd_job_free(&job);
  if (st) return st;
  return mirror_targets(n, h, job.w, d_rho, d_z);
}

int vf_quadrature_shape_derivative(const vf_quadrature *quad, const vf_grid *grid,
                                   const vf_shape *shape, const vf_geometry *geometry,
                                   const double *density, double *d_rho, double *d_z) {
  return shape_derivative(quad, grid, shape, geometry, density, 0, d_rho, d_z);
}

int vf_quadrature_shape_derivative_symmetric(const vf_quadrature *quad, const vf_grid *grid,
                                             const vf_shape *shape, const vf_geometry *geometry,
                                             const double *density, double *d_rho, double *d_z) {
  return shape_derivative(quad, grid, shape, geometry, density, 1, d_rho, d_z);
}

/* The moments of the single layer for the targets i < h: rows [v_rho(i); v_z(i)] (the v_z
 * block at row `zrow`), against the Fourier modes (n of each, or with `odd` the odd ones,
 * quad->n_half of each); the near region of each target by its own panels, the far part
 * of a block of targets at once, weighted kernel values times the tables of the modes at
 * the shared points.  glob: 2 P scratch. */
static int single_layer_moments(const vf_quadrature *quad, const vf_grid *grid,
                                const vf_shape *shape, const vf_geometry *geometry, int h, int odd,
                                double *glob, double *Mr, double *Mz) {
  const int P = quad->n_points, w = odd ? quad->n_half : quad->n,
            zrow = odd ? quad->n_half : quad->n;
  const double *ts = odd ? quad->four_sin_odd : quad->four_sin;
  const double *tc = odd ? quad->four_cos_odd : quad->four_cos;
  double *rho_g = glob, *z_g = glob + P;
  global_shape(quad, shape, rho_g, z_g);
  const int bt = block_rows(h), nblk = (h + bt - 1) / bt;
  int st = VF_OK;
#ifdef _OPENMP
#pragma omp parallel
#endif
  {
    double *W = malloc(4 * (size_t)bt * P * sizeof *W);
    if (!W) {
#ifdef _OPENMP
#pragma omp critical(vf_quadrature_status)
#endif
      st = VF_ENOMEM;
    }
#ifdef _OPENMP
#pragma omp for schedule(dynamic, 1)
#endif
    for (int blk = 0; blk < nblk; ++blk) {
      if (!W) continue;
      const int i0 = blk * bt, rows = i0 + bt < h ? bt : h - i0;
      double *W0 = W, *W1 = W + (size_t)bt * P, *W2 = W + 2 * (size_t)bt * P,
             *W3 = W + 3 * (size_t)bt * P;
      for (int r = 0; r < rows; ++r) {
        const int i = i0 + r;
        int k0, k1;
        double lo, hi;
        near_region(quad, grid->theta[i], &k0, &k1, &lo, &hi);
        target_moments(quad, shape, geometry, grid, i, odd, Mr + (size_t)i * w,
                       Mr + (size_t)(zrow + i) * w, Mz + (size_t)i * w,
                       Mz + (size_t)(zrow + i) * w);
        const size_t o = (size_t)r * P;
        far_row_matrix(quad, geometry->rho[i], geometry->z[i], k0, k1, rho_g, z_g, W0 + o, W1 + o,
                       W2 + o, W3 + o);
      }
      /* S[0] (v_rho, f_rho), S[2] (v_z, f_rho) against sin; S[1], S[3] against cos */
      cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, rows, w, P, 1.0, W0, P, ts, w, 1.0,
                  Mr + (size_t)i0 * w, w);
      cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, rows, w, P, 1.0, W2, P, ts, w, 1.0,
                  Mr + (size_t)(zrow + i0) * w, w);
      cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, rows, w, P, 1.0, W1, P, tc, w, 1.0,
                  Mz + (size_t)i0 * w, w);
      cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, rows, w, P, 1.0, W3, P, tc, w, 1.0,
                  Mz + (size_t)(zrow + i0) * w, w);
    }
    free(W);
  }
  return st;
}

int vf_quadrature_single_layer(const vf_quadrature *quad, const vf_grid *grid,
                               const vf_shape *shape, const vf_geometry *geometry, double *A) {
  if (!quad || !grid || !shape || !geometry || !A) return VF_EINVAL;
  const int n = grid->n, P = quad->n_points;
  if (quad->n != n || geometry->n < n) return VF_EINVAL;
  if (shape->n_harmonics >= n) return VF_EINVAL;
  /* For a mirror-symmetric curve the targets of the lower half are the mirror
   * images of those of the upper half (tau_{n-1-i} = 1 - tau_i, and the panels of
   * target i mirrored are those of n-1-i), so only rows i < h are integrated and
   * the rest follow from A(i', j') = D A(i, j) D, D = diag(1, -1) on (rho, z):
   * the rho components are even under z -> -z, the z components odd.  This halves
   * the cost of every evaluation in the symmetric subspace. */
  const int h = mirror_symmetric(shape) ? (n + 1) / 2 : n;
  /* moments: rows [v_rho; v_z] (2n), columns n modes, for each force comp */
  double *Mr = malloc(2 * (size_t)n * n * sizeof *Mr); /* against sine modes (f_rho) */
  double *Mz = malloc(2 * (size_t)n * n * sizeof *Mz); /* against cosine modes (f_z) */
  double *B = malloc(2 * (size_t)n * n * sizeof *B);
  double *glob = malloc(2 * (size_t)P * sizeof *glob);
  if (!Mr || !Mz || !B || !glob) {
    free(Mr);
    free(Mz);
    free(B);
    free(glob);
    return VF_ENOMEM;
  }
  int st = single_layer_moments(quad, grid, shape, geometry, h, 0, glob, Mr, Mz);
  free(glob);
  if (st) {
    free(Mr);
    free(Mz);
    free(B);
    return st;
  }
  /* A[:, rho cols] = Mr sin_coef diag(speed); A[:, z cols] = Mz cos_coef diag(speed),
   * for the integrated rows (the v_rho block and the v_z block, h rows each).  The
   * products go to scratch first: A is written only on success. */
  for (int blk = 0; blk < 2; ++blk) {
    const size_t r0 = (size_t)blk * n * n;
    vf__gemm_columns(h, n, n, 1.0, Mr + r0, n, quad->sin_coef, n, 0.0, B + r0, n);
    vf__gemm_columns(h, n, n, 1.0, Mz + r0, n, quad->cos_coef, n, 0.0, Mr + r0, n);
  }
  for (int blk = 0; blk < 2 && st == VF_OK; ++blk)
    for (size_t k = (size_t)blk * n * n; k < ((size_t)blk * n + h) * n; ++k)
      if (!isfinite(B[k]) || !isfinite(Mr[k])) st = VF_ENONFINITE;
  if (st == VF_OK) {
    for (int blk = 0; blk < 2; ++blk)
      for (int i = 0; i < h; ++i) {
        const int r = blk * n + i;
        for (int j = 0; j < n; ++j) {
          A[(size_t)r * 2 * n + j] = B[(size_t)r * n + j] * geometry->speed[j];
          A[(size_t)r * 2 * n + n + j] = Mr[(size_t)r * n + j] * geometry->speed[j];
        }
      }
    for (int blk = 0; blk < 2; ++blk) /* the mirrored rows */
      for (int i = h; i < n; ++i) {
        const size_t r = (size_t)(blk * n + i) * 2 * n, r0 = (size_t)(blk * n + n - 1 - i) * 2 * n;
        const double s_rho = blk ? -1.0 : 1.0; /* D on the row times D on the column */
        for (int j = 0; j < n; ++j) {
          A[r + j] = s_rho * A[r0 + (n - 1 - j)];
          A[r + n + j] = -s_rho * A[r0 + n + (n - 1 - j)];
        }
      }
  }
  free(Mr);
  free(Mz);
  free(B);
  return st;
}

int vf_quadrature_single_layer_symmetric(const vf_quadrature *quad, const vf_grid *grid,
                                         const vf_shape *shape, const vf_geometry *geometry,
                                         double *As) {
  if (!quad || !grid || !shape || !geometry || !As) return VF_EINVAL;
  const int n = grid->n, P = quad->n_points, h = quad->n_half;
  if (quad->n != n || geometry->n < n || shape->n_harmonics >= n) return VF_EINVAL;
  if (!mirror_symmetric(shape)) return VF_EINVAL;
  /* odd-mode moments: rows [v_rho; v_z] of the upper half (2h), h modes each */
  const size_t hh = 2 * (size_t)h * h;
  double *Mr = malloc(4 * hh * sizeof *Mr), *glob = malloc(2 * (size_t)P * sizeof *glob);
  if (!Mr || !glob) {
    free(Mr);
    free(glob);
    return VF_ENOMEM;
  }
  double *Mz = Mr + hh, *Br = Mz + hh, *Bz = Br + hh;
  int st = single_layer_moments(quad, grid, shape, geometry, h, 1, glob, Mr, Mz);
  free(glob);
  if (!st) {
    vf__gemm_columns(2 * h, h, h, 1.0, Mr, h, quad->sin_odd_coef, h, 0.0, Br, h);
    vf__gemm_columns(2 * h, h, h, 1.0, Mz, h, quad->cos_odd_coef, h, 0.0, Bz, h);
    for (size_t k = 0; k < hh && !st; ++k)
      if (!isfinite(Br[k]) || !isfinite(Bz[k])) st = VF_ENONFINITE;
  }
  if (!st)
    for (int r = 0; r < 2 * h; ++r)
      for (int j = 0; j < h; ++j) {
        As[(size_t)r * 2 * h + j] = Br[(size_t)r * h + j] * geometry->speed[j];
        As[(size_t)r * 2 * h + h + j] = Bz[(size_t)r * h + j] * geometry->speed[j];
      }
  free(Mr);
  return st;
}
