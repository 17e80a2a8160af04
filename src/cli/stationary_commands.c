/* vesiflow workbench: stationary, a stationary state at the scene's rate (or with a
 * half-length held and the rate free), from Newton on the shape or along its branch. */
#include <math.h>
#include <string.h>

#include "args.h"
#include "diagnostics.h"
#include "physics.h"
#include "physics_commands.h"
#include "progress.h"
#include "progress_display.h"
#include "scene.h"
#include "session.h"

/* What the stages of the command share: the problem, the state found so far and the
 * report of its solve. */
typedef struct stationary_job {
  vf_session *s;
  vf_scene *scene;
  vf_physics *p;
  vf_velocity_fn vel;
  void *vctx;
  vf_stationary_options o;
  double length; /* length=L in the scene's unit; 0: the rate held */
  double u;      /* the scene's length unit */
  vf_shape sh;   /* the state */
  double rate;   /* its rate */
  int status;    /* of the last solve */
  int followed;  /* the state was reached along its branch */
  vf_stationary_report rep;
  char seq[512]; /* rep's residuals as text */
} stationary_job;

/* A stage's result when the command goes on to the next one (else the command's own). */
#define GO_ON (-1)

/* Newton's residuals as text, for the report. */
static void residual_text(const vf_stationary_report *rep, char *seq, size_t n) {
  seq[0] = 0;
  for (int i = 0; i < rep->newton.n_residuals; ++i) {
    size_t len = strlen(seq);
    snprintf(seq + len, n - len, " %.2e", rep->newton.residual[i]);
  }
}

/* Newton on `shape` at `*rate`, or with the job's half-length held and the rate free. */
static int newton_solve(const stationary_job *j, vf_shape *shape, double *rate,
                        vf_stationary_report *rep) {
  if (j->length > 0.0)
    return vf_stationary_solve_length(j->vel, j->vctx, shape, rate, j->length * j->u, &j->o, rep);
  return vf_stationary_solve(j->vel, j->vctx, shape, *rate, &j->o, rep);
}

/* The last solve failed for a reason a walk along the branch may get round (not Ctrl-C). */
static int failed_but_not_cancelled(const stationary_job *j) {
  return j->status && j->status != VF_ECANCELLED;
}

/* A shape of unknown history (loaded, or set by hand): the rate at which a state of its
 * half-length is stationary, by Newton with that length held (regular through a fold),
 * is where its branch is known; `otherwise` when that fails. */
static double rate_of_own_length(const stationary_job *j, double otherwise) {
  vf_shape b = j->scene->shape;
  double L, r0 = j->scene->rate;
  vf_stationary_report r2;
  if (vf_pulling_length(&b, &L) == VF_OK &&
      vf_stationary_solve_length(j->vel, j->vctx, &b, &r0, L, &j->o, &r2) == VF_OK && isfinite(r0))
    return fabs(r0) < 1e-10 ? 0.0 : r0; /* a shape at rest: its rate is zero to round-off */
  return otherwise;
}

/* Newton from the shape alone fails far from the state (0.9 rate_c from the
 * equilibrium): the branch from the rate where the shape is known to be stationary
 * reaches it, by the continuation of `continue` with N following the tail. */
static int follow_rate_branch(stationary_job *j, double from) {
  vf_session *s = j->s;
  vf_scene *scene = j->scene;
  const double u = j->u;
  char b1[32], b2[32];
  if (!s->quiet)
    fprintf(s->out,
            "stationary: Newton from the shape failed after %d iterations (residuals%s); "
            "following the branch from rate %s to %s\n",
            j->rep.newton.iterations, j->seq, fmt_num(scene->digits, from * u * u * u, b1),
            fmt_num(scene->digits, scene->rate * u * u * u, b2));
  fflush(s->out);
  vf_shape b = scene->shape;
  double rate_c = NAN;
  j->status = branch_to(scene, &j->p->flow, &b, from, scene->rate, 1, &rate_c);
  if (j->status == VF_EDOMAIN) {
    progress_end(s, scene, j->status);
    return cli_numeric_text(s,
                            "no stationary state at rate %s on this branch: it turns back at "
                            "a fold at rate %s (shape kept)",
                            fmt_num(scene->digits, scene->rate * u * u * u, b2),
                            fmt_num(scene->digits, rate_c * u * u * u, b1));
  }
  if (!j->status) {
    j->sh = b;
    j->status = vf_stationary_solve(j->vel, j->vctx, &j->sh, scene->rate, &j->o, &j->rep);
    residual_text(&j->rep, j->seq, sizeof j->seq);
    j->followed = 1;
  }
  return GO_ON;
}

