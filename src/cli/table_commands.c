/* vesiflow workbench: table, the tab-separated records of the physics commands (also
 * plot's data), and fit fold, the square-root laws of a saddle-node from them. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"
#include "barrier.h"
#include "diagnostics.h"
#include "physics.h"
#include "physics_commands.h"
#include "scene.h"
#include "session.h"

static const char *num(int digits, double x, char buf[32]) {
  return isfinite(x) ? fmt_num(digits, x, buf) : "-";
}

static int table_equilibria(vf_physics *p, const vf_scene *scene, FILE *f, double u, int digits) {
  table_units(f, scene,
              "v 1, e 1, sigma kappa/@^2, p kappa/@^3, L @, R @, Rmax @, L/R 1, N 1, residual 1");
  fprintf(f, "branch\tv\te\tsigma\tp\tL\tR\tRmax\tL/R\tN\tresidual\n");
  char b[9][32];
  for (int i = 0; i < p->n_equilibria; ++i) {
    const vf_equilibrium *q = &p->equilibria[i];
    fprintf(f, "%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%d\t%.3g\n",
            vf_equilibrium_branch_name(q->branch), num(digits, q->reduced_volume, b[0]),
            num(digits, q->e, b[1]), num(digits, q->tension * u * u, b[2]),
            num(digits, q->pressure * u * u * u, b[3]), num(digits, q->half_length / u, b[4]),
            num(digits, q->central_radius / u, b[5]), num(digits, q->max_radius / u, b[6]),
            num(digits, q->half_length / q->central_radius, b[7]), q->n_harmonics, q->residual);
  }
  return CMD_OK;
}

static int table_history(vf_physics *p, const vf_scene *scene, FILE *f, double u, int digits) {
  table_units(f, scene,
              "t eta @^3/kappa, L @, R @, Rmax @, e 1, sigma0 kappa/@^2, area_drift 1, "
              "volume_drift 1, vn kappa/(eta @^2), N 1, dt eta @^3/kappa");
  const double t3 = u * u * u;
  fprintf(f, "t\tL\tR\tRmax\te\tsigma0\tarea_drift\tvolume_drift\tvn\tN\tdt\tmethod\n");
  char b[9][32];
  for (int i = 0; i < p->n_history; ++i) {
    const vf_history_row *r = &p->history[i];
    fprintf(f, "%s\t%s\t%s\t%s\t%s\t%s\t%.3e\t%.3e\t%s\t%d\t%s\t%s\n", num(digits, r->t / t3, b[0]),
            num(digits, r->half_length / u, b[1]), num(digits, r->central_radius / u, b[2]),
            num(digits, r->max_radius / u, b[3]), num(digits, r->e, b[4]),
            num(digits, r->sigma0 * u * u, b[5]), r->area_drift, r->volume_drift,
            num(digits, r->max_normal_velocity * u * u, b[6]), r->n_harmonics,
            num(digits, r->dt / t3, b[7]), vf_stepper_method_name(r->method));
  }
  return CMD_OK;
}

static int table_branch(vf_physics *p, const vf_scene *scene, FILE *f, double u, int digits) {
  table_units(f, scene,
              "rate kappa/(eta @^3), L @, R @, Rmax @, e 1, sigma0 kappa/@^2, lambda_sym "
              "kappa/(eta @^3), lambda_asym kappa/(eta @^3), N 1");
  const double r3 = u * u * u;
  fprintf(f, "rate\tL\tR\tRmax\te\tsigma0\tlambda_sym\tlambda_asym\tstability\tpoint\tN\n");
  char b[8][32];
  for (int i = 0; i < p->n_branch; ++i) {
    const branch_row *r = &p->branch[i];
    const int unstable =
        (r->have_sym && r->lambda_sym > 0.0) || (r->have_asym && r->lambda_asym > 0.0);
    const int known = r->have_sym;
    fprintf(f, "%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%d\n", num(digits, r->rate * r3, b[0]),
            num(digits, r->L / u, b[1]), num(digits, r->R / u, b[2]),
            num(digits, r->Rmax / u, b[3]), num(digits, r->e, b[4]),
            num(digits, r->sigma0 * u * u, b[5]),
            r->have_sym ? num(digits, r->lambda_sym * r3, b[6]) : "-",
            r->have_asym ? num(digits, r->lambda_asym * r3, b[7]) : "-",
            /* a fold is marginal (its leading symmetric rate is zero, the computed
             * sign noise) unless an asymmetric mode grows there */
            !known                                                  ? "-"
            : r->is_fold && !(r->have_asym && r->lambda_asym > 0.0) ? "marginal"
            : unstable                                              ? "unstable"
            /* without asym only the symmetric modes were computed: say so */
            : r->have_asym ? "stable"
                           : "stable_sym",
            r->is_fold ? "fold" : "regular", r->harmonics);
  }
  return CMD_OK;
}

