/* vesiflow: status codes shared by every core function.
 *
 * Every public core function returns one of these; 0 is success.  Failures are
 * described in words by vf_status_string(), and the caller's state is left
 * unchanged whenever a function fails (functions write their outputs only on
 * success, or into caller-owned scratch the caller discards). */
#ifndef VESIFLOW_STATUS_H
#define VESIFLOW_STATUS_H

#include "vesiflow/export.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum vf_status {
  VF_OK = 0,
  VF_EINVAL = 1,      /* an argument is out of range or malformed */
  VF_ENOMEM = 2,      /* allocation failed */
  VF_ERANGE = 3,      /* a size exceeds a compiled limit (e.g. N > VF_MAX_HARMONICS) */
  VF_EDOMAIN = 4,     /* no solution exists for the requested parameters */
  VF_ENOCONV = 5,     /* an iteration did not converge */
  VF_ESINGULAR = 6,   /* a linear problem is singular or numerically so */
  VF_EBADSHAPE = 7,   /* the meridian is not a valid vesicle (pinched, self-intersecting, rho<0) */
  VF_ENONFINITE = 8,  /* a NaN or infinity appeared in a computation or input */
  VF_EIO = 9,         /* a file could not be read or written */
  VF_EFORMAT = 10,    /* a file is malformed, truncated or of an unknown version */
  VF_ECANCELLED = 11, /* the caller's cancel flag was raised */
  VF_EDRIFT = 12,     /* area or volume drifted beyond the tolerance */
  VF_ERESOLUTION = 13 /* N reached its maximum with the coefficient tail above tolerance */
} vf_status;

/* A constant English description of a status code. */
VF_EXPORT const char *vf_status_string(int status);

#ifdef __cplusplus
}
#endif
#endif
