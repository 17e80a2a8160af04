/* vesiflow: singular quadrature on the meridian and the single-layer operator.
 *
 * The single layer (paper eq. surface_response, Pozrikidis 1992 section 2.4)
 *     v(x_i) = (1 / (8 pi eta)) int S(x_i, x1) f(x1) dl(x1)
 *            = (1 / (8 pi^2)) int_0^pi S(x_i, x1(theta)) q(theta) dtheta,
 * q = f |R_tau| (dl = |R_tau| dtau, theta = pi tau), eta = 1, has a log
 * singularity at the target, S ~ -ln(m1) ~ -2 ln|theta - theta_i|.
 *
 * The rule (panel product integration in theta, evaluated off the grid):
 *  - The node values of q are interpolated by their band-limited series:
 *    q_z (even in theta) by the cosine series k = 0..n-1, q_rho (odd) by the
 *    sine series k = 1..n.  The geometry is the exact Fourier shape.  Both are
 *    entire functions of theta, so off-grid evaluation is spectrally accurate.
 *  - [0, pi] is cut once, independently of the shape, into n_panels equal
 *    global panels of length dg <= dmax = 6 pi / n (three periods of the
 *    highest interpolated mode: 16 Gauss points integrate it to ~1e-14), with
 *    q Gauss-Legendre points each.  For target i the near region is the
 *    global panel holding theta_i and its two neighbours; every other (far)
 *    global panel is at least its own length dg away from theta_i, so its
 *    Gauss rule converges like (3 + sqrt 8)^(-2q) for the integrand's
 *    singularities at theta_i, at the mirror images -theta_i and 2 pi - theta_i
 *    (the same ring seen across the axis, where the integrand is singular too,
 *    and which are farther still) and at the complex singularities of the ring
 *    kernel (at distance ~ rho_i / |R_theta| from theta_i, closer to theta_i
 *    than to any far panel).  The far points are shared by all targets: the
 *    shape and density there are computed once per call, and the far moments
 *    are products of the matrix of weighted kernel values (targets x points)
 *    with tables of the Fourier modes at the points (BLAS).
 *  - The near region is split at theta_i into panels of q points: the two
 *    panels touching theta_i have length d0 = min(theta_i / 2, (pi - theta_i) / 2,
 *    rho_i / (2 |R_theta|), dmax) (or less, at a near boundary) and the others
 *    grow geometrically (ratio 2) away from theta_i up to dmax, out to the ends of
 *    the near region.  Every such panel is at least half its length away from
 *    the target, its mirror images and the kernel's complex singularities, so
 *    the Gauss rule converges geometrically on it (error ~ (2 + sqrt 3)^(-2q)).
 *    On the touching panels m1 = r^2 / R+^2 <= 1/16, so the exact and the
 *    truncated log splits coincide there and stay small in a complex
 *    neighbourhood (a panel reaching the pole, where m1 = 1, would not).
 *  - On the two touching panels, S = S_reg + S_log ln m1 with S_log, S_reg
 *    analytic (kernel.h), ln m1 = 2 ln|theta - theta_i| + analytic, and the
 *    log term is integrated by product integration: Legendre interpolation of
 *    S_log q at the Gauss points and the exact moments
 *        int_0^1 P_k(2u - 1) ln u du = -1 (k = 0), (-1)^(k+1) / (k (k + 1)).
 *    This reduces to the plain Gauss rule for the full kernel plus the
 *    correction 2 d S_log(theta_j) c_j with c_j = int_0^1 l_j(u) ln u du - w_j ln u_j.
 * The error therefore falls geometrically with n (interpolation of q) down to
 * the rule's floor near 1e-15, unlike the paper's local rule on a refined grid.
 * Geometrically close but parametrically distant parts of a meridian (a
 * narrow neck) are not treated specially: resolve them with n. */
#ifndef VESIFLOW_QUADRATURE_H
#define VESIFLOW_QUADRATURE_H

#include "vesiflow/export.h"
#include "vesiflow/geometry.h"
#include "vesiflow/grid.h"
#include "vesiflow/shape.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VF_QUAD_POINTS 16

typedef struct vf_quadrature {
  int n;            /* grid nodes */
  int q;            /* Gauss-Legendre points per panel */
  double dmax;      /* longest panel in theta */
  double *u, *w;    /* Gauss-Legendre nodes and weights on [0, 1] */
  double *logc;     /* c_j = int_0^1 l_j(u) ln u du - w_j ln u_j */
  double *cos_coef; /* n x n: node values -> cosine coefficients a_k, k = 0..n-1 */
  double *sin_coef; /* n x n: node values -> sine coefficients b_k, k = 1..n (row k-1) */
  /* The global far-field layout: [0, pi] in n_panels equal panels of length
   * `panel` <= dmax with q Gauss points each (P = n_points = q n_panels). */
  int n_panels, n_points;
  double panel;
  double *theta_g;  /* P: the points theta_p, panel by panel */
  double *weight_g; /* P: their Gauss weights panel w_j */
  double *four_sin; /* P x n: sin(k theta_p), k = 1..n (column k-1) */
  double *four_cos; /* P x n: cos(k theta_p), k = 0..n-1 (column k) */
  /* The odd modes alone, for densities of the symmetric kind (h = (n + 1) / 2 of them):
   * sin and cos((2m + 1) theta_p), m = 0..h-1 (P x h each), and the folded analysis
   * (h x h each, on the nodes j < h): a node density f_rho even and f_z odd under
   * tau -> 1 - tau has only odd modes, sum_j A(i, j) f_j then runs over the upper half
   * with the mirror node's column added (vf_quadrature_single_layer_symmetric). */
  int n_half;
  double *four_sin_odd, *four_cos_odd;
  double *sin_odd_coef, *cos_odd_coef;
} vf_quadrature;

