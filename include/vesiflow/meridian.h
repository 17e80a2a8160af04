/* vesiflow: is the meridian still a valid vesicle outline?
 *
 * The geometry needs rho > 0 and |R_tau| > 0 at the nodes (vf_geometry_compute
 * fails otherwise), but a run can go wrong in ways that pass that test: a neck
 * that closes (pinching: the shape is about to split into two vesicles, which
 * the model cannot follow), a meridian that crosses itself (the surface would
 * pass through itself), or nodes that crowd so much that the discretisation no
 * longer resolves the rest of the curve.  The dynamics checks these at every
 * accepted step and stops with the last good state, saying which one it was. */
#ifndef VESIFLOW_MERIDIAN_H
#define VESIFLOW_MERIDIAN_H

#include "vesiflow/export.h"
#include "vesiflow/geometry.h"
#include "vesiflow/grid.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum vf_meridian_fault {
  VF_MERIDIAN_OK = 0,
  VF_MERIDIAN_PINCHING = 1,          /* an interior minimum of rho below pinch * max rho */
  VF_MERIDIAN_SELF_INTERSECTION = 2, /* two non-adjacent pieces of the meridian cross */
  VF_MERIDIAN_NODE_CROWDING = 3      /* largest / smallest node spacing above crowding */
} vf_meridian_fault;

typedef struct vf_meridian_limits {
  double pinch;    /* default 1e-3 */
  double crowding; /* default 1e3 */
} vf_meridian_limits;

VF_EXPORT void vf_meridian_limits_default(vf_meridian_limits *limits);

typedef struct vf_meridian_check {
  vf_meridian_fault fault;
  double neck_ratio;    /* smallest interior local minimum of rho / max rho (1 if none) */
  double spacing_ratio; /* largest / smallest distance of consecutive nodes */
  double tau_a, tau_b;  /* where: the neck (tau_a), or the two crossing pieces */
} vf_meridian_check;

/* Checks the node polygon of `geometry` on `grid` (closed by the two poles on the
 * axis).  Returns VF_OK, or VF_EBADSHAPE with check->fault saying why. */
VF_EXPORT int vf_meridian_check_geometry(const vf_geometry *geometry, const vf_grid *grid,
                                         const vf_meridian_limits *limits,
                                         vf_meridian_check *check);

/* The fault in words, e.g. "pinching: the neck at tau=0.5 has 4.2e-04 of the
 * largest radius"; writes at most size bytes (always terminated). */
VF_EXPORT int vf_meridian_describe(const vf_meridian_check *check, char *text, size_t size);

#ifdef __cplusplus
}
#endif
#endif
