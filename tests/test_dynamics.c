/* Dynamics plumbing on model velocity providers with exact solutions:
 * packing, output times, relaxation stop, drift detection with the last good
 * state kept.  (The physics tests with the Stokes velocity are in test_flow.) */
#include "tap.h"
#include "vesiflow/dynamics.h"
#include "vesiflow/vesiflow.h"

#include <math.h>
#include <string.h>

/* Linear relaxation of every coefficient towards a sphere of radius 1 with the
 * bending-like rate j^3: c_j(t) = c_j* + (c_j(0) - c_j*) exp(-j^3 t). */
static int relax_velocity(void *ctx, const vf_shape *s, double rate, vf_shape *ds,
                          vf_flow_info *info) {
  (void)ctx, (void)rate;
  *ds = *s;
  double m = 0;
  for (int j = 0; j <= s->n_harmonics; ++j) {
    const double k = (double)j * j * j, pr = j == 1 ? 0.5 : 0.0, pz = j == 1 ? 0.5 : 0.0;
    ds->rho[j] = -k * (s->rho[j] - pr);
    ds->z[j] = -(k + (j == 0)) * (s->z[j] - pz);
    m = fmax(m, fmax(fabs(ds->rho[j]), fabs(ds->z[j])));
  }
  info->max_normal_velocity = m;
  info->tension_midplane = 0;
  return 0;
}

/* Uniform dilation at rate 1e-3: area and volume drift. */
static int grow_velocity(void *ctx, const vf_shape *s, double rate, vf_shape *ds,
                         vf_flow_info *info) {
  (void)ctx, (void)rate;
  *ds = *s;
  for (int j = 0; j <= s->n_harmonics; ++j)
    ds->rho[j] = 1e-3 * s->rho[j], ds->z[j] = 1e-3 * s->z[j];
  info->max_normal_velocity = 1e-3;
  info->tension_midplane = 0;
  return 0;
}

/* Uniform dilation at a rate that falls with N, c/N^p (ctx: {c, p}; NULL: 1e-4/N^4): a drift
 * that more harmonics cure, as the truncation error of the tension series does in the Stokes
 * problem. */
static int resolution_drift_velocity(void *ctx, const vf_shape *s, double rate, vf_shape *ds,
                                     vf_flow_info *info) {
  (void)rate;
  const double *cp = ctx, c = cp ? cp[0] : 1e-4, p = cp ? cp[1] : 4.0;
  *ds = *s;
  const double g = c / pow(s->n_harmonics, p);
  for (int j = 0; j <= s->n_harmonics; ++j) ds->rho[j] = g * s->rho[j], ds->z[j] = g * s->z[j];
  info->max_normal_velocity = g;
  info->tension_midplane = 0;
  return 0;
}

/* Relaxation to the spheroid's own coefficients at rate lambda (ctx[0]), with a floor
 * eps(N) = ctx[1] / N^4 of the truncated series: the rates carry eps(N) in P_1, so that
 * the discrete stationary state moves with N and the rates at 1.5 N differ from those at
 * N by about eps, and max |v.n| at the nodes keeps eps above the rates' own size, as an
 * unresolved velocity does.  ctx[2..] the target coefficients (rho, then z). */
static int floor_velocity(void *ctx, const vf_shape *s, double rate, vf_shape *ds,
                          vf_flow_info *info) {
  (void)rate;
  const double *c = ctx, lambda = c[0], n = s->n_harmonics;
  const double eps = c[1] / (n * n * n * n);
  *ds = *s;
  double m = 0.0;
  for (int j = 0; j <= s->n_harmonics; ++j) {
    const double tr = j <= 8 ? c[2 + j] : 0.0, tz = j <= 8 ? c[11 + j] : 0.0;
    ds->rho[j] = -lambda * (s->rho[j] - tr) + (j == 1 ? eps : 0.0);
    ds->z[j] = -lambda * (s->z[j] - tz);
    m = fmax(m, fmax(fabs(ds->rho[j]), fabs(ds->z[j])));
  }
  info->max_normal_velocity = m + eps;
  info->tension_midplane = 0;
  return 0;
}

typedef struct rows {
  int count;
  double t[64];
} rows;
static int on_row(void *ctx, const vf_history_row *r) {
  rows *c = ctx;
  if (c->count < 64) c->t[c->count] = r->t;
  c->count++;
  return 0;
}

