/* vesiflow: Newton, pseudo-arclength continuation, fold location, and folds solved for
 * directly (see continuation.h). */
#include "vesiflow/continuation.h"
#include "gsl_guard_impl.h"
#include "vesiflow/status.h"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_multifit.h>
#include <gsl/gsl_permute_vector.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void vf_newton_options_default(vf_newton_options *o) {
  memset(o, 0, sizeof *o);
  o->tol = 1e-10;
  o->max_iterations = 30;
}

void vf_continuation_options_default(vf_continuation_options *o) {
  memset(o, 0, sizeof *o);
  o->ds = 1e-2;
  o->ds_min = 1e-8;
  o->ds_max = 1.0;
  o->lambda_weight = 1.0;
  o->lambda_end = INFINITY;
  o->max_points = 1000;
  o->fold_tol = 1e-10;
  vf_newton_options_default(&o->newton);
}

static double max_abs(int n, const double *v) {
  double m = 0.0;
  for (int i = 0; i < n; ++i) {
    if (!isfinite(v[i])) return INFINITY;
    if (fabs(v[i]) > m) m = fabs(v[i]);
  }
  return m;
}

/* LU factors of the m x m row-major matrix a (overwritten) into a and p; an
 * exactly singular or numerically rank-deficient pivot is VF_ESINGULAR. */
static int lu_factor(int m, double *a, gsl_permutation *p) {
  gsl_matrix_view A = gsl_matrix_view_array(a, (size_t)m, (size_t)m);
  int sign;
  if (gsl_linalg_LU_decomp(&A.matrix, p, &sign)) return VF_ESINGULAR;
  double big = 0.0, small = INFINITY;
  for (int i = 0; i < m; ++i) {
    double d = fabs(gsl_matrix_get(&A.matrix, (size_t)i, (size_t)i));
    if (d > big) big = d;
    if (d < small) small = d;
  }
  return small > 1e-15 * big ? VF_OK : VF_ESINGULAR;
}

/* b -> x with the factors of lu_factor. */
static int lu_solve(int m, const double *lu, const gsl_permutation *p, double *b) {
  gsl_matrix_const_view A = gsl_matrix_const_view_array(lu, (size_t)m, (size_t)m);
  gsl_vector_view B = gsl_vector_view_array(b, (size_t)m);
  const int pivots = vf__lu_pivots_check(&A.matrix);
  if (pivots) return pivots;
  if (gsl_linalg_LU_svx(&A.matrix, p, &B.vector)) return VF_ESINGULAR;
  return max_abs(m, b) < INFINITY ? VF_OK : VF_ENONFINITE;
}

int vf_newton_solve(const vf_residual_system *sys, double lambda, double *y0,
                    const vf_newton_options *o, vf_newton_report *rep) {
  if (!sys || !y0 || !o || sys->n < 1 || !sys->residual || !sys->jacobian) return VF_EINVAL;
  const int n = sys->n;
  vf_newton_report local;
  vf_newton_report *r = rep ? rep : &local;
  memset(r, 0, sizeof *r);
  double *y = malloc((size_t)n * (5 + (size_t)n) * sizeof *y);
  gsl_permutation *perm = gsl_permutation_alloc((size_t)n);
  if (!y || !perm) {
    free(y);
    if (perm) gsl_permutation_free(perm);
    return VF_ENOMEM;
  }
  double *g = y + n, *dy = g + n, *trial = dy + n, *gt = trial + n, *jac = gt + n;
  memcpy(y, y0, (size_t)n * sizeof *y);
  const double step_tol = o->step_tol > 0.0 ? o->step_tol : 1e3 * o->tol;
  const int maxit = o->max_iterations > 0 ? o->max_iterations : 30;
  int st = sys->residual(sys->ctx, y, lambda, g);
  double res = st ? INFINITY : max_abs(n, g);
  double last_step = INFINITY, prev_res = INFINITY;
  int have_factors = 0; /* jac holds the LU factors of a Jacobian (chord) */
  if (!st && !(res < INFINITY)) st = VF_ENONFINITE;
  int retry = 0; /* the same iterate again, after a rejected chord step */
  while (!st) {
    if (!retry && r->n_residuals < VF_NEWTON_HISTORY) r->residual[r->n_residuals++] = res;
    retry = 0;
    if (res <= o->tol && (r->iterations == 0 || last_step <= step_tol)) break;
    if (r->iterations >= maxit) {
      st = VF_ENOCONV;
      break;
    }
    if (o->cancel && *o->cancel) {
      st = VF_ECANCELLED;
      break;
    }
    const int fresh = !(o->chord && have_factors);
    if (fresh) {
      st = sys->jacobian(sys->ctx, y, lambda, jac, NULL);
      if (!st) st = lu_factor(n, jac, perm);
      if (st) break;
      have_factors = 1;
      r->jacobians++;
    }
    for (int i = 0; i < n; ++i) dy[i] = -g[i];
    st = lu_solve(n, jac, perm, dy);
    if (st) break;
    double alpha = 1.0, rt = INFINITY;
    if (!fresh) {
      /* a chord step with an old Jacobian: taken whole if it cuts max |G| tenfold
       * (or reaches tol), otherwise the Jacobian is evaluated here and the step
       * done again as a Newton step */
      for (int i = 0; i < n; ++i) trial[i] = y[i] + dy[i];
      if (sys->residual(sys->ctx, trial, lambda, gt) == VF_OK) rt = max_abs(n, gt);
      if (!(rt <= 0.1 * res || rt <= o->tol)) {
        have_factors = 0;
        r->chord_rejected++;
        retry = 1;
        continue;
      }
    } else {
      /* Backtracking on max|G|: full steps near the solution (quadratic
       * convergence), damped far from it. */
      for (int k = 0; k < 8; ++k, alpha *= 0.5) {
        for (int i = 0; i < n; ++i) trial[i] = y[i] + alpha * dy[i];
        if (sys->residual(sys->ctx, trial, lambda, gt) == VF_OK) {
          rt = max_abs(n, gt);
          if (rt < (1.0 - 1e-4 * alpha) * res || rt <= o->tol) break;
        }
      }
    }
    if (!(rt < INFINITY) || (rt >= res && rt > o->tol)) {
      /* No step reduces max |G|: the roundoff floor of the residual (it grows with N,
       * the residual holding fourth derivatives of the shape: 2e-10 at N = 243).  A
       * point already within 100 tol, reached by a step below step_tol or by one that
       * cut max |G| tenfold (near a fold the step along the soft direction is large),
       * is converged as far as the arithmetic allows; anything else is a failure. */
      if (res <= VF_NEWTON_FLOOR * o->tol && r->iterations > 0 &&
          (last_step <= step_tol || res <= 0.1 * prev_res))
        break;
      st = VF_ENOCONV;
      break;
    }
    last_step = alpha * max_abs(n, dy);
    prev_res = res;
    memcpy(y, trial, (size_t)n * sizeof *y);
    memcpy(g, gt, (size_t)n * sizeof *g);
    res = rt;
    r->iterations++;
  }
  r->final_residual = res;
  if (!st) memcpy(y0, y, (size_t)n * sizeof *y);
  gsl_permutation_free(perm);
  free(y);
  return st;
}

