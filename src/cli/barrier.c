/* vesiflow workbench: energy barriers in extensional flow (barrier, table path), on
 * pulling.h.
 *
 * `barrier` continues from the stationary state at the scene's rate in the
 * length held by the pulling force until the force returns to zero (the
 * saddle, the unstable stationary state) and prints the reversible work
 * between the two, F_eff = F_kappa + F_eta, the effective free energy of the paper (section 2.2)
 * in kappa and, with `set kT K` (K = kappa/(k_B T)), in k_B T.  With `set model
 * slender` the same numbers come from the closed forms of the slender model
 * (paper section 2.1).  `barrier asym` holds the asymmetry s instead (pulling.h,
 * paper appendix C): the escape through an asymmetric saddle.  The last path
 * is kept for `table path`. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "barrier.h"

#include "args.h"
#include "diagnostics.h"
#include "physics.h"
#include "physics_commands.h"
#include "scene.h"
#include "session.h"

/* The default limit of a path's pole half-length, in units of the stable state's: the
 * saddles of the metastable range lie far out (v = 0.4 at 0.9 rate_c: 4.6 L_stable), and
 * with the local profile a long tube costs little more than a short one. */
#define BARRIER_LENGTH_FACTOR 10.0

#define PATH_ROWS_MAX 100000
#define SLENDER_ROWS 201

typedef struct path_row {
  double s, L, F, work, e, R, Rmax; /* internal units (s: the asymmetry, asymmetric paths) */
} path_row;

/* A path as `table path` prints it. */
typedef struct path_store {
  path_row *rows;
  int n_rows;
  int asymmetric; /* the rows are of an asymmetric path */
} path_store;

struct vf_barrier_state {
  vf_flow flow;
  path_store path; /* the last one */
};

static struct vf_barrier_state *state(vf_session *s) {
  if (!s->barrier) {
    if (session_on_free(s, barrier_free) != 0) return NULL;
    struct vf_barrier_state *b = calloc(1, sizeof *b);
    if (!b) return NULL;
    vf_flow_alloc(&b->flow, 0);
    s->barrier = b;
  }
  return s->barrier;
}

void barrier_free(vf_session *s) {
  struct vf_barrier_state *b = s->barrier;
  if (!b) return;
  vf_flow_free(&b->flow);
  free(b->path.rows);
  free(b);
  s->barrier = NULL;
}

static void print_value(vf_session *s, const char *name, double x) {
  char nb[32];
  fprintf(s->out, "%s = %s\n", name, fmt_num(s->scene.digits, x, nb));
}

static void print_barrier(vf_session *s, const vf_scene *scene, double barrier, double error) {
  print_value(s, "barrier", barrier);
  print_value(s, "barrier_error", error);
  if (scene->kappa_kT > 0.0) print_value(s, "barrier_kT", barrier * scene->kappa_kT);
}

/* One barrier: what the single command prints and a sweep tabulates. */
typedef struct barrier_out {
  int found;             /* a saddle was found */
  int no_state;          /* no stationary state at this rate (above the fold) */
  double barrier, error; /* kappa; error = quadrature + resolution */
  double quadrature_error, resolution_error;
  int resolution_measured;
  double Ls, Lu, rate_c; /* internal units (rate_c: slender model only) */
  double Lmax_reached, wmax;
  int reason, points, harmonics, harmonics_last, nodes, from_saddle;
  int led_in;       /* the start was carried along its branch from another rate first */
  int neck_moves;   /* set neck auto: times the neck was placed again along the path */
  double neck_last; /* and its position in tau at the end */
  int local_gauge;  /* the gauge ended in the local profile of the path's shape */
  double tail, ds_max, k, log_factor;
  int unstable;                          /* asymmetric: dF_s/ds < 0 at s = 0 */
  double s_saddle, s_reached, stiffness; /* asymmetric */
} barrier_out;

/* The slender model's barrier from the reference shape's L0, R0, E0 (pulling.h).
 * VF_EDOMAIN with out->no_state above rate_c. */
static int slender_compute(vf_session *s, const vf_scene *scene, double rate, int keep_path,
                           barrier_out *out) {
  struct vf_barrier_state *b = state(s);
  if (!b) return VF_ENOMEM;
  memset(out, 0, sizeof *out);
  vf_observables ref;
  int st = vf_geometry_observables(&scene->reference, 0, &ref);
  if (st) return st;
  vf_slender_model m;
  st = vf_slender_init(&m, ref.area, ref.volume, ref.half_length, ref.central_radius, ref.energy);
  if (st) return st;
  out->k = m.stiffness;
  out->log_factor = m.log_factor;
  st = vf_slender_barrier(&m, rate, &out->barrier, &out->Ls, &out->Lu, &out->rate_c);
  if (st == VF_EDOMAIN && rate > 0.0) out->no_state = 1;
  if (st) return st;
  out->found = 1;
  if (!keep_path) return VF_OK;
  path_row *rows = realloc(b->path.rows, SLENDER_ROWS * sizeof *rows);
  if (!rows) return VF_ENOMEM;
  b->path.rows = rows;
  b->path.n_rows = 0;
  b->path.asymmetric = 0;
  const double Ls = out->Ls, L1 = Ls + 1.2 * (out->Lu - Ls);
  for (int i = 0; i < SLENDER_ROWS; ++i) {
    const double L = Ls + (L1 - Ls) * i / (SLENDER_ROWS - 1);
    double F, W;
    vf_slender_eval(&m, rate, L, &F, &W);
    const double E = m.energy0 + m.stiffness * (L - m.length0) * (L - m.length0);
    path_row *r = &b->path.rows[b->path.n_rows++];
    r->s = 0.0;
    r->L = L;
    r->F = F;
    r->work = W;
    r->e = E / (8.0 * M_PI);
    r->R = m.tube_area / (4.0 * M_PI * L);
    r->Rmax = cbrt(3.0 * m.volume / (4.0 * M_PI));
  }
  return VF_OK;
}

/* At each path point: a line of progress (not with -q). */
typedef struct path_progress_ctx {
  vf_session *s;
  double u; /* length unit */
  int asymmetric;
  int print;   /* 0: no lines, 1: lines, 2: lines that name the rate (a sweep's paths side by
                  side) */
  double rate; /* internal units */
} path_progress_ctx;

