/* vesiflow workbench: energy barriers in extensional flow (barrier, table path,
 * set kT, set model), on pulling.h.
 *
 * `barrier` continues from the stationary state at the scene's rate in the
 * length held by the pulling force until the force returns to zero (the
 * saddle, the unstable stationary state) and prints the reversible work
 * between the two, F_eff = F_kappa + F_eta of the paper (eq. effective_energy)
 * in kappa and, with `set kT K` (K = kappa/(k_B T)), in k_B T.  With `set model
 * slender` the same numbers come from the closed forms of the slender model
 * (paper section 2.1).  The last path is kept for `table path`. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

#define PATH_ROWS_MAX 100000
#define SLENDER_ROWS 201

typedef struct path_row {
  double L, F, work, e, R, Rmax; /* internal units */
} path_row;

struct vf_barrier_state {
  vf_flow flow;
  path_row *rows;
  int n_rows;
};

static struct vf_barrier_state *state(vf_session *s) {
  if (!s->barrier) {
    struct vf_barrier_state *b = calloc(1, sizeof *b);
    if (!b) return NULL;
    vf_flow_init(&b->flow, 0);
    s->barrier = b;
  }
  return s->barrier;
}

void barrier_free(vf_session *s) {
  struct vf_barrier_state *b = s->barrier;
  if (!b) return;
  vf_flow_free(&b->flow);
  free(b->rows);
  free(b);
  s->barrier = NULL;
}

int barrier_set(vf_session *s, vf_scene *scene, const char *name, const char *value,
                const char *text) {
  double x;
  const char *why;
  if (strcmp(name, "kT") == 0) {
    if (!parse_number(value, &x, &why)) return cli_error(s, "%s: %s", text, why);
    if (!(x > 0.0)) return cli_error(s, "%s: kappa/(k_B T) must be positive", text);
    scene->kappa_kT = x;
    return CMD_OK;
  }
  if (strcmp(name, "model") == 0) {
    if (strcmp(value, "full") == 0)
      scene->model = 0;
    else if (strcmp(value, "slender") == 0)
      scene->model = 1;
    else
      return cli_error(s, "%s: expected full or slender", text);
    return CMD_OK;
  }
  return -1;
}

static int store_rows(vf_session *s, struct vf_barrier_state *b, int n) {
  path_row *r = realloc(b->rows, (size_t)(n > 0 ? n : 1) * sizeof *r);
  if (!r) return cli_error(s, "out of memory");
  b->rows = r;
  b->n_rows = 0;
  return CMD_OK;
}

static void print_value(vf_session *s, const char *name, double x) {
  char nb[32];
  fprintf(s->out, "%s = %s\n", name, fmt_num(x, nb));
}

static void print_barrier(vf_session *s, const vf_scene *scene, double barrier, double error) {
  print_value(s, "barrier", barrier);
  print_value(s, "barrier_error", error);
  if (scene->kappa_kT > 0.0) print_value(s, "barrier_kT", barrier * scene->kappa_kT);
}