/* b -> A^{-T} b with the factors of lu_factor: P A = L U, so A^T w = b is
 * U^T L^T (P w) = b. */
static int lu_solve_transposed(int m, const double *lu, const gsl_permutation *p, double *b) {
  gsl_matrix_const_view A = gsl_matrix_const_view_array(lu, (size_t)m, (size_t)m);
  gsl_vector_view B = gsl_vector_view_array(b, (size_t)m);
  int st = gsl_blas_dtrsv(CblasUpper, CblasTrans, CblasNonUnit, &A.matrix, &B.vector);
  if (!st) st = gsl_blas_dtrsv(CblasLower, CblasTrans, CblasUnit, &A.matrix, &B.vector);
  if (!st) st = gsl_permute_vector_inverse(p, &B.vector);
  if (st) return VF_ESINGULAR;
  return max_abs(m, b) < INFINITY ? VF_OK : VF_ENONFINITE;
}

/* Continuation work: x = (y, lambda) in R^{n+1}. */
typedef struct cont_work {
  int n;
  double w2; /* lambda weight squared */
  double *g, *jy, *jl, *big, *rhs, *x, *xt;
  double *jac_at; /* the point (y, lambda) where jy, jl were evaluated */
  int have_jac;   /* jy, jl hold a Jacobian (at jac_at) */
  int jacobians;  /* evaluations so far */
  gsl_permutation *perm;
  double *steps, *step_norm2; /* the corrector's steps since its factors (Broyden) */
  int max_steps;
} cont_work;

/* G_y and G_lambda at x into w->jy, w->jl. */
static int jacobian_at(const vf_residual_system *sys, cont_work *w, const double *x) {
  const int n = w->n;
  int st = sys->jacobian(sys->ctx, x, x[n], w->jy, w->jl);
  w->jacobians++;
  w->have_jac = !st;
  if (!st) memcpy(w->jac_at, x, (size_t)(n + 1) * sizeof *x);
  return st;
}

/* LU factors of the bordered matrix [[G_y, G_lambda]; row] in w->big. */
static int bordered_factor(cont_work *w, const double *row, double row_lambda) {
  const int n = w->n, m = n + 1;
  for (int i = 0; i < n; ++i) {
    memcpy(w->big + (size_t)i * m, w->jy + (size_t)i * n, (size_t)n * sizeof(double));
    w->big[(size_t)i * m + n] = w->jl[i];
  }
  for (int j = 0; j < n; ++j) w->big[(size_t)n * m + j] = row[j];
  w->big[(size_t)n * m + n] = row_lambda;
  gsl_matrix_view A = gsl_matrix_view_array(w->big, (size_t)m, (size_t)m);
  int sign;
  if (gsl_linalg_LU_decomp(&A.matrix, w->perm, &sign)) return VF_ESINGULAR;
  double big = 0.0, small = INFINITY;
  for (int i = 0; i < m; ++i) {
    const double d = fabs(w->big[(size_t)i * m + i]);
    big = fmax(big, d);
    small = fmin(small, d);
  }
  return small > 1e-15 * big ? VF_OK : VF_ESINGULAR;
}

static int bordered_solve(cont_work *w, double *b) {
  const int m = w->n + 1;
  gsl_matrix_view A = gsl_matrix_view_array(w->big, (size_t)m, (size_t)m);
  gsl_vector_view B = gsl_vector_view_array(b, (size_t)m);
  const int pivots = vf__lu_pivots_check(&A.matrix);
  if (pivots) return pivots;
  if (gsl_linalg_LU_svx(&A.matrix, w->perm, &B.vector)) return VF_ESINGULAR;
  return max_abs(m, b) < INFINITY ? VF_OK : VF_ENONFINITE;
}

/* Tangent at x solving [[Gy, Gl]; [t_ref weighted]] t = [0; 1], normalised in the
 * weighted metric, with the Jacobian evaluated at x (kept in w for the next
 * corrector and the callback).  t_ref == NULL: use dlambda = 1 (initial tangent). */
static int tangent_at(const vf_residual_system *sys, cont_work *w, const double *x,
                      const double *t_ref, double *t) {
  const int n = w->n, m = n + 1;
  int st = jacobian_at(sys, w, x);
  if (st) return st;
  for (int j = 0; j < n; ++j) w->xt[j] = t_ref ? t_ref[j] : 0.0;
  st = bordered_factor(w, w->xt, t_ref ? w->w2 * t_ref[n] : 1.0);
  if (st) return st;
  for (int i = 0; i < n; ++i) w->rhs[i] = 0.0;
  w->rhs[n] = 1.0;
  st = bordered_solve(w, w->rhs);
  if (st) return st;
  double nrm = 0.0;
  for (int j = 0; j < n; ++j) nrm += w->rhs[j] * w->rhs[j];
  nrm = sqrt(nrm + w->w2 * w->rhs[n] * w->rhs[n]);
  for (int j = 0; j < m; ++j) t[j] = w->rhs[j] / nrm;
  return VF_OK;
}

/* Corrector from the predictor xp = x0 + ds t0: Newton on [G; t0 . (x - xp)] = 0,
 * started from xp or from `start` (the Hermite predictor; the hyperplane is the same).
 * Iterations on the last Jacobian (that of the previous point, a distance ds away), or
 * with fresh_start on one evaluated at the start (corrector_jacobian in
 * continuation.h), updated between iterations by Broyden's rule unless plain_chord;
 * when an iteration reduces the residual by less than half the Jacobian is evaluated
 * afresh at the iterate.  Each iteration is one residual; the Jacobian (analytic, or
 * 2n residuals by central differences in the physics layers) is evaluated about once
 * per point by the tangent, twice with fresh_start.  On success w->x holds the point;
 * *first_failed says whether the first step failed to halve the residual. */