/* Why the walk in the half-length stopped short of length=L, as the command's error. */
static int walk_failure(stationary_job *j, const vf_stationary_walk_report *wr, double L0) {
  vf_session *s = j->s;
  const vf_scene *scene = j->scene;
  const double u = j->u, length = j->length;
  char b1[32], b2[32], b3[32], b4[32];
  progress_end(s, j->scene, j->status);
  if (j->status == VF_EDOMAIN)
    return cli_numeric_text(
        s,
        "the walk in the half-length from L = %s reached L = %s at rate %s, where the rate "
        "grows without bound (the branch's L has a limit as the rate grows): no stationary "
        "state of this branch at L = %s (shape kept); to hold the shape there by a force: "
        "pull length=%s",
        fmt_num(scene->digits, L0 / u, b1), fmt_num(scene->digits, wr->reached_length / u, b2),
        fmt_num(scene->digits, wr->reached_rate * u * u * u, b3),
        fmt_num(scene->digits, length, b4), fmt_num(scene->digits, length, b4));
  if (!isfinite(wr->reached_length))
    return cli_numeric_text(
        s,
        "Newton found no stationary state at the shape's own half-length L = %s to walk from "
        "(a shape held by a force or far from any stationary state): no state at L = %s "
        "(shape kept)",
        fmt_num(scene->digits, L0 / u, b1), fmt_num(scene->digits, length, b2));
  return cli_numeric_text(
      s,
      "the walk in the half-length from L = %s reached L = %s at rate %s and no further "
      "(%d solves, the last step halved five times): no stationary state of this branch at "
      "L = %s (shape kept); to hold the shape there by a force: pull length=%s",
      fmt_num(scene->digits, L0 / u, b1), fmt_num(scene->digits, wr->reached_length / u, b2),
      fmt_num(scene->digits, wr->reached_rate * u * u * u, b3), wr->length_steps,
      fmt_num(scene->digits, length, b4), fmt_num(scene->digits, length, b4));
}

/* Newton at the far length from the shape alone fails: the branch walked in the
 * half-length from the shape's own, where the shape is (or is near) stationary. */
static int walk_length_branch(stationary_job *j) {
  vf_session *s = j->s;
  const vf_scene *scene = j->scene;
  const double u = j->u;
  vf_shape b = scene->shape;
  double r0 = isfinite(scene->stationary_rate) ? scene->stationary_rate : scene->rate, L0;
  vf_pulling_length(&b, &L0);
  char b1[32], b2[32];
  if (!s->quiet)
    fprintf(s->out,
            "stationary: Newton from the shape failed after %d iterations; walking along the "
            "branch in the half-length from L = %s (rate %s)\n",
            j->rep.newton.iterations, fmt_num(scene->digits, L0 / u, b1),
            fmt_num(scene->digits, r0 * u * u * u, b2));
  fflush(s->out);
  vf_stationary_walk_report wr;
  j->status = vf_stationary_walk_length(j->vel, j->vctx, &b, &r0, j->length * u, &j->o, &wr);
  if (j->status == VF_EDOMAIN || failed_but_not_cancelled(j)) return walk_failure(j, &wr, L0);
  if (!j->status) {
    j->sh = b;
    j->rate = r0;
    j->followed = 1;
    memset(&j->rep, 0, sizeof j->rep);
    j->rep.newton.iterations = wr.length_steps; /* the walk's solves */
    j->rep.max_normal_velocity = wr.max_normal_velocity;
    j->seq[0] = 0;
  }
  return GO_ON;
}

/* The command's error when no stage found the state. */
static int stationary_failure(stationary_job *j, double from) {
  vf_session *s = j->s;
  const vf_scene *scene = j->scene;
  progress_end(s, j->scene, j->status);
  if (j->followed || !isfinite(from) || from == scene->rate || j->length > 0.0)
    return cli_numeric(s, j->status, "Newton failed after %d iterations (residuals%s); shape kept",
                       j->rep.newton.iterations, j->seq);
  return cli_numeric(s, j->status,
                     "Newton failed, and so did the branch from the shape's own rate; "
                     "shape kept");
}

/* Why the state's resolution was not raised to the goals (0: it meets them). */
enum { RESOLVED, AT_NMAX, NEWTON_FAILED_FINER, NOT_FALLING, HARMONICS_FIXED };

/* The resolution at the solution: Newton solved the discrete problem, in which the
 * area and volume multipliers absorb the velocity the truncated tension series does
 * not conserve, so max |v.n| (falling spectrally with N) and the coefficient tail say
 * whether N suffices.  N is raised by half and Newton run again until max |v.n| is
 * below tol (kappa/(eta a^2)) and the tail below the scene's tail tolerance.  Returns
 * why it stopped short (RESOLVED: it did not); *raises counts the raises. */
