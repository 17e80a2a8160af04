/* vesiflow workbench: fold, the located fold of the last branch converged in N by the
 * core's ladder (vf_fold_refine, fold.h) or solved for again at a given N, with its error
 * estimate. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"
#include "diagnostics.h"
#include "physics.h"
#include "physics_commands.h"
#include "scene.h"
#include "session.h"

/* What the ladder calls back between its rungs. */
typedef struct fold_ctx {
  vf_session *s;
  vf_physics *p;
  const vf_scene *scene;
  neck_follow nf;
  double u;
} fold_ctx;

/* Each rung's shape, resampled, carried to the gauge the scene follows along a branch:
 * the profile chosen by the program (set grading auto), or the neck term placed on the
 * shape's neck (set neck auto); the providers keep that gauge. */
static int fold_regauge(void *ctx, vf_shape *shape) {
  fold_ctx *c = ctx;
  if (c->scene->gauge_auto) return follow_gauge(&c->nf, shape);
  return follow_neck(&c->nf, shape);
}

/* A rung solved: its line, and the gauge of its fold (fold keep, fit fold lengths). */
static int fold_rung(void *ctx, const vf_fold_rung *r, const vf_shape *shape) {
  (void)shape;
  fold_ctx *c = ctx;
  vf_session *s = c->s;
  const double u = c->u;
  const int digits = c->scene->digits;
  char b1[32], b2[32], b3[32];
  fprintf(s->out,
          "fold at N=%d: rate_c = %s, L_c = %s, R_c = %s, max |v.n| = %.2g (%d fixed-length "
          "solves, %d fold iterations)\n",
          r->n_harmonics, fmt_num(digits, r->rate * u * u * u, b1),
          fmt_num(digits, r->half_length / u, b2), fmt_num(digits, r->central_radius / u, b3),
          r->max_normal_velocity * u * u, r->length_steps, r->fold_iterations);
  fflush(s->out);
  c->p->fold_gauge = c->p->flow.gauge;
  return VF_OK;
}

/* The ladder's failure in words: CMD_ERROR for a limit (nmax), CMD_NUMERIC for a fold
 * that was not solved. */
static int fold_failure(vf_session *s, const vf_fold_refine_report *rep, int st, int target,
                        int nmax) {
  const int N = rep->fold.n_harmonics;
  if (rep->failed_harmonics > 0)
    return cli_numeric(s, st, "not solved at N=%d (the fold at N=%d is kept)",
                       rep->failed_harmonics, N);
  if (st == VF_ERANGE && target > 0)
    return cli_error(s, "N=%d is above nmax = %d (set nmax)", target, nmax);
  if (st == VF_ERESOLUTION && rep->raise_blocked && rep->n_rungs <= 1) /* no two resolutions */
    return cli_error(s, "N=%d cannot be raised by a quarter within nmax = %d (set nmax)", N, nmax);
  if (st == VF_ERESOLUTION && rep->raise_blocked)
    return cli_error(s,
                     "rate_c changed by %.2g (relative) between N=%d and %d, and N "
                     "cannot be raised by a quarter within nmax = %d (set nmax); the fold "
                     "at N=%d is kept",
                     rep->change, rep->compare.n_harmonics, N, nmax, N);
  if (st == VF_ERESOLUTION)
    return cli_error(s,
                     "N reached nmax = %d with rate_c still changing by %.2g (relative) "
                     "between N=%d and %d (set nmax)",
                     nmax, rep->change, rep->compare.n_harmonics, N);
  if (st == VF_ECANCELLED) return cli_numeric(s, st, "interrupted at N=%d", N);
  return cli_numeric(s, st, "not solved (the fold at N=%d is kept)", N);
}

/* The largest rate among the branch points at the fold's N (vf_fold_branch_maximum):
 * its kind, 0 without one. */
static int branch_rate_maximum(const vf_physics *p, double *rate, double *L) {
  if (p->n_branch == 0) return 0;
  vf_fold_branch_point *bp = malloc((size_t)p->n_branch * sizeof *bp);
  if (!bp) return 0;
  for (int i = 0; i < p->n_branch; ++i) {
    bp[i].rate = p->branch[i].rate;
    bp[i].half_length = p->branch[i].L;
    bp[i].n_harmonics = p->branch[i].harmonics;
  }
  int kind = 0;
  if (vf_fold_branch_maximum(bp, p->n_branch, p->fold_harmonics, rate, L, &kind) != VF_OK) kind = 0;
  free(bp);
  return kind;
}

