/* Ring Stokeslet against direct azimuthal quadrature of the Oseen tensor,
 * reciprocity, reflection symmetry, the on-axis limit and the log split. */
#include "tap.h"
#include "vesiflow/kernel.h"
#include "vesiflow/status.h"

#include "../src/core/kernel_impl.h" /* the inline kernel and its gradient */

/* S_ab = rho1 int_0^{2pi} e_a(0) . G(x0 - x1(phi)) . e_b(phi) dphi with the
 * Oseen tensor G_ij = delta_ij / R + R_i R_j / R^3 (velocity index a at the
 * field point x0 = (rho, 0, z), force index b on the ring point x1(phi)).
 * The trapezoidal rule is spectral for this periodic analytic integrand. */
static void oseen_ring(double rho, double z, double rho1, double z1, double S[4]) {
  const int n = 6000;
  long double acc[4] = {0, 0, 0, 0};
  for (int q = 0; q < n; ++q) {
    const double phi = 2.0 * M_PI * q / n, c = cos(phi), s = sin(phi);
    const double R[3] = {rho - rho1 * c, -rho1 * s, z - z1};
    const double R2 = R[0] * R[0] + R[1] * R[1] + R[2] * R[2], iR = 1.0 / sqrt(R2);
    const double er[3] = {c, s, 0.0}, ez[3] = {0.0, 0.0, 1.0};
    const double *eb[2] = {er, ez};
    const double ea[2][3] = {{1.0, 0.0, 0.0}, {0.0, 0.0, 1.0}};
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        double ad = 0.0, aR = 0.0, bR = 0.0;
        for (int i = 0; i < 3; ++i) {
          ad += ea[a][i] * eb[b][i];
          aR += ea[a][i] * R[i];
          bR += eb[b][i] * R[i];
        }
        acc[2 * a + b] += rho1 * (ad * iR + aR * bR * iR * iR * iR) * (2.0 * M_PI / n);
      }
  }
  for (int k = 0; k < 4; ++k) S[k] = (double)acc[k];
}

/* The pair geometry from the offsets dr = rho1 - rho, dz = z1 - z (as the quadrature
 * forms it, r^2 free of cancellation). */
static void geom_from_offsets(double rho, double rho1, double dr, double dz, vf__ring_geom *g) {
  g->s = rho1;
  g->s0 = rho;
  g->dz = dz;
  g->rp2 = dz * dz + (rho1 + rho) * (rho1 + rho);
  g->r2 = dz * dz + dr * dr;
  g->rp = sqrt(g->rp2);
  g->m = 4.0 * rho * rho1 / g->rp2;
  g->m1 = g->r2 / g->rp2;
}

/* dS in the directions rho1, z1, rho by fourth-order central differences with steps
 * f h[dir]. */
static void gradient_differences(double rho, double rho1, double dr, double dz, const double *h,
                                 double f, double D[3][4]) {
  static const double off[4] = {1.0, -1.0, 2.0, -2.0}, wt[4] = {8.0, -8.0, -1.0, 1.0};
  for (int dir = 0; dir < 3; ++dir) {
    for (int k = 0; k < 4; ++k) D[dir][k] = 0.0;
    for (int o = 0; o < 4; ++o) {
      const double e = off[o] * f * h[dir];
      vf__ring_geom g;
      if (dir == 0)
        geom_from_offsets(rho, rho1 + e, dr + e, dz, &g);
      else if (dir == 1)
        geom_from_offsets(rho, rho1, dr, dz + e, &g);
      else
        geom_from_offsets(rho + e, rho1, dr - e, dz, &g);
      /* S from the gradient's own forms, whose s^2 - s0^2 = dr (s + s0) keeps the
       * last digits that vf__ring_stokeslet gives up at r << rho (below ~1e-6) */
      double S[4], G[3][4];
      vf__ring_stokeslet_gradient(&g, dir == 0 ? dr + e : dir == 2 ? dr - e : dr, S, G);
      for (int k = 0; k < 4; ++k) D[dir][k] += wt[o] * S[k];
    }
    for (int k = 0; k < 4; ++k) D[dir][k] /= 12.0 * f * h[dir];
  }
}

/* The analytic gradient of the ring Stokeslet (kernel_impl.h) against Richardson-
 * extrapolated central differences (sixth order, steps 2e-3 of the distance to the
 * nearest singularity, the pair itself: S is analytic across the axis, but a moved
 * radius stays positive) over pairs in every branch:
 * near (m1 < 0.5, down to m1 ~ 1e-14), far with the series (m < 0.1, < 0.3, < 0.5)
 * and with the direct forms, on both sides of each switch, near the axis. */
