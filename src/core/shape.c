/* vesiflow: Fourier shape: construction, evaluation, resampling, contour fit. */
#include "vesiflow/shape.h"
#include "gauss_impl.h"
#include "gsl_guard_impl.h"
#include "vesiflow/gauge.h"
#include "vesiflow/status.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_multifit.h>
#include <gsl/gsl_roots.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static int harmonics_ok(int n) { return n >= 1 && n <= VF_MAX_HARMONICS; }

int vf_shape_init(vf_shape *shape, int n_harmonics, int symmetric) {
  if (!shape) return VF_EINVAL;
  if (n_harmonics < 1) return VF_EINVAL;
  if (!harmonics_ok(n_harmonics)) return VF_ERANGE;
  memset(shape, 0, sizeof *shape);
  shape->n_harmonics = n_harmonics;
  shape->symmetric = symmetric ? 1 : 0;
  return VF_OK;
}

int vf_shape_sphere(vf_shape *shape, double radius, int n_harmonics) {
  if (!(radius > 0.0) || !isfinite(radius)) return VF_EINVAL;
  vf_shape s;
  int st = vf_shape_init(&s, n_harmonics, 1);
  if (st) return st;
  /* P = r sin(pi tau) = P_1 2 sin(pi tau), Z = r cos(pi tau) = Z_1 2 cos(pi tau). */
  s.rho[1] = 0.5 * radius;
  s.z[1] = 0.5 * radius;
  *shape = s;
  return VF_OK;
}

/* Spheroid with equatorial semi-axis a and polar semi-axis c = q a:
 * area and volume in closed form, reduced volume as a function of q alone. */
static double spheroid_area_over_a2(double q) {
  if (fabs(q - 1.0) < 1e-6) {
    /* Series in d = q - 1 of 2 pi (1 + q * asin(ecc)/ecc) (prolate) /
     * 2 pi (1 + q^2 atanh(ecc)/ecc) (oblate) to O(d^3), avoiding 0/0. */
    double d = q - 1.0;
    return 4.0 * M_PI * (1.0 + 2.0 * d / 3.0 + d * d / 15.0);
  }
  if (q > 1.0) { /* prolate: e = sqrt(1 - 1/q^2) */
    double ecc = sqrt(1.0 - 1.0 / (q * q));
    return 2.0 * M_PI * (1.0 + q * asin(ecc) / ecc);
  }
  /* oblate: e = sqrt(1 - q^2) */
  double ecc = sqrt(1.0 - q * q);
  return 2.0 * M_PI * (1.0 + q * q * atanh(ecc) / ecc);
}

static double spheroid_reduced_volume(double q) {
  double area = spheroid_area_over_a2(q);
  double volume = 4.0 * M_PI * q / 3.0;
  return volume / (4.0 * M_PI / 3.0 * pow(area / (4.0 * M_PI), 1.5));
}

struct spheroid_target {
  double v;
};

static double spheroid_residual(double logq, void *p) {
  const struct spheroid_target *t = p;
  return spheroid_reduced_volume(exp(logq)) - t->v;
}