static int table_spectrum(vf_physics *p, const vf_scene *scene, FILE *f, double u, int digits) {
  table_units(f, scene, "k 1, re kappa/(eta @^3), im kappa/(eta @^3), error kappa/(eta @^3)");
  /* error: |lambda(N) - lambda(N2)| of the spectrum command, "-" without one */
  fprintf(f, "k\tre\tim\tparity\tkind\terror\n");
  if (!p->spectrum) return CMD_OK;
  char b1[32], b2[32], b3[32];
  const double r3 = u * u * u;
  for (int i = 0; i < p->spectrum->count; ++i) {
    const vf_mode *m = &p->spectrum->modes[i];
    fprintf(f, "%d\t%s\t%s\t%s\t%s\t%s\n", i, num(digits, m->re * r3, b1),
            num(digits, m->im * r3, b2), m->parity == VF_PARITY_SYM ? "sym" : "asym",
            m->kind == VF_MODE_TRANSLATION ? "translation" : "shape",
            p->spectrum_error_harmonics ? err_num(p->spectrum_error[i] * r3, b3) : "-");
  }
  return CMD_OK;
}

static int table_profile(vf_session *s, vf_scene *scene, vf_physics *p, FILE *f, double u) {
  vf_flow_info info;
  int st = physics_velocity(s, scene, &info);
  if (st) return cli_numeric(s, st, "profile: velocity evaluation");
  const vf_velocity_result *r = &p->flow.result;
  const vf_velocity_workspace *w = &p->flow.workspace;
  const int digits = scene->digits;
  /* the arc length from the upper pole by the core's quadrature of the speed (last, so
   * that the columns before it keep their places) */
  double *arc = malloc((size_t)r->n * sizeof *arc);
  if (!arc) return cli_error(s, "out of memory");
  st = vf_geometry_arc_length(&w->grid, &w->geo, w->grid.tau, r->n, arc);
  if (st) {
    free(arc);
    return cli_numeric(s, st, "profile: arc length");
  }
  table_units(f, scene,
              "tau 1, rho @, z @, H 1/@, sigma kappa/@^2, v_rho kappa/(eta @^2), v_z kappa/(eta "
              "@^2), v_n kappa/(eta @^2), s @");
  fprintf(f, "tau\trho\tz\tH\tsigma\tv_rho\tv_z\tv_n\ts\n");
  char b[9][32];
  for (int i = 0; i < r->n; ++i)
    fprintf(f, "%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n", num(digits, w->grid.tau[i], b[0]),
            num(digits, w->geo.rho[i] / u, b[1]), num(digits, w->geo.z[i] / u, b[2]),
            num(digits, w->geo.mean_curvature[i] * u, b[3]), num(digits, r->sigma[i] * u * u, b[4]),
            num(digits, r->v_rho[i] * u * u, b[5]), num(digits, r->v_z[i] * u * u, b[6]),
            num(digits, r->v_n[i] * u * u, b[7]), num(digits, arc[i] / u, b[8]));
  free(arc);
  return CMD_OK;
}