static int path_progress(void *ctx, const vf_pull_point *pt) {
  const path_progress_ctx *c = ctx;
  if (!c->print || c->s->quiet) return VF_OK;
  char b0[48] = "", b1[32], b2[32], b3[32];
  if (c->print == 2) {
    char nr[32];
    snprintf(b0, sizeof b0, "rate=%s ",
             fmt_num(c->s->scene.digits, c->rate * c->u * c->u * c->u, nr));
  }
  /* one call per line: the lines of two paths side by side do not mix within a line */
  if (c->asymmetric)
    fprintf(c->s->out, "path %ss=%s F_s=%s F_eff=%s N=%d\n", b0,
            fmt_num(c->s->scene.digits, pt->weighted_length, b1),
            fmt_num(c->s->scene.digits, pt->force_applied, b2),
            fmt_num(c->s->scene.digits, pt->work, b3), pt->harmonics);
  else
    fprintf(c->s->out, "path %sL=%s F=%s F_eff=%s N=%d\n", b0,
            fmt_num(c->s->scene.digits, pt->length / c->u, b1),
            fmt_num(c->s->scene.digits, pt->force_applied * c->u, b2),
            fmt_num(c->s->scene.digits, pt->work, b3), pt->harmonics);
  fflush(c->s->out);
  return VF_OK;
}

/* A pulling path raises N by the tail rule up to nmax: the arrays of the largest N must
 * fit before the path starts (memory.h). */
static int path_memory_check(vf_session *s, const vf_scene *scene, int symmetric) {
  const int n0 = scene->shape.n_harmonics;
  const int big = scene->max_harmonics > n0 ? scene->max_harmonics : n0;
  char what[96];
  snprintf(what, sizeof what, "N=%d (%s, %s subspace)", big, big > n0 ? "nmax" : "the shape's",
           symmetric ? "symmetric" : "general");
  return physics_memory_check_bytes(s, vf_memory_estimate(big, symmetric), what,
                                    big > n0 ? "lower nmax (set nmax) or raise the limit"
                                             : "lower N (resample) or raise the limit");
}

/* The flow and the path options of a pulling path from the scene (barrier, pull): the
 * scene's gauge, the bending force on, the profile (z/l)^power; Ctrl-C, N following the
 * path by the tail rule up to nmax, the neck followed with `set neck auto`, and the
 * reference's area and volume held. */
static void pulling_setup(vf_flow *flow, vf_pulling_options *o, const vf_scene *scene, int power) {
  flow->gauge = scene->gauge;
  flow->bending = 1.0;
  flow->pull_power = power;
  flow->pull_force = 0.0;
  vf_pulling_options_default(o);
  o->newton.cancel = (volatile int *)&vf_interrupted;
  o->continuation.newton = o->newton;
  o->continuation.max_points = 2000;
  o->refine_tail = scene_tail_tolerance(scene);
  o->max_harmonics = scene->max_harmonics;
  o->follow_neck = scene->gauge_neck_auto;
  o->follow_local = scene->gauge_auto;
  vf_observables ref;
  if (vf_geometry_observables(&scene->reference, 0, &ref) == VF_OK) {
    o->area = ref.area;
    o->volume = ref.volume;
  }
}

/* One rate of a sweep (or the one of the single barrier): its result. */
typedef struct sweep_slot {
  int st;
  barrier_out r;
  int done;
} sweep_slot;

/* What the callbacks of a barrier computation (vf_barrier_sweep, barrier.h) need: the
 * rates' results, the path of the last rate that has one (table path), and a sweep's
 * rows printed in the order of the rates as they are done. */
typedef struct barrier_call {
  vf_session *s;
  const vf_scene *scene;
  const double *rate;
  int n, power; /* an odd power: the asymmetric escape */
  double u;     /* length unit of the progress lines */
  double ds_max;
  int rows; /* a sweep: print the rows */
  sweep_slot *slot;
  int printed;
  path_store last;
  int last_index;
  vf_shape stationary; /* the last rate's stationary state (the single barrier's) */
} barrier_call;

static void sweep_print(barrier_call *c);

static int call_start(void *ctx, vf_flow *flow, double rate, vf_shape *shape) {
  (void)ctx;
  *shape = gauge_start(flow, shape, rate); /* e.g. after set neck */
  return VF_OK;
}

/* The lead-in (vf_barrier_sweep): the branch is the symmetric one, also for the
 * asymmetric escape, which starts from its state in the general space
 * (physics_branch_to).  The shape is past a fold, where the stable and unstable
 * branches meet and Newton's basin is narrow, or a state at a rate far from this one
 * (the equilibrium, for `barrier asym rate=X` near the asymmetry's threshold). */
static int call_lead_in(void *ctx, vf_flow *flow, vf_shape *shape, double from, double to) {
  const barrier_call *c = ctx;
  return physics_branch_to(c->scene, flow, shape, from, to);
}

static int call_progress(void *ctx, int index, double rate, int side_by_side,
                         const vf_pull_point *pt) {
  (void)index;
  const barrier_call *c = ctx;
  path_progress_ctx pc = {c->s, c->u, c->power % 2, side_by_side ? 2 : 1, rate};
  return path_progress(&pc, pt);
}

/* A rate done: its row of numbers, its path kept when it is the last rate's so far. */
static int call_result(void *ctx, const vf_barrier_sweep_rate *rr) {
  barrier_call *c = ctx;
  sweep_slot *sl = &c->slot[rr->index];
  barrier_out *out = &sl->r;
  memset(out, 0, sizeof *out);
  out->led_in = rr->led_in;
  sl->st = rr->status;
  sl->done = 1;
  if (!rr->status) {
    const vf_pulling_path *path = rr->path;
    const vf_barrier_result *res = rr->result;
    const int asym = c->power % 2;
    if (rr->index > c->last_index) {
      path_store *ps = &c->last;
      path_row *rows =
          realloc(ps->rows, (size_t)(path->count > 0 ? path->count : 1) * sizeof *rows);
      if (!rows) return VF_ENOMEM;
      ps->rows = rows;
      ps->n_rows = 0;
      ps->asymmetric = asym;
      for (int k = 0; k < path->count; ++k) { /* in increasing L from the stable side */
        const vf_pull_point *p = &path->points[res->started_at_saddle ? path->count - 1 - k : k];
        path_row *r = &ps->rows[ps->n_rows++];
        r->s = asym ? p->weighted_length : 0.0;
        r->L = p->length;
        r->F = p->force_applied;
        r->work = res->started_at_saddle ? p->work + res->barrier : p->work; /* 0 at L_stable */
        r->e = p->e;
        r->R = p->central_radius;
        r->Rmax = p->max_radius;
      }
      c->last_index = rr->index;
      c->stationary = *rr->stationary;
    }
    out->found = res->found;
    out->from_saddle = res->started_at_saddle;
    out->barrier = res->barrier;
    out->quadrature_error = res->barrier_error;
    out->resolution_error = res->resolution_error;
    out->resolution_measured = res->resolution_measured;
    out->error = res->barrier_error + res->resolution_error;
    out->Ls = res->length_stable;
    out->Lu = res->length_saddle;
    out->Lmax_reached = path->count ? path->points[path->count - 1].length : rr->start_length;
    out->wmax = res->barrier;
    out->reason = path->reason;
    out->points = path->count;
    /* the stable state's N (the saddle's when a path down from it did not get there) */
    out->harmonics =
        res->stable.n_harmonics > 0 ? res->stable.n_harmonics : res->saddle.n_harmonics;
    out->harmonics_last = path->last_shape.n_harmonics;
    out->neck_moves = path->neck_moves;
    out->neck_last = rr->flow->gauge.neck_position;
    out->local_gauge = rr->flow->gauge.n_modes > 0;
    out->nodes = vf_flow_nodes(rr->flow, out->harmonics);
    out->tail = vf_dynamics_tail(&path->last_shape, 0.2);
    out->ds_max = c->ds_max;
    out->Lmax_reached = out->found ? out->Lu : out->Lmax_reached;
    out->unstable = res->unstable_start;
    out->stiffness = res->stiffness;
    out->s_saddle = res->weighted_saddle;
    out->s_reached = path->count ? path->points[path->count - 1].weighted_length : 0.0;
  }
  if (c->rows) sweep_print(c);
  return VF_OK;
}

