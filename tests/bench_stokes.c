/* Benchmarks of the Stokes core (not a test): tab-separated
 *   scene  settings  result  error  seconds
 * for complete elliptic pairs K,E (ours vs GSL), the single-layer assembly and
 * one velocity evaluation at n = 32, 64, 128 against an n = 256 reference, and
 * for the v = 0.6 and v = 0.2 equilibria the velocity against n and the
 * Jacobian at N = 32, 64, 128 (analytic on 1 and 2 threads; central differences
 * for N <= 64).
 * The error is max_j |d(coef_j)/dt - ref| / max_j |ref| combined (max) with the
 * relative error of sigma0.
 * Usage: bench_stokes [repeats-scale]   (OMP_NUM_THREADS selects the threads)
 *        bench_stokes scaling          (one evaluation at n = 128 .. 1024) */
#ifdef HAVE_CONFIG_H
#include <config.h>
#endif
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_sf_ellint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#ifdef HAVE_OPENBLAS_SET_NUM_THREADS
void openblas_set_num_threads(int threads);
#endif

/* threads for the OpenMP regions (0: back to the default) */
static void omp_like_threads(int threads) {
#ifdef _OPENMP
  static int dflt = 0;
  if (!dflt) dflt = omp_get_max_threads();
  omp_set_num_threads(threads > 0 ? threads : dflt);
#else
  (void)threads;
#endif
}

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
      vf_elliptic_ke(ms[i], &K, &E);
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
    vf_elliptic_ke(ms[i], &K, &E);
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

/* One velocity evaluation of a new shape: seconds per call (median of `reps`
 * batches) and the error of the rates against a reference resolution. */
static double velocity_seconds(vf_velocity_workspace *ws, const vf_shape *shape, double rate,
                               vf_velocity_result *r, int reps) {
  double best[5];
  for (int b = 0; b < 5; ++b) {
    const double t0 = now();
    for (int q = 0; q < reps; ++q) {
      ws->have_shape = 0;
      vf_velocity_evaluate(ws, shape, rate, r);
    }
    best[b] = (now() - t0) / reps;
  }
  for (int a = 0; a < 5; ++a) /* median of five */
    for (int b = a + 1; b < 5; ++b)
      if (best[b] < best[a]) {
        const double t = best[a];
        best[a] = best[b];
        best[b] = t;
      }
  return best[2];
}

/* Velocity of an equilibrium shape in flow against the node count, then the
 * analytic Jacobian (and, for small N, the central-difference one) at the
 * provider's node rule for N = 32, 64, 128. */
static void bench_equilibrium_shape(const char *scene, double v, double rate, double scale) {
  vf_equilibrium eq;
  if (vf_equilibrium_solve(v, VF_BRANCH_PROLATE, NULL, NULL, &eq)) {
    printf("%s\tequilibrium failed\n", scene);
    return;
  }
  const vf_shape *shape = &eq.shape;
  const int nref = 2 * shape->n_harmonics + 200 > 512 ? 512 : 2 * shape->n_harmonics + 200;
  printf("%s\tequilibrium v=%g: N=%d\t-\t-\t-\n", scene, v, shape->n_harmonics);
  vf_velocity_workspace ws;
  vf_velocity_result ref;
  vf_velocity_workspace_alloc(&ws, nref, 0);
  vf_velocity_result_alloc(&ref, nref, 0);
  vf_velocity_evaluate(&ws, shape, rate, &ref);
  vf_velocity_workspace_free(&ws);
  for (int n = shape->n_harmonics + 4; n <= 4 * shape->n_harmonics + 16 && n <= 512;
       n += (shape->n_harmonics + 15) / 16 * 4) {
    vf_velocity_result r;
    vf_velocity_workspace_alloc(&ws, n, 0);
    vf_velocity_result_alloc(&r, n, 0);
    vf_velocity_evaluate(&ws, shape, rate, &r);
    const double err = rate_error(&r, &ref, shape->n_harmonics);
    const int reps = (int)(scale * (n <= 128 ? 10 : 2)) + 1;
    const double t = velocity_seconds(&ws, shape, rate, &r, reps);
    printf("%s\tN=%d n=%d rate=%g velocity (new shape; error against "
           "n=%d)\tsigma0=%.12g\t%.3g\t%.4g\n",
           scene, shape->n_harmonics, n, rate, nref, r.sigma0, err, t);
    vf_velocity_result_free(&r);
    vf_velocity_workspace_free(&ws);
    if (err < 1e-12) break;
  }
  vf_velocity_result_free(&ref);
  const int Ns[3] = {32, 64, 128};
  for (int k = 0; k < 3; ++k) {
    vf_shape s = *shape;
    vf_shape_resample(&s, Ns[k]);
    vf_flow flow;
    vf_flow_alloc(&flow, 0);
    const int m = vf_dynamics_unknowns(&s), nodes = vf_flow_nodes(&flow, Ns[k]);
    omp_like_threads(0);
    double *J = malloc((size_t)m * m * sizeof *J), *Jf = malloc((size_t)m * m * sizeof *Jf);
    int st = vf_flow_jacobian(&flow, &s, rate, 0.0, NULL, J); /* warm-up: workspace set-up */
    for (int threads = 1; threads <= 2; ++threads) {
      omp_like_threads(threads);
      double t[3];
      for (int r = 0; r < 3; ++r) {
        const double t0 = now();
        st |= vf_flow_jacobian(&flow, &s, rate, 0.0, NULL, J);
        t[r] = now() - t0;
      }
      /* median of three */
      const double ta = fmax(fmin(t[0], t[1]), fmin(fmax(t[0], t[1]), t[2]));
      double t0;
      double err = -1.0;
      if (threads == 2 && Ns[k] <= 64) {
        flow.jacobian_differences = 1;
        t0 = now();
        st |= vf_flow_jacobian(&flow, &s, rate, 0.0, NULL, Jf);
        const double tf = now() - t0;
        flow.jacobian_differences = 0;
        double e = 0.0, sc = 0.0;
        for (size_t a = 0; a < (size_t)m * m; ++a) {
          e = fmax(e, fabs(J[a] - Jf[a]));
          sc = fmax(sc, fabs(Jf[a]));
        }
        err = e / sc;
        printf("%s\tN=%d n=%d jacobian %dx%d central differences, 2 threads\tstatus=%d\t-\t%.4g\n",
               scene, Ns[k], nodes, m, m, st, tf);
      }
      printf("%s\tN=%d n=%d jacobian %dx%d analytic, %d thread%s\tstatus=%d\t%s%.3g\t%.4g\n", scene,
             Ns[k], nodes, m, m, threads, threads > 1 ? "s" : "", st,
             err >= 0 ? "vs differences " : "", err >= 0 ? err : 0.0, ta);
    }
    omp_like_threads(0);
    free(J);
    free(Jf);
    vf_flow_free(&flow);
  }
}

