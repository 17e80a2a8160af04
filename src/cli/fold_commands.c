/* vesiflow workbench: fold, the located fold of the last branch solved for again at
 * other resolutions, with its error estimate. */
#include <math.h>
#include <string.h>

#include "physics.h"

static int fold_observables(void *ctx, const vf_stationary_point *pt) {
  return pt->is_fold ? vf_observables_compute(pt->shape, 0, ctx) : VF_OK;
}

/* The fold found again at 1.5 N: solved for directly (vf_stationary_fold) from the
 * located fold resampled, and, should that fail, by continuation from the branch point
 * before it.  The difference is the error estimate of the fold at N. */
static int fold_again(vf_physics *p, int *harmonics) {
  const int n1 = p->fold_harmonics;
  int n2 = (3 * n1 + 1) / 2;
  if (n2 > VF_MAX_HARMONICS) n2 = VF_MAX_HARMONICS;
  if (n2 <= n1) return VF_ERANGE;
  *harmonics = n2;
  vf_stationary_branch_options o;
  branch_options(0.25 * p->fold_ds, p->fold_area, p->fold_volume, INFINITY, 1, &o);
  vf_observables ob;
  memset(&ob, 0, sizeof ob);
  vf_shape s = p->fold_shape;
  double rate = p->fold_rate;
  int st = vf_shape_resample(&s, n2);
  if (!st) {
    vf_stationary_fold_report fr;
    st = vf_stationary_fold(vf_flow_velocity, &p->flow, &s, &rate, &o.stationary, 1e-10, &fr);
    if (!st) st = vf_observables_compute(&s, 0, &ob);
  }
  if (st) { /* by continuation from the point before the fold */
    s = p->before_fold;
    rate = p->before_fold_rate;
    st = vf_shape_resample(&s, n2);
    if (st) return st;
    o.continuation.ds_max = 20 * p->fold_ds;
    o.continuation.max_points = 200;
    vf_continuation_report rep;
    st = vf_stationary_continue(vf_flow_velocity, &p->flow, &s, &rate, &o, fold_observables, &ob,
                                &rep);
    if (st) return st;
    if (rep.folds < 1) return VF_ENOCONV;
    rate = rep.fold_lambda[0];
  }
  if (!(ob.half_length > 0.0)) return VF_ENOCONV;
  p->fold2_rate = rate;
  p->fold2_L = ob.half_length;
  p->fold2_R = ob.central_radius;
  p->fold2_harmonics = n2;
  p->have_fold2 = 1;
  return VF_OK;
}

/* The largest rate among the branch points at the fold's N, which solve the residual
 * and do not depend on the Jacobian (the located fold, a zero of the tangent's rate
 * component, does).  Returns 2 with the vertex of the parabola rate(L) through the
 * highest point and its two neighbours in branch order, 1 with the highest point
 * itself when it has no neighbour on one side (the last point), 0 without points. */
static int branch_rate_maximum(const vf_physics *p, double *rate, double *L) {
  int k = -1;
  for (int i = 0; i < p->n_branch; ++i)
    if (p->branch[i].harmonics == p->fold_harmonics &&
        (k < 0 || p->branch[i].rate > p->branch[k].rate))
      k = i;
  if (k < 0) return 0;
  *rate = p->branch[k].rate;
  *L = p->branch[k].L;
  if (k == 0 || k == p->n_branch - 1 || p->branch[k - 1].harmonics != p->fold_harmonics ||
      p->branch[k + 1].harmonics != p->fold_harmonics)
    return 1;
  const double x0 = p->branch[k - 1].L, y0 = p->branch[k - 1].rate, x1 = p->branch[k].L,
               y1 = p->branch[k].rate, x2 = p->branch[k + 1].L, y2 = p->branch[k + 1].rate;
  /* divided differences: y = y1 + d1 (x - x1) + d2 (x - x1)(x - x0) */
  const double d01 = (y1 - y0) / (x1 - x0), d12 = (y2 - y1) / (x2 - x1);
  const double d2 = (d12 - d01) / (x2 - x0);
  if (!(d2 < 0.0) || !isfinite(d2)) return 1;
  /* y = y1 + d01 (x - x1) + d2 (x - x1)(x - x0): y' = d01 + d2 (2x - x1 - x0) = 0 */
  const double xm = 0.5 * (x0 + x1) - d01 / (2.0 * d2);
  if (!(xm >= fmin(x0, x2) && xm <= fmax(x0, x2))) return 1;
  *L = xm;
  *rate = y1 + d01 * (xm - x1) + d2 * (xm - x1) * (xm - x0);
  return 2;
}