/* The ladder (or the one rung at N=K) on the session's provider, with the continuation
 * settings of the branch for the error estimate's second try from the point before the
 * fold; its callbacks get `c`. */
static void fold_options(const vf_scene *scene, vf_physics *p, int target, double tol, int nmax,
                         fold_ctx *c, vf_fold_refine_options *o) {
  vf_stationary_branch_options bo;
  branch_options(0.25 * p->fold_ds, p->fold_area, p->fold_volume, INFINITY, 1, &bo);
  bo.continuation.ds_max = 20 * p->fold_ds;
  vf_fold_refine_options_default(o);
  o->stationary = bo.stationary;
  o->continuation = bo.continuation;
  o->continuation.max_points = 200;
  o->tol = tol;
  o->harmonics = target;
  o->max_harmonics = nmax;
  o->before = &p->before_fold;
  o->before_rate = p->before_fold_rate;
  if (scene->gauge_auto || (scene->gauge_neck_auto && scene->gauge.neck_density > 1.0))
    o->regauge = fold_regauge;
  o->rung = fold_rung;
  o->ctx = c;
}

/* The largest rung's Jacobian and bordered systems, checked before the first rung. */
static int check_fold_memory(vf_session *s, const vf_physics *p, const vf_fold_refine_options *o,
                             int target) {
  const int big = vf_fold_refine_max_harmonics(o, p->fold_shape.n_harmonics);
  const int sym = p->fold_shape.symmetric;
  char what[128];
  snprintf(what, sizeof what, "N=%d (%s, %s subspace)", big,
           target > 0 ? "the fold at 1.5 N of the error estimate" : "the ladder's last rung, nmax",
           sym ? "symmetric" : "general");
  return physics_memory_check_bytes(s, vf_memory_estimate(big, sym), what,
                                    target > 0 ? "lower N=K or raise the limit"
                                               : "lower nmax (set nmax) or raise the limit");
}

/* The fold with its error estimate, the differences from the fold at the comparison's N;
 * without an estimate the values alone, and the command fails. */
static int report_fold(vf_session *s, const vf_scene *scene, const vf_physics *p,
                       const vf_fold_refine_report *rep, double u) {
  char b1[32], b2[32], b3[32], e1[32], e2[32], e3[32];
  const int N = p->fold_harmonics;
  if (rep->estimate_status) {
    fprintf(s->out, "rate_c = %s\nL_c = %s\nR_c = %s\n",
            fmt_num(scene->digits, p->fold_rate * u * u * u, b1),
            fmt_num(scene->digits, p->fold_L / u, b2), fmt_num(scene->digits, p->fold_R / u, b3));
    return cli_numeric(s, rep->estimate_status,
                       "fold at N=%d: no error estimate (the fold at N=%d failed)", N,
                       rep->compare.n_harmonics);
  }
  const vf_fold_rung *q = &rep->compare;
  fprintf(
      s->out, "rate_c = %s +- %s\nL_c = %s +- %s\nR_c = %s +- %s\n",
      fmt_num(scene->digits, p->fold_rate * u * u * u, b1),
      fmt_num(scene->digits, rep->rate_error * u * u * u, e1),
      fmt_num(scene->digits, p->fold_L / u, b2), fmt_num(scene->digits, rep->length_error / u, e2),
      fmt_num(scene->digits, p->fold_R / u, b3), fmt_num(scene->digits, rep->radius_error / u, e3));
  fprintf(s->out, "  (N=%d; the errors are the differences from the fold at N=%d)\n", N,
          q->n_harmonics);
  fprintf(s->out, "  at N=%d: rate_c = %s, L_c = %s, R_c = %s\n", q->n_harmonics,
          fmt_num(scene->digits, q->rate * u * u * u, b1),
          fmt_num(scene->digits, q->half_length / u, b2),
          fmt_num(scene->digits, q->central_radius / u, b3));
  return CMD_OK;
}

/* The fold is located where the tangent's rate component vanishes, which depends on
 * the Jacobian; next to a fold the smallest singular value of G_y is ~1e-8 of its
 * norm, and at v = 0.4 the analytic Jacobian is off by more than that (docs/method.md): say so
 * when branch points lie above the located fold by more than its error estimate. */