int vf_shape_spheroid(vf_shape *shape, double reduced_volume, int oblate, int n_harmonics,
                      double *axis_ratio) {
  double v = reduced_volume;
  if (!isfinite(v) || !(v > 0.0) || v > 1.0) return VF_EINVAL;
  if (!harmonics_ok(n_harmonics)) return n_harmonics < 1 ? VF_EINVAL : VF_ERANGE;
  double q = 1.0;
  if (v < 1.0) {
    /* v(q) is monotone on each side of q = 1; bracket in log q. */
    struct spheroid_target t = {v};
    gsl_function f = {spheroid_residual, &t};
    double lo = oblate ? -40.0 : 0.0, hi = oblate ? 0.0 : 40.0;
    const double f_lo = spheroid_residual(lo, &t), f_hi = spheroid_residual(hi, &t);
    /* the tests of gsl_root_fsolver_set: finite values of opposite signs */
    if (!isfinite(f_lo) || !isfinite(f_hi)) return VF_ENONFINITE;
    if (f_lo * f_hi > 0.0) return VF_EDOMAIN;
    gsl_root_fsolver *solver = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
    if (!solver) return VF_ENOMEM;
    int st = gsl_root_fsolver_set(solver, &f, lo, hi);
    double root = 0.0;
    for (int it = 0; it < 200 && st == GSL_SUCCESS; ++it) {
      st = gsl_root_fsolver_iterate(solver);
      if (st) break;
      lo = gsl_root_fsolver_x_lower(solver);
      hi = gsl_root_fsolver_x_upper(solver);
      root = gsl_root_fsolver_root(solver);
      if (hi - lo < 4e-16 * (1.0 + fabs(root))) break;
    }
    gsl_root_fsolver_free(solver);
    if (st) return VF_ENOCONV;
    q = exp(root);
  }
  /* Volume-equivalent radius 1: a^2 c = 1. */
  double a = pow(q, -1.0 / 3.0), c = q * a;
  vf_shape s;
  int st = vf_shape_init(&s, n_harmonics, 1);
  if (st) return st;
  s.rho[1] = 0.5 * a;
  s.z[1] = 0.5 * c;
  *shape = s;
  if (axis_ratio) *axis_ratio = q;
  return VF_OK;
}

int vf_shape_resample(vf_shape *shape, int n_harmonics) {
  if (!shape) return VF_EINVAL;
  if (!harmonics_ok(n_harmonics)) return n_harmonics < 1 ? VF_EINVAL : VF_ERANGE;
  for (int j = n_harmonics + 1; j <= VF_MAX_HARMONICS; ++j) shape->rho[j] = shape->z[j] = 0.0;
  shape->n_harmonics = n_harmonics;
  return VF_OK;
}

int vf_shape_scale(vf_shape *shape, double factor) {
  if (!shape || !(factor > 0.0) || !isfinite(factor)) return VF_EINVAL;
  for (int j = 0; j <= shape->n_harmonics; ++j) {
    shape->rho[j] *= factor;
    shape->z[j] *= factor;
  }
  return VF_OK;
}

int vf_shape_is_finite(const vf_shape *shape) {
  for (int j = 0; j <= shape->n_harmonics; ++j)
    if (!isfinite(shape->rho[j]) || !isfinite(shape->z[j])) return 0;
  return 1;
}

int vf_shape_curve_alloc(vf_shape_curve *curve, int n) {
  if (!curve || n < 1) return VF_EINVAL;
  memset(curve, 0, sizeof *curve);
  double *block = calloc((size_t)11 * (size_t)n, sizeof *block);
  if (!block) return VF_ENOMEM;
  curve->n = n;
  curve->tau = block;
  for (int k = 0; k < 5; ++k) {
    curve->rho[k] = block + (size_t)(1 + k) * n;
    curve->z[k] = block + (size_t)(6 + k) * n;
  }
  return VF_OK;
}

void vf_shape_curve_free(vf_shape_curve *curve) {
  if (!curve) return;
  free(curve->tau);
  memset(curve, 0, sizeof *curve);
}

int vf_shape_eval(const vf_shape *shape, const double *tau, int n, int max_order,
                  vf_shape_curve *curve) {
  if (!shape || !tau || !curve || n < 1 || n > curve->n || max_order < 0 || max_order > 4)
    return VF_EINVAL;
  const int N = shape->n_harmonics;
  const int step = shape->symmetric ? 2 : 1;
  curve->max_order = max_order;
  for (int i = 0; i < n; ++i) {
    const double t = tau[i];
    curve->tau[i] = t;
    double r[5] = {0}, zz[5] = {shape->z[0], 0, 0, 0, 0};
    /* sin(pi j t), cos(pi j t) by the angle-addition recurrence (error O(j eps)). */
    const double th = M_PI * t, s1 = sin(th), c1 = cos(th);
    const double ss = shape->symmetric ? 2.0 * s1 * c1 : s1; /* sin/cos of the step angle */
    const double cs = shape->symmetric ? c1 * c1 - s1 * s1 : c1;
    double sj = s1, cj = c1;
    for (int j = 1; j <= N; j += step) {
      const double k = M_PI * j, a = 2.0 * shape->rho[j], b = 2.0 * shape->z[j];
      double kp = 1.0;
      /* d^m/dt^m sin = k^m sin(th + m pi/2); cos likewise. */
      const double sv[4] = {sj, cj, -sj, -cj};
      const double cv[4] = {cj, -sj, -cj, sj};
      for (int m = 0; m <= max_order; ++m) {
        r[m] += a * kp * sv[m & 3];
        zz[m] += b * kp * cv[m & 3];
        kp *= k;
      }
      const double sn = sj * cs + cj * ss, cn = cj * cs - sj * ss;
      sj = sn;
      cj = cn;
    }
    for (int m = 0; m <= max_order; ++m) {
      curve->rho[m][i] = r[m];
      curve->z[m][i] = zz[m];
    }
  }
  return VF_OK;
}

