/* vesiflow: time stepping of the shape on the velocity provider (see dynamics.h). */
#include "vesiflow/dynamics.h"
#include "vesiflow/geometry.h"
#include "vesiflow/grid.h"
#include "vesiflow/meridian.h"
#include "vesiflow/status.h"

#ifdef _OPENMP
#include <omp.h>
#endif
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int vf_dynamics_unknowns(const vf_shape *s) {
  if (!s || s->n_harmonics < 1) return 0;
  const int N = s->n_harmonics;
  return s->symmetric ? 2 * ((N + 1) / 2) : 2 * N + 1;
}

int vf_dynamics_pack(const vf_shape *s, double *y) {
  if (!s || !y) return VF_EINVAL;
  const int N = s->n_harmonics;
  int k = 0;
  if (s->symmetric) {
    for (int j = 1; j <= N; j += 2) y[k++] = s->rho[j];
    for (int j = 1; j <= N; j += 2) y[k++] = s->z[j];
  } else {
    for (int j = 1; j <= N; ++j) y[k++] = s->rho[j];
    for (int j = 0; j <= N; ++j) y[k++] = s->z[j];
  }
  return VF_OK;
}

int vf_dynamics_unpack(const double *y, vf_shape *s) {
  if (!s || !y) return VF_EINVAL;
  const int N = s->n_harmonics;
  int k = 0;
  memset(s->rho, 0, sizeof s->rho);
  memset(s->z, 0, sizeof s->z);
  if (s->symmetric) {
    for (int j = 1; j <= N; j += 2) s->rho[j] = y[k++];
    for (int j = 1; j <= N; j += 2) s->z[j] = y[k++];
  } else {
    for (int j = 1; j <= N; ++j) s->rho[j] = y[k++];
    for (int j = 0; j <= N; ++j) s->z[j] = y[k++];
  }
  return VF_OK;
}

void vf_dynamics_options_default(vf_dynamics_options *o) {
  memset(o, 0, sizeof *o);
  vf_stepper_options_default(&o->stepper);
  o->stepper.rtol = 1e-8;
  o->stepper.atol = 1e-10;
  o->drift_tol = 1e-7;
  o->fd_step = 1e-5;
}

typedef struct run_ctx {
  vf_velocity_fn velocity;
  void *velocity_ctx;
  double rate;
  vf_shape shape, rate_of_change; /* scratch with the scene's N and symmetry */
  int n;
  double *f0, *y1, *last_good;
  double t_last_good;
  vf_grid grid;
  vf_geometry geometry;
  double area0, volume0, drift_tol, fd_step;
  vf_jacobian_fn jacobian;
  double area_drift, volume_drift;
  vf_flow_info info;
  vf_meridian_check meridian; /* of the last rejected state */
  double tail_tol;            /* the resolution rule's tolerance (0: N fixed) */
  int can_raise;              /* N is below its maximum */
} run_ctx;

/* Returned by the observer to end an integration at an accepted step whose
 * coefficient tail asks for more harmonics; not a failure, never escapes. */
#define RUN_NEEDS_HARMONICS 1000

int vf_dynamics_rate(vf_velocity_fn velocity, void *vctx, const double *y, double rate,
                     vf_shape *shape, double *f, vf_flow_info *info) {
  if (!velocity || !y || !shape || !f) return VF_EINVAL;
  vf_dynamics_unpack(y, shape);
  vf_shape ds = *shape;
  vf_flow_info local;
  int st = velocity(vctx, shape, rate, &ds, info ? info : &local);
  if (st) return st;
  ds.n_harmonics = shape->n_harmonics;
  ds.symmetric = shape->symmetric;
  vf_dynamics_pack(&ds, f);
  const int n = vf_dynamics_unknowns(shape);
  for (int i = 0; i < n; ++i)
    if (!isfinite(f[i])) return VF_ENONFINITE;
  return VF_OK;
}

static int run_rhs(void *p, double t, const double *y, double *f) {
  (void)t;
  run_ctx *c = p;
  return vf_dynamics_rate(c->velocity, c->velocity_ctx, y, c->rate, &c->shape, f, &c->info);
}

/* Central differences, column by column, of the one velocity evaluation, with
 * one step h = fd_step max|y| for all columns (so that columns of small
 * coefficients are not swamped by round-off): second order, error
 * ~ h^2 |d3F| ~ 1e-10 relative with fd_step = 1e-5. */
int vf_dynamics_jacobian(vf_velocity_fn velocity, void *vctx, const vf_shape *shape, double rate,
                         double fd_step, double *f, double *jac) {
  return vf_dynamics_jacobian_parallel(velocity, &vctx, 1, shape, rate, fd_step, f, jac);
}

