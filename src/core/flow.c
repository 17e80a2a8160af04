/* vesiflow: velocity provider on the Stokes core (see flow.h). */
#include "vesiflow/flow.h"
#include "flow_impl.h"
#include "vesiflow/gauge.h"
#include "vesiflow/status.h"

#ifdef _OPENMP
#include <omp.h>
#endif
#include <math.h>
#include <stdlib.h>
#include <string.h>

void vf_flow_alloc(vf_flow *flow, int n_nodes) {
  memset(flow, 0, sizeof *flow);
  flow->nodes_rule = n_nodes > 0 ? n_nodes : 0;
  flow->gauge_rate = 1.0;
  vf_gauge_profile_graded(&flow->gauge, 0.0);
  flow->pull_force = 0.0;
  flow->pull_power = 8;
  flow->pull_scale = 1.0;
  flow->bending = 1.0;
}

void vf__flow_settings_take(vf__flow_settings *s, const vf_flow *f) {
  *s = (vf__flow_settings){f->nodes_rule, f->gauge_rate, f->gauge,
                           f->pull_force, f->pull_power, f->pull_scale,
                           f->bending,    f->threads,    f->jacobian_differences};
}

void vf__flow_settings_apply(vf_flow *f, const vf__flow_settings *s) {
  f->nodes_rule = s->nodes_rule;
  f->gauge_rate = s->gauge_rate;
  f->gauge = s->gauge;
  f->pull_force = s->pull_force;
  f->pull_power = s->pull_power;
  f->pull_scale = s->pull_scale;
  f->bending = s->bending;
  f->threads = s->threads;
  f->jacobian_differences = s->jacobian_differences;
}

static void release_workspace(vf_flow *flow) {
  if (flow->n_nodes > 0) {
    vf_velocity_result_free(&flow->result);
    vf_velocity_workspace_free(&flow->workspace);
  }
  flow->n_nodes = 0;
}

void vf_flow_free(vf_flow *flow) {
  if (!flow) return;
  for (int k = 0; k < flow->team_size; ++k) vf_flow_free(&flow->team[k]);
  free(flow->team);
  flow->team = NULL;
  flow->team_size = 0;
  free(flow->cache);
  flow->cache = NULL;
  flow->cache_m = 0;
  flow->cache_valid = 0;
  release_workspace(flow);
}

int vf_flow_nodes(const vf_flow *flow, int n_harmonics) {
  if (flow->nodes_rule > 0) return flow->nodes_rule;
  int n = 2 * n_harmonics + 8;
  if (n < 48) n = 48;
  if (n > VF_MAX_NODES) n = VF_MAX_NODES;
  return n;
}

/* The workspace for `shape`'s node count, with the flow's settings. */
static int prepare_workspace(vf_flow *flow, const vf_shape *shape) {
  const int n = vf_flow_nodes(flow, shape->n_harmonics);
  if (shape->n_harmonics >= n) return VF_ERANGE;
  if (flow->n_nodes != n) {
    release_workspace(flow);
    int st = vf_velocity_workspace_alloc(&flow->workspace, n, 0);
    if (st) return st;
    st = vf_velocity_result_alloc(&flow->result, n, 0);
    if (st) {
      vf_velocity_workspace_free(&flow->workspace);
      return st;
    }
    flow->n_nodes = n;
  }
  flow->workspace.gauge_rate = flow->gauge_rate;
  flow->workspace.gauge = flow->gauge;
  flow->workspace.pull_force = flow->pull_force;
  flow->workspace.pull_power = flow->pull_power;
  flow->workspace.pull_scale = flow->pull_scale;
  flow->workspace.bending = flow->bending;
  return VF_OK;
}

int vf_flow_velocity(void *ctx, const vf_shape *shape, double rate, vf_shape *rate_of_change,
                     vf_flow_info *info) {
  vf_flow *flow = ctx;
  if (!flow || !shape || !rate_of_change || !isfinite(rate)) return VF_EINVAL;
  int st = prepare_workspace(flow, shape);
  if (st) return st;
  st = vf_velocity_evaluate(&flow->workspace, shape, rate, &flow->result);
  if (st) return st;
  if (!isfinite(flow->result.max_vn) || !isfinite(flow->result.sigma0)) return VF_ENONFINITE;
  *rate_of_change = flow->result.rate;
  rate_of_change->n_harmonics = shape->n_harmonics;
  rate_of_change->symmetric = shape->symmetric;
  if (info) {
    info->max_normal_velocity = flow->result.max_vn;
    info->tension_midplane = flow->result.sigma0;
  }
  return VF_OK;
}

