/* vesiflow: Radau IIA (order 5), linearly implicit Euler with extrapolation and
 * Dormand-Prince 5(4) behind one interface.  See stepper.h for the references. */
#include "vesiflow/stepper.h"
#include "vesiflow/status.h"

#include <complex.h>
#include <gsl/gsl_linalg.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

const char *vf_stepper_method_name(vf_method m) {
  switch (m) {
  case VF_METHOD_RADAU5: return "radau5";
  case VF_METHOD_SEMI_IMPLICIT: return "semi-implicit";
  case VF_METHOD_DOPRI5: return "dopri5";
  }
  return "unknown";
}

int vf_stepper_method_parse(const char *name, vf_method *m) {
  if (!name || !m) return VF_EINVAL;
  for (int k = 0; k < 3; ++k)
    if (strcmp(name, vf_stepper_method_name((vf_method)k)) == 0) {
      *m = (vf_method)k;
      return VF_OK;
    }
  return VF_EINVAL;
}

void vf_stepper_options_default(vf_stepper_options *o) {
  memset(o, 0, sizeof *o);
  o->method = VF_METHOD_RADAU5;
  o->rtol = 1e-8;
  o->atol = 1e-8;
  o->h_min = 1e-14;
}

/* Scaled RMS norm of e with sc_i = atol + rtol |a_i| (the state at the start of
 * the step: a step into a blow-up then has a large error and is rejected, rather
 * than being accepted relative to its own huge result). b is unused. */
static double error_norm(int n, const double *e, const double *a, const double *b, double rtol,
                         double atol) {
  double s = 0.0;
  for (int i = 0; i < n; ++i) {
    (void)b;
    const double m = fabs(a[i]);
    const double q = e[i] / (atol + rtol * m);
    s += q * q;
  }
  return sqrt(s / n);
}

static int all_finite(int n, const double *v) {
  for (int i = 0; i < n; ++i)
    if (!isfinite(v[i])) return 0;
  return 1;
}

/* Work space shared by the methods. */
typedef struct stepper_work {
  int n;
  double *f0, *y1, *tmp, *err, *jac;
  double *z, *dz, *fz, *rhs3; /* 3n each (Radau stages) */
  double *z_last;             /* 3n: the stage increments of the last accepted Radau step */
  double h_last;              /* its step size; 0: none (the first step) */
  double *k[7];               /* Dormand-Prince stages */
  gsl_matrix *m2, *m1;        /* 2n x 2n and n x n LU factors */
  gsl_permutation *p2, *p1;
  /* Radau: A^-1 = T L T^-1 with L = [gamma 0 0; 0 alpha beta; 0 -beta alpha] */
  double T[3][3], TI[3][3], gamma, alpha, beta;
} stepper_work;

static void work_free(stepper_work *w) {
  free(w->f0);
  if (w->m2) gsl_matrix_free(w->m2);
  if (w->m1) gsl_matrix_free(w->m1);
  if (w->p2) gsl_permutation_free(w->p2);
  if (w->p1) gsl_permutation_free(w->p1);
}

/* Radau IIA coefficients (Hairer & Wanner II, Table IV.5.6). */
#define SQ6 2.449489742783178098
static const double RADAU_C[3] = {(4.0 - SQ6) / 10.0, (4.0 + SQ6) / 10.0, 1.0};
static const double RADAU_A[3][3] = {
    {(88.0 - 7.0 * SQ6) / 360.0, (296.0 - 169.0 * SQ6) / 1800.0, (-2.0 + 3.0 * SQ6) / 225.0},
    {(296.0 + 169.0 * SQ6) / 1800.0, (88.0 + 7.0 * SQ6) / 360.0, (-2.0 - 3.0 * SQ6) / 225.0},
    {(16.0 - SQ6) / 36.0, (16.0 + SQ6) / 36.0, 1.0 / 9.0}};
/* Error estimate (ibid. eq. IV.8.19-20): y^ - y = gamma0 (h f0 + sum_i dd_i z_i),
 * filtered by (I - h gamma0 J)^-1; gamma0 = 1/gamma is the real eigenvalue of A. */
static const double RADAU_DD[3] = {-(13.0 + 7.0 * SQ6) / 3.0, (-13.0 + 7.0 * SQ6) / 3.0,
                                   -1.0 / 3.0};