static void gradient_test(void) {
  /* rho, rho1 - rho, dz */
  static const double pairs[][3] = {
      {1.0, -0.3, 1.5},    {1.0, 0.2, 0.3},     {1.0, 0x1p-10, 0x1p-11}, {0.5, 0x1p-23, -0x1p-22},
      {1.0, -0.999, 0.2},  {1e-3, 0.799, 0.1},  {1.0, 0.0, 100.0},       {1.0, 0.0, 1.99},
      {1.0, 0.0, 2.01},    {1.0, 0.0, 2.9},     {1.0, 0.0, 3.2},         {1.0, 0.0, 5.9},
      {1.0, 0.0, 6.1},     {0.3, 1.7, -0.7},    {1.0, 0.0, 0x1p-20},     {2.0, -1.99, -1.0},
      {1e-4, 0.9999, 0.2}, {0.05, 0.01, -0.02}, {1.0, 0.05, 0.0},        {1.0, 0.0, 0.01}};
  double worst = 0.0, worst_s = 0.0;
  size_t at = 0;
  for (size_t p = 0; p < sizeof pairs / sizeof *pairs; ++p) {
    const double rho = pairs[p][0], dr = pairs[p][1], dz = pairs[p][2], rho1 = rho + dr;
    vf__ring_geom g;
    geom_from_offsets(rho, rho1, dr, dz, &g);
    double S[4], S0[4], dS[3][4], D1[3][4], D2[3][4];
    vf__ring_stokeslet_gradient(&g, dr, S, dS);
    vf__ring_stokeslet(&g, S0);
    const double r = sqrt(g.r2),
                 h[3] = {fmin(2e-3 * r, 0.2 * rho1), 2e-3 * r, fmin(2e-3 * r, 0.2 * rho)};
    gradient_differences(rho, rho1, dr, dz, h, 1.0, D1);
    gradient_differences(rho, rho1, dr, dz, h, 0.5, D2);
    double big = 0.0, err = 0.0, sbig = 0.0, serr = 0.0;
    for (int dir = 0; dir < 3; ++dir)
      for (int k = 0; k < 4; ++k) {
        const double ref = (16.0 * D2[dir][k] - D1[dir][k]) / 15.0;
        big = fmax(big, fabs(ref));
        err = fmax(err, fabs(dS[dir][k] - ref));
      }
    for (int k = 0; k < 4; ++k) {
      sbig = fmax(sbig, fabs(S0[k]));
      serr = fmax(serr, fabs(S[k] - S0[k]));
    }
    if (!(err <= worst * big)) worst = err / big, at = p;
    worst_s = fmax(worst_s, serr / sbig);
    if (err > 1e-10 * big)
      printf("# pair %zu (m = %.3g, m1 = %.3g): gradient off by %.3g of its size\n", p, g.m, g.m1,
             err / big);
  }
  tap_ok(worst < 1e-10,
         "analytic gradient of S against Richardson-extrapolated differences over %zu pairs: "
         "%.3g (pair %zu)",
         sizeof pairs / sizeof *pairs, worst, at);
  tap_ok(worst_s < 1e-14, "the gradient's S = vf__ring_stokeslet: %.3g", worst_s);
}