int vf_shape_point(const vf_shape *shape, double tau, double *rho, double *z, double *rho_tau,
                   double *z_tau) {
  double buf[11];
  vf_shape_curve c;
  c.n = 1;
  c.tau = buf;
  for (int k = 0; k < 5; ++k) {
    c.rho[k] = buf + 1 + k;
    c.z[k] = buf + 6 + k;
  }
  int st = vf_shape_eval(shape, &tau, 1, 1, &c);
  if (st) return st;
  if (rho) *rho = c.rho[0][0];
  if (z) *z = c.z[0][0];
  if (rho_tau) *rho_tau = c.rho[1][0];
  if (z_tau) *z_tau = c.z[1][0];
  return VF_OK;
}

/* The linear least-squares fit of the series at given parameters t_k of the points. */
static int fit_at_parameters(vf_shape *shape, const double *t, const double *rho, const double *z,
                             int m, int n_harmonics, int symmetric) {
  const int step = symmetric ? 2 : 1;
  const int nr = (n_harmonics + (symmetric ? 1 : 0)) / step; /* sine terms used */
  const int nz = nr + (symmetric ? 0 : 1);                   /* cosine terms (+ Z_0) */
  int st = VF_OK;
  gsl_matrix *X = gsl_matrix_alloc((size_t)m, (size_t)nz);
  gsl_vector *y = gsl_vector_alloc((size_t)m), *c = gsl_vector_alloc((size_t)nz);
  gsl_matrix *cov = gsl_matrix_alloc((size_t)nz, (size_t)nz);
  gsl_multifit_linear_workspace *w = gsl_multifit_linear_alloc((size_t)m, (size_t)nz);
  if (!X || !y || !c || !cov || !w) {
    st = VF_ENOMEM;
    goto done;
  }
  vf_shape s;
  vf_shape_init(&s, n_harmonics, symmetric);
  double chisq;
  /* rho: sine series */
  gsl_matrix_view Xr = gsl_matrix_submatrix(X, 0, 0, (size_t)m, (size_t)nr);
  gsl_vector_view cr = gsl_vector_subvector(c, 0, (size_t)nr);
  gsl_matrix_view covr = gsl_matrix_submatrix(cov, 0, 0, (size_t)nr, (size_t)nr);
  gsl_multifit_linear_workspace *wr = gsl_multifit_linear_alloc((size_t)m, (size_t)nr);
  if (!wr) {
    st = VF_ENOMEM;
    goto done;
  }
  for (int k = 0; k < m; ++k) {
    for (int q = 0; q < nr; ++q) {
      int j = symmetric ? 2 * q + 1 : q + 1;
      gsl_matrix_set(&Xr.matrix, (size_t)k, (size_t)q, 2.0 * sin(M_PI * j * t[k]));
    }
    gsl_vector_set(y, (size_t)k, rho[k]);
  }
  if (gsl_multifit_linear(&Xr.matrix, y, &cr.vector, &covr.matrix, &chisq, wr)) st = VF_ESINGULAR;
  gsl_multifit_linear_free(wr);
  if (st) goto done;
  for (int q = 0; q < nr; ++q) s.rho[symmetric ? 2 * q + 1 : q + 1] = gsl_vector_get(c, (size_t)q);
  /* z: cosine series (with Z_0 unless symmetric) */
  for (int k = 0; k < m; ++k) {
    for (int q = 0; q < nz; ++q) {
      int j = symmetric ? 2 * q + 1 : q;
      gsl_matrix_set(X, (size_t)k, (size_t)q, j == 0 ? 1.0 : 2.0 * cos(M_PI * j * t[k]));
    }
    gsl_vector_set(y, (size_t)k, z[k]);
  }
  if (gsl_multifit_linear(X, y, c, cov, &chisq, w)) {
    st = VF_ESINGULAR;
    goto done;
  }
  for (int q = 0; q < nz; ++q) s.z[symmetric ? 2 * q + 1 : q] = gsl_vector_get(c, (size_t)q);
  if (!vf_shape_is_finite(&s)) {
    st = VF_ENONFINITE;
    goto done;
  }
  *shape = s;
done:
  gsl_matrix_free(X);
  gsl_vector_free(y);
  gsl_vector_free(c);
  gsl_matrix_free(cov);
  gsl_multifit_linear_free(w);
  return st;
}