/* The eigenvalues of A^-1 of Radau IIA (5): gamma = 3 + 3^(2/3) - 3^(1/3) and
 * alpha +- i beta, alpha = 3 - (3^(2/3) - 3^(1/3)) / 2, beta = sqrt(3) (3^(2/3) + 3^(1/3)) / 2,
 * and T from their eigenvectors (columns: the real one, the real and imaginary parts of
 * that of alpha + i beta), so that the Newton system (I - h A x J) dZ = r splits into a
 * real n x n and a 2n x 2n system (Hairer & Wanner II, sec. IV.8): 18 n^3 flops for the
 * LU of the 3n x 3n matrix become 6 n^3. */
static void inverse3(const double a[3][3], double b[3][3]) {
  const double det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
                     a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
                     a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const int r0 = (j + 1) % 3, r1 = (j + 2) % 3, c0 = (i + 1) % 3, c1 = (i + 2) % 3;
      b[i][j] = (a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0]) / det;
    }
}

static void radau_transformation(stepper_work *w) {
  const double c3 = cbrt(3.0), c9 = cbrt(9.0);
  w->gamma = 3.0 + c9 - c3;
  w->alpha = 3.0 - 0.5 * (c9 - c3);
  w->beta = 0.5 * sqrt(3.0) * (c9 + c3);
  double ai[3][3];
  inverse3(RADAU_A, ai);
  /* a null vector of B - lambda I: the cross product of its first two rows */
  const double complex lam[2] = {w->gamma, w->alpha + I * w->beta};
  double complex v[2][3];
  for (int k = 0; k < 2; ++k) {
    double complex r0[3], r1[3];
    for (int j = 0; j < 3; ++j) {
      r0[j] = ai[0][j] - (j == 0 ? lam[k] : 0.0);
      r1[j] = ai[1][j] - (j == 1 ? lam[k] : 0.0);
    }
    for (int j = 0; j < 3; ++j)
      v[k][j] = r0[(j + 1) % 3] * r1[(j + 2) % 3] - r0[(j + 2) % 3] * r1[(j + 1) % 3];
  }
  for (int i = 0; i < 3; ++i) {
    w->T[i][0] = creal(v[0][i]);
    w->T[i][1] = creal(v[1][i]);
    w->T[i][2] = cimag(v[1][i]);
  }
  inverse3(w->T, w->TI);
}

static int work_alloc(stepper_work *w, int n, vf_method method) {
  memset(w, 0, sizeof *w);
  w->n = n;
  const size_t nn = (size_t)n;
  w->f0 = calloc(4 * nn + nn * nn + 15 * nn + 7 * nn, sizeof(double));
  if (!w->f0) return VF_ENOMEM;
  w->y1 = w->f0 + nn;
  w->tmp = w->f0 + 2 * nn;
  w->err = w->f0 + 3 * nn;
  w->jac = w->f0 + 4 * nn;
  w->z = w->jac + nn * nn;
  w->dz = w->z + 3 * nn;
  w->fz = w->dz + 3 * nn;
  w->rhs3 = w->fz + 3 * nn;
  for (int s = 0; s < 7; ++s) w->k[s] = w->rhs3 + 3 * nn + (size_t)s * nn;
  w->z_last = w->k[6] + nn;
  if (method != VF_METHOD_DOPRI5) {
    w->m1 = gsl_matrix_alloc(nn, nn);
    w->p1 = gsl_permutation_alloc(nn);
    if (method == VF_METHOD_RADAU5) {
      w->m2 = gsl_matrix_alloc(2 * nn, 2 * nn);
      w->p2 = gsl_permutation_alloc(2 * nn);
    }
    if (!w->m1 || !w->p1 || (method == VF_METHOD_RADAU5 && (!w->m2 || !w->p2))) {
      work_free(w);
      return VF_ENOMEM;
    }
    if (method == VF_METHOD_RADAU5) radau_transformation(w);
  }
  return VF_OK;
}

/* LU of alpha I - beta J into m1/p1; VF_ESINGULAR if a pivot vanishes. */
static int factor_shifted(stepper_work *w, double alpha, double beta) {
  const int n = w->n;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      gsl_matrix_set(w->m1, (size_t)i, (size_t)j,
                     (i == j ? alpha : 0.0) - beta * w->jac[(size_t)i * n + j]);
  int sign;
  if (gsl_linalg_LU_decomp(w->m1, w->p1, &sign)) return VF_ESINGULAR;
  for (int i = 0; i < n; ++i)
    if (gsl_matrix_get(w->m1, (size_t)i, (size_t)i) == 0.0) return VF_ESINGULAR;
  return VF_OK;
}

static void solve_shifted(stepper_work *w, double *x) {
  gsl_vector_view v = gsl_vector_view_array(x, (size_t)w->n);
  gsl_linalg_LU_svx(w->m1, w->p1, &v.vector);
}

