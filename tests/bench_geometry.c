/* Benchmark: geometry + bending force evaluation time against N (scripts/bench).
 * Prints tab-separated rows: scene, settings, result, error, wall seconds. */
#include "vesiflow/vesiflow.h"

#include <math.h>
#include <stdio.h>
#include <time.h>

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* Smooth non-convex test shape with geometrically decaying harmonics. */
static void shape_of(vf_shape *s, int N) {
  vf_shape_init(s, N, 0);
  s->rho[1] = 0.5;
  s->z[1] = 0.9;
  s->rho[3] = 0.12;
  for (int j = 2; j <= N; ++j) {
    s->rho[j] += 0.02 * exp(-0.25 * j) * ((j % 3) ? 1 : -1);
    s->z[j] += 0.02 * exp(-0.25 * j) * ((j % 2) ? 1 : -1);
  }
}

int main(void) {
  const int Ns[] = {32, 64, 128, 256};
  vf_shape ref;
  shape_of(&ref, 256);
  vf_grid rg;
  vf_geometry rgeo;
  vf_grid_alloc(&rg, 1024);
  vf_geometry_alloc(&rgeo, 1024);
  vf_geometry_compute(&ref, &rg, &rgeo);
  for (size_t k = 0; k < sizeof Ns / sizeof *Ns; ++k) {
    const int N = Ns[k], n = vf_geometry_default_nodes(N);
    vf_shape s;
    shape_of(&s, N);
    /* the truncated shape: its energy on the default grid vs the same shape on 1024 nodes */
    vf_grid g, gf;
    vf_geometry geo, geof;
    vf_grid_alloc(&g, n);
    vf_geometry_alloc(&geo, n);
    vf_grid_alloc(&gf, 1024);
    vf_geometry_alloc(&geof, 1024);
    vf_geometry_compute(&s, &gf, &geof);
    int reps = 0;
    double t0 = now(), t1;
    do {
      vf_geometry_compute(&s, &g, &geo);
      ++reps;
      t1 = now();
    } while (t1 - t0 < 0.3);
    printf("geometry+bending\tN=%d nodes=%d\te=%.12f\t%.2e\t%.3e\n", N, n, geo.e,
           fabs(geo.energy - geof.energy) / geof.energy, (t1 - t0) / reps);
    vf_geometry_free(&geo);
    vf_geometry_free(&geof);
    vf_grid_free(&g);
    vf_grid_free(&gf);
  }
  vf_geometry_free(&rgeo);
  vf_grid_free(&rg);
  return 0;
}