/* The full model's barriers at rate[0..n-1] (n = 1: the single barrier) from `*shape`,
 * a stationary state at *shape_rate (NAN: not known), into slot[]; with `rows`, a
 * sweep's rows are printed as they are done.  The path of the last rate that has one
 * becomes table path's.  The library's status (VF_ECANCELLED when interrupted; then
 * `*shape` is as it was, else the last rate's stable state; barrier.h);
 * `stationary` (may be NULL): the last rate's stationary state reached, on success. */
static int full_compute(vf_session *s, const vf_scene *scene, double u, const double *rate, int n,
                        double Lmax, int power, double ds, double smax, sweep_slot *slot, int rows,
                        vf_shape *shape, double *shape_rate, vf_shape *stationary) {
  struct vf_barrier_state *b = state(s);
  if (!b) return VF_ENOMEM;
  vf_barrier_sweep_options o;
  vf_barrier_sweep_options_default(&o);
  pulling_setup(&b->flow, &o.pulling, scene, power);
  if (ds > 0.0) {
    o.pulling.continuation.ds_max = ds;
    o.pulling.continuation.ds = fmin(o.pulling.continuation.ds, ds);
  }
  /* the work's rule at the tolerance (within [1e-10, 1e-6]) */
  o.pulling.work_tol = fmin(1e-6, fmax(1e-10, scene->tol));
  o.pulling.pole_length_max = Lmax > 0.0 ? Lmax : 0.0;
  o.pulling.length_max = power % 2 ? smax : 1e300; /* the limit is on the pole half-length */
  o.length_factor = BARRIER_LENGTH_FACTOR;
  o.cancel = (volatile int *)&vf_interrupted;
  barrier_call c = {s,    scene, rate,         n,  power, u, o.pulling.continuation.ds_max, rows,
                    slot, 0,     {NULL, 0, 0}, -1, {0}};
  o.start = call_start;
  o.lead_in = call_lead_in;
  o.progress = call_progress;
  o.result = call_result;
  o.ctx = &c;
  const int st = vf_barrier_sweep(&b->flow, shape, shape_rate, rate, n, &o);
  if (c.last_index >= 0) {
    free(b->path.rows);
    b->path = c.last;
    if (stationary && !st && c.last_index == n - 1) *stationary = c.stationary;
  } else {
    free(c.last.rows);
  }
  return st;
}

static const char *stop_reason(int reason) {
  return reason == 0
             ? "the force's return to zero (a stationary state: the saddle or the stable state)"
         : reason == 1 ? "the length limit"
         : reason == 3 ? "a collapse of the continuation step"
         : reason == 5 ? "a fold of the path in the length"
         : reason == 6 ? "the resolution (coefficient tail above 1e-3)"
         : reason == 7 ? "a stall of the length at growing force (no longer shape at this N)"
                       : "the point limit";
}

/* Why an asymmetric path stopped (its coordinate is s, not the length). */
static const char *asymmetric_stop_reason(int reason) {
  return reason == 1   ? "the asymmetry limit smax"
         : reason == 5 ? "a fold of the path in s (s turns back before F_s returns to zero)"
                       : stop_reason(reason);
}

/* What `barrier asym` prints (r from full_compute with an odd power). */
static int print_asymmetric(vf_session *s, const vf_scene *scene, const barrier_out *r, double u,
                            double smax) {
  char nb[32], nc[32];
  if (r->unstable) {
    fprintf(s->out,
            "barrier: the symmetric stationary state is unstable to the asymmetric perturbation "
            "at this rate (dF_s/ds = %s < 0 at s = 0): no barrier\n",
            fmt_num(scene->digits, r->stiffness, nb));
    print_value(s, "L_stable", r->Ls / u);
    print_value(s, "stiffness", r->stiffness);
    return CMD_OK;
  }
  if (!r->found) {
    fprintf(s->out,
            "barrier: the force F_s did not return to zero up to s = %s (stopped by %s, limit "
            "s = %s): no asymmetric saddle found on this path at this rate\n",
            fmt_num(scene->digits, r->s_reached, nb), asymmetric_stop_reason(r->reason),
            fmt_num(scene->digits, smax, nc));
    print_value(s, "L_stable", r->Ls / u);
    print_value(s, "stiffness", r->stiffness);
    print_value(s, "F_eff_max", r->wmax);
    return CMD_OK;
  }
  print_barrier(s, scene, r->barrier, r->error);
  print_value(s, "s_saddle", r->s_saddle);
  print_value(s, "L_stable", r->Ls / u);
  print_value(s, "L_saddle", r->Lu / u);
  print_value(s, "stiffness", r->stiffness);
  return CMD_OK;
}

