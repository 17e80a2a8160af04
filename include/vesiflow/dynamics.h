/* vesiflow: shape dynamics dR/dt . n = v . n on top of one velocity evaluation.
 *
 * The state of the integrators is the vector of Fourier coefficients of the
 * shape (vf_dynamics_pack): in the up-down symmetric subspace the odd P_j and
 * odd Z_j only, otherwise P_1..P_N and Z_0..Z_N.  The right-hand side is the
 * rate of change of the coefficients supplied by a velocity provider (the
 * Stokes core: normal velocity v.n from the boundary integral plus the
 * tangential gauge velocity); the Jacobian for the implicit methods is formed
 * by central differences of that one function, column by column.
 *
 * Area and volume are invariants of the exact dynamics; the run measures their
 * relative drift against the reference values at every accepted step and stops
 * with VF_EDRIFT when it exceeds drift_tol (1e-7 by default, the paper's
 * criterion), keeping the last good state; with the resolution rule on (tail_tol)
 * the interval is first done again at more harmonics while N can rise.  Every accepted step is also
 * checked for pinching, self-intersection and node crowding (meridian.h): VF_EBADSHAPE, with the
 * fault in words in the report. */
#ifndef VESIFLOW_DYNAMICS_H
#define VESIFLOW_DYNAMICS_H

#include "vesiflow/export.h"
#include "vesiflow/geometry.h"
#include "vesiflow/grid.h"
#include "vesiflow/shape.h"
#include "vesiflow/stepper.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What one velocity evaluation reports besides the rate of change. */
typedef struct vf_flow_info {
  double max_normal_velocity; /* max |v.n| over the nodes */
  double tension_midplane;    /* sigma0 */
} vf_flow_info;

/* d(coefficients)/dt of `shape` in extensional flow of strain rate `rate`,
 * written as a vf_shape of the same N and symmetry. */
typedef int (*vf_velocity_fn)(void *ctx, const vf_shape *shape, double rate,
                              vf_shape *rate_of_change, vf_flow_info *info);

/* Number of unknowns of the shape's subspace, and packing to/from a vector. */
VF_EXPORT int vf_dynamics_unknowns(const vf_shape *shape);
VF_EXPORT int vf_dynamics_pack(const vf_shape *shape, double *y);
VF_EXPORT int vf_dynamics_unpack(const double *y,
                                 vf_shape *shape); /* N and symmetry taken from *shape */

/* F = packed d(coefficients)/dt at the packed unknowns y: `shape` gives N and the
 * symmetry and is overwritten with the unpacked shape; info may be NULL.  The
 * one evaluation of the right-hand side that the steppers and Newton share. */
VF_EXPORT int vf_dynamics_rate(vf_velocity_fn velocity, void *velocity_ctx, const double *y,
                               double rate, vf_shape *shape, double *f, vf_flow_info *info);

/* F = packed d(coefficients)/dt at `shape` (f, may be NULL) and its Jacobian
 * dF/dy (jac, n x n row-major, n = vf_dynamics_unknowns) by central differences
 * of the velocity provider with the step fd_step max|y| (0: 1e-5), 2n
 * evaluations.  This is the one Jacobian the steppers, Newton and the spectra use. */
VF_EXPORT int vf_dynamics_jacobian(vf_velocity_fn velocity, void *velocity_ctx,
                                   const vf_shape *shape, double rate, double fd_step, double *f,
                                   double *jac);

/* The same Jacobian with its columns shared among `count` contexts of the one
 * velocity function (separate workspaces, identical settings), one thread each:
 * the columns are the same evaluations as in vf_dynamics_jacobian, only run
 * concurrently.  contexts[0] also evaluates f. */
VF_EXPORT int vf_dynamics_jacobian_parallel(vf_velocity_fn velocity, void *const *contexts,
                                            int count, const vf_shape *shape, double rate,
                                            double fd_step, double *f, double *jac);

/* A provider's own Jacobian with the contract of vf_dynamics_jacobian (same
 * context as its velocity function).  The layers above take one optionally
 * (NULL: vf_dynamics_jacobian on the velocity function). */
typedef int (*vf_jacobian_fn)(void *ctx, const vf_shape *shape, double rate, double fd_step,
                              double *f, double *jac);

/* Area A, volume V, axial volume moment M = int z dV, and their gradients with
 * respect to the packed unknowns from the first variations dA = int H n.dR dS,
 * dV = int n.dR dS, dM = int z n.dR dS, on a grid of n_nodes (0: default).
 * Any output pointer may be NULL. */
VF_EXPORT int vf_dynamics_invariants(const vf_shape *shape, int n_nodes, double *area,
                                     double *volume, double *moment, double *grad_area,
                                     double *grad_volume, double *grad_moment);

/* The same on the default grid kept in `work` between calls (rebuilt when the node
 * count changes): a solver's constraints at every residual would otherwise build the
 * grid's trigonometric tables each time, which cost more than the geometry.  `work`
 * starts zeroed (or from vf_dynamics_invariants_work_alloc) and is released by
 * vf_dynamics_invariants_work_free; one per thread. */
typedef struct vf_dynamics_invariants_work {
  int n; /* nodes of grid and geometry (0: none yet) */
  vf_grid grid;
  vf_geometry geometry;
} vf_dynamics_invariants_work;

VF_EXPORT void vf_dynamics_invariants_work_alloc(vf_dynamics_invariants_work *work);
VF_EXPORT void vf_dynamics_invariants_work_free(vf_dynamics_invariants_work *work);
VF_EXPORT int vf_dynamics_invariants_kept(vf_dynamics_invariants_work *work, const vf_shape *shape,
                                          double *area, double *volume, double *moment,
                                          double *grad_area, double *grad_volume,
                                          double *grad_moment);

