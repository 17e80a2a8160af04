/* Jacobian of d(coefficients)/dt: translation eigenvector with growth rate
 * `rate`, directional derivatives, symmetric block of the general Jacobian. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <stdlib.h>
#include <time.h>

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(void) {
  const int n = 48, N = 8;
  const double rate = 1.3;
  vf_shape sym;
  vf_shape_spheroid(&sym, 0.9, 0, 1, NULL);
  vf_shape_resample(&sym, N);
  sym.rho[3] = 0.03; /* not a spheroid: a shape with bending force */
  sym.z[3] = -0.02;
  vf_shape gen = sym;
  gen.symmetric = 0;
  vf_velocity_workspace ws;
  vf_velocity_workspace_alloc(&ws, n, 0);
  vf_flow flow; /* the velocity provider of the higher layers, same node count */
  vf_flow_alloc(&flow, n);
  const int m = vf_dynamics_unknowns(&gen), ms = vf_dynamics_unknowns(&sym);
  double *J = malloc((size_t)m * m * sizeof *J), *Js = malloc((size_t)ms * ms * sizeof *Js);
  double t0 = now();
  int st = vf_dynamics_jacobian(vf_flow_velocity, &flow, &gen, rate, 0.0, NULL, J);
  const double tg = now() - t0;
  t0 = now();
  st |= vf_dynamics_jacobian(vf_flow_velocity, &flow, &sym, rate, 0.0, NULL, Js);
  const double ts = now() - t0;
  printf("# Jacobian n=%d: general %d x %d in %.3g s, symmetric %d x %d in %.3g s\n", n, m, m, tg,
         ms, ms, ts);
  tap_ok(st == 0, "Jacobians computed");
  /* Translation along z (Z_0, index N) is an exact eigenvector, eigenvalue rate:
   * the flow at the shifted shape is the old one plus the uniform rate * dz e_z,
   * and the tangential gauge reproduces a rigid translation exactly. */
  double et = 0.0;
  for (int a = 0; a < m; ++a) et = fmax(et, fabs(J[(size_t)a * m + N] - (a == N ? rate : 0.0)));
  tap_ok(et < 1e-7, "translation: J e_Z0 = rate e_Z0 to %.3g", et);
  /* directional derivative along a fixed direction, independent step */
  vf_velocity_result rp, rm;
  vf_velocity_result_alloc(&rp, n, 0);
  vf_velocity_result_alloc(&rm, n, 0);
  double dir[64];
  for (int k = 0; k < m; ++k) dir[k] = sin(1.7 * k + 0.3) / (1.0 + k);
  const double h = 3e-6;
  vf_shape sp = gen, sm = gen;
  for (int k = 0; k < m; ++k) {
    double *p = k < N ? &sp.rho[k + 1] : &sp.z[k - N];
    double *q = k < N ? &sm.rho[k + 1] : &sm.z[k - N];
    *p += h * dir[k];
    *q -= h * dir[k];
  }
  vf_velocity_evaluate(&ws, &sp, rate, &rp);
  vf_velocity_evaluate(&ws, &sm, rate, &rm);
  double ed = 0.0, sc = 0.0;
  for (int a = 0; a < m; ++a) {
    double jd = 0.0;
    for (int b = 0; b < m; ++b) jd += J[(size_t)a * m + b] * dir[b];
    const double fd = a < N ? (rp.rate.rho[a + 1] - rm.rate.rho[a + 1]) / (2 * h)
                            : (rp.rate.z[a - N] - rm.rate.z[a - N]) / (2 * h);
    ed = fmax(ed, fabs(jd - fd));
    sc = fmax(sc, fabs(fd));
  }
  tap_ok(ed < 1e-6 * sc, "J . d agrees with a directional central difference: %.3g (scale %.3g)",
         ed, sc);
  /* symmetric Jacobian = odd-odd block of the general one */
  double eb = 0.0, sb = 0.0;
  const int h2 = ms / 2;
  for (int a = 0; a < ms; ++a)
    for (int b = 0; b < ms; ++b) {
      const int ga = a < h2 ? 2 * a : N + 2 * (a - h2) + 1; /* P_{2a+1} or Z_{2(a-h2)+1} */
      const int gb = b < h2 ? 2 * b : N + 2 * (b - h2) + 1;
      eb = fmax(eb, fabs(Js[(size_t)a * ms + b] - J[(size_t)ga * m + gb]));
      sb = fmax(sb, fabs(J[(size_t)ga * m + gb]));
    }
  tap_ok(eb < 1e-8 * sb, "symmetric Jacobian = symmetric block of the general one: %.3g", eb / sb);
  /* at a symmetric shape the Jacobian does not couple symmetric and antisymmetric modes */
  double cpl = 0.0;
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b) {
      const int pa = a < N ? (a + 1) % 2 : (a - N) % 2; /* 1: odd j (symmetric) */
      const int pb = b < N ? (b + 1) % 2 : (b - N) % 2;
      if (pa != pb) cpl = fmax(cpl, fabs(J[(size_t)a * m + b]));
    }
  tap_ok(cpl < 1e-7 * sb, "symmetric / antisymmetric blocks decouple: %.3g", cpl / sb);
  /* The provider's team Jacobian (columns over 2 threads, separate workspaces)
   * makes the same evaluations: it equals the serial one to round-off. */
  {
    vf_flow team;
    vf_flow_alloc(&team, n);
    team.threads = 2;
    team.jacobian_differences = 1; /* the central differences over the team */
    double *Jt = malloc((size_t)m * m * sizeof *Jt), *ft = malloc((size_t)m * sizeof *ft);
    double *fs = malloc((size_t)m * sizeof *fs);
    t0 = now();
    int stt = vf_flow_jacobian(&team, &gen, rate, 0.0, ft, Jt);
    const double tt = now() - t0;
    stt |= vf_dynamics_jacobian(vf_flow_velocity, &flow, &gen, rate, 0.0, fs, J);
    double dj = 0.0, df = 0.0, sj = 0.0;
    for (int k = 0; k < m * m; ++k) {
      dj = fmax(dj, fabs(Jt[k] - J[k]));
      sj = fmax(sj, fabs(J[k]));
    }
    for (int k = 0; k < m; ++k) df = fmax(df, fabs(ft[k] - fs[k]));
    printf("# team Jacobian (2 threads) in %.3g s against %.3g s serial\n", tt, tg);
    tap_ok(stt == 0 && team.team_size == 1, "team Jacobian computed with one helper");
    tap_ok(dj <= 1e-12 * sj && df <= 1e-14 * sj, "team Jacobian = serial Jacobian: %.3g, F %.3g",
           dj / sj, df / sj);
    team.threads = 0; /* bad contexts are refused, not dereferenced */
    tap_ok(vf_dynamics_jacobian_parallel(vf_flow_velocity, NULL, 2, &gen, rate, 0.0, NULL, Jt) ==
               VF_EINVAL,
           "parallel Jacobian without contexts: VF_EINVAL");
    vf_flow_free(&team);
    free(Jt);
    free(ft);
    free(fs);
  }
  vf_velocity_result_free(&rp);
  vf_velocity_result_free(&rm);
  vf_velocity_workspace_free(&ws);
  vf_flow_free(&flow);
  free(J);
  free(Js);
  return tap_done();
}
