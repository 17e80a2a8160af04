/* vesiflow: words for status codes. */
#include "vesiflow/status.h"

const char *vf_status_string(int status) {
  switch (status) {
  case VF_OK: return "success";
  case VF_EINVAL: return "invalid argument";
  case VF_ENOMEM: return "out of memory";
  case VF_ERANGE: return "size beyond the compiled limit";
  case VF_EDOMAIN: return "no solution for these parameters";
  case VF_ENOCONV: return "iteration did not converge";
  case VF_ESINGULAR: return "singular linear problem";
  case VF_EBADSHAPE: return "invalid shape (pinched, self-intersecting or crossing the axis)";
  case VF_ENONFINITE: return "non-finite number (NaN or infinity)";
  case VF_EIO: return "input/output error";
  case VF_EFORMAT: return "malformed file";
  case VF_ECANCELLED: return "interrupted";
  case VF_EDRIFT: return "area or volume drift above tolerance";
  case VF_ERESOLUTION: return "resolution limit reached (N at its maximum, tail above tolerance)";
  default: return "unknown error";
  }
}
