/* vesiflow workbench: the progress of the long commands: the display hook and the autosave
 * timer around the core's callbacks (progress.c). */
#ifndef VF_PROGRESS_H
#define VF_PROGRESS_H

#include "progress_display.h"

/* run, step, relax, stationary and continue report to the session through these:
 * progress_begin when the computation starts (it hands back the velocity provider to
 * use, which lets the display poll its keys between updates), progress_history and
 * progress_branch at every history row or branch point, progress_end with the core's
 * status.  The progress layer writes the autosave and drives a display hook: the
 * line mode (one line per update on stderr) or the dashboard (dashboard.c). */
void progress_begin(vf_session *s, vf_scene *scene, const vf_task *task, vf_flow *flow,
                    vf_velocity_fn *velocity, void **velocity_ctx, vf_jacobian_fn *jacobian);
int progress_history(vf_session *s, const vf_history_row *row);
void progress_branch(vf_session *s, const vf_shape *shape, double rate, double L, double R,
                     double e, double sigma0);
void progress_end(vf_session *s, vf_scene *scene, int status);
/* A message for the display (the dashboard's message panel, or stderr in line mode);
 * nothing without a display. */
void progress_message(vf_session *s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void progress_free(vf_session *s);
/* The interrupted command (set by progress_end, load): 1 when there is one. */
int progress_resume_task(vf_session *s, vf_task *task);
void progress_set_resume(vf_session *s, const vf_task *task);

#endif
