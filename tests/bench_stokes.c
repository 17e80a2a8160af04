/* Benchmarks of the Stokes core (not a test): tab-separated
 *   scene  settings  result  error  seconds
 * for complete elliptic pairs K,E (ours vs GSL), the single-layer assembly and
 * one velocity evaluation at n = 32, 64, 128 against an n = 256 reference.
 * The error is max_j |d(coef_j)/dt - ref| / max_j |ref| combined (max) with the
 * relative error of sigma0.
 * Usage: bench_stokes [repeats-scale]   (OMP_NUM_THREADS selects the threads) */
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_sf_ellint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

static void bench_elliptic(double scale) {
  const int m = 1 << 16;
  double *ms = malloc(m * sizeof *ms), *ks = malloc(m * sizeof *ks);
  unsigned s = 12345u;
  for (int i = 0; i < m; ++i) {
    s = s * 1103515245u + 12345u;
    const double k = (s >> 8) / 16777216.0; /* modulus in [0, 1) */
    ks[i] = k;
    ms[i] = k * k;
  }
  const int reps = (int)(20 * scale) + 1;
  double acc = 0.0, err = 0.0;
  double t0 = now();
  for (int r = 0; r < reps; ++r)
    for (int i = 0; i < m; ++i) {
      double K, E;
      vf_ellip_ke(ms[i], &K, &E);
      acc += K + E;
    }
  const double t_ours = now() - t0;
  t0 = now();
  for (int r = 0; r < reps; ++r)
    for (int i = 0; i < m; ++i)
      acc -=
          gsl_sf_ellint_Kcomp(ks[i], GSL_PREC_DOUBLE) + gsl_sf_ellint_Ecomp(ks[i], GSL_PREC_DOUBLE);
  const double t_gsl = now() - t0;
  for (int i = 0; i < m; ++i) {
    double K, E;
    vf_ellip_ke(ms[i], &K, &E);
    const double Kg = gsl_sf_ellint_Kcomp(ks[i], GSL_PREC_DOUBLE);
    const double Eg = gsl_sf_ellint_Ecomp(ks[i], GSL_PREC_DOUBLE);
    err = fmax(err, fmax(fabs(K - Kg) / Kg, fabs(E - Eg) / Eg));
  }
  const double pairs = (double)reps * m;
  printf("elliptic_KE\tours m in [0,1)\t%.4g pairs/s\t%.2g (max rel diff vs GSL)\t%.4g\n",
         pairs / t_ours, err, t_ours / pairs);
  printf("elliptic_KE\tGSL Kcomp+Ecomp PREC_DOUBLE\t%.4g pairs/s\tspeedup %.2fx\t%.4g\n",
         pairs / t_gsl, t_gsl / t_ours, t_gsl / pairs);
  if (acc == 12345.0) printf("#\n");
  free(ms);
  free(ks);
}

/* max |d(coef)/dt - ref| / max |ref| over j <= N, and |sigma0 - ref| / |ref| */
static double rate_error(const vf_velocity_result *r, const vf_velocity_result *ref, int N) {
  double e = 0.0, sc = 0.0;
  for (int j = 0; j <= N; ++j) {
    e = fmax(e, fmax(fabs(r->rate.rho[j] - ref->rate.rho[j]), fabs(r->rate.z[j] - ref->rate.z[j])));
    sc = fmax(sc, fmax(fabs(ref->rate.rho[j]), fabs(ref->rate.z[j])));
  }
  return fmax(e / sc, fabs(r->sigma0 - ref->sigma0) / fabs(ref->sigma0));
}

