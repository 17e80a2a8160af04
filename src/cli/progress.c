/* vesiflow workbench: progress of the long commands (run, step, relax, stationary,
 * continue): the autosave timer and the session's display hook (progress_display.c).
 *
 * The computation runs in the calling thread.  progress_begin hands the command a
 * velocity provider that wraps the session's vf_flow: every evaluation goes through
 * it, so the display can poll its keys and redraw between history rows (throttled),
 * and the last shape evaluated is known.  The dynamics evaluate the velocity at the
 * accepted state just before each history row, so at a row that shape is the state
 * of the row: the autosave writes it. */
#include "config.h"

#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "progress.h"

#include "autosave.h"
#include "diagnostics.h"
#include "progress_display.h"
#include "session.h"

#define TICK_INTERVAL 0.02 /* seconds between display ticks from the velocity provider */

struct vf_progress {
  int active;
  vf_task task;
  vf_scene *scene; /* the working scene of the running command */
  vf_flow *flow;
  vf_jacobian_fn jacobian;
  vf_shape last; /* the last shape the velocity provider saw */
  int have_last;
  double last_tick, last_save;
  vf_task resume; /* the interrupted command */
  int have_resume;
  int autosave_failures; /* of the running command */
};

static vf_progress *state(vf_session *s) {
  if (!s->progress && session_on_free(s, progress_free) == 0)
    s->progress = calloc(1, sizeof *s->progress);
  return s->progress;
}

void progress_free(vf_session *s) {
  free(s->progress);
  s->progress = NULL;
}

int progress_resume_task(vf_session *s, vf_task *task) {
  vf_progress *p = s->progress;
  if (!p || !p->have_resume) return 0;
  *task = p->resume;
  return 1;
}

void progress_set_resume(vf_session *s, const vf_task *task) {
  vf_progress *p = state(s);
  if (!p) return;
  p->have_resume = task != NULL && task->kind != VF_TASK_NONE;
  if (task) p->resume = *task;
}

/* ---- the velocity provider seen by the core ---- */

static void tick(vf_progress *p, vf_session *s) {
  if (!s->display || !s->display->tick) return;
  const double now = progress_clock();
  if (now - p->last_tick < TICK_INTERVAL) return;
  p->last_tick = now;
  s->display->tick(s->display->ctx, s, &p->task, p->have_last ? &p->last : NULL);
}

/* The session is reached through the scene's owner: the context is the session. */
static int progress_velocity(void *ctx, const vf_shape *shape, double rate, vf_shape *ds,
                             vf_flow_info *info) {
  vf_session *s = ctx;
  vf_progress *p = s->progress;
  p->last = *shape;
  p->have_last = 1;
  tick(p, s);
  return vf_flow_velocity(p->flow, shape, rate, ds, info);
}

static int progress_jacobian(void *ctx, const vf_shape *shape, double rate, double fd_step,
                             double *f, double *jac) {
  vf_session *s = ctx;
  vf_progress *p = s->progress;
  tick(p, s);
  if (p->jacobian) return p->jacobian(p->flow, shape, rate, fd_step, f, jac);
  return vf_dynamics_jacobian(vf_flow_velocity, p->flow, shape, rate, fd_step, f, jac);
}

void progress_begin(vf_session *s, vf_scene *scene, const vf_task *task, vf_flow *flow,
                    vf_velocity_fn *velocity, void **velocity_ctx, vf_jacobian_fn *jacobian) {
  vf_progress *p = state(s);
  if (!p) { /* out of memory: run without progress */
    *velocity = vf_flow_velocity;
    *velocity_ctx = flow;
    return;
  }
  p->active = 1;
  p->autosave_failures = 0;
  p->task = *task;
  p->scene = scene;
  p->flow = flow;
  p->jacobian = *jacobian;
  p->have_last = 0;
  p->last_tick = 0.0;
  p->last_save = progress_clock();
  *velocity = progress_velocity;
  *velocity_ctx = s;
  *jacobian = progress_jacobian;
  if (s->display && s->display->begin) s->display->begin(s->display->ctx, s, &p->task);
}

