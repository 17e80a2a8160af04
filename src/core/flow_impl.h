/* vesiflow: the settings of a velocity provider, taken from one and given to another
 * (the team of vf_flow_jacobian, the workers of a barrier sweep).  Internal to the core. */
#ifndef VESIFLOW_FLOW_IMPL_H
#define VESIFLOW_FLOW_IMPL_H

#include "vesiflow/flow.h"

/* Everything of a vf_flow that sets what it computes and how (flow.h), none of its work
 * arrays, cache or team. */
typedef struct vf__flow_settings {
  int nodes_rule;
  double gauge_rate;
  vf_gauge_profile gauge;
  double pull_force;
  int pull_power;
  double pull_scale;
  double bending;
  int threads, jacobian_differences;
} vf__flow_settings;

void vf__flow_settings_take(vf__flow_settings *settings, const vf_flow *flow);
void vf__flow_settings_apply(vf_flow *flow, const vf__flow_settings *settings);

#endif