static int corrector(const vf_residual_system *sys, cont_work *w, const double *x0,
                     const double *t0, double ds, const double *start, int fresh_start,
                     int plain_chord, const vf_newton_options *o, int *iterations,
                     int *first_failed) {
  const int n = w->n, m = n + 1;
  for (int j = 0; j < m; ++j) w->x[j] = start ? start[j] : x0[j] + ds * t0[j];
  const int maxit = o->max_iterations > 0 ? 2 * o->max_iterations : 60;
  const double step_tol = o->step_tol > 0.0 ? o->step_tol : 1e3 * o->tol;
  double last = INFINITY, prev_res = INFINITY;
  *first_failed = 0;
  int st = w->have_jac && !fresh_start ? VF_OK : jacobian_at(sys, w, w->x);
  if (!st) st = bordered_factor(w, t0, w->w2 * t0[n]);
  if (st) return st;
  /* the steps taken since the factors were made, and their squared norms */
  double *steps = w->steps, *step_norm2 = w->step_norm2;
  int k = 0;
  /* fresh: the factors are of the Jacobian at the last iterate */
  int fresh = fresh_start, refreshes = 0;
  for (int it = 0; it <= maxit; ++it) {
    if (o->cancel && *o->cancel) return VF_ECANCELLED;
    st = sys->residual(sys->ctx, w->x, w->x[n], w->g);
    if (st) return st;
    const double res = max_abs(n, w->g);
    if (!(res < INFINITY)) return VF_ENONFINITE;
    if (res <= o->tol && it > 0 && last <= step_tol) {
      *iterations = it;
      return VF_OK;
    }
    if (it == maxit) return VF_ENOCONV;
    if (it > 0 && res > 0.5 * prev_res && res > o->tol) {
      /* slow: a Newton step from here; if even that did not help, give up, unless
       * this is the roundoff floor (as in vf_newton_solve) */
      if (fresh && res <= VF_NEWTON_FLOOR * o->tol && last <= step_tol) {
        *iterations = it;
        return VF_OK;
      }
      if (it == 1) *first_failed = 1;
      if (fresh || refreshes >= 4) return VF_ENOCONV;
      st = jacobian_at(sys, w, w->x);
      if (!st) st = bordered_factor(w, t0, w->w2 * t0[n]);
      if (st) return st;
      fresh = 1;
      refreshes++;
      k = 0;
    } else {
      fresh = 0;
    }
    prev_res = res;
    double *z = w->rhs;
    for (int i = 0; i < n; ++i) z[i] = -w->g[i];
    double h = 0.0;
    for (int j = 0; j < n; ++j) h += t0[j] * (w->x[j] - x0[j] - ds * t0[j]);
    h += w->w2 * t0[n] * (w->x[n] - x0[n] - ds * t0[n]);
    z[n] = -h;
    st = bordered_solve(w, z);
    if (st) return st;
    /* Broyden's update of the factored Jacobian B0 (Kelley, Iterative Methods for
     * Linear and Nonlinear Equations, SIAM 1995, sec. 7.3), kept as the steps
     * s_0..s_{k-1} since B0 was factored: the step is z / (1 - s_{k-1}.z / |s_{k-1}|^2)
     * with z = prod_j (I + s_{j+1} s_j^T / |s_j|^2) (-B0^{-1} G).  On thin tubes the
     * residual is so nonlinear in the top harmonics that chord iterations on a
     * Jacobian a predictor's distance away contract only linearly; the secant updates
     * make them superlinear at a few inner products each. */
    if (k > 0 && !plain_chord) {
      for (int j = 0; j + 1 < k; ++j) {
        const double *sj = steps + (size_t)j * m, *sj1 = sj + m;
        double d = 0.0;
        for (int i = 0; i < m; ++i) d += sj[i] * z[i];
        d /= step_norm2[j];
        for (int i = 0; i < m; ++i) z[i] += d * sj1[i];
      }
      const double *sl = steps + (size_t)(k - 1) * m;
      double d = 0.0;
      for (int i = 0; i < m; ++i) d += sl[i] * z[i];
      const double denominator = 1.0 - d / step_norm2[k - 1];
      if (fabs(denominator) > 0.1 && isfinite(denominator)) {
        for (int i = 0; i < m; ++i) z[i] /= denominator;
      } else { /* a degenerate update: the history is dropped and z is the chord step */
        k = 0;
        for (int i = 0; i < n; ++i) z[i] = -w->g[i];
        z[n] = -h;
        st = bordered_solve(w, z);
        if (st) return st;
      }
    }
    double norm2 = 0.0;
    for (int i = 0; i < m; ++i) norm2 += z[i] * z[i];
    if (k == w->max_steps) k = 0; /* (no more room: the history starts again) */
    if (norm2 > 0.0) {
      memcpy(steps + (size_t)k * m, z, (size_t)m * sizeof *z);
      step_norm2[k++] = norm2;
    }
    for (int j = 0; j < m; ++j) w->x[j] += z[j];
    last = max_abs(m, z);
  }
  return VF_ENOCONV;
}

/* The cubic Hermite extrapolation of the branch through the last two points, in
 * arclength: x(s) with x(-h) = xprev, x'(-h) = tprev, x(0) = x0, x'(0) = t0 (unit
 * tangents in the weighted metric, h the arclength between the points), evaluated
 * where it meets the hyperplane t0 . (x - x0) = ds, into out.  Its error is O(ds^4) against O(ds^2)
 * for the tangent predictor x0 + ds t0, so the chord corrector starts much closer on a smooth
 * branch and the step can grow.  0 (out untouched) when the two tangents differ by more than 60
 * degrees (the branch turns too fast for a cubic) or the step is more than twice the last (too far
 * an extrapolation). */