static void maybe_autosave(vf_session *s, vf_progress *p, const vf_scene *at) {
  if (!(p->scene->autosave > 0.0) || s->fuzz_safe) return;
  const double now = progress_clock();
  if (now - p->last_save < p->scene->autosave) return;
  p->last_save = now;
  char err[VF_STATE_ERROR_MAX];
  if (autosave_write(s, at, &p->task, err, sizeof err) == CMD_OK) {
    progress_message(s, "autosave: %s", at->autosave_file);
  } else if (s->display && s->display->message) {
    progress_message(s, "autosave failed: %s", err);
  } else if (p->autosave_failures++ == 0) {
    /* without a display, once per command: the command goes on either way */
    char msg[VF_STATE_ERROR_MAX + 96];
    snprintf(msg, sizeof msg,
             "autosave failed: %s (the command goes on; later autosaves try again)", err);
    cli_diag(s, "warning", msg);
  }
}

static void update(vf_session *s, vf_progress *p, const vf_progress_point *pt) {
  if (s->display && s->display->update) s->display->update(s->display->ctx, s, &p->task, pt);
}

int progress_history(vf_session *s, const vf_history_row *row) {
  vf_progress *p = s->progress;
  if (!p || !p->active) return VF_OK;
  vf_progress_point pt = {row->t,
                          p->scene->rate,
                          row->half_length,
                          row->central_radius,
                          row->e,
                          row->sigma0,
                          row->max_normal_velocity,
                          fmax(row->area_drift, row->volume_drift),
                          row->n_harmonics,
                          1,
                          p->have_last ? &p->last : NULL};
  update(s, p, &pt);
  if (p->have_last && p->scene->autosave > 0.0) {
    vf_scene *at = malloc(sizeof *at);
    if (at) {
      *at = *p->scene;
      at->shape = p->last;
      at->t = row->t;
      maybe_autosave(s, p, at);
      free(at);
    }
  }
  return VF_OK;
}

void progress_branch(vf_session *s, const vf_shape *shape, double rate, double L, double R,
                     double e, double sigma0) {
  vf_progress *p = s->progress;
  if (!p || !p->active) return;
  vf_progress_point pt = {p->scene->t,        rate, L,    R, e, sigma0, 0.0, 0.0,
                          shape->n_harmonics, 0,    shape};
  update(s, p, &pt);
  if (p->scene->autosave > 0.0) {
    vf_scene *at = malloc(sizeof *at);
    if (at) {
      *at = *p->scene;
      at->shape = *shape;
      at->rate = rate;
      maybe_autosave(s, p, at);
      free(at);
    }
  }
}

void progress_end(vf_session *s, vf_scene *scene, int status) {
  vf_progress *p = s->progress;
  if (!p || !p->active) return;
  p->active = 0;
  /* the display first: the dashboard leaves the screen before anything is printed */
  if (s->display && s->display->end) s->display->end(s->display->ctx, s, &p->task, status);
  const int resumable = p->task.kind == VF_TASK_RUN || p->task.kind == VF_TASK_STEP ||
                        p->task.kind == VF_TASK_RELAX || p->task.kind == VF_TASK_CONTINUE;
  if (status == VF_ECANCELLED && resumable) {
    p->resume = p->task;
    p->have_resume = 1;
    if (scene->autosave > 0.0 && !s->fuzz_safe && scene->have_shape) {
      char err[VF_STATE_ERROR_MAX];
      if (autosave_write(s, scene, &p->task, err, sizeof err) == CMD_OK) {
        char msg[400];
        snprintf(msg, sizeof msg, "autosave: %.300s (resume continues the command)",
                 scene->autosave_file);
        cli_diag(s, "note", msg);
      } else {
        cli_diag(s, "error", err);
      }
    }
  } else if (status == VF_OK && resumable) {
    p->have_resume = 0;
  }
}

void progress_message(vf_session *s, const char *fmt, ...) {
  vf_progress *p = s->progress;
  if (!p || !s->display || !s->display->message) return;
  char msg[512];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  s->display->message(s->display->ctx, s, msg);
}
