/* vesiflow: the slender model of the paper's section 2.1, the closed-form barrier
 * that the full constrained computation of pulling.h is compared with. */
#ifndef VESIFLOW_SLENDER_H
#define VESIFLOW_SLENDER_H

#include "vesiflow/export.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The slender model of paper section 2.1 (kappa = eta = 1).  A stretched
 * vesicle is a tube of area S_tube = S - 4 pi a^2 (the volume in a ball of
 * radius a = (3V/(4pi))^(1/3)) between the two ends; a tube of length 2L and
 * radius r = S_tube/(4 pi L) has bending energy 8 pi^2 kappa L^2 / S_tube
 * (eq. Helfrich_tube_energy with its prefactor), which the model writes as a
 * spring about the equilibrium half-length L0,
 *   E(L) = E0 + k (L - L0)^2,   k = 8 pi^2 kappa / S_tube,
 * so that the force holding each end against bending is F_kappa = (1/2) dE/dL
 * = k (L - L0).  The extensional flow drags each half outwards with the
 * slender-body force (axial drag 2 pi eta / Lambda per unit length, relative
 * velocity rate z, integrated over 0 < z < L)
 *   F_eta(L) = pi eta rate L^2 / Lambda,   Lambda = ln(2 L0 / R0) >= 1 fixed
 * (the paper's ln(# L/R) with # = 2, frozen at the reference shape).  The
 * pulling force is F = F_kappa - F_eta = k (L - L0) - beta L^2, beta = pi
 * rate / Lambda, and F_eff(L) = 2 int_{L_s}^{L} F dL' (both ends).  Closed
 * forms: the stationary lengths are the roots L_s < L_u of F,
 *   L_{s,u} = (k -+ sqrt(k^2 - 4 beta k L0)) / (2 beta),
 * which merge at rate_c = k Lambda / (4 pi L0); the barrier is
 *   F_eff(L_u) = (beta/3) (L_u - L_s)^3,
 * -> (16/3) k L0^2 (1 - rate/rate_c)^(3/2) at the fold and
 * -> k^3 Lambda^2 / (3 pi^2 rate^2) for rate << rate_c, with L_u -> k Lambda / (pi rate). */
typedef struct vf_slender_model {
  double area, volume;
  double length0;    /* L0 */
  double log_factor; /* Lambda */
  double tube_area;  /* S_tube */
  double stiffness;  /* k */
  double energy0;    /* E0 */
} vf_slender_model;

/* From the vesicle's area and volume, the equilibrium half-length L0,
 * central radius R0 and energy E0.  VF_EDOMAIN if S <= 4 pi a^2 (a sphere). */
VF_EXPORT int vf_slender_init(vf_slender_model *model, double area, double volume, double length0,
                              double radius0, double energy0);

/* F(L) and F_eff(L) (from L_s; needs rate < rate_c) at `rate`; either may be NULL. */
VF_EXPORT int vf_slender_eval(const vf_slender_model *model, double rate, double length,
                              double *force, double *work);

/* rate_c, L_s, L_u and the barrier at 0 < rate < rate_c (VF_EDOMAIN otherwise;
 * rate_c is set in any case when the pointer is given). */
VF_EXPORT int vf_slender_barrier(const vf_slender_model *model, double rate, double *barrier,
                                 double *length_stable, double *length_saddle, double *rate_c);

#ifdef __cplusplus
}
#endif
#endif
