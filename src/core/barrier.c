/* vesiflow: barrier sweeps over rates, a pipeline of vf_pulling_barrier paths on the
 * threads (see barrier.h). */
#include "vesiflow/barrier.h"
#include "flow_impl.h"
#include "vesiflow/status.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif

void vf_barrier_sweep_options_default(vf_barrier_sweep_options *o) {
  if (!o) return;
  memset(o, 0, sizeof *o);
  vf_pulling_options_default(&o->pulling);
  o->length_factor = 10.0;
}

/* Back to the symmetric subspace: a state from a symmetric start computed in the
 * general space (an odd pulling power) is symmetric up to round-off in its even
 * harmonics. */
static void to_symmetric(vf_shape *shape) {
  if (shape->symmetric) return;
  shape->symmetric = 1;
  shape->z[0] = 0.0;
  for (int j = 2; j <= shape->n_harmonics; j += 2) shape->rho[j] = shape->z[j] = 0.0;
}

/* One rate: where it starts and where the next rate starts. */
typedef struct sweep_slot {
  int done;
  vf_shape start; /* a stationary state at start_rate */
  double start_rate;
  int next_ready; /* the next rate's start is known: this rate's stable state, or its start */
  vf_shape next;
  double next_rate;
} sweep_slot;

typedef struct sweep_run {
  const double *rates;
  int n;
  const vf_barrier_sweep_options *o;
  /* the provider's settings at entry, set again before each rate (a path moves the
   * gauge's neck or profile with follow_neck) */
  vf__flow_settings settings;
  sweep_slot *slot;
  int taken, stopped, cancelled, status;
  int spare; /* threads with no rate left */
} sweep_run;

/* A worker's rate: the context of the path's callbacks. */
typedef struct sweep_hand {
  sweep_run *run;
  int i, team, symmetric;
} sweep_hand;

static int sweep_cancelled(const sweep_run *run) { return run->o->cancel && *run->o->cancel; }

/* At each path point: the cores that the other paths have left, taken up by this one
 * (the path's own parallel regions). */
static int sweep_point(void *ctx, const vf_pull_point *pt) {
  const sweep_hand *h = ctx;
  const sweep_run *run = h->run;
#ifdef _OPENMP
  if (h->team > 1) {
    int spare;
#pragma omp atomic read
    spare = run->spare;
    if (1 + spare > omp_get_max_threads()) omp_set_num_threads(1 + spare);
  }
#endif
  if (sweep_cancelled(run)) return VF_ECANCELLED;
  const vf_barrier_sweep_options *o = run->o;
  return o->progress ? o->progress(o->ctx, h->i, run->rates[h->i], h->team > 1, pt) : VF_OK;
}

static int sweep_stable(void *ctx, const vf_shape *stable, double length) {
  (void)length;
  const sweep_hand *h = ctx;
  sweep_slot *sl = &h->run->slot[h->i];
#ifdef _OPENMP
#pragma omp critical(vf_barrier_sweep)
#endif
  if (!sl->next_ready) {
    sl->next = *stable;
    if (h->symmetric) to_symmetric(&sl->next); /* as the rate's result is returned */
    sl->next_rate = h->run->rates[h->i];
    sl->next_ready = 1;
  }
  return VF_OK;
}

/* Rate i from `start` (stationary at start_rate) in `flow`: the barrier, with the
 * lead-in along the start's branch where Newton from it finds no stationary state;
 * `stationary` the state reached. */
static int sweep_rate(const sweep_run *run, vf_flow *flow, sweep_hand *h, const vf_shape *start_in,
                      double start_rate, vf_pulling_path *path, vf_barrier_result *res,
                      vf_shape *stationary, vf_barrier_sweep_rate *out) {
  const vf_barrier_sweep_options *o = run->o;
  const double rate = run->rates[h->i];
  vf__flow_settings_apply(flow, &run->settings);
  vf_shape shape = *start_in;
  int st = o->start ? o->start(o->ctx, flow, rate, &shape) : VF_OK;
  if (st) return st;
  double length;
  st = vf_pulling_length(&shape, &length);
  if (st) return st;
  vf_pulling_options po = o->pulling;
  po.callback = sweep_point;
  po.callback_ctx = h;
  po.stable_callback = sweep_stable;
  po.stable_ctx = h;
  const int limit_by_factor = !(po.pole_length_max > 0.0) && o->length_factor > 0.0;
  if (limit_by_factor) po.pole_length_max = o->length_factor * length;
  /* an odd power holds the asymmetry: the same shape in the general space */
  const int asym = flow->pull_power % 2;
  h->symmetric = shape.symmetric;
  vf_shape begin = shape;
  if (asym) begin.symmetric = 0;
  st = vf_pulling_barrier(flow, &begin, rate, &po, path, res);
  if (st && st != VF_ECANCELLED && path->count == 0 && o->lead_in && isfinite(start_rate) &&
      start_rate != rate) {
    /* Newton from the start found no stationary state at this rate: the start is one
     * at start_rate too far from it (just past a fold, where Newton's basin is narrow,
     * or far off), so its branch is followed to the rate first */
    vf_shape led = shape;
    if (o->lead_in(o->ctx, flow, &led, start_rate, rate) == VF_OK) {
      out->led_in = 1;
      begin = led;
      if (asym) begin.symmetric = 0;
      if (vf_pulling_length(&led, &length) == VF_OK && limit_by_factor)
        po.pole_length_max = o->length_factor * length;
      st = vf_pulling_barrier(flow, &begin, rate, &po, path, res);
    }
  }
  out->start_length = length;
  if (st) return st;
  *stationary = res->started_at_saddle && !res->found ? res->saddle : res->stable;
  if (h->symmetric) to_symmetric(stationary);
  return VF_OK;
}

