/* vesiflow: membrane tension from inextensibility (paper eq. sigma_system).
 *
 * sigma(tau) = sum_{k=0..Ns} sigma_k cos(pi k tau) is chosen to minimise the
 * L2 norm over tau of the surface divergence of the total membrane velocity,
 *     div_s v = (P_tau d_tau v_rho + Z_tau d_tau v_z) / |R_tau|^2 + v_rho / P
 * (paper appendix A, eq. surface_div_v), with v = v_ext + SL[f_kappa + f_sigma],
 * v_ext = rate (-rho/2, z) and f_sigma = grad_s sigma - n sigma H.  The
 * residual is sampled at the n nodes (uniform in tau, so the sum is the
 * midpoint rule for the integral) and the least-squares problem is solved by
 * Householder QR with column pivoting (never by normal equations).
 *
 * Gauge: on a sphere a constant tension makes no flow (the single layer of the
 * normal vanishes), so the problem has a null direction.  Columns whose pivoted
 * R diagonal falls below VF_TENSION_RTOL |R_00| are dropped and their
 * coefficients set to zero (the basic least-squares solution).  On a sphere the
 * constant-tension column is numerically zero, is pivoted last and dropped, so
 * sigma_0 = 0: the tension is then defined up to this constant, which is
 * physically the undetermined pressure jump.  The reported condition number is
 * the 1-norm estimate 1/rcond of R (infinite when R is singular). */
#ifndef VESIFLOW_TENSION_H
#define VESIFLOW_TENSION_H

#include "vesiflow/export.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define VF_TENSION_RTOL 1e-10

typedef struct vf_tension_info {
  int n_modes;     /* Ns + 1 */
  int rank;        /* columns kept */
  double cond;     /* 1-norm condition estimate of the pivoted R (inf if singular) */
  double residual; /* rms over the nodes of div_s v after the solve */
} vf_tension_info;

/* The pivoted QR of G, kept to solve for several right-hand sides (the velocity's
 * evaluation and its Jacobian share one).  With LAPACK (the one of OpenBLAS, found by
 * configure) the factorisation is LAPACK's blocked dgeqp3, otherwise GSL's QRPT; both
 * pivot columns by norm (Businger-Golub) and give the truncation above.  Not shared
 * between threads: solving uses the factor's scratch. */
typedef struct vf_tension_factor {
  int m, k;         /* rows and columns of G */
  int rank;         /* columns kept */
  double rcond;     /* the 1-norm reciprocal condition estimate of R (0 if singular) */
  double *a;        /* the factors (m k) */
  double *tau;      /* Householder scalars (k) */
  int *perm;        /* column j of G P is column perm[j] of G (k) */
  double *scratch;  /* for the solves */
  size_t capacity;  /* doubles in a */
  size_t scratch_n; /* doubles in scratch */
} vf_tension_factor;

/* An empty factor, whose arrays the factorisations allocate as they need them;
 * vf_tension_factor_free releases them. */
VF_EXPORT void vf_tension_factor_alloc(vf_tension_factor *f);
VF_EXPORT void vf_tension_factor_free(vf_tension_factor *f);

/* Factor an m x k row-major G (m >= k): VF_ENONFINITE for a non-finite entry,
 * VF_ESINGULAR for G = 0; f is reused (its storage grows as needed). */
VF_EXPORT int vf_tension_factor_compute(vf_tension_factor *f, const double *G, int m, int k);

/* X = the basic least-squares solution of G X = B for nrhs right-hand sides (B m x nrhs,
 * X k x nrhs, row-major) with the factor of vf_tension_factor_compute. */
VF_EXPORT int vf_tension_factor_solve(vf_tension_factor *f, const double *B, int nrhs, double *X);

/* vf_tension_lsq below with the factor kept in f. */
VF_EXPORT int vf_tension_factor_lsq(vf_tension_factor *f, const double *G, const double *b, int m,
                                    int k, double *x, vf_tension_info *info);

/* Solve min || G x - b ||_2 for an m x k row-major G (m >= k) by pivoted QR
 * with the truncation above; x has k entries.  Fails with VF_ESINGULAR if G = 0. */
VF_EXPORT int vf_tension_lsq(const double *G, const double *b, int m, int k, double *x,
                             vf_tension_info *info);

/* The same for nrhs right-hand sides at once (B m x nrhs, X k x nrhs, row-major):
 * one factorisation, used by the Jacobian of the velocity (velocity.h). */
VF_EXPORT int vf_tension_lsq_many(const double *G, const double *B, int m, int k, int nrhs,
                                  double *X);

#ifdef __cplusplus
}
#endif
#endif
