/* vesiflow: the slender model of the paper's section 2.1 (see slender.h). */
#include "vesiflow/slender.h"
#include "vesiflow/status.h"

#include <math.h>
#include <string.h>

int vf_slender_init(vf_slender_model *m, double area, double volume, double length0, double radius0,
                    double energy0) {
  if (!m || !(area > 0.0) || !(volume > 0.0) || !(length0 > 0.0) || !(radius0 > 0.0) ||
      !isfinite(area) || !isfinite(volume) || !isfinite(length0) || !isfinite(radius0) ||
      !isfinite(energy0))
    return VF_EINVAL;
  const double a = cbrt(3.0 * volume / (4.0 * M_PI));
  const double st = area - 4.0 * M_PI * a * a;
  if (!(st > 1e-12 * area)) return VF_EDOMAIN;
  memset(m, 0, sizeof *m);
  m->area = area;
  m->volume = volume;
  m->length0 = length0;
  m->log_factor = fmax(1.0, log(2.0 * length0 / radius0));
  m->tube_area = st;
  m->stiffness = 8.0 * M_PI * M_PI / st;
  m->energy0 = energy0;
  return VF_OK;
}

int vf_slender_barrier(const vf_slender_model *m, double rate, double *barrier, double *ls,
                       double *lu, double *rate_c) {
  if (!m || !isfinite(rate)) return VF_EINVAL;
  const double k = m->stiffness, L0 = m->length0;
  if (rate_c) *rate_c = k * m->log_factor / (4.0 * M_PI * L0);
  if (!(rate > 0.0)) return VF_EDOMAIN; /* no saddle at rest: F grows without bound */
  const double beta = M_PI * rate / m->log_factor;
  const double disc = k * k - 4.0 * beta * k * L0;
  if (!(disc > 0.0)) return VF_EDOMAIN;
  const double sq = sqrt(disc);
  /* L_s = (k - sq)/(2 beta) without cancellation: 2 k L0 / (k + sq) */
  const double Ls = 2.0 * k * L0 / (k + sq), Lu = (k + sq) / (2.0 * beta);
  const double d = sq / beta;
  if (barrier) *barrier = beta * d * d * d / 3.0;
  if (ls) *ls = Ls;
  if (lu) *lu = Lu;
  return VF_OK;
}

int vf_slender_eval(const vf_slender_model *m, double rate, double L, double *force, double *work) {
  if (!m || !isfinite(rate) || !isfinite(L) || rate < 0.0) return VF_EINVAL;
  const double k = m->stiffness, L0 = m->length0, beta = M_PI * rate / m->log_factor;
  if (force) *force = k * (L - L0) - beta * L * L;
  if (work) {
    double Ls = L0;
    if (rate > 0.0) {
      int st = vf_slender_barrier(m, rate, NULL, &Ls, NULL, NULL);
      if (st) return st;
    }
    /* 2 int_{Ls}^{L} (k (x - L0) - beta x^2) dx */
    const double P = k * (0.5 * L * L - L0 * L) - beta * L * L * L / 3.0;
    const double Q = k * (0.5 * Ls * Ls - L0 * Ls) - beta * Ls * Ls * Ls / 3.0;
    *work = 2.0 * (P - Q);
  }
  return VF_OK;
}