int vf_dynamics_jacobian_parallel(vf_velocity_fn velocity, void *const *contexts, int count,
                                  const vf_shape *shape, double rate, double fd_step, double *f,
                                  double *jac) {
  if (!velocity || !contexts || count < 1 || !shape || !jac) return VF_EINVAL;
  const int n = vf_dynamics_unknowns(shape);
  if (count > n) count = n;
  const double step = fd_step > 0.0 ? fd_step : 1e-5;
  /* per thread: y, F(y + h e_j), F(y - h e_j), and a scratch shape */
  double *work = malloc(3 * (size_t)n * count * sizeof *work);
  vf_shape *scratch = malloc((size_t)count * sizeof *scratch);
  if (!work || !scratch) {
    free(work);
    free(scratch);
    return VF_ENOMEM;
  }
  vf_dynamics_pack(shape, work);
  double scale = 0.0;
  for (int i = 0; i < n; ++i) scale = fmax(scale, fabs(work[i]));
  const double h = step * (scale > 0.0 ? scale : 1.0);
  for (int t = 0; t < count; ++t) {
    memcpy(work + 3 * (size_t)n * t, work, (size_t)n * sizeof *work);
    scratch[t] = *shape;
  }
  int status =
      f ? vf_dynamics_rate(velocity, contexts[0], work, rate, &scratch[0], f, NULL) : VF_OK;
  if (!status) {
#ifdef _OPENMP
#pragma omp parallel num_threads(count) if (count > 1)
#endif
    {
      int t = 0;
#ifdef _OPENMP
      t = omp_get_thread_num();
#endif
      double *y = work + 3 * (size_t)n * t, *cp = y + n, *cm = cp + n;
      int st = VF_OK;
      /* columns j = t, t + count, ...: each thread its own context */
      for (int j = t; j < n && !st; j += count) {
        const double keep = y[j];
        y[j] = keep + h;
        st = vf_dynamics_rate(velocity, contexts[t], y, rate, &scratch[t], cp, NULL);
        if (!st) {
          y[j] = keep - h;
          st = vf_dynamics_rate(velocity, contexts[t], y, rate, &scratch[t], cm, NULL);
        }
        y[j] = keep;
        if (!st)
          for (int i = 0; i < n; ++i) jac[(size_t)i * n + j] = (cp[i] - cm[i]) / (2.0 * h);
      }
      if (st) {
#ifdef _OPENMP
#pragma omp critical(vf_jacobian_status)
#endif
        if (!status) status = st;
      }
    }
  }
  free(work);
  free(scratch);
  return status;
}

/* Node displacement of the unit change of packed unknown k: 2 sin(pi j tau) for
 * P_j, 2 cos(pi j tau) for Z_j (1 for Z_0), from the grid's trigonometric tables. */
static void unknown_basis(const vf_shape *s, const vf_grid *g, int k, int i, double *dr,
                          double *dz) {
  const int N = s->n_harmonics, n = g->n;
  const int half = s->symmetric ? (N + 1) / 2 : N;
  *dr = *dz = 0.0;
  if (k < half) {
    const int j = s->symmetric ? 2 * k + 1 : k + 1;
    *dr = 2.0 * g->ksin_table[(size_t)i * n + j] / j;
  } else {
    const int q = k - half;
    const int j = s->symmetric ? 2 * q + 1 : q;
    *dz = j == 0 ? 1.0 : 2.0 * g->cos_table[(size_t)i * n + j];
  }
}

static int with_geometry(const vf_shape *shape, int n_nodes, vf_grid *grid, vf_geometry *geo) {
  const int nodes = n_nodes > 0 ? n_nodes : vf_geometry_default_nodes(shape->n_harmonics);
  int st = vf_geometry_grid_alloc(grid, geo, nodes);
  if (st) return st;
  st = vf_geometry_compute(shape, grid, geo);
  if (st) {
    vf_geometry_free(geo);
    vf_grid_free(grid);
  }
  return st;
}

/* The invariants of `shape` from its geometry on `grid`. */
static void invariants_from(const vf_shape *shape, const vf_grid *grid, const vf_geometry *g,
                            double *area, double *volume, double *moment, double *gA, double *gV,
                            double *gM) {
  double mom = 0.0;
  for (int i = 0; i < grid->n; ++i)
    mom -= M_PI * grid->weight[i] * g->rho[i] * g->rho[i] * g->z[i] * g->z_tau[i];
  if (area) *area = g->area;
  if (volume) *volume = g->volume;
  if (moment) *moment = mom;
  const int n = vf_dynamics_unknowns(shape);
  for (int k = 0; k < n; ++k) {
    double a = 0.0, v = 0.0, m = 0.0;
    for (int i = 0; i < grid->n; ++i) {
      double br, bz;
      unknown_basis(shape, grid, k, i, &br, &bz);
      const double dn = (g->normal_rho[i] * br + g->normal_z[i] * bz) * g->surface_weight[i];
      a += g->mean_curvature[i] * dn;
      v += dn;
      m += g->z[i] * dn;
    }
    if (gA) gA[k] = a;
    if (gV) gV[k] = v;
    if (gM) gM[k] = m;
  }
}

int vf_dynamics_invariants(const vf_shape *shape, int n_nodes, double *area, double *volume,
                           double *moment, double *gA, double *gV, double *gM) {
  if (!shape) return VF_EINVAL;
  vf_grid grid;
  vf_geometry g;
  int st = with_geometry(shape, n_nodes, &grid, &g);
  if (st) return st;
  invariants_from(shape, &grid, &g, area, volume, moment, gA, gV, gM);
  vf_geometry_free(&g);
  vf_grid_free(&grid);
  return VF_OK;
}