int main(void) {
  vf_shape s, u;
  vf_shape_init(&s, 7, 0);
  for (int j = 0; j <= 7; ++j) s.rho[j] = j ? 1.0 / j : 0, s.z[j] = 0.1 * j;
  double y[64];
  vf_dynamics_pack(&s, y);
  u = s;
  vf_dynamics_unpack(y, &u);
  tap_ok(vf_dynamics_unknowns(&s) == 15 && memcmp(&u, &s, sizeof s) == 0,
         "pack/unpack general (15 unknowns)");
  vf_shape_spheroid(&s, 0.9, 0, 7, NULL);
  tap_ok(vf_dynamics_unknowns(&s) == 8, "symmetric N=7: 8 unknowns");

  /* Displacements of two exact perturbations of a general shape: the dilation
   * dy = y moves R by R itself (normal R.n, tangential R.t), the translation
   * dZ_0 = 1 by e_z (normal n_z); n = (-Z_tau, P_tau)/S as in geometry.h. */
  {
    vf_shape g;
    vf_shape_spheroid(&g, 0.9, 0, 7, NULL);
    g.symmetric = 0;
    g.z[2] = 0.03, g.rho[2] = -0.02, g.z[0] = 0.1;
    const int n = vf_dynamics_unknowns(&g), nodes = 40;
    double yg[64], tz[64] = {0}, tau[40], nd[40], td[40], nt[40], nb[40 * 64], tb[40 * 64];
    vf_dynamics_pack(&g, yg);
    tz[g.n_harmonics] = 1.0; /* P_1..P_N, then Z_0 */
    int st = vf_dynamics_displacement(&g, yg, nodes, tau, nd, td, NULL, NULL);
    if (!st) st = vf_dynamics_displacement(&g, tz, nodes, NULL, nt, NULL, NULL, NULL);
    if (!st) st = vf_dynamics_displacement_basis(&g, nodes, NULL, nb, tb, NULL, NULL);
    double e_dil = 0.0, e_tr = 0.0, e_basis = 0.0;
    for (int i = 0; i < nodes && !st; ++i) {
      double p, z, pt, zt;
      st = vf_shape_point(&g, tau[i], &p, &z, &pt, &zt);
      const double S = hypot(pt, zt);
      e_dil = fmax(e_dil, fabs(nd[i] - (-p * zt + z * pt) / S));
      e_dil = fmax(e_dil, fabs(td[i] - (p * pt + z * zt) / S));
      e_tr = fmax(e_tr, fabs(nt[i] - pt / S));
      e_basis = fmax(e_basis, fabs(nb[(size_t)i * n + g.n_harmonics] - pt / S));
      e_basis = fmax(e_basis, fabs(tb[(size_t)i * n + g.n_harmonics] - zt / S));
    }
    tap_ok(st == VF_OK && e_dil < 1e-13 && e_tr < 1e-13 && e_basis < 1e-13,
           "displacements: dilation R.n, R.t to %.1e, translation n_z to %.1e, basis column Z_0 "
           "(n_z, t_z) to %.1e",
           e_dil, e_tr, e_basis);
  }

  for (int m = 0; m < 3; ++m) {
    vf_shape a;
    vf_shape_spheroid(&a, 0.9, 0, 5, NULL);
    a.rho[3] = 0.02;
    const vf_shape a0 = a;
    vf_dynamics_options o;
    vf_dynamics_options_default(&o);
    o.stepper.method = (vf_method)m;
    o.stepper.rtol = o.stepper.atol = 1e-9;
    o.drift_tol = 1e9; /* the model does not conserve area */
    rows r = {0};
    double t = 0;
    vf_dynamics_report rep;
    int st = vf_dynamics_run(relax_velocity, NULL, &a, 0.0, &t, 0.5, 0.1, &o, on_row, &r, &rep);
    double err = 0;
    for (int j = 1; j <= 5; j += 2) {
      const double k = (double)j * j * j, pr = j == 1 ? 0.5 : 0.0;
      err = fmax(err, fabs(a.rho[j] - (pr + (a0.rho[j] - pr) * exp(-k * 0.5))));
      err = fmax(err, fabs(a.z[j] - (pr + (a0.z[j] - pr) * exp(-k * 0.5))));
    }
    tap_ok(st == VF_OK && t == 0.5 && r.count == 5 && fabs(r.t[2] - 0.3) < 1e-12 && err < 1e-7,
           "%s run: %d outputs, t=%g, coefficient error %.2e", vf_stepper_method_name((vf_method)m),
           r.count, t, err);
  }
  {
    vf_shape a;
    vf_shape_spheroid(&a, 0.9, 0, 5, NULL);
    vf_dynamics_options o;
    vf_dynamics_options_default(&o);
    o.drift_tol = 1e9;
    double t = 0;
    vf_dynamics_report rep;
    int st =
        vf_dynamics_relax(relax_velocity, NULL, &a, 0.0, &t, 1e-8, 100, 1.0, &o, NULL, NULL, &rep);
    tap_ok(st == VF_OK && rep.max_normal_velocity <= 1e-8 && fabs(a.rho[1] - 0.5) < 1e-8,
           "relax stops when max|v.n| <= 1e-8 (t=%g, |v.n|=%.2e)", t, rep.max_normal_velocity);
    vf_shape_spheroid(&a, 0.9, 0, 5, NULL);
    t = 0;
    st =
        vf_dynamics_relax(relax_velocity, NULL, &a, 0.0, &t, 1e-30, 2.0, 1.0, &o, NULL, NULL, &rep);
    tap_ok(st == VF_ENOCONV && t == 2.0, "relax that cannot reach its tolerance says so at t_max");
  }
  {
    /* relax's floor rule: where max |v.n| stops falling, N is raised only if the rates at
     * 1.5 N disagree.  A floor eps(N) = 1e-2/N^4 above vn_tol = 1e-7 (N = 8: 2.4e-6) raises
     * N by half until it is below (8, 12, 18); a slow mode (lambda = 0.02, resolved: eps = 0)
     * relaxes at its N without a raise. */
    vf_shape a;
    vf_shape_spheroid(&a, 0.9, 0, 8, NULL);
    double c[20] = {2.0, 1e-2};
    for (int j = 0; j <= 8; ++j) c[2 + j] = a.rho[j], c[11 + j] = a.z[j];
    a.rho[1] += 1e-2;
    vf_dynamics_options o;
    vf_dynamics_options_default(&o);
    o.drift_tol = 1e9;
    o.tail_tol = 1.0; /* the tail rule on, but never moving N here */
    double t = 0;
    vf_dynamics_report rep;
    int st =
        vf_dynamics_relax(floor_velocity, c, &a, 0.0, &t, 1e-7, 200, 0.5, &o, NULL, NULL, &rep);
    tap_ok(st == VF_OK && a.n_harmonics == 18 && rep.floor_raises == 2 &&
               rep.max_normal_velocity <= 1e-7,
           "relax: a truncation floor raises N by half (%d raises, N = %d, max |v.n| %.2e)",
           rep.floor_raises, a.n_harmonics, rep.max_normal_velocity);
    vf_shape_spheroid(&a, 0.9, 0, 8, NULL);
    a.rho[1] += 1e-2;
    c[0] = 0.02, c[1] = 0.0;
    t = 0;
    st = vf_dynamics_relax(floor_velocity, c, &a, 0.0, &t, 2e-5, 1000, 0.5, &o, NULL, NULL, &rep);
    tap_ok(st == VF_OK && a.n_harmonics == 8 && rep.floor_raises == 0 && t > 100 && t < 130,
           "relax: a slow mode (decay 0.02) is no floor: N stays %d, %d raises, done at t = %.1f",
           a.n_harmonics, rep.floor_raises, t);
  }
  {
    vf_shape a;
    vf_shape_spheroid(&a, 0.9, 0, 5, NULL);
    vf_dynamics_options o;
    vf_dynamics_options_default(&o);
    o.stepper.h_max = 1e-5;
    double t = 0;
    vf_dynamics_report rep;
    int st = vf_dynamics_run(grow_velocity, NULL, &a, 0.0, &t, 1.0, 0.0, &o, NULL, NULL, &rep);
    /* area ~ exp(2e-3 t): drift 1e-7 is reached at t ~ 5e-5 */
    tap_ok(st == VF_EDRIFT && t > 3e-5 && t < 6e-5 && rep.area_drift <= 1e-7 &&
               rep.volume_drift <= 1e-7,
           "drift above 1e-7 stops the run at t=%.3g, last good state kept (drift %.2e, %.2e)", t,
           rep.area_drift, rep.volume_drift);
  }
  {
    /* Resolution follows the shape: the model damps harmonic j like exp(-j^3 t), so
     * the tail vanishes and N is lowered; the low harmonics stay exact. */
    vf_shape a;
    vf_shape_spheroid(&a, 0.9, 0, 40, NULL);
    for (int j = 3; j <= 40; j += 2) a.rho[j] = 1e-3 / j;
    const double r1 = a.rho[1], r3 = a.rho[3];
    vf_dynamics_options o;
    vf_dynamics_options_default(&o);
    o.drift_tol = 1e9;
    o.tail_tol = 1e-9;
    o.min_harmonics = 8;
    double t = 0;
    vf_dynamics_report rep;
    int st = vf_dynamics_run(relax_velocity, NULL, &a, 0.0, &t, 0.2, 0.02, &o, NULL, NULL, &rep);
    const double want3 = r3 * exp(-27 * 0.2), want1 = 0.5 + (r1 - 0.5) * exp(-0.2);
    tap_ok(st == VF_OK && a.n_harmonics < 40 && rep.resolution_changes > 0 &&
               fabs(a.rho[3] - want3) < 1e-9 && fabs(a.rho[1] - want1) < 1e-9,
           "N lowered from 40 to %d in %d changes as the tail decays; low harmonics exact",
           a.n_harmonics, rep.resolution_changes);
  }
  {
    /* The drift budget (half of drift_tol over the run): at N = 8 the volume drifts at
     * 3e-4/8^4 = 7.3e-8 per unit time, 1.5e-7 by t = 2, a failure with N fixed; with the
     * resolution rule on, the first interval overspends its budget (2.5e-8 per unit
     * time) and is done again at N = 10, then 13 (3e-4/13^4 = 1.1e-8). */
    vf_dynamics_options o;
    vf_dynamics_options_default(&o);
    o.tail_tol = 0.0; /* N fixed */
    vf_shape a;
    vf_shape_spheroid(&a, 0.9, 0, 8, NULL);
    double t = 0;
    vf_dynamics_report rep;
    int st = vf_dynamics_run(resolution_drift_velocity, NULL, &a, 0.0, &t, 2.0, 0.25, &o, NULL,
                             NULL, &rep);
    tap_ok(st == VF_EDRIFT && a.n_harmonics == 8,
           "N fixed at 8: the run stops on the drift (%s, t = %.2f)", vf_status_string(st), t);
    vf_shape_spheroid(&a, 0.9, 0, 8, NULL);
    o.tail_tol = 1e-3; /* the coefficient tail alone would not move N */
    o.min_harmonics = 8;
    t = 0;
    st = vf_dynamics_run(resolution_drift_velocity, NULL, &a, 0.0, &t, 2.0, 0.25, &o, NULL, NULL,
                         &rep);
    const double want = 3e-4 / pow(a.n_harmonics, 4); /* the drift rate at the final N */
    tap_ok(st == VF_OK && t == 2.0 && rep.drift_refinements == 2 && a.n_harmonics == 13 &&
               rep.volume_drift < 0.5e-7 && rep.volume_drift > 2.0 * want * 0.5,
           "drift budget: N raised to %d in %d redone intervals, volume drift %.2e at t = 2",
           a.n_harmonics, rep.drift_refinements, rep.volume_drift);
  }
  {
    /* A run without outputs between its ends (every = 0): the budget is checked at
     * checkpoints of a sixteenth of the run, so the same drift is caught before the end
     * (it used to stop the run on the drift at t = 1.4); and a step whose drift passes
     * drift_tol within an interval (5.6/N^8: 3.3e-7 per unit time at N = 8) does that
     * interval again at more harmonics instead of stopping: N = 10, then 13. */
    double steep[2] = {5.6, 8.0};
    vf_dynamics_options o;
    vf_dynamics_options_default(&o);
    o.tail_tol = 1e-3;
    o.min_harmonics = 8;
    vf_shape a;
    vf_shape_spheroid(&a, 0.9, 0, 8, NULL);
    double t = 0;
    vf_dynamics_report rep;
    rows r = {0};
    int st = vf_dynamics_run(resolution_drift_velocity, NULL, &a, 0.0, &t, 2.0, 0.0, &o, on_row, &r,
                             &rep);
    tap_ok(st == VF_OK && t == 2.0 && rep.drift_refinements >= 1 && a.n_harmonics > 8 &&
               rep.volume_drift < 0.5e-7 && r.count == 1 && r.t[0] == 2.0,
           "every = 0: the budget acts at checkpoints, N raised to %d (%d redone), volume drift "
           "%.2e, one row, at t = 2 (%d)",
           a.n_harmonics, rep.drift_refinements, rep.volume_drift, r.count);
    vf_shape_spheroid(&a, 0.9, 0, 8, NULL);
    t = 0;
    st = vf_dynamics_run(resolution_drift_velocity, steep, &a, 0.0, &t, 2.0, 0.25, &o, NULL, NULL,
                         &rep);
    tap_ok(st == VF_OK && t == 2.0 && a.n_harmonics == 13 && rep.drift_refinements == 2 &&
               rep.volume_drift < 0.5e-7,
           "a drift past drift_tol within an interval: done again, N raised to %d (%d redone), "
           "volume drift %.2e at t = 2",
           a.n_harmonics, rep.drift_refinements, rep.volume_drift);
    o.tail_tol = 0.0; /* with N fixed it still stops, keeping the last good state */
    vf_shape_spheroid(&a, 0.9, 0, 8, NULL);
    t = 0;
    st = vf_dynamics_run(resolution_drift_velocity, steep, &a, 0.0, &t, 2.0, 0.25, &o, NULL, NULL,
                         &rep);
    tap_ok(st == VF_EDRIFT && t < 0.25 && a.n_harmonics == 8,
           "  with N fixed the run stops on the drift (%s at t = %.3f)", vf_status_string(st), t);
  }
  /* Area, volume and their first variations (vf_dynamics_invariants): the spheroid of
   * volume-equivalent radius 1 has V = 4 pi / 3 and, at reduced volume v, A = 4 pi
   * v^(-2/3) exactly; the gradients against central differences of A and V on a
   * perturbed shape; the grid kept between calls (vf_dynamics_invariants_kept) gives
   * the same numbers to the bit, also after a change of N rebuilds it. */
  {
    vf_shape sp;
    vf_shape_spheroid(&sp, 0.7, 0, 9, NULL);
    double A, V;
    int st = vf_dynamics_invariants(&sp, 0, &A, &V, NULL, NULL, NULL, NULL);
    const double A0 = 4.0 * M_PI * pow(0.7, -2.0 / 3.0), V0 = 4.0 * M_PI / 3.0;
    tap_ok(st == VF_OK && fabs(A / A0 - 1.0) < 1e-12 && fabs(V / V0 - 1.0) < 1e-12,
           "spheroid v = 0.7: area %.15g (closed form %.15g), volume %.15g (%.15g)", A, A0, V, V0);
    sp.rho[3] += 0.02;
    sp.z[5] -= 0.015;
    const int nu = vf_dynamics_unknowns(&sp);
    double gA[64], gV[64], gM[64], kA[64], kV[64], kM[64], M, kAa, kVa, kMa;
    vf_dynamics_invariants_work w;
    vf_dynamics_invariants_work_alloc(&w);
    int same = 1;
    for (int pass = 0; pass < 3 && same; ++pass) {
      if (pass == 2) vf_shape_resample(&sp, 15); /* a new node count: rebuilt */
      const int m = vf_dynamics_unknowns(&sp);
      st = vf_dynamics_invariants(&sp, 0, &A, &V, &M, gA, gV, gM);
      if (!st) st = vf_dynamics_invariants_kept(&w, &sp, &kAa, &kVa, &kMa, kA, kV, kM);
      same = !st && A == kAa && V == kVa && M == kMa && !memcmp(gA, kA, m * sizeof *gA) &&
             !memcmp(gV, kV, m * sizeof *gV) && !memcmp(gM, kM, m * sizeof *gM);
    }
    vf_dynamics_invariants_work_free(&w);
    tap_ok(same, "the kept grid: the same area, volume, moment and gradients to the bit, also "
                 "after N = 9 -> 15");
    vf_shape_resample(&sp, 9);
    double y[64], e = 0.0, scale = 0.0;
    vf_dynamics_pack(&sp, y);
    vf_dynamics_invariants(&sp, 0, NULL, NULL, NULL, gA, gV, NULL);
    for (int k = 0; k < nu; ++k) {
      const double h = 1e-5, keep = y[k];
      double Ap, Vp, Am, Vm;
      vf_shape q = sp;
      y[k] = keep + h;
      vf_dynamics_unpack(y, &q);
      vf_dynamics_invariants(&q, 0, &Ap, &Vp, NULL, NULL, NULL, NULL);
      y[k] = keep - h;
      vf_dynamics_unpack(y, &q);
      vf_dynamics_invariants(&q, 0, &Am, &Vm, NULL, NULL, NULL, NULL);
      y[k] = keep;
      e = fmax(e, fmax(fabs((Ap - Am) / (2 * h) - gA[k]), fabs((Vp - Vm) / (2 * h) - gV[k])));
      scale = fmax(scale, fmax(fabs(gA[k]), fabs(gV[k])));
    }
    tap_ok(e < 1e-8 * scale, "dA, dV against central differences: %.1e of %.3g (%d unknowns)", e,
           scale, nu);
  }
  return tap_done();
}