static int one_barrier(vf_session *s, vf_scene *scene, double rate, double u, double Lmax,
                       int power, double ds, double smax) {
  barrier_out r;
  char nb[32], nc[32];
  if (scene->model == 1) {
    int st = slender_compute(s, scene, rate, 1, &r);
    if (st == VF_EDOMAIN && r.no_state)
      return cli_error(s,
                       "slender model has no stationary state at rate %s: above its critical "
                       "rate %s",
                       fmt_num(scene->digits, rate * u * u * u, nb),
                       fmt_num(scene->digits, r.rate_c * u * u * u, nc));
    if (st == VF_EDOMAIN)
      return cli_error(s, "slender model: the vesicle has no excess area over a sphere");
    if (st) return cli_numeric(s, st, "slender model");
    fprintf(s->out,
            "barrier: slender model (paper 2.1): k = 8 pi^2 kappa/S_tube = %s, Lambda = "
            "ln(2 L0/R0) = %.6g, closed form\n",
            fmt_num(scene->digits, r.k * u, nb), r.log_factor);
    print_barrier(s, scene, r.barrier, 0.0);
    print_value(s, "L_stable", r.Ls / u);
    print_value(s, "L_saddle", r.Lu / u);
    print_value(s, "rate_c", r.rate_c * u * u * u);
    return CMD_OK;
  }
  if (!scene->shape.symmetric)
    return cli_error(s, "needs an up-down symmetric shape (set symmetry on)");
  vf_shape shape = scene->shape, stationary;
  double shape_rate = scene->rate;
  sweep_slot slot;
  memset(&slot, 0, sizeof slot);
  int st = full_compute(s, scene, u, &rate, 1, Lmax, power, ds, smax, &slot, 0, &shape, &shape_rate,
                        &stationary);
  if (!st) st = slot.st;
  r = slot.r;
  if (st == VF_ECANCELLED) return cli_numeric(s, st, "barrier interrupted; shape kept");
  if (st)
    return cli_numeric(s, st, "the stationary state or the path could not be computed; shape kept");
  scene->shape = stationary;
  char nr[32] = "";
  if (r.harmonics_last != r.harmonics)
    snprintf(nr, sizeof nr, " (N=%d at the end)", r.harmonics_last);
  if (power % 2)
    fprintf(s->out,
            "barrier: asymmetric escape (paper appendix C), s = <((z - z_c)/l)^%d> over the "
            "volume, l = L_stable; general space, N=%d%s, %d nodes, %d path points (ds_max %g), "
            "coefficient tail %.1e at the last point\n",
            power, r.harmonics, nr, r.nodes, r.points, r.ds_max, r.tail);
  else
    fprintf(s->out,
            "barrier: N=%d%s, %d nodes, profile (z/l)^%d, %d path points (ds_max %g), coefficient "
            "tail %.1e at the last point\n",
            r.harmonics, nr, r.nodes, power, r.points, r.ds_max, r.tail);
  if (r.led_in) {
    char n1[32], n2[32];
    fprintf(s->out,
            "barrier: Newton from the shape (a state at rate %s) found no stationary state at "
            "rate %s; its branch was followed there first\n",
            fmt_num(scene->digits, scene->rate * u * u * u, n1),
            fmt_num(scene->digits, rate * u * u * u, n2));
  }
  if (r.neck_moves > 0 && r.local_gauge)
    fprintf(s->out,
            "barrier: the gauge took the local profile of the shape %d times along the path\n",
            r.neck_moves);
  else if (r.neck_moves > 0)
    fprintf(
        s->out,
        "barrier: the gauge's neck placed again %d times along the path, tau = %.6g at the end\n",
        r.neck_moves, r.neck_last);
  {
    char nq[32], nr2[32];
    if (r.resolution_measured)
      fprintf(s->out,
              "barrier: error = quadrature %s + resolution %s (the integrand solved again where "
              "N was raised, over each stretch by the coefficient tail)\n",
              fmt_num(scene->digits, r.quadrature_error, nq),
              fmt_num(scene->digits, r.resolution_error, nr2));
    else
      fprintf(s->out,
              "barrier: error = quadrature %s; the resolution's not measured (N not raised "
              "along the path, and at the cap nmax at its end)\n",
              fmt_num(scene->digits, r.quadrature_error, nq));
  }
  if (r.tail > 1e-4)
    fprintf(s->out,
            "barrier: warning: the shapes along the path are under-resolved at N=%d (tail "
            "above 1e-4); the numbers below are not converged\n",
            r.harmonics_last);
  if (power % 2) return print_asymmetric(s, scene, &r, u, smax);
  if (r.from_saddle)
    fprintf(s->out, "barrier: the stationary state reached is the saddle (negative stiffness "
                    "dF/dL); the path ran down in L to the stable state\n");
  if (!r.found) {
    fprintf(s->out,
            "barrier: the pulling force did not return to zero up to L = %s (stopped by %s, "
            "limit L = %s): no saddle found on this path at this rate\n",
            fmt_num(scene->digits, r.Lmax_reached / u, nb), stop_reason(r.reason),
            fmt_num(scene->digits, (Lmax > 0.0 ? Lmax : BARRIER_LENGTH_FACTOR * r.Ls) / u, nc));
    print_value(s, "L_stable", r.Ls / u);
    print_value(s, "F_eff_max", r.wmax);
    return CMD_OK;
  }
  print_barrier(s, scene, r.barrier, r.error);
  print_value(s, "L_stable", r.Ls / u);
  print_value(s, "L_saddle", r.Lu / u);
  return CMD_OK;
}

/* Power-law fit of y against x over the rows with `in` set; prints one line. */
/* The least-squares exponent of y against x over the rates marked in `in`; with
 * `regular`, in the series of vf_fit_power_law_regular (the saddle-node's
 * corrections in x; 4 rates at least). */
static void fit_line(vf_session *s, const char *what, const double *x, const double *y,
                     const int *in, int m, int regular, const char *paper) {
  double *xs = malloc(2 * (size_t)(m > 0 ? m : 1) * sizeof *xs);
  if (!xs) return;
  double *ys = xs + m;
  int k = 0;
  for (int i = 0; i < m; ++i)
    if (in[i]) xs[k] = x[i], ys[k] = y[i], ++k;
  double beta, err, pre;
  const int need = regular ? 4 : 3;
  const int st = k < need  ? VF_EINVAL
                 : regular ? vf_fit_power_law_regular(xs, ys, k, &beta, &err, &pre)
                           : vf_fit_power_law(xs, ys, k, 0.0, &beta, &err, &pre);
  if (!st)
    fprintf(s->out, "fit: %s: exponent %.4f +- %.4f over %d rates (%s)\n", what, beta, err, k,
            paper);
  else
    fprintf(s->out, "fit: %s: fewer than %d usable rates in the window, no fit (%s)\n", what, need,
            paper);
  free(xs);
}

/* Why a sweep's rate has no barrier, when the computation failed. */
static const char *sweep_failure(int st, int no_state) {
  if (no_state) return "no stationary state";
  if (st == VF_ENOCONV)
    return "no stationary state reached by Newton from the previous state (continue the branch to "
           "this rate first, or take closer rates)";
  return vf_status_string(st);
}

/* The rate where the stiffness dF_s/ds at s = 0 crosses zero (the leading
 * asymmetric growth rate does there), by linear interpolation between the last
 * positive and the next rate, or extrapolation of the last two positives.
 * 0 when there are fewer than two rates with a stiffness. */
