/* vesiflow: the velocity provider of the higher layers (dynamics, stationary
 * states, spectra) on top of the one Stokes evaluation vf_velocity_evaluate.
 *
 * A vf_flow owns a velocity workspace sized for the shape it is asked about:
 * n = max(48, 2N + 8) nodes for N harmonics (the node fields must resolve the
 * velocity, whose spectrum is wider than the shape's), rebuilt when N changes.
 * One vf_flow per thread; vf_flow_jacobian spreads its columns over a team of
 * further providers with the same settings that the flow owns, one per thread. */
#ifndef VESIFLOW_FLOW_H
#define VESIFLOW_FLOW_H

#include "vesiflow/dynamics.h"
#include "vesiflow/export.h"
#include "vesiflow/velocity.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vf_flow {
  int n_nodes;              /* 0: not allocated */
  int nodes_rule;           /* fixed node count (0: the rule above) */
  double gauge_rate;        /* tangential gauge relaxation rate gamma (velocity.h), default 1 */
  vf_gauge_profile gauge;   /* the gauge's target profile (velocity.h, gauge.h), default
                               uniform in arc length (vf_gauge_profile_graded(0)) */
  double pull_force;        /* pulling force density at |z| = pull_scale (velocity.h), default 0 */
  int pull_power;           /* its profile (z / pull_scale)^pull_power n, default 8 */
  double pull_scale;        /* default 1 */
  double bending;           /* factor of the bending force (velocity.h), default 1; 0 off */
  int threads;              /* columns of vf_flow_jacobian in parallel (0: OpenMP's maximum) */
  int jacobian_differences; /* vf_flow_jacobian: 0 the analytic Jacobian (velocity.h),
                               1 central differences of the velocity (the check) */
  /* A provider with the same settings but another gauge_rate (the spectra's
   * second gauge): when its last analytic Jacobian is of the same shape and
   * rate, vf_flow_jacobian takes this flow's from it (the evaluation is affine in
   * the gauge rate) instead of evaluating.  NULL: none. */
  const struct vf_flow *gauge_partner;
  /* the last analytic Jacobian, its gauge-rate derivative, the rates and theirs */
  double *cache;
  int cache_m, cache_valid;
  vf_shape cache_shape;
  double cache_rate, cache_gauge_rate;
  vf_gauge_profile cache_gauge; /* the gauge profile of the cached Jacobian */
  struct {                      /* the settings it was evaluated with */
    double pull_force, pull_scale, bending;
    int pull_power, n_nodes;
  } cache_settings;
  vf_velocity_workspace workspace;
  vf_velocity_result result; /* of the last evaluation */
  struct vf_flow *team;      /* threads - 1 helpers, allocated on first use */
  int team_size;
} vf_flow;

/* An empty provider, whose work arrays the first evaluation allocates (vf_flow_free
 * releases them); n_nodes > 0 fixes the node count, 0 follows the rule. */
VF_EXPORT void vf_flow_alloc(vf_flow *flow, int n_nodes);
VF_EXPORT void vf_flow_free(vf_flow *flow);

/* The node count used for N harmonics. */
VF_EXPORT int vf_flow_nodes(const vf_flow *flow, int n_harmonics);

/* vf_velocity_fn of dynamics.h with ctx = vf_flow *: d(coefficients)/dt, max |v.n|
 * and sigma0 of `shape` at strain rate `rate`.  flow->result keeps the node fields. */
VF_EXPORT int vf_flow_velocity(void *ctx, const vf_shape *shape, double rate,
                               vf_shape *rate_of_change, vf_flow_info *info);

/* vf_jacobian_fn of dynamics.h with ctx = vf_flow *: the analytic Jacobian of
 * vf_velocity_jacobian (fd_step unused), or with flow->jacobian_differences the
 * central-difference Jacobian of vf_dynamics_jacobian, its columns evaluated by
 * flow->threads providers concurrently (the flow and its team). */
VF_EXPORT int vf_flow_jacobian(void *ctx, const vf_shape *shape, double rate, double fd_step,
                               double *f, double *jac);

#ifdef __cplusplus
}
#endif
#endif
