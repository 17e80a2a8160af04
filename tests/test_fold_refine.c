/* The fold converged in the resolution (fold.h) as library API: the v = 0.3 prolate at
 * N = 48 with the gauge graded 0.8 (the scene of tests/test_fold.sh and the tour),
 * continued to its fold, then vf_fold_refine.  The ladder to tol 1e-4 (48, 72, 108)
 * against the fold at 1.5 N of its last rung and against the converged 0.3337946693
 * (docs/validation.md); its rung 0 against the located fold; the same ladder through the
 * workbench's `fold` when the build's vesiflow is there; the stops at max_harmonics, on
 * the cancel flag and for a harmonics above the limit. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* the converged fold of the v = 0.3 prolate (docs/validation.md, Folds) */
#define RATE_C 0.3337946693

typedef struct branch_record {
  vf_shape fold, before; /* the located fold and a point short of it */
  double fold_rate, before_rate;
  int have_fold;
} branch_record;

static int on_point(void *ctx, const vf_stationary_point *p) {
  branch_record *r = ctx;
  if (p->is_fold) {
    r->fold = *p->shape;
    r->fold_rate = p->rate;
    r->have_fold = 1;
  } else if (!r->have_fold) {
    r->before = *p->shape;
    r->before_rate = p->rate;
  }
  return VF_OK;
}

typedef struct ladder_ctx {
  int regauges, rungs, cancel_after;
  volatile int cancel;
} ladder_ctx;

static int on_regauge(void *ctx, vf_shape *shape) {
  ladder_ctx *c = ctx;
  (void)shape;
  c->regauges++;
  return VF_OK;
}

static int on_rung(void *ctx, const vf_fold_rung *rung, const vf_shape *shape) {
  ladder_ctx *c = ctx;
  c->rungs++;
  if (c->cancel_after > 0 && c->rungs >= c->cancel_after) c->cancel = 1;
  return shape->n_harmonics == rung->n_harmonics ? VF_OK : VF_EINVAL;
}

/* rate_c of the workbench's `fold tol=1e-4` on the same scene, or NAN without the
 * program (a build of the library alone) */
static double workbench_rate_c(void) {
  const char *dir = getenv("top_builddir");
  char cmd[1024];
  snprintf(cmd, sizeof cmd,
           "'%s/vesiflow' -n -q -e 'equilibrium v=0.3; resample N=48; set grading 0.8; "
           "continue rate 2 ds=0.5 folds=1 fixed; fold tol=1e-4' 2>/dev/null",
           dir ? dir : ".");
  FILE *f = popen(cmd, "r");
  if (!f) return NAN;
  char line[512];
  double rate = NAN;
  while (fgets(line, sizeof line, f))
    if (sscanf(line, "rate_c = %lf +-", &rate) == 1) break;
  while (fgets(line, sizeof line, f)) continue;
  return pclose(f) == 0 ? rate : NAN;
}

