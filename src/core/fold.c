/* vesiflow: folds solved for directly, and the fold converged in the resolution
 * (fold.h). */
#include "vesiflow/fold.h"
#include "lu_impl.h"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_permute_vector.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "vesiflow/geometry.h"
#include "vesiflow/status.h"

/* b -> A^{-T} b with the factors of vf__lu_factor: P A = L U, so A^T w = b is
 * U^T L^T (P w) = b. */
static int lu_solve_transposed(int m, const double *lu, const gsl_permutation *p, double *b) {
  gsl_matrix_const_view A = gsl_matrix_const_view_array(lu, (size_t)m, (size_t)m);
  gsl_vector_view B = gsl_vector_view_array(b, (size_t)m);
  int st = gsl_blas_dtrsv(CblasUpper, CblasTrans, CblasNonUnit, &A.matrix, &B.vector);
  if (!st) st = gsl_blas_dtrsv(CblasLower, CblasTrans, CblasUnit, &A.matrix, &B.vector);
  if (!st) st = gsl_permute_vector_inverse(p, &B.vector);
  if (st) return VF_ESINGULAR;
  return vf__max_abs(m, b) < INFINITY ? VF_OK : VF_ENONFINITE;
}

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

/* The work of vf_fold_solve: the Jacobians at x and at x + h v, the bordered matrix, the
 * point, the residual, the borders b and c, the null vectors v and w, the gradient of the
 * test function g (gy, gl) and the Newton step. */
typedef struct fold_work {
  int n;
  double *block;
  double *J, *Jh, *big, *x, *g, *jl, *jlh, *b, *c, *v, *w, *step, *xh, *gy;
  double gl;
  gsl_permutation *perm, *perm_n;
} fold_work;

static int fold_work_alloc(fold_work *f, int n) {
  const int m = n + 1;
  const size_t nn = (size_t)n * n, mm = (size_t)m * m;
  f->n = n;
  f->block = malloc((2 * nn + mm + 12 * (size_t)m) * sizeof *f->block);
  f->perm = gsl_permutation_alloc((size_t)m);
  f->perm_n = gsl_permutation_alloc((size_t)n);
  if (!f->block || !f->perm || !f->perm_n) {
    free(f->block);
    if (f->perm) gsl_permutation_free(f->perm);
    if (f->perm_n) gsl_permutation_free(f->perm_n);
    return VF_ENOMEM;
  }
  f->J = f->block, f->Jh = f->J + nn, f->big = f->Jh + nn, f->x = f->big + mm;
  f->g = f->x + m, f->jl = f->g + m, f->jlh = f->jl + m, f->b = f->jlh + m, f->c = f->b + m;
  f->v = f->c + m, f->w = f->v + m, f->step = f->w + m, f->xh = f->step + m;
  f->gy = f->xh + m;
  f->gl = 0.0;
  return VF_OK;
}

static void fold_work_free(fold_work *f) {
  free(f->block);
  gsl_permutation_free(f->perm);
  gsl_permutation_free(f->perm_n);
}

/* The first borders: b = G_lambda; c = direction or G_y^{-1} G_lambda (both normalised). */
static int first_borders(fold_work *f, const double *direction) {
  const int n = f->n;
  const double nb = norm2(n, f->jl);
  if (!(nb > 0.0)) return VF_ESINGULAR;
  for (int i = 0; i < n; ++i) f->b[i] = f->jl[i] / nb;
  if (direction) {
    memcpy(f->c, direction, (size_t)n * sizeof *f->c);
  } else {
    memcpy(f->big, f->J, (size_t)n * n * sizeof *f->big);
    memcpy(f->c, f->jl, (size_t)n * sizeof *f->c);
    int s = vf__lu_factor(n, f->big, f->perm_n);
    if (!s) s = vf__lu_solve(n, f->big, f->perm_n, f->c);
    if (s) return s;
  }
  const double nc = norm2(n, f->c);
  if (!(nc > 0.0) || !isfinite(nc)) return VF_EINVAL;
  for (int i = 0; i < n; ++i) f->c[i] /= nc;
  return VF_OK;
}

/* v and w from the bordered system and its transpose (one factorisation); the test
 * function g is v[n]. */