/* Normal and tangential node displacements of a packed coefficient perturbation
 * dy on the default grid of the shape: normal[i] = n . dR(tau_i); the node
 * parameters tau_i and surface weights dS_i are returned too (n_nodes values). */
VF_EXPORT int vf_dynamics_displacement(const vf_shape *shape, const double *dy, int n_nodes,
                                       double *tau, double *normal, double *tangential,
                                       double *surface_weight, double *normal_z);

/* The same map as a matrix, for many perturbations at once: normal_basis[i * n + k]
 * and tangential_basis[i * n + k] are the normal and tangential displacements at
 * node i of the k-th packed unknown (n = vf_dynamics_unknowns), on a grid of
 * n_nodes; tau, surface_weight and normal_z (n_nodes values each) as above.  Any
 * output pointer may be NULL. */
VF_EXPORT int vf_dynamics_displacement_basis(const vf_shape *shape, int n_nodes, double *tau,
                                             double *normal_basis, double *tangential_basis,
                                             double *surface_weight, double *normal_z);

typedef struct vf_history_row {
  double t, half_length, central_radius, max_radius, e, sigma0;
  double area_drift, volume_drift; /* relative to the reference area and volume */
  double max_normal_velocity;
  double dt;
  int n_harmonics;
  vf_method method;
} vf_history_row;

typedef int (*vf_history_fn)(void *ctx, const vf_history_row *row);

typedef struct vf_dynamics_options {
  vf_stepper_options stepper;
  double drift_tol;      /* relative area/volume drift allowed (default 1e-7) */
  double reference_area; /* 0: taken from the initial shape */
  double reference_volume;
  double fd_step;          /* relative central-difference step of the Jacobian (default 1e-5) */
  vf_jacobian_fn jacobian; /* NULL: vf_dynamics_jacobian */
  /* Resolution that follows the shape: after every output interval the
   * coefficient tail (largest |(P_j, Z_j)| over the top fifth of the harmonics,
   * relative to the largest overall) is compared with tail_tol; N is raised by a
   * quarter (exact zero padding) when the tail is above it, and lowered by a
   * fifth when the top two fifths are below tail_tol/100.  0 disables. */
  double tail_tol;
  int min_harmonics, max_harmonics;
  /* The drift budget (with tail_tol > 0): the area and volume drift an output interval may
   * add per unit time before it is done again at a quarter more harmonics.  0 (default):
   * half of drift_tol spread over the run, 0.5 drift_tol / (t_end - t); relax sets its own. */
  double drift_budget;
  /* relax: the stationary state solved for from the current shape where the approach
   * to it is slow (max |v.n| falls by less than a factor 0.9 an interval: a mode of
   * growth rate above -0.2 at check_every = 0.5, as near a fold).  finish(ctx, shape,
   * rate, &max_vn) solves in place (Newton, stationary.h) and returns a status; its state
   * is accepted when it converged, its half-length differs from the current one by at
   * most ten times the distance the slow mode has left to go (max |v.n| over its decay
   * rate) plus tail_tol, and max |v.n| there meets the tolerance; otherwise the
   * dynamics goes on.  NULL: none. */
  int (*finish)(void *ctx, vf_shape *shape, double rate, double *max_normal_velocity);
  void *finish_ctx;
  /* Called at each change of N with the resampled shape before the run goes on: it may
   * change the gauge profile of the velocity provider and reparametrise the shape to it
   * (the same curve to its coefficient tail), as the workbench does with the local
   * profile (gauge.h) of a lengthening tube.  Its status is not an error of the run.
   * NULL (default): none. */
  int (*regauge)(void *ctx, vf_shape *shape);
  void *regauge_ctx;
} vf_dynamics_options;

/* The coefficient tail measure used for the resolution rule. */
VF_EXPORT double vf_dynamics_tail(const vf_shape *shape, double fraction);

VF_EXPORT void vf_dynamics_options_default(vf_dynamics_options *options);

typedef struct vf_dynamics_report {
  vf_stepper_stats stats;
  double area_drift, volume_drift; /* at the end */
  double max_normal_velocity;      /* at the end */
  int outputs;
  int resolution_changes; /* times N was raised or lowered */
  int drift_refinements;  /* output intervals done again at higher N for the drift budget */
  int floor_raises;       /* relax: raises of N where max |v.n| stopped falling (its floor) */
  int finished;           /* relax: 1 when the stationary state was solved for (finish) */
  double finish_t;        /* the time of the dynamics' last state then */
  double finish_decay;    /* the decay rate of max |v.n| measured there (per unit time) */
  char fault[128];        /* VF_EBADSHAPE: what is wrong with the meridian, in words */
} vf_dynamics_report;

/* Advance `shape` from *t to t_end at strain rate `rate`, calling `history` at
 * every output time (every > 0: multiples of `every`; 0: only at t_end).  On
 * failure the shape and *t are the last accepted state and the status says why. */
VF_EXPORT int vf_dynamics_run(vf_velocity_fn velocity, void *velocity_ctx, vf_shape *shape,
                              double rate, double *t, double t_end, double every,
                              const vf_dynamics_options *options, vf_history_fn history,
                              void *history_ctx, vf_dynamics_report *report);

/* Run until max |v.n| <= vn_tol or t reaches t_max (VF_ENOCONV then); the
 * velocity is checked at the end of every interval of length `check_every`. */
VF_EXPORT int vf_dynamics_relax(vf_velocity_fn velocity, void *velocity_ctx, vf_shape *shape,
                                double rate, double *t, double vn_tol, double t_max,
                                double check_every, const vf_dynamics_options *options,
                                vf_history_fn history, void *history_ctx,
                                vf_dynamics_report *report);

#ifdef __cplusplus
}
#endif
#endif
