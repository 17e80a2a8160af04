/* vesiflow: panel product integration for the log-singular single layer. */
#include "vesiflow/quadrature.h"
#include "kernel_impl.h"
#include "vesiflow/status.h"

#include <gsl/gsl_cblas.h>
#include <gsl/gsl_integration.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void vf_quadrature_free(vf_quadrature *quad) {
  if (!quad) return;
  free(quad->u);
  free(quad->cos_coef);
  memset(quad, 0, sizeof *quad);
}

int vf_quadrature_create(vf_quadrature *quad, const vf_grid *grid) {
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

/* One panel side: the distances from theta_i of the panel ends, outward. */
static int side_panels(double len, double d0, double dmax, double *ends, int cap) {
  int np = 0;
  double at = 0.0, d = d0;
  while (at < len && np < cap) {
    double next = at + d;
    const double dn = fmin(2.0 * d, dmax);
    if (next >= len || len - next < 0.5 * dn) next = len;
    ends[np++] = next;
    at = next;
    d = dn;
  }
  return np;
}

/* Moments of target i: M[a][b][k], a velocity comp, b force comp,
 * b = rho: sin(k theta), k = 1..n stored at k-1; b = z: cos(k theta), k = 0..n-1. */
static void target_moments(const vf_quadrature *quad, const vf_shape *sh, const vf_geometry *geo,
                           const vf_grid *grid, int i, double *Mrr, double *Mzr, double *Mrz,
                           double *Mzz) {
  const int n = quad->n, q = quad->q;
  const double th_i = grid->theta[i], rho_i = geo->rho[i], z_i = geo->z[i];
  const double speed_theta = geo->speed[i] / M_PI; /* |R_theta| */
  /* Half the distance to the poles and to the kernel's complex singularities
   * (~ rho_i / |R_theta| away): keeps m1 <= 1/16 on the touching panels, where
   * the log split is analytic and of moderate size in a complex neighbourhood. */
  const double d0 =
      fmin(0.5 * fmin(th_i, M_PI - th_i), fmin(quad->dmax, 0.5 * rho_i / speed_theta));
  memset(Mrr, 0, (size_t)n * sizeof *Mrr);
  memset(Mzr, 0, (size_t)n * sizeof *Mzr);
  memset(Mrz, 0, (size_t)n * sizeof *Mrz);
  memset(Mzz, 0, (size_t)n * sizeof *Mzz);
  const double pref = 1.0 / (8.0 * M_PI * M_PI);
  double ends[256];
  for (int side = 0; side < 2; ++side) {
    const double len = side ? M_PI - th_i : th_i, sgn = side ? 1.0 : -1.0;
    const int np = side_panels(len, d0, quad->dmax, ends, 256);
    double start = 0.0;
    for (int p = 0; p < np; ++p) {
      const double d = ends[p] - start;
      double th[VF_QUAD_POINTS], wS[4][VF_QUAD_POINTS];
      double cq[VF_QUAD_POINTS], sq[VF_QUAD_POINTS], c1[VF_QUAD_POINTS], s1[VF_QUAD_POINTS];
      double rho_p[VF_QUAD_POINTS], z_p[VF_QUAD_POINTS];
      for (int j = 0; j < q; ++j) {
        const double dist = start + d * quad->u[j];
        th[j] = th_i + sgn * dist;
        double S[4];
        vf__ring_geom g;
        if (p == 0) {
          double dr, dz;
          shape_diff(sh, th[j], th_i, &dr, &dz);
          const double rho1 = rho_i + dr;
          g.s = rho1;
          g.s0 = rho_i;
          g.dz = dz;
          const double sp = rho1 + rho_i;
          g.rp2 = dz * dz + sp * sp;
          g.r2 = dz * dz + dr * dr;
          g.rp = sqrt(g.rp2);
          g.m = 4.0 * rho_i * rho1 / g.rp2;
          g.m1 = g.r2 / g.rp2;
          double L[4];
          vf__ring_stokeslet(&g, S);
          ring_log(&g, L);
          for (int k = 0; k < 4; ++k)
            wS[k][j] = pref * (d * quad->w[j] * S[k] + 2.0 * d * quad->logc[j] * L[k]);
        } else {
          if (j == 0) {
            for (int k = 0; k < q; ++k) th[k] = th_i + sgn * (start + d * quad->u[k]);
            shape_at_points(sh, th, rho_p, z_p);
          }
          vf__ring_geom_set(&g, rho_i, z_i, rho_p[j], z_p[j]);
          vf__ring_stokeslet(&g, S);
          for (int k = 0; k < 4; ++k) wS[k][j] = pref * d * quad->w[j] * S[k];
        }
        c1[j] = cos(th[j]);
        s1[j] = sin(th[j]);
        cq[j] = 1.0;
        sq[j] = 0.0;
      }
      /* accumulate against the interpolation bases; the rotation recurrence
       * runs across the panel's points so that it vectorises */
      double a1 = 0.0, a3 = 0.0;
      for (int j = 0; j < q; ++j) a1 += wS[1][j], a3 += wS[3][j];
      Mrz[0] += a1;
      Mzz[0] += a3;
      for (int k = 1; k <= n; ++k) {
        double b0 = 0.0, b1 = 0.0, b2 = 0.0, b3 = 0.0;
#ifdef _OPENMP
#pragma omp simd reduction(+ : b0, b1, b2, b3)
#endif
        for (int j = 0; j < VF_QUAD_POINTS; ++j) {
          const double cn = cq[j] * c1[j] - sq[j] * s1[j];
          sq[j] = sq[j] * c1[j] + cq[j] * s1[j];
          cq[j] = cn;
          b0 += wS[0][j] * sq[j];
          b2 += wS[2][j] * sq[j];
          b1 += wS[1][j] * cq[j];
          b3 += wS[3][j] * cq[j];
        }
        Mrr[k - 1] += b0;
        Mzr[k - 1] += b2;
        if (k < n) {
          Mrz[k] += b1;
          Mzz[k] += b3;
        }
      }
      start = ends[p];
    }
  }
}

int vf_single_layer_matrix(const vf_quadrature *quad, const vf_grid *grid, const vf_shape *shape,
                           const vf_geometry *geometry, double *A) {
  if (!quad || !grid || !shape || !geometry || !A) return VF_EINVAL;
  const int n = grid->n;
  if (quad->n != n || geometry->n < n) return VF_EINVAL;
  if (shape->n_harmonics >= n) return VF_EINVAL;
  /* moments: rows [v_rho; v_z] (2n), columns n modes, for each force comp */
  double *Mr = malloc(2 * (size_t)n * n * sizeof *Mr); /* against sine modes (f_rho) */
  double *Mz = malloc(2 * (size_t)n * n * sizeof *Mz); /* against cosine modes (f_z) */
  double *B = malloc(2 * (size_t)n * n * sizeof *B);
  if (!Mr || !Mz || !B) {
    free(Mr);
    free(Mz);
    free(B);
    return VF_ENOMEM;
  }
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 1)
#endif
  for (int i = 0; i < n; ++i)
    target_moments(quad, shape, geometry, grid, i, Mr + (size_t)i * n, Mr + (size_t)(n + i) * n,
                   Mz + (size_t)i * n, Mz + (size_t)(n + i) * n);
  /* A[:, rho cols] = Mr sin_coef diag(speed); A[:, z cols] = Mz cos_coef diag(speed).
   * The products go to scratch first: A is written only on success. */
  cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, 2 * n, n, n, 1.0, Mr, n, quad->sin_coef, n,
              0.0, B, n);
  cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, 2 * n, n, n, 1.0, Mz, n, quad->cos_coef, n,
              0.0, Mr, n);
  int st = VF_OK;
  for (size_t k = 0; k < 2 * (size_t)n * n; ++k)
    if (!isfinite(B[k]) || !isfinite(Mr[k])) st = VF_ENONFINITE;
  if (st == VF_OK)
    for (int r = 0; r < 2 * n; ++r)
      for (int j = 0; j < n; ++j) {
        A[(size_t)r * 2 * n + j] = B[(size_t)r * n + j] * geometry->speed[j];
        A[(size_t)r * 2 * n + n + j] = Mr[(size_t)r * n + j] * geometry->speed[j];
      }
  free(Mr);
  free(Mz);
  free(B);
  return st;
}
