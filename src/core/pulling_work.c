/* vesiflow: the work along a force-extension path, its quadrature error and the
 * error of the discrete model (see pulling.h, pulling_impl.h). */
#include "pulling_impl.h"
#include "vesiflow/pulling.h"
#include "vesiflow/status.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void vf_pulling_path_alloc(vf_pulling_path *p) { memset(p, 0, sizeof *p); }

void vf_pulling_path_free(vf_pulling_path *p) {
  if (!p) return;
  free(p->points);
  memset(p, 0, sizeof *p);
}

/* The cubic Hermite interpolant of mu(Lambda) from a to b at a + t h (the zero of the force). */
static double hermite_value(const vf_pull_point *a, const vf_pull_point *b, double t) {
  const double h = b->moment - a->moment, t2 = t * t, t3 = t2 * t;
  return a->mu * (2.0 * t3 - 3.0 * t2 + 1.0) + h * a->dmu * (t3 - 2.0 * t2 + t) +
         b->mu * (-2.0 * t3 + 3.0 * t2) + h * b->dmu * (t3 - t2);
}

/* The work's rule.  F_eff = int mu dLambda = int g dL_p with g = mu dLambda/dL_p
 * (force_weighted), integrated in the continuation parameter L_p, where the
 * points are about evenly spaced: on each step, the polynomial through the six
 * (VF__PULLING_WORK_STENCIL) points nearest to it (values only: the slopes from the
 * tangent carry the error of an inexact Jacobian), integrated by 4-point
 * Gauss-Legendre (exact up to degree 7).  The error per step is O(h^7); the rule with one point
 * fewer, O(h^6), differs from it by about its own error, and that difference is the estimate (for
 * the step control and the path's work_error). */

/* the polynomial through (x_j, g_j), j = first .. first + m - 1, at x (Neville) */
static double stencil_value(const vf_pull_point *pts, int first, int m, double x) {
  double q[VF__PULLING_WORK_STENCIL];
  for (int j = 0; j < m; ++j) q[j] = pts[first + j].force_weighted;
  for (int level = 1; level < m; ++level)
    for (int j = 0; j + level < m; ++j) {
      const double xj = pts[first + j].weighted_length, xl = pts[first + j + level].weighted_length;
      q[j] = ((x - xl) * q[j] + (xj - x) * q[j + 1]) / (xj - xl);
    }
  return q[0];
}

static double stencil_integral(const vf_pull_point *pts, int first, int m, double xa, double xb) {
  static const double node[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                                 0.8611363115940526};
  static const double weight[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                                   0.3478548451374538};
  const double mid = 0.5 * (xa + xb), half = 0.5 * (xb - xa);
  double sum = 0.0;
  for (int i = 0; i < 4; ++i) sum += weight[i] * stencil_value(pts, first, m, mid + half * node[i]);
  return half * sum;
}

/* The first point of the m-point stencil of step k (from point k - 1 to k) among
 * points 0 .. last: as centred on the step as the ends allow. */
static int stencil_first(int k, int last, int m) {
  int first = k - m / 2;
  if (first > last - m + 1) first = last - m + 1;
  return first < 0 ? 0 : first;
}

/* The work over step k from point k - 1 to x with the m-point stencil from
 * `first`, and its difference to the rule of one point fewer (signed; may be NULL;
 * that stencil drops the point farther from the step). */
double vf__pulling_stencil_work(const vf_pull_point *pts, int k, int first, int m, double x,
                                double *error) {
  const double xa = pts[k - 1].weighted_length;
  const double w = stencil_integral(pts, first, m, xa, x);
  if (error) {
    *error = 0.0;
    if (m > 2) {
      const int drop_first = k - first > first + m - 1 - (k - 1);
      *error = w - stencil_integral(pts, first + drop_first, m - 1, xa, x);
    }
  }
  return w;
}

/* The same with the stencil as centred on the step as the points 0 .. last allow. */
double vf__pulling_step_work(const vf_pull_point *pts, int k, int last, double x, double *error) {
  const int m = last + 1 < VF__PULLING_WORK_STENCIL ? last + 1 : VF__PULLING_WORK_STENCIL;
  return vf__pulling_stencil_work(pts, k, stencil_first(k, last, m), m, x, error);
}

/* The composite rule over points 0 .. last of pts: the work at last. */
static double composite_work(const vf_pull_point *pts, int last) {
  double w = 0.0;
  for (int k = 1; k <= last; ++k)
    w += vf__pulling_step_work(pts, k, last, pts[k].weighted_length, NULL);
  return w;
}

/* The work error of a stretch of points first .. last in one discrete model whose
 * integrand g is off by `change` at L_p = end_lp, where the tail is end_tail
 * (pulling.h, resolution_error): change int tail / end_tail dL_p by the trapezoid,
 * up to end_lp (beyond the last point when the end point was replaced). */
double vf__pulling_stretch_error(const vf_pull_point *pts, int first, int last, double end_lp,
                                 double end_tail, double change) {
  if (last < first) return 0.0; /* the model's only point was the one replaced */
  if (!(end_tail > 0.0)) return change * fabs(end_lp - pts[first].weighted_length);
  double w = 0.0;
  for (int j = first + 1; j <= last; ++j)
    w += 0.5 * (pts[j].tail + pts[j - 1].tail) *
         fabs(pts[j].weighted_length - pts[j - 1].weighted_length);
  w += 0.5 * (pts[last].tail + end_tail) * fabs(end_lp - pts[last].weighted_length);
  return change * w / end_tail;
}

