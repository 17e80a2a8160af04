/* vesiflow workbench: `record FILE`: the commands of the session written to a script (record.c). */
#ifndef VF_RECORD_H
#define VF_RECORD_H

#include "session.h"

int record_start(vf_session *s, const char *path);
int record_stop(vf_session *s);
void record_command(vf_session *s, const char *text);

#endif