static void report_branch_above_fold(vf_session *s, const vf_scene *scene, const vf_physics *p,
                                     const vf_fold_refine_report *rep, double u) {
  char b1[32], b2[32];
  double rmax = NAN, Lmax = NAN;
  const int how = branch_rate_maximum(p, &rmax, &Lmax);
  const double excess = rmax - p->fold_rate;
  if (!how || !(excess > fmax(rep->rate_error, 1e-9 * p->fold_rate))) return;
  if (how == 2)
    fprintf(s->out,
            "  but the branch points rise above it: largest rate %s at L = %s (the parabola "
            "through the three highest points at N=%d), %.3g above rate_c; the located fold "
            "is biased\n",
            fmt_num(scene->digits, rmax * u * u * u, b1), fmt_num(scene->digits, Lmax / u, b2),
            p->fold_harmonics, excess * u * u * u);
  else
    fprintf(s->out,
            "  but the branch point at L = %s lies %.3g above it and is the highest so far: "
            "the located fold is biased (continue ... beyond=W for the points past it)\n",
            fmt_num(scene->digits, Lmax / u, b2), excess * u * u * u);
}

/* fold keep: the fold becomes the scene's state, in its own gauge. */
static void keep_fold(vf_session *s, vf_scene *scene, const vf_physics *p, double u) {
  char b1[32];
  scene->shape = p->fold_shape;
  scene->rate = p->fold_rate;
  scene->stationary_rate = p->fold_rate;
  if (scene->gauge_auto)
    scene->gauge = p->fold_gauge;
  else if (scene->gauge.neck_density > 1.0)
    scene->gauge.neck_position = p->fold_gauge.neck_position;
  fprintf(s->out, "fold: the scene is the fold at N=%d, rate=%s\n", p->fold_harmonics,
          fmt_num(scene->digits, p->fold_rate * u * u * u, b1));
}

int cmd_fold(vf_session *s, vf_scene *scene, vf_args *a) {
  vf_physics *p = physics_for(s, scene);
  if (!p) return cli_error(s, "out of memory");
  int target = 0;
  double tol = 0.0;
  const int keep = arg_flag(s, a, "keep");
  if (arg_int_range(s, a, "N", 4, VF_MAX_HARMONICS, "harmonics of the fold", &target) < 0 ||
      arg_double_range(s, a, "tol", 0.0, 1, 1e-2, 0, "relative change of rate_c", &tol) < 0 ||
      arg_finish(s, a) < 0)
    return CMD_ERROR;
  if (target > 0 && tol > 0.0) return cli_error(s, "give N=K or tol=T, not both");
  if (!p->have_fold) return cli_error(s, "no fold on the last branch (use continue rate TO)");
  /* by default the fold is converged in N to the scene's tolerance, upwards from the
   * branch's N: that N meets only 10 tol in the coefficient tail, too coarse for a
   * check below it to confirm the fold (docs/performance.md) */
  if (target == 0 && tol == 0.0) tol = scene->tol < 1e-2 ? scene->tol : 1e-2;
  double u;
  if (units(s, scene, &u)) return CMD_ERROR;
  const int nmax =
      scene->max_harmonics < VF_MAX_HARMONICS ? scene->max_harmonics : VF_MAX_HARMONICS;
  fold_ctx c = {s, p, scene, {p, 0, scene_tail_tolerance(scene), scene->gauge_neck_auto, 0}, u};
  vf_fold_refine_options o;
  fold_options(scene, p, target, tol, nmax, &c, &o);
  int r = check_fold_memory(s, p, &o, target);
  if (r != CMD_OK) return r;
  vf_fold_refine_report rep;
  vf_shape sh = p->fold_shape;
  double rate = p->fold_rate;
  const int st = vf_fold_refine(vf_flow_velocity, &p->flow, &sh, &rate, &o, &rep);
  if (rep.n_rungs > 0) { /* the fold of the last rung solved is kept, also after a failure */
    p->fold_shape = rep.shape;
    p->fold_rate = rep.fold.rate;
    p->fold_L = rep.fold.half_length;
    p->fold_R = rep.fold.central_radius;
    p->fold_harmonics = rep.fold.n_harmonics;
  }
  physics_for(s, scene); /* the scene's gauge again */
  if (st) return fold_failure(s, &rep, st, target, nmax);
  if ((r = report_fold(s, scene, p, &rep, u)) != CMD_OK) return r;
  report_branch_above_fold(s, scene, p, &rep, u);
  if (keep) keep_fold(s, scene, p, u);
  return CMD_OK;
}