/* Takes the next rate, waits for its start, computes it; until none is left. */
static void sweep_worker(sweep_run *run, vf_flow *flow, int team) {
  sweep_hand hand = {run, 0, team, 0};
  const vf_barrier_sweep_options *o = run->o;
  for (;;) {
    int i = -1;
#ifdef _OPENMP
#pragma omp critical(vf_barrier_sweep)
#endif
    {
      if (sweep_cancelled(run)) run->cancelled = run->stopped = 1;
      if (!run->stopped && run->taken < run->n) i = run->taken++;
    }
    if (i < 0) break;
    sweep_slot *sl = &run->slot[i];
    for (int ready = 0; !ready;) { /* rate i - 1 knows where rate i starts */
#ifdef _OPENMP
#pragma omp critical(vf_barrier_sweep)
#endif
      if (i == 0 || run->slot[i - 1].next_ready) {
        ready = 1;
        if (i > 0) {
          sl->start = run->slot[i - 1].next;
          sl->start_rate = run->slot[i - 1].next_rate;
        }
      }
      if (!ready) nanosleep(&(struct timespec){0, 2000000}, NULL);
    }
    int stopped;
#ifdef _OPENMP
#pragma omp critical(vf_barrier_sweep)
#endif
    {
      /* stopped while this rate waited for its start: not computed, not reported */
      stopped = run->stopped;
      if (stopped) {
        sl->done = 1;
        if (!sl->next_ready) {
          sl->next = sl->start;
          sl->next_rate = sl->start_rate;
          sl->next_ready = 1;
        }
      }
    }
    if (stopped) continue;
    hand.i = i;
    vf_pulling_path path;
    vf_pulling_path_alloc(&path);
    vf_barrier_result res;
    vf_shape stationary;
    vf_barrier_sweep_rate out;
    memset(&out, 0, sizeof out);
    out.index = i;
    out.rate = run->rates[i];
    out.status =
        sweep_rate(run, flow, &hand, &sl->start, sl->start_rate, &path, &res, &stationary, &out);
    out.path = &path;
    out.result = out.status ? NULL : &res;
    out.stationary = out.status ? NULL : &stationary;
    out.flow = flow;
#ifdef _OPENMP
#pragma omp critical(vf_barrier_sweep)
#endif
    {
      sl->done = 1;
      if (!sl->next_ready) {
        /* no stable state handed over: the next rate starts from the stationary state
         * found here (the saddle, or a state unstable to the asymmetry), or where this
         * one started when none was */
        sl->next = out.status ? sl->start : stationary;
        sl->next_rate = out.status ? sl->start_rate : run->rates[i];
        sl->next_ready = 1;
      }
      if (out.status == VF_ECANCELLED) run->cancelled = run->stopped = 1;
      const int r = o->result ? o->result(o->ctx, &out) : VF_OK;
      if (r && !run->status) {
        run->status = r;
        run->stopped = 1;
      }
    }
    vf_pulling_path_free(&path);
  }
#ifdef _OPENMP
#pragma omp atomic
  run->spare++;
#endif
}

int vf_barrier_sweep(vf_flow *flow, vf_shape *shape, double *shape_rate, const double *rates, int n,
                     const vf_barrier_sweep_options *options) {
  if (!flow || !shape || !shape_rate || !rates || n < 1 || !options || options->threads < 0 ||
      !(options->length_factor >= 0.0))
    return VF_EINVAL;
  for (int i = 0; i < n; ++i)
    if (!isfinite(rates[i])) return VF_EINVAL;
  sweep_slot *slot = calloc((size_t)n, sizeof *slot);
  if (!slot) return VF_ENOMEM;
  vf_barrier_sweep_options o = *options;
  if (o.cancel && !o.pulling.newton.cancel) o.pulling.newton.cancel = o.cancel;
  if (o.cancel && !o.pulling.continuation.newton.cancel)
    o.pulling.continuation.newton.cancel = o.cancel;
  sweep_run run;
  memset(&run, 0, sizeof run);
  run.rates = rates;
  run.n = n;
  run.o = &o;
  run.slot = slot;
  vf__flow_settings_take(&run.settings, flow);
  slot[0].start = *shape;
  slot[0].start_rate = *shape_rate;
#ifdef _OPENMP
  int workers = o.threads > 0 ? o.threads : omp_get_max_threads();
  if (workers > n) workers = n;
  if (workers < 1) workers = 1;
  /* a path's own parallel regions: one thread while the others have rates, more as
   * they run out of them (sweep_point) */
  const int levels = omp_get_max_active_levels();
  if (workers > 1 && levels < 2) omp_set_max_active_levels(2);
#pragma omp parallel num_threads(workers) if (workers > 1)
  {
    vf_flow own, *f = flow;
    if (omp_get_thread_num() > 0) {
      vf_flow_alloc(&own, 0);
      vf__flow_settings_apply(&own, &run.settings);
      f = &own;
    }
    const int team = omp_get_num_threads();
    if (team > 1) omp_set_num_threads(1); /* each path on one core (this task's count only) */
    sweep_worker(&run, f, team);
    if (f != flow) vf_flow_free(f);
  }
  omp_set_max_active_levels(levels);
#else
  sweep_worker(&run, flow, 1);
#endif
  const int st = run.cancelled ? VF_ECANCELLED : run.status;
  if (!st) {
    *shape = slot[n - 1].next;
    *shape_rate = slot[n - 1].next_rate;
  }
  free(slot);
  return st;
}