/* Normal displacement of mode K of the last spectrum (normalised to max |n.dR| = 1). */
static int table_mode(vf_session *s, const vf_scene *scene, vf_physics *p, const char *which,
                      FILE *f, int digits) {
  double x;
  const char *why;
  if (!which) return cli_error(s, "missing mode number K (see the k column of spectrum)");
  if (!parse_number(which, &x, &why)) return cli_error(s, "mode %.40s: %s", which, why);
  if (!(x >= 0.0 && x <= VF_SPECTRUM_MAX && x == floor(x)))
    return cli_error(s, "mode %.40s: K must be a whole number >= 0", which);
  if (!p->spectrum || p->spectrum->count == 0)
    return cli_error(s, "no spectrum yet (use spectrum)");
  const int k = (int)x, n = 200;
  if (k >= p->spectrum->count)
    return cli_error(s, "mode %d: the last spectrum has %d mode%s (K = 0..%d)", k,
                     p->spectrum->count, p->spectrum->count == 1 ? "" : "s",
                     p->spectrum->count - 1);
  double *tau = malloc(2 * n * sizeof *tau);
  if (!tau) return cli_error(s, "out of memory");
  /* the provider as it was for the spectrum */
  const vf_gauge_profile now = p->flow.gauge;
  flow_set_gauge(&p->flow, &p->spectrum_gauge);
  flow_set_gauge(&p->flow_compare, &p->spectrum_gauge);
  int st = vf_spectrum_mode_profile(vf_flow_velocity, &p->flow, &p->spectrum_shape,
                                    p->spectrum_rate, &p->spectrum_options, k, n, tau, tau + n);
  flow_set_gauge(&p->flow, &now);
  flow_set_gauge(&p->flow_compare, &now);
  if (!st)
    for (int i = 0; i < n; ++i)
      if (!isfinite(tau[i]) || !isfinite(tau[n + i])) st = VF_ENONFINITE;
  if (st) {
    free(tau);
    return cli_numeric(s, st, "mode %d", k);
  }
  table_units(f, scene, "tau 1, normal_displacement 1 (max |n . dR| = 1)");
  fprintf(f, "tau\tnormal_displacement\n");
  char b1[32], b2[32];
  for (int i = 0; i < n; ++i)
    fprintf(f, "%s\t%s\n", fmt_num(digits, tau[i], b1), fmt_num(digits, tau[n + i], b2));
  free(tau);
  return CMD_OK;
}

int physics_table(vf_session *s, vf_scene *scene, const char *what, const char *arg,
                  const field_request *field, FILE *f) {
  vf_physics *p = physics_for(s, scene);
  if (!p) return cli_error(s, "out of memory");
  double u;
  if (units(s, scene, &u)) return CMD_ERROR;
  if (strcmp(what, "profile") == 0 && !scene->have_shape)
    return cli_error(s, "table profile: no shape yet");
  if (strcmp(what, "equilibria") == 0) return table_equilibria(p, scene, f, u, scene->digits);
  if (strcmp(what, "history") == 0) return table_history(p, scene, f, u, scene->digits);
  if (strcmp(what, "branch") == 0) return table_branch(p, scene, f, u, scene->digits);
  if (strcmp(what, "spectrum") == 0) return table_spectrum(p, scene, f, u, scene->digits);
  if (strcmp(what, "profile") == 0) return table_profile(s, scene, p, f, u);
  if (strcmp(what, "mode") == 0) return table_mode(s, scene, p, arg, f, scene->digits);
  if (strcmp(what, "path") == 0) return barrier_table(s, scene, f, u);
  if (strcmp(what, "field") == 0 || strcmp(what, "line") == 0)
    return field_table(s, scene, &p->flow, field, f, u);
  return cli_error(s,
                   "unknown table '%.40s' (equilibria, profile, history, branch, spectrum, mode, "
                   "path, field, line)",
                   what);
}

int cmd_table(vf_session *s, vf_scene *scene, vf_args *a) {
  const char *what = NULL, *k = NULL, *file = NULL;
  field_request fq = {.n = 40, .zmin = NAN, .from = NAN, .to = NAN};
  if (arg_word(s, a,
               "table name (equilibria, profile, history, branch, spectrum, mode, path, field, "
               "line)",
               1, &what) < 0 ||
      (strcmp(what, "mode") == 0 && arg_word(s, a, "mode number K", 0, &k) < 0))
    return CMD_ERROR;
  if ((strcmp(what, "field") == 0 || strcmp(what, "line") == 0) &&
      field_args(s, a, what[0] == 'l', &fq) < 0)
    return CMD_ERROR;
  if (arg_word(s, a, "file", 0, &file) < 0 || arg_finish(s, a) < 0) return CMD_ERROR;
  char *text = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&text, &len);
  if (!f) return cli_error(s, "out of memory");
  int r = physics_table(s, scene, what, k, &fq, f);
  fclose(f);
  if (r == CMD_OK) {
    if (file) {
      char err[256];
      if (vf_file_write_atomic(file, text, len, err, sizeof err) != VF_OK)
        r = cli_error(s, "table %s: %s", what, err);
    } else {
      fwrite(text, 1, len, s->out);
    }
  }
  free(text);
  return r;
}

