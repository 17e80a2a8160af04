/* vesiflow workbench: spectrum, the growth rates of the linearised dynamics at a
 * stationary state, with the error of each from a second resolution. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"
#include "diagnostics.h"
#include "physics.h"
#include "physics_commands.h"
#include "scene.h"
#include "session.h"

/* The error estimate of each growth rate of `sp`: the spectrum again at 1.5 N, at
 * the stationary state of that resolution (Newton from the resampled shape, the
 * reference area and volume), each mode matched to the nearest one of its parity
 * there; err[i] = |lambda_i(N) - lambda_match(1.5 N)|, NAN when not available.
 * Returns the second N, or 0 if the second resolution could not be computed. */
static int spectrum_errors(vf_physics *p, const vf_scene *scene, const vf_shape *g,
                           const vf_spectrum_options *o, const vf_spectrum *sp, double *err) {
  for (int i = 0; i < sp->count; ++i) err[i] = NAN;
  int n2 = (3 * g->n_harmonics + 1) / 2;
  if (n2 > VF_MAX_HARMONICS) n2 = VF_MAX_HARMONICS;
  vf_shape g2 = *g;
  if (n2 <= g->n_harmonics || vf_shape_resample(&g2, n2) != VF_OK) return 0;
  vf_stationary_options so;
  stationary_options(scene, &so);
  /* the resampled state is within the truncation error of the solution: chord
   * steps with its Jacobian converge there, one Jacobian instead of two or three */
  so.newton.chord = 1;
  vf_stationary_report sr;
  if (vf_stationary_solve(vf_flow_velocity, &p->flow, &g2, scene->rate, &so, &sr) != VF_OK)
    return 0;
  vf_spectrum *sp2 = malloc(sizeof *sp2);
  if (!sp2) return 0;
  vf_spectrum_options o2 = *o;
  o2.jacobian_matrix = NULL;
  int st = vf_spectrum_compute(vf_flow_velocity, &p->flow, &g2, scene->rate, &o2, sp2);
  if (!st)
    for (int i = 0; i < sp->count; ++i) {
      const vf_mode *m = &sp->modes[i];
      for (int j = 0; j < sp2->count; ++j) {
        const vf_mode *q = &sp2->modes[j];
        if (q->parity != m->parity || q->kind != m->kind) continue;
        const double d = hypot(q->re - m->re, q->im - m->im);
        if (!(d >= err[i])) err[i] = d; /* NAN compares false: the first match */
      }
    }
  free(sp2);
  return st ? 0 : n2;
}