/* One velocity evaluation of a new shape at n = 128 .. 1024 nodes (N = n / 4, a v = 0.5
 * prolate), in the symmetric subspace (the folded single layer) and in the general space
 * (the shape made a little pear-like): seconds per call (the median of five) and the growth
 * exponent from the previous n; the error is the rates' against the finest n. */
static void bench_scaling(void) {
  const int ns[4] = {128, 256, 512, 1024};
  for (int space = 0; space < 2; ++space) {
    vf_shape s;
    vf_shape_spheroid(&s, 0.5, 0, 1, NULL);
    vf_shape_resample(&s, ns[3] / 4);
    if (space) { /* a pear: the general space, no mirror image to use */
      s.symmetric = 0;
      s.rho[2] = 0.02;
    }
    vf_velocity_result ref;
    double prev = 0.0;
    char line[4][256];
    for (int k = 3; k >= 0; --k) { /* the finest first: the reference */
      const int n = ns[k];
      vf_shape sk = s;
      vf_shape_resample(&sk, n / 4);
      vf_velocity_workspace ws;
      vf_velocity_result r;
      if (vf_velocity_workspace_alloc(&ws, n, 0) || vf_velocity_result_alloc(&r, n, 0)) return;
      double t[5];
      int st = 0;
      for (int q = 0; q < 5; ++q) {
        ws.have_shape = 0;
        const double t0 = now();
        st |= vf_velocity_evaluate(&ws, &sk, 1.0, &r);
        t[q] = now() - t0;
      }
      for (int a = 0; a < 5; ++a) /* sort for the median */
        for (int b = a + 1; b < 5; ++b)
          if (t[b] < t[a]) {
            const double x = t[a];
            t[a] = t[b];
            t[b] = x;
          }
      char err[32] = "reference";
      if (k == 3)
        ref = r;
      else
        snprintf(err, sizeof err, "%.2g", rate_error(&r, &ref, sk.n_harmonics));
      char grow[48] = "";
      if (k < 3)
        snprintf(grow, sizeof grow, " exponent to n=%d %.2f", ns[k + 1],
                 log(prev / t[2]) / log(2.0));
      snprintf(line[k], sizeof line[k],
               "scaling_v0.5\t%s n=%d N=%d velocity (new shape)\tstatus=%d%s\t%s\t%.4g\n",
               space ? "general" : "symmetric", n, sk.n_harmonics, st, grow, err, t[2]);
      prev = t[2];
      if (k < 3) vf_velocity_result_free(&r);
      vf_velocity_workspace_free(&ws);
    }
    vf_velocity_result_free(&ref);
    for (int k = 0; k < 4; ++k) fputs(line[k], stdout); /* smallest n first */
  }
}

int main(int argc, char **argv) {
  gsl_set_error_handler_off();
#ifdef HAVE_OPENBLAS_SET_NUM_THREADS
  openblas_set_num_threads(1); /* as the program does: the parallelism is OpenMP's */
#endif
  printf("scene\tsettings\tresult\terror\tseconds\n");
  if (argc > 1 && !strcmp(argv[1], "scaling")) {
    bench_scaling();
    return 0;
  }
  const double scale = argc > 1 ? atof(argv[1]) : 1.0;
  bench_elliptic(scale);
  vf_shape s;
  vf_shape_spheroid(&s, 0.6, 0, 1, NULL);
  vf_shape_resample(&s, 16);
  bench_velocity("spheroid_v0.6", &s, 1.0, scale);
  vf_shape_spheroid(&s, 0.9, 0, 1, NULL);
  vf_shape_resample(&s, 16);
  bench_velocity("spheroid_v0.9", &s, 1.0, scale);
  bench_equilibrium_shape("equilibrium_v0.6", 0.6, 1.0, scale);
  bench_equilibrium_shape("equilibrium_v0.2", 0.2, 0.3, scale);
  return 0;
}