static int hermite_predictor(const cont_work *w, const double *xprev, const double *tprev,
                             const double *x0, const double *t0, double ds, double *out) {
  const int n = w->n, m = n + 1;
  double h2 = 0.0, dot = 0.0;
  for (int j = 0; j < m; ++j) {
    const double wj = j == n ? w->w2 : 1.0, d = x0[j] - xprev[j];
    h2 += wj * d * d;
    dot += wj * tprev[j] * t0[j];
  }
  const double chord = sqrt(h2);
  if (!(chord > 0.0) || !(dot > 0.5) || ds > 2.0 * chord) return 0;
  /* The cubic must be parametrised by arclength (the tangents have unit speed), and
   * the point sought is where the branch meets the corrector's hyperplane, at
   * projected distance ds along t0, not at arclength ds: both differ from the chord
   * and from ds at O(h^3), which would leave the predictor O(h^3).  With the arc
   * of a circle through the two points (turning angle theta between the tangents,
   * curvature k = theta / h): h = chord (theta/2) / sin(theta/2), and the hyperplane
   * is met at arclength asin(k ds) / k. */
  const double theta = acos(fmin(1.0, dot));
  const double h = theta > 1e-8 ? chord * 0.5 * theta / sin(0.5 * theta) : chord;
  const double curvature = theta / h;
  if (curvature * ds >= 0.9) return 0;
  const double s = curvature * ds > 1e-8 ? asin(curvature * ds) / curvature : ds;
  const double tau = 1.0 + s / h, t2 = tau * tau, t3 = t2 * tau;
  const double h00 = 2.0 * t3 - 3.0 * t2 + 1.0, h10 = t3 - 2.0 * t2 + tau;
  const double h01 = -2.0 * t3 + 3.0 * t2, h11 = t3 - t2;
  for (int j = 0; j < m; ++j)
    out[j] = h00 * xprev[j] + h10 * h * tprev[j] + h01 * x0[j] + h11 * h * t0[j];
  for (int j = 0; j < m; ++j)
    if (!isfinite(out[j])) return 0;
  return 1;
}

/* The Jacobian G_y for the callback if it was evaluated at x, else NULL. */
static const double *jacobian_for(const cont_work *w, const double *x) {
  if (!w->have_jac) return NULL;
  return memcmp(w->jac_at, x, (size_t)(w->n + 1) * sizeof *x) ? NULL : w->jy;
}