/* LU of E1 = (gamma/h) I - J into m1/p1 and of E2 = [(alpha/h) I - J, (beta/h) I;
 * -(beta/h) I, (alpha/h) I - J] into m2/p2. */
static int radau_factor(stepper_work *w, double h) {
  const int n = w->n;
  int st = factor_shifted(w, w->gamma / h, 1.0);
  if (st) return st;
  const double a = w->alpha / h, b = w->beta / h;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double jij = w->jac[(size_t)i * n + j];
      const double d = (i == j ? a : 0.0) - jij, o = i == j ? b : 0.0;
      gsl_matrix_set(w->m2, (size_t)i, (size_t)j, d);
      gsl_matrix_set(w->m2, (size_t)(n + i), (size_t)(n + j), d);
      gsl_matrix_set(w->m2, (size_t)i, (size_t)(n + j), o);
      gsl_matrix_set(w->m2, (size_t)(n + i), (size_t)j, -o);
    }
  int sign;
  if (gsl_linalg_LU_decomp(w->m2, w->p2, &sign)) return VF_ESINGULAR;
  for (int i = 0; i < 2 * n; ++i)
    if (gsl_matrix_get(w->m2, (size_t)i, (size_t)i) == 0.0) return VF_ESINGULAR;
  return VF_OK;
}

/* The simplified Newton iteration: at most NEWTON_MAX iterations, converged when the
 * next correction is predicted below NEWTON_TOL (scaled norm).  After a failure the steps
 * stay below NEWTON_BACKOFF times the step that failed. */
#define NEWTON_MAX 10
#define NEWTON_TOL 0.03
#define NEWTON_BACKOFF 0.8

/* The Newton iteration's starting stages z.  After an accepted step: the last step's
 * collocation polynomial u(tau), the increment through (0, 0) and (c_q, z_q),
 * extrapolated to the new stages: z_s = u(1 + c_s h / h_last) - u(1) (Hairer & Wanner
 * II, IV.8, starting values of RADAU5).  Near the solution they leave one or two
 * iterations where zero starting values need three or four. */
static void radau_start(stepper_work *w, double h, int first_or_rejected) {
  const int n = w->n;
  if (!(w->h_last > 0.0 && !first_or_rejected)) {
    memset(w->z, 0, 3 * (size_t)n * sizeof(double));
    return;
  }
  const double r = h / w->h_last;
  for (int s = 0; s < 3; ++s) {
    const double x = 1.0 + RADAU_C[s] * r;
    double l[3]; /* Lagrange weights of z_1..z_3 on the nodes 0, c_1, c_2, 1 at x */
    for (int q = 0; q < 3; ++q) {
      double num = x, den = RADAU_C[q]; /* the factor of the node 0 */
      for (int m = 0; m < 3; ++m)
        if (m != q) num *= x - RADAU_C[m], den *= RADAU_C[q] - RADAU_C[m];
      l[q] = num / den;
    }
    for (int i = 0; i < n; ++i)
      w->z[s * n + i] =
          l[0] * w->z_last[i] + l[1] * w->z_last[n + i] + (l[2] - 1.0) * w->z_last[2 * n + i];
  }
}

/* One simplified Newton correction of the stages z (the right-hand side at the
 * stages, fz, evaluated): z += dz; returns the scaled norm of dz. */
static double radau_correction(const vf_stepper_options *o, stepper_work *w, const double *y,
                               double h) {
  const int n = w->n;
  /* (I - h A x J) dZ = -Z + h (A x I) F in the variables W = (T^-1 x I) Z:
   * (L / h - J) dW = -(L / h) W + (T^-1 x I) F, one real and one 2n system */
  const double g = w->gamma / h, a = w->alpha / h, b = w->beta / h;
  double *r = w->rhs3;
  for (int i = 0; i < n; ++i) {
    double wz[3], gf[3];
    for (int s = 0; s < 3; ++s) {
      wz[s] = gf[s] = 0.0;
      for (int q = 0; q < 3; ++q) {
        wz[s] += w->TI[s][q] * w->z[q * n + i];
        gf[s] += w->TI[s][q] * w->fz[q * n + i];
      }
    }
    r[i] = gf[0] - g * wz[0];
    r[n + i] = gf[1] - a * wz[1] - b * wz[2];
    r[2 * n + i] = gf[2] + b * wz[1] - a * wz[2];
  }
  gsl_vector_view v1 = gsl_vector_view_array(r, (size_t)n);
  gsl_linalg_LU_svx(w->m1, w->p1, &v1.vector);
  gsl_vector_view v2 = gsl_vector_view_array(r + n, 2 * (size_t)n);
  gsl_linalg_LU_svx(w->m2, w->p2, &v2.vector);
  for (int s = 0; s < 3; ++s)
    for (int i = 0; i < n; ++i)
      w->dz[s * n + i] = w->T[s][0] * r[i] + w->T[s][1] * r[n + i] + w->T[s][2] * r[2 * n + i];
  double norm = 0.0;
  for (int s = 0; s < 3; ++s) {
    double e = error_norm(n, w->dz + s * n, y, NULL, o->rtol, o->atol);
    norm += e * e;
  }
  norm = sqrt(norm / 3.0);
  for (int i = 0; i < 3 * n; ++i) w->z[i] += w->dz[i];
  return norm;
}