/* Shape-independent tables for `grid` (read-only afterwards, shareable). */
VF_EXPORT int vf_quadrature_alloc(vf_quadrature *quad, const vf_grid *grid);
VF_EXPORT void vf_quadrature_free(vf_quadrature *quad);

/* The single-layer matrix A (2n x 2n, row-major) on the nodes:
 *     [v_rho; v_z] = A [f_rho; f_z],
 * rows 0..n-1 v_rho at nodes, rows n..2n-1 v_z; columns likewise for the force
 * density f (force per unit area exerted by the membrane on the fluid), with
 * the 1/(8 pi eta) included (eta = 1).  `geometry` is vf_geometry_compute of
 * `shape` on the grid.  Uses OpenMP over target nodes when available. */
VF_EXPORT int vf_quadrature_single_layer(const vf_quadrature *quad, const vf_grid *grid,
                                         const vf_shape *shape, const vf_geometry *geometry,
                                         double *A);

/* The single layer of a mirror-symmetric shape (P(1 - tau) = P(tau), Z(1 - tau) = -Z(tau))
 * on densities of the same symmetry (f_rho even, f_z odd under tau -> 1 - tau: the
 * forces of the symmetric subspace), folded onto the upper half of the nodes
 * j < h = (n + 1) / 2:
 *     [v_rho(i); v_z(i)]_{i < h} = As [f_rho(j); f_z(j)]_{j < h},   As 2h x 2h,
 * As(i, j) = A(i, j) + A(i, n-1-j) on the f_rho columns and A(i, n+j) - A(i, 2n-1-j) on
 * the f_z columns (the middle node of an odd n counted once), and the lower half of
 * the velocity is the mirror image (v_rho even, v_z odd).  The same rule as
 * vf_quadrature_single_layer, with the moments against the odd Fourier modes only (the
 * even ones cancel between a node and its mirror), so it costs about a quarter of
 * the full matrix, and its products a quarter of A's.  VF_EINVAL if the shape is
 * not mirror-symmetric. */
VF_EXPORT int vf_quadrature_single_layer_symmetric(const vf_quadrature *quad, const vf_grid *grid,
                                                   const vf_shape *shape,
                                                   const vf_geometry *geometry, double *As);

/* The shape derivative of the single layer at a fixed node density (the part
 * of the Stokes core's Jacobian that the quadrature owns).  With the density f
 * (2n: f_rho, f_z at the nodes, force per unit area) held fixed at the nodes,
 * the velocity v = A f moves with the coefficients through the positions of
 * the target nodes and of the source points of every panel:
 *     d_rho[(a n + i) (N+1) + j] = dv_a(tau_i) / dP_j   (j = 1..N; column 0 is 0),
 *     d_z[(a n + i) (N+1) + j]   = dv_a(tau_i) / dZ_j   (j = 0..N),
 * a = 0 (rho), 1 (z), N = shape->n_harmonics.  Not included: the change of the
 * arc-length weight |R_tau| of the density, which is A applied to f d|R_tau|/|R_tau|,
 * and the dependence of the panel layout on the shape, which is of the size of
 * the quadrature error.  The kernel gradient is analytic (kernel_impl.h; the log
 * coefficient's, on the touching panels, by fourth-order central differences), and
 * on the touching panels the same product integration as in
 * vf_quadrature_single_layer is applied to the combined integrand
 *     dS . (dx_source - dx_target) + (d_source S + d_target S) . dx_target,
 * whose first part is smooth plus an analytic multiple of ln m1 and whose second
 * part is log-singular only (the 1/r parts cancel), so the rule converges as
 * fast as that of A.  Uses OpenMP over targets when available. */
VF_EXPORT int vf_quadrature_shape_derivative(const vf_quadrature *quad, const vf_grid *grid,
                                             const vf_shape *shape, const vf_geometry *geometry,
                                             const double *density, double *d_rho, double *d_z);

/* The same for the symmetric subspace: a mirror-symmetric shape, a density of the
 * symmetric kind (its antisymmetric part, round-off there, is not seen) and the odd
 * harmonics alone (the perturbations of that subspace); the even columns are 0.  The
 * far moments run over the odd Fourier modes only, half the work.  VF_EINVAL if the
 * shape is not mirror-symmetric. */
VF_EXPORT int vf_quadrature_shape_derivative_symmetric(const vf_quadrature *quad,
                                                       const vf_grid *grid, const vf_shape *shape,
                                                       const vf_geometry *geometry,
                                                       const double *density, double *d_rho,
                                                       double *d_z);

#ifdef __cplusplus
}
#endif
#endif