void vf_dynamics_invariants_work_alloc(vf_dynamics_invariants_work *w) {
  if (w) memset(w, 0, sizeof *w);
}

void vf_dynamics_invariants_work_free(vf_dynamics_invariants_work *w) {
  if (!w || w->n == 0) return;
  vf_geometry_free(&w->geometry);
  vf_grid_free(&w->grid);
  w->n = 0;
}

int vf_dynamics_invariants_kept(vf_dynamics_invariants_work *w, const vf_shape *shape, double *area,
                                double *volume, double *moment, double *gA, double *gV,
                                double *gM) {
  if (!w || !shape) return VF_EINVAL;
  const int nodes = vf_geometry_default_nodes(shape->n_harmonics);
  if (w->n != nodes) {
    vf_dynamics_invariants_work_free(w);
    const int st = vf_geometry_grid_alloc(&w->grid, &w->geometry, nodes);
    if (st) return st;
    w->n = nodes;
  }
  const int st = vf_geometry_compute(shape, &w->grid, &w->geometry);
  if (st) return st;
  invariants_from(shape, &w->grid, &w->geometry, area, volume, moment, gA, gV, gM);
  return VF_OK;
}

int vf_dynamics_displacement_basis(const vf_shape *shape, int n_nodes, double *tau,
                                   double *normal_basis, double *tangential_basis,
                                   double *surface_weight, double *normal_z) {
  if (!shape) return VF_EINVAL;
  vf_grid grid;
  vf_geometry g;
  int st = with_geometry(shape, n_nodes, &grid, &g);
  if (st) return st;
  const int n = vf_dynamics_unknowns(shape);
  for (int i = 0; i < grid.n; ++i) {
    for (int k = 0; k < n; ++k) {
      double br, bz;
      unknown_basis(shape, &grid, k, i, &br, &bz);
      if (normal_basis) normal_basis[(size_t)i * n + k] = g.normal_rho[i] * br + g.normal_z[i] * bz;
      /* unit tangent (P_tau, Z_tau)/S = (n_z, -n_rho) */
      if (tangential_basis)
        tangential_basis[(size_t)i * n + k] = g.normal_z[i] * br - g.normal_rho[i] * bz;
    }
    if (tau) tau[i] = grid.tau[i];
    if (surface_weight) surface_weight[i] = g.surface_weight[i];
    if (normal_z) normal_z[i] = g.normal_z[i];
  }
  vf_geometry_free(&g);
  vf_grid_free(&grid);
  return VF_OK;
}

int vf_dynamics_displacement(const vf_shape *shape, const double *dy, int n_nodes, double *tau,
                             double *normal, double *tangential, double *surface_weight,
                             double *normal_z) {
  if (!shape || !dy) return VF_EINVAL;
  const int nodes = n_nodes > 0 ? n_nodes : vf_geometry_default_nodes(shape->n_harmonics);
  const int n = vf_dynamics_unknowns(shape);
  double *nb = malloc(2 * (size_t)nodes * n * sizeof *nb);
  if (!nb) return VF_ENOMEM;
  double *tb = nb + (size_t)nodes * n;
  int st = vf_dynamics_displacement_basis(shape, nodes, tau, nb, tb, surface_weight, normal_z);
  for (int i = 0; i < nodes && !st; ++i) {
    double dn = 0.0, dt = 0.0;
    for (int k = 0; k < n; ++k) {
      dn += nb[(size_t)i * n + k] * dy[k];
      dt += tb[(size_t)i * n + k] * dy[k];
    }
    if (normal) normal[i] = dn;
    if (tangential) tangential[i] = dt;
  }
  free(nb);
  return st;
}

static int run_jacobian(void *p, double t, const double *y, double *jac) {
  (void)t;
  run_ctx *c = p;
  vf_dynamics_unpack(y, &c->shape);
  if (c->jacobian) return c->jacobian(c->velocity_ctx, &c->shape, c->rate, c->fd_step, NULL, jac);
  return vf_dynamics_jacobian(c->velocity, c->velocity_ctx, &c->shape, c->rate, c->fd_step, NULL,
                              jac);
}

static int measure_drift(run_ctx *c, const double *y) {
  vf_dynamics_unpack(y, &c->shape);
  int st = vf_geometry_compute(&c->shape, &c->grid, &c->geometry);
  if (st) return st;
  c->area_drift = fabs(c->geometry.area - c->area0) / c->area0;
  c->volume_drift = fabs(c->geometry.volume - c->volume0) / c->volume0;
  return VF_OK;
}

static int run_observer(void *p, double t, const double *y, double h) {
  (void)h;
  run_ctx *c = p;
  int st = measure_drift(c, y);
  if (st) return st;
  if (c->area_drift > c->drift_tol || c->volume_drift > c->drift_tol) return VF_EDRIFT;
  st = vf_meridian_check_geometry(&c->geometry, &c->grid, NULL, &c->meridian);
  if (st) return st;
  memcpy(c->last_good, y, (size_t)c->n * sizeof *y);
  c->t_last_good = t;
  /* A shape that outgrows its harmonics between outputs would lose area and
   * volume through the truncated tension series before the next output could
   * raise N, so the tail is watched at every accepted step (O(N)). */
  if (c->can_raise && c->tail_tol > 0.0 && vf_dynamics_tail(&c->shape, 0.2) > c->tail_tol)
    return RUN_NEEDS_HARMONICS;
  return VF_OK;
}

