/* vesiflow: barrier sweeps, vf_pulling_barrier (pulling.h) over a list of rates.
 *
 * Rate i starts from rate i - 1's stable state (rate 0 from the given shape), as
 * when the rates are computed one after the other; vf_pulling_barrier hands that
 * state over as soon as Newton has it (vf_pulling_options.stable_callback), long
 * before its path is done, so the rates run as a pipeline on the threads: a path
 * per thread, each on one core while the other threads have rates, and the cores
 * of the threads with no rate left taken up by the paths still running (from
 * their next path point on).  Two paths side by side on two cores get further
 * than one path on both, whose parallel part is about two thirds
 * (docs/validation.md, "Rates side by side").  One thread is the serial sweep.
 *
 * Threads: the sweep runs in its own OpenMP team (num_threads), with nested
 * parallelism enabled for the paths' own parallel regions while it runs; the
 * caller's max-active-levels is restored on return, and the thread counts set for
 * the paths' regions are those of the team's implicit tasks only.  Thread 0 uses
 * the caller's provider, the others a provider each with its settings. */
#ifndef VESIFLOW_BARRIER_H
#define VESIFLOW_BARRIER_H

#include "vesiflow/export.h"
#include "vesiflow/flow.h"
#include "vesiflow/pulling.h"
#include "vesiflow/shape.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One rate of a sweep, done (valid during the result callback only). */
typedef struct vf_barrier_sweep_rate {
  int index;           /* of the rate in the list */
  double rate;         /* the rate */
  int status;          /* vf_pulling_barrier's (VF_OK: result and stationary are set) */
  int led_in;          /* the start was carried along its branch first (lead_in) */
  double start_length; /* the pole half-length of the start the path ran from */
  const vf_pulling_path *path;
  const vf_barrier_result *result;
  /* the stationary state reached, in the space of the start: the stable state, or the
   * saddle when the path down from it did not reach the stable state */
  const vf_shape *stationary;
  const vf_flow *flow; /* the provider the path ran in, as it ended (e.g. its gauge) */
} vf_barrier_sweep_rate;

/* Prepares a rate's start `shape` in `flow` (e.g. reparametrises it to the flow's gauge);
 * non-zero: the rate fails with that status. */
typedef int (*vf_barrier_sweep_start_fn)(void *ctx, vf_flow *flow, double rate, vf_shape *shape);
/* Where Newton from the start (a stationary state at `from`) found no stationary state at
 * `to`: carries `shape` along its branch to `to` (VF_OK: the path starts from it). */
typedef int (*vf_barrier_sweep_lead_in_fn)(void *ctx, vf_flow *flow, vf_shape *shape, double from,
                                           double to);
/* After each path point of rate `index`; side_by_side: other rates' paths run at the same
 * time.  Non-zero stops that path with that status. */
typedef int (*vf_barrier_sweep_progress_fn)(void *ctx, int index, double rate, int side_by_side,
                                            const vf_pull_point *point);
/* Once per rate when it is done, in the order the rates finish, never two at once.
 * Non-zero stops the sweep (no further rate starts) and vf_barrier_sweep returns it.
 * After a stop (this, the cancel flag or a path's VF_ECANCELLED) the rates not yet
 * started are not computed and not reported. */
typedef int (*vf_barrier_sweep_result_fn)(void *ctx, const vf_barrier_sweep_rate *rate);

typedef struct vf_barrier_sweep_options {
  /* each path's options; their callback, callback_ctx, stable_callback and stable_ctx
   * are the sweep's own */
  vf_pulling_options pulling;
  /* with pulling.pole_length_max 0: each rate's limit of the pole half-length is this
   * times that of its start (0: none); default 10 */
  double length_factor;
  int threads;                     /* paths side by side at most (0: OpenMP's maximum); default 0 */
  volatile int *cancel;            /* raised: the sweep stops with VF_ECANCELLED (may be NULL) */
  vf_barrier_sweep_start_fn start; /* may be NULL */
  vf_barrier_sweep_lead_in_fn lead_in;   /* may be NULL */
  vf_barrier_sweep_progress_fn progress; /* may be NULL; called from several threads */
  vf_barrier_sweep_result_fn result;     /* may be NULL */
  void *ctx;                             /* of the four callbacks */
} vf_barrier_sweep_options;

VF_EXPORT void vf_barrier_sweep_options_default(vf_barrier_sweep_options *options);

/* The barriers at rates[0..n-1] from `shape`, a stationary state at *shape_rate (NAN: not
 * known; the lead-in needs it) in the settings of `flow` (its gauge, pulling power,
 * bending factor, taken at entry and set again before each rate).  Each rate is reported
 * to options->result; a rate that fails does not stop the sweep (the next one starts where
 * it started).  On success `shape` and *shape_rate are the last rate's stationary state
 * (where it started when it failed); VF_ECANCELLED (the cancel flag, or a path's status)
 * or a result callback's status leave them unchanged. */
VF_EXPORT int vf_barrier_sweep(vf_flow *flow, vf_shape *shape, double *shape_rate,
                               const double *rates, int n, const vf_barrier_sweep_options *options);

#ifdef __cplusplus
}
#endif
#endif