/* The slender model's barrier from the reference shape's L0, R0, E0 (pulling.h). */
static int slender_barrier(vf_session *s, vf_scene *scene, double rate, double u) {
  struct vf_barrier_state *b = state(s);
  if (!b) return cli_error(s, "out of memory");
  vf_observables ref;
  int st = vf_observables_compute(&scene->reference, 0, &ref);
  if (st) return cli_numeric(s, st, "the reference shape");
  vf_slender_model m;
  st = vf_slender_init(&m, ref.area, ref.volume, ref.half_length, ref.central_radius, ref.energy);
  if (st == VF_EDOMAIN)
    return cli_error(s, "slender model: the vesicle has no excess area over a sphere");
  if (st) return cli_numeric(s, st, "slender model");
  double barrier, Ls, Lu, rc;
  st = vf_slender_barrier(&m, rate, &barrier, &Ls, &Lu, &rc);
  char nb[32], nc[32];
  if (st == VF_EDOMAIN) {
    if (!(rate > 0.0))
      return cli_error(s, "slender model at rate 0 has no saddle (set rate X > 0)");
    fmt_num(rate * u * u * u, nb);
    fmt_num(rc * u * u * u, nc);
    return cli_error(s,
                     "slender model has no stationary state at rate %s: above its "
                     "critical rate %s",
                     nb, nc);
  }
  if (st) return cli_numeric(s, st, "slender model");
  if (store_rows(s, b, SLENDER_ROWS) != CMD_OK) return CMD_ERROR;
  const double L1 = Ls + 1.2 * (Lu - Ls);
  for (int i = 0; i < SLENDER_ROWS; ++i) {
    const double L = Ls + (L1 - Ls) * i / (SLENDER_ROWS - 1);
    double F, W;
    vf_slender_eval(&m, rate, L, &F, &W);
    const double E = m.energy0 + m.stiffness * (L - m.length0) * (L - m.length0);
    path_row *r = &b->rows[b->n_rows++];
    r->L = L;
    r->F = F;
    r->work = W;
    r->e = E / (8.0 * M_PI);
    r->R = m.tube_area / (4.0 * M_PI * L);
    r->Rmax = cbrt(3.0 * m.volume / (4.0 * M_PI));
  }
  fprintf(s->out,
          "barrier: slender model (paper 2.1): k = 8 pi^2 kappa/S_tube = %s, Lambda = ln(2 L0/R0) "
          "= %.6g, closed form\n",
          fmt_num(m.stiffness * u, nb), m.log_factor);
  print_barrier(s, scene, barrier, 0.0);
  print_value(s, "L_stable", Ls / u);
  print_value(s, "L_saddle", Lu / u);
  print_value(s, "rate_c", rc * u * u * u);
  return CMD_OK;
}

static int full_barrier(vf_session *s, vf_scene *scene, double rate, double u, double Lmax,
                        int power, double ds) {
  struct vf_barrier_state *b = state(s);
  if (!b) return cli_error(s, "out of memory");
  if (!scene->shape.symmetric)
    return cli_error(s, "needs an up-down symmetric shape (set symmetry on)");
  vf_flow *flow = &b->flow;
  flow->gauge_grading = scene->gauge_grading;
  flow->pull_power = power;
  vf_pulling_options o;
  vf_pulling_options_default(&o);
  o.newton.cancel = (volatile int *)&vf_interrupted;
  o.continuation.newton = o.newton;
  if (ds > 0.0) {
    o.continuation.ds_max = ds;
    o.continuation.ds = fmin(o.continuation.ds, ds);
  }
  o.continuation.max_points = 2000;
  vf_observables ref;
  if (vf_observables_compute(&scene->reference, 0, &ref) == VF_OK) {
    o.area = ref.area;
    o.volume = ref.volume;
  }
  double L_now;
  vf_pulling_length(&scene->shape, &L_now);
  o.pole_length_max = Lmax > 0.0 ? Lmax : 4.0 * L_now;
  o.length_max = 1e300; /* the limit is on the pole half-length */
  vf_pull_path path;
  vf_pull_path_init(&path);
  vf_barrier_result res;
  int st = vf_pulling_barrier(flow, &scene->shape, rate, &o, &path, &res);
  if (st) {
    vf_pull_path_free(&path);
    if (st == VF_ECANCELLED) return cli_numeric(s, st, "barrier interrupted; shape kept");
    return cli_numeric(s, st,
                       "the stationary state or the path could not be computed; shape "
                       "kept");
  }
  if (store_rows(s, b, path.count) != CMD_OK) {
    vf_pull_path_free(&path);
    return CMD_ERROR;
  }
  for (int k = 0; k < path.count; ++k) {
    const vf_pull_point *p = &path.points[k];
    path_row *r = &b->rows[b->n_rows++];
    r->L = p->length;
    r->F = p->force;
    r->work = p->work;
    r->e = p->e;
    r->R = p->central_radius;
    r->Rmax = p->max_radius;
  }
  const double tail = vf_dynamics_tail(&path.last_shape, 0.2);
  const int points = path.count, reason = path.reason;
  const double L_last = points ? path.points[points - 1].length : L_now;
  vf_pull_path_free(&path);
  scene->shape = res.stable;
  char nb[32], nc[32];
  fprintf(s->out,
          "barrier: N=%d, %d nodes, profile (z/l)^%d, %d path points (ds_max %g), coefficient "
          "tail %.1e at the last point\n",
          res.stable.n_harmonics, vf_flow_nodes(flow, res.stable.n_harmonics), power, points,
          o.continuation.ds_max, tail);
  if (tail > 1e-4)
    fprintf(s->out,
            "barrier: warning: the shapes along the path are under-resolved at N=%d "
            "(tail above 1e-4); the numbers below are not converged\n",
            res.stable.n_harmonics);
  if (!res.found) {
    const char *why = reason == 1   ? "the length limit"
                      : reason == 3 ? "a collapse of the continuation step"
                      : reason == 5 ? "a fold of the path in the length"
                      : reason == 6 ? "the resolution (coefficient tail above 1e-3)"
                      : reason == 7 ? "a stall of the length at growing force (no longer shape "
                                      "at this N)"
                                    : "the point limit";
    fprintf(s->out,
            "barrier: the pulling force did not return to zero up to L = %s (stopped by %s, "
            "limit L = %s): no saddle found on this path at this rate\n",
            fmt_num(L_last / u, nb), why, fmt_num(o.pole_length_max / u, nc));
    print_value(s, "L_stable", res.length_stable / u);
    print_value(s, "F_eff_max", res.barrier);
    return CMD_OK;
  }
  print_barrier(s, scene, res.barrier, res.barrier_error);
  print_value(s, "L_stable", res.length_stable / u);
  print_value(s, "L_saddle", res.length_saddle / u);
  print_value(s, "F_max", res.force_max * u);
  return CMD_OK;
}