static double stiffness_zero(const double *rate, const double *k, const int *have, int n,
                             int *extrapolated) {
  int last = -1, prev = -1;
  for (int i = 0; i < n; ++i) {
    if (!have[i]) continue;
    if (last >= 0 && k[last] > 0.0 && k[i] <= 0.0) {
      *extrapolated = 0;
      return rate[last] + (rate[i] - rate[last]) * k[last] / (k[last] - k[i]);
    }
    prev = last;
    last = i;
  }
  if (prev < 0 || !(k[last] < k[prev]) || !(k[last] > 0.0)) return 0.0;
  *extrapolated = 1;
  return rate[last] + (rate[last] - rate[prev]) * k[last] / (k[prev] - k[last]);
}

/* A sweep's row: the rate, the barrier, its error, L_stable, L_saddle[, in k_B T];
 * asymmetric: the rate, the barrier, its error, s_saddle, L_stable, the stiffness[, in
 * k_B T]. */
static void sweep_row(vf_session *s, double u, double kT, double rate, int asymmetric, int st,
                      const barrier_out *r) {
  char n1[32], n2[32], n3[32], n4[32], n5[32], n6[32];
  fmt_num(s->scene.digits, rate * u * u * u, n1);
  if (asymmetric) {
    if (st) {
      fprintf(s->out, "%s\t-\t-\t-\t-\t-\t# %s\n", n1, sweep_failure(st, 0));
      return;
    }
    fmt_num(s->scene.digits, r->Ls / u, n4);
    fmt_num(s->scene.digits, r->stiffness, n5);
    if (!r->found) {
      fprintf(s->out, "%s\t-\t-\t-\t%s\t%s\t# %s\n", n1, n4, n5,
              r->unstable ? "symmetric state unstable to the asymmetry"
                          : asymmetric_stop_reason(r->reason));
      return;
    }
    fprintf(s->out, "%s\t%s\t%s\t%s\t%s\t%s", n1, fmt_num(s->scene.digits, r->barrier, n2),
            fmt_num(s->scene.digits, r->error, n3), fmt_num(s->scene.digits, r->s_saddle, n6), n4,
            n5);
    if (kT > 0.0) fprintf(s->out, "\t%s", fmt_num(s->scene.digits, r->barrier * kT, n2));
    fputc('\n', s->out);
    return;
  }
  if (!st && r->led_in)
    fprintf(s->out, "# the stationary state at rate %s was reached along its branch\n", n1);
  if (st || !r->found) {
    fprintf(s->out, "%s\t-\t-\t%s\t-\t# %s\n", n1,
            st ? "-" : fmt_num(s->scene.digits, r->Ls / u, n4),
            st ? sweep_failure(st, r->no_state) : stop_reason(r->reason));
    return;
  }
  fprintf(s->out, "%s\t%s\t%s\t%s\t%s", n1, fmt_num(s->scene.digits, r->barrier, n2),
          fmt_num(s->scene.digits, r->error, n3), fmt_num(s->scene.digits, r->Ls / u, n4),
          fmt_num(s->scene.digits, r->Lu / u, n5));
  if (kT > 0.0) fprintf(s->out, "\t%s", fmt_num(s->scene.digits, r->barrier * kT, n2));
  fputc('\n', s->out);
}

/* The rows done, in the order of the rates (called under the sweep's lock). */
static void sweep_print(barrier_call *c) {
  while (c->printed < c->n && c->slot[c->printed].done && c->slot[c->printed].st != VF_ECANCELLED) {
    const sweep_slot *sl = &c->slot[c->printed];
    sweep_row(c->s, c->u, c->scene->kappa_kT, c->rate[c->printed], c->power % 2, sl->st, &sl->r);
    c->printed++;
  }
  fflush(c->s->out);
}

/* The full model's rates of a sweep (printed as they are done, in order) into `slot`.
 * Returns VF_ECANCELLED when interrupted; the scene is then left as it was, else it
 * is left at the last rate's stable state. */
static int sweep_full(vf_session *s, vf_scene *scene, double u, const double *rate, int n,
                      double Lmax, int power, double ds, double smax, sweep_slot *slot) {
  vf_shape shape = scene->shape;
  double shape_rate = scene->rate; /* the rate of which the shape is a stationary state */
  const int st =
      full_compute(s, scene, u, rate, n, Lmax, power, ds, smax, slot, 1, &shape, &shape_rate, NULL);
  if (st) return st;
  scene->shape = shape;
  scene->rate = shape_rate;
  return VF_OK;
}

/* `barrier sweep FROM TO [n=K] asym`: the asymmetric barrier against the rate,
 * the crossing rate rate_a from the stiffness, and the fits of appendix C. */
static int asymmetric_sweep(vf_session *s, vf_scene *scene, double u, const double *rate, int n,
                            double Lmax, int power, double ds, double smax) {
  double *bar = calloc(4 * (size_t)n, sizeof *bar);
  int *found = calloc(2 * (size_t)n, sizeof *found);
  if (!bar || !found) {
    free(bar);
    free(found);
    return cli_error(s, "out of memory");
  }
  double *k = bar + n, *x1 = k + n, *y1 = x1 + n;
  int *have_k = found + n;
  sweep_slot *slot = calloc((size_t)n, sizeof *slot);
  if (!slot) {
    free(bar);
    free(found);
    return cli_error(s, "out of memory");
  }
  const double kT = scene->kappa_kT;
  fprintf(s->out, "rate\tbarrier\tbarrier_error\ts_saddle\tL_stable\tstiffness%s\n",
          kT > 0.0 ? "\tbarrier_kT" : "");
  char n1[32];
  const int st = sweep_full(s, scene, u, rate, n, Lmax, power, ds, smax, slot);
  if (st) {
    int i = 0;
    while (i < n - 1 && slot[i].done && slot[i].st != VF_ECANCELLED) ++i;
    fmt_num(scene->digits, rate[i] * u * u * u, n1);
    free(bar);
    free(found);
    free(slot);
    return st == VF_ECANCELLED ? cli_numeric(s, st, "barrier sweep interrupted at rate %s", n1)
                               : cli_numeric(s, st, "barrier sweep");
  }
  for (int i = 0; i < n; ++i) {
    const barrier_out *r = &slot[i].r;
    if (slot[i].st) continue;
    k[i] = r->stiffness;
    have_k[i] = 1;
    if (!r->found) continue;
    found[i] = 1;
    bar[i] = r->barrier;
  }
  free(slot);
  int extrapolated = 0;
  const double rate_a = stiffness_zero(rate, k, have_k, n, &extrapolated);
  if (rate_a > 0.0) {
    int *in = calloc(2 * (size_t)n, sizeof *in);
    if (in) {
      for (int i = 0; i < n; ++i) {
        x1[i] = 1.0 - rate[i] / rate_a;
        y1[i] = bar[i] * rate[i] / rate_a;
        in[i] = found[i] && x1[i] > 0.0 && x1[i] <= 0.2;
        in[n + i] = found[i] && x1[i] > 0.0;
      }
      fprintf(s->out, "fit: rate_a = %s (stiffness dF_s/ds = 0, %s)\n",
              fmt_num(scene->digits, rate_a * u * u * u, n1),
              extrapolated ? "extrapolated from the last two rates" : "interpolated");
      fit_line(s, "barrier against 1 - rate/rate_a <= 0.2", x1, bar, in, n, 0,
               "appendix C: 2, a subcritical pitchfork");
      fit_line(s, "barrier x rate/rate_a against 1 - rate/rate_a", x1, y1, in + n, n, 0,
               "appendix C: 2");
    }
    free(in);
  } else {
    fprintf(s->out, "fit: the stiffness does not approach zero over these rates: no rate_a, no "
                    "fits\n");
  }
  free(bar);
  free(found);
  return CMD_OK;
}