/* The simplified Newton iteration on the stages from their starting values: VF_OK
 * with the contraction rate *theta_out, VF_ENOCONV (counted a Newton failure when the
 * iteration diverges or cannot meet the test, with *shrink the factor for the next
 * try's step), or the right-hand side's status. */
static int radau_newton(const vf_ode_system *sys, const vf_stepper_options *o, stepper_work *w,
                        double t, const double *y, double h, double *theta_out, double *shrink,
                        vf_stepper_stats *st) {
  const int n = w->n;
  double prev = 0.0, theta = 0.0;
  *shrink = 0.5;
  for (int it = 0; it < NEWTON_MAX; ++it) {
    for (int s = 0; s < 3; ++s) {
      for (int i = 0; i < n; ++i) w->tmp[i] = y[i] + w->z[s * n + i];
      const int status = sys->rhs(sys->ctx, t + RADAU_C[s] * h, w->tmp, w->fz + s * n);
      st->rhs_evaluations++;
      if (status) return status;
      if (!all_finite(n, w->fz + s * n)) return VF_ENOCONV;
    }
    const double norm = radau_correction(o, w, y, h);
    if (it > 0) {
      theta = norm / prev;
      if (theta >= 0.99) break; /* diverging */
      const double eta = theta / (1.0 - theta);
      if (eta * norm <= NEWTON_TOL) {
        *theta_out = theta;
        return VF_OK;
      }
      /* The iterations left, contracting by theta, cannot meet the test: stop now, with
       * a shorter step from how far off they would end (Hairer & Wanner II, sec. IV.8,
       * RADAU5), instead of spending them, three evaluations each. */
      const int left = NEWTON_MAX - 1 - it;
      const double predicted = eta * norm * pow(theta, left) / NEWTON_TOL;
      if (predicted >= 1.0) {
        *shrink = 0.8 * pow(fmin(20.0, predicted), -1.0 / (4.0 + left));
        break;
      }
    } else if (norm <= 1e-3) {
      /* a first correction is enough only when it is tiny: accepting one on the
       * last step's contraction rate (Hairer's FACCON) costs digits of the global error
       * at tight tolerances (docs/performance.md, time integrators) */
      *theta_out = theta;
      return VF_OK;
    }
    prev = norm;
  }
  st->newton_failures++;
  return VF_ENOCONV;
}

/* The embedded error estimate of the step to y1 = y + z_3 (*errn); E1 = (gamma / h) I - J,
 * gamma = 1 / gamma0, is factored. */
static int radau_error(const vf_ode_system *sys, const vf_stepper_options *o, stepper_work *w,
                       double t, const double *y, double h, int first_or_rejected,
                       vf_stepper_stats *st, double *errn) {
  const int n = w->n;
  for (int i = 0; i < n; ++i) {
    double f2 = 0.0;
    for (int s = 0; s < 3; ++s) f2 += RADAU_DD[s] * w->z[s * n + i];
    w->tmp[i] = f2 / h; /* keep F2 for a possible second estimate */
    w->err[i] = w->f0[i] + w->tmp[i];
  }
  solve_shifted(w, w->err);
  /* gamma0 h (I - gamma0 h J)^-1 (f0 + F2) = ((gamma/h) I - J)^-1 (f0 + F2). */
  double e = error_norm(n, w->err, y, w->y1, o->rtol, o->atol);
  if (e >= 1.0 && first_or_rejected) {
    /* Hairer & Wanner's improved estimate for stiff components. */
    double *ytry = w->k[0], *ftry = w->k[1];
    for (int i = 0; i < n; ++i) ytry[i] = y[i] + w->err[i];
    const int status = sys->rhs(sys->ctx, t, ytry, ftry);
    st->rhs_evaluations++;
    if (status) return status;
    for (int i = 0; i < n; ++i) w->err[i] = ftry[i] + w->tmp[i];
    solve_shifted(w, w->err);
    e = error_norm(n, w->err, y, w->y1, o->rtol, o->atol);
  }
  *errn = isfinite(e) ? e : 1e10;
  return VF_OK;
}

