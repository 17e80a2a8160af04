/* vesiflow workbench: the values `show`, `print` and `plot` see (values.c). */
#ifndef VF_VALUES_H
#define VF_VALUES_H

#include "session.h"

/* The value of observable `name` (one of vf_computed_names) in reporting units; 1 found,
 * 0 unknown, -1 error reported.  The settings' are setting_number's. */
int scene_value(vf_session *s, const vf_scene *scene, const char *name, double *out);

#endif
