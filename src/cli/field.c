/* vesiflow: table field, the velocity of the fluid around and inside the current state
 * (field.h) on a grid, for `table field` and `plot field`. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"
#include "diagnostics.h"
#include "physics.h"
#include "physics_commands.h"
#include "scene.h"
#include "session.h"

/* a finite number at `digits` significant digits, "-" otherwise */
static const char *field_num(int digits, double x, char buf[32]) {
  return isfinite(x) ? fmt_num(digits, x, buf) : "-";
}

/* 1 if (rho, z) lies inside the closed meridian (mirrored across the axis): the crossings
 * of a ray in +rho, on the polygon of m samples of the curve (even-odd rule) */
static int inside_meridian(const double *mr, const double *mz, int m, double rho, double z) {
  int in = 0;
  for (int side = -1; side <= 1; side += 2)
    for (int i = 0; i + 1 < m; ++i) {
      const double r0 = side * mr[i], z0 = mz[i], r1 = side * mr[i + 1], z1 = mz[i + 1];
      if ((z0 > z) != (z1 > z) && rho < r0 + (z - z0) * (r1 - r0) / (z1 - z0)) in = !in;
    }
  return in;
}

/* The arguments of `table field` (line = 0) or `table line` into q; -1 after an error. */
int field_args(vf_session *s, vf_args *a, int line, field_request *q) {
  if (line) {
    /* table line rho|z at=X [from=A] [to=B] [n=K] [psi] [FILE]: a profile of the flow */
    const char *axis = NULL;
    q->n = 201;
    if (arg_word(s, a, "direction of the line (rho or z)", 1, &axis) < 0) return -1;
    if (strcmp(axis, "rho") && strcmp(axis, "z")) {
      cli_error(s, "line: direction '%.40s' is neither rho nor z", axis);
      return -1;
    }
    q->line = axis[0] == 'r' ? 'r' : 'z';
    const int at = arg_double_range(s, a, "at", -1e6, 0, 1e6, 0, "the line's position", &q->at);
    if (at < 0) return -1;
    if (at == 0) {
      cli_error(s, "line %s: give at=X, the %s of the line", axis, q->line == 'r' ? "z" : "rho");
      return -1;
    }
    if (arg_int_range(s, a, "n", 2, 100000, "points on the line", &q->n) < 0 ||
        arg_double_range(s, a, "from", -1e6, 0, 1e6, 0, "the line's start", &q->from) < 0 ||
        arg_double_range(s, a, "to", -1e6, 0, 1e6, 0, "the line's end", &q->to) < 0)
      return -1;
  } else if (arg_int_range(s, a, "n", 2, 400, "points per side of the grid", &q->n) < 0 ||
             arg_double_range(s, a, "rmax", 0.0, 1, 1e6, 0, "the grid's extent in rho", &q->rmax) <
                 0 ||
             arg_double_range(s, a, "zmax", 0.0, 1, 1e6, 0, "the grid's extent in z", &q->zmax) <
                 0 ||
             arg_double_range(s, a, "rmin", 0.0, 0, 1e6, 0, "the grid's start in rho", &q->rmin) <
                 0 ||
             arg_double_range(s, a, "zmin", -1e6, 0, 1e6, 0, "the grid's start in z", &q->zmin) < 0)
    return -1;
  q->psi = arg_flag(s, a, "psi");
  return 0;
}

/* table field: the fluid velocity on a grid of cell centres (no point on the axis or the
 * mid-plane, where v_z / z is a limit), from the single layer of the current state
 * (field.h).  Units: lengths in u, velocities in u / t_u. */
