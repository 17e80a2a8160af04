/* The tension's least squares (tension.h): the normal equations, consistent systems
 * solved exactly, several right-hand sides against one at a time, the rank truncation,
 * the condition estimate of a diagonal R, and bad input. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* a deterministic matrix with entries in (-1, 1) (a linear congruential sequence) */
static void fill(double *a, int count, unsigned seed) {
  unsigned s = seed;
  for (int i = 0; i < count; ++i) {
    s = 1664525u * s + 1013904223u;
    a[i] = 2.0 * ((double)(s >> 8) / 16777216.0) - 1.0;
  }
}

static double max_abs(const double *a, int count) {
  double m = 0.0;
  for (int i = 0; i < count; ++i) m = fmax(m, fabs(a[i]));
  return m;
}

int main(void) {
  enum { M = 40, K = 12, R = 5 };
  double G[M * K], B[M * R], X[K * R], x[K], b[M], xt[K];
  fill(G, M * K, 1u);
  fill(xt, K, 2u);

  /* 1. A consistent system G x = G x_true is solved to rounding. */
  for (int i = 0; i < M; ++i) {
    b[i] = 0.0;
    for (int j = 0; j < K; ++j) b[i] += G[i * K + j] * xt[j];
  }
  vf_tension_info info;
  int st = vf_tension_lsq(G, b, M, K, x, &info);
  double err = 0.0;
  for (int j = 0; j < K; ++j) err = fmax(err, fabs(x[j] - xt[j]));
  tap_ok(st == VF_OK && err < 1e-13 && info.rank == K && info.residual < 1e-14,
         "consistent %dx%d system: max |x - x_true| = %.2g, rank %d, residual %.2g", M, K, err,
         info.rank, info.residual);

  /* 2. An inconsistent one: the residual is orthogonal to the columns (normal equations). */
  fill(b, M, 3u);
  st = vf_tension_lsq(G, b, M, K, x, &info);
  double r[M], gtr = 0.0;
  for (int i = 0; i < M; ++i) {
    r[i] = -b[i];
    for (int j = 0; j < K; ++j) r[i] += G[i * K + j] * x[j];
  }
  for (int j = 0; j < K; ++j) {
    double s = 0.0;
    for (int i = 0; i < M; ++i) s += G[i * K + j] * r[i];
    gtr = fmax(gtr, fabs(s));
  }
  tap_ok(st == VF_OK && gtr < 1e-13 && info.residual > 0.1,
         "least squares: max |G^T (G x - b)| = %.2g at rms residual %.3g", gtr, info.residual);

  /* 3. Several right-hand sides with one factor agree with one at a time. */
  fill(B, M * R, 4u);
  vf_tension_factor f;
  vf_tension_factor_alloc(&f);
  st = vf_tension_factor_compute(&f, G, M, K);
  if (!st) st = vf_tension_factor_solve(&f, B, R, X);
  double dmax = 0.0;
  for (int c = 0; c < R && !st; ++c) {
    double bc[M];
    for (int i = 0; i < M; ++i) bc[i] = B[i * R + c];
    st = vf_tension_lsq(G, bc, M, K, x, NULL);
    for (int j = 0; j < K; ++j) dmax = fmax(dmax, fabs(X[j * R + c] - x[j]));
  }
  tap_ok(st == VF_OK && dmax < 1e-14 * fmax(1.0, max_abs(X, K * R)),
         "%d right-hand sides at once against one at a time: max difference %.2g", R, dmax);

  /* 4. The factor grows and shrinks with the problem (storage reused). */
  enum { M2 = 90, K2 = 30 };
  double G2[M2 * K2], b2[M2], x2[K2], xt2[K2];
  fill(G2, M2 * K2, 5u);
  fill(xt2, K2, 6u);
  for (int i = 0; i < M2; ++i) {
    b2[i] = 0.0;
    for (int j = 0; j < K2; ++j) b2[i] += G2[i * K2 + j] * xt2[j];
  }
  st = vf_tension_factor_compute(&f, G2, M2, K2);
  if (!st) st = vf_tension_factor_solve(&f, b2, 1, x2);
  double e2 = 0.0;
  for (int j = 0; j < K2; ++j) e2 = fmax(e2, fabs(x2[j] - xt2[j]));
  double X3[K * R];
  int st3 = vf_tension_factor_compute(&f, G, M, K);
  if (!st3) st3 = vf_tension_factor_solve(&f, B, R, X3);
  double e3 = 0.0;
  for (int i = 0; i < K * R; ++i) e3 = fmax(e3, fabs(X3[i] - X[i]));
  tap_ok(st == VF_OK && st3 == VF_OK && e2 < 1e-12 && e3 == 0.0,
         "one factor for %dx%d then %dx%d: errors %.2g and %.2g", M2, K2, M, K, e2, e3);

  /* 5. A repeated column: one of the pair is dropped (rank K - 1, its coefficient 0) and
   * a consistent system is still solved. */
  double Gd[M * K];
  memcpy(Gd, G, sizeof Gd);
  for (int i = 0; i < M; ++i) Gd[i * K + 7] = Gd[i * K + 2];
  for (int i = 0; i < M; ++i) {
    b[i] = 0.0;
    for (int j = 0; j < K; ++j) b[i] += Gd[i * K + j] * xt[j];
  }
  st = vf_tension_lsq(Gd, b, M, K, x, &info);
  const int one_zero = (x[2] == 0.0) != (x[7] == 0.0);
  double pair = x[2] + x[7], want = xt[2] + xt[7];
  tap_ok(st == VF_OK && info.rank == K - 1 && one_zero && fabs(pair - want) < 1e-12 &&
             info.residual < 1e-14,
         "repeated column: rank %d of %d, one of the pair zero, their sum %.15g (want %.15g), "
         "residual %.2g",
         info.rank, K, pair, want, info.residual);

  /* 6. The condition estimate of a diagonal R is exact: G = [diag(1, 1e-3, 0.5); 0]. */
  double Gc[6 * 3] = {0.0};
  Gc[0 * 3 + 0] = 1.0, Gc[1 * 3 + 1] = 1e-3, Gc[2 * 3 + 2] = 0.5;
  double bc[6] = {1.0, 1.0, 1.0, 0.0, 0.0, 0.0}, xc[3];
  st = vf_tension_lsq(Gc, bc, 6, 3, xc, &info);
  tap_ok(st == VF_OK && fabs(info.cond - 1000.0) < 1e-9 && fabs(xc[1] - 1000.0) < 1e-9,
         "diagonal: cond %.12g (exact 1000), x_1 = %.12g", info.cond, xc[1]);

  /* 7. Bad input: G = 0, a NaN in G, an infinity in b. */
  double Z[M * K] = {0.0};
  tap_ok(vf_tension_lsq(Z, b, M, K, x, NULL) == VF_ESINGULAR, "G = 0: singular");
  double Gn[M * K];
  memcpy(Gn, G, sizeof Gn);
  Gn[17] = NAN;
  tap_ok(vf_tension_lsq(Gn, b, M, K, x, NULL) == VF_ENONFINITE, "NaN in G: not finite");
  b[3] = INFINITY;
  tap_ok(vf_tension_lsq(G, b, M, K, x, NULL) == VF_ENONFINITE, "infinite b: not finite");
  tap_ok(vf_tension_lsq(G, b, K - 1, K, x, NULL) == VF_EINVAL, "fewer rows than columns: invalid");
  vf_tension_factor_free(&f);
  return tap_done();
}