/* ---- fit fold: the square-root laws of a saddle-node ---- */

/* The half-width between the two sides of the fold at equal rate (vf_fit_fold_width):
 * needs neither L_c nor lambda_c, so it does not inherit the error of the fold's own
 * location.  Each side is paired with the other's interpolant, both ways. */
static void fit_fold_width(vf_session *s, const double *x, const double *yl, const double *yg,
                           const int *after, int m, double u) {
  double *w = malloc((size_t)(m > 0 ? m : 1) * 6 * sizeof *w);
  if (!w) return;
  double *xa = w, *la = w + m, *ga = w + 2 * m, *xb = w + 3 * m, *lb = w + 4 * m, *gb = w + 5 * m;
  int na = 0, nb = 0;
  for (int i = 0; i < m; ++i)
    if (after[i])
      xa[na] = x[i], la[na] = yl[i], ga[na++] = yg ? yg[i] : NAN;
    else
      xb[nb] = x[i], lb[nb] = yl[i], gb[nb++] = yg ? yg[i] : NAN;
  if (na < 3 || nb < 3) {
    fprintf(s->out,
            "  (no half-width fit: %d and %d points on the two sides, need 3 each; "
            "continue ... beyond=W goes on past the fold)\n",
            nb, na);
    free(w);
    return;
  }
  char b1[32];
  const char *name[2] = {"|L_u - L_s|/2", "|lambda_u - lambda_s|/2"};
  for (int q = 0; q < (yg ? 2 : 1); ++q) {
    const double *ya = q ? ga : la, *yb = q ? gb : lb;
    double beta[2], err[2], pre[2];
    int pairs[2] = {0, 0};
    const int s0 = vf_fit_fold_width(xa, ya, na, xb, yb, nb, &beta[0], &err[0], &pre[0], &pairs[0]);
    const int s1 = vf_fit_fold_width(xb, yb, nb, xa, ya, na, &beta[1], &err[1], &pre[1], &pairs[1]);
    if (s0 && s1) continue;
    /* either side paired with the other one's interpolant: the mean, with half the
     * difference between the two added to the error (how much the pairing matters) */
    const double b = !s0 && !s1 ? 0.5 * (beta[0] + beta[1]) : (!s0 ? beta[0] : beta[1]);
    const double d = !s0 && !s1 ? 0.5 * fabs(beta[0] - beta[1]) : 0.0;
    const double e0 = !s0 && !s1 ? fmax(err[0], err[1]) : (!s0 ? err[0] : err[1]);
    const double e = sqrt(e0 * e0 + d * d);
    const double a = !s0 ? pre[0] : pre[1];
    fprintf(s->out,
            "half-width %s = %s (1 - rate/rate_c)^beta: beta = %.4f +- %.4f (%d and %d pairs; "
            "no %s_c needed)\n",
            name[q], fmt_num(s->scene.digits, q ? a * u * u * u : a / u, b1), b, e, pairs[0],
            pairs[1], q ? "lambda" : "L");
  }
  free(w);
}

