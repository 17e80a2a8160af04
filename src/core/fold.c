/* vesiflow: a fold solved for directly, by Newton on the minimally augmented system
 * (see continuation.h). */
#include "vesiflow/continuation.h"
#include "vesiflow/status.h"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_permute_vector.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void vf_fold_options_default(vf_fold_options *o) {
  memset(o, 0, sizeof *o);
  vf_newton_options_default(&o->newton);
  o->lambda_tol = 1e-10;
  o->fd_step = 1e-6;
}

static double max_abs(int n, const double *v) {
  double m = 0.0;
  for (int i = 0; i < n; ++i) {
    if (!isfinite(v[i])) return INFINITY;
    m = fmax(m, fabs(v[i]));
  }
  return m;
}

static double norm2(int n, const double *v) {
  double s = 0.0;
  for (int i = 0; i < n; ++i) s += v[i] * v[i];
  return sqrt(s);
}

/* LU factors of the m x m row-major a (overwritten); a numerically singular pivot
 * (below 1e-15 of the largest) is VF_ESINGULAR. */
static int lu_factor(int m, double *a, gsl_permutation *p) {
  gsl_matrix_view A = gsl_matrix_view_array(a, (size_t)m, (size_t)m);
  int sign;
  if (gsl_linalg_LU_decomp(&A.matrix, p, &sign)) return VF_ESINGULAR;
  double big = 0.0, small = INFINITY;
  for (int i = 0; i < m; ++i) {
    const double d = fabs(a[(size_t)i * m + i]);
    big = fmax(big, d);
    small = fmin(small, d);
  }
  return small > 1e-15 * big ? VF_OK : VF_ESINGULAR;
}

/* b -> A^{-1} b (transposed: A^{-T} b) with the factors of lu_factor. */
static int lu_solve(int m, const double *lu, const gsl_permutation *p, int transposed, double *b) {
  gsl_matrix_const_view A = gsl_matrix_const_view_array(lu, (size_t)m, (size_t)m);
  gsl_vector_view B = gsl_vector_view_array(b, (size_t)m);
  int st;
  if (transposed) { /* P A = L U: A^T w = b is U^T L^T (P w) = b */
    st = gsl_blas_dtrsv(CblasUpper, CblasTrans, CblasNonUnit, &A.matrix, &B.vector);
    if (!st) st = gsl_blas_dtrsv(CblasLower, CblasTrans, CblasUnit, &A.matrix, &B.vector);
    if (!st) st = gsl_permute_vector_inverse(p, &B.vector);
  } else {
    st = gsl_linalg_LU_svx(&A.matrix, p, &B.vector);
  }
  if (st) return VF_ESINGULAR;
  return max_abs(m, b) < INFINITY ? VF_OK : VF_ENONFINITE;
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
  int st = VF_ENOCONV, have_border = 0;
  double last_dy = INFINITY, last_dl = INFINITY;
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
        if (!s) s = lu_solve(n, big, perm_n, 0, c);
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
    if (!s) s = lu_solve(m, big, perm, 0, v);
    if (!s) s = lu_solve(m, big, perm, 1, w);
    if (s) {
      st = s;
      break;
    }
    const double gval = v[n];
    r->test_function = gval;
    /* G_yy(v, .) and G_ylambda v by a forward difference of the Jacobian along v */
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
    double gl = 0.0;
    for (int i = 0; i < n; ++i) {
      const double wi = w[i] / h;
      if (wi == 0.0) continue;
      const double *a = Jh + (size_t)i * n, *a0 = J + (size_t)i * n;
      for (int k = 0; k < n; ++k) gy[k] -= wi * (a[k] - a0[k]);
      gl -= wi * (jlh[i] - jl[i]);
    }
    /* Newton: [[G_y, G_lambda], [g_y, g_lambda]] (dy, dlambda) = -(G, g) */
    bordered(n, J, jl, gy, gl, big);
    s = lu_factor(m, big, perm);
    for (int i = 0; i < n; ++i) step[i] = -g[i];
    step[n] = -gval;
    if (!s) s = lu_solve(m, big, perm, 0, step);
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