/* The analytic Jacobian (velocity.h) in the packing of vf_dynamics_pack. */
static int analytic_jacobian(vf_flow *flow, const vf_shape *shape, double rate, double *f,
                             double *jac) {
  if (!isfinite(rate)) return VF_EINVAL;
  int st = prepare_workspace(flow, shape);
  if (st) return st;
  const int m = vf_dynamics_unknowns(shape);
  /* which coefficient each packed entry is: pack a shape whose entries name themselves */
  vf_shape *code = malloc(sizeof *code);
  double *y = malloc((size_t)m * sizeof *y);
  int *comp = malloc(2 * (size_t)m * sizeof *comp);
  if (!code || !y || !comp) {
    free(code);
    free(y);
    free(comp);
    return VF_ENOMEM;
  }
  *code = *shape;
  for (int j = 0; j <= VF_MAX_HARMONICS; ++j) {
    code->rho[j] = j;
    code->z[j] = -1.0 - j;
  }
  vf_dynamics_pack(code, y);
  int *harm = comp + m;
  for (int c = 0; c < m; ++c) {
    comp[c] = y[c] < 0.0;
    harm[c] = comp[c] ? (int)(-y[c] - 1.0) : (int)y[c];
  }
  /* the cache: this Jacobian, its gauge-rate derivative, the rates and theirs */
  if (flow->cache_m != m) {
    free(flow->cache);
    flow->cache = malloc((2 * (size_t)m * m + 2 * (size_t)m) * sizeof *flow->cache);
    flow->cache_m = flow->cache ? m : 0;
  }
  flow->cache_valid = 0;
  double *jg = flow->cache ? flow->cache + (size_t)m * m : NULL;
  double *rg = jg ? jg + (size_t)m * m + m : NULL;
  st = vf_velocity_jacobian(&flow->workspace, shape, rate, m, comp, harm, &flow->result, jac, jg,
                            rg);
  if (!st) {
    *code = flow->result.rate;
    code->n_harmonics = shape->n_harmonics;
    code->symmetric = shape->symmetric;
    double *fc = jg ? jg + (size_t)m * m : y; /* y is free now */
    vf_dynamics_pack(code, fc);
    if (f) memcpy(f, fc, (size_t)m * sizeof *f);
    if (flow->cache) {
      memcpy(flow->cache, jac, (size_t)m * m * sizeof *jac);
      flow->cache_shape = *shape;
      flow->cache_rate = rate;
      flow->cache_gauge_rate = flow->gauge_rate;
      flow->cache_gauge = flow->gauge;
      flow->cache_settings.pull_force = flow->pull_force;
      flow->cache_settings.pull_power = flow->pull_power;
      flow->cache_settings.pull_scale = flow->pull_scale;
      flow->cache_settings.n_nodes = flow->n_nodes;
      flow->cache_settings.bending = flow->bending;
      flow->cache_valid = 1;
    }
  }
  free(code);
  free(y);
  free(comp);
  return st;
}

static int same_profile(const vf_gauge_profile *a, const vf_gauge_profile *b) {
  if (a->grading != b->grading || a->neck_density != b->neck_density ||
      a->neck_position != b->neck_position || a->neck_width != b->neck_width ||
      a->n_modes != b->n_modes)
    return 0;
  for (int k = 0; k < a->n_modes; ++k)
    if (a->log_psi[k] != b->log_psi[k]) return 0;
  return 1;
}

/* The partner's cached Jacobian at another gauge rate, if it is of this shape,
 * rate and settings: J(gamma) = J(gamma') + (gamma - gamma') dJ/dgamma. */
static int from_partner(const vf_flow *flow, const vf_shape *shape, double rate, double *f,
                        double *jac) {
  const vf_flow *p = flow->gauge_partner;
  const int m = vf_dynamics_unknowns(shape);
  if (!p || !p->cache_valid || p->cache_m != m || p->cache_rate != rate ||
      !same_profile(&p->cache_gauge, &flow->gauge) ||
      p->cache_settings.pull_force != flow->pull_force ||
      p->cache_settings.pull_power != flow->pull_power ||
      p->cache_settings.pull_scale != flow->pull_scale ||
      p->cache_settings.n_nodes != vf_flow_nodes(flow, shape->n_harmonics) ||
      p->cache_settings.bending != flow->bending ||
      p->cache_shape.n_harmonics != shape->n_harmonics ||
      p->cache_shape.symmetric != shape->symmetric ||
      memcmp(p->cache_shape.rho, shape->rho, (size_t)(shape->n_harmonics + 1) * sizeof(double)) ||
      memcmp(p->cache_shape.z, shape->z, (size_t)(shape->n_harmonics + 1) * sizeof(double)))
    return 0;
  const double dg = flow->gauge_rate - p->cache_gauge_rate;
  const double *jg = p->cache + (size_t)m * m, *fc = jg + (size_t)m * m, *fg = fc + m;
  for (size_t k = 0; k < (size_t)m * m; ++k) jac[k] = p->cache[k] + dg * jg[k];
  if (f)
    for (int k = 0; k < m; ++k) f[k] = fc[k] + dg * fg[k];
  return 1;
}

int vf_flow_jacobian(void *ctx, const vf_shape *shape, double rate, double fd_step, double *f,
                     double *jac) {
  vf_flow *flow = ctx;
  if (!flow || !shape || !jac) return VF_EINVAL;
  if (!flow->jacobian_differences) {
    if (from_partner(flow, shape, rate, f, jac)) return VF_OK;
    return analytic_jacobian(flow, shape, rate, f, jac);
  }
  int threads = flow->threads;
#ifdef _OPENMP
  if (threads <= 0) threads = omp_get_max_threads();
#endif
  if (threads < 1) threads = 1;
  if (threads > 64) threads = 64;
  if (flow->team_size < threads - 1) {
    vf_flow *team = realloc(flow->team, (size_t)(threads - 1) * sizeof *team);
    if (!team) return VF_ENOMEM;
    for (int k = flow->team_size; k < threads - 1; ++k) vf_flow_alloc(&team[k], 0);
    flow->team = team;
    flow->team_size = threads - 1;
  }
  /* the helpers: this flow's settings, each evaluating its own columns */
  vf__flow_settings settings;
  vf__flow_settings_take(&settings, flow);
  settings.threads = 1;
  settings.jacobian_differences = 1;
  void *contexts[64];
  contexts[0] = flow;
  for (int k = 0; k < threads - 1; ++k) {
    vf__flow_settings_apply(&flow->team[k], &settings);
    contexts[k + 1] = &flow->team[k];
  }
  return vf_dynamics_jacobian_parallel(vf_flow_velocity, contexts, threads, shape, rate, fd_step, f,
                                       jac);
}
