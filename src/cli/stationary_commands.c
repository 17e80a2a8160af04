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

/* Newton's residuals as text, for the report. */
static void residual_text(const vf_stationary_report *rep, char *seq, size_t n) {
  seq[0] = 0;
  for (int i = 0; i < rep->newton.n_residuals; ++i) {
    size_t len = strlen(seq);
    snprintf(seq + len, n - len, " %.2e", rep->newton.residual[i]);
  }
}

int cmd_stationary(vf_session *s, vf_scene *scene, vf_args *a) {
  if (!scene->have_shape) return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  vf_physics *p = physics_for(s, scene);
  if (!p) return cli_error(s, "out of memory");
  double length = 0.0, u = 1.0;
  if (arg_double_range(s, a, "length", 0.0, 1, INFINITY, 0, "half-length", &length) < 0 ||
      arg_finish(s, a) < 0)
    return CMD_ERROR;
  if (units(s, scene, &u)) return CMD_ERROR;
  apply_symmetry(scene);
  if (scene_resolve(s, scene, "stationary") != CMD_OK) return CMD_NUMERIC;
  vf_stationary_options o;
  stationary_options(scene, &o);
  vf_stationary_report rep;
  vf_shape sh = newton_start(p, scene);
  vf_task task = {.kind = VF_TASK_STATIONARY, .t0 = scene->t, .rate0 = scene->rate, .u = 1.0};
  units(s, scene, &task.u);
  vf_velocity_fn vel;
  void *vctx;
  progress_begin(s, scene, &task, &p->flow, &vel, &vctx, &o.jacobian);
  double rate = scene->rate;
  /* length=L: the half-length held (in the scene's unit), the rate free */
  int st = length > 0.0 ? vf_stationary_solve_length(vel, vctx, &sh, &rate, length * u, &o, &rep)
                        : vf_stationary_solve(vel, vctx, &sh, scene->rate, &o, &rep);
  char seq[512];
  residual_text(&rep, seq, sizeof seq);
  /* Newton from the shape alone fails far from the state (0.9 rate_c from the
   * equilibrium): the branch from the rate where the shape is known to be stationary
   * reaches it, by the continuation of `continue` with N following the tail. */
  int followed = 0;
  double from = scene->stationary_rate;
  if (st && st != VF_ECANCELLED && length == 0.0 && !isfinite(from)) {
    /* a shape of unknown history (loaded, or set by hand): the rate at which a state of
     * its half-length is stationary, by Newton with that length held (regular through a
     * fold), is where its branch is known */
    vf_shape b = scene->shape;
    double L, r0 = scene->rate;
    vf_stationary_report r2;
    if (vf_pulling_length(&b, &L) == VF_OK &&
        vf_stationary_solve_length(vel, vctx, &b, &r0, L, &o, &r2) == VF_OK && isfinite(r0))
      from = fabs(r0) < 1e-10 ? 0.0 : r0; /* a shape at rest: its rate is zero to round-off */
  }
  if (st && st != VF_ECANCELLED && length == 0.0 && isfinite(from) && from != scene->rate) {
    char b1[32], b2[32];
    if (!s->quiet)
      fprintf(s->out,
              "stationary: Newton from the shape failed after %d iterations (residuals%s); "
              "following the branch from rate %s to %s\n",
              rep.newton.iterations, seq, fmt_num(scene->digits, from * u * u * u, b1),
              fmt_num(scene->digits, scene->rate * u * u * u, b2));
    fflush(s->out);
    vf_shape b = scene->shape;
    double rate_c = NAN;
    st = branch_to(scene, &p->flow, &b, from, scene->rate, 1, &rate_c);
    if (st == VF_EDOMAIN) {
      progress_end(s, scene, st);
      return cli_numeric_text(s,
                              "no stationary state at rate %s on this branch: it turns back at "
                              "a fold at rate %s (shape kept)",
                              fmt_num(scene->digits, scene->rate * u * u * u, b2),
                              fmt_num(scene->digits, rate_c * u * u * u, b1));
    }
    if (!st) {
      sh = b;
      st = vf_stationary_solve(vel, vctx, &sh, scene->rate, &o, &rep);
      residual_text(&rep, seq, sizeof seq);
      followed = 1;
    }
  }
  if (st && st != VF_ECANCELLED && length > 0.0) {
    /* Newton at the far length from the shape alone fails: the branch walked in the
     * half-length from the shape's own, where the shape is (or is near) stationary */
    vf_shape b = scene->shape;
    double r0 = isfinite(scene->stationary_rate) ? scene->stationary_rate : scene->rate, L0;
    vf_pulling_length(&b, &L0);
    char b1[32], b2[32];
    if (!s->quiet)
      fprintf(s->out,
              "stationary: Newton from the shape failed after %d iterations; walking along the "
              "branch in the half-length from L = %s (rate %s)\n",
              rep.newton.iterations, fmt_num(scene->digits, L0 / u, b1),
              fmt_num(scene->digits, r0 * u * u * u, b2));
    fflush(s->out);
    vf_stationary_walk_report wr;
    st = vf_stationary_walk_length(vel, vctx, &b, &r0, length * u, &o, &wr);
    if (st == VF_EDOMAIN) {
      progress_end(s, scene, st);
      char b3[32], b4[32];
      return cli_numeric_text(
          s,
          "the walk in the half-length from L = %s reached L = %s at rate %s, where the rate "
          "grows without bound (the branch's L has a limit as the rate grows): no stationary "
          "state of this branch at L = %s (shape kept); to hold the shape there by a force: "
          "pull length=%s",
          fmt_num(scene->digits, L0 / u, b1), fmt_num(scene->digits, wr.reached_length / u, b2),
          fmt_num(scene->digits, wr.reached_rate * u * u * u, b3),
          fmt_num(scene->digits, length, b4), fmt_num(scene->digits, length, b4));
    }
    if (st && st != VF_ECANCELLED && !isfinite(wr.reached_length)) {
      progress_end(s, scene, st);
      return cli_numeric_text(
          s,
          "Newton found no stationary state at the shape's own half-length L = %s to walk from "
          "(a shape held by a force or far from any stationary state): no state at L = %s "
          "(shape kept)",
          fmt_num(scene->digits, L0 / u, b1), fmt_num(scene->digits, length, b2));
    }
    if (st && st != VF_ECANCELLED) {
      progress_end(s, scene, st);
      char b3[32], b4[32];
      return cli_numeric_text(
          s,
          "the walk in the half-length from L = %s reached L = %s at rate %s and no further "
          "(%d solves, the last step halved five times): no stationary state of this branch at "
          "L = %s (shape kept); to hold the shape there by a force: pull length=%s",
          fmt_num(scene->digits, L0 / u, b1), fmt_num(scene->digits, wr.reached_length / u, b2),
          fmt_num(scene->digits, wr.reached_rate * u * u * u, b3), wr.length_steps,
          fmt_num(scene->digits, length, b4), fmt_num(scene->digits, length, b4));
    }
    if (!st) {
      sh = b;
      rate = r0;
      followed = 1;
      memset(&rep, 0, sizeof rep);
      rep.newton.iterations = wr.length_steps; /* the walk's solves */
      rep.max_normal_velocity = wr.max_normal_velocity;
      seq[0] = 0;
    }
  }
  if (st) {
    progress_end(s, scene, st);
    if (followed || !isfinite(from) || from == scene->rate || length > 0.0)
      return cli_numeric(s, st, "Newton failed after %d iterations (residuals%s); shape kept",
                         rep.newton.iterations, seq);
    return cli_numeric(s, st,
                       "Newton failed, and so did the branch from the shape's own rate; "
                       "shape kept");
  }
  /* The resolution at the solution: Newton solved the discrete problem, in which the
   * area and volume multipliers absorb the velocity the truncated tension series does
   * not conserve, so max |v.n| (falling spectrally with N) and the coefficient tail say
   * whether N suffices.  N is raised by half and Newton run again until max |v.n| is
   * below tol (kappa/(eta a^2)) and the tail below the scene's tail tolerance. */
  const double vn_goal = scene->tol, tail_goal = scene_tail_tolerance(scene);
  const int nmax =
      scene->max_harmonics < VF_MAX_HARMONICS ? scene->max_harmonics : VF_MAX_HARMONICS;
  const int n_first = sh.n_harmonics;
  int raises = 0, unresolved = 0;
  double vn_before = INFINITY, tail_before = INFINITY;
  while (rep.max_normal_velocity > vn_goal || vf_dynamics_tail(&sh, 0.2) > tail_goal) {
    if (scene->harmonics_fixed) { /* resample chose N: an override, said when not enough */
      unresolved = 4;
      break;
    }
    if (sh.n_harmonics >= nmax) {
      unresolved = 1;
      break;
    }
    /* spectral convergence cuts both by far more than 4 a raise by half; where neither
     * falls so (long tubes near a fold: the floor of max |v.n| is set by more than the
     * series' truncation) more harmonics only cost */
    if (raises > 0 && rep.max_normal_velocity > 0.25 * vn_before &&
        vf_dynamics_tail(&sh, 0.2) > 0.25 * tail_before) {
      unresolved = 3;
      break;
    }
    vn_before = rep.max_normal_velocity, tail_before = vf_dynamics_tail(&sh, 0.2);
    int n2 = (3 * sh.n_harmonics + 1) / 2;
    if (n2 > nmax) n2 = nmax;
    vf_shape finer = sh;
    vf_stationary_report r2;
    double rate2 = rate;
    int st2 = vf_shape_resample(&finer, n2);
    if (!st2)
      st2 = length > 0.0
                ? vf_stationary_solve_length(vel, vctx, &finer, &rate2, length * u, &o, &r2)
                : vf_stationary_solve(vel, vctx, &finer, rate, &o, &r2);
    if (st2) {
      unresolved = 2;
      break;
    }
    sh = finer, rate = rate2, rep = r2;
    raises++;
  }
  progress_end(s, scene, VF_OK);
  residual_text(&rep, seq, sizeof seq);
  scene->shape = sh;
  fprintf(s->out, "stationary: %d iterations, residuals%s, max |v.n| = %.3g, N=%d\n",
          rep.newton.iterations, seq, rep.max_normal_velocity * u * u, sh.n_harmonics);
  if (raises > 0 && !s->quiet)
    fprintf(s->out,
            "stationary: N raised from %d to %d for max |v.n| below %.1e and tail below %.1e\n",
            n_first, sh.n_harmonics, vn_goal, tail_goal);
  if (length > 0.0) {
    char b1[32];
    scene->rate = rate;
    fprintf(s->out, "stationary: at L = %.10g the rate is %s\n", length,
            fmt_num(scene->digits, rate * u * u * u, b1));
  }
  scene->stationary_rate = scene->rate;
  if (unresolved) {
    char msg[256];
    snprintf(msg, sizeof msg,
             "stationary: max |v.n| = %.2g and coefficient tail %.2g at N=%d, above %.1e and "
             "%.1e: the state is under-resolved (%s)",
             rep.max_normal_velocity, vf_dynamics_tail(&sh, 0.2), sh.n_harmonics, vn_goal,
             tail_goal,
             unresolved == 1   ? "N is at nmax: set nmax"
             : unresolved == 2 ? "Newton failed at 1.5 N"
             : unresolved == 4 ? "N was set by resample: raise it, or let stationary choose "
                                 "after a new shape"
                               : "they no longer fall as N is raised");
    cli_diag(s, "warning", msg);
  }
  return CMD_OK;
}
