/* vesiflow workbench: the displays of a long command's progress -- the session's display
 * hook, the line mode (one line per update on standard error, throttled) and what it
 * shares with the dashboard (dashboard.c): the fraction done, the ETA, the task's name. */
#include <math.h>
#include <stdio.h>
#include <time.h>

#include "progress_display.h"

#include "diagnostics.h"
#include "session.h"

double progress_clock(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void progress_set_hook(vf_session *s, const vf_progress_hook *hook) { s->display = hook; }

/* ---- line mode: one line per update on stderr, throttled ---- */

typedef struct line_state {
  double wall0, last, f0; /* the ETA is measured from the first update seen */
  int lines;
} line_state;

static line_state line_ctx;

static const char *num(double x, const char *fmt, char buf[32]) {
  if (!isfinite(x)) return "-";
  snprintf(buf, 32, fmt, x);
  return buf;
}

/* Fraction done of the task at the point, in [0, 1], or -1 when unknown. */
double progress_fraction(const vf_task *task, const vf_progress_point *pt, double vn0) {
  double f = -1.0;
  switch (task->kind) {
  case VF_TASK_STEP:
  case VF_TASK_RUN:
    if (task->t_end > task->t0) f = (pt->t - task->t0) / (task->t_end - task->t0);
    break;
  case VF_TASK_RELAX:
    if (pt->have_vn && pt->vn > 0.0 && vn0 > task->vn_tol && task->vn_tol > 0.0)
      f = log(vn0 / pt->vn) / log(vn0 / task->vn_tol);
    break;
  case VF_TASK_CONTINUE:
    if (task->rate_end != task->rate0)
      f = (pt->rate - task->rate0) / (task->rate_end - task->rate0);
    break;
  default: break;
  }
  if (!isfinite(f)) return -1.0;
  return f < 0.0 ? (f < -0.5 ? -1.0 : 0.0) : f > 1.0 ? 1.0 : f;
}

void progress_eta(double elapsed, double fraction, char *buf, size_t n) {
  if (!(fraction > 0.0) || !(elapsed > 0.0) || fraction >= 1.0) {
    snprintf(buf, n, fraction >= 1.0 ? "0s" : "-");
    return;
  }
  const double left = elapsed * (1.0 - fraction) / fraction;
  if (!isfinite(left) || left > 360000.0)
    snprintf(buf, n, "-");
  else if (left >= 3600.0)
    snprintf(buf, n, "%dh%02dm", (int)(left / 3600.0), (int)fmod(left / 60.0, 60.0));
  else if (left >= 60.0)
    snprintf(buf, n, "%dm%02ds", (int)(left / 60.0), (int)fmod(left, 60.0));
  else
    snprintf(buf, n, "%ds", (int)ceil(left));
}

const char *progress_task_name(vf_task_kind k) {
  switch (k) {
  case VF_TASK_STEP: return "step";
  case VF_TASK_RUN: return "run";
  case VF_TASK_RELAX: return "relax";
  case VF_TASK_STATIONARY: return "stationary";
  case VF_TASK_CONTINUE: return "continue";
  default: return "?";
  }
}

static double line_vn0;
static const char *line_note; /* why `watch` has no dashboard, said when the command starts */

void progress_line_note(const char *why) { line_note = why; }

static void line_begin(void *ctx, vf_session *s, const vf_task *task) {
  (void)task;
  line_state *l = ctx;
  if (line_note) {
    char msg[160];
    snprintf(msg, sizeof msg, "watch: no dashboard (%s): progress on standard error", line_note);
    cli_diag(s, "note", msg);
    line_note = NULL;
  }
  l->wall0 = progress_clock();
  l->last = -1e9;
  l->f0 = -1.0;
  l->lines = 0;
  line_vn0 = -1.0;
}

static void line_update(void *ctx, vf_session *s, const vf_task *task,
                        const vf_progress_point *pt) {
  (void)s;
  line_state *l = ctx;
  if (task->kind == VF_TASK_RELAX && line_vn0 < 0.0 && pt->have_vn) line_vn0 = pt->vn;
  const double now = progress_clock();
  const double f = progress_fraction(task, pt, line_vn0);
  if (l->f0 < 0.0 && f >= 0.0) {
    l->f0 = f;
    l->wall0 = now;
  }
  if (now - l->last < 0.5 && f < 1.0) return; /* throttled */
  l->last = now;
  l->lines++;
  const double u = task->u > 0.0 ? task->u : 1.0, u3 = u * u * u;
  char b[9][32], eta[32], pc[16] = "";
  /* ETA from the rate since the first update: (1 - f) (now - wall0) / (f - f0) */
  const double df = f - l->f0;
  if (f >= 1.0)
    snprintf(eta, sizeof eta, "0s");
  else if (f >= 0.0 && df > 0.0)
    progress_eta((now - l->wall0) * f / df, f, eta, sizeof eta);
  else
    snprintf(eta, sizeof eta, "-");
  if (f >= 0.0) snprintf(pc, sizeof pc, " (%.0f%%)", 100.0 * f);
  if (task->kind == VF_TASK_CONTINUE)
    fprintf(stderr, "continue: rate=%s to %s%s L=%s R=%s e=%s sigma0=%s N=%d ETA %s\n",
            num(pt->rate * u3, "%.6g", b[0]), num(task->rate_end * u3, "%.6g", b[1]), pc,
            num(pt->L / u, "%.6g", b[2]), num(pt->R / u, "%.6g", b[3]), num(pt->e, "%.6g", b[4]),
            num(pt->sigma0 * u * u, "%.4g", b[5]), pt->N, eta);
  else
    fprintf(stderr, "%s: t=%s%s%s%s L=%s R=%s e=%s sigma0=%s vn=%s drift=%s N=%d ETA %s\n",
            progress_task_name(task->kind), num(pt->t / u3, "%.6g", b[0]),
            task->kind == VF_TASK_RELAX ? "" : " of ",
            task->kind == VF_TASK_RELAX ? "" : num(task->t_end / u3, "%.6g", b[1]), pc,
            num(pt->L / u, "%.6g", b[2]), num(pt->R / u, "%.6g", b[3]), num(pt->e, "%.6g", b[4]),
            num(pt->sigma0 * u * u, "%.4g", b[5]), num(pt->vn * u * u, "%.2e", b[6]),
            num(pt->drift, "%.1e", b[7]), pt->N, eta);
  fflush(stderr);
}

static void line_message(void *ctx, vf_session *s, const char *msg) {
  (void)ctx, (void)s;
  fprintf(stderr, "%s\n", msg);
  fflush(stderr);
}

const vf_progress_hook vf_line_progress = {&line_ctx, line_begin,   line_update,
                                           NULL,      line_message, NULL};