int vf_continuation_run(const vf_residual_system *sys, double *y, double *lambda, int direction,
                        const vf_continuation_options *o, vf_branch_callback cb, void *ctx,
                        vf_continuation_report *rep) {
  if (!sys || !y || !lambda || !o || sys->n < 1 || !(o->ds > 0.0)) return VF_EINVAL;
  const int n = sys->n, m = n + 1;
  vf_continuation_report local;
  vf_continuation_report *r = rep ? rep : &local;
  memset(r, 0, sizeof *r);
  cont_work w;
  w.n = n;
  w.w2 = o->lambda_weight * o->lambda_weight;
  w.max_steps = 16;
  double *block =
      malloc(((size_t)n * n + (size_t)m * m + 13 * (size_t)m + (size_t)w.max_steps * (m + 1)) *
             sizeof(double));
  w.perm = gsl_permutation_alloc((size_t)m);
  if (!block || !w.perm) {
    free(block);
    if (w.perm) gsl_permutation_free(w.perm);
    return VF_ENOMEM;
  }
  w.have_jac = 0;
  w.jacobians = 0;
  w.jy = block;
  w.big = w.jy + (size_t)n * n;
  w.g = w.big + (size_t)m * m;
  w.jl = w.g + m;
  w.rhs = w.jl + m;
  w.x = w.rhs + m;
  w.xt = w.x + m;
  double *x0 = w.xt + m, *t0 = x0 + m, *t1 = t0 + m, *x1 = t1 + m;
  w.jac_at = x1 + m;
  double *xprev = w.jac_at + m, *tprev = xprev + m;
  w.steps = tprev + m;
  w.step_norm2 = w.steps + (size_t)w.max_steps * m;
  int have_prev = 0; /* xprev, tprev: the point before x0 on the branch (Hermite predictor) */
  int fresh_points = 0, first_failed = 0;
  /* Start: converge at fixed lambda, tangent with the requested orientation. */
  vf_newton_report nr;
  int st = vf_newton_solve(sys, *lambda, y, &o->newton, &nr);
  if (st) goto done;
  memcpy(x0, y, (size_t)n * sizeof *x0);
  x0[n] = *lambda;
  st = tangent_at(sys, &w, x0, NULL, t0);
  if (st) goto done;
  if ((direction >= 0) != (t0[n] >= 0.0))
    for (int j = 0; j < m; ++j) t0[j] = -t0[j];
  if (cb) {
    vf_branch_point p = {x0[n], x0, t0, 0, nr.iterations, jacobian_for(&w, x0), 0.0, 0.0, NULL};
    st = cb(ctx, &p);
    if (st) goto done;
  }
  r->points = 1;
  double ds = o->ds;
  r->reason = 1;
  while (r->points < o->max_points) {
    if (o->newton.cancel && *o->newton.cancel) {
      st = VF_ECANCELLED;
      break;
    }
    int its = 0;
    const double *start = NULL;
    if (o->predictor == 1 && have_prev && hermite_predictor(&w, xprev, tprev, x0, t0, ds, w.xt))
      start = w.xt;
    double predicted = 0.0; /* the predictor's distance to the point, for the callback */
    st = corrector(sys, &w, x0, t0, ds, start, o->corrector_jacobian || fresh_points > 0,
                   o->plain_chord, &o->newton, &its, &first_failed);
    /* a first step that failed to halve the residual will fail at the next points too
     * (the branch's nonlinearity changes slowly): start the next eight on a Jacobian at
     * their predicted points, then try the last point's again */
    if (first_failed && !o->plain_chord)
      fresh_points = 8;
    else if (fresh_points > 0)
      fresh_points--;
    if (!st)
      for (int j = 0; j < m; ++j) {
        const double d = w.x[j] - (start ? start[j] : x0[j] + ds * t0[j]);
        predicted += (j == n ? w.w2 : 1.0) * d * d;
      }
    predicted = sqrt(predicted);
    if (st) {
      if (st == VF_ECANCELLED) break;
      /* a Jacobian refreshed at a diverging iterate is no chord for the retry */
      if (!jacobian_for(&w, x0)) w.have_jac = 0;
      ds *= 0.5;
      if (ds < o->ds_min) {
        r->reason = 3;
        st = VF_ENOCONV;
        break;
      }
      st = VF_OK;
      continue;
    }
    memcpy(x1, w.x, (size_t)m * sizeof *x1);
    st = tangent_at(sys, &w, x1, t0, t1);
    if (st) break;
    /* Fold: the lambda component of the tangent changes sign. */
    if (t0[n] * t1[n] < 0.0) {
      double sa = 0.0, fa = t0[n], sb = ds, fb = t1[n];
      double lam_prev = NAN, lam = x1[n], s_prev = NAN;
      double *tf = malloc((size_t)m * sizeof *tf), *xf = malloc((size_t)m * sizeof *xf);
      if (!tf || !xf) {
        free(tf);
        free(xf);
        st = VF_ENOMEM;
        break;
      }
      memcpy(xf, x1, (size_t)m * sizeof *xf);
      memcpy(tf, t1, (size_t)m * sizeof *tf);
      int side = 0;
      for (int it = 0; it < 60; ++it) {
        /* Illinois-modified regula falsi on s -> t_lambda(s). */
        double s = sb - fb * (sb - sa) / (fb - fa);
        int ci;
        int failed;
        if (corrector(sys, &w, x0, t0, s, NULL, 0, o->plain_chord, &o->newton, &ci, &failed)) break;
        double *tt = w.xt; /* scratch, m values */
        if (tangent_at(sys, &w, w.x, t0, tt)) break;
        memcpy(xf, w.x, (size_t)m * sizeof *xf);
        memcpy(tf, tt, (size_t)m * sizeof *tf);
        lam_prev = lam;
        lam = w.x[n];
        const double fs = tt[n];
        if (fs * fa < 0.0) { /* root in [sa, s] */
          sb = s, fb = fs;
          if (side == 1) fa *= 0.5; /* Illinois: the same end kept twice */
          side = 1;
        } else { /* root in [s, sb] */
          sa = s, fa = fs;
          if (side == -1) fb *= 0.5;
          side = -1;
        }
        /* lambda is stationary at the fold, so it settles long before the point does
         * (an error e in s moves lambda by O(e^2) but the shape by O(e)): ask for
         * both, so that the fold's shape (L_c) is as good as its lambda */
        const int settled = fabs(s - s_prev) <= 1e-7 * ds || fabs(sb - sa) <= 1e-9 * ds;
        if ((fabs(lam - lam_prev) <= o->fold_tol * fabs(lam) && settled) || fs == 0.0) break;
        s_prev = s;
      }
      if (r->folds < 8) r->fold_lambda[r->folds] = xf[n];
      r->folds++;
      if (cb) {
        vf_branch_point p = {xf[n], xf, tf, 1, 0, jacobian_for(&w, xf), 0.0, 0.0, NULL};
        st = cb(ctx, &p);
      }
      free(tf);
      free(xf);
      if (st) break;
    }
    /* Stop on crossing lambda_end: land on it by Newton at fixed lambda. */
    if (isfinite(o->lambda_end) && (x0[n] - o->lambda_end) * (x1[n] - o->lambda_end) <= 0.0 &&
        x1[n] != x0[n]) {
      const double f = (o->lambda_end - x0[n]) / (x1[n] - x0[n]);
      for (int j = 0; j < n; ++j) w.xt[j] = x0[j] + f * (x1[j] - x0[j]);
      if (vf_newton_solve(sys, o->lambda_end, w.xt, &o->newton, &nr) == VF_OK) {
        memcpy(x1, w.xt, (size_t)n * sizeof *x1);
        x1[n] = o->lambda_end;
        its = nr.iterations;
      }
      memcpy(x0, x1, (size_t)m * sizeof *x0);
      r->points++;
      if (cb) {
        vf_branch_point p = {x0[n], x0, t1, 0, its, jacobian_for(&w, x0), ds, 0.0, NULL};
        st = cb(ctx, &p);
      }
      r->reason = 0;
      break;
    }
    memcpy(xprev, x0, (size_t)m * sizeof *xprev);
    memcpy(tprev, t0, (size_t)m * sizeof *tprev);
    /* a fold between the two points: the Hermite cubic through them is no guide */
    have_prev = t0[n] * t1[n] >= 0.0;
    memcpy(x0, x1, (size_t)m * sizeof *x0);
    memcpy(t0, t1, (size_t)m * sizeof *t0);
    r->points++;
    /* chord iterations: about 4 when the step is well inside the contraction */
    double next = ds;
    if (its <= 5)
      next *= 1.5;
    else if (its > 10)
      next *= 0.6;
    if (cb) {
      vf_branch_point p = {x0[n], x0, t0, 0, its, jacobian_for(&w, x0), ds, predicted, &next};
      st = cb(ctx, &p);
      if (st) break;
    }
    if (o->stop_after_folds > 0 && r->folds >= o->stop_after_folds) {
      r->reason = 2;
      break;
    }
    if (!(next > 0.0)) next = ds; /* a callback's nonsense is ignored */
    ds = fmin(fmax(next, o->ds_min), o->ds_max);
  }
  memcpy(y, x0, (size_t)n * sizeof *y);
  *lambda = x0[n];
  r->lambda_last = x0[n];
done:
  r->jacobians = w.jacobians;
  free(block);
  gsl_permutation_free(w.perm);
  return st;
}

int vf_fit_power_law(const double *x, const double *a, int m, double a_c, double *beta,
                     double *beta_error, double *prefactor) {
  if (!x || !a || m < 3) return VF_EINVAL;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int k = 0;
  double *lx = malloc(2 * (size_t)m * sizeof *lx);
  if (!lx) return VF_ENOMEM;
  double *ly = lx + m;
  for (int i = 0; i < m; ++i) {
    const double d = fabs(a[i] - a_c);
    if (!(x[i] > 0.0) || !(d > 0.0) || !isfinite(d)) continue;
    lx[k] = log(x[i]);
    ly[k] = log(d);
    sx += lx[k], sy += ly[k], sxx += lx[k] * lx[k], sxy += lx[k] * ly[k];
    ++k;
  }
  int st = VF_OK;
  const double den = k * sxx - sx * sx;
  if (k < 3 || !(den > 0.0))
    st = VF_EDOMAIN;
  else {
    const double b = (k * sxy - sx * sy) / den, c = (sy - b * sx) / k;
    double ss = 0.0;
    for (int i = 0; i < k; ++i) {
      const double e = ly[i] - c - b * lx[i];
      ss += e * e;
    }
    const double var = ss / (k - 2) * k / den; /* standard error of the slope */
    if (beta) *beta = b;
    if (beta_error) *beta_error = sqrt(var);
    if (prefactor) *prefactor = exp(c);
  }
  free(lx);
  return st;
}

/* Linear least squares y = X c (k rows, p columns, row-major; column 1 the exponent's):
 * c_1, its standard error (the covariance scaled by the residual variance), c_0 and c_2. */