static int ctx_init(run_ctx *c, vf_velocity_fn velocity, void *vctx, const vf_shape *shape,
                    double rate, const vf_dynamics_options *o) {
  memset(c, 0, sizeof *c);
  c->velocity = velocity;
  c->velocity_ctx = vctx;
  c->rate = rate;
  c->shape = *shape;
  c->rate_of_change = *shape;
  c->n = vf_dynamics_unknowns(shape);
  c->drift_tol = o->drift_tol > 0.0 ? o->drift_tol : 1e-7;
  c->fd_step = o->fd_step > 0.0 ? o->fd_step : 1e-5;
  c->jacobian = o->jacobian;
  c->tail_tol = o->tail_tol;
  c->can_raise = shape->n_harmonics < (o->max_harmonics > 0 ? o->max_harmonics : VF_MAX_HARMONICS);
  const int n = c->n;
  c->f0 = malloc(4 * (size_t)n * sizeof(double));
  if (!c->f0) return VF_ENOMEM;
  c->y1 = c->f0 + n;
  c->last_good = c->y1 + n;
  const int nodes = vf_geometry_default_nodes(shape->n_harmonics);
  int st = vf_geometry_grid_alloc(&c->grid, &c->geometry, nodes);
  if (!st) st = vf_geometry_compute(shape, &c->grid, &c->geometry);
  if (st) return st;
  c->area0 = o->reference_area > 0.0 ? o->reference_area : c->geometry.area;
  c->volume0 = o->reference_volume > 0.0 ? o->reference_volume : c->geometry.volume;
  return VF_OK;
}

static void ctx_free(run_ctx *c) {
  free(c->f0);
  vf_geometry_free(&c->geometry);
  vf_grid_free(&c->grid);
}

static int emit_history(run_ctx *c, const double *y, double t, const vf_stepper_options *so,
                        double dt, vf_history_fn history, void *hctx) {
  vf_shape s = c->shape;
  vf_dynamics_unpack(y, &s);
  vf_observables ob;
  int st = vf_geometry_observables(&s, c->grid.n, &ob);
  if (st) return st;
  /* the velocity information at this state */
  st = run_rhs(c, t, y, c->f0);
  if (st) return st;
  vf_history_row row = {t,
                        ob.half_length,
                        ob.central_radius,
                        ob.max_radius,
                        ob.e,
                        c->info.tension_midplane,
                        fabs(ob.area - c->area0) / c->area0,
                        fabs(ob.volume - c->volume0) / c->volume0,
                        c->info.max_normal_velocity,
                        dt,
                        s.n_harmonics,
                        so->method};
  return history ? history(hctx, &row) : VF_OK;
}

double vf_dynamics_tail(const vf_shape *s, double fraction) {
  const int N = s->n_harmonics;
  double top = 0.0, all = 0.0;
  const int first = (int)ceil((1.0 - fraction) * N);
  for (int j = 1; j <= N; ++j) {
    const double c = hypot(s->rho[j], s->z[j]);
    if (c > all) all = c;
    if (j >= first && j >= 1 && c > top) top = c;
  }
  return all > 0.0 ? top / all : 0.0;
}

/* The tail that decides whether N may be lowered: that of the top two fifths, measured
 * against the central radius R when R is below the largest coefficient (the tail itself
 * is relative to the largest one, which grows with the length).  Dropping harmonics
 * moves the curve by about the absolute tail, and a thin tube's area and volume feel that
 * relative to R: on the plain tail a thinning tube would lower N as it lengthens and lose
 * area and volume that the higher N keeps (docs/performance.md, the paper's run). */
static double lowering_tail(const vf_shape *s) {
  const double tail = vf_dynamics_tail(s, 0.4);
  double largest = 0.0;
  for (int j = 1; j <= s->n_harmonics; ++j) largest = fmax(largest, hypot(s->rho[j], s->z[j]));
  vf_observables ob;
  if (vf_geometry_observables(s, 0, &ob) != VF_OK || !(ob.central_radius > 0.0)) return tail;
  return ob.central_radius < largest ? tail * largest / ob.central_radius : tail;
}

/* New N from the tail rule, or the same N; -1 when the tail is above tail_tol
 * and N is already at its maximum, so that more resolution cannot be had. */
static int adapted_harmonics(const vf_shape *s, const vf_dynamics_options *o) {
  const int N = s->n_harmonics;
  if (!(o->tail_tol > 0.0)) return N;
  const int nmax = o->max_harmonics > 0 ? o->max_harmonics : VF_MAX_HARMONICS;
  const int nmin = o->min_harmonics > 0 ? o->min_harmonics : 8;
  if (vf_dynamics_tail(s, 0.2) > o->tail_tol) {
    if (N >= nmax) return -1;
    int n = N + (N + 3) / 4;
    return n > nmax ? nmax : n;
  }
  if (lowering_tail(s) < 0.01 * o->tail_tol && N > nmin) {
    int n = N - N / 5;
    return n < nmin ? nmin : n;
  }
  return N;
}