int vf_shape_fit_contour(vf_shape *shape, const double *rho, const double *z, int m,
                         int n_harmonics, int symmetric) {
  if (!shape || !rho || !z) return VF_EINVAL;
  if (!harmonics_ok(n_harmonics)) return n_harmonics < 1 ? VF_EINVAL : VF_ERANGE;
  const int step = symmetric ? 2 : 1;
  const int nr = (n_harmonics + (symmetric ? 1 : 0)) / step; /* sine terms used */
  const int nz = nr + (symmetric ? 0 : 1);                   /* cosine terms (+ Z_0) */
  if (m < 2 || m < nz + 2) return VF_EINVAL;
  for (int k = 0; k < m; ++k)
    if (!isfinite(rho[k]) || !isfinite(z[k])) return VF_ENONFINITE;
  /* Normalised chord length as the parameter. */
  double *t = malloc((size_t)m * sizeof *t);
  if (!t) return VF_ENOMEM;
  t[0] = 0.0;
  for (int k = 1; k < m; ++k) t[k] = t[k - 1] + hypot(rho[k] - rho[k - 1], z[k] - z[k - 1]);
  if (!(t[m - 1] > 0.0)) {
    free(t);
    return VF_EINVAL;
  }
  if (!isfinite(t[m - 1])) { /* the chord length overflowed: no finite fit */
    free(t);
    return VF_ENONFINITE;
  }
  for (int k = 1; k < m; ++k) t[k] /= t[m - 1];
  const int st = fit_at_parameters(shape, t, rho, z, m, n_harmonics, symmetric);
  free(t);
  return st;
}

/* R, R_t and R_tt of the series at the parameter t in [0, 1] (t = tau). */
static void series_point(const vf_shape *s, double t, double r[3], double zz[3]) {
  r[0] = r[1] = r[2] = 0.0;
  zz[0] = s->z[0];
  zz[1] = zz[2] = 0.0;
  for (int j = 1; j <= s->n_harmonics; ++j) {
    const double w = M_PI * j, sj = sin(w * t), cj = cos(w * t);
    r[0] += 2.0 * s->rho[j] * sj;
    r[1] += 2.0 * s->rho[j] * w * cj;
    r[2] -= 2.0 * s->rho[j] * w * w * sj;
    zz[0] += 2.0 * s->z[j] * cj;
    zz[1] -= 2.0 * s->z[j] * w * sj;
    zz[2] -= 2.0 * s->z[j] * w * w * cj;
  }
}

/* The parameter of the point of the curve nearest p, from t (Newton on (R - p) . R_t). */
static double foot_point(const vf_shape *s, double t, double pr, double pz) {
  for (int it = 0; it < 8; ++it) {
    double r[3], zz[3];
    series_point(s, t, r, zz);
    const double dr = r[0] - pr, dz = zz[0] - pz;
    const double f = dr * r[1] + dz * zz[1], speed2 = r[1] * r[1] + zz[1] * zz[1];
    double fp = speed2 + dr * r[2] + dz * zz[2];
    if (!(fp > 0.25 * speed2)) fp = speed2;
    if (!(speed2 > 0.0)) break;
    const double tn = fmin(1.0, fmax(0.0, t - f / fp));
    const int done = fabs(tn - t) < 1e-15;
    t = tn;
    if (done) break;
  }
  return t;
}