static int exponent_lsq(int k, int p, const double *cols, const double *ly, double *beta,
                        double *beta_error, double *log_prefactor, double *correction) {
  if (k < p + 1) return VF_EDOMAIN;
  /* the SVD under gsl_multifit_linear gets finite numbers only */
  if (!vf__array_finite(cols, (size_t)k * p) || !vf__array_finite(ly, (size_t)k))
    return VF_ENONFINITE;
  gsl_matrix *X = gsl_matrix_alloc((size_t)k, (size_t)p),
             *cov = gsl_matrix_alloc((size_t)p, (size_t)p);
  gsl_vector *y = gsl_vector_alloc((size_t)k), *c = gsl_vector_alloc((size_t)p);
  gsl_multifit_linear_workspace *w = gsl_multifit_linear_alloc((size_t)k, (size_t)p);
  int st = (X && cov && y && c && w) ? VF_OK : VF_ENOMEM;
  if (!st) {
    for (int r = 0; r < k; ++r) {
      for (int j = 0; j < p; ++j) gsl_matrix_set(X, (size_t)r, (size_t)j, cols[r * p + j]);
      gsl_vector_set(y, (size_t)r, ly[r]);
    }
    double chisq;
    if (gsl_multifit_linear(X, y, c, cov, &chisq, w)) st = VF_ESINGULAR;
    if (!st) {
      /* the covariance of gsl_multifit_linear is unscaled: scale by the residual variance */
      const double var = chisq / (k - p);
      *beta = gsl_vector_get(c, 1);
      *beta_error = sqrt(var * gsl_matrix_get(cov, 1, 1));
      *log_prefactor = gsl_vector_get(c, 0);
      *correction = p > 2 ? gsl_vector_get(c, 2) : 0.0;
      if (!isfinite(*beta) || !isfinite(*beta_error)) st = VF_ENONFINITE;
    }
  }
  if (w) gsl_multifit_linear_free(w);
  if (X) gsl_matrix_free(X);
  if (cov) gsl_matrix_free(cov);
  if (y) gsl_vector_free(y);
  if (c) gsl_vector_free(c);
  return st;
}

/* Least squares of log|a - a_c| on [1, log x, sign(a - a_c) x^(1/2), x] (first `p` columns):
 * beta, its standard error, log A and c. */
static int corrected_fit(const double *x, const double *a, int m, double a_c, int p, double *beta,
                         double *beta_error, double *log_prefactor, double *correction) {
  double *cols = malloc((size_t)m * 5 * sizeof *cols);
  if (!cols) return VF_ENOMEM;
  double *ly = cols + 4 * (size_t)m;
  int k = 0;
  for (int i = 0; i < m; ++i) {
    const double d = fabs(a[i] - a_c);
    if (!(x[i] > 0.0 && d > 0.0 && isfinite(d) && isfinite(x[i]))) continue;
    /* the correction changes sign with the branch (a - a_c = +-A x^(1/2) + B x):
     * points from both sides of a fold enter with the sign of a - a_c */
    const double col[4] = {1.0, log(x[i]), copysign(sqrt(x[i]), a[i] - a_c), x[i]};
    for (int j = 0; j < p; ++j) cols[k * p + j] = col[j];
    ly[k++] = log(d);
  }
  const int st = exponent_lsq(k, p, cols, ly, beta, beta_error, log_prefactor, correction);
  free(cols);
  return st;
}

int vf_fit_power_law_corrected(const double *x, const double *a, int m, double a_c, double *beta,
                               double *beta_error, double *prefactor, double *correction) {
  if (!x || !a || m < 4) return VF_EINVAL;
  double b1, e1, l1, c1, b2, e2, l2, c2;
  int st = corrected_fit(x, a, m, a_c, 3, &b1, &e1, &l1, &c1);
  if (st) return st;
  /* one order more when there are points enough; the change of beta between the
   * two orders is the truncation error of the model, added to the statistical one */
  double b = b1, e = e1, l = l1, c = c1;
  if (corrected_fit(x, a, m, a_c, 4, &b2, &e2, &l2, &c2) == VF_OK) {
    b = b2, l = l2, c = c2;
    e = sqrt(e2 * e2 + (b2 - b1) * (b2 - b1));
  }
  if (beta) *beta = b;
  if (beta_error) *beta_error = e;
  if (prefactor) *prefactor = exp(l);
  if (correction) *correction = c;
  return VF_OK;
}

/* Least squares of log|a| on [1, log x, x^q, x^(2q)] (first p columns). */
static int series_fit(const double *x, const double *a, int m, int p, int q, double *beta,
                      double *beta_error, double *log_prefactor) {
  double *cols = malloc((size_t)m * 5 * sizeof *cols);
  if (!cols) return VF_ENOMEM;
  double *ly = cols + 4 * (size_t)m;
  int k = 0;
  for (int i = 0; i < m; ++i) {
    const double d = fabs(a[i]);
    if (!(x[i] > 0.0 && d > 0.0 && isfinite(d) && isfinite(x[i]))) continue;
    const double xq = q == 2 ? x[i] * x[i] : x[i], col[4] = {1.0, log(x[i]), xq, xq * xq};
    for (int j = 0; j < p; ++j) cols[k * p + j] = col[j];
    ly[k++] = log(d);
  }
  double c;
  const int st = exponent_lsq(k, p, cols, ly, beta, beta_error, log_prefactor, &c);
  free(cols);
  return st;
}

/* The fit in the series [1, log x, x^q, x^(2q)] to two orders, the change between them
 * added to the standard error (as in vf_fit_power_law_corrected). */
static int series_power_law(const double *x, const double *a, int m, int q, double *beta,
                            double *beta_error, double *prefactor) {
  if (!x || !a || m < 4) return VF_EINVAL;
  double b1, e1, l1, b2, e2, l2;
  int st = series_fit(x, a, m, 3, q, &b1, &e1, &l1);
  if (st) return st;
  double b = b1, e = e1, l = l1;
  if (series_fit(x, a, m, 4, q, &b2, &e2, &l2) == VF_OK) { /* the next order, as above */
    b = b2, l = l2;
    e = sqrt(e2 * e2 + (b2 - b1) * (b2 - b1));
  }
  if (beta) *beta = b;
  if (beta_error) *beta_error = e;
  if (prefactor) *prefactor = exp(l);
  return VF_OK;
}