static int null_vectors(fold_work *f) {
  const int n = f->n, m = n + 1;
  bordered(n, f->J, f->b, f->c, 0.0, f->big);
  int s = vf__lu_factor(m, f->big, f->perm);
  for (int i = 0; i < n; ++i) f->v[i] = f->w[i] = 0.0;
  f->v[n] = f->w[n] = 1.0;
  if (!s) s = vf__lu_solve(m, f->big, f->perm, f->v);
  if (!s) s = lu_solve_transposed(m, f->big, f->perm, f->w);
  return s;
}

/* The gradient of g, -w^T (G_yy(v, .), G_ylambda v), by a forward difference of the
 * Jacobian along v (a step fd relative to x). */
static int test_gradient(const vf_residual_system *sys, fold_work *f, double lam, double fd,
                         vf_fold_report *r) {
  const int n = f->n;
  const double vmax = vf__max_abs(n, f->v);
  if (!(vmax > 0.0)) return VF_ESINGULAR;
  const double h = fd * fmax(1.0, vf__max_abs(n, f->x)) / vmax;
  for (int i = 0; i < n; ++i) f->xh[i] = f->x[i] + h * f->v[i];
  const int s = sys->jacobian(sys->ctx, f->xh, lam, f->Jh, f->jlh);
  r->jacobians++;
  if (s) return s;
  for (int k = 0; k < n; ++k) f->gy[k] = 0.0;
  f->gl = 0.0;
  for (int i = 0; i < n; ++i) {
    const double wi = f->w[i] / h;
    if (wi == 0.0) continue;
    const double *a = f->Jh + (size_t)i * n, *a0 = f->J + (size_t)i * n;
    for (int k = 0; k < n; ++k) f->gy[k] -= wi * (a[k] - a0[k]);
    f->gl -= wi * (f->jlh[i] - f->jl[i]);
  }
  return VF_OK;
}

/* Newton: [[G_y, G_lambda], [g_y, g_lambda]] (dy, dlambda) = -(G, g) into f->step. */
static int fold_newton_step(fold_work *f, double gval) {
  const int n = f->n, m = n + 1;
  bordered(n, f->J, f->jl, f->gy, f->gl, f->big);
  int s = vf__lu_factor(m, f->big, f->perm);
  for (int i = 0; i < n; ++i) f->step[i] = -f->g[i];
  f->step[n] = -gval;
  if (!s) s = vf__lu_solve(m, f->big, f->perm, f->step);
  return s;
}