static int raise_resolution(stationary_job *j, int *raises) {
  const vf_scene *scene = j->scene;
  const double vn_goal = scene->tol, tail_goal = scene_tail_tolerance(scene);
  const int nmax =
      scene->max_harmonics < VF_MAX_HARMONICS ? scene->max_harmonics : VF_MAX_HARMONICS;
  double vn_before = INFINITY, tail_before = INFINITY;
  *raises = 0;
  while (j->rep.max_normal_velocity > vn_goal || vf_dynamics_tail(&j->sh, 0.2) > tail_goal) {
    /* resample chose N: an override, said when not enough */
    if (scene->harmonics_fixed) return HARMONICS_FIXED;
    if (j->sh.n_harmonics >= nmax) return AT_NMAX;
    /* spectral convergence cuts both by far more than 4 a raise by half; where neither
     * falls so (long tubes near a fold: the floor of max |v.n| is set by more than the
     * series' truncation) more harmonics only cost */
    if (*raises > 0 && j->rep.max_normal_velocity > 0.25 * vn_before &&
        vf_dynamics_tail(&j->sh, 0.2) > 0.25 * tail_before)
      return NOT_FALLING;
    vn_before = j->rep.max_normal_velocity, tail_before = vf_dynamics_tail(&j->sh, 0.2);
    int n2 = (3 * j->sh.n_harmonics + 1) / 2;
    if (n2 > nmax) n2 = nmax;
    vf_shape finer = j->sh;
    vf_stationary_report r2;
    double rate2 = j->rate;
    int st2 = vf_shape_resample(&finer, n2);
    if (!st2) st2 = newton_solve(j, &finer, &rate2, &r2);
    if (st2) return NEWTON_FAILED_FINER;
    j->sh = finer, j->rate = rate2, j->rep = r2;
    (*raises)++;
  }
  return RESOLVED;
}

/* The state found becomes the scene's, with its report and, when its resolution falls
 * short of the goals, a warning that says why. */
static void report_state(stationary_job *j, int n_first, int raises, int unresolved) {
  vf_session *s = j->s;
  vf_scene *scene = j->scene;
  const double u = j->u, vn_goal = scene->tol, tail_goal = scene_tail_tolerance(scene);
  progress_end(s, scene, VF_OK);
  residual_text(&j->rep, j->seq, sizeof j->seq);
  scene->shape = j->sh;
  fprintf(s->out, "stationary: %d iterations, residuals%s, max |v.n| = %.3g, N=%d\n",
          j->rep.newton.iterations, j->seq, j->rep.max_normal_velocity * u * u, j->sh.n_harmonics);
  if (raises > 0 && !s->quiet)
    fprintf(s->out,
            "stationary: N raised from %d to %d for max |v.n| below %.1e and tail below %.1e\n",
            n_first, j->sh.n_harmonics, vn_goal, tail_goal);
  if (j->length > 0.0) {
    char b1[32];
    scene->rate = j->rate;
    fprintf(s->out, "stationary: at L = %.10g the rate is %s\n", j->length,
            fmt_num(scene->digits, j->rate * u * u * u, b1));
  }
  scene->stationary_rate = scene->rate;
  if (unresolved) {
    char msg[256];
    snprintf(msg, sizeof msg,
             "stationary: max |v.n| = %.2g and coefficient tail %.2g at N=%d, above %.1e and "
             "%.1e: the state is under-resolved (%s)",
             j->rep.max_normal_velocity, vf_dynamics_tail(&j->sh, 0.2), j->sh.n_harmonics, vn_goal,
             tail_goal,
             unresolved == AT_NMAX               ? "N is at nmax: set nmax"
             : unresolved == NEWTON_FAILED_FINER ? "Newton failed at 1.5 N"
             : unresolved == HARMONICS_FIXED     ? "N was set by resample: raise it, or let "
                                                   "stationary choose after a new shape"
                                                 : "they no longer fall as N is raised");
    cli_diag(s, "warning", msg);
  }
}

int cmd_stationary(vf_session *s, vf_scene *scene, vf_args *a) {
  if (!scene->have_shape) return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  stationary_job j = {.s = s, .scene = scene, .p = physics_for(s, scene), .u = 1.0};
  if (!j.p) return cli_error(s, "out of memory");
  if (arg_double_range(s, a, "length", 0.0, 1, INFINITY, 0, "half-length", &j.length) < 0 ||
      arg_finish(s, a) < 0)
    return CMD_ERROR;
  if (units(s, scene, &j.u)) return CMD_ERROR;
  apply_symmetry(scene);
  if (scene_resolve(s, scene, "stationary") != CMD_OK) return CMD_NUMERIC;
  stationary_options(scene, &j.o);
  j.sh = newton_start(j.p, scene);
  vf_task task = {.kind = VF_TASK_STATIONARY, .t0 = scene->t, .rate0 = scene->rate, .u = 1.0};
  units(s, scene, &task.u);
  progress_begin(s, scene, &task, &j.p->flow, &j.vel, &j.vctx, &j.o.jacobian);
  j.rate = scene->rate;
  j.status = newton_solve(&j, &j.sh, &j.rate, &j.rep);
  residual_text(&j.rep, j.seq, sizeof j.seq);
  double from = scene->stationary_rate;
  if (failed_but_not_cancelled(&j) && j.length == 0.0 && !isfinite(from))
    from = rate_of_own_length(&j, from);
  int r = GO_ON;
  if (failed_but_not_cancelled(&j) && j.length == 0.0 && isfinite(from) && from != scene->rate)
    r = follow_rate_branch(&j, from);
  else if (failed_but_not_cancelled(&j) && j.length > 0.0)
    r = walk_length_branch(&j);
  if (r != GO_ON) return r;
  if (j.status) return stationary_failure(&j, from);
  const int n_first = j.sh.n_harmonics;
  int raises;
  const int unresolved = raise_resolution(&j, &raises);
  report_state(&j, n_first, raises, unresolved);
  return CMD_OK;
}