/* One vf_dynamics_run: the options as the run adapts them, its report, the current shape
 * and time, the output schedule, the stepper's statistics and cache, and the context and
 * state of the discrete model (one N) being integrated. */
typedef struct run_state {
  vf_dynamics_options opt;
  vf_dynamics_report rep;
  vf_shape current;
  double t, t_start, t_end, every;
  vf_history_fn history;
  void *hctx;
  vf_stepper_stats stats;
  /* F, the Jacobian and Radau's stage values carry over from one output interval to
   * the next (not across a change of N or a redone interval: a different y) */
  vf_stepper_cache cache;
  long steps, rejected, newton_failures, rhs, jac;
  run_ctx *c;
  vf_ode_system sys;
  double *y;
  /* The drift budget: area and volume may drift by half of drift_tol over the whole
   * run, in proportion to time.  An output interval that spends more than its share
   * is done again from the last output at a quarter more harmonics (and N is not
   * lowered below that for the rest of the run): the tail rule measures the shape's
   * coefficients, but the truncated tension series shows first in the conservation: a
   * thinning tube can keep its tail below tolerance while its drift grows by orders of
   * magnitude (docs/performance.md, the paper's run). */
  double budget;
  double *y_output; /* the state at the last output, its time and drift */
  double t_output, drift_output;
  int resized; /* the model ends: `current` is the shape of the next one */
} run_state;

/* The end of the next output interval; *output 0 for a checkpoint.  An output interval
 * longer than a sixteenth of the run (a run without every=) is cut into checkpoints of
 * that length, where the drift budget and the tail rule act as at an output but no
 * history row is written: otherwise the budget would be checked first at the end,
 * after the drift had stopped the run. */
static double next_target(const run_state *rs, int *output) {
  const double t = rs->t, t_end = rs->t_end, every = rs->every;
  double target = t_end;
  if (every > 0.0) {
    const double k = floor(t / every + 1e-9) + 1.0;
    target = fmin(t_end, k * every);
    /* an end that differs from a multiple of `every` by round-off (t_end from a
     * unit conversion) belongs to that output, not to an extra one */
    if (t_end - target <= 1e-9 * every) target = t_end;
  }
  *output = 1;
  const double piece = (t_end - rs->t_start) / 16.0;
  if (rs->budget > 0.0 && rs->opt.tail_tol > 0.0 && target - t > piece * (1.0 + 1e-9)) {
    target = t + piece;
    *output = 0;
  }
  return target;
}

static void add_stats(run_state *rs) {
  const vf_stepper_stats *stats = &rs->stats;
  rs->steps += stats->steps, rs->rejected += stats->rejected;
  rs->newton_failures += stats->newton_failures;
  rs->rhs += stats->rhs_evaluations, rs->jac += stats->jacobian_evaluations;
}

/* An accepted step between outputs outgrew N: N raised (1) to go on to the same output
 * in the next model, or (0) it cannot be after all, which the next output says. */
static int raise_between_outputs(run_state *rs) {
  vf_dynamics_unpack(rs->y, &rs->current);
  const int nn = adapted_harmonics(&rs->current, &rs->opt);
  vf_shape resampled = rs->current;
  if (nn > rs->current.n_harmonics && vf_shape_resample(&resampled, nn) == VF_OK) {
    rs->current = resampled;
    rs->rep.resolution_changes++;
    rs->resized = 1;
    return 1;
  }
  rs->c->can_raise = 0;
  return 0;
}

/* At an output or checkpoint whose drift (INFINITY after a drift stop) is measured: an
 * interval that overran the drift budget is done again from the last output at a
 * quarter more harmonics (rs->resized); else the output is the new reference.
 * VF_EDRIFT after a drift stop that cannot be redone. */
static int check_drift_budget(run_state *rs, int drift_stop, int nmax) {
  const run_ctx *c = rs->c;
  const double drift = drift_stop ? INFINITY : fmax(c->area_drift, c->volume_drift);
  if (drift - rs->drift_output > rs->budget * (rs->t - rs->t_output) &&
      rs->current.n_harmonics < nmax) {
    vf_dynamics_unpack(rs->y_output, &rs->current);
    int nn = rs->current.n_harmonics + (rs->current.n_harmonics + 3) / 4;
    if (nn > nmax) nn = nmax;
    vf_shape resampled = rs->current;
    if (vf_shape_resample(&resampled, nn) == VF_OK) {
      rs->current = resampled;
      rs->t = rs->t_output;
      if (rs->opt.min_harmonics < nn) rs->opt.min_harmonics = nn;
      rs->rep.resolution_changes++;
      rs->rep.drift_refinements++;
      rs->resized = 1;
      return VF_OK;
    }
  }
  if (drift_stop) return VF_EDRIFT;
  memcpy(rs->y_output, rs->y, (size_t)c->n * sizeof *rs->y);
  rs->t_output = rs->t;
  rs->drift_output = drift;
  return VF_OK;
}