/* One Radau step of size h from (t, y): on success y1 and the error norm.
 * Returns VF_ENOCONV when the simplified Newton iteration fails, with *shrink the
 * factor for the next try's step. */
static int radau_step(const vf_ode_system *sys, const vf_stepper_options *o, stepper_work *w,
                      double t, const double *y, double h, double *errn, double *theta_out,
                      double *shrink, vf_stepper_stats *st, int first_or_rejected) {
  const int n = w->n;
  int status = radau_factor(w, h);
  if (status) return status;
  st->decompositions++;
  radau_start(w, h, first_or_rejected);
  status = radau_newton(sys, o, w, t, y, h, theta_out, shrink, st);
  if (status) return status;
  for (int i = 0; i < n; ++i) w->y1[i] = y[i] + w->z[2 * n + i];
  return radau_error(sys, o, w, t, y, h, first_or_rejected, st, errn);
}

/* Dormand-Prince 5(4) (Hairer, Norsett & Wanner I, Table II.5.2). */
static const double DP_C[7] = {0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1, 1};
static const double DP_A[7][6] = {
    {0},
    {1.0 / 5},
    {3.0 / 40, 9.0 / 40},
    {44.0 / 45, -56.0 / 15, 32.0 / 9},
    {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
    {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
    {35.0 / 384, 0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84}};
static const double DP_E[7] = {71.0 / 57600,      0,          -71.0 / 16695, 71.0 / 1920,
                               -17253.0 / 339200, 22.0 / 525, -1.0 / 40};

static int dopri_step(const vf_ode_system *sys, const vf_stepper_options *o, stepper_work *w,
                      double t, const double *y, double h, double *errn, vf_stepper_stats *st) {
  const int n = w->n;
  memcpy(w->k[0], w->f0, (size_t)n * sizeof(double));
  for (int s = 1; s < 7; ++s) {
    for (int i = 0; i < n; ++i) {
      double acc = 0.0;
      for (int q = 0; q < s; ++q) acc += DP_A[s][q] * w->k[q][i];
      w->tmp[i] = y[i] + h * acc;
    }
    if (s == 6) memcpy(w->y1, w->tmp, (size_t)n * sizeof(double));
    int status = sys->rhs(sys->ctx, t + DP_C[s] * h, w->tmp, w->k[s]);
    st->rhs_evaluations++;
    if (status) return status;
  }
  for (int i = 0; i < n; ++i) {
    double acc = 0.0;
    for (int s = 0; s < 7; ++s) acc += DP_E[s] * w->k[s][i];
    w->err[i] = h * acc;
  }
  double e = error_norm(n, w->err, y, w->y1, o->rtol, o->atol);
  *errn = isfinite(e) && all_finite(n, w->y1) ? e : 1e10;
  return VF_OK;
}

/* Linearly implicit Euler, one full step and two half steps with the Jacobian of
 * the current state; y1 = 2 y_half - y_full (order 2), error |y_half - y_full|. */
static int semi_step(const vf_ode_system *sys, const vf_stepper_options *o, stepper_work *w,
                     double t, const double *y, double h, double *errn, vf_stepper_stats *st) {
  const int n = w->n;
  double *full = w->k[0], *half = w->k[1], *fh = w->k[2];
  int status = factor_shifted(w, 1.0, h);
  if (status) return status;
  memcpy(full, w->f0, (size_t)n * sizeof(double));
  solve_shifted(w, full);
  for (int i = 0; i < n; ++i) full[i] = y[i] + h * full[i];
  status = factor_shifted(w, 1.0, 0.5 * h);
  if (status) return status;
  st->decompositions += 2;
  memcpy(half, w->f0, (size_t)n * sizeof(double));
  solve_shifted(w, half);
  for (int i = 0; i < n; ++i) half[i] = y[i] + 0.5 * h * half[i];
  status = sys->rhs(sys->ctx, t + 0.5 * h, half, fh);
  st->rhs_evaluations++;
  if (status) return status;
  solve_shifted(w, fh);
  for (int i = 0; i < n; ++i) {
    const double yb = half[i] + 0.5 * h * fh[i];
    w->err[i] = yb - full[i];
    w->y1[i] = 2.0 * yb - full[i];
  }
  double e = error_norm(n, w->err, y, w->y1, o->rtol, o->atol);
  *errn = isfinite(e) && all_finite(n, w->y1) ? e : 1e10;
  return VF_OK;
}

void vf_stepper_cache_free(vf_stepper_cache *c) {
  if (!c) return;
  free(c->y);
  memset(c, 0, sizeof *c);
}

/* The end state of a call into the cache (arrays reallocated when n changes). */
static void cache_store(vf_stepper_cache *c, const vf_stepper_options *o, const stepper_work *w,
                        double t, const double *y, int have_jac, int jac_current, double theta) {
  const int n = w->n;
  const size_t nn = (size_t)n;
  if (c->n != n || !c->y) {
    free(c->y);
    memset(c, 0, sizeof *c);
    c->y = malloc((5 * nn + nn * nn) * sizeof(double));
    if (!c->y) return; /* an empty cache: the next call starts cold */
    c->f = c->y + nn;
    c->z_last = c->f + nn;
    c->jac = c->z_last + 3 * nn;
  }
  c->n = n;
  c->method = o->method;
  c->t = t;
  memcpy(c->y, y, nn * sizeof(double));
  memcpy(c->f, w->f0, nn * sizeof(double));
  memcpy(c->z_last, w->z_last, 3 * nn * sizeof(double));
  if (have_jac) memcpy(c->jac, w->jac, nn * nn * sizeof(double));
  c->h_last = w->h_last;
  c->theta = theta;
  c->have_jac = have_jac;
  c->jac_current = jac_current;
}

int vf_stepper_integrate(const vf_ode_system *sys, const vf_stepper_options *o, double *t,
                         double t_end, double *y, vf_stepper_stats *stats) {
  return vf_stepper_integrate_cached(sys, o, t, t_end, y, stats, NULL);
}

/* The step controller's state from one step to the next (and, through the cache, from
 * one call to the next). */
typedef struct step_state {
  double h;        /* the next step's length */
  double theta;    /* Radau's last Newton contraction */
  double h_newton; /* the step Radau's Newton iteration last failed at (0: none) */
  int have_jac, jac_current, newton_failed, rejected;
} step_state;

/* F at the start: from the cache when it holds this state (warm), else evaluated. */
static int start_state(const vf_ode_system *sys, const vf_stepper_options *o, stepper_work *w,
                       double t, const double *y, const vf_stepper_cache *cache, int *warm,
                       vf_stepper_stats *st) {
  const int n = w->n;
  *warm = cache && cache->n == n && cache->y && cache->method == o->method && cache->t == t &&
          memcmp(cache->y, y, (size_t)n * sizeof *y) == 0;
  if (!*warm) {
    st->rhs_evaluations++;
    return sys->rhs(sys->ctx, t, y, w->f0);
  }
  memcpy(w->f0, cache->f, (size_t)n * sizeof *y);
  memcpy(w->z_last, cache->z_last, 3 * (size_t)n * sizeof *y);
  w->h_last = cache->h_last;
  if (cache->have_jac) memcpy(w->jac, cache->jac, (size_t)n * n * sizeof *y);
  return VF_OK;
}

/* The first step's length: fixed, suggested by the last call, given, or estimated from
 * the sizes of y and F. */
static double initial_step(const vf_stepper_options *o, const stepper_work *w, const double *y,
                           double h_suggested) {
  double h;
  if (o->h_fixed > 0.0)
    h = o->h_fixed;
  else if (h_suggested > 0.0)
    h = h_suggested;
  else if (o->h_initial > 0.0)
    h = o->h_initial;
  else {
    const double d0 = error_norm(w->n, y, y, NULL, o->rtol, o->atol);
    const double d1 = error_norm(w->n, w->f0, y, NULL, o->rtol, o->atol);
    h = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    if (o->method != VF_METHOD_DOPRI5) h *= 10.0;
  }
  if (o->h_max > 0.0 && h > o->h_max) h = o->h_max;
  return h;
}

/* Jacobian reuse: Radau keeps J while the simplified Newton iteration contracts fast
 * (theta <= jacobian_reuse_theta) and recomputes it at the current state after a Newton
 * failure or slow contraction; a rejection by the error test keeps a J that is current.
 * The semi-implicit method needs J of the current state every step. */
static int needs_jacobian(const vf_stepper_options *o, const step_state *ss) {
  const double reuse_theta = o->jacobian_reuse_theta > 0.0 ? o->jacobian_reuse_theta : 1e-3;
  return o->method != VF_METHOD_DOPRI5 &&
         (!ss->have_jac || (!ss->jac_current && (ss->newton_failed || ss->theta > reuse_theta)) ||
          (o->method == VF_METHOD_SEMI_IMPLICIT && !ss->jac_current));
}

static int jacobian_now(const vf_ode_system *sys, stepper_work *w, double t, const double *y,
                        step_state *ss, vf_stepper_stats *st) {
  const int status = sys->jacobian(sys->ctx, t, y, w->jac);
  st->jacobian_evaluations++;
  if (status) return status;
  if (!all_finite(w->n * w->n, w->jac)) return VF_ENONFINITE;
  ss->have_jac = 1;
  ss->jac_current = 1;
  ss->newton_failed = 0;
  return VF_OK;
}

/* A step rejected: tried again at `factor` times its length; `fail` once that is below
 * h_min. */
static int retry_shorter(step_state *ss, double factor, const vf_stepper_options *o,
                         vf_stepper_stats *st, int fail) {
  ss->h *= factor;
  ss->rejected = 1;
  st->rejected++;
  return ss->h < o->h_min ? fail : VF_OK;
}

/* The next step's length after an accepted one, from its error (of order 1/expo). */
static void grow_step(step_state *ss, double err, double expo) {
  const double h = ss->h;
  double fac = 0.9 * pow(err > 1e-10 ? err : 1e-10, -expo);
  if (fac > 4.0) fac = 4.0;
  if (fac < 0.2) fac = 0.2;
  /* Radau: below the step the Newton iteration last failed at (on a Jacobian of
   * that step's start), which grows again by 2 % an accepted step.  The error test
   * alone lets h grow into a failed iteration again and again where the step is
   * limited by the nonlinearity rather than the error, as on the thin tubes of a
   * long run (docs/performance.md), each failure costing a Jacobian and iterations. */
  if (ss->h_newton > 0.0) {
    if (fac * h > NEWTON_BACKOFF * ss->h_newton) fac = fmax(NEWTON_BACKOFF * ss->h_newton / h, 0.2);
    ss->h_newton *= 1.02;
  }
  ss->h *= fac;
}

/* An accepted step from t to t + h (t_end if last): y, t and F at the new point, the
 * statistics, Radau's starting values, the observer and the next step's length.
 * *retry: F cannot be evaluated at the new state, and the step is rejected instead. */
static int accept_step(const vf_ode_system *sys, const vf_stepper_options *o, stepper_work *w,
                       double *t, double t_end, int last, double *y, double err, double expo,
                       step_state *ss, vf_stepper_stats *st, int *retry) {
  const int n = w->n;
  const double h = ss->h;
  const double t_new = last ? t_end : *t + h;
  *retry = 0;
  /* derivative at the new point (FSAL for DOPRI: k[6] is F(t+h, y1)) */
  double *fnew = w->tmp;
  if (o->method == VF_METHOD_DOPRI5)
    memcpy(fnew, w->k[6], (size_t)n * sizeof(double));
  else {
    const int s = sys->rhs(sys->ctx, t_new, w->y1, fnew);
    st->rhs_evaluations++;
    if (s) {
      *retry = 1;
      return retry_shorter(ss, 0.5, o, st, VF_ENOCONV);
    }
  }
  memcpy(y, w->y1, (size_t)n * sizeof(double));
  memcpy(w->f0, fnew, (size_t)n * sizeof(double));
  *t = t_new;
  ss->jac_current = 0;
  st->steps++;
  st->h_last = h;
  st->error_last = err;
  if (o->method == VF_METHOD_RADAU5) { /* for the next step's starting values */
    memcpy(w->z_last, w->z, 3 * (size_t)n * sizeof(double));
    w->h_last = h;
  }
  ss->rejected = 0;
  if (sys->observer) {
    const int s = sys->observer(sys->ctx, *t, y, h);
    if (s) return s;
  }
  if (o->h_fixed <= 0.0) grow_step(ss, err, expo);
  return VF_OK;
}

/* One step of the method from (t, y), its error norm in *err. */
static int method_step(const vf_ode_system *sys, const vf_stepper_options *o, stepper_work *w,
                       double t, const double *y, step_state *ss, double *err, double *shrink,
                       vf_stepper_stats *st, int warm) {
  switch (o->method) {
  case VF_METHOD_RADAU5:
    return radau_step(sys, o, w, t, y, ss->h, err, &ss->theta, shrink, st,
                      ss->rejected || (st->steps == 0 && !warm));
  case VF_METHOD_SEMI_IMPLICIT: return semi_step(sys, o, w, t, y, ss->h, err, st);
  default: return dopri_step(sys, o, w, t, y, ss->h, err, st);
  }
}

int vf_stepper_integrate_cached(const vf_ode_system *sys, const vf_stepper_options *o, double *t,
                                double t_end, double *y, vf_stepper_stats *stats,
                                vf_stepper_cache *cache) {
  if (!sys || !o || !t || !y || sys->n < 1 || !sys->rhs) return VF_EINVAL;
  if (!(o->rtol > 0.0) || !(o->atol >= 0.0) || !isfinite(t_end) || !isfinite(*t)) return VF_EINVAL;
  if (o->method != VF_METHOD_DOPRI5 && !sys->jacobian) return VF_EINVAL;
  if (t_end < *t) return VF_EINVAL;
  if (!all_finite(sys->n, y)) return VF_ENONFINITE;
  vf_stepper_stats local;
  vf_stepper_stats *st = stats ? stats : &local;
  const double h_suggested = stats ? stats->h_next : 0.0;
  memset(st, 0, sizeof *st);
  if (t_end == *t) return VF_OK;
  stepper_work w;
  const int n = sys->n;
  int status = work_alloc(&w, n, o->method);
  if (status) return status;
  /* Orders of the error estimates: exponent of the step controller. */
  const double expo = o->method == VF_METHOD_RADAU5   ? 0.25
                      : o->method == VF_METHOD_DOPRI5 ? 0.2
                                                      : 0.5;
  int warm;
  status = start_state(sys, o, &w, *t, y, cache, &warm, st);
  step_state ss;
  ss.h = initial_step(o, &w, y, h_suggested);
  ss.have_jac = warm && cache->have_jac, ss.rejected = !warm;
  ss.jac_current = warm && cache->jac_current, ss.newton_failed = 0;
  ss.theta = warm ? cache->theta : 1.0;
  ss.h_newton = warm ? cache->h_newton : 0.0;
  while (status == VF_OK && *t < t_end) {
    if (o->cancel && *o->cancel) {
      status = VF_ECANCELLED;
      break;
    }
    if (o->max_steps > 0 && st->steps >= o->max_steps) {
      status = VF_ENOCONV;
      break;
    }
    int last = 0;
    if (*t + ss.h >= t_end || (o->h_fixed > 0.0 && *t + 1.5 * ss.h > t_end)) {
      ss.h = t_end - *t;
      last = 1;
    }
    if (needs_jacobian(o, &ss)) {
      status = jacobian_now(sys, &w, *t, y, &ss, st);
      if (status) break;
    }
    double err = 0.0, shrink = 0.5;
    const int jac_fresh = ss.jac_current;
    int s = method_step(sys, o, &w, *t, y, &ss, &err, &shrink, st, warm);
    if (s == VF_ENOCONV || s == VF_ESINGULAR) {
      /* Newton failure or a singular iteration matrix: retry with a smaller step. */
      if (o->h_fixed > 0.0) {
        status = s;
        break;
      }
      if (s == VF_ENOCONV && jac_fresh && o->method == VF_METHOD_RADAU5) ss.h_newton = ss.h;
      ss.newton_failed = 1;
      status = retry_shorter(&ss, s == VF_ENOCONV ? shrink : 0.5, o, st, VF_ENOCONV);
      continue;
    }
    if ((s == VF_EBADSHAPE || s == VF_ENONFINITE) && o->h_fixed <= 0.0) {
      /* a stage left the domain of the right-hand side (an invalid shape, a
       * non-finite velocity): the step was too long; if it collapses, say why */
      status = retry_shorter(&ss, 0.25, o, st, s);
      continue;
    }
    if (s) {
      status = s;
      break;
    }
    if (o->h_fixed > 0.0 || err <= 1.0) {
      int retry;
      status = accept_step(sys, o, &w, t, t_end, last, y, err, expo, &ss, st, &retry);
      if (retry) continue;
      if (status) break;
    } else {
      double fac = 0.9 * pow(err, -expo);
      if (fac < 0.1) fac = 0.1;
      if (fac > 0.9) fac = 0.9;
      status = retry_shorter(&ss, fac, o, st, VF_ENOCONV);
    }
    if (o->h_max > 0.0 && ss.h > o->h_max) ss.h = o->h_max;
  }
  st->h_next = ss.h;
  if (cache) {
    cache_store(cache, o, &w, *t, y, ss.have_jac, ss.jac_current, ss.theta);
    if (cache->n == n) cache->h_newton = ss.h_newton;
  }
  work_free(&w);
  return status;
}