int vf_fit_power_law_even(const double *x, const double *a, int m, double *beta, double *beta_error,
                          double *prefactor) {
  return series_power_law(x, a, m, 2, beta, beta_error, prefactor);
}

int vf_fit_power_law_regular(const double *x, const double *a, int m, double *beta,
                             double *beta_error, double *prefactor) {
  return series_power_law(x, a, m, 1, beta, beta_error, prefactor);
}

/* a on the other side at x: the quadratic x(a) through the three points of (xs, as) nearest
 * in x, solved for x by Newton from the nearest one.  x is smooth in a through a fold
 * (a(x) has a square root there).  Returns 0 when x is outside the side's range. */
static int other_side_at(const double *xs, const double *as, int ms, double x, double *a) {
  int i3[3] = {-1, -1, -1};
  double lo = INFINITY, hi = -INFINITY;
  for (int i = 0; i < ms; ++i) {
    lo = fmin(lo, xs[i]), hi = fmax(hi, xs[i]);
    for (int j = 0; j < 3; ++j)
      if (i3[j] < 0 || fabs(xs[i] - x) < fabs(xs[i3[j]] - x)) {
        for (int k = 2; k > j; --k) i3[k] = i3[k - 1];
        i3[j] = i;
        break;
      }
  }
  if (i3[2] < 0 || !(x >= lo && x <= hi)) return 0;
  const double a0 = as[i3[0]], a1 = as[i3[1]], a2 = as[i3[2]];
  const double x0 = xs[i3[0]], x1 = xs[i3[1]], x2 = xs[i3[2]];
  if (a0 == a1 || a1 == a2 || a0 == a2) return 0;
  /* Newton form: q(a) = x0 + d1 (a - a0) + d2 (a - a0)(a - a1) */
  const double d01 = (x1 - x0) / (a1 - a0), d12 = (x2 - x1) / (a2 - a1);
  const double d2 = (d12 - d01) / (a2 - a0);
  const double amin = fmin(a0, fmin(a1, a2)), amax = fmax(a0, fmax(a1, a2));
  const double span = amax - amin;
  double y = a0;
  for (int it = 0; it < 50; ++it) {
    const double q = x0 + d01 * (y - a0) + d2 * (y - a0) * (y - a1) - x;
    const double dq = d01 + d2 * (2 * y - a0 - a1);
    if (!(fabs(dq) > 0.0)) return 0;
    const double step = q / dq;
    y -= step;
    if (!(y >= amin - span && y <= amax + span)) return 0;
    if (fabs(step) <= 1e-14 * (fabs(y) + span)) {
      *a = y;
      return 1;
    }
  }
  return 0;
}

int vf_fit_fold_width(const double *x_paired, const double *a_paired, int m_paired,
                      const double *x_other, const double *a_other, int m_other, double *beta,
                      double *beta_error, double *prefactor, int *pairs) {
  if (!x_paired || !a_paired || !x_other || !a_other || m_paired < 1 || m_other < 3)
    return VF_EINVAL;
  double *cols = malloc((size_t)m_paired * 4 * sizeof *cols);
  if (!cols) return VF_ENOMEM;
  double *ly = cols + 3 * (size_t)m_paired;
  int k = 0;
  for (int i = 0; i < m_paired; ++i) {
    double a;
    if (!(x_paired[i] > 0.0) || !other_side_at(x_other, a_other, m_other, x_paired[i], &a))
      continue;
    const double w = 0.5 * fabs(a_paired[i] - a);
    if (!(w > 0.0) || !isfinite(w)) continue;
    cols[3 * k] = 1.0, cols[3 * k + 1] = log(x_paired[i]), cols[3 * k + 2] = x_paired[i];
    ly[k++] = log(w);
  }
  if (pairs) *pairs = k;
  /* plain, then with the O(x) correction of W = A x^(1/2) (1 + c x): the change of beta
   * between the two is the model's truncation error, added to the statistical one */
  double b1, e1, l1, c1, b2, e2, l2, c2;
  double *plain = malloc((size_t)(k > 0 ? k : 1) * 2 * sizeof *plain);
  int st = plain ? VF_OK : VF_ENOMEM;
  if (!st) {
    for (int r = 0; r < k; ++r) plain[2 * r] = 1.0, plain[2 * r + 1] = cols[3 * r + 1];
    st = exponent_lsq(k, 2, plain, ly, &b1, &e1, &l1, &c1);
  }
  if (!st) {
    double b = b1, e = e1, l = l1;
    if (exponent_lsq(k, 3, cols, ly, &b2, &e2, &l2, &c2) == VF_OK) {
      b = b2, l = l2;
      e = sqrt(e2 * e2 + (b2 - b1) * (b2 - b1));
    }
    if (beta) *beta = b;
    if (beta_error) *beta_error = e;
    if (prefactor) *prefactor = exp(l);
  }
  free(plain);
  free(cols);
  return st;
}

/* ---- a fold solved for directly: Newton on the minimally augmented system ---- */

void vf_fold_options_default(vf_fold_options *o) {
  memset(o, 0, sizeof *o);
  vf_newton_options_default(&o->newton);
  o->lambda_tol = 1e-10;
  o->fd_step = 1e-6;
}

static double norm2(int n, const double *v) {
  double s = 0.0;
  for (int i = 0; i < n; ++i) s += v[i] * v[i];
  return sqrt(s);
}

/* The matrix [[J, col], [row^T, corner]] ((n+1) x (n+1), row-major) into big. */
static void bordered(int n, const double *J, const double *col, const double *row, double corner,
                     double *big) {
  const int m = n + 1;
  for (int i = 0; i < n; ++i) {
    memcpy(big + (size_t)i * m, J + (size_t)i * n, (size_t)n * sizeof *big);
    big[(size_t)i * m + n] = col[i];
  }
  memcpy(big + (size_t)n * m, row, (size_t)n * sizeof *big);
  big[(size_t)n * m + n] = corner;
}