int vf_fold_solve(const vf_residual_system *sys, double *y, double *lambda, const double *direction,
                  double *null_vector, const vf_fold_options *o, vf_fold_report *rep) {
  if (!sys || !y || !lambda || !o || sys->n < 1 || !isfinite(*lambda)) return VF_EINVAL;
  const int n = sys->n;
  vf_fold_report local;
  vf_fold_report *r = rep ? rep : &local;
  memset(r, 0, sizeof *r);
  fold_work f;
  if (fold_work_alloc(&f, n)) return VF_ENOMEM;
  double *x = f.x, *v = f.v, *step = f.step;
  memcpy(x, y, (size_t)n * sizeof *x);
  double lam = *lambda;
  const int maxit = o->newton.max_iterations > 0 ? o->newton.max_iterations : 30;
  const double step_tol = o->newton.step_tol > 0.0 ? o->newton.step_tol : 1e3 * o->newton.tol;
  const double fd = o->fd_step > 0.0 ? o->fd_step : 1e-6;
  int st = VF_ENOCONV, have_border = 0, have_gradient = 0;
  double last_dy = INFINITY, last_dl = INFINITY;
  for (int it = 0; it <= maxit; ++it) {
    if (o->newton.cancel && *o->newton.cancel) {
      st = VF_ECANCELLED;
      break;
    }
    int s = sys->residual(sys->ctx, x, lam, f.g);
    if (s) {
      st = s;
      break;
    }
    const double res = vf__max_abs(n, f.g);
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
    s = sys->jacobian(sys->ctx, x, lam, f.J, f.jl);
    r->jacobians++;
    if (!s && !have_border) {
      s = first_borders(&f, direction);
      have_border = !s;
    }
    if (!s) s = null_vectors(&f);
    if (s) {
      st = s;
      break;
    }
    const double gval = v[n];
    r->test_function = gval;
    /* the second Jacobian of g's gradient is left out by the iterations that only
     * confirm a point already solved to 10 tol, which keep the last gradient (it
     * changes at O(step), so the Newton step's error stays second order) */
    const int reuse = have_gradient && res <= 10.0 * o->newton.tol;
    if (!reuse) {
      s = test_gradient(sys, &f, lam, fd, r);
      if (s) {
        st = s;
        break;
      }
      have_gradient = 1;
    }
    s = fold_newton_step(&f, gval);
    if (s) {
      st = s;
      break;
    }
    for (int i = 0; i < n; ++i) x[i] += step[i];
    lam += step[n];
    last_dy = vf__max_abs(n, step);
    last_dl = fabs(step[n]);
    if (it < VF_NEWTON_HISTORY) r->lambda_step[it] = last_dl;
    r->iterations = it + 1;
    /* the borders follow the null vectors */
    const double nv = norm2(n, v), nw = norm2(n, f.w);
    if (nv > 0.0 && nw > 0.0)
      for (int i = 0; i < n; ++i) {
        f.c[i] = v[i] / nv;
        f.b[i] = f.w[i] / nw;
      }
  }
  if (st == VF_OK) {
    memcpy(y, x, (size_t)n * sizeof *y);
    *lambda = lam;
    if (null_vector) {
      const double vmax = vf__max_abs(n, v);
      for (int i = 0; i < n; ++i) null_vector[i] = vmax > 0.0 ? v[i] / vmax : 0.0;
    }
  }
  fold_work_free(&f);
  return st;
}
void vf_fold_refine_options_default(vf_fold_refine_options *o) {
  memset(o, 0, sizeof *o);
  vf_stationary_options_default(&o->stationary);
  o->tol = 1e-6;
  o->rate_tol = 1e-11;
  o->estimate_rate_tol = 1e-10;
  vf_continuation_options_default(&o->continuation);
  o->continuation.max_points = 200;
}

static void rung_set(vf_fold_rung *r, int n, double rate, const vf_observables *ob) {
  memset(r, 0, sizeof *r);
  r->n_harmonics = n;
  r->rate = rate;
  r->half_length = ob->half_length;
  r->central_radius = ob->central_radius;
}

/* The differences of the fold from the other resolution. */
static void report_errors(vf_fold_refine_report *r) {
  r->rate_error = fabs(r->compare.rate - r->fold.rate);
  r->length_error = fabs(r->compare.half_length - r->fold.half_length);
  r->radius_error = fabs(r->compare.central_radius - r->fold.central_radius);
  r->change = fabs(r->fold.rate - r->compare.rate) / r->fold.rate;
}

/* The fold solved for directly at N harmonics from `shape` (the fold at another N,
 * resampled) at *rate, after the caller's regauge; on success shape and *rate are the
 * fold at N and ob its observables. */
static int fold_at_harmonics(vf_velocity_fn velocity, void *vctx, const vf_fold_refine_options *o,
                             int N, vf_shape *shape, double *rate, vf_observables *ob,
                             vf_stationary_fold_report *fr) {
  vf_shape sh = *shape;
  int st = vf_shape_resample(&sh, N);
  if (st) return st;
  if (o->regauge) {
    st = o->regauge(o->ctx, &sh);
    if (st) return st;
  }
  double r = *rate;
  st = vf_stationary_fold(velocity, vctx, &sh, &r, &o->stationary, o->rate_tol, fr);
  if (!st) st = vf_geometry_observables(&sh, 0, ob);
  if (st) return st;
  *shape = sh;
  *rate = r;
  return VF_OK;
}

static int fold_observables(void *ctx, const vf_stationary_point *pt) {
  return pt->is_fold ? vf_geometry_observables(pt->shape, 0, ctx) : VF_OK;
}

/* The error estimate of a single rung: the fold found again at 1.5 N, solved for
 * directly from the fold resampled and, should that fail, by continuation from the
 * branch point before it, into r->compare. */