static void bench_velocity(const char *scene, const vf_shape *shape, double rate, double scale) {
  vf_velocity_workspace ws;
  vf_velocity_result ref;
  vf_velocity_workspace_alloc(&ws, 256, 0);
  vf_velocity_result_alloc(&ref, 256, 0);
  if (vf_velocity_evaluate(&ws, shape, rate, &ref)) {
    printf("%s\treference failed\n", scene);
    return;
  }
  vf_velocity_workspace_free(&ws);
  const int ns[3] = {32, 64, 128};
  for (int k = 0; k < 3; ++k) {
    const int n = ns[k];
    vf_velocity_result r;
    vf_velocity_workspace_alloc(&ws, n, 0);
    vf_velocity_result_alloc(&r, n, 0);
    vf_velocity_evaluate(&ws, shape, rate, &r);
    const double err = rate_error(&r, &ref, shape->n_harmonics);
    const double sigma0 = r.sigma0, maxvn = r.max_vn, cond = r.tension.cond;
    const int reps = (int)(scale * (n <= 64 ? 40 : 10)) + 1;
    double t0 = now();
    for (int q = 0; q < reps; ++q) {
      ws.have_shape = 0; /* a new shape every call: geometry + kernel matrix + tension */
      vf_velocity_evaluate(&ws, shape, rate, &r);
    }
    const double t_new = (now() - t0) / reps;
    t0 = now();
    for (int q = 0; q < reps; ++q) vf_velocity_evaluate(&ws, shape, rate * (1 + 1e-3 * q), &r);
    const double t_same = (now() - t0) / reps;
    printf("%s\tn=%d N=%d rate=%g velocity (new shape)\tsigma0=%.12g max|vn|=%.6g "
           "cond=%.3g\t%.3g\t%.4g\n",
           scene, n, shape->n_harmonics, rate, sigma0, maxvn, cond, err, t_new);
    printf("%s\tn=%d velocity (cached shape, new rate)\t-\t-\t%.4g\n", scene, n, t_same);
    vf_velocity_result_free(&r);
    vf_velocity_workspace_free(&ws);
  }
  vf_velocity_result_free(&ref);
}

static void bench_jacobian(const char *scene, const vf_shape *shape, double rate) {
  const int ns[2] = {32, 64};
  for (int k = 0; k < 2; ++k) {
    vf_flow flow;
    vf_flow_init(&flow, ns[k]);
    const int m = vf_dynamics_unknowns(shape);
    double *J = malloc((size_t)m * m * sizeof *J);
    const double t0 = now();
    const int st = vf_dynamics_jacobian(vf_flow_velocity, &flow, shape, rate, 0.0, NULL, J);
    const double t = now() - t0;
    double tr = 0.0;
    for (int a = 0; a < m; ++a) tr += J[(size_t)a * m + a];
    printf("%s\tn=%d N=%d jacobian %dx%d (central differences)\ttrace=%.10g status=%d\t-\t%.4g\n",
           scene, ns[k], shape->n_harmonics, m, m, tr, st, t);
    const double t1 = now();
    const int st2 = vf_flow_jacobian(&flow, shape, rate, 0.0, NULL, J);
    const double tt = now() - t1;
    printf("%s\tn=%d N=%d jacobian %dx%d (columns over the flow's team)\tstatus=%d\tspeedup "
           "%.2fx\t%.4g\n",
           scene, ns[k], shape->n_harmonics, m, m, st2, t / tt, tt);
    free(J);
    vf_flow_free(&flow);
  }
}

int main(int argc, char **argv) {
  gsl_set_error_handler_off();
  const double scale = argc > 1 ? atof(argv[1]) : 1.0;
  printf("scene\tsettings\tresult\terror\tseconds\n");
  bench_elliptic(scale);
  vf_shape s;
  vf_shape_spheroid(&s, 0.6, 0, 1, NULL);
  vf_shape_resample(&s, 16);
  bench_velocity("spheroid_v0.6", &s, 1.0, scale);
  vf_shape_spheroid(&s, 0.9, 0, 1, NULL);
  vf_shape_resample(&s, 16);
  bench_velocity("spheroid_v0.9", &s, 1.0, scale);
  bench_jacobian("spheroid_v0.9_sym", &s, 1.0);
  return 0;
}