int cmd_barrier(vf_session *s, vf_scene *scene, vf_args *a) {
  double rate_arg = 0.0, Lmax = 0.0, ds = 0.0;
  int power = 8;
  int rr = arg_double(s, a, "rate", &rate_arg);
  int rl = arg_double_range(s, a, "Lmax", 0.0, 1, 1e6, 0, "length limit", &Lmax);
  int rp = arg_int_range(s, a, "p", 2, 64, "profile power", &power);
  int rd = arg_double_range(s, a, "ds", 0.0, 1, 10.0, 0, "continuation step", &ds);
  if (rr < 0 || rl < 0 || rp < 0 || rd < 0 || arg_finish(s, a) < 0) return CMD_ERROR;
  if (power % 2) return cli_error(s, "p=%d: profile power must be even", power);
  if (!scene->have_shape) return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  char err[256];
  double u;
  if (scene_length_unit(scene, &u, err, sizeof err)) return cli_error(s, "%s", err);
  double rate = scene->rate;
  if (rr) {
    if (!(rate_arg > 0.0))
      return cli_error(s, "rate=%g: the strain rate must be positive", rate_arg);
    rate = rate_arg / (u * u * u);
  }
  if (scene->model == 1) return slender_barrier(s, scene, rate, u);
  if (!(rate > 0.0))
    return cli_error(s, "at rate 0 there is no saddle: give rate=X > 0 or set rate X");
  int r = full_barrier(s, scene, rate, u, Lmax * u, power, ds);
  if (r == CMD_OK) scene->rate = rate;
  return r;
}

int barrier_table(vf_session *s, const vf_scene *scene, FILE *f, double u) {
  (void)scene;
  struct vf_barrier_state *b = s->barrier;
  if (!b || b->n_rows == 0) return cli_error(s, "no path yet (use barrier)");
  fprintf(f, "L\tF\tF_eff\te\tR\tRmax\n");
  char n1[32], n2[32], n3[32], n4[32], n5[32], n6[32];
  for (int k = 0; k < b->n_rows && k < PATH_ROWS_MAX; ++k) {
    const path_row *r = &b->rows[k];
    fprintf(f, "%s\t%s\t%s\t%s\t%s\t%s\n", fmt_num(r->L / u, n1), fmt_num(r->F * u, n2),
            fmt_num(r->work, n3), fmt_num(r->e, n4), fmt_num(r->R / u, n5),
            fmt_num(r->Rmax / u, n6));
  }
  return CMD_OK;
}
