/* vesiflow workbench: one line of input run: variables, `;`, words, the command found in
 * the table and its scene committed on success (dispatch.c). */
#ifndef VF_DISPATCH_H
#define VF_DISPATCH_H

#include "session.h"

/* Run one line of input (several commands separated by ';'). Returns the worst
 * command status (CMD_*). */
int run_line(vf_session *s, const char *line);

#endif