int cmd_spectrum(vf_session *s, vf_scene *scene, vf_args *a) {
  if (!scene->have_shape) return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  vf_physics *p = physics_for(s, scene);
  if (!p) return cli_error(s, "out of memory");
  int k = 8, parity = -1;
  const char *which = NULL;
  /* The error column is the default (each growth rate with its estimate from a
   * second resolution); `noerror` skips the second resolution, `error` is
   * accepted for scripts written when it was opt-in. */
  const int error_word = arg_flag(s, a, "error"), no_error = arg_flag(s, a, "noerror");
  if (error_word < 0 || no_error < 0) return CMD_ERROR;
  if (error_word && no_error) return cli_error(s, "give either error or noerror, not both");
  const int with_error = !no_error;
  if (arg_word(s, a, "parity", 0, &which) < 0 ||
      arg_int_range(s, a, "n", 1, VF_SPECTRUM_MAX, "number of modes", &k) < 0 ||
      arg_finish(s, a) < 0)
    return CMD_ERROR;
  if (which && strcmp(which, "sym") == 0)
    parity = VF_PARITY_SYM;
  else if (which && strcmp(which, "asym") == 0)
    parity = VF_PARITY_ASYM;
  else if (which && strcmp(which, "all") != 0)
    return cli_error(s, "unknown parity '%.40s' (sym, asym or all)", which);
  {
    /* the error column solves again at 1.5 N; the asymmetric modes are in the general space */
    const int n1 = scene->shape.n_harmonics, n15 = (3 * n1 + 1) / 2;
    const int n = with_error && n15 > n1 ? (n15 < VF_MAX_HARMONICS ? n15 : VF_MAX_HARMONICS) : n1;
    const int sym = parity == VF_PARITY_SYM && scene->shape.symmetric;
    char what[96];
    snprintf(what, sizeof what, "N=%d (%s, %s subspace)", n,
             with_error ? "1.5 N of the error column" : "the shape's",
             sym ? "symmetric" : "general");
    const int r =
        physics_memory_check_bytes(s, vf_memory_estimate_spectrum(n, sym), what,
                                   with_error ? "lower N (resample), noerror or raise the limit"
                                              : "lower N (resample) or raise the limit");
    if (r != CMD_OK) return r;
  }
  double u;
  if (units(s, scene, &u)) return CMD_ERROR;
  if (!p->spectrum) p->spectrum = malloc(sizeof *p->spectrum);
  if (!p->spectrum) return cli_error(s, "out of memory");
  vf_spectrum_options o;
  vf_spectrum_options_default(&o);
  o.jacobian = vf_flow_jacobian;
  o.parity = parity;
  o.gauge_rate = p->flow.gauge_rate;
  o.compare_ctx = &p->flow_compare;
  o.compare_gauge_rate = p->flow_compare.gauge_rate;
  vf_shape g = scene->shape;
  if (parity != VF_PARITY_SYM) g.symmetric = 0;
  vf_flow_info info;
  vf_shape ds;
  int st = vf_flow_velocity(&p->flow, &g, scene->rate, &ds, &info);
  /* At a stationary state of the discrete problem the area and volume multipliers
   * absorb what the truncated tension series fails to conserve, so max |v.n| there
   * measures the resolution; far from one, it measures the distance. */
  if (!st && info.max_normal_velocity > 1e-6)
    fprintf(s->out,
            "# warning: max |v.n| = %.3g: not a stationary state (run stationary), or one that "
            "N = %d does not resolve (raise N with resample)\n",
            info.max_normal_velocity * u * u, g.n_harmonics);
  if (!st) st = vf_spectrum_compute(vf_flow_velocity, &p->flow, &g, scene->rate, &o, p->spectrum);
  if (st) return cli_numeric(s, st, "at rate %g", scene->rate);
  p->spectrum_rate = scene->rate;
  p->spectrum_shape = g;
  p->spectrum_options = o;
  scene_gauge_profile(scene, &p->spectrum_gauge);
  double *err = p->spectrum_error;
  for (int i = 0; i < VF_SPECTRUM_MAX; ++i) err[i] = NAN;
  int n2 = 0;
  if (with_error) {
    n2 = spectrum_errors(p, scene, &g, &o, p->spectrum, err);
    if (n2)
      fprintf(s->out, "# error: |lambda(N=%d) - lambda(N=%d)| at the stationary state of each\n",
              g.n_harmonics, n2);
    else
      fprintf(s->out, "# warning: no second resolution (the stationary state at 1.5 N was not "
                      "found): no error estimate\n");
  }
  p->spectrum_error_harmonics = n2;
  if (p->spectrum->count == 0) {
    /* An empty table needs its reason: every eigen-direction was dropped as a gauge
     * mode, either without normal displacement or moving with the tangential gauge. */
    vf_observables ob;
    const int sphere = vf_geometry_observables(&g, 0, &ob) == VF_OK && ob.reduced_volume > 1 - 1e-9;
    if (sphere)
      fprintf(s->out,
              "# no modes: at the sphere (v = 1) every perturbation keeps area and volume to "
              "first order, so the linearisation leaves the tension undetermined; its %d "
              "eigen-directions either move no surface normally or change with the tangential "
              "gauge, and all were dropped as gauge modes.  A near-sphere has modes: "
              "spheroid v=0.99; stationary; spectrum\n",
              p->spectrum->gauge_modes_removed);
    else
      fprintf(s->out,
              "# no modes: all %d eigen-directions were dropped as gauge modes (no normal "
              "displacement, or a growth rate that changes with the tangential gauge)%s\n",
              p->spectrum->gauge_modes_removed, parity >= 0 ? " or are of the other parity" : "");
  }
  fprintf(s->out, "k\tre\tim\tparity\tkind%s\n", with_error ? "\terror" : "");
  char b1[32], b2[32], b3[32];
  for (int i = 0; i < p->spectrum->count && i < k; ++i) {
    const vf_mode *m = &p->spectrum->modes[i];
    fprintf(s->out, "%d\t%s\t%s\t%s\t%s", i, fmt_num(scene->digits, m->re * u * u * u, b1),
            fmt_num(scene->digits, m->im * u * u * u, b2),
            m->parity == VF_PARITY_SYM ? "sym" : "asym",
            m->kind == VF_MODE_TRANSLATION ? "translation" : "shape");
    if (with_error) fprintf(s->out, "\t%s", err_num(err[i] * u * u * u, b3));
    fputc('\n', s->out);
  }
  return CMD_OK;
}