int field_table(vf_session *s, vf_scene *scene, vf_flow *flow, const field_request *q, FILE *f,
                double u) {
  if (!scene->have_shape) return cli_error(s, "table %s: no shape yet", q->line ? "line" : "field");
  {
    /* the points' arrays and their table beside the membrane's velocity, before either */
    const long points = q->line ? (long)q->n : (long)q->n * q->n;
    const int sym = scene->shape.symmetric;
    char what[128];
    if (q->line)
      snprintf(what, sizeof what, "the line of %d points at N=%d (%s subspace)", q->n,
               scene->shape.n_harmonics, sym ? "symmetric" : "general");
    else
      snprintf(what, sizeof what, "the field on %d x %d points at N=%d (%s subspace)", q->n, q->n,
               scene->shape.n_harmonics, sym ? "symmetric" : "general");
    const int r = physics_memory_check_bytes(
        s, vf_memory_estimate_field(scene->shape.n_harmonics, sym, points), what,
        "fewer points (n=K), lower N or raise the limit");
    if (r != CMD_OK) return r;
  }
  vf_shape rate_of_change = scene->shape;
  vf_flow_info info;
  int st = vf_flow_velocity(flow, &scene->shape, scene->rate, &rate_of_change, &info);
  vf_field field;
  if (!st) st = vf_field_alloc(&field, &flow->workspace, &flow->result, scene->rate);
  if (st) return cli_numeric(s, st, "table field: the membrane's velocity");
  vf_observables ob;
  st = vf_geometry_observables(&scene->shape, 0, &ob);
  if (st) {
    vf_field_free(&field);
    return cli_numeric(s, st, "table field: the shape's extent");
  }
  const int K = q->n, M = 2001, sym = scene->shape.symmetric;
  const double rmax = q->rmax > 0.0 ? q->rmax * u : 1.5 * ob.max_radius;
  const double zmax = q->zmax > 0.0 ? q->zmax * u : 1.3 * ob.half_length;
  const double zmin = isfinite(q->zmin) ? q->zmin * u : sym ? 0.0 : -zmax, rmin = q->rmin * u;
  if (!(rmax > rmin) || !(zmax > zmin)) {
    vf_field_free(&field);
    return cli_error(s, "table field: the grid [%g, %g] x [%g, %g] is empty", rmin / u, rmax / u,
                     zmin / u, zmax / u);
  }
  /* a line: n points from `from` to `to` (the ends included) */
  const double lo = q->line == 'r' ? rmin : zmin, hi = q->line == 'r' ? rmax : zmax;
  const double from = isfinite(q->from) ? q->from * u : lo, to = isfinite(q->to) ? q->to * u : hi;
  const char *bad = NULL;
  char why[96];
  if (q->line && !(to > from))
    snprintf(why, sizeof why, "from %g to %g is empty", from / u, to / u), bad = why;
  else if (q->line == 'z' && !(q->at >= 0.0))
    snprintf(why, sizeof why, "at=%g is off the half-plane rho >= 0", q->at), bad = why;
  else if (q->line == 'r' && !(from >= 0.0))
    snprintf(why, sizeof why, "from=%g is off the half-plane rho >= 0", from / u), bad = why;
  if (bad) {
    vf_field_free(&field);
    return cli_error(s, "line %s: %s", q->line == 'r' ? "rho" : "z", bad);
  }
  const size_t np = q->line ? (size_t)K : (size_t)K * K;
  double *w = malloc((4 * np + 3 * (size_t)M) * sizeof *w);
  if (!w) {
    vf_field_free(&field);
    return cli_error(s, "out of memory");
  }
  double *rho = w, *z = w + np, *ur = w + 2 * np, *uz = w + 3 * np, *tau = w + 4 * np;
  for (size_t k = 0; k < np; ++k) {
    const double x = from + (double)k * (to - from) / (K - 1);
    if (q->line == 'r')
      rho[k] = x, z[k] = q->at * u;
    else if (q->line == 'z')
      rho[k] = q->at * u, z[k] = x;
    else {
      rho[k] = rmin + (k % K + 0.5) * (rmax - rmin) / K;
      z[k] = zmin + (k / K + 0.5) * (zmax - zmin) / K;
    }
  }
  vf_field_info fi;
  if (!st) st = vf_field_velocity(&field, rho, z, (int)np, NULL, ur, uz, &fi);
  double *psi = NULL;
  if (!st && q->psi) {
    psi = malloc(np * sizeof *psi);
    st = psi ? vf_field_stream_function(&field, rho, z, (int)np, NULL, psi, NULL) : VF_ENOMEM;
  }
  /* the meridian sampled for the inside test */
  vf_shape_curve cv;
  if (!st) st = vf_shape_curve_alloc(&cv, M);
  if (!st) {
    for (int i = 0; i < M; ++i) tau[i] = (double)i / (M - 1);
    st = vf_shape_eval(&scene->shape, tau, M, 0, &cv);
    if (st) vf_shape_curve_free(&cv);
  }
  if (st) {
    free(psi);
    free(w);
    vf_field_free(&field);
    return cli_numeric(s, st, "table field");
  }
  const double v1 = u * u, r1 = u * u * u; /* velocity and 1/time to the user's units */
  const int d = scene->digits;
  table_units(
      f, scene,
      psi ? "rho @, z @, u_rho kappa/(eta @^2), u_z kappa/(eta @^2), speed kappa/(eta @^2), "
            "vz_over_z kappa/(eta @^3), psi kappa/eta, inside 1 (in the vesicle) or 0"
          : "rho @, z @, u_rho kappa/(eta @^2), u_z kappa/(eta @^2), speed kappa/(eta @^2), "
            "vz_over_z kappa/(eta @^3), inside 1 (in the vesicle) or 0");
  fprintf(f, "rho\tz\tu_rho\tu_z\tspeed\tvz_over_z\t%sinside\n", psi ? "psi\t" : "");
  char b[7][32];
  for (size_t k = 0; k < np; ++k) {
    fprintf(f, "%s\t%s\t%s\t%s\t%s\t%s\t", field_num(d, rho[k] / u, b[0]),
            field_num(d, z[k] / u, b[1]), field_num(d, ur[k] * v1, b[2]),
            field_num(d, uz[k] * v1, b[3]), field_num(d, hypot(ur[k], uz[k]) * v1, b[4]),
            field_num(d, uz[k] / z[k] * r1, b[5]));
    if (psi) fprintf(f, "%s\t", field_num(d, psi[k], b[6]));
    fprintf(f, "%d\n", inside_meridian(cv.rho[0], cv.z[0], M, rho[k], z[k]));
  }
  vf_shape_curve_free(&cv);
  free(psi);
  free(w);
  vf_field_free(&field);
  return CMD_OK;
}
