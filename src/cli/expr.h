/* vesiflow workbench: the expressions of `print` (expr.c). */
#ifndef VF_EXPR_H
#define VF_EXPR_H

#include "session.h"

/* print EXPR: the value of the expression `text` (an error reported: CMD_ERROR). */
int expr_eval(vf_session *s, const vf_scene *scene, const char *text, double *out);

#endif