static int fold_estimate(vf_velocity_fn velocity, void *vctx, const vf_fold_refine_options *o,
                         vf_fold_refine_report *r) {
  const int n1 = r->fold.n_harmonics;
  int n2 = (3 * n1 + 1) / 2;
  if (n2 > VF_MAX_HARMONICS) n2 = VF_MAX_HARMONICS;
  if (n2 <= n1) return VF_ERANGE;
  r->compare.n_harmonics = n2;
  vf_observables ob;
  memset(&ob, 0, sizeof ob);
  vf_shape s = r->shape;
  double rate = r->fold.rate;
  vf_stationary_fold_report fr;
  memset(&fr, 0, sizeof fr);
  int st = vf_shape_resample(&s, n2);
  if (!st) {
    st = vf_stationary_fold(velocity, vctx, &s, &rate, &o->stationary, o->estimate_rate_tol, &fr);
    if (!st) st = vf_geometry_observables(&s, 0, &ob);
  }
  if (st && o->before) { /* by continuation from the point before the fold */
    memset(&fr, 0, sizeof fr);
    s = *o->before;
    rate = o->before_rate;
    st = vf_shape_resample(&s, n2);
    if (st) return st;
    vf_stationary_branch_options b;
    vf_stationary_branch_options_default(&b);
    b.stationary = o->stationary;
    b.continuation = o->continuation;
    b.continuation.lambda_end = INFINITY;
    b.continuation.stop_after_folds = 1;
    vf_continuation_report rep;
    st = vf_stationary_continue(velocity, vctx, &s, &rate, &b, fold_observables, &ob, &rep);
    if (st) return st;
    if (rep.folds < 1) return VF_ENOCONV;
    rate = rep.fold_lambda[0];
  }
  if (st) return st;
  if (!(ob.half_length > 0.0)) return VF_ENOCONV;
  rung_set(&r->compare, n2, rate, &ob);
  r->compare.max_normal_velocity = fr.max_normal_velocity;
  r->compare.length_steps = fr.length_steps;
  r->compare.fold_iterations = fr.fold.iterations;
  return VF_OK;
}

int vf_fold_refine_max_harmonics(const vf_fold_refine_options *o, int n_start) {
  if (!o) return n_start;
  if (o->harmonics > 0) { /* the rung and its error estimate's fold at 1.5 N (fold_estimate) */
    const int n2 = (3 * o->harmonics + 1) / 2;
    return n2 < VF_MAX_HARMONICS             ? n2
           : o->harmonics > VF_MAX_HARMONICS ? o->harmonics
                                             : VF_MAX_HARMONICS;
  }
  const int nmax = o->max_harmonics > 0 && o->max_harmonics < VF_MAX_HARMONICS ? o->max_harmonics
                                                                               : VF_MAX_HARMONICS;
  return n_start > nmax ? n_start : nmax;
}