/* The points' first parameters t: the chord length, with the distances of the end
 * points from the axis as the stretches to the poles, mapped to the graded
 * parametrisation below; *total, the chord length to the poles. */
static int chord_parameters(const double *rho, const double *z, int m, double *t, double *total) {
  t[0] = rho[0];
  for (int k = 1; k < m; ++k) t[k] = t[k - 1] + hypot(rho[k] - rho[k - 1], z[k] - z[k - 1]);
  const double tot = t[m - 1] + rho[m - 1];
  *total = tot;
  if (!(tot > 0.0) || !isfinite(tot)) return tot > 0.0 ? VF_ENONFINITE : VF_EINVAL;
  /* the arc length s(t) of the program's graded parametrisation (the node speed
   * proportional to 1 - G cos^2(pi t), G = 0.8: vf_shape_reparametrise), whose series
   * converge fast on prolates and tubes with bulbous ends; t_k from s_k by Newton */
  const double G = 0.8;
  for (int k = 0; k < m; ++k) {
    const double sk = t[k] / tot;
    double tk = sk;
    for (int it = 0; it < 50; ++it) {
      const double f =
          (tk - G * (0.5 * tk + sin(2.0 * M_PI * tk) / (4.0 * M_PI))) / (1.0 - 0.5 * G) - sk;
      const double fp = (1.0 - G * cos(M_PI * tk) * cos(M_PI * tk)) / (1.0 - 0.5 * G);
      const double tn = fmin(1.0, fmax(0.0, tk - f / fp));
      if (fabs(tn - tk) < 1e-16) break;
      tk = tn;
    }
    t[k] = tk;
  }
  return VF_OK;
}

/* The start from a fit at another N: its coefficients, each point at its nearest point
 * of it on a scan of the curve (the Gauss-Newton loop's foot points refine it). */
static int start_from_fit(const vf_shape *start, int n_harmonics, const double *rho,
                          const double *z, int m, double *t, vf_shape *s) {
  *s = *start;
  int st = vf_shape_resample(s, n_harmonics);
  const int scan = 4 * m < 4096 ? 4 * m : 4096;
  double *cs = st ? NULL : malloc(2 * ((size_t)scan + 1) * sizeof *cs);
  if (!st && !cs) st = VF_ENOMEM;
  for (int q = 0; q <= scan && !st; ++q) {
    double r[3], zz[3];
    series_point(s, (double)q / scan, r, zz);
    cs[2 * q] = r[0];
    cs[2 * q + 1] = zz[0];
  }
  for (int k = 0; k < m && !st; ++k) {
    double best_d = INFINITY;
    int best_q = 0;
    for (int q = 0; q <= scan; ++q) {
      const double dr = cs[2 * q] - rho[k], dz = cs[2 * q + 1] - z[k], d = dr * dr + dz * dz;
      if (d < best_d) best_d = d, best_q = q;
    }
    t[k] = (double)best_q / scan;
  }
  free(cs);
  return st;
}

/* The linearised distances of one Gauss-Newton step: X c = y for the coefficients'
 * step c (nr rho and nz z harmonics), two rows per point. */
typedef struct fit_system {
  int nr, nz, symmetric;
  gsl_matrix *X, *cov;
  gsl_vector *y, *c;
  gsl_multifit_linear_workspace *w;
} fit_system;

static int fit_system_alloc(fit_system *f, int m, int nr, int nz, int symmetric) {
  const size_t nc = (size_t)(nr + nz);
  f->nr = nr;
  f->nz = nz;
  f->symmetric = symmetric;
  f->X = gsl_matrix_alloc(2 * (size_t)m, nc);
  f->cov = gsl_matrix_alloc(nc, nc);
  f->y = gsl_vector_alloc(2 * (size_t)m);
  f->c = gsl_vector_alloc(nc);
  f->w = gsl_multifit_linear_alloc(2 * (size_t)m, nc);
  return f->X && f->cov && f->y && f->c && f->w ? VF_OK : VF_ENOMEM;
}

