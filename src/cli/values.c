/* vesiflow workbench: the values `show`, `print` and `plot` see -- the observables of the
 * scene's shape (through scene.c's cache) and the physics values (physics.c). */
#include <math.h>
#include <string.h>

#include "values.h"

#include "diagnostics.h"
#include "physics.h"
#include "scene.h"
#include "session.h"

static int needs_shape(const char *name) {
  static const char *const shape_names[] = {"v",
                                            "area",
                                            "volume",
                                            "e",
                                            "L",
                                            "R",
                                            "Rmax",
                                            "N",
                                            "asym",
                                            "symmetric",
                                            "vn",
                                            "sigma0",
                                            "spheroid_distance",
                                            NULL};
  for (int i = 0; shape_names[i]; ++i)
    if (strcmp(name, shape_names[i]) == 0) return 1;
  return 0;
}

int scene_value(vf_session *s, const vf_scene *scene, const char *name, double *out) {
  int known = needs_shape(name) || strcmp(name, "t") == 0 || strcmp(name, "rate_c") == 0 ||
              strcmp(name, "L_c") == 0 || strcmp(name, "R_c") == 0;
  if (!known) return 0;
  if (needs_shape(name) && !scene->have_shape) {
    cli_error(s, "%s: no shape yet (use sphere, spheroid or load)", name);
    return -1;
  }
  char err[256];
  double u;
  int st = scene_cached_length_unit(s, scene, &u, err, sizeof err);
  if (st) {
    cli_error(s, "%s: %s", name, err);
    return -1;
  }
  double x = 0.0;
  if (strcmp(name, "vn") == 0 || strcmp(name, "sigma0") == 0 || strcmp(name, "rate_c") == 0 ||
      strcmp(name, "L_c") == 0 || strcmp(name, "R_c") == 0) {
    int r = physics_value(s, scene, name, u, &x);
    if (r <= 0) return r;
  } else if (strcmp(name, "t") == 0)
    x = scene->t / (u * u * u);
  else if (strcmp(name, "N") == 0)
    x = scene->shape.n_harmonics;
  else if (strcmp(name, "symmetric") == 0)
    x = scene->shape.symmetric;
  else if (strcmp(name, "spheroid_distance") == 0) {
    /* relative to a, in every unit system */
    st = vf_geometry_spheroid_distance(&scene->shape, 0, &x);
    if (st) {
      cli_error(s, "%s: %s", name, vf_status_string(st));
      return -1;
    }
  } else {
    vf_observables o;
    st = scene_cached_observables(s, scene, &o);
    if (st) {
      cli_error(s, "%s: %s", name, vf_status_string(st));
      return -1;
    }
    if (strcmp(name, "v") == 0)
      x = o.reduced_volume;
    else if (strcmp(name, "area") == 0)
      x = o.area / (u * u);
    else if (strcmp(name, "volume") == 0)
      x = o.volume / (u * u * u);
    else if (strcmp(name, "e") == 0)
      x = o.e;
    else if (strcmp(name, "L") == 0)
      x = o.half_length / u;
    else if (strcmp(name, "R") == 0)
      x = o.central_radius / u;
    else if (strcmp(name, "Rmax") == 0)
      x = o.max_radius / u;
    else if (strcmp(name, "asym") == 0)
      x = scene->shape.symmetric ? 0.0 : o.asymmetry;
  }
  if (!isfinite(x)) {
    cli_error(s, "%s: the value is not finite (the shape is invalid)", name);
    return -1;
  }
  *out = x;
  return 1;
}