int vf_fold_refine(vf_velocity_fn velocity, void *velocity_ctx, vf_shape *shape, double *rate,
                   const vf_fold_refine_options *o, vf_fold_refine_report *report) {
  if (!velocity || !shape || !rate || !o || !report) return VF_EINVAL;
  vf_fold_refine_report *r = report;
  memset(r, 0, sizeof *r);
  const int target = o->harmonics;
  const double tol = o->tol;
  if (target > 0 ? target < 4 : !(tol > 0.0)) return VF_EINVAL;
  if (!isfinite(*rate)) return VF_ENONFINITE;
  vf_observables ob;
  int st = vf_geometry_observables(shape, 0, &ob);
  if (st) return st;
  r->shape = *shape;
  rung_set(&r->fold, shape->n_harmonics, *rate, &ob);
  r->compare = r->fold;
  const int nmax = o->max_harmonics > 0 && o->max_harmonics < VF_MAX_HARMONICS ? o->max_harmonics
                                                                               : VF_MAX_HARMONICS;
  vf_shape sh = *shape;
  double rate_k = *rate;
  int N = shape->n_harmonics;
  /* the last two differences of rate_c between rungs (relative) and their raises of N */
  double diff_prev = NAN, diff_last = NAN;
  int raise_prev = 0, raise_last = 0;
  for (int k = 0;; ++k) {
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
      if (target > 0) return VF_ERANGE;
      /* a smaller raise than a quarter would compare two nearly equal discretisations
       * and understate the error */
      if (4 * nmax < 5 * N) {
        r->raise_blocked = 1;
        return VF_ERESOLUTION;
      }
      next = nmax;
    }
    vf_stationary_fold_report fr;
    st = fold_at_harmonics(velocity, velocity_ctx, o, next, &sh, &rate_k, &ob, &fr);
    if (st) {
      r->failed_harmonics = next;
      return st;
    }
    r->compare = r->fold; /* the fold before this rung */
    rung_set(&r->fold, next, rate_k, &ob);
    r->fold.max_normal_velocity = fr.max_normal_velocity;
    r->fold.length_steps = fr.length_steps;
    r->fold.fold_iterations = fr.fold.iterations;
    r->shape = sh;
    report_errors(r);
    if (r->n_rungs < VF_FOLD_RUNGS_MAX) r->rungs[r->n_rungs] = r->fold;
    r->n_rungs++;
    const int prev_N = N;
    N = next;
    if (o->rung) {
      st = o->rung(o->ctx, &r->fold, &sh);
      if (st) return st;
    }
    /* rung 0 is the located fold solved for at its own N (no raise), the branch's coarse
     * N: its difference from rung 1 is left out of the prediction too (from a coarse N
     * the differences do not yet fall geometrically: docs/performance.md, folds) */
    if (k > 1) {
      diff_prev = diff_last, raise_prev = raise_last;
      diff_last = r->change, raise_last = N - prev_N;
    }
    if (target > 0) break;
    if (k == 0) continue; /* the same N again */
    if (fabs(r->fold.rate - r->compare.rate) <= tol * r->fold.rate) break;
    if (N >= nmax) return VF_ERESOLUTION;
    if (o->stationary.newton.cancel && *o->stationary.newton.cancel) return VF_ECANCELLED;
  }
  if (target > 0) {
    memset(&r->compare, 0, sizeof r->compare);
    r->rate_error = r->length_error = r->radius_error = r->change = NAN;
    r->estimate_status = fold_estimate(velocity, velocity_ctx, o, r);
    if (!r->estimate_status) report_errors(r);
  }
  *shape = r->shape;
  *rate = r->fold.rate;
  return VF_OK;
}

int vf_fold_branch_maximum(const vf_fold_branch_point *p, int n, int n_harmonics, double *rate,
                           double *length, int *kind) {
  if ((!p && n > 0) || n < 0 || !rate || !length || !kind) return VF_EINVAL;
  int k = -1;
  for (int i = 0; i < n; ++i)
    if (p[i].n_harmonics == n_harmonics && (k < 0 || p[i].rate > p[k].rate)) k = i;
  *kind = 0;
  if (k < 0) return VF_OK;
  *rate = p[k].rate;
  *length = p[k].half_length;
  *kind = 1;
  if (k == 0 || k == n - 1 || p[k - 1].n_harmonics != n_harmonics ||
      p[k + 1].n_harmonics != n_harmonics)
    return VF_OK;
  const double x0 = p[k - 1].half_length, y0 = p[k - 1].rate, x1 = p[k].half_length, y1 = p[k].rate,
               x2 = p[k + 1].half_length, y2 = p[k + 1].rate;
  /* divided differences: y = y1 + d1 (x - x1) + d2 (x - x1)(x - x0) */
  const double d01 = (y1 - y0) / (x1 - x0), d12 = (y2 - y1) / (x2 - x1);
  const double d2 = (d12 - d01) / (x2 - x0);
  if (!(d2 < 0.0) || !isfinite(d2)) return VF_OK;
  /* y = y1 + d01 (x - x1) + d2 (x - x1)(x - x0): y' = d01 + d2 (2x - x1 - x0) = 0 */
  const double xm = 0.5 * (x0 + x1) - d01 / (2.0 * d2);
  if (!(xm >= fmin(x0, x2) && xm <= fmax(x0, x2))) return VF_OK;
  *length = xm;
  *rate = y1 + d01 * (xm - x1) + d2 * (xm - x1) * (xm - x0);
  *kind = 2;
  return VF_OK;
}
