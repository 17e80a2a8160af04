/* vesiflow: the resolution policy (resolution.h). */
#include "vesiflow/resolution.h"

#include <math.h>
#include <stddef.h>

#include "vesiflow/dynamics.h"
#include "vesiflow/status.h"

void vf_resolution_options_default(vf_resolution_options *o) {
  o->tail_tol = 1e-7;
  o->min_harmonics = 8;
  o->max_harmonics = VF_MAX_HARMONICS;
  o->choose_gauge = 1;
  vf_gauge_profile_graded(&o->profile, 0.0);
}

int vf_resolution_harmonics(const vf_shape *shape, double tail_tol, int min_harmonics, int *n,
                            int *met) {
  if (!shape || !n || !(tail_tol > 0.0) || shape->n_harmonics < 1) return VF_EINVAL;
  if (!vf_shape_is_finite(shape)) return VF_ENONFINITE;
  const int N = shape->n_harmonics;
  double largest = 0.0;
  for (int j = 1; j <= N; ++j) largest = fmax(largest, hypot(shape->rho[j], shape->z[j]));
  if (!(largest > 0.0)) return VF_EBADSHAPE;
  /* dropped[k]: the largest coefficient above k, so that a candidate M is checked in O(N) */
  double dropped[VF_MAX_HARMONICS + 2];
  dropped[N] = 0.0;
  for (int k = N - 1; k >= 0; --k)
    dropped[k] = fmax(dropped[k + 1], hypot(shape->rho[k + 1], shape->z[k + 1]));
  const int lo = min_harmonics < 1 ? 1 : min_harmonics > N ? N : min_harmonics;
  for (int M = lo; M <= N; ++M) {
    if (dropped[M] / largest >= tail_tol) continue;
    vf_shape t = *shape;
    if (vf_shape_resample(&t, M) != VF_OK) continue;
    if (vf_dynamics_tail(&t, 0.2) < tail_tol) {
      *n = M;
      if (met) *met = 1;
      return VF_OK;
    }
  }
  *n = N;
  if (met) *met = vf_dynamics_tail(shape, 0.2) < tail_tol;
  return VF_OK;
}

int vf_resolution_predict(const vf_shape *shape, double target, int max_harmonics, int *n) {
  if (!shape || !n || !(target > 0.0) || shape->n_harmonics < 8) return VF_EINVAL;
  if (!vf_shape_is_finite(shape)) return VF_ENONFINITE;
  const int N = shape->n_harmonics;
  int lo = N + (N / 8 > 4 ? N / 8 : 4), hi = (3 * N + 1) / 2;
  const int cap =
      max_harmonics > 0 && max_harmonics < VF_MAX_HARMONICS ? max_harmonics : VF_MAX_HARMONICS;
  if (hi > cap) hi = cap;
  if (lo > hi) lo = hi;
  /* the envelope from above, its logarithm fitted over j in [N/2, N] */
  double env = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0;
  int k = 0;
  for (int j = N; j >= N / 2; --j) {
    env = fmax(env, hypot(shape->rho[j], shape->z[j]));
    if (!(env > 0.0)) continue;
    const double y = log(env);
    sx += j, sy += y, sxx += (double)j * j, sxy += j * y, ++k;
  }
  const double tail = vf_dynamics_tail(shape, 0.2);
  const double den = k * sxx - sx * sx;
  const double slope = k >= 4 && den > 0.0 ? (k * sxy - sx * sy) / den : 0.0;
  int want = hi;
  if (slope < 0.0 && tail > 0.0 && tail > target) {
    const double extra = log(target / tail) / (0.8 * slope);
    if (extra < (double)(hi - N)) want = N + (int)ceil(extra);
  } else if (tail > 0.0 && tail <= target) {
    want = lo;
  }
  *n = want < lo ? lo : want > hi ? hi : want;
  return VF_OK;
}

/* The shape carried to `profile` at N_pad harmonics, then truncated to the N its tail
 * needs; *need is that N (a large number when the tail is not met). */
static int candidate(const vf_shape *shape, int n_pad, const vf_gauge_profile *profile,
                     const vf_resolution_options *o, vf_shape *out, int *need, int *met) {
  vf_shape s = *shape;
  int st = vf_shape_resample(&s, n_pad);
  if (!st) st = vf_shape_reparametrise_profile(&s, profile);
  if (st) return st;
  int n, ok;
  st = vf_resolution_harmonics(&s, o->tail_tol, o->min_harmonics, &n, &ok);
  if (st) return st;
  if (!ok) n = n_pad; /* unmet: ranked after every candidate that meets it */
  if (n > o->max_harmonics) n = o->max_harmonics;
  st = vf_shape_resample(&s, n);
  if (st) return st;
  *out = s;
  *need = ok ? n : VF_MAX_HARMONICS + 1;
  *met = ok && vf_dynamics_tail(&s, 0.2) < o->tail_tol;
  return VF_OK;
}