static int barrier_sweep(vf_session *s, vf_scene *scene, vf_args *a, double u, double Lmax,
                         int power, double ds, double smax) {
  const char *from_t, *to_t, *why;
  if (arg_word(s, a, "FROM (first rate)", 1, &from_t) < 0 ||
      arg_word(s, a, "TO (last rate)", 1, &to_t) < 0)
    return CMD_ERROR;
  int n = 10;
  if (arg_int_range(s, a, "n", 2, 200, "number of rates", &n) < 0 || arg_finish(s, a) < 0)
    return CMD_ERROR;
  double from, to;
  if (!parse_number(from_t, &from, &why)) return cli_error(s, "FROM '%.40s': %s", from_t, why);
  if (!parse_number(to_t, &to, &why)) return cli_error(s, "TO '%.40s': %s", to_t, why);
  if (!(from > 0.0) || !(to > 0.0)) return cli_error(s, "the rates must be positive");
  if (scene->model == 0 && !scene->shape.symmetric)
    return cli_error(s, "needs an up-down symmetric shape (set symmetry on)");
  if (power % 2) {
    double *rates = malloc((size_t)n * sizeof *rates);
    if (!rates) return cli_error(s, "out of memory");
    for (int i = 0; i < n; ++i) rates[i] = (from + (to - from) * i / (n - 1)) / (u * u * u);
    const int r = asymmetric_sweep(s, scene, u, rates, n, Lmax, power, ds, smax);
    free(rates);
    return r;
  }
  double rate_c = 0.0;
  if (scene->model == 0) {
    double x;
    if (physics_value(s, scene, "rate_c", u, &x) == 1 && x > 0.0) rate_c = x / (u * u * u);
    s->err_set = 0; /* no fold yet is not an error here */
  }
  double *rate = calloc(4 * (size_t)n, sizeof *rate);
  int *found = calloc((size_t)n, sizeof *found);
  if (!rate || !found) {
    free(rate);
    free(found);
    return cli_error(s, "out of memory");
  }
  double *bar = rate + n, *Ls = bar + n, *Lu = Ls + n;
  sweep_slot *slot = calloc((size_t)n, sizeof *slot);
  if (!slot) {
    free(rate);
    free(found);
    return cli_error(s, "out of memory");
  }
  const double kT = scene->kappa_kT;
  fprintf(s->out, "rate\tbarrier\tbarrier_error\tL_stable\tL_saddle%s\n",
          kT > 0.0 ? "\tbarrier_kT" : "");
  for (int i = 0; i < n; ++i) rate[i] = (from + (to - from) * i / (n - 1)) / (u * u * u);
  if (scene->model == 1) {
    for (int i = 0; i < n; ++i) {
      sweep_slot *sl = &slot[i];
      sl->st = slender_compute(s, scene, rate[i], i == n - 1, &sl->r);
      if (!sl->st && rate_c == 0.0) rate_c = sl->r.rate_c;
      if (sl->st == VF_EDOMAIN && sl->r.no_state) rate_c = sl->r.rate_c;
      sweep_row(s, u, kT, rate[i], 0, sl->st, &sl->r);
    }
  } else {
    const int st = sweep_full(s, scene, u, rate, n, Lmax, power, ds, 0.0, slot);
    if (st) {
      int i = 0;
      while (i < n - 1 && slot[i].done && slot[i].st != VF_ECANCELLED) ++i;
      char at[32];
      fmt_num(scene->digits, rate[i] * u * u * u, at); /* before the array goes */
      free(rate);
      free(found);
      free(slot);
      return st == VF_ECANCELLED ? cli_numeric(s, st, "barrier sweep interrupted at rate %s", at)
                                 : cli_numeric(s, st, "barrier sweep");
    }
  }
  int any = 0;
  char n1[32];
  for (int i = 0; i < n; ++i) {
    if (slot[i].st || !slot[i].r.found) continue;
    found[i] = 1;
    any = 1;
    bar[i] = slot[i].r.barrier;
    Ls[i] = slot[i].r.Ls;
    Lu[i] = slot[i].r.Lu;
  }
  free(slot);
  if (!any) fprintf(s->out, "barrier sweep: no barrier found at any of the rates\n");
  if (any && rate_c > 0.0) {
    double *x1 = calloc(2 * (size_t)n, sizeof *x1);
    int *in = calloc(2 * (size_t)n, sizeof *in);
    if (x1 && in) {
      double *x2 = x1 + n;
      int *in2 = in + n;
      for (int i = 0; i < n; ++i) {
        x1[i] = 1.0 - rate[i] / rate_c;
        x2[i] = rate_c / rate[i];
        in[i] = found[i] && x1[i] > 0.0 && x1[i] <= 0.2;
        in2[i] = found[i] && rate[i] <= 0.2 * rate_c;
      }
      fprintf(s->out, "fit: rate_c = %s (%s)\n", fmt_num(scene->digits, rate_c * u * u * u, n1),
              scene->model == 1 ? "slender model, closed form" : "the last fold of continue");
      fit_line(s, "barrier against 1 - rate/rate_c <= 0.2", x1, bar, in, n, 0,
               "paper 2.2: 1/2; the saddle-node normal form and the slender model: 3/2");
      fit_line(
          s,
          "the same with the saddle-node's corrections, barrier = A x^beta (1 + c x + c' x^2), "
          "x = 1 - rate/rate_c",
          x1, bar, in, n, 1, "3/2 at the fold; the error includes the change of order");
      fit_line(s, "barrier against rate_c/rate >= 5", x2, bar, in2, n, 0, "paper 2.2: 2");
      fit_line(s, "L_saddle against rate_c/rate >= 5", x2, Lu, in2, n, 0, "paper 2.2: 1");
    }
    free(x1);
    free(in);
  } else if (any) {
    fprintf(s->out, "fit: no rate_c (run continue rate TO past the fold first): no fits\n");
  }
  free(rate);
  free(found);
  return CMD_OK;
}