/* The tail rule at an output: N raised or lowered (rs->resized), or VF_ERESOLUTION when
 * the shape needs more harmonics than allowed. */
static int adapt_at_output(run_state *rs) {
  run_ctx *c = rs->c;
  vf_dynamics_unpack(rs->y, &rs->current);
  const int nn = adapted_harmonics(&rs->current, &rs->opt);
  if (nn < 0) {
    /* The shape now needs more harmonics than allowed: the state at this
     * output still passed every check, so it is kept and the run stops
     * rather than go on unresolved. */
    memcpy(c->last_good, rs->y, (size_t)c->n * sizeof *rs->y);
    c->t_last_good = rs->t;
    snprintf(rs->rep.fault, sizeof rs->rep.fault,
             "the coefficient tail %.2g is above %.2g and N = %d cannot be raised (limit %d)",
             vf_dynamics_tail(&rs->current, 0.2), rs->opt.tail_tol, rs->current.n_harmonics,
             rs->opt.max_harmonics > 0 ? rs->opt.max_harmonics : VF_MAX_HARMONICS);
    return VF_ERESOLUTION;
  }
  /* raised at the end too (relax runs in chunks that each end there), lowered
   * only while the run goes on */
  if (nn > rs->current.n_harmonics || (nn < rs->current.n_harmonics && rs->t < rs->t_end)) {
    vf_shape resampled = rs->current;
    if (vf_shape_resample(&resampled, nn) == VF_OK) {
      rs->current = resampled; /* y keeps the old layout until the context is rebuilt */
      rs->rep.resolution_changes++;
      rs->resized = 1;
    }
  }
  return VF_OK;
}

/* The output intervals of one discrete model, until the run ends, fails or the model
 * changes (rs->resized). */
static int run_intervals(run_state *rs) {
  run_ctx *c = rs->c;
  while (rs->t < rs->t_end) {
    int output;
    const double target = next_target(rs, &output);
    int st = vf_stepper_integrate_cached(&rs->sys, &rs->opt.stepper, &rs->t, target, rs->y,
                                         &rs->stats, &rs->cache);
    add_stats(rs);
    if (st == RUN_NEEDS_HARMONICS && rs->t >= target) {
      /* the step that outgrew N landed on the output time: output that state first
       * (below, where N is then raised), or the output would be skipped */
      st = VF_OK;
    } else if (st == RUN_NEEDS_HARMONICS) {
      /* an accepted step between outputs: raise N and go on to the same output */
      if (raise_between_outputs(rs)) return VF_OK;
      continue;
    }
    const int nmax = rs->opt.max_harmonics > 0 ? rs->opt.max_harmonics : VF_MAX_HARMONICS;
    /* a step whose drift passed drift_tol itself (a tube that thins fast within one
     * interval) overran the budget too: the interval is done again while N can rise */
    const int drift_stop = st == VF_EDRIFT && rs->budget > 0.0 && rs->opt.tail_tol > 0.0 &&
                           rs->current.n_harmonics < nmax;
    if (drift_stop) st = VF_OK;
    if (st) return st;
    if (rs->budget > 0.0 && rs->opt.tail_tol > 0.0 &&
        (drift_stop || measure_drift(c, rs->y) == VF_OK)) {
      st = check_drift_budget(rs, drift_stop, nmax);
      if (st || rs->resized) return st;
    }
    if (output) {
      rs->rep.outputs++;
      st = emit_history(c, rs->y, rs->t, &rs->opt.stepper, rs->stats.h_last, rs->history, rs->hctx);
      if (st) return st;
      rs->rep.max_normal_velocity = c->info.max_normal_velocity; /* of this output's state */
    }
    st = adapt_at_output(rs);
    if (st || rs->resized) return st;
  }
  return VF_OK;
}

/* After a failure: the last state that passed every check, and the fault in words. */
static void keep_last_good(run_state *rs, int st) {
  const run_ctx *c = rs->c;
  memcpy(rs->y, c->last_good, (size_t)c->n * sizeof *rs->y);
  rs->t = c->t_last_good;
  if (st == VF_EBADSHAPE && !rs->rep.fault[0]) {
    if (c->meridian.fault != VF_MERIDIAN_OK)
      vf_meridian_describe(&c->meridian, rs->rep.fault, sizeof rs->rep.fault);
    else
      snprintf(rs->rep.fault, sizeof rs->rep.fault,
               "the meridian reached the axis or stopped being a regular curve");
  }
}

/* One discrete model from rs->current: its context (in *c, kept for the caller to
 * free), the intervals, and the last good state after a failure.  *done: the run ends
 * here (rs->current is then its final shape). */
