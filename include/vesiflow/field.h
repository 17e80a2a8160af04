/* vesiflow: the velocity of the fluid at any point, inside or outside the
 * vesicle, from the single layer that moves the membrane (velocity.h).
 *
 * With equal viscosities inside and outside (eta = 1) the flow everywhere is
 *     u(x) = v_ext(x) + (1 / (8 pi)) int S(x, x1) f(x1) dl(x1),
 * v_ext = rate (-rho/2, z), S the ring Stokeslet (kernel.h; Pozrikidis 1992,
 * "Boundary integral and singularity methods for linearized viscous flow",
 * section 2.4) and f the membrane's force density of one evaluation.  The
 * single layer is continuous across the membrane (only its normal derivative
 * jumps, by the traction), so on the membrane u is the membrane velocity.
 *
 * The rule (vf_field_velocity), in theta = pi tau on [0, pi]:
 *  - the density q = f |R_tau| is the band-limited interpolant of its node
 *    values (sine series for q_rho, cosine series for q_z), exactly as in the
 *    membrane's own quadrature (quadrature.h), and the geometry is the exact
 *    Fourier shape; both are entire in theta, so sampling them anywhere is
 *    spectrally accurate (an upsampling of density and geometry);
 *  - for a point off the membrane the integrand is analytic on [0, pi], but
 *    its complex singularities (where the ring passes through x, r^2 = 0,
 *    K(m) ~ ln(4 / sqrt(1 - m))) lie at a distance ~ d / |R_theta| from the
 *    real axis, d the distance of x from the membrane.  A Gauss-Legendre panel
 *    of half arc length l converges like rho^(-2q), rho = d/l + sqrt(1 + d^2/l^2),
 *    so a panel is accepted when its distance from x exceeds c l with
 *    rho(c)^(-2q) = tolerance (times a safety factor) and bisected otherwise:
 *    the panels shrink geometrically towards the closest point and the cost
 *    grows only like log(1/d).  Far from the membrane this is the fixed global
 *    panel layout of the membrane rule (q = 16 points on panels of length
 *    6 pi / n), precomputed once per field;
 *  - a point closer than snap_distance (relative to the vesicle's size) takes
 *    the membrane velocity at its closest point (spectral interpolation of the
 *    node velocity): the error is snap_distance times the velocity gradient.
 * A narrow neck (two parts of the meridian close in space, far in theta) is
 * handled by the same distance test: every panel checks its own distance.
 *
 * Accuracy contract: the error of u is below `tolerance` times the largest
 * node speed max |v| of the membrane (or 1 when that is smaller) plus the error
 * of the density's interpolation, which falls geometrically with the node
 * count like the membrane velocity's own (docs/flow-field.md has measured
 * numbers).  A field is read-only after it is made: several threads may
 * evaluate the same field at once. */
#ifndef VESIFLOW_FIELD_H
#define VESIFLOW_FIELD_H

#include "vesiflow/export.h"
#include "vesiflow/shape.h"
#include "vesiflow/velocity.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vf_field_options {
  double tolerance;     /* relative error target of the quadrature, default 1e-10 */
  double snap_distance; /* relative to the size; closer points take the membrane velocity,
                           default 1e-10 */
  int max_depth;        /* panel bisections at most, default 48 */
} vf_field_options;

typedef struct vf_field_info {
  long kernel_evaluations; /* ring Stokeslets summed over all points */
  int max_depth;           /* deepest bisection used */
  int snapped;             /* points that took the membrane velocity */
  int depth_limited;       /* points where max_depth was reached (accuracy not assured) */
  double min_distance;     /* smallest distance of a point from the membrane */
} vf_field_info;