int cmd_barrier(vf_session *s, vf_scene *scene, vf_args *a) {
  double rate_arg = 0.0, Lmax = 0.0, ds = 0.0, smax = 0.5;
  int power = 0;
  /* the barrier is a difference of the effective free energy, whose bending energy is the
   * work of the bending force */
  if (scene->bending_off)
    return cli_error(s, "the effective free energy needs the bending force (set bending on)");
  int sweep = arg_flag(s, a, "sweep");
  const int asym = arg_flag(s, a, "asym");
  int rr = sweep ? 0 : arg_double(s, a, "rate", &rate_arg);
  int rl = arg_double_range(s, a, "Lmax", 0.0, 1, 1e6, 0, "length limit", &Lmax);
  int rp = arg_int_range(s, a, "p", 2, 64, "profile power", &power);
  int rd = arg_double_range(s, a, "ds", 0.0, 1, 10.0, 0, "continuation step", &ds);
  int rs = arg_double_range(s, a, "smax", 0.0, 1, 10.0, 0, "asymmetry limit", &smax);
  if (rr < 0 || rl < 0 || rp < 0 || rd < 0 || rs < 0 || (!sweep && arg_finish(s, a) < 0))
    return CMD_ERROR;
  if (rs > 0 && !asym) return cli_error(s, "smax= applies to barrier asym only");
  if (power == 0) power = asym ? 3 : 8;
  if (asym && power % 2 == 0)
    return cli_error(s, "p=%d: the asymmetry profile power must be odd", power);
  if (!asym && power % 2) return cli_error(s, "p=%d: profile power must be even", power);
  if (asym && scene->model == 1)
    return cli_error(s,
                     "barrier asym: the slender model has no asymmetric escape (set model full)");
  if (!scene->have_shape) return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  if (scene->model == 0) {
    const int r = path_memory_check(s, scene, !asym && scene->shape.symmetric);
    if (r != CMD_OK) return r;
  }
  char err[256];
  double u;
  if (scene_length_unit(scene, &u, err, sizeof err)) return cli_error(s, "%s", err);
  if (sweep) return barrier_sweep(s, scene, a, u, Lmax * u, power, ds, smax);
  double rate = scene->rate;
  if (rr) {
    if (!(rate_arg > 0.0))
      return cli_error(s, "rate=%g: the strain rate must be positive", rate_arg);
    rate = rate_arg / (u * u * u);
  }
  if (!(rate > 0.0))
    return cli_error(s, "at rate 0 there is no saddle: give rate=X > 0 or set rate X");
  int r = one_barrier(s, scene, rate, u, Lmax * u, power, ds, smax);
  if (r == CMD_OK && scene->model == 0) scene->rate = rate;
  return r;
}

int barrier_table(vf_session *s, const vf_scene *scene, FILE *f, double u) {
  struct vf_barrier_state *b = s->barrier;
  if (!b || b->path.n_rows == 0) return cli_error(s, "no path yet (use barrier)");
  const int asym = b->path.asymmetric;
  table_units(f, scene,
              asym ? "s 1, F_s kappa, F_eff kappa, e 1, L @, R @, Rmax @"
                   : "L @, F kappa/@, F_eff kappa, e 1, R @, Rmax @");
  fprintf(f, asym ? "s\tF_s\tF_eff\te\tL\tR\tRmax\n" : "L\tF\tF_eff\te\tR\tRmax\n");
  char n0[32], n1[32], n2[32], n3[32], n4[32], n5[32], n6[32];
  for (int k = 0; k < b->path.n_rows && k < PATH_ROWS_MAX; ++k) {
    const path_row *r = &b->path.rows[k];
    /* F_s is in kappa (s is a number), F in kappa per length */
    fmt_num(scene->digits, r->L / u, n1);
    fmt_num(scene->digits, asym ? r->F : r->F * u, n2);
    fmt_num(scene->digits, r->work, n3);
    fmt_num(scene->digits, r->e, n4);
    fmt_num(scene->digits, r->R / u, n5);
    fmt_num(scene->digits, r->Rmax / u, n6);
    if (asym)
      fprintf(f, "%s\t%s\t%s\t%s\t%s\t%s\t%s\n", fmt_num(scene->digits, r->s, n0), n2, n3, n4, n1,
              n5, n6);
    else
      fprintf(f, "%s\t%s\t%s\t%s\t%s\t%s\n", n1, n2, n3, n4, n5, n6);
  }
  return CMD_OK;
}

/* pull length=L [rate=X] [p=K]: the state held at half-length L by the pulling force at
 * rate X, reached along the pulling path from the current shape (the path of barrier,
 * stopped at L instead of at the saddle), becomes the scene's shape.  Released, it is
 * the initial state of a run: the paper prepares its v = 0.77 vesicle so, stretched
 * past the saddle of the rate at which it then elongates (paper section 2, Fig.
 * Comparing_initial_with_states).  The last two path points bracket L; the secant in
 * L_p, each iterate a Newton solve of the constrained state, lands on it. */
/* What pull's secant reached: the held shape, its force density, L_p, L and the applied
 * axial force, with the secant's step count. */
typedef struct held_state {
  vf_shape shape;
  double mu, weighted_length, length, force;
  int iterations;
} held_state;

/* The secant in L_p on the path's last stretch to the half-length `target`, from the last
 * point's shape; the profile's scale as on the path (L_p of its first point). */
static int secant_to_length(vf_flow *flow, const vf_pulling_options *o, const vf_pulling_path *path,
                            const vf_shape *start, double L_start, double rate, double target,
                            held_state *h) {
  const vf_pull_point p1 = path->points[path->count - 1];
  double lx[2] = {p1.weighted_length, p1.weighted_length}, ly[2] = {L_start, p1.length};
  if (path->count > 1) {
    lx[0] = path->points[path->count - 2].weighted_length;
    ly[0] = path->points[path->count - 2].length;
  } else {
    vf_pulling_moment(flow, start, 0.0, NULL, &lx[0], NULL); /* the start itself */
  }
  *h = (held_state){path->last_shape, p1.mu, p1.weighted_length, p1.length, p1.force_applied, 0};
  const double saved_scale = flow->pull_scale;
  flow->pull_scale = path->points[0].weighted_length;
  int st = VF_ENOCONV;
  while (h->iterations < 12) {
    if (!(ly[1] != ly[0])) break;
    const double next = lx[1] + (target - ly[1]) * (lx[1] - lx[0]) / (ly[1] - ly[0]);
    vf_shape trial = h->shape;
    double mu_trial = h->mu;
    vf_pulling_report rep;
    ++h->iterations;
    int sv = vf_pulling_solve(flow, &trial, rate, next, &mu_trial, o, &rep);
    if (sv) {
      st = sv;
      break;
    }
    double Lt;
    if (vf_pulling_length(&trial, &Lt)) break;
    h->shape = trial, h->mu = mu_trial, h->weighted_length = next, h->length = Lt;
    h->force = rep.force;
    lx[0] = lx[1], ly[0] = ly[1], lx[1] = next, ly[1] = Lt;
    if (fabs(Lt - target) <= 1e-10 * target) {
      st = VF_OK;
      break;
    }
  }
  flow->pull_scale = saved_scale;
  return st;
}

