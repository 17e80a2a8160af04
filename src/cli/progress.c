/* vesiflow workbench: progress of the long commands (run, step, relax, stationary,
 * continue), the autosave timer, the line-mode display, and the `watch` and `resume`
 * commands.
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

#include "cli.h"
#include "dashboard.h"

#define TICK_INTERVAL 0.02 /* seconds between display ticks from the velocity provider */

struct vf_progress {
  const vf_progress_hook *hook; /* display of the command (NULL: none) */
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

double progress_clock(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static vf_progress *state(vf_session *s) {
  if (!s->progress) s->progress = calloc(1, sizeof *s->progress);
  return s->progress;
}

void progress_free(vf_session *s) {
  free(s->progress);
  s->progress = NULL;
}

void progress_set_hook(vf_session *s, const vf_progress_hook *hook) {
  vf_progress *p = state(s);
  if (p) p->hook = hook;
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
  if (!p->hook || !p->hook->tick) return;
  const double now = progress_clock();
  if (now - p->last_tick < TICK_INTERVAL) return;
  p->last_tick = now;
  p->hook->tick(p->hook->ctx, s, &p->task, p->have_last ? &p->last : NULL);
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
  if (p->hook && p->hook->begin) p->hook->begin(p->hook->ctx, s, &p->task);
}

static void maybe_autosave(vf_session *s, vf_progress *p, const vf_scene *at) {
  if (!(p->scene->autosave > 0.0) || s->fuzz_safe) return;
  const double now = progress_clock();
  if (now - p->last_save < p->scene->autosave) return;
  p->last_save = now;
  char err[VF_STATE_ERROR_MAX];
  if (autosave_write(s, at, &p->task, err, sizeof err) == CMD_OK) {
    progress_message(s, "autosave: %s", at->autosave_file);
  } else if (p->hook && p->hook->message) {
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
  if (p->hook && p->hook->update) p->hook->update(p->hook->ctx, s, &p->task, pt);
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
  if (p->hook && p->hook->end) p->hook->end(p->hook->ctx, s, &p->task, status);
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
  if (!p || !p->hook || !p->hook->message) return;
  char msg[512];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  p->hook->message(p->hook->ctx, s, msg);
}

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

/* ---- watch CMD ARGS... ---- */

static const char *const watchable[] = {"run",        "relax",  "continue", "step",
                                        "stationary", "resume", NULL};

/* Runs the handler of `name` with the arguments of `a` after the first `skip` words. */
static int run_inner(vf_session *s, vf_scene *scene, vf_args *a, int skip, const char *name) {
  const vf_command *c = command_find(name);
  if (!c) return cli_error(s, "unknown command '%.40s'", name);
  vf_args *in = calloc(1, sizeof *in);
  if (!in) return cli_error(s, "out of memory");
  in->command = c->name;
  const char *rest = a->rest;
  for (int k = 0; k < skip; ++k) {
    while (*rest && *rest != ' ' && *rest != '\t') ++rest;
    while (*rest == ' ' || *rest == '\t') ++rest;
  }
  in->rest = rest;
  for (int i = skip; i < a->argc; ++i) {
    in->argv[in->argc++] = a->argv[i];
    in->argv[in->argc - 1].used = 0;
    a->argv[i].used = 1;
  }
  int r = c->handler(s, scene, in);
  free(in);
  if (r != CMD_OK && s->err_set) {
    /* name the inner command: "watch: run: ..." */
    char tmp[sizeof s->err];
    snprintf(tmp, sizeof tmp, "%.20s: %.1000s", c->name, s->err);
    snprintf(s->err, sizeof s->err, "%s", tmp);
  }
  return r;
}

/* Why the dashboard cannot be used here, or NULL. */
static const char *no_dashboard(vf_session *s) {
#ifndef HAVE_CURSES
  (void)s;
  return "built without curses";
#else
  const char *term = getenv("TERM");
  if (!isatty(STDOUT_FILENO)) return "standard output is not a terminal";
  if (!isatty(STDIN_FILENO)) return "standard input is not a terminal";
  if (!term || !*term || strcmp(term, "dumb") == 0) return "TERM is unset or dumb";
  if (!s->input || !s->input->interactive) return "not an interactive session";
  return NULL;
#endif
}

int cmd_watch(vf_session *s, vf_scene *scene, vf_args *a) {
  if (a->argc == 0 || a->argv[0].key)
    return cli_error(s, "missing CMD (run, relax, continue, step, stationary or resume)");
  const char *name = a->argv[0].value;
  a->argv[0].used = 1;
  int ok = 0;
  for (int i = 0; watchable[i]; ++i) ok |= strcmp(name, watchable[i]) == 0;
  if (!ok)
    return cli_error(s, "cannot watch '%.40s' (run, relax, continue, step, stationary or resume)",
                     name);
  if (!scene->have_shape) return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  const char *why = no_dashboard(s);
  const vf_progress_hook *hook = &vf_line_progress;
#ifdef HAVE_CURSES
  if (!why) {
    hook = dashboard_hook(s, &why);
    if (!hook) hook = &vf_line_progress;
  }
#endif
  line_note = why;
  vf_progress *p = state(s);
  if (!p) return cli_error(s, "out of memory");
  const vf_progress_hook *before = p->hook;
  p->hook = hook;
  int r = run_inner(s, scene, a, 1, name);
  line_note = NULL;
  /* the dashboard leaves the screen in its end hook; make sure on any path */
#ifdef HAVE_CURSES
  dashboard_leave(s);
#endif
  p = s->progress;
  if (p) p->hook = before;
  return r;
}

/* ---- resume ---- */

int cmd_resume(vf_session *s, vf_scene *scene, vf_args *a) {
  if (arg_finish(s, a) < 0) return CMD_ERROR;
  vf_task task;
  if (!progress_resume_task(s, &task))
    return cli_error(s, "nothing to resume (no interrupted run, step, relax or continue; load an "
                        "autosave file)");
  if (!scene->have_shape) return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  char err[256];
  double u;
  if (scene_length_unit(scene, &u, err, sizeof err)) return cli_error(s, "%s", err);
  const double u3 = u * u * u;
  char w[4][64];
  vf_args *in = calloc(1, sizeof *in);
  if (!in) return cli_error(s, "out of memory");
  const char *name = "run";
  int r;
  switch (task.kind) {
  case VF_TASK_STEP:
  case VF_TASK_RUN:
    if (!(task.t_end > scene->t)) {
      free(in);
      return cli_error(s, "the %s already reached its end (t = %.10g)",
                       progress_task_name(task.kind), task.t_end / u3);
    }
    snprintf(w[0], sizeof w[0], "%.17g", (task.t_end - scene->t) / u3);
    in->argv[in->argc++] = (vf_arg){.text = w[0], .value = w[0]};
    if (task.every > 0.0) {
      snprintf(w[1], sizeof w[1], "every=%.17g", task.every / u3);
      in->argv[in->argc++] = (vf_arg){.text = w[1], .key = "every", .value = w[1] + 6};
    }
    break;
  case VF_TASK_RELAX:
    name = "relax";
    snprintf(w[0], sizeof w[0], "tol=%.17g", task.vn_tol * u * u);
    in->argv[in->argc++] = (vf_arg){.text = w[0], .key = "tol", .value = w[0] + 4};
    if (task.t_max > scene->t) {
      snprintf(w[1], sizeof w[1], "tmax=%.17g", (task.t_max - scene->t) / u3);
      in->argv[in->argc++] = (vf_arg){.text = w[1], .key = "tmax", .value = w[1] + 5};
    }
    break;
  case VF_TASK_CONTINUE:
    name = "continue";
    in->argv[in->argc++] = (vf_arg){.text = "rate", .value = "rate"};
    snprintf(w[0], sizeof w[0], "%.17g", task.rate_end * u3);
    in->argv[in->argc++] = (vf_arg){.text = w[0], .value = w[0]};
    snprintf(w[1], sizeof w[1], "ds=%.17g", task.ds);
    in->argv[in->argc++] = (vf_arg){.text = w[1], .key = "ds", .value = w[1] + 3};
    if (task.folds > 0) {
      snprintf(w[2], sizeof w[2], "folds=%d", task.folds);
      in->argv[in->argc++] = (vf_arg){.text = w[2], .key = "folds", .value = w[2] + 6};
    }
    if (task.asym) in->argv[in->argc++] = (vf_arg){.text = "asym", .value = "asym"};
    /* N follows the branch unless the continuation held it (`fixed`) */
    if (!task.refine) in->argv[in->argc++] = (vf_arg){.text = "fixed", .value = "fixed"};
    break;
  default: free(in); return cli_error(s, "nothing to resume");
  }
  const vf_command *c = command_find(name);
  in->command = c->name;
  in->rest = "";
  if (!s->quiet && isatty(STDERR_FILENO)) {
    char msg[300];
    int n = snprintf(msg, sizeof msg, "resuming: %s", name);
    for (int i = 0; i < in->argc && n > 0 && (size_t)n < sizeof msg; ++i)
      n += snprintf(msg + n, sizeof msg - (size_t)n, " %s", in->argv[i].text);
    cli_diag(s, "note", msg);
  }
  r = c->handler(s, scene, in);
  free(in);
  if (r != CMD_OK && s->err_set) {
    char tmp[sizeof s->err];
    snprintf(tmp, sizeof tmp, "%.20s: %.1000s", name, s->err);
    snprintf(s->err, sizeof s->err, "%s", tmp);
  }
  return r;
}
