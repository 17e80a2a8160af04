/* vesiflow: the node grid on the meridian and its regular quadrature.
 *
 * Nodes are the Fejer (Chebyshev first-kind) points in theta = pi tau:
 *   tau_i = (i + 1/2)/n,  i = 0..n-1,
 * which avoid the poles (where rho = 0 and several formulas are 0/0).
 *
 * Every surface integrand of an axisymmetric shape, seen as a function of tau
 * on the closed cross-section tau in [-1, 1], is odd and smooth (it carries a
 * factor P(tau), which is odd).  Writing h(tau) = sin(theta) g(cos theta),
 *   int_0^1 h dtau = (1/pi) int_{-1}^{1} g(x) dx,
 * and Fejer's first rule integrates g exactly for polynomials of degree n-1, so
 *   int_0^1 h dtau ~= sum_i weight[i] h(tau_i),  weight[i] = w_i^F / (pi sin theta_i),
 * converges geometrically for analytic shapes (Waldvogel, BIT 46 (2006) 195).
 *
 * Scalar fields that are even in tau (H, sigma, v_z, ...) are interpolated by
 * the cosine series sum_k a_k cos(k theta) (DCT-II on the nodes); the grid
 * carries the matrices that map node values to their tau-derivatives.
 * A grid is read-only after vf_grid_alloc and may be shared between threads. */
#ifndef VESIFLOW_GRID_H
#define VESIFLOW_GRID_H

#include "vesiflow/export.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VF_MAX_NODES 1024

typedef struct vf_grid {
  int n;          /* number of nodes */
  double *tau;    /* tau_i */
  double *theta;  /* pi tau_i */
  double *weight; /* regular quadrature weights on [0,1] for odd integrands */
  /* n x n row-major tables, row i = node, column k = mode:
   * cos_table[i][k] = cos(k theta_i), ksin_table[i][k] = k sin(k theta_i),
   * ku_table[i][k] = k U_{k-1}(cos theta_i) = k sin(k theta_i)/sin(theta_i). */
  double *cos_table;
  double *ksin_table;
  double *ku_table;
} vf_grid;

VF_EXPORT int vf_grid_alloc(vf_grid *grid, int n);
VF_EXPORT void vf_grid_free(vf_grid *grid);

/* Fejer first-rule weights on [-1, 1] for the n points x_i = cos((i+1/2) pi / n). */
VF_EXPORT int vf_grid_fejer_weights(int n, double *weights);

/* Cosine coefficients a_k (k = 0..n-1) of the even field with node values f:
 * f(theta) = sum_k a_k cos(k theta) interpolates f at the nodes (DCT-II). */
VF_EXPORT int vf_grid_cosine_coefficients(const vf_grid *grid, const double *f, double *a);

/* Spectral tau-derivatives of an even field from its node values: any of the
 * outputs may be NULL.  f_tau_over_sin = (df/dtau)/sin(pi tau), finite at the poles.
 * `work` must hold n doubles. */
VF_EXPORT int vf_grid_derivatives(const vf_grid *grid, const double *f, double *f_tau,
                                  double *f_tautau, double *f_tau_over_sin, double *work);

#ifdef __cplusplus
}
#endif
#endif
