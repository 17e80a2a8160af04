/* vesiflow: a shape from outside, a meridian given as points (a contour traced from a
 * micrograph, another program's meridian). */
#ifndef VESIFLOW_CONTOUR_H
#define VESIFLOW_CONTOUR_H

#include "vesiflow/export.h"
#include "vesiflow/shape.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What vf_contour_fit chose and how well the points are met. */
typedef struct vf_contour_info {
  int n_harmonics; /* N of the fit */
  int symmetric;   /* 1: up-down symmetric within the fit (the symmetric subspace) */
  double residual; /* rms distance of the points from the fitted meridian, in units of a */
  double scale;    /* a = (3V / 4 pi)^(1/3) of the fit in the points' units */
  double e;        /* the bending energy E / (8 pi kappa) of the fit */
  double e_error;  /* |e - e at the neighbouring N of the ladder|: e's error estimate (NaN
                    * when the points support one N only) */
  int reversed;    /* the points ran from the bottom pole up (taken in reverse) */
} vf_contour_info;

/* The Fourier meridian through m points (rho[k], z[k]) along a meridian from one pole to
 * the other (the poles need not be among them; rho >= 0, in any unit of length), by
 * geometric least squares (vf_shape_fit_points), scaled to the volume-equivalent radius
 * a = 1 and with its volume centroid at z = 0.  N climbs a ladder (8, 12, 16, 24, ...,
 * while the points outnumber the coefficients twice) until the rms distance is at the
 * points' rounding (1e-13 of the size) or stops falling (noise: no gain by half over two
 * rungs); the smallest N within twice the best distance is kept.  The fit is symmetric
 * (odd harmonics, the symmetric subspace) when the mirror-symmetric fit meets the points as
 * well (within 1.5 times the distance).  VF_EINVAL for fewer than 8 points, a contour
 * whose ends are not near the axis (farther than a quarter of the largest radius) or
 * which crosses itself (*bad_point: the first point of the offending segment, 0-based,
 * else -1); VF_ENONFINITE for a point that is not finite or has rho < 0 (*bad_point). */
VF_EXPORT int vf_contour_fit(const double *rho, const double *z, int m, vf_shape *shape,
                             vf_contour_info *info, int *bad_point);

#ifdef __cplusplus
}
#endif
#endif
