/* vesiflow: the ring Stokeslet (free-space Oseen tensor integrated over the
 * azimuth), Pozrikidis 1992 section 2.4, in the (rho, z) half plane.
 *
 * A ring of radius rho1 at height z1 carries a force density f (force per unit
 * length of the ring), f = f_rho e_rho + f_z e_z in the local cylindrical
 * frame.  The velocity it induces at the field point (rho, z) in a fluid of
 * viscosity eta is
 *     v_a(rho, z) = (1 / (8 pi eta)) S_ab(rho, z; rho1, z1) f_b,
 * so that for a surface force density f on a meridian,
 *     v(x) = (1 / (8 pi eta)) int S(x, x1) f(x1) dl(x1)   (dl: meridional arc length).
 * S already contains the ring radius (S ~ rho1 as rho1 -> 0).  The first index
 * a is the VELOCITY component at the field point, the second index b the
 * FORCE component on the ring.  Arrays are ordered
 *     S[0] = S_rho,rho   S[1] = S_rho,z   S[2] = S_z,rho   S[3] = S_z,z.
 * Sign: S is positive definite in the sense of the Oseen tensor (a force pushes
 * the fluid along it); tests pin this with the Stokes drag of a sphere.
 *
 * With dz = z1 - z, R+^2 = dz^2 + (rho + rho1)^2, r^2 = dz^2 + (rho - rho1)^2,
 * m = 4 rho rho1 / R+^2 and m1 = 1 - m = r^2 / R+^2, Pozrikidis' integrals
 * I10 ... I32 reduce (exactly, using the identity
 * (dz^2 + rho^2 + rho1^2) I31 = rho rho1 (I30 + I32)) to
 *     S_zz     = 4 rho1 [K + dz^2 E / r^2] / R+
 *     S_z,rho  = 2 dz [K + E (rho1^2 - rho^2 - dz^2) / r^2] / R+
 *     S_rho,z  = (2 rho1 dz / rho) [-K + E (dz^2 + rho1^2 - rho^2) / r^2] / R+
 *     S_rho,rho = 32 rho1^2 rho [F11 - dz^2 F31 / r^2] / R+^3
 * with F11 = [(1 - m/2) K - E] / m^2 and F31 = [(1 - m/2) E - m1 K] / m^2 (both
 * regular at m = 0, evaluated by their power series there); far from the ring
 * algebraically equivalent forms without the 1/rho are used, so the on-axis
 * limit (rho = 0: S_rho,rho = S_rho,z = 0) is exact.
 *
 * Log split: S = S_reg + S_log ln(m1), with S_log and S_reg analytic in the
 * positions of field point and ring near coincidence (the truncated split of
 * elliptic.h, so S_log stays analytic up to the axis).  As the ring approaches
 * the field point, S_log -> -I (the planar Stokeslet -ln r / (4 pi eta)). */
#ifndef VESIFLOW_KERNEL_H
#define VESIFLOW_KERNEL_H

#include "vesiflow/export.h"

#ifdef __cplusplus
extern "C" {
#endif

/* S at field point (rho, z), rho >= 0, from the ring (rho1, z1), rho1 >= 0.
 * VF_EDOMAIN if the two coincide (the kernel is log-infinite there). */
VF_EXPORT int vf_kernel_ring_stokeslet(double rho, double z, double rho1, double z1, double S[4]);

/* The log split for rho > 0, rho1 > 0, not coincident: S_reg, S_log and m1
 * (any of the outputs may be NULL). */
VF_EXPORT int vf_kernel_ring_stokeslet_split(double rho, double z, double rho1, double z1,
                                             double S_reg[4], double S_log[4], double *m1);

#ifdef __cplusplus
}
#endif
#endif
