/* vesiflow workbench: the scene, its units, and the cache of the values `show` and `print`
 * see (values.c computes them). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "scene.h"

#include "diagnostics.h"
#include "session.h"

void scene_init(vf_scene *scene) {
  memset(scene, 0, sizeof *scene);
  snprintf(scene->branch, sizeof scene->branch, "none");
  scene->tol = 1e-8;
  scene->units = UNITS_A;
  snprintf(scene->terminal, sizeof scene->terminal, "dumb");
  scene->autosave = 300.0;
  scene->max_harmonics = 400;
  scene->digits = VF_DIGITS_DEFAULT;
  vf_gauge_profile_graded(&scene->gauge, 0.0);
  scene->gauge_auto = 1;
  scene->stationary_rate = NAN;
  snprintf(scene->autosave_file, sizeof scene->autosave_file, "vesiflow-autosave.vf");
}

void scene_gauge_profile(const vf_scene *scene, vf_gauge_profile *g) { *g = scene->gauge; }

const char *fmt_num(int digits, double x, char buf[32]) {
  if (digits < 1 || digits > VF_DIGITS_FULL) digits = VF_DIGITS_DEFAULT;
  if (!isfinite(x))
    snprintf(buf, 32, "undefined");
  else
    snprintf(buf, 32, "%.*g", digits, x == 0.0 ? 0.0 : x);
  return buf;
}

/* Observables on the cheapest node grid that meets the scene's tolerance: the grid is
 * doubled until area, volume and energy change by less than tol/10 (relative), up to
 * VF_MAX_NODES. */
int scene_observables(const vf_scene *scene, vf_observables *out) {
  int n = vf_geometry_default_nodes(scene->shape.n_harmonics);
  vf_observables a, b;
  int st = vf_geometry_observables(&scene->shape, n, &a);
  if (st) return st;
  const double goal = 0.1 * scene->tol;
  while (2 * n <= VF_MAX_NODES) {
    n *= 2;
    st = vf_geometry_observables(&scene->shape, n, &b);
    if (st) return st;
    const double d = fmax(fabs(b.area - a.area) / fabs(b.area),
                          fmax(fabs(b.volume - a.volume) / fabs(b.volume),
                               fabs(b.energy - a.energy) / fabs(b.energy)));
    a = b;
    if (d < goal) break;
  }
  *out = a;
  return VF_OK;
}

double scene_tail_tolerance(const vf_scene *scene) {
  const double tail = 10.0 * scene->tol;
  return tail < 1e-10 ? 1e-10 : tail > 1e-6 ? 1e-6 : tail;
}

int scene_length_unit(const vf_scene *scene, double *unit, char *err, size_t esz) {
  if (!scene->have_shape) {
    *unit = 1.0;
    return VF_OK;
  }
  if (scene->units == UNITS_R0) {
    if (!(scene->r0 > 0.0) || !isfinite(scene->r0)) {
      snprintf(err, esz, "units R0: the reference shape has no central radius");
      return VF_EDOMAIN;
    }
    *unit = scene->r0;
    return VF_OK;
  }
  /* a = (3V/4pi)^(1/3) of the reference shape, to round-off: the volume is an
   * invariant of the dynamics, so the unit does not move with the drift of a run. */
  vf_scene ref = *scene;
  ref.shape = scene->reference;
  ref.tol = 1e-13;
  vf_observables o;
  int st = scene_observables(&ref, &o);
  if (st) {
    snprintf(err, esz, "cannot compute the volume: %s", vf_status_string(st));
    return st;
  }
  if (!(o.volume > 0.0)) {
    snprintf(err, esz, "the shape has no positive volume");
    return VF_EBADSHAPE;
  }
  *unit = cbrt(3.0 * o.volume / (4.0 * M_PI));
  return VF_OK;
}

/* The names `show` computes; the settings are settings.c's. */
const char *const vf_computed_names[] = {
    "v",          "area",      "volume", "e",   "L",   "R",
    "Rmax",       "sigma0",    "vn",     "t",   "N",   "asym",
    "branch",     "symmetric", "rate_c", "L_c", "R_c", "spheroid_distance",
    "resolution", NULL};

/* `show` asks for many values of one scene, and each needs the length unit (the
 * reference's volume on grids doubled to round-off) and the shape's observables on
 * grids doubled to the tolerance, which is costly at large N (docs/performance.md,
 * accurate by default).  The last of
 * each is kept with what it was computed from. */
struct vf_value_cache {
  int have_unit, unit_units, unit_have_shape;
  double unit_r0, unit;
  vf_shape unit_reference;
  int have_observables;
  double observables_tol;
  vf_shape observables_shape;
  vf_observables observables;
};

void scene_value_cache_free(vf_session *s) {
  free(s->values);
  s->values = NULL;
}

static int same_shape(const vf_shape *a, const vf_shape *b) {
  if (a->n_harmonics != b->n_harmonics || a->symmetric != b->symmetric) return 0;
  const size_t m = (size_t)a->n_harmonics + 1;
  return !memcmp(a->rho, b->rho, m * sizeof *a->rho) && !memcmp(a->z, b->z, m * sizeof *a->z);
}

static struct vf_value_cache *value_cache(vf_session *s) {
  if (!s->values && session_on_free(s, scene_value_cache_free) == 0)
    s->values = calloc(1, sizeof *s->values);
  return s->values;
}

int scene_cached_length_unit(vf_session *s, const vf_scene *scene, double *u, char *err,
                             size_t esz) {
  struct vf_value_cache *c = value_cache(s);
  if (c && c->have_unit && c->unit_units == (int)scene->units &&
      c->unit_have_shape == scene->have_shape && c->unit_r0 == scene->r0 &&
      same_shape(&c->unit_reference, &scene->reference)) {
    *u = c->unit;
    return VF_OK;
  }
  const int st = scene_length_unit(scene, u, err, esz);
  if (!st && c) {
    c->have_unit = 1;
    c->unit_units = (int)scene->units;
    c->unit_have_shape = scene->have_shape;
    c->unit_r0 = scene->r0;
    c->unit_reference = scene->reference;
    c->unit = *u;
  }
  return st;
}

int scene_cached_observables(vf_session *s, const vf_scene *scene, vf_observables *o) {
  struct vf_value_cache *c = value_cache(s);
  if (c && c->have_observables && c->observables_tol == scene->tol &&
      same_shape(&c->observables_shape, &scene->shape)) {
    *o = c->observables;
    return VF_OK;
  }
  const int st = scene_observables(scene, o);
  if (!st && c) {
    c->have_observables = 1;
    c->observables_tol = scene->tol;
    c->observables_shape = scene->shape;
    c->observables = *o;
  }
  return st;
}
