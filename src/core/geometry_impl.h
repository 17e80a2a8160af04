/* vesiflow: the two stages of vf_geometry_from_curve, for callers that take the
 * tau-derivatives of the mean curvature of many curves at once (the Jacobian's
 * geometric derivatives, velocity.c).  Internal to the core. */
#ifndef VESIFLOW_GEOMETRY_IMPL_H
#define VESIFLOW_GEOMETRY_IMPL_H

#include "vesiflow/geometry.h"
#include "vesiflow/grid.h"

/* The pointwise fields of `curve` at the grid's nodes up to the mean curvature, and the
 * area, volume, energy, e and reduced volume; VF_EBADSHAPE at a node with rho <= 0 or
 * zero speed (the fields after it unset), VF_ENONFINITE for non-finite integrals. */
int vf__geometry_pointwise(const vf_shape_curve *curve, const vf_grid *grid, vf_geometry *g);

/* The rest (mean_curvature_s, laplacian_h, bending_force) from the nodes' h_tau,
 * h_tautau and h_tau / sin(theta) of the mean curvature left by the first stage. */
void vf__geometry_finish(const vf_shape_curve *curve, const vf_grid *grid, const double *h_tau,
                         const double *h_tautau, const double *h_tau_over_sin, vf_geometry *g);

#endif