/* The change of the work's integrand g from point `old` to `now_pt`, the same L_p
 * solved in the next discrete model: the old model's error there.  (At equal L_p:
 * the work is int g dL_p with L_p computed to spectral accuracy in either model;
 * carried to equal L instead, by the path's slope, the change took up the models'
 * difference in L times dg/dL, far above the true error: docs/performance.md, barriers.) */
double vf__pulling_model_change(const vf_pull_point *old, const vf_pull_point *now_pt) {
  return fabs(now_pt->force_weighted - old->force_weighted);
}

/* The path's resolution_error (pulling.h): the stretches' errors recorded where the
 * next model took over, and the last stretch's from end_change. */
static void path_resolution(vf_pulling_path *p) {
  p->resolution_error = 0.0;
  p->resolution_measured = p->end_change > 0.0;
  int first = 0; /* the first point of the last stretch */
  for (int k = 1; k < p->count; ++k)
    if (p->points[k].segment != p->points[k - 1].segment) {
      p->resolution_error += p->points[k].model_error;
      p->resolution_measured = 1;
      first = k;
    }
  if (p->count > 0 && p->end_change > 0.0) {
    const vf_pull_point *e = &p->points[p->count - 1];
    p->resolution_error += vf__pulling_stretch_error(p->points, first, p->count - 1,
                                                     e->weighted_length, e->tail, p->end_change);
  } else if (p->count > 0 && p->last_change > 0.0) { /* the last raise's change by the tail */
    p->resolution_error += vf__pulling_stretch_error(p->points, first, p->count - 1,
                                                     p->points[p->count - 1].weighted_length,
                                                     p->last_change_tail, p->last_change);
    p->resolution_measured = 1; /* (also when N was raised only at the first point) */
  }
}

/* The works of all points again with the centred stencils the whole path now
 * allows, and the path's error estimate by halving: the rule on every other point
 * (0, 2, 4, ..., and the last) against the rule on all; the rule's error goes as
 * h^6 over the path, so the difference is 63 times the error of the finer (short
 * paths below).  And the resolution's error (path_resolution). */
void vf__pulling_path_integrate(vf_pulling_path *p) {
  path_resolution(p);
  if (p->count > 0) p->points[0].work = 0.0;
  p->work_error = 0.0;
  const int last = p->count - 1;
  /* the lower rule's difference, summed over the steps: the rule of one point fewer
   * on each step against the rule used estimates the lower order's error, so
   * bounds the rule's (docs/performance.md, barriers) */
  double lower = 0.0;
  for (int k = 1; k <= last; ++k) {
    double e;
    p->points[k].work = p->points[k - 1].work +
                        vf__pulling_step_work(p->points, k, last, p->points[k].weighted_length, &e);
    lower += fabs(e);
  }
  if (last < 1) return;
  if (last == 1) { /* the trapezoid carries no estimate of its own: the work itself */
    p->work_error = fabs(p->points[1].work);
    return;
  }
  if (last < 4) { /* every other point would leave fewer than three */
    p->work_error = lower;
    return;
  }
  const int half = last / 2 + (last % 2 ? 2 : 1);
  vf_pull_point *coarse = malloc((size_t)half * sizeof *coarse);
  if (!coarse) {
    p->work_error = INFINITY; /* unknown */
    return;
  }
  int c = 0;
  for (int k = 0; k <= last; k += 2) coarse[c++] = p->points[k];
  if (last % 2) coarse[c++] = p->points[last];
  const double diff = fabs(composite_work(coarse, c - 1) - p->points[last].work);
  free(coarse);
  if (c >= VF__PULLING_WORK_STENCIL) {
    p->work_error = diff / 63.0;
    return;
  }
  /* Fewer than VF__PULLING_WORK_STENCIL coarse points: the coarse rule's order (h^c over the
   * path) is below the fine one's, so diff / (2^c - 1) is the estimate; on these
   * short paths, not yet in the asymptotic range, it can fall far below the true error
   * (docs/performance.md, barriers), and the lower rule's difference bounds it. */
  p->work_error = fmax(diff / (double)((1 << c) - 1), lower);
}

int vf_pulling_path_work_at(const vf_pulling_path *p, double weighted_length, double *work,
                            double *error) {
  if (!p || !work || p->count < 1 || !isfinite(weighted_length)) return VF_EINVAL;
  const vf_pull_point *pt = p->points;
  const double x = weighted_length;
  if (p->count == 1) {
    if (x != pt[0].weighted_length) return VF_EDOMAIN;
    *work = 0.0;
    if (error) *error = 0.0;
    return VF_OK;
  }
  const int last = p->count - 1;
  const double dir = pt[last].weighted_length < pt[0].weighted_length ? -1.0 : 1.0;
  if (dir * (x - pt[0].weighted_length) < 0.0 || dir * (x - pt[last].weighted_length) > 0.0)
    return VF_EDOMAIN;
  int k = 1;
  while (k < last && dir * (pt[k].weighted_length - x) < 0.0) ++k;
  *work = pt[k - 1].work + vf__pulling_step_work(pt, k, last, x, NULL);
  if (error) *error = p->work_error;
  return VF_OK;
}

int vf_pulling_path_zero(const vf_pulling_path *p, int k, double *moment) {
  if (!p || !moment || k < 1 || k >= p->count) return VF_EINVAL;
  const vf_pull_point *a = &p->points[k - 1], *b = &p->points[k];
  if (a->mu * b->mu > 0.0) return VF_EDOMAIN;
  double lo = 0.0, hi = 1.0;
  for (int it = 0; it < 100; ++it) {
    const double mid = 0.5 * (lo + hi);
    if ((hermite_value(a, b, mid) > 0.0) == (a->mu > 0.0))
      lo = mid;
    else
      hi = mid;
  }
  *moment = a->moment + 0.5 * (lo + hi) * (b->moment - a->moment);
  return VF_OK;
}
