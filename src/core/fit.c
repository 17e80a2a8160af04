/* vesiflow: least-squares power laws and fold widths (see fit.h). */
#include "vesiflow/fit.h"
#include "gsl_guard_impl.h"
#include "vesiflow/status.h"

#include <gsl/gsl_multifit.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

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
