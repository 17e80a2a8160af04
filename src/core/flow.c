/* vesiflow: velocity provider on the Stokes core (see flow.h). */
#include "vesiflow/flow.h"
#include "vesiflow/status.h"

#ifdef _OPENMP
#include <omp.h>
#endif
#include <math.h>
#include <stdlib.h>
#include <string.h>

void vf_flow_init(vf_flow *flow, int n_nodes) {
  memset(flow, 0, sizeof *flow);
  flow->nodes_rule = n_nodes > 0 ? n_nodes : 0;
  flow->gauge_rate = 1.0;
  flow->gauge_grading = 0.0;
  flow->pull_force = 0.0;
  flow->pull_power = 8;
  flow->pull_scale = 1.0;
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
  flow->workspace.gauge_grading = flow->gauge_grading;
  flow->workspace.pull_force = flow->pull_force;
  flow->workspace.pull_power = flow->pull_power;
  flow->workspace.pull_scale = flow->pull_scale;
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
  st = vf_velocity_jacobian(&flow->workspace, shape, rate, m, comp, harm, &flow->result, jac);
  if (!st && f) {
    *code = flow->result.rate;
    code->n_harmonics = shape->n_harmonics;
    code->symmetric = shape->symmetric;
    vf_dynamics_pack(code, f);
  }
  free(code);
  free(y);
  free(comp);
  return st;
}

int vf_flow_jacobian(void *ctx, const vf_shape *shape, double rate, double fd_step, double *f,
                     double *jac) {
  vf_flow *flow = ctx;
  if (!flow || !shape || !jac) return VF_EINVAL;
  if (!flow->jacobian_differences) return analytic_jacobian(flow, shape, rate, f, jac);
  int threads = flow->threads;
#ifdef _OPENMP
  if (threads <= 0) threads = omp_get_max_threads();
#endif
  if (threads < 1) threads = 1;
  if (threads > 64) threads = 64;
  if (flow->team_size < threads - 1) {
    vf_flow *team = realloc(flow->team, (size_t)(threads - 1) * sizeof *team);
    if (!team) return VF_ENOMEM;
    for (int k = flow->team_size; k < threads - 1; ++k) vf_flow_init(&team[k], 0);
    flow->team = team;
    flow->team_size = threads - 1;
  }
  void *contexts[64];
  contexts[0] = flow;
  for (int k = 0; k < threads - 1; ++k) {
    vf_flow *helper = &flow->team[k];
    helper->nodes_rule = flow->nodes_rule;
    helper->gauge_rate = flow->gauge_rate;
    helper->gauge_grading = flow->gauge_grading;
    helper->pull_force = flow->pull_force;
    helper->pull_power = flow->pull_power;
    helper->pull_scale = flow->pull_scale;
    helper->threads = 1;
    helper->jacobian_differences = 1;
    contexts[k + 1] = helper;
  }
  return vf_dynamics_jacobian_parallel(vf_flow_velocity, contexts, threads, shape, rate, fd_step, f,
                                       jac);
}
