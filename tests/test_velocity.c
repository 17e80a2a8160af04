/* Membrane velocity with tension: the sphere in extensional flow, area and
 * volume conservation, symmetry, convergence of the coefficient rates. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <stdlib.h>

static int eval(const vf_shape *s, int n, double rate, vf_velocity_result *r) {
  vf_velocity_workspace ws;
  if (vf_velocity_workspace_alloc(&ws, n, 0)) return -1;
  if (vf_velocity_result_alloc(r, n, 0)) return -1;
  int st = vf_velocity_evaluate(&ws, s, rate, r);
  vf_velocity_workspace_free(&ws);
  return st;
}

static double area_of(const vf_shape *s) {
  vf_observables o;
  vf_geometry_observables(s, 256, &o);
  return o.area;
}
static double volume_of(const vf_shape *s) {
  vf_observables o;
  vf_geometry_observables(s, 256, &o);
  return o.volume;
}

/* shape + h * rate */
static vf_shape step(const vf_shape *s, const vf_shape *r, double h) {
  vf_shape t = *s;
  for (int j = 0; j <= s->n_harmonics; ++j) {
    t.rho[j] += h * r->rho[j];
    t.z[j] += h * r->z[j];
  }
  return t;
}

int main(void) {
  vf_velocity_result r;
  /* 1. Sphere in extensional flow.  Local inextensibility (div_s v = 0, the
   * linear constraint that fixes the tension) does not forbid a P2 normal
   * motion of a sphere: H v_n is balanced by a tangential flow with zero
   * surface divergence.  A tension that held the sphere rigid would need the
   * rigid-sphere traction 5 eta E.n, whose tangential and normal parts are not
   * those of grad_s sigma - (2 sigma / a) n, so no finite tension does it.
   * The exact sphere is a singular point of the area constraint (the tension of
   * quasi-spherical vesicles diverges as the excess area goes to 0).  What the
   * linear problem must give: div_s v = 0, a pure P2 normal velocity, and the
   * volume and first-order area rates zero.  Its amplitude, 12/11 rate a, is
   * pinned here as a regression value (not yet checked against an independent
   * quasi-spherical calculation). */
  vf_shape sph;
  vf_shape_sphere(&sph, 1.0, 3);
  int st = eval(&sph, 32, 1.0, &r);
  double p2err = 0.0;
  for (int i = 0; i < r.n; ++i) {
    const double c = cos(M_PI * (i + 0.5) / r.n), p2 = 1.5 * c * c - 0.5;
    p2err = fmax(p2err, fabs(r.v_n[i] - 12.0 / 11.0 * p2));
  }
  tap_ok(st == 0 && p2err < 1e-12,
         "sphere in extensional flow: v.n = (12/11) rate a P2(cos theta): max dev %.3g", p2err);
  double smin = 1e300, smax = -1e300;
  for (int i = 0; i < r.n; ++i) smin = fmin(smin, r.sigma[i]), smax = fmax(smax, r.sigma[i]);
  tap_ok(smax - smin > 0.1, "with a non-uniform tension: range %.6g (sigma_2 = %.6g)", smax - smin,
         r.sigma_coef[2]);
  tap_ok(r.tension.rank == r.tension.n_modes - 1 && fabs(r.sigma_coef[0]) < 1e-12,
         "sphere: constant tension is the null direction, gauge sigma_0 = 0 (rank %d of "
         "%d, cond %.3g)",
         r.tension.rank, r.tension.n_modes, r.tension.cond);
  tap_ok(r.div_rms < 1e-12, "sphere: inextensibility residual %.3g", r.div_rms);
  vf_velocity_result_free(&r);
  st = eval(&sph, 32, 0.0, &r);
  double vmax = 0.0;
  for (int i = 0; i < r.n; ++i) vmax = fmax(vmax, fabs(r.v_n[i]) + fabs(r.sigma[i]));
  tap_ok(st == 0 && vmax < 1e-10, "sphere at rest: no flow and no tension: %.3g", vmax);
  vf_velocity_result_free(&r);

  /* 2. Prolate v = 0.9 (bending force and flow), a non-convex shape: area and
   * volume rates vanish; the tension is not degenerate. */
  vf_shape pro;
  vf_shape_spheroid(&pro, 0.9, 0, 1, NULL);
  vf_shape_resample(&pro, 12);
  vf_shape pea;
  vf_shape_init(&pea, 12, 0);
  pea.rho[1] = 0.5;
  pea.z[1] = 0.9;
  pea.rho[3] = 0.12;
  for (int j = 2; j <= 12; ++j) {
    pea.rho[j] += 0.05 * exp(-0.6 * j) * ((j % 3) ? 1 : -1);
    pea.z[j] += 0.05 * exp(-0.6 * j) * ((j % 2) ? 1 : -1);
  }
  const vf_shape *shapes[2] = {&pro, &pea};
  const char *names[2] = {"prolate v=0.9", "peanut"};
  for (int s = 0; s < 2; ++s) {
    /* at the nodes: int v.n dS = 0 (incompressible flow through a closed
     * surface) and int H v.n dS = 0 (first-order area change; the tangential
     * part of an inextensible flow changes no area) */
    vf_shape sh = *shapes[s];
    vf_velocity_workspace ws;
    vf_velocity_workspace_alloc(&ws, 96, 0);
    vf_velocity_result_alloc(&r, 96, 0);
    st = vf_velocity_evaluate(&ws, &sh, 1.0, &r);
    double iv = 0.0, ih = 0.0, sc = 0.0, sch = 0.0;
    for (int i = 0; i < r.n; ++i) {
      const double w = ws.geo.surface_weight[i], h = ws.geo.mean_curvature[i];
      iv += r.v_n[i] * w;
      ih += h * r.v_n[i] * w;
      sc += fabs(r.v_n[i]) * w;
      sch += fabs(h * r.v_n[i]) * w;
    }
    tap_ok(st == 0 && fabs(iv) < 1e-12 * sc && fabs(ih) < 1e-11 * sch,
           "%s in flow: int v.n dS = %.3g, int H v.n dS = %.3g (scales %.3g, %.3g; cond %.3g, div "
           "rms %.3g)",
           names[s], iv, ih, sc, sch, r.tension.cond, r.div_rms);
    tap_ok(r.tension.rank == r.tension.n_modes, "%s: full-rank tension problem", names[s]);
    vf_velocity_result_free(&r);
    vf_velocity_workspace_free(&ws);
    /* the coefficient rates keep area and volume: finite differences with N = 48
     * harmonics (the projection on N harmonics drops the velocity's content
     * beyond N, so the check needs N large enough for the velocity) */
    vf_shape_resample(&sh, 48);
    st = eval(&sh, 128, 1.0, &r);
    const double hh = 1e-4;
    vf_shape a = step(&sh, &r.rate, hh), b = step(&sh, &r.rate, -hh);
    const double dA = (area_of(&a) - area_of(&b)) / (2 * hh) / area_of(&sh);
    const double dV = (volume_of(&a) - volume_of(&b)) / (2 * hh) / volume_of(&sh);
    tap_ok(st == 0 && fabs(dA) < 1e-7 && fabs(dV) < 1e-7,
           "%s, N=48, n=128: relative dA/dt %.3g, dV/dt %.3g from the coefficient rates (max |v.n| "
           "%.3g)",
           names[s], dA, dV, r.max_vn);
    vf_velocity_result_free(&r);
  }

  /* 3. Up-down symmetry. */
  {
    st = eval(&pro, 48, 2.0, &r);
    const int n = r.n;
    double e = 0.0, sc = 0.0;
    for (int i = 0; i < n; ++i) {
      e = fmax(e, fabs(r.v_rho[i] - r.v_rho[n - 1 - i]) + fabs(r.v_z[i] + r.v_z[n - 1 - i]) +
                      fabs(r.sigma[i] - r.sigma[n - 1 - i]));
      sc = fmax(sc, fabs(r.v_rho[i]) + fabs(r.v_z[i]) + fabs(r.sigma[i]));
    }
    tap_ok(e < 1e-12 * sc, "symmetric shape: mirror-symmetric velocity and tension: %.3g", e / sc);
    vf_velocity_result_free(&r);
  }

  /* 3b. The symmetric-subspace evaluation agrees with the general one. */
  {
    vf_shape gen = pro;
    gen.symmetric = 0;
    vf_velocity_result rs, rg;
    eval(&pro, 48, 1.5, &rs);
    eval(&gen, 48, 1.5, &rg);
    double e = 0.0, odd = 0.0, sc = 0.0;
    for (int j = 0; j <= pro.n_harmonics; ++j) {
      sc = fmax(sc, fabs(rg.rate.rho[j]) + fabs(rg.rate.z[j]));
      if (j % 2)
        e = fmax(e, fabs(rs.rate.rho[j] - rg.rate.rho[j]) + fabs(rs.rate.z[j] - rg.rate.z[j]));
      else
        odd = fmax(odd, fabs(rg.rate.rho[j]) + fabs(rg.rate.z[j]) + fabs(rs.rate.rho[j]) +
                            fabs(rs.rate.z[j]));
    }
    tap_ok(e < 1e-14 * sc && odd < 1e-13 * sc,
           "symmetric subspace agrees with the general evaluation (%.3g); even-j rates vanish "
           "(%.3g)",
           e / sc, odd / sc);
    vf_velocity_result_free(&rs);
    vf_velocity_result_free(&rg);
  }

  /* 4. Convergence of the coefficient rates and sigma0 with the node count. */
  {
    const int ns[] = {24, 32, 40, 48, 56, 64};
    vf_velocity_result ref;
    eval(&pro, 128, 1.0, &ref);
    double err[6];
    for (int k = 0; k < 6; ++k) {
      eval(&pro, ns[k], 1.0, &r);
      double e = fabs(r.sigma0 - ref.sigma0);
      for (int j = 0; j <= pro.n_harmonics; ++j)
        e = fmax(e, fmax(fabs(r.rate.rho[j] - ref.rate.rho[j]), fabs(r.rate.z[j] - ref.rate.z[j])));
      err[k] = e;
      printf(
          "# prolate v=0.9 rate=1 n=%d: max error of d(coef)/dt and sigma0 %.3g (sigma0 %.12g)\n",
          ns[k], e, r.sigma0);
      vf_velocity_result_free(&r);
    }
    tap_ok(err[5] < 1e-9 && err[5] < 1e-3 * err[0],
           "prolate v=0.9: d(coefficients)/dt converge with n: %.3g at n=24, %.3g at n=64", err[0],
           err[5]);
    vf_velocity_result_free(&ref);
  }
  return tap_done();
}