int main(void) {
  gsl_set_error_handler_off();
  vf_equilibrium eq;
  int st = vf_equilibrium_solve(0.3, VF_BRANCH_PROLATE, NULL, NULL, &eq);
  vf_shape s = eq.shape;
  if (!st) st = vf_shape_resample(&s, 48);
  vf_flow flow;
  vf_flow_alloc(&flow, 0);
  vf_gauge_profile_graded(&flow.gauge, 0.8);
  if (!st) st = vf_shape_reparametrise_profile(&s, &flow.gauge);
  vf_stationary_branch_options bo;
  vf_stationary_branch_options_default(&bo);
  bo.stationary.jacobian = vf_flow_jacobian;
  bo.stationary.area = eq.area;
  bo.stationary.volume = eq.volume;
  bo.continuation.ds = 0.5;
  bo.continuation.ds_max = 10.0;
  bo.continuation.lambda_end = 2.0;
  bo.continuation.stop_after_folds = 1;
  bo.continuation.fold_tol = 1e-9;
  bo.continuation.plain_chord = 1;
  if (!st) st = vf_stationary_solve(vf_flow_velocity, &flow, &s, 0.0, &bo.stationary, NULL);
  static branch_record rec;
  double rate = 0.0;
  vf_continuation_report crep;
  if (!st)
    st = vf_stationary_continue(vf_flow_velocity, &flow, &s, &rate, &bo, on_point, &rec, &crep);
  tap_ok(st == VF_OK && rec.have_fold && rec.fold_rate > 0.33 && rec.fold_rate < 0.34,
         "v = 0.3, N = 48: the branch's fold located at rate %.10f", rec.fold_rate);
  if (!rec.have_fold) return tap_done();

  /* the ladder to 1e-4 */
  vf_fold_refine_options o;
  vf_fold_refine_options_default(&o);
  o.stationary = bo.stationary;
  o.tol = 1e-4;
  o.regauge = on_regauge;
  o.rung = on_rung;
  ladder_ctx c = {0, 0, 0, 0};
  o.ctx = &c;
  static vf_fold_refine_report rep;
  vf_shape fold = rec.fold;
  double rate_c = rec.fold_rate;
  st = vf_fold_refine(vf_flow_velocity, &flow, &fold, &rate_c, &o, &rep);
  int ladder = rep.n_rungs >= 3 && rep.rungs[0].n_harmonics == 48;
  for (int k = 1; k < rep.n_rungs && k < VF_FOLD_RUNGS_MAX; ++k)
    ladder = ladder && rep.rungs[k].n_harmonics == (3 * rep.rungs[k - 1].n_harmonics + 1) / 2;
  tap_ok(st == VF_OK && ladder && c.rungs == rep.n_rungs && c.regauges == rep.n_rungs,
         "tol 1e-4: %d rungs, N = 48, 72, ... %d, each raised by half; a regauge and a "
         "callback at each",
         rep.n_rungs, rep.fold.n_harmonics);
  tap_ok(fabs(rep.rungs[0].rate - rec.fold_rate) <= 1e-9 * rec.fold_rate,
         "rung 0, the fold solved for at the branch's N = 48: %.10f, the located %.10f",
         rep.rungs[0].rate, rec.fold_rate);
  tap_ok(st == VF_OK && rate_c == rep.fold.rate && fold.n_harmonics == rep.fold.n_harmonics &&
             rep.change <= 1e-4 && rep.n_rungs >= 2 &&
             rep.compare.n_harmonics == rep.rungs[rep.n_rungs - 2].n_harmonics &&
             rep.rate_error == fabs(rep.compare.rate - rep.fold.rate),
         "rate_c = %.10f +- %.2g at N = %d (from N = %d: change %.2g), the fold in shape and rate",
         rep.fold.rate, rep.rate_error, rep.fold.n_harmonics, rep.compare.n_harmonics, rep.change);
  tap_ok(fabs(rep.fold.rate - RATE_C) <= 1e-4 * RATE_C, "within 1e-4 of the converged %.10f (%.2g)",
         RATE_C, fabs(rep.fold.rate - RATE_C) / RATE_C);

  /* one rung at the ladder's last N: the fold again, and its error estimate from the fold
   * at 1.5 N, a finer rung, within the ladder's tolerance */
  vf_fold_refine_options o1 = o;
  o1.harmonics = rep.fold.n_harmonics;
  o1.before = &rec.before;
  o1.before_rate = rec.before_rate;
  static vf_fold_refine_report rep1;
  vf_shape fold1 = fold;
  double rate1 = rate_c;
  st = vf_fold_refine(vf_flow_velocity, &flow, &fold1, &rate1, &o1, &rep1);
  tap_ok(st == VF_OK && rep1.n_rungs == 1 && rep1.estimate_status == VF_OK &&
             fabs(rate1 - rate_c) <= 1e-9 * rate_c &&
             rep1.compare.n_harmonics == (3 * o1.harmonics + 1) / 2 &&
             rep1.rate_error <= 1e-4 * rate_c,
         "harmonics = %d: rate_c = %.10f again, the fold at N = %d %.10f within 1e-4 (%.2g)",
         o1.harmonics, rate1, rep1.compare.n_harmonics, rep1.compare.rate,
         rep1.rate_error / rate_c);

  /* the workbench's fold: the same ladder, the same numbers */
  const double wb = workbench_rate_c();
  if (isfinite(wb))
    tap_ok(fabs(wb - rep.fold.rate) <= 1e-8 * rep.fold.rate,
           "the workbench's fold tol=1e-4 on the same scene: rate_c = %.10f (here %.10f)", wb,
           rep.fold.rate);
  else
    printf("ok %d # SKIP no vesiflow program to compare with\n", ++tap_count);

  /* the stops: max_harmonics 80 (48, 64 = 0.8 nmax, 80, still changing by 3e-4 > 1e-8),
   * the cancel flag after rung 1, a harmonics above max_harmonics */
  vf_fold_refine_options o2 = o;
  o2.tol = 1e-8;
  o2.max_harmonics = 80;
  c = (ladder_ctx){0, 0, 0, 0};
  vf_shape fold2 = rec.fold;
  double rate2 = rec.fold_rate;
  st = vf_fold_refine(vf_flow_velocity, &flow, &fold2, &rate2, &o2, &rep);
  tap_ok(st == VF_ERESOLUTION && !rep.raise_blocked && rep.n_rungs == 3 &&
             rep.rungs[1].n_harmonics == 64 && rep.fold.n_harmonics == 80 &&
             rep.shape.n_harmonics == 80 && fold2.n_harmonics == 48 && rate2 == rec.fold_rate &&
             rep.change > 1e-8,
         "max_harmonics 80: VF_ERESOLUTION after N = 48, %d, %d (change %.2g), the shape "
         "unchanged, the last fold in the report",
         rep.rungs[1].n_harmonics, rep.fold.n_harmonics, rep.change);
  vf_shape fold3 = rep.shape;
  double rate3 = rep.fold.rate;
  o2.max_harmonics = 60;
  st = vf_fold_refine(vf_flow_velocity, &flow, &fold3, &rate3, &o2, &rep);
  tap_ok(st == VF_ERESOLUTION && rep.raise_blocked && rep.n_rungs == 0,
         "max_harmonics 60 from N = 80: VF_ERESOLUTION, no raise by a quarter, nothing solved");
  o2.max_harmonics = 0;
  o2.stationary.newton.cancel = &c.cancel;
  c = (ladder_ctx){0, 0, 2, 0};
  fold2 = rec.fold;
  rate2 = rec.fold_rate;
  st = vf_fold_refine(vf_flow_velocity, &flow, &fold2, &rate2, &o2, &rep);
  tap_ok(st == VF_ECANCELLED && rep.n_rungs == 2 && rep.failed_harmonics == 0,
         "cancelled after rung 1: VF_ECANCELLED between rungs, %d rungs solved", rep.n_rungs);
  o2.stationary.newton.cancel = NULL;
  o2.harmonics = 100;
  o2.max_harmonics = 80;
  st = vf_fold_refine(vf_flow_velocity, &flow, &fold2, &rate2, &o2, &rep);
  tap_ok(st == VF_ERANGE && rep.n_rungs == 0, "harmonics 100 above max_harmonics 80: VF_ERANGE");

  /* the branch's largest rate: the parabola's vertex between the points around it */
  const vf_fold_branch_point pts[5] = {
      {0.30, 10.0, 48}, {0.32, 11.0, 48}, {0.33, 12.0, 48}, {0.32, 13.0, 48}, {0.31, 14.0, 72}};
  double rmax = 0.0, lmax = 0.0;
  int kind = -1;
  st = vf_fold_branch_maximum(pts, 5, 48, &rmax, &lmax, &kind);
  tap_ok(st == VF_OK && kind == 2 && fabs(lmax - 12.0) < 1e-12 && fabs(rmax - 0.33) < 1e-12,
         "branch maximum: the vertex at L = %.6g, rate %.6g", lmax, rmax);
  st = vf_fold_branch_maximum(pts, 5, 72, &rmax, &lmax, &kind);
  tap_ok(st == VF_OK && kind == 1 && lmax == 14.0, "the one point at N = 72 is its maximum");
  st = vf_fold_branch_maximum(pts, 5, 96, &rmax, &lmax, &kind);
  tap_ok(st == VF_OK && kind == 0, "no point at N = 96: none");
  vf_flow_free(&flow);
  return tap_done();
}