/* The fold solved for directly at N harmonics (vf_stationary_fold) from `shape` (the
 * fold at another N, resampled), at the rate *rate; with set neck auto the gauge's neck
 * is placed on the resampled shape first (the providers keep that gauge).  On success
 * shape and *rate are the fold at N and ob its observables. */
static int fold_at_harmonics(vf_physics *p, const vf_scene *scene, int N, vf_shape *shape,
                             double *rate, vf_observables *ob, vf_stationary_fold_report *fr) {
  vf_shape sh = *shape;
  int st = vf_shape_resample(&sh, N);
  if (st) return st;
  if (scene->gauge_auto) {
    neck_follow nf = {p, 0, scene_tail_tolerance(scene), scene->gauge_neck_auto, 0};
    st = follow_gauge(&nf, &sh);
    if (st) return st;
  } else if (scene->gauge_neck_auto && scene->gauge.neck_density > 1.0) {
    neck_follow nf = {p, 0, 0.0, 0, 0};
    st = follow_neck(&nf, &sh);
    if (st) return st;
  }
  vf_stationary_branch_options o;
  branch_options(p->fold_ds, p->fold_area, p->fold_volume, INFINITY, 1, &o);
  double r = *rate;
  st = vf_stationary_fold(vf_flow_velocity, &p->flow, &sh, &r, &o.stationary, 1e-11, fr);
  if (!st) st = vf_observables_compute(&sh, 0, ob);
  if (st) return st;
  *shape = sh;
  *rate = r;
  return VF_OK;
}

/* fold N=K and fold tol=T: the located fold solved for again at K harmonics, or at N
 * raised by half at a time until two successive resolutions agree to T (relative) in
 * the rate.  The fold of the last resolution becomes the fold (show rate_c), with the
 * previous one (tol=) or the one at 1.5 K (N=) as its error estimate. */
