/* vesiflow workbench: energy barriers: `barrier`, `pull` and their table (barrier.c). */
#ifndef VF_BARRIER_H
#define VF_BARRIER_H

#include "args.h"

int cmd_barrier(vf_session *s, vf_scene *scene, vf_args *a);
int cmd_pull(vf_session *s, vf_scene *scene, vf_args *a);
int barrier_table(vf_session *s, const vf_scene *scene, FILE *f, double u);
void barrier_free(vf_session *s);

#endif