static int run_model(run_state *rs, run_ctx *c, vf_velocity_fn velocity, void *vctx, double rate,
                     int *done) {
  *done = 1;
  /* (Re)build the context for the current N; the reference A, V stay fixed. */
  int st = ctx_init(c, velocity, vctx, &rs->current, rate, &rs->opt);
  if (st) return st;
  rs->opt.reference_area = c->area0;
  rs->opt.reference_volume = c->volume0;
  free(rs->y);
  rs->y = malloc((size_t)c->n * sizeof *rs->y);
  if (!rs->y) return VF_ENOMEM;
  vf_dynamics_pack(&rs->current, rs->y);
  memcpy(c->last_good, rs->y, (size_t)c->n * sizeof *rs->y);
  c->t_last_good = rs->t;
  rs->c = c;
  rs->sys = (vf_ode_system){c->n, run_rhs, run_jacobian, run_observer, c};
  rs->resized = 0;
  rs->y_output = malloc((size_t)c->n * sizeof *rs->y_output);
  if (!rs->y_output) return VF_ENOMEM;
  memcpy(rs->y_output, rs->y, (size_t)c->n * sizeof *rs->y);
  rs->t_output = rs->t;
  rs->drift_output = 0.0;
  if (measure_drift(c, rs->y) == VF_OK) rs->drift_output = fmax(c->area_drift, c->volume_drift);
  const double t_end = rs->t_end, t_start = rs->t_start;
  rs->budget = rs->opt.drift_budget > 0.0 ? rs->opt.drift_budget
               : t_end > t_start          ? 0.5 * c->drift_tol / (t_end - t_start)
                                          : 0.0;
  st = run_intervals(rs);
  free(rs->y_output);
  rs->y_output = NULL;
  if (st) keep_last_good(rs, st);
  if (!rs->resized || st) {
    vf_dynamics_unpack(rs->y, &rs->current);
    return st;
  }
  *done = 0;
  return VF_OK;
}

int vf_dynamics_run(vf_velocity_fn velocity, void *vctx, vf_shape *shape, double rate, double *t,
                    double t_end, double every, const vf_dynamics_options *o, vf_history_fn history,
                    void *hctx, vf_dynamics_report *report) {
  if (!velocity || !shape || !t || !o || !isfinite(rate) || !isfinite(t_end) || t_end < *t ||
      !(every >= 0.0))
    return VF_EINVAL;
  run_state rs;
  memset(&rs, 0, sizeof rs);
  rs.opt = *o;
  rs.current = *shape;
  rs.t = rs.t_start = *t;
  rs.t_end = t_end;
  rs.every = every;
  rs.history = history;
  rs.hctx = hctx;
  int st = VF_OK;
  run_ctx c;
  int have_ctx = 0;
  while (1) {
    int done;
    st = run_model(&rs, &c, velocity, vctx, rate, &done);
    have_ctx = 1;
    if (done) break;
    if (rs.opt.regauge) (void)rs.opt.regauge(rs.opt.regauge_ctx, &rs.current);
    measure_drift(&c, rs.y);
    ctx_free(&c);
    have_ctx = 0;
  }
  if (have_ctx) {
    if (rs.y && c.f0) {
      measure_drift(&c, rs.y);
      rs.rep.area_drift = c.area_drift;
      rs.rep.volume_drift = c.volume_drift;
      /* max |v.n| is that of the last output: a context rebuilt at the end for a
       * new N (the same shape, exactly resampled) has not evaluated the velocity */
    }
    ctx_free(&c);
  }
  vf_stepper_cache_free(&rs.cache);
  rs.rep.stats = rs.stats;
  rs.rep.stats.steps = rs.steps, rs.rep.stats.rejected = rs.rejected;
  rs.rep.stats.newton_failures = rs.newton_failures;
  rs.rep.stats.rhs_evaluations = rs.rhs, rs.rep.stats.jacobian_evaluations = rs.jac;
  if (rs.y) {
    *shape = rs.current;
    *t = rs.t;
  }
  free(rs.y);
  if (report) *report = rs.rep;
  return st;
}

/* Whether the rates of change `coarse` of a shape agree with those of the same shape
 * at a finer resolution (`finer`, its zero padding) to a quarter of their size, in the
 * harmonics both have: the truncation error of the velocity is then well below the
 * velocity.  A failed evaluation counts as unresolved. */
static int rates_resolved(vf_velocity_fn velocity, void *vctx, const vf_shape *finer, double rate,
                          const vf_shape *coarse) {
  vf_shape r = *finer;
  vf_flow_info info;
  if (velocity(vctx, finer, rate, &r, &info)) return 0;
  double size = 0.0, diff = 0.0;
  for (int j = 0; j <= coarse->n_harmonics; ++j) {
    size = fmax(size, fmax(fabs(coarse->rho[j]), fabs(coarse->z[j])));
    diff = fmax(diff, fmax(fabs(coarse->rho[j] - r.rho[j]), fabs(coarse->z[j] - r.z[j])));
  }
  return diff <= 0.25 * size;
}

/* time units over which a relaxation may spend the rest of its drift budget */
#define RELAX_DRIFT_HORIZON 20.0