static void fit_system_free(fit_system *f) {
  gsl_matrix_free(f->X);
  gsl_matrix_free(f->cov);
  gsl_vector_free(f->y);
  gsl_vector_free(f->c);
  gsl_multifit_linear_free(f->w);
}

/* Each point's parameter at its foot point on the curve s, and its rows: the normal
 * distance to cut, the motion along the curve only weighed lightly (it reparametrises,
 * which costs no distance).  Returns the sum of the squared distances. */
static double fit_rows(const vf_shape *s, const double *rho, const double *z, int m, double *t,
                       const fit_system *f) {
  const double tangential = 0.02;
  const int nr = f->nr, nz = f->nz, symmetric = f->symmetric;
  gsl_matrix *X = f->X;
  gsl_vector *y = f->y;
  double sum = 0.0;
  for (int k = 0; k < m; ++k) {
    t[k] = foot_point(s, t[k], rho[k], z[k]);
    double r[3], zz[3];
    series_point(s, t[k], r, zz);
    const double sp = hypot(r[1], zz[1]);
    const double nrh = sp > 0.0 ? -zz[1] / sp : 0.0, nzz = sp > 0.0 ? r[1] / sp : 0.0;
    const double trh = sp > 0.0 ? r[1] / sp : 0.0, tzz = sp > 0.0 ? zz[1] / sp : 0.0;
    const double dr = r[0] - rho[k], dz = zz[0] - z[k], dn = dr * nrh + dz * nzz;
    sum += dr * dr + dz * dz;
    for (int q = 0; q < nr; ++q) { /* P_j moves rho by 2 sin(pi j t) */
      const int j = symmetric ? 2 * q + 1 : q + 1;
      const double b = 2.0 * sin(M_PI * j * t[k]);
      gsl_matrix_set(X, 2 * (size_t)k, (size_t)q, b * nrh);
      gsl_matrix_set(X, 2 * (size_t)k + 1, (size_t)q, tangential * b * trh);
    }
    for (int q = 0; q < nz; ++q) { /* Z_j moves z by 2 cos(pi j t) (Z_0 by 1) */
      const int j = symmetric ? 2 * q + 1 : q;
      const double b = j ? 2.0 * cos(M_PI * j * t[k]) : 1.0;
      gsl_matrix_set(X, 2 * (size_t)k, (size_t)(nr + q), b * nzz);
      gsl_matrix_set(X, 2 * (size_t)k + 1, (size_t)(nr + q), tangential * b * tzz);
    }
    gsl_vector_set(y, 2 * (size_t)k, -dn);
    gsl_vector_set(y, 2 * (size_t)k + 1, 0.0);
  }
  return sum;
}

/* The least-squares step of the rows, added to the coefficients of s. */
static int fit_step(const fit_system *f, vf_shape *s) {
  const int nr = f->nr, nz = f->nz, symmetric = f->symmetric;
  double chisq;
  if (gsl_multifit_linear(f->X, f->y, f->c, f->cov, &chisq, f->w)) return VF_ESINGULAR;
  for (int q = 0; q < nr; ++q)
    s->rho[symmetric ? 2 * q + 1 : q + 1] += gsl_vector_get(f->c, (size_t)q);
  for (int q = 0; q < nz; ++q)
    s->z[symmetric ? 2 * q + 1 : q] += gsl_vector_get(f->c, (size_t)(nr + q));
  return VF_OK;
}