/* fit fold lengths [d=D] [n=K] [asym]: the square-root laws from pairs of stationary
 * states at fixed half-length on the two sides of the fold, L = L_c (1 -+ d_k),
 * d_k = D 2^k (k < K), each solved with the rate free (vf_stationary_solve_length) at
 * the fold's N and gauge.  Near a saddle-node rate_c - rate = a dL^2 + b dL^3 + O(dL^4)
 * and lambda = c dL + e dL^2 + O(dL^3), so the pair means
 *   rate_k = (rate(+) + rate(-)) / 2 = rate_c - a dL^2 (1 + O(dL^2)),
 *   lambda_k = (lambda(+) - lambda(-)) / 2 = c dL (1 + O(dL^2))
 * cancel the odd orders that bias a fit along one branch, and the differences
 * rate_k - rate_(k+1) = 3 a dL_k^2 (1 + O(dL^2)) remove rate_c itself: a fold rate
 * that is off by 1e-9 would bend the smallest pairs (1 - rate/rate_c ~ 1e-6 there).
 * The slope beta of log(rate_k - rate_(k+1)) against log d gives the exponent of
 * |L - L_c| against 1 - rate/rate_c, 1/beta (1/2 at a saddle-node), and the slope of
 * log lambda_k over beta that of the growth rate (1/2).  From 5 points on the fits carry
 * the even corrections c d^2 + c' d^4 of the pair means, and each error combines the
 * standard error with the change of the exponent by the second of them; with fewer,
 * plain fits.  asym: also
 * the leading asymmetric growth rate of each stable-side state (the paper's claim that it stays
 * negative up to the fold). */
typedef struct length_pair {
  double d, L[2], rate[2], lambda[2], lambda_asym;
  int have_asym;
} length_pair;

/* The exponent of |y| against d over the first m pairs: with the even corrections of
 * the pair means and their truncation error from 5 points on (vf_fit_power_law_even;
 * with 4 its one degree of freedom would not measure the error), else the plain fit. */
static int pair_exponent(const double *x, const double *y, int m, double *beta, double *err,
                         double *pre) {
  if (m >= 5) return vf_fit_power_law_even(x, y, m, beta, err, pre);
  return vf_fit_power_law(x, y, m, 0.0, beta, err, pre);
}