/* Returns CMD_OK, or the command status of the failure. */
static int fold_refine(vf_session *s, const vf_scene *scene, vf_physics *p, int target, double tol,
                       double u) {
  vf_shape sh = p->fold_shape;
  double rate = p->fold_rate, prev_rate = p->fold_rate, prev_L = p->fold_L, prev_R = p->fold_R;
  int N = p->fold_harmonics, prev_N = N;
  const int nmax =
      scene->max_harmonics < VF_MAX_HARMONICS ? scene->max_harmonics : VF_MAX_HARMONICS;
  char b1[32], b2[32], b3[32];
  /* the last two differences of rate_c between rungs (relative) and their raises of N */
  double diff_prev = NAN, diff_last = NAN;
  int raise_prev = 0, raise_last = 0;
  for (int k = 0;; ++k) {
    /* (each rung places the neck term on its own shape) */
    /* with tol=, the located fold (a zero of the tangent's rate component) is first solved
     * for at its own N, so that every difference is between two solved folds */
    int next = target > 0 ? target : k == 0 ? N : (3 * N + 1) / 2;
    /* Spectral convergence makes the error fall geometrically in N, e(N) ~ C q^N, so the
     * two last differences (each the error of its coarser rung once the finer one is far
     * smaller) predict the error of the current rung: e(N) ~ diff_last (diff_last /
     * diff_prev)^(raise_last / raise_prev).  When that prediction is a quarter of tol or
     * less the next rung only has to confirm it: a raise by a quarter, the least that
     * still leaves the finer error well below the coarser one.  The stop is still the
     * measured difference; a prediction that was too low costs one more rung. */
    if (target == 0 && raise_prev > 0 && diff_last < 0.5 * diff_prev) {
      const double predicted =
          diff_last * pow(diff_last / diff_prev, (double)raise_last / raise_prev);
      if (predicted <= 0.25 * tol) next = (5 * N + 3) / 4;
    }
    /* a rung within a quarter of nmax would leave no room for the raise that checks it:
     * stop it at 0.8 nmax while that is still a raise by a quarter */
    if (target == 0 && k > 0 && 5 * next > 4 * nmax && next < nmax && 4 * (4 * nmax / 5) >= 5 * N)
      next = 4 * nmax / 5;
    if (next > nmax) {
      if (target > 0) return cli_error(s, "N=%d is above nmax = %d (set nmax)", next, nmax);
      /* a smaller raise than a quarter would compare two nearly equal discretisations
       * and understate the error */
      if (4 * nmax < 5 * N) {
        if (k <= 1) /* no two resolutions yet */
          return cli_error(s, "N=%d cannot be raised by a quarter within nmax = %d (set nmax)", N,
                           nmax);
        return cli_error(s,
                         "rate_c changed by %.2g (relative) between N=%d and %d, and N "
                         "cannot be raised by a quarter within nmax = %d (set nmax); the fold "
                         "at N=%d is kept",
                         fabs(p->fold_rate - p->fold2_rate) / p->fold_rate, prev_N, N, nmax, N);
      }
      next = nmax;
    }
    vf_observables ob;
    vf_stationary_fold_report fr;
    const int st = fold_at_harmonics(p, scene, next, &sh, &rate, &ob, &fr);
    if (st)
      return cli_numeric(s, st, "not solved at N=%d (the fold at N=%d is kept)", next,
                         p->fold_harmonics);
    fprintf(s->out,
            "fold at N=%d: rate_c = %s, L_c = %s, R_c = %s, max |v.n| = %.2g (%d fixed-length "
            "solves, %d fold iterations)\n",
            next, fmt_num(scene->digits, rate * u * u * u, b1),
            fmt_num(scene->digits, ob.half_length / u, b2),
            fmt_num(scene->digits, ob.central_radius / u, b3), p->flow.result.max_vn * u * u,
            fr.length_steps, fr.fold.iterations);
    fflush(s->out);
    prev_N = N;
    N = next;
    p->fold2_rate = prev_rate, p->fold2_L = prev_L, p->fold2_R = prev_R;
    p->fold2_harmonics = prev_N;
    p->fold_rate = rate, p->fold_L = ob.half_length, p->fold_R = ob.central_radius;
    p->fold_harmonics = N;
    p->fold_shape = sh;
    p->fold_gauge = p->flow.gauge;
    p->have_fold2 = 1;
    prev_rate = rate, prev_L = ob.half_length, prev_R = ob.central_radius;
    /* rung 0 is the located fold solved for at its own N (no raise), the branch's coarse
     * N: its difference from rung 1 is left out of the prediction too (at v = 0.4 it
     * falls 36-fold from N = 48 to 72 against 72 to 108, and then barely to 162) */
    if (k > 1) {
      diff_prev = diff_last, raise_prev = raise_last;
      diff_last = fabs(p->fold_rate - p->fold2_rate) / p->fold_rate, raise_last = N - prev_N;
    }
    if (target > 0) {
      p->have_fold2 = 0; /* the error from 1.5 K, by cmd_fold */
      return CMD_OK;
    }
    if (k == 0) continue; /* the same N again */
    if (fabs(p->fold_rate - p->fold2_rate) <= tol * p->fold_rate) return CMD_OK;
    if (N >= nmax)
      return cli_error(s,
                       "N reached nmax = %d with rate_c still changing by %.2g (relative) "
                       "between N=%d and %d (set nmax)",
                       nmax, fabs(p->fold_rate - p->fold2_rate) / p->fold_rate, prev_N, N);
    if (vf_interrupted) return cli_numeric(s, VF_ECANCELLED, "interrupted at N=%d", N);
  }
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
  char b1[32], b2[32], b3[32], e1[32], e2[32], e3[32];
  if (target > 0 || tol > 0.0) {
    /* CMD_ERROR for a limit (nmax), CMD_NUMERIC for a fold that was not solved */
    const int r = fold_refine(s, scene, p, target, tol, u);
    if (r != CMD_OK) {
      physics_for(s, scene); /* the scene's gauge again */
      return r;
    }
  }
  const int N = p->fold_harmonics;
  int n2 = 0, st = VF_OK;
  if (!p->have_fold2) st = fold_again(p, &n2);
  physics_for(s, scene);
  if (st) {
    fprintf(s->out, "rate_c = %s\nL_c = %s\nR_c = %s\n",
            fmt_num(scene->digits, p->fold_rate * u * u * u, b1),
            fmt_num(scene->digits, p->fold_L / u, b2), fmt_num(scene->digits, p->fold_R / u, b3));
    return cli_numeric(s, st, "fold at N=%d: no error estimate (the fold at N=%d failed)", N, n2);
  }
  fprintf(s->out, "rate_c = %s +- %s\nL_c = %s +- %s\nR_c = %s +- %s\n",
          fmt_num(scene->digits, p->fold_rate * u * u * u, b1),
          fmt_num(scene->digits, fabs(p->fold2_rate - p->fold_rate) * u * u * u, e1),
          fmt_num(scene->digits, p->fold_L / u, b2),
          fmt_num(scene->digits, fabs(p->fold2_L - p->fold_L) / u, e2),
          fmt_num(scene->digits, p->fold_R / u, b3),
          fmt_num(scene->digits, fabs(p->fold2_R - p->fold_R) / u, e3));
  fprintf(s->out, "  (N=%d; the errors are the differences from the fold at N=%d)\n", N,
          p->fold2_harmonics);
  fprintf(s->out, "  at N=%d: rate_c = %s, L_c = %s, R_c = %s\n", p->fold2_harmonics,
          fmt_num(scene->digits, p->fold2_rate * u * u * u, b1),
          fmt_num(scene->digits, p->fold2_L / u, b2), fmt_num(scene->digits, p->fold2_R / u, b3));
  /* The fold is located where the tangent's rate component vanishes, which depends on
   * the Jacobian; next to a fold the smallest singular value of G_y is ~1e-8 of its
   * norm, and at v = 0.4 the analytic Jacobian is off by more than that (docs/method.md): say so
   * when branch points lie above the located fold by more than its error estimate. */
  double rmax, Lmax;
  const int how = branch_rate_maximum(p, &rmax, &Lmax);
  const double excess = rmax - p->fold_rate;
  if (how && excess > fmax(fabs(p->fold2_rate - p->fold_rate), 1e-9 * p->fold_rate)) {
    if (how == 2)
      fprintf(s->out,
              "  but the branch points rise above it: largest rate %s at L = %s (the parabola "
              "through the three highest points at N=%d), %.3g above rate_c; the located fold "
              "is biased\n",
              fmt_num(scene->digits, rmax * u * u * u, b1), fmt_num(scene->digits, Lmax / u, b2), N,
              excess * u * u * u);
    else
      fprintf(s->out,
              "  but the branch point at L = %s lies %.3g above it and is the highest so far: "
              "the located fold is biased (continue ... beyond=W for the points past it)\n",
              fmt_num(scene->digits, Lmax / u, b2), excess * u * u * u);
  }
  if (keep) { /* the fold becomes the scene's state, in its own gauge */
    scene->shape = p->fold_shape;
    scene->rate = p->fold_rate;
    scene->stationary_rate = p->fold_rate;
    if (scene->gauge_auto)
      scene->gauge = p->fold_gauge;
    else if (scene->gauge.neck_density > 1.0)
      scene->gauge.neck_position = p->fold_gauge.neck_position;
    fprintf(s->out, "fold: the scene is the fold at N=%d, rate=%s\n", N,
            fmt_num(scene->digits, p->fold_rate * u * u * u, b1));
  }
  return CMD_OK;
}