int vf_resolution_prefer_local(const vf_shape *shape, const vf_gauge_profile *current,
                               double tail_tol, vf_gauge_profile *local, int *prefer) {
  if (!shape || !current || !local || !prefer || !(tail_tol > 0.0)) return VF_EINVAL;
  *prefer = 0;
  int st = vf_gauge_profile_local(shape, local);
  if (st) return st;
  vf_resolution_options o;
  vf_resolution_options_default(&o);
  o.tail_tol = tail_tol;
  int n_pad = 2 * shape->n_harmonics;
  if (n_pad < 32) n_pad = 32;
  if (n_pad > VF_MAX_HARMONICS) n_pad = VF_MAX_HARMONICS;
  vf_shape s;
  int need_local, need_current, met_local, met_current;
  st = candidate(shape, n_pad, local, &o, &s, &need_local, &met_local);
  if (!st) st = candidate(shape, n_pad, current, &o, &s, &need_current, &met_current);
  if (st) return st;
  *prefer = met_local && need_local < 0.9 * need_current;
  return VF_OK;
}

int vf_resolution_choose(vf_shape *shape, const vf_resolution_options *o, vf_resolution *r) {
  if (!shape || !o || !r || !(o->tail_tol > 0.0)) return VF_EINVAL;
  if (!vf_shape_is_finite(shape)) return VF_ENONFINITE;
  const int nmax = o->max_harmonics > 0 && o->max_harmonics < VF_MAX_HARMONICS ? o->max_harmonics
                                                                               : VF_MAX_HARMONICS;
  vf_resolution_options opt = *o;
  opt.max_harmonics = nmax;
  if (opt.min_harmonics < 1) opt.min_harmonics = 1;
  int n_pad = 2 * shape->n_harmonics;
  if (n_pad < 32) n_pad = 32;
  if (n_pad > VF_MAX_HARMONICS) n_pad = VF_MAX_HARMONICS;
  static const double gradings[] = {0.0, 0.3, 0.5, 0.65, 0.8, 0.9};
  const int n_gradings = opt.choose_gauge ? (int)(sizeof gradings / sizeof gradings[0]) : 1;
  vf_shape best_shape = *shape;
  int best_need = -1, best_met = 0, tried = 0, best_neck = 0;
  vf_gauge_profile best_profile = o->profile;
  int last_st = VF_OK;
  for (int ig = 0; ig < n_gradings; ++ig)
    for (int neck = 0; neck < (opt.choose_gauge ? 2 : 1); ++neck) {
      vf_gauge_profile g = o->profile;
      if (opt.choose_gauge) {
        vf_gauge_profile_graded(&g, gradings[ig]);
        if (neck) {
          g.neck_density = VF_GAUGE_NECK_DENSITY;
          if (vf_gauge_locate_neck(shape, &g, NULL) != VF_OK) continue;
        }
      }
      vf_shape s;
      int need, met;
      const int st = candidate(shape, n_pad, &g, &opt, &s, &need, &met);
      if (st) {
        last_st = st;
        continue;
      }
      ++tried;
      /* a neck term on a tie: along a branch the neck sharpens, and the term (placed
       * again as it drifts) is what keeps its harmonics down (gauge.h) */
      if (best_need < 0 || need < best_need || (neck && !best_neck && need == best_need)) {
        best_need = need, best_met = met, best_shape = s, best_profile = g, best_neck = neck;
      }
    }
  int best_local = 0;
  vf_gauge_profile local;
  if (opt.choose_gauge && vf_gauge_profile_local(shape, &local) == VF_OK) {
    vf_shape s;
    int need, met;
    const int st = candidate(shape, n_pad, &local, &opt, &s, &need, &met);
    if (!st) {
      ++tried;
      if (met && (best_need < 0 || !best_met || need < 0.9 * best_need)) {
        best_need = need, best_met = met, best_shape = s, best_profile = local, best_neck = 0;
        best_local = 1;
      }
    }
  }
  if (best_need < 0) return last_st ? last_st : VF_EBADSHAPE;
  if (!best_met) { /* truncating below what the shape needs would lose it: keep it as it is */
    r->profile = o->profile;
    r->neck = 0;
    r->local = 0;
    r->n_before = r->n_harmonics = shape->n_harmonics;
    r->tail = vf_dynamics_tail(shape, 0.2);
    r->candidates = tried;
    r->met = 0;
    return VF_OK;
  }
  r->profile = best_profile;
  r->neck = best_neck && best_profile.neck_density > 1.0;
  r->local = best_local;
  r->n_before = shape->n_harmonics;
  r->n_harmonics = best_shape.n_harmonics;
  r->tail = vf_dynamics_tail(&best_shape, 0.2);
  r->candidates = tried;
  r->met = best_met;
  *shape = best_shape;
  return VF_OK;
}
