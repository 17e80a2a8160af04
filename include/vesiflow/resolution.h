/* vesiflow: the resolution policy, which gauge profile and how many harmonics a shape
 * needs for a requested accuracy.
 *
 * The accuracy of every computation on a shape is limited by its Fourier series: the
 * coefficient tail (vf_dynamics_tail, the largest |(P_j, Z_j)| over the top fifth of
 * the harmonics relative to the largest) measures the truncation error, and the
 * number of harmonics the tail needs depends on the parametrisation of the meridian.
 * The tangential gauge holds the parametrisation at a target profile (gauge.h): node
 * density graded towards the poles, raised at the necks where a tube meets its end
 * bulbs.  As in the method this project builds on (Shishkin 2026, arXiv:2604.14926),
 * the node density should follow the shape's own length scales; here that is done
 * by measurement rather than by formula: the shape is carried to each profile of a
 * small family and the one whose series needs the fewest harmonics for the tail
 * wins.  The chosen shape is the same curve (to its coefficient tail), truncated to
 * the coarsest N that meets the tolerance. */
#ifndef VESIFLOW_RESOLUTION_H
#define VESIFLOW_RESOLUTION_H

#include "vesiflow/export.h"
#include "vesiflow/gauge.h"
#include "vesiflow/shape.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vf_resolution_options {
  double tail_tol;          /* the coefficient tail to meet (default 1e-7) */
  int min_harmonics;        /* default 8 */
  int max_harmonics;        /* default VF_MAX_HARMONICS */
  int choose_gauge;         /* 1 (default): choose the profile; 0: keep `profile` */
  vf_gauge_profile profile; /* the profile used when choose_gauge = 0 */
} vf_resolution_options;

VF_EXPORT void vf_resolution_options_default(vf_resolution_options *options);

/* What was chosen, and the figures that chose it. */
typedef struct vf_resolution {
  vf_gauge_profile profile; /* the gauge's target profile */
  int neck;                 /* 1: the profile has a neck term (at the shape's neck) */
  int local;                /* 1: the local profile of the shape (gauge.h) */
  int n_harmonics;          /* the coarsest N that meets tail_tol */
  int n_before;             /* N of the shape as it came */
  double tail;              /* coefficient tail of the chosen shape */
  int candidates;           /* profiles tried */
  int met;                  /* 1: tail_tol met within max_harmonics */
} vf_resolution;

/* The smallest N in [min_harmonics, shape's N] such that the shape truncated to N has
 * its tail below tail_tol and drops no coefficient above tail_tol (relative to the
 * largest); the shape's own N when none does (*met = 0 then). */
VF_EXPORT int vf_resolution_harmonics(const vf_shape *shape, double tail_tol, int min_harmonics,
                                      int *n, int *met);

/* The N at which a shape whose coefficients fall geometrically would have its tail at
 * `target` (below its present tail): the decay rate is the least-squares slope of the
 * logarithm of the coefficient envelope (the largest |(P_k, Z_k)| at or above j) over the
 * upper half of the series, and the tail of N' harmonics is taken as that of N times the
 * decay over 0.8 (N' - N) harmonics (the tail's first harmonic is 0.8 N').  The result
 * lies in [N + max(4, N / 8), 3 N / 2] (a shape whose coefficients do not fall gets the
 * upper end) and below max_harmonics.  Used to raise N along a branch to what it needs
 * rather than by a fixed factor. */
VF_EXPORT int vf_resolution_predict(const vf_shape *shape, double target, int max_harmonics,
                                    int *n);

/* Carry `shape` to the chosen profile (or options->profile) and truncate it to the
 * coarsest N that meets the tail; the series is first padded to twice its N (up to
 * max_harmonics) so that the new parametrisation has room.  Candidate profiles: the
 * pole gradings 0, 0.3, 0.5, 0.65, 0.8, 0.9, each without and, when the shape has a
 * neck (vf_gauge_locate_neck), with the neck term of the default density and width;
 * ties go to the lower grading and, at one grading, to the neck term (along a branch the
 * neck sharpens and the term keeps its harmonics down); then the local profile of the
 * shape (vf_gauge_profile_local), chosen when it needs a tenth fewer harmonics than the
 * best of the others (a round shape, which every profile resolves alike, keeps the
 * simpler one).  A shape the tail cannot
 * be met on within max_harmonics is left as it is (met = 0, the profile options->profile).  On
 * failure the shape is unchanged. */
VF_EXPORT int vf_resolution_choose(vf_shape *shape, const vf_resolution_options *options,
                                   vf_resolution *result);

/* Whether the local profile of `shape` (vf_gauge_profile_local, into *local) needs a
 * tenth fewer harmonics for tail_tol than `current` (both padded to 2 N, as in
 * vf_resolution_choose): *prefer = 1 then.  Along a branch or a path the shape
 * lengthens and the profile that served its start stops serving it; this is the test
 * at each raise of N. */
VF_EXPORT int vf_resolution_prefer_local(const vf_shape *shape, const vf_gauge_profile *current,
                                         double tail_tol, vf_gauge_profile *local, int *prefer);

#ifdef __cplusplus
}
#endif
#endif
