/* vesiflow workbench: the autosave of the long commands and what `load` restores from it,
 * the numbers of state files (autosave.c). */
#ifndef VF_AUTOSAVE_H
#define VF_AUTOSAVE_H

#include "progress_display.h"

/* The columns of the autosave's table "history" (docs/state-format.md) but its last,
 * method: the history's numbers, also the words of `plot history`.  The names as string
 * literals apart by SEP: AUTOSAVE_HISTORY_NUMBERS("|") is "t|L|...|N". */
#define AUTOSAVE_HISTORY_NUMBERS(SEP)                                                              \
  "t" SEP "L" SEP "R" SEP "Rmax" SEP "e" SEP "sigma0" SEP "area_drift" SEP "volume_drift" SEP      \
  "vn" SEP "dt" SEP "N"

int state_put_settings(vf_state *st, const vf_scene *scene);
int autosave_write(vf_session *s, const vf_scene *scene, const vf_task *task, char *err,
                   size_t esz);
/* After `load` parsed `state` from `path`: settings and history recorded by an autosave,
 * into `scene` and the session, and the command to resume into *resume (kind
 * VF_TASK_NONE: none).  CMD_OK or an error. */
int autosave_load_extras(vf_session *s, vf_scene *scene, const vf_state *state, const char *path,
                         vf_task *resume);
/* A number of a state file's key: 1 read, 0 absent, -1 malformed (error given, naming FILE). */
int state_number(vf_session *s, const vf_state *st, const char *path, const char *key, double *x);

#endif
