/* vesiflow: equilibrium shapes (least bending energy at fixed area and volume).
 *
 * Units: kappa = 1 and the volume-equivalent radius a = 1, so V = 4 pi/3 and
 * A = 4 pi v^(-2/3) for reduced volume v.
 *
 * The shape minimises E = (1/2) int H^2 dS subject to A(R) = A0, V(R) = V0, i.e. it is a
 * stationary point of F = E + sigma A - p V with sigma the tension and p = p_in - p_out.
 * With dE = -int f_kappa . dR dS, dA = int H n . dR dS and dV = int n . dR dS, the first
 * variation of F is int (-f_n + sigma H - p) n . dR dS, so the shape equation (normal force
 * balance) is
 *     f_n - sigma H + p = 0,      f_n = H^3/2 - 2 H K + Lap_s H.
 * Dilation invariance of E then gives, at every equilibrium (R -> (1 + eps) R changes
 * A by 2 eps A, V by 3 eps V and E not at all):   2 sigma A = 3 p V.
 *
 * Method: Newton's method on the Karush-Kuhn-Tucker system over the Fourier coefficients
 * (src/core/equilibrium.c), with the tangential freedom fixed by gauge constraints on the
 * node density, continuation in v from the sphere, and N chosen from the coefficient tail. */
#ifndef VESIFLOW_EQUILIBRIUM_H
#define VESIFLOW_EQUILIBRIUM_H

#include "vesiflow/export.h"
#include "vesiflow/shape.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum vf_branch {
  VF_BRANCH_PROLATE = 0,    /* up-down symmetric, elongated along z (default) */
  VF_BRANCH_OBLATE = 1,     /* up-down symmetric, flattened: oblate and discocyte */
  VF_BRANCH_STOMATOCYTE = 2 /* cup shapes, not up-down symmetric */
} vf_branch;

/* Name of a branch ("prolate", "oblate", "stomatocyte") or NULL. */
VF_EXPORT const char *vf_equilibrium_branch_name(int branch);
/* Branch from its name; VF_EINVAL for an unknown name. */
VF_EXPORT int vf_equilibrium_branch_parse(const char *name, int *branch);

typedef struct vf_equilibrium_options {
  double tolerance;      /* requested relative accuracy of the energy (default 1e-10) */
  int max_harmonics;     /* upper limit of N (default 340) */
  int max_iterations;    /* Newton iterations per resolution level (default 40) */
  double residual_limit; /* accept only if the normalised residual is below this; 0 (the
                          * default): 100 tolerance, i.e. 1e-8 at the default tolerance */
} vf_equilibrium_options;

#define VF_EQUILIBRIUM_HISTORY 64

typedef struct vf_equilibrium {
  vf_shape shape;        /* the equilibrium, centred (volume centroid at z = 0) */
  int branch;            /* vf_branch */
  double reduced_volume; /* v */
  int n_harmonics;       /* N used */
  int n_nodes;           /* quadrature nodes used */
  int iterations;        /* Newton iterations, all levels and continuation steps */
  int final_iterations;  /* Newton iterations at the final resolution */
  double residual;       /* max_i |f_n - sigma H + p| / max(1, max_i(|f_n| + |sigma H| + |p|)) */
  double tension;        /* sigma (kappa / a^2) */
  double pressure;       /* p = p_in - p_out (kappa / a^3) */
  double energy;         /* E (kappa) */
  double e;              /* E / (8 pi) */
  double energy_error;   /* estimate of |E - E_exact| / E from the resolution change */
  double area, volume;
  double half_length, central_radius, max_radius; /* L, R, Rmax */
  /* Newton residual norms (scaled KKT residual) at the final resolution level. */
  int history_length;
  double history[VF_EQUILIBRIUM_HISTORY];
} vf_equilibrium;

/* Defaults: tolerance 1e-10, max_harmonics 340, max_iterations 40, residual_limit 0 (auto). */
VF_EXPORT int vf_equilibrium_options_default(vf_equilibrium_options *options);

/* The equilibrium on `branch` at reduced volume v in (0, 1].  `start` (may be NULL) is a
 * previous equilibrium on the same branch to continue from; otherwise the branch is
 * followed from the sphere.  `options` may be NULL (defaults).
 * Reach: prolates 0.15 <= v <= 1 (and somewhat below), oblates/discocytes down to the
 * self-contact of the dimples at v ~ 0.51, stomatocytes for about 0.40 <= v <= 0.66; the
 * stomatocytes' shape-equation residual stays near 1e-8..1e-6, so they need a relaxed
 * residual_limit to be accepted.
 * Errors: VF_EINVAL (v outside (0, 1], unknown branch), VF_EDOMAIN (no shape on that branch
 * at v: stomatocytes above v = 0.7, an oblate beyond self-contact), VF_ENOCONV (Newton or the
 * continuation did not converge, or the residual is above residual_limit; if a shape was
 * reached at v, `*result` holds it with its residual).  On any other error `*result` is
 * unchanged. */
VF_EXPORT int vf_equilibrium_solve(double reduced_volume, int branch,
                                   const vf_equilibrium_options *options,
                                   const vf_equilibrium *start, vf_equilibrium *result);

/* The prolate equilibrium with half-length over central radius L/R = aspect (> 1), the
 * reduced volume being found by a secant iteration on log(L/R) (monotone along the
 * prolate branch).  VF_EDOMAIN if the aspect ratio is beyond the branch reached (v < 0.1). */
VF_EXPORT int vf_equilibrium_aspect(double aspect, const vf_equilibrium_options *options,
                                    vf_equilibrium *result);

/* Equilibria at count reduced volumes (in the order given; continuation from one to the
 * next), written to rows[0..count-1].  Stops at the first failure and returns its status;
 * *done (may be NULL) is the number of rows filled. */
VF_EXPORT int vf_equilibrium_table(int branch, const double *reduced_volumes, int count,
                                   const vf_equilibrium_options *options, vf_equilibrium *rows,
                                   int *done);

#ifdef __cplusplus
}
#endif
#endif