int vf_shape_fit_points(vf_shape *shape, const double *rho, const double *z, int m, int n_harmonics,
                        int symmetric, const vf_shape *start, double *residual) {
  if (!shape || !rho || !z) return VF_EINVAL;
  if (!harmonics_ok(n_harmonics)) return n_harmonics < 1 ? VF_EINVAL : VF_ERANGE;
  const int step = symmetric ? 2 : 1;
  const int nr = (n_harmonics + (symmetric ? 1 : 0)) / step, nz = nr + (symmetric ? 0 : 1);
  if (m < nz + 2) return VF_EINVAL;
  for (int k = 0; k < m; ++k)
    if (!isfinite(rho[k]) || !isfinite(z[k]) || rho[k] < 0.0) return VF_ENONFINITE;
  double *t = malloc((size_t)m * sizeof *t);
  if (!t) return VF_ENOMEM;
  double total;
  int st = chord_parameters(rho, z, m, t, &total);
  if (st) {
    free(t);
    return st;
  }
  vf_shape s;
  if (start && start->symmetric == symmetric && vf_shape_is_finite(start))
    st = start_from_fit(start, n_harmonics, rho, z, m, t, &s);
  else
    st = fit_at_parameters(&s, t, rho, z, m, n_harmonics, symmetric);
  fit_system f;
  const int fst = fit_system_alloc(&f, m, nr, nz, symmetric);
  if (!st) st = fst;
  /* Gauss-Newton on the distances, the best fit kept */
  double rms = INFINITY, best = INFINITY;
  vf_shape keep = s;
  for (int it = 0; it < 60 && !st; ++it) {
    rms = sqrt(fit_rows(&s, rho, z, m, t, &f) / m);
    const int settled = it > 3 && rms > (1.0 - 1e-4) * best; /* falling by < 1e-4 a step */
    if (rms < best) {
      best = rms;
      keep = s;
    } else if (it > 1)
      break; /* no longer falling: the best is kept */
    if (settled || !(rms > 1e-15 * total)) break;
    st = fit_step(&f, &s);
  }
  fit_system_free(&f);
  free(t);
  if (st) return st;
  if (!vf_shape_is_finite(&keep) || !isfinite(best)) return VF_ENONFINITE;
  *shape = keep;
  if (residual) *residual = best;
  return VF_OK;
}

/* |R_tau| at tau. */
static double shape_speed(const vf_shape *s, double tau) {
  double pt, zt;
  vf_shape_point(s, tau, NULL, NULL, &pt, &zt);
  return hypot(pt, zt);
}

int vf_shape_parametrisation_error(const vf_shape *shape, double grading, double *error) {
  vf_gauge_profile g;
  vf_gauge_profile_graded(&g, grading);
  return vf_shape_parametrisation_error_profile(shape, &g, error);
}

int vf_shape_parametrisation_error_profile(const vf_shape *shape, const vf_gauge_profile *profile,
                                           double *error) {
  if (!shape || !error || vf_gauge_profile_check(profile)) return VF_EINVAL;
  if (!vf_shape_is_finite(shape)) return VF_ENONFINITE;
  const int M = 8 * shape->n_harmonics + 64;
  /* meridian length by Gauss-Legendre on M cells, then the speed at the cell
   * midpoints against L psi(tau) / int psi (gauge.h) */
  double L = 0.0, norm = 0.0;
  for (int k = 0; k < M; ++k)
    for (int q = 0; q < 8; ++q) {
      const double tau = (k + 0.5 + 0.5 * gauss_x[q]) / M;
      L += 0.5 * gauss_w[q] * shape_speed(shape, tau) / M;
      norm += 0.5 * gauss_w[q] * vf_gauge_profile_density(profile, tau) / M;
    }
  if (!(L > 0.0 && isfinite(L))) return VF_EBADSHAPE;
  double e = 0.0;
  for (int k = 0; k < M; ++k) {
    const double tau = (k + 0.5) / M;
    const double target = L * vf_gauge_profile_density(profile, tau) / norm;
    e = fmax(e, fabs(shape_speed(shape, tau) / target - 1.0));
  }
  *error = e;
  return VF_OK;
}

int vf_shape_reparametrise(vf_shape *shape, double grading) {
  vf_gauge_profile g;
  vf_gauge_profile_graded(&g, grading);
  return vf_shape_reparametrise_profile(shape, &g);
}