int vf_dynamics_relax(vf_velocity_fn velocity, void *vctx, vf_shape *shape, double rate, double *t,
                      double vn_tol, double t_max, double check_every, const vf_dynamics_options *o,
                      vf_history_fn history, void *hctx, vf_dynamics_report *report) {
  if (!(vn_tol > 0.0) || !(check_every > 0.0) || !t || !(t_max >= *t)) return VF_EINVAL;
  vf_dynamics_options opt = *o;
  vf_dynamics_report rep;
  memset(&rep, 0, sizeof rep);
  /* drift is measured against the state at the start of the relaxation */
  if (opt.reference_area <= 0.0 || opt.reference_volume <= 0.0) {
    vf_observables ob;
    int st = vf_geometry_observables(shape, 0, &ob);
    if (st) return st;
    if (opt.reference_area <= 0.0) opt.reference_area = ob.area;
    if (opt.reference_volume <= 0.0) opt.reference_volume = ob.volume;
  }
  int st = VF_OK;
  double vn_last = INFINITY, vn_tried = INFINITY;
  const int nmax = opt.max_harmonics > 0 ? opt.max_harmonics : VF_MAX_HARMONICS;
  while (1) {
    vf_shape ds = *shape;
    vf_flow_info info;
    st = velocity(vctx, shape, rate, &ds, &info);
    if (st) break;
    rep.max_normal_velocity = info.max_normal_velocity;
    if (info.max_normal_velocity <= vn_tol) break;
    /* A slow approach (a soft mode near a fold relaxes over hundreds of time units):
     * the state it approaches solved for directly, tried again only once max |v.n|
     * has halved since the last try */
    const double vn = info.max_normal_velocity;
    if (opt.finish && vn_last < INFINITY && vn > 0.9 * vn_last && vn < vn_last &&
        vn < 0.5 * vn_tried) {
      vn_tried = vn;
      const double decay = log(vn_last / vn) / check_every;
      vf_shape trial = *shape;
      double vn_f = INFINITY;
      vf_observables now, then;
      if (opt.finish(opt.finish_ctx, &trial, rate, &vn_f) == VF_OK && vn_f <= vn_tol &&
          vf_geometry_observables(shape, 0, &now) == VF_OK &&
          vf_geometry_observables(&trial, 0, &then) == VF_OK &&
          fabs(then.half_length - now.half_length) <=
              10.0 * vn / decay + opt.tail_tol * now.half_length) {
        *shape = trial;
        rep.finished = 1;
        rep.finish_t = *t;
        rep.finish_decay = decay;
        rep.max_normal_velocity = vn_f;
        rep.area_drift = fabs(then.area - opt.reference_area) / opt.reference_area;
        rep.volume_drift = fabs(then.volume - opt.reference_volume) / opt.reference_volume;
        break;
      }
    }
    /* A max |v.n| that no longer falls (by 3 % an interval: a growth rate above -0.06 at
     * check_every = 0.5) is either a slow mode (near a fold) or the floor of the truncated
     * series: the shape's tail can be below tail_tol while the velocity is not resolved (a
     * spheroid in a strongly graded gauge).  The two are told apart by the velocity itself:
     * the same shape at 1.5 N (zero padding is exact) gives the same rates of change where
     * they are resolved, and N is raised by half only where they are not. */
    if (opt.tail_tol > 0.0 && info.max_normal_velocity > 0.97 * vn_last &&
        shape->n_harmonics < nmax) {
      int n2 = shape->n_harmonics + (shape->n_harmonics + 1) / 2;
      if (n2 > nmax) n2 = nmax;
      vf_shape finer = *shape;
      if (vf_shape_resample(&finer, n2) == VF_OK &&
          !rates_resolved(velocity, vctx, &finer, rate, &ds)) {
        *shape = finer;
        if (opt.min_harmonics < n2) opt.min_harmonics = n2;
        rep.resolution_changes++;
        rep.floor_raises++;
        vn_last = INFINITY;
        continue;
      }
    }
    vn_last = info.max_normal_velocity;
    if (*t >= t_max) {
      st = VF_ENOCONV;
      break;
    }
    /* The drift budget of the chunks: a relaxation has no end time to spread half of
     * drift_tol over, so each chunk may spend the rest of that half at the rate that would
     * use it up in RELAX_DRIFT_HORIZON time units; the drift then stays below half of
     * drift_tol however long the relaxation runs, and N rises as the budget shrinks. */
    const double spent = fmax(rep.area_drift, rep.volume_drift);
    const double tol = opt.drift_tol > 0.0 ? opt.drift_tol : 1e-7;
    opt.drift_budget = fmax(0.5 * tol - spent, 0.02 * tol) / RELAX_DRIFT_HORIZON;
    vf_dynamics_report r;
    st = vf_dynamics_run(velocity, vctx, shape, rate, t, fmin(*t + check_every, t_max), 0.0, &opt,
                         history, hctx, &r);
    rep.stats.steps += r.stats.steps;
    rep.stats.rejected += r.stats.rejected;
    rep.stats.newton_failures += r.stats.newton_failures;
    rep.stats.rhs_evaluations += r.stats.rhs_evaluations;
    rep.stats.jacobian_evaluations += r.stats.jacobian_evaluations;
    rep.area_drift = r.area_drift;
    rep.volume_drift = r.volume_drift;
    rep.outputs += r.outputs;
    rep.resolution_changes += r.resolution_changes;
    rep.drift_refinements += r.drift_refinements;
    memcpy(rep.fault, r.fault, sizeof rep.fault);
    if (st) break;
  }
  if (report) *report = rep;
  return st;
}