int vf_fold_solve(const vf_residual_system *sys, double *y, double *lambda, const double *direction,
                  double *null_vector, const vf_fold_options *o, vf_fold_report *rep) {
  if (!sys || !y || !lambda || !o || sys->n < 1 || !isfinite(*lambda)) return VF_EINVAL;
  const int n = sys->n, m = n + 1;
  const size_t nn = (size_t)n * n, mm = (size_t)m * m;
  vf_fold_report local;
  vf_fold_report *r = rep ? rep : &local;
  memset(r, 0, sizeof *r);
  double *work = malloc((2 * nn + mm + 12 * (size_t)m) * sizeof *work);
  gsl_permutation *perm = gsl_permutation_alloc((size_t)m);
  gsl_permutation *perm_n = gsl_permutation_alloc((size_t)n);
  if (!work || !perm || !perm_n) {
    free(work);
    if (perm) gsl_permutation_free(perm);
    if (perm_n) gsl_permutation_free(perm_n);
    return VF_ENOMEM;
  }
  double *J = work, *Jh = J + nn, *big = Jh + nn, *x = big + mm, *g = x + m, *jl = g + m;
  double *jlh = jl + m, *b = jlh + m, *c = b + m, *v = c + m, *w = v + m, *step = w + m;
  double *xh = step + m, *gy = xh + m;
  memcpy(x, y, (size_t)n * sizeof *x);
  double lam = *lambda;
  const int maxit = o->newton.max_iterations > 0 ? o->newton.max_iterations : 30;
  const double step_tol = o->newton.step_tol > 0.0 ? o->newton.step_tol : 1e3 * o->newton.tol;
  const double fd = o->fd_step > 0.0 ? o->fd_step : 1e-6;
  int st = VF_ENOCONV, have_border = 0, have_gradient = 0;
  double last_dy = INFINITY, last_dl = INFINITY, gl = 0.0;
  for (int it = 0; it <= maxit; ++it) {
    if (o->newton.cancel && *o->newton.cancel) {
      st = VF_ECANCELLED;
      break;
    }
    int s = sys->residual(sys->ctx, x, lam, g);
    if (s) {
      st = s;
      break;
    }
    const double res = max_abs(n, g);
    if (!(res < INFINITY)) {
      st = VF_ENONFINITE;
      break;
    }
    if (r->n_residuals < VF_NEWTON_HISTORY) r->residual[r->n_residuals++] = res;
    if (it > 0 && res <= o->newton.tol && last_dy <= step_tol &&
        last_dl <= o->lambda_tol * fabs(lam)) {
      st = VF_OK;
      break;
    }
    if (it == maxit) break;
    s = sys->jacobian(sys->ctx, x, lam, J, jl);
    r->jacobians++;
    if (s) {
      st = s;
      break;
    }
    if (!have_border) { /* b = G_lambda; c = direction or G_y^{-1} G_lambda */
      const double nb = norm2(n, jl);
      if (!(nb > 0.0)) {
        st = VF_ESINGULAR;
        break;
      }
      for (int i = 0; i < n; ++i) b[i] = jl[i] / nb;
      if (direction) {
        memcpy(c, direction, (size_t)n * sizeof *c);
      } else {
        memcpy(big, J, nn * sizeof *big);
        memcpy(c, jl, (size_t)n * sizeof *c);
        s = lu_factor(n, big, perm_n);
        if (!s) s = lu_solve(n, big, perm_n, c);
        if (s) {
          st = s;
          break;
        }
      }
      const double nc = norm2(n, c);
      if (!(nc > 0.0) || !isfinite(nc)) {
        st = VF_EINVAL;
        break;
      }
      for (int i = 0; i < n; ++i) c[i] /= nc;
      have_border = 1;
    }
    /* v and w from the bordered system and its transpose (one factorisation) */
    bordered(n, J, b, c, 0.0, big);
    s = lu_factor(m, big, perm);
    for (int i = 0; i < n; ++i) v[i] = w[i] = 0.0;
    v[n] = w[n] = 1.0;
    if (!s) s = lu_solve(m, big, perm, v);
    if (!s) s = lu_solve_transposed(m, big, perm, w);
    if (s) {
      st = s;
      break;
    }
    const double gval = v[n];
    r->test_function = gval;
    /* G_yy(v, .) and G_ylambda v by a forward difference of the Jacobian along v: a
     * second Jacobian, which the iterations that only confirm a point already solved
     * to 10 tol leave out, keeping the last gradient of g (it changes at O(step), so
     * the Newton step's error stays second order) */
    const int reuse = have_gradient && res <= 10.0 * o->newton.tol;
    if (!reuse) {
      const double vmax = max_abs(n, v);
      if (!(vmax > 0.0)) {
        st = VF_ESINGULAR;
        break;
      }
      const double h = fd * fmax(1.0, max_abs(n, x)) / vmax;
      for (int i = 0; i < n; ++i) xh[i] = x[i] + h * v[i];
      s = sys->jacobian(sys->ctx, xh, lam, Jh, jlh);
      r->jacobians++;
      if (s) {
        st = s;
        break;
      }
      for (int k = 0; k < n; ++k) gy[k] = 0.0;
      gl = 0.0;
      for (int i = 0; i < n; ++i) {
        const double wi = w[i] / h;
        if (wi == 0.0) continue;
        const double *a = Jh + (size_t)i * n, *a0 = J + (size_t)i * n;
        for (int k = 0; k < n; ++k) gy[k] -= wi * (a[k] - a0[k]);
        gl -= wi * (jlh[i] - jl[i]);
      }
      have_gradient = 1;
    }
    /* Newton: [[G_y, G_lambda], [g_y, g_lambda]] (dy, dlambda) = -(G, g) */
    bordered(n, J, jl, gy, gl, big);
    s = lu_factor(m, big, perm);
    for (int i = 0; i < n; ++i) step[i] = -g[i];
    step[n] = -gval;
    if (!s) s = lu_solve(m, big, perm, step);
    if (s) {
      st = s;
      break;
    }
    for (int i = 0; i < n; ++i) x[i] += step[i];
    lam += step[n];
    last_dy = max_abs(n, step);
    last_dl = fabs(step[n]);
    if (it < VF_NEWTON_HISTORY) r->lambda_step[it] = last_dl;
    r->iterations = it + 1;
    /* the borders follow the null vectors */
    const double nv = norm2(n, v), nw = norm2(n, w);
    if (nv > 0.0 && nw > 0.0)
      for (int i = 0; i < n; ++i) {
        c[i] = v[i] / nv;
        b[i] = w[i] / nw;
      }
  }
  if (st == VF_OK) {
    memcpy(y, x, (size_t)n * sizeof *y);
    *lambda = lam;
    if (null_vector) {
      const double vmax = max_abs(n, v);
      for (int i = 0; i < n; ++i) null_vector[i] = vmax > 0.0 ? v[i] / vmax : 0.0;
    }
  }
  free(work);
  gsl_permutation_free(perm);
  gsl_permutation_free(perm_n);
  return st;
}