static int fit_fold_lengths(vf_session *s, vf_physics *p, double d0, int K, int asym, double u) {
  length_pair pr[8];
  vf_stationary_branch_options o;
  branch_options(p->fold_ds, p->fold_area, p->fold_volume, INFINITY, 1, &o);
  flow_set_gauge(&p->flow, &p->fold_gauge); /* the gauge of the fold's shape */
  flow_set_gauge(&p->flow_compare, &p->fold_gauge);
  const double Lc = p->fold_L, rc = p->fold_rate;
  char b[7][32];
  fprintf(s->out,
          "fit fold lengths: pairs at L = L_c (1 -+ d) about the fold at N=%d (L_c = %s, "
          "rate_c = %s)\n",
          p->fold_harmonics, fmt_num(s->scene.digits, Lc / u, b[0]),
          fmt_num(s->scene.digits, rc * u * u * u, b[1]));
  fprintf(s->out,
          "d\tL_stable\trate_stable\tlambda_stable\tL_unstable\trate_unstable\t"
          "lambda_unstable%s\n",
          asym ? "\tlambda_asym_stable" : "");
  vf_shape prev[2] = {p->fold_shape, p->fold_shape}; /* the last state of each side */
  double prev_rate[2] = {rc, rc};
  for (int k = 0; k < K; ++k) {
    length_pair *q = &pr[k];
    q->d = d0 * ldexp(1.0, k);
    q->have_asym = 0;
    for (int side = 0; side < 2; ++side) { /* 0: the stable side, shorter */
      vf_shape sh = prev[side];
      double rate = prev_rate[side];
      q->L[side] = Lc * (side ? 1.0 + q->d : 1.0 - q->d);
      int st = vf_stationary_solve_length(vf_flow_velocity, &p->flow, &sh, &rate, q->L[side],
                                          &o.stationary, NULL);
      if (st) { /* Newton from the last pair fails (v = 0.5 at d = 0.008): walk from it along
                 * the branch in L, each step from the tangent's predictor */
        sh = prev[side];
        rate = prev_rate[side];
        st = vf_stationary_walk_length(vf_flow_velocity, &p->flow, &sh, &rate, q->L[side],
                                       &o.stationary, NULL);
      }
      if (!st) st = leading_rate(p, &sh, rate, VF_PARITY_SYM, NULL, &q->lambda[side]);
      if (!st && asym && side == 0) {
        st = leading_rate(p, &sh, rate, VF_PARITY_ASYM, NULL, &q->lambda_asym);
        q->have_asym = !st;
      }
      if (st)
        return cli_numeric(s, st, "fit fold lengths: no stationary state at L = %s",
                           fmt_num(s->scene.digits, q->L[side] / u, b[0]));
      q->rate[side] = rate;
      prev[side] = sh;
      prev_rate[side] = rate;
    }
    fprintf(s->out, "%.6g\t%s\t%s\t%s\t%s\t%s\t%s", q->d,
            fmt_num(s->scene.digits, q->L[0] / u, b[0]),
            fmt_num(s->scene.digits, q->rate[0] * u * u * u, b[1]),
            fmt_num(s->scene.digits, q->lambda[0] * u * u * u, b[2]),
            fmt_num(s->scene.digits, q->L[1] / u, b[3]),
            fmt_num(s->scene.digits, q->rate[1] * u * u * u, b[4]),
            fmt_num(s->scene.digits, q->lambda[1] * u * u * u, b[5]));
    if (asym) fprintf(s->out, "\t%s", fmt_num(s->scene.digits, q->lambda_asym * u * u * u, b[6]));
    fputc('\n', s->out);
    fflush(s->out);
  }
  double d[8], dr[8], lam[8];
  for (int k = 0; k < K; ++k) {
    d[k] = pr[k].d;
    lam[k] = 0.5 * (pr[k].lambda[1] - pr[k].lambda[0]);
    if (k + 1 < K)
      dr[k] = 0.5 * (pr[k].rate[0] + pr[k].rate[1]) - 0.5 * (pr[k + 1].rate[0] + pr[k + 1].rate[1]);
    if (!(lam[k] > 0.0) || (k + 1 < K && !(dr[k] > 0.0)))
      return cli_numeric(s, VF_EDOMAIN,
                         "fit fold lengths: at d = %g the pairs do not straddle a fold (the mean "
                         "rate does not fall with d, or the growth rates are not of opposite "
                         "sign)",
                         pr[k].d);
  }
  double beta, err, pre, bl, el, pl;
  int st = pair_exponent(d, dr, K - 1, &beta, &err, &pre);
  if (!st) st = pair_exponent(d, lam, K, &bl, &el, &pl);
  if (st) return cli_numeric(s, st, "fit fold lengths: the fits");
  fprintf(s->out,
          "|L - L_c| ~ (1 - rate/rate_c)^nu from the pair means: nu = %.6f +- %.2g (rate "
          "differences ~ d^%.5f over %d pairs; saddle-node: 1/2)\n",
          1.0 / beta, err / (beta * beta), beta, K);
  const double mu = bl / beta, emu = mu * hypot(el / bl, err / beta);
  fprintf(s->out,
          "|lambda_sym| ~ (1 - rate/rate_c)^nu from the pair means: nu = %.6f +- %.2g "
          "(lambda ~ d^%.5f; saddle-node: 1/2)\n",
          mu, emu, bl);
  if (asym) {
    int negative = 0;
    for (int k = 0; k < K; ++k) negative += pr[k].have_asym && pr[k].lambda_asym < 0.0;
    fprintf(s->out, "lambda_asym < 0 at %d of the %d stable-side states\n", negative, K);
  }
  return CMD_OK;
}