int vf_shape_reparametrise_profile(vf_shape *shape, const vf_gauge_profile *profile) {
  if (!shape || vf_gauge_profile_check(profile)) return VF_EINVAL;
  if (!vf_shape_is_finite(shape)) return VF_ENONFINITE;
  /* A curve already in the parametrisation (a stationary state of the same gauge,
   * or the output of this function) is left alone: resampling it again would only
   * add its truncation error, which near a fold is enough to stop Newton. */
  double deviation;
  int st0 = vf_shape_parametrisation_error_profile(shape, profile, &deviation);
  if (st0) return st0;
  if (deviation < VF_REPARAMETRISE_THRESHOLD) return VF_OK;
  const int N = shape->n_harmonics, M = 8 * N + 64, G = 8; /* Fejer nodes; Gauss per cell */
  /* Arc length s(tau) at the cell ends tau = k / M by Gauss-Legendre on each cell
   * (S is smooth: the rule is exact to round-off for the resolved shape). */
  const double *gx = gauss_x, *gw = gauss_w;
  double *sc = malloc(5 * ((size_t)M + 1) * sizeof *sc);
  if (!sc) return VF_ENOMEM;
  double *rho = sc + M + 1, *z = rho + M + 1, *tnew = z + M + 1, *frac = tnew + M + 1;
  sc[0] = 0.0;
  for (int k = 0; k < M; ++k) {
    double a = 0.0;
    for (int q = 0; q < G; ++q) a += gw[q] * shape_speed(shape, (k + 0.5 + 0.5 * gx[q]) / M);
    sc[k + 1] = sc[k] + 0.5 * a / M;
  }
  const double L = sc[M];
  int st = L > 0.0 && isfinite(L) ? VF_OK : VF_EBADSHAPE;
  /* the gauge's stationary parametrisation: S / L = psi / int psi (gauge.h), i.e.
   * s(tau_old) = L Psi(tau_new); tau_old by Newton on s from the enclosing cell */
  for (int i = 0; i < M; ++i) tnew[i] = (i + 0.5) / M;
  if (!st) st = vf_gauge_cumulative(profile, tnew, M, frac);
  for (int i = 0; i < M && !st; ++i) {
    const double target = L * frac[i];
    int k = 0;
    while (k < M - 1 && sc[k + 1] < target) ++k;
    double tau = (k + 0.5) / M, lo = (double)k / M, hi = (k + 1.0) / M;
    for (int it = 0; it < 30; ++it) {
      /* s(tau) = sc[k] + int_{k/M}^{tau} S by Gauss on [k/M, tau] */
      double a = 0.0;
      for (int q = 0; q < G; ++q)
        a += gw[q] * shape_speed(shape, lo + (tau - lo) * 0.5 * (1 + gx[q]));
      const double f = sc[k] + 0.5 * (tau - lo) * a - target, d = shape_speed(shape, tau);
      const double step = f / d;
      tau -= step;
      if (tau < lo) tau = lo;
      if (tau > hi) tau = hi;
      if (fabs(step) < 1e-15) break;
    }
    vf_shape_point(shape, tau, &rho[i], &z[i], NULL, NULL);
  }
  if (!st) {
    /* coefficients by the discrete orthogonality on the M Fejer nodes theta_i:
     * P_j = (1/M) sum rho_i sin(j theta_i), Z_j = (1/M) sum z_i cos(j theta_i) */
    vf_shape out;
    vf_shape_init(&out, N, shape->symmetric);
    for (int j = 0; j <= N; ++j) {
      double a = 0.0, b = 0.0;
      for (int i = 0; i < M; ++i) {
        const double th = M_PI * (i + 0.5) / M;
        a += rho[i] * sin(j * th);
        b += z[i] * cos(j * th);
      }
      out.rho[j] = j > 0 ? a / M : 0.0;
      out.z[j] = b / M;
      if (shape->symmetric && j % 2 == 0) out.rho[j] = out.z[j] = 0.0;
    }
    if (vf_shape_is_finite(&out))
      *shape = out;
    else
      st = VF_ENONFINITE;
  }
  free(sc);
  return st;
}