/* pull's arguments and what the scene must be for it; CMD_OK or the command's error. */
static int pull_arguments(vf_session *s, vf_scene *scene, vf_args *a, double *length,
                          int *have_rate, double *rate_arg, int *power) {
  *length = 0.0, *rate_arg = 0.0, *power = 0;
  int rl = arg_double_range(s, a, "length", 0.0, 1, 1e6, 0, "half-length", length);
  int rr = arg_double_range(s, a, "rate", 0.0, 0, INFINITY, 0, "strain rate", rate_arg);
  int rp = arg_int_range(s, a, "p", 2, 64, "profile power", power);
  if (rl < 0 || rr < 0 || rp < 0 || arg_finish(s, a) < 0) return CMD_ERROR;
  *have_rate = rr;
  if (rl == 0) return cli_error(s, "missing length=L (the half-length to hold, current units)");
  if (*power == 0) *power = 8;
  if (*power % 2) return cli_error(s, "p=%d: profile power must be even", *power);
  if (!scene->have_shape) return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  if (scene->model == 1) return cli_error(s, "pull needs the full model (set model full)");
  if (scene->bending_off)
    return cli_error(s, "the pulled state is held against the bending force (set bending on)");
  if (!scene->shape.symmetric)
    return cli_error(s, "needs an up-down symmetric shape (set symmetry on)");
  return path_memory_check(s, scene, 1);
}

int cmd_pull(vf_session *s, vf_scene *scene, vf_args *a) {
  double length, rate_arg;
  int have_rate, power;
  {
    const int r = pull_arguments(s, scene, a, &length, &have_rate, &rate_arg, &power);
    if (r != CMD_OK) return r;
  }
  char err[256], b0[32], b1[32], b2[32], b3[32];
  double u;
  if (scene_length_unit(scene, &u, err, sizeof err)) return cli_error(s, "%s", err);
  const double target = length * u;
  const double rate = have_rate ? rate_arg / (u * u * u) : scene->rate;
  struct vf_barrier_state *b = state(s);
  if (!b) return cli_error(s, "out of memory");
  vf_flow *flow = &b->flow;
  vf_pulling_options o;
  pulling_setup(flow, &o, scene, power);
  /* to the length asked, through the saddle where the force changes sign */
  o.stop_at_zero_force = 0;
  vf_shape start = gauge_start(flow, &scene->shape, rate);
  double L_now;
  int st = vf_pulling_length(&start, &L_now);
  if (st) return cli_numeric(s, st, "the current shape");
  if (fabs(L_now - target) <= 1e-12 * target)
    return cli_error(s, "length=%g: the shape has that half-length already", length);
  o.pole_length_max = target;
  o.length_max = L_now < target ? 1e300 : 1e-300;
  path_progress_ctx pc = {s, u, 0, 1, rate};
  o.callback = path_progress;
  o.callback_ctx = &pc;
  vf_pulling_path path;
  vf_pulling_path_alloc(&path);
  st = vf_pulling_follow(flow, &start, rate, 0.0, L_now < target ? 1 : -1, &o, &path);
  if (st == VF_ECANCELLED) {
    vf_pulling_path_free(&path);
    return cli_numeric(s, st, "pull interrupted; shape kept");
  }
  /* the path stops at its first point past L (or short of it, for a reason it gives) */
  const int dir = L_now < target ? 1 : -1;
  const int passed = path.count > 0 && dir * (path.points[path.count - 1].length - target) >= 0.0;
  if (st || !passed) {
    const double reached = path.count ? path.points[path.count - 1].length : L_now;
    const int reason = path.reason, count = path.count;
    vf_pulling_path_free(&path);
    /* no first point: Newton from the shape found no state held at its own length at this
     * rate (the shape was made at another, or is far from stationary there) */
    if (st == VF_ENOCONV && count == 0 && rate != scene->rate)
      return cli_numeric(s, st,
                         "no state held at the shape's own length at rate %s (Newton from the "
                         "shape, made at rate %s, failed); reach the rate first (stationary, "
                         "or continue rate X), then pull; shape kept",
                         fmt_num(scene->digits, rate * u * u * u, b0),
                         fmt_num(scene->digits, scene->rate * u * u * u, b1));
    if (st) return cli_numeric(s, st, "the path could not be computed; shape kept");
    return cli_numeric_text(s, "the path stopped at L = %s (by %s) before L = %s; shape kept",
                            fmt_num(scene->digits, reached / u, b0), stop_reason(reason),
                            fmt_num(scene->digits, length, b1));
  }
  held_state h;
  st = secant_to_length(flow, &o, &path, &start, L_now, rate, target, &h);
  const int points = path.count;
  vf_pulling_path_free(&path);
  if (st == VF_ECANCELLED) return cli_numeric(s, st, "pull interrupted; shape kept");
  if (st)
    return cli_numeric(s, st,
                       "no constrained state at L = %s within 1e-10 (reached %s after %d "
                       "secant steps); shape kept",
                       fmt_num(scene->digits, length, b0), fmt_num(scene->digits, h.length / u, b1),
                       h.iterations);
  scene->shape = h.shape;
  /* the path may have changed the gauge (the local profile or the neck followed); the
   * held shape is resolved in that gauge, not in the scene's old one */
  scene->gauge = flow->gauge;
  scene->rate = rate;
  scene->stationary_rate = NAN;
  fprintf(s->out,
          "pull: held at L = %s by the force F = %s on each half (profile (z/l)^%d, L_p = %s), "
          "rate %s, N=%d, %d path points and %d secant steps; released by step, run or relax\n",
          fmt_num(scene->digits, h.length / u, b0), fmt_num(scene->digits, h.force * u, b1), power,
          fmt_num(scene->digits, h.weighted_length / u, b2),
          fmt_num(scene->digits, rate * u * u * u, b3), h.shape.n_harmonics, points, h.iterations);
  return CMD_OK;
}