int cmd_fit(vf_session *s, vf_scene *scene, vf_args *a) {
  vf_physics *p = physics_for(s, scene);
  if (!p) return cli_error(s, "out of memory");
  const char *what = NULL;
  double window = 0.1, d0 = 0.001;
  int K = 6;
  if (arg_word(s, a, "what to fit (fold)", 1, &what) < 0) return CMD_ERROR;
  const int lengths = arg_flag(s, a, "lengths"), asym = arg_flag(s, a, "asym");
  const int rw =
      arg_double_range(s, a, "window", 0.0, 1, 1.0, 0, "window in 1 - rate/rate_c", &window);
  const int rd = arg_double_range(s, a, "d", 0.0, 1, 0.05, 0, "relative half-length step", &d0);
  const int rn = arg_int_range(s, a, "n", 4, 8, "number of pairs", &K);
  if (rw < 0 || rd < 0 || rn < 0 || arg_finish(s, a) < 0) return CMD_ERROR;
  if (strcmp(what, "fold") != 0) return cli_error(s, "can only fit 'fold', not '%.40s'", what);
  if (!lengths && (rd > 0 || rn > 0 || asym))
    return cli_error(s, "d=, n= and asym apply to fit fold lengths only");
  if (lengths && rw > 0) return cli_error(s, "window= applies to the branch fit, not to lengths");
  if (!p->have_fold) return cli_error(s, "no fold on the last branch (use continue rate TO)");
  double u;
  if (units(s, scene, &u)) return CMD_ERROR;
  if (lengths) {
    if (d0 * ldexp(1.0, K - 1) >= 0.5)
      return cli_error(s, "d=%g with n=%d reaches beyond half of L_c", d0, K);
    return fit_fold_lengths(s, p, d0, K, asym, u);
  }
  /* points on both sides of the fold (stable and unstable branch) within the window,
   * at the fold's own N only: near the fold 1 - rate/rate_c is smaller than the
   * difference the resolution makes to the rate (docs/performance.md, folds), so
   * points of a branch whose N was raised along the way (continue ... refine) would
   * bend the fit */
  double x[BRANCH_MAX > 4096 ? 4096 : BRANCH_MAX], yl[4096], yg[4096];
  int m = 0, mg = 0, other_n = 0;
  double lam_c = NAN;
  const int fold_row = p->fold_row;
  if (p->branch[fold_row].have_sym) lam_c = p->branch[fold_row].lambda_sym;
  int after[4096]; /* the side of the fold: after it along the branch, or before */
  for (int i = 0; i < p->n_branch && m < 4096; ++i) {
    const branch_row *r = &p->branch[i];
    if (r->is_fold) continue;
    const double d = 1.0 - r->rate / p->fold_rate;
    if (!(d > 0.0 && d <= window)) continue;
    if (r->harmonics != p->fold_harmonics) {
      other_n++;
      continue;
    }
    x[m] = d;
    yl[m] = r->L;
    after[m] = i > fold_row;
    if (r->have_sym) yg[mg++] = r->lambda_sym;
    ++m;
  }
  if (m < 3 && other_n > 0)
    return cli_error(s,
                     "fit fold: %d branch points at the fold's N=%d within 1 - rate/rate_c <= %g "
                     "(need 3; %d more are at other N, which would bend the fit): continue "
                     "from the fold at fixed N (without refine) on both sides first",
                     m, p->fold_harmonics, window, other_n);
  if (m < 3)
    return cli_error(s,
                     "fit fold: %d branch points within 1 - rate/rate_c <= %g (need 3; "
                     "continue with a smaller ds or widen window=)",
                     m, window);
  double beta, err, pre, cb, ce, cc;
  int st = vf_fit_power_law(x, yl, m, p->fold_L, &beta, &err, &pre);
  if (st) return cli_numeric(s, st, "fit of L - L_c");
  char b1[32];
  fprintf(s->out,
          "|L - L_c| = %s (1 - rate/rate_c)^beta: beta = %.4f +- %.4f (%d points at N=%d; "
          "saddle-node: 1/2)\n",
          fmt_num(scene->digits, pre / u, b1), beta, err, m, p->fold_harmonics);
  if (other_n > 0)
    fprintf(s->out, "  (%d points at other N left out: only the fold's resolution is fitted)\n",
            other_n);
  if (m >= 4 && vf_fit_power_law_corrected(x, yl, m, p->fold_L, &cb, &ce, &pre, &cc) == VF_OK)
    fprintf(s->out, "  with the normal form's correction: beta = %.4f +- %.4f\n", cb, ce);
  if (mg == m && isfinite(lam_c)) {
    st = vf_fit_power_law(x, yg, mg, lam_c, &beta, &err, &pre);
    if (!st)
      fprintf(s->out, "|lambda - lambda_c| = %s (1 - rate/rate_c)^beta: beta = %.4f +- %.4f\n",
              fmt_num(scene->digits, pre * u * u * u, b1), beta, err);
    if (!st && mg >= 4 &&
        vf_fit_power_law_corrected(x, yg, mg, lam_c, &cb, &ce, &pre, &cc) == VF_OK)
      fprintf(s->out, "  with the normal form's correction: beta = %.4f +- %.4f\n", cb, ce);
  }
  fit_fold_width(s, x, yl, mg == m ? yg : NULL, after, m, u);
  return CMD_OK;
}
