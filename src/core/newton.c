/* vesiflow: Newton's method for square systems (see newton.h). */
#include "vesiflow/newton.h"
#include "lu_impl.h"
#include "vesiflow/status.h"

#include <gsl/gsl_linalg.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void vf_newton_options_default(vf_newton_options *o) {
  memset(o, 0, sizeof *o);
  o->tol = 1e-10;
  o->max_iterations = 30;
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
  double res = st ? INFINITY : vf__max_abs(n, g);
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
      if (!st) st = vf__lu_factor(n, jac, perm);
      if (st) break;
      have_factors = 1;
      r->jacobians++;
    }
    for (int i = 0; i < n; ++i) dy[i] = -g[i];
    st = vf__lu_solve(n, jac, perm, dy);
    if (st) break;
    double alpha = 1.0, rt = INFINITY;
    if (!fresh) {
      /* a chord step with an old Jacobian: taken whole if it cuts max |G| tenfold
       * (or reaches tol), otherwise the Jacobian is evaluated here and the step
       * done again as a Newton step */
      for (int i = 0; i < n; ++i) trial[i] = y[i] + dy[i];
      if (sys->residual(sys->ctx, trial, lambda, gt) == VF_OK) rt = vf__max_abs(n, gt);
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
          rt = vf__max_abs(n, gt);
          if (rt < (1.0 - 1e-4 * alpha) * res || rt <= o->tol) break;
        }
      }
    }
    if (!(rt < INFINITY) || (rt >= res && rt > o->tol)) {
      /* No step reduces max |G|: the roundoff floor of the residual (it grows with N,
       * the residual holding fourth derivatives of the shape).  A
       * point already within 100 tol, reached by a step below step_tol or by one that
       * cut max |G| tenfold (near a fold the step along the soft direction is large),
       * is converged as far as the arithmetic allows; anything else is a failure. */
      if (res <= VF_NEWTON_FLOOR * o->tol && r->iterations > 0 &&
          (last_step <= step_tol || res <= 0.1 * prev_res))
        break;
      st = VF_ENOCONV;
      break;
    }
    last_step = alpha * vf__max_abs(n, dy);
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
