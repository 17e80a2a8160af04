/* vesiflow: growth rates of normal perturbations about a stationary state.
 *
 * Linearising d(coefficients)/dt = F(y) about a stationary state y* gives
 * J = dF/dy (central differences of the one velocity evaluation).  Two kinds of
 * eigen-directions of J are not shape modes and are removed:
 *  - perturbations that change area or volume.  The exact dynamics conserves
 *    both, so grad A . F = grad V . F = 0 for every shape and, at F = 0,
 *    grad A^T J = grad V^T J = 0: the subspace W of coefficient perturbations
 *    orthogonal to grad A and grad V is invariant under J.  The spectrum is
 *    computed for Q^T J Q, with Q an orthonormal basis of W (QR of [gA gV]).
 *  - pure reparametrisations (tangential gauge).  The normal velocity depends on
 *    the shape only, so a perturbation that moves nodes along the curve leaves
 *    v.n unchanged and evolves by the gauge rule alone.  Its eigenvector has no
 *    normal displacement: each eigenvector is mapped to its normal displacement
 *    n . dR at the nodes, and those whose normal part is below 1e-6 of the
 *    displacement are dropped as gauge modes.  With the adaptive gauge of the velocity core
 *    (velocity.h) reparametrisations decay at exactly -gamma: eigenvalues within
 *    1e-3 gamma of -gamma whose normal part is below 5 % are dropped too (a
 *    physical mode there would mix with them; change gamma to see it).
 * What remains are modes of the normal displacement: 'translation' when the
 * normal displacement is that of a rigid shift along z (n_z up to a factor:
 * correlation above 0.999; growth rate = strain rate in flow), 'shape'
 * otherwise.  Parity: 'sym' for modes in the odd harmonics (z -> -z even
 * shape change), 'asym' for the even harmonics. */
#ifndef VESIFLOW_SPECTRUM_H
#define VESIFLOW_SPECTRUM_H

#include "vesiflow/dynamics.h"
#include "vesiflow/export.h"
#include "vesiflow/shape.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VF_SPECTRUM_MAX 1100

typedef enum vf_mode_kind { VF_MODE_SHAPE = 0, VF_MODE_TRANSLATION = 1 } vf_mode_kind;
typedef enum vf_parity { VF_PARITY_SYM = 0, VF_PARITY_ASYM = 1 } vf_parity;

typedef struct vf_mode {
  double re, im; /* growth rate lambda (internal units: 1/t_kappa, kappa = eta = a = 1) */
  vf_parity parity;
  vf_mode_kind kind;
  double normal_fraction; /* |n.dR| / |dR| over the nodes of the eigenvector */
  double gauge_shift;     /* |lambda - lambda'| against the second gauge (0 if not compared) */
} vf_mode;

typedef struct vf_spectrum {
  int count; /* modes kept, sorted by decreasing real part */
  vf_mode modes[VF_SPECTRUM_MAX];
  int gauge_modes_removed; /* pure reparametrisations and gauge-dependent modes */
} vf_spectrum;

typedef struct vf_spectrum_options {
  int parity;                    /* -1: all, VF_PARITY_SYM, VF_PARITY_ASYM */
  double fd_step;                /* relative central-difference step (default 1e-5) */
  vf_jacobian_fn jacobian;       /* the provider's Jacobian (NULL: vf_dynamics_jacobian) */
  const double *jacobian_matrix; /* dF/dy already evaluated at this shape and rate with this
                                  * provider (NULL: evaluate it) */
  double gauge_rate;             /* the provider's gauge relaxation rate gamma (default 1, flow.h):
                                  * modes at lambda = -gamma with little normal displacement are
                                  * gauge modes (0: use the normal-displacement test alone) */
  /* Optional second provider context of the same velocity function whose gauge
   * relaxes at compare_gauge_rate != gauge_rate: only eigenvalues found in both
   * spectra are kept, each with its shift as gauge_shift: within 1e-6 max(1, |lambda|),
   * or, for a near-marginal mode (|lambda| below a tenth of both gauge rates) of
   * which at least a fifth is normal displacement, within 1e-2.  Physical growth
   * rates do not depend on the gauge: their shift is the discretisation error
   * (1e-7..1e-5 measured at v = 0.4 near its fold with N = 64..96, up to 1.6e-3
   * at v = 0.3, N = 48, next to the fold); the near-marginal ones decide stability
   * and are kept through that error (with 1e-6 alone the leading modes of
   * under-resolved states were dropped).  The top tangential modes of the
   * truncated series leak into the normal displacement and sit near
   * -gamma - mu(N), so they move (by 1e-2..0.4) and are mostly tangential. */
  void *compare_ctx;
  double compare_gauge_rate;
} vf_spectrum_options;

VF_EXPORT void vf_spectrum_options_default(vf_spectrum_options *options);

/* Spectrum of the stationary state `shape` at strain rate `rate`.  For the
 * asymmetric modes the shape must be in the general space (symmetric = 0);
 * a symmetric shape gives the symmetric modes only. */
VF_EXPORT int vf_spectrum_compute(vf_velocity_fn velocity, void *velocity_ctx,
                                  const vf_shape *shape, double rate,
                                  const vf_spectrum_options *options, vf_spectrum *spectrum);

/* Normal displacement profile (n . dR at tau[i], i < n_points) of the k-th mode
 * of the last computation is not kept; recompute with this function. */
VF_EXPORT int vf_spectrum_mode_profile(vf_velocity_fn velocity, void *velocity_ctx,
                                       const vf_shape *shape, double rate,
                                       const vf_spectrum_options *options, int k, int n_points,
                                       double *tau, double *normal_displacement);

#ifdef __cplusplus
}
#endif
#endif
