/* Validity checks of the meridian, on shapes built to fail them, and a run that
 * drives a neck closed: it stops with the last good state and says why. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <math.h>
#include <string.h>

static int check_shape(const vf_shape *s, vf_meridian_check *c) {
  vf_grid grid;
  vf_geometry g;
  const int n = vf_geometry_default_nodes(s->n_harmonics);
  vf_grid_alloc(&grid, n);
  vf_geometry_alloc(&g, n);
  int st = vf_geometry_compute(s, &grid, &g);
  if (!st) st = vf_meridian_check_geometry(&g, &grid, NULL, c);
  vf_geometry_free(&g);
  vf_grid_free(&grid);
  return st;
}

/* A mock provider: the coefficient P_3 grows at unit rate, which closes the neck
 * of rho = 2 P_1 sin(pi tau) + 2 P_3 sin(3 pi tau) at tau = 1/2 when P_3 -> P_1.
 * Like the Stokes provider it refuses shapes without a valid geometry. */
static int closing_neck(void *ctx, const vf_shape *shape, double rate, vf_shape *d,
                        vf_flow_info *info) {
  (void)ctx;
  (void)rate;
  vf_observables ob;
  int st = vf_geometry_observables(shape, 0, &ob);
  if (st) return st;
  vf_shape_init(d, shape->n_harmonics, shape->symmetric);
  d->rho[3] = 1.0;
  info->max_normal_velocity = 1.0;
  info->tension_midplane = 0.0;
  return VF_OK;
}

int main(void) {
  gsl_set_error_handler_off();
  vf_meridian_check c;
  char text[160];
  vf_shape s;
  vf_shape_spheroid(&s, 0.6, 0, 8, NULL);
  int st = check_shape(&s, &c);
  tap_ok(st == VF_OK && c.fault == VF_MERIDIAN_OK && c.neck_ratio == 1.0,
         "a spheroid passes (no neck; spacing ratio %.3g)", c.spacing_ratio);

  /* dumbbell with a neck of 1e-3 of... : rho = sin(pi tau) + 0.9994 sin(3 pi tau) */
  vf_shape_init(&s, 3, 1);
  s.rho[1] = 0.5;
  s.rho[3] = 0.4997;
  s.z[1] = 1.0;
  st = check_shape(&s, &c);
  vf_meridian_describe(&c, text, sizeof text);
  const double rmax = 1.0 + 0.9994 * 1.0; /* an upper bound: the neck ratio is below 6e-4/1 */
  tap_ok(st == VF_EBADSHAPE && c.fault == VF_MERIDIAN_PINCHING && c.neck_ratio < 6e-4 &&
             fabs(c.tau_a - 0.5) < 0.02,
         "a neck of %.2e of the largest radius (< 6e-4, bound %.3g) is pinching: %s", c.neck_ratio,
         rmax, text);
  s.rho[3] = 0.45; /* a wide neck: 0.1 of... passes */
  st = check_shape(&s, &c);
  tap_ok(st == VF_OK && c.neck_ratio > 0.05, "a wide neck passes (ratio %.3g)", c.neck_ratio);

  /* z = cos(pi tau) + 1.2 cos(3 pi tau) with rho = sin(pi tau): the meridian passes
   * twice through (0.678, 0), at tau = 0.237 and 0.763 */
  vf_shape_init(&s, 3, 1);
  s.rho[1] = 0.5;
  s.z[1] = 0.5;
  s.z[3] = 0.6;
  st = check_shape(&s, &c);
  vf_meridian_describe(&c, text, sizeof text);
  tap_ok(st == VF_EBADSHAPE && c.fault == VF_MERIDIAN_SELF_INTERSECTION &&
             fabs(fmin(c.tau_a, c.tau_b) - 0.237) < 0.03 &&
             fabs(fmax(c.tau_a, c.tau_b) - 0.763) < 0.03,
         "a meridian through the same point twice is self-intersecting: %s", text);

  /* crowding: a tight limit on the spacing ratio of a spheroid */
  vf_shape_spheroid(&s, 0.3, 0, 8, NULL);
  {
    vf_grid grid;
    vf_geometry g;
    vf_grid_alloc(&grid, 64);
    vf_geometry_alloc(&g, 64);
    vf_geometry_compute(&s, &grid, &g);
    vf_meridian_limits lim;
    vf_meridian_limits_default(&lim);
    st = vf_meridian_check_geometry(&g, &grid, &lim, &c);
    const double ratio = c.spacing_ratio;
    lim.crowding = 0.5 * ratio;
    const int st2 = vf_meridian_check_geometry(&g, &grid, &lim, &c);
    vf_meridian_describe(&c, text, sizeof text);
    tap_ok(st == VF_OK && st2 == VF_EBADSHAPE && c.fault == VF_MERIDIAN_NODE_CROWDING,
           "spacing ratio %.3g passes the default limit, fails a limit of half of it: %s", ratio,
           text);
    vf_geometry_free(&g);
    vf_grid_free(&grid);
  }

  /* a run that closes the neck stops before it closes, with the last good state */
  vf_shape_init(&s, 3, 1);
  s.rho[1] = 0.5;
  s.rho[3] = 0.45;
  s.z[1] = 1.0;
  vf_dynamics_options o;
  vf_dynamics_options_default(&o);
  o.drift_tol = 1e300; /* the mock does not conserve area or volume */
  o.tail_tol = 0.0;
  o.stepper.method = VF_METHOD_DOPRI5;
  vf_dynamics_report rep;
  double t = 0.0;
  st = vf_dynamics_run(closing_neck, NULL, &s, 0.0, &t, 1.0, 0.0, &o, NULL, NULL, &rep);
  /* the neck 2(P_1 - P_3) reaches 1e-3 of max rho (about 1.95) when P_3 = 0.5 - 9.8e-4 */
  const double t_pinch = 0.05 - 9.8e-4;
  tap_ok(st == VF_EBADSHAPE && strstr(rep.fault, "pinching") != NULL,
         "the run stops with VF_EBADSHAPE and says why: %s", rep.fault);
  tap_ok(t < t_pinch + 1e-3 && t > t_pinch - 0.02 && fabs(s.rho[3] - 0.45 - t) < 1e-12,
         "the last good state is kept: t = %.5f (neck closes at %.5f), P_3 = 0.45 + t", t, t_pinch);
  return tap_done();
}
