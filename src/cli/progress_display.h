/* vesiflow workbench: the displays of a long command's progress: the task, the display
 * hook, the line mode and what it shares with the dashboard (progress_display.c). */
#ifndef VF_PROGRESS_DISPLAY_H
#define VF_PROGRESS_DISPLAY_H

#include "session.h"

typedef enum {
  VF_TASK_NONE = 0,
  VF_TASK_STEP,
  VF_TASK_RUN,
  VF_TASK_RELAX,
  VF_TASK_STATIONARY,
  VF_TASK_CONTINUE
} vf_task_kind;

typedef struct vf_task { /* internal units */
  vf_task_kind kind;
  double t0, t_end, every;    /* step, run */
  double vn_tol, t_max;       /* relax */
  double rate0, rate_end, ds; /* continue */
  int folds, asym, refine;    /* continue */
  double u;                   /* length unit of the reports */
} vf_task;

typedef struct vf_progress_point { /* one update, internal units */
  double t, rate, L, R, e, sigma0, vn, drift;
  int N, have_vn;
  const vf_shape *shape;
} vf_progress_point;

struct vf_progress_hook {
  void *ctx;
  void (*begin)(void *ctx, vf_session *s, const vf_task *task);
  void (*update)(void *ctx, vf_session *s, const vf_task *task, const vf_progress_point *pt);
  /* between updates, at most every few milliseconds: keys, redraw; the shape is the
   * latest one the velocity provider saw */
  void (*tick)(void *ctx, vf_session *s, const vf_task *task, const vf_shape *shape);
  void (*message)(void *ctx, vf_session *s, const char *msg);
  void (*end)(void *ctx, vf_session *s, const vf_task *task, int status);
};

extern const vf_progress_hook vf_line_progress;

/* The display hook of the command being run (NULL: none). */
void progress_set_hook(vf_session *s, const vf_progress_hook *hook);
/* Why `watch` has no dashboard (NULL: nothing to say): the line mode says it when the
 * command begins. */
void progress_line_note(const char *why);
/* Seconds on a monotonic clock. */
double progress_clock(void);
/* The fraction done of the task at the point, in [0, 1], or -1 when unknown (vn0: the
 * first vn of a relax). */
double progress_fraction(const vf_task *task, const vf_progress_point *pt, double vn0);
/* The time left, as "1h02m", "3m04s", "5s" or "-", from the time taken for `fraction`. */
void progress_eta(double elapsed, double fraction, char *buf, size_t n);
const char *progress_task_name(vf_task_kind k);

#endif