int main(void) {
  /* field (rho, z), ring (rho1, z1): far, moderate, near, on-axis, ring near axis */
  static const double pts[][4] = {
      {1.0, 0.0, 1.0, 2.0},    {1.0, 0.0, 0.5, 0.3}, {0.7, 0.2, 1.3, -0.4}, {1.0, 0.0, 1.05, 0.03},
      {1.0, 0.0, 0.98, -0.02}, {0.0, 0.5, 1.0, 0.0}, {1.0, 0.3, 1e-3, 0.0}, {2.0, 1.0, 0.01, -1.0},
      {1e-4, 0.0, 1.0, 0.2},   {1.0, 0.0, 1.0, 0.01}};
  double worst = 0.0;
  for (size_t p = 0; p < sizeof pts / sizeof *pts; ++p) {
    double S[4], R[4];
    int st = vf_kernel_ring_stokeslet(pts[p][0], pts[p][1], pts[p][2], pts[p][3], S);
    oseen_ring(pts[p][0], pts[p][1], pts[p][2], pts[p][3], R);
    double scale = 0.0, err = 0.0;
    for (int k = 0; k < 4; ++k) scale = fmax(scale, fabs(R[k]));
    for (int k = 0; k < 4; ++k) err = fmax(err, fabs(S[k] - R[k]) / scale);
    if (st) err = INFINITY;
    if (err > worst) worst = err;
    if (err > 1e-13)
      printf("# pair %zu: S = %.15g %.15g %.15g %.15g ref %.15g %.15g %.15g %.15g\n", p, S[0], S[1],
             S[2], S[3], R[0], R[1], R[2], R[3]);
  }
  tap_ok(worst < 2e-14, "ring Stokeslet vs azimuthal quadrature of the Oseen tensor: %.3g", worst);

  /* Reciprocity of the Oseen tensor: S_ab(x; x1) / rho1 = S_ba(x1; x) / rho. */
  double rec = 0.0;
  for (size_t p = 0; p < sizeof pts / sizeof *pts; ++p) {
    if (pts[p][0] == 0.0) continue;
    double A[4], B[4];
    vf_kernel_ring_stokeslet(pts[p][0], pts[p][1], pts[p][2], pts[p][3], A);
    vf_kernel_ring_stokeslet(pts[p][2], pts[p][3], pts[p][0], pts[p][1], B);
    const int tr[4] = {0, 2, 1, 3};
    double sc = 0.0;
    for (int k = 0; k < 4; ++k) sc = fmax(sc, fabs(A[k] / pts[p][2]));
    for (int k = 0; k < 4; ++k) rec = fmax(rec, fabs(A[k] / pts[p][2] - B[tr[k]] / pts[p][0]) / sc);
  }
  tap_ok(rec < 1e-14, "reciprocity S_ab(x;x1)/rho1 = S_ba(x1;x)/rho: %.3g", rec);

  /* Reflection z -> -z: S_rr, S_zz even, S_rz, S_zr odd in z1 - z. */
  double A[4], B[4];
  vf_kernel_ring_stokeslet(0.8, 0.0, 1.1, 0.37, A);
  vf_kernel_ring_stokeslet(0.8, 0.0, 1.1, -0.37, B);
  tap_ok(A[0] == B[0] && A[3] == B[3] && A[1] == -B[1] && A[2] == -B[2],
         "reflection symmetry is exact");

  /* On the axis: S_rho,rho = S_rho,z = 0; S_zz = 2 pi rho1 (1/r + dz^2/r^3). */
  vf_kernel_ring_stokeslet(0.0, 0.5, 1.0, -0.25, A);
  const double r = sqrt(1.0 + 0.75 * 0.75);
  tap_ok(A[0] == 0.0 && A[1] == 0.0, "on-axis field point: no radial velocity");
  TAP_CLOSE(A[3], 2 * M_PI * (1 / r + 0.5625 / (r * r * r)), 1e-15, "on-axis S_zz closed form");

  /* Log split: consistency, the planar limit S_log -> -I, and a regular part
   * that converges along a ray into the coincidence point (dyadic offsets, so
   * that the differences of the coordinates are exact). */
  double cons = 0.0, lim = 0.0;
  double prev[4] = {0}, conv = 0.0;
  for (int e = 4; e <= 40; e += 4) {
    const double d = ldexp(1.0, -e);
    const double rho1 = 1.0 + 0.5 * d, z1 = 0.25 + 0.75 * d;
    double Sr[4], Sl[4], S[4], m1;
    vf_kernel_ring_stokeslet_split(1.0, 0.25, rho1, z1, Sr, Sl, &m1);
    vf_kernel_ring_stokeslet(1.0, 0.25, rho1, z1, S);
    for (int k = 0; k < 4; ++k) {
      cons = fmax(cons, fabs(Sr[k] + Sl[k] * log(m1) - S[k]) / (1.0 + fabs(S[k])));
      if (e == 40) conv = fmax(conv, fabs(Sr[k] - prev[k]));
      prev[k] = Sr[k];
    }
    if (e == 40) lim = fmax(fmax(fabs(Sl[0] + 1), fabs(Sl[3] + 1)), fmax(fabs(Sl[1]), fabs(Sl[2])));
  }
  tap_ok(cons < 1e-13, "S_reg + S_log ln m1 = S from 2^-4 to 2^-40 off the ring: %.3g", cons);
  tap_ok(lim < 1e-10, "S_log -> -I at coincidence (planar Stokeslet): %.3g", lim);
  tap_ok(conv < 1e-9, "S_reg converges along a ray into the ring: 2^-36 -> 2^-40 step %.3g", conv);
  double sf[4];
  for (size_t p = 0; p < sizeof pts / sizeof *pts; ++p) {
    if (pts[p][0] == 0.0) continue;
    double Sr[4], Sl[4], S[4], m1;
    vf_kernel_ring_stokeslet_split(pts[p][0], pts[p][1], pts[p][2], pts[p][3], Sr, Sl, &m1);
    vf_kernel_ring_stokeslet(pts[p][0], pts[p][1], pts[p][2], pts[p][3], S);
    for (int k = 0; k < 4; ++k) sf[k] = Sr[k] + Sl[k] * log(m1) - S[k];
    for (int k = 0; k < 4; ++k) cons = fmax(cons, fabs(sf[k]) / (1.0 + fabs(S[k])));
  }
  tap_ok(cons < 1e-13, "split consistent at far pairs too: %.3g", cons);
  tap_ok(vf_kernel_ring_stokeslet(1.0, 0.0, 1.0, 0.0, A) == VF_EDOMAIN, "coincident: domain");
  gradient_test();
  return tap_done();
}