typedef struct vf_field {
  int n;          /* nodes of the evaluation */
  vf_shape shape; /* its shape */
  double rate;    /* its strain rate */
  double size;    /* largest extent of the meridian (the length scale of the options) */
  double vscale;  /* max(1, max |v| at the nodes): the velocity scale of the tolerance */
  double *q_sin;  /* n: sine coefficients of q_rho = f_rho |R_tau|, sin(k theta), k = 1..n */
  double *q_cos;  /* n: cosine coefficients of q_z, cos(k theta), k = 0..n-1 */
  double *v_sin;  /* n: the same for the membrane velocity v_rho */
  double *v_cos;  /* n: and v_z */
  int q;          /* Gauss-Legendre points per panel */
  double *gl_u;   /* q: nodes on [0, 1] */
  double *gl_w;   /* q: weights */
  int n_panels;   /* equal global panels of length `panel` in theta */
  double panel;
  /* at the q n_panels global points: position, density times weight/(8 pi^2), and
   * |R_theta| times weight (the panel's arc length is its sum) */
  double *rho_g, *z_g, *wq_rho, *wq_z, *wlen;
} vf_field;

/* Default options. */
VF_EXPORT void vf_field_options_default(vf_field_options *options);

/* The field of one membrane velocity evaluation: `ws` and `result` as left by
 * vf_velocity_evaluate (or vf_flow_velocity: flow->workspace, flow->result) at
 * strain `rate`, so that the field uses exactly that evaluation's tension and
 * force density (vf_velocity_force_density).  The field owns copies: the
 * workspace may be reused afterwards. */
VF_EXPORT int vf_field_alloc(vf_field *field, const vf_velocity_workspace *ws,
                             const vf_velocity_result *result, double rate);

/* The field of any force density: f (2n: f_rho at the n grid nodes of
 * vf_grid_alloc, then f_z; force per unit area on the fluid) on `shape`
 * (N < n), with v_ext of strain `rate`.  v_membrane (2n: v_rho, v_z at the
 * nodes, the velocity on the membrane) may be NULL: it is then computed with
 * the single-layer matrix (quadrature.h). */
VF_EXPORT int vf_field_from_density(vf_field *field, const vf_shape *shape, int n, const double *f,
                                    const double *v_membrane, double rate);

VF_EXPORT void vf_field_free(vf_field *field);

/* The velocity (u_rho[k], u_z[k]) at the m points (rho[k], z[k]) (m >= 0;
 * rho < 0 is the mirror image across the axis, u_rho changes sign).  options
 * and info may be NULL.  VF_EINVAL for a NULL array (m > 0), m < 0 or a
 * non-finite point, VF_ENONFINITE if a velocity is not finite; nothing is
 * written on failure.  Cost: about 2.7 n ring Stokeslets per point far from the
 * membrane, plus about 2 q per bisection level near it. */
VF_EXPORT int vf_field_velocity(const vf_field *field, const double *rho, const double *z, int m,
                                const vf_field_options *options, double *u_rho, double *u_z,
                                vf_field_info *info);

/* The Stokes stream function psi at the m points, with
 *     u_z = (1/rho) dpsi/drho,  u_rho = -(1/rho) dpsi/dz,  psi = 0 on the axis
 * (psi(-rho, z) = psi(rho, z)): psi(rho, z) = int_0^rho u_z(s, z) s ds along the
 * line of constant z.  The field is only continuous where that line crosses the
 * membrane (du/dn jumps by -f_t) and smooth on each side, so the line is cut at
 * the crossings and each piece integrated by adaptive Gauss-Legendre (bisection
 * until a panel agrees with its two halves to the tolerance times the scale
 * max|v| rho^2), with the velocities of vf_field_velocity.  Cost: about 3 q
 * field points per piece and level, a few hundred per point.  The same
 * arguments, failures and options as vf_field_velocity. */
VF_EXPORT int vf_field_stream_function(const vf_field *field, const double *rho, const double *z,
                                       int m, const vf_field_options *options, double *psi,
                                       vf_field_info *info);

#ifdef __cplusplus
}
#endif
#endif
