/* vesiflow workbench: the kinds of plot.
 *
 * Every kind of plot is a row of `plot_kinds` below: its name, the table its data
 * come from (the same writer as the `table` command), its axis labels, and a
 * function that reads its arguments and writes the datablocks and the plot command.  The
 * text a kind writes is the same for the session's gnuplot and for a standalone
 * script (`plot ... script FILE`, or `to FILE` without gnuplot). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "plot_kinds.h"

#include "autosave.h"
#include "diagnostics.h"
#include "values.h"

/* ---- plot shape [half] [with STATE...] ---- */

/* The meridian as a datablock in the current units, rho >= 0 half; its extent in z and
 * rho widens j's (plot_extent()), over z >= 0 only when `half` (the crossing of the
 * mid-plane interpolated: the plot's range cuts the curve there). */
static int shape_datablock(plot_job *j, const char *name, const vf_shape *shape, double u,
                           int half) {
  vf_session *s = j->s;
  fprintf(j->f, "$%s << EOD\n# rho z\n", name);
  const int m = 401;
  double prho = 0.0, pz = 0.0;
  for (int i = 0; i < m; ++i) {
    double tau = (double)i / (m - 1), rho, z;
    int st = vf_shape_point(shape, tau, &rho, &z, NULL, NULL);
    if (st) return cli_numeric(s, st, "shape");
    if (!isfinite(rho) || !isfinite(z)) return cli_numeric(s, VF_ENONFINITE, "shape");
    rho /= u, z /= u;
    fprintf(j->f, "%.17g %.17g\n", rho == 0.0 ? 0.0 : rho, z == 0.0 ? 0.0 : z);
    if (half && i > 0 && (z < 0.0) != (pz < 0.0)) {
      const double r0 = prho + (rho - prho) * pz / (pz - z);
      plot_extent(j, 0.0, r0);
      plot_extent(j, 0.0, -r0);
    }
    if (!half || z >= 0.0) {
      plot_extent(j, z, rho);
      plot_extent(j, z, -rho);
    }
    prho = rho, pz = z;
  }
  fprintf(j->f, "EOD\n");
  return CMD_OK;
}

static int draw_shape(plot_job *j) {
  vf_session *s = j->s;
  const vf_scene *scene = j->scene;
  if (!scene->have_shape) return cli_error(s, "no shape yet (use sphere, spheroid or load)");
  /* half: z >= 0 only, as the paper's figures of up-down symmetric shapes */
  const int half = j->nword > 0 && strcmp(j->word[0], "half") == 0;
  const char **word = j->word + half;
  const int nword = j->nword - half;
  if (nword > 0 && strcmp(word[0], "with") != 0)
    return cli_error(s, "shape: unexpected argument '%.60s' (expected half or with STATE...)",
                     word[0]);
  if (nword == 1) return cli_error(s, "shape: missing STATE file after with");
  char err[VF_STATE_ERROR_MAX];
  double u;
  int st = scene_length_unit(scene, &u, err, sizeof err);
  if (st) return cli_numeric(s, st, "%s", err);
  if (half && !scene->shape.symmetric) {
    double asym = 0.0;
    if (scene_value(s, scene, "asym", &asym) < 0) return CMD_ERROR;
    if (fabs(asym) > 1e-6)
      return cli_error(s,
                       "shape half: the shape is not up-down symmetric (asym = %.3g); plot "
                       "shape draws both halves",
                       asym);
  }
  int r = shape_datablock(j, "shape", &scene->shape, u, half);
  if (r) return r;
  vf_state *state = nword > 1 ? malloc(sizeof *state) : NULL;
  if (nword > 1 && !state) return cli_error(s, "out of memory");
  for (int i = 1; i < nword; ++i) {
    if (vf_state_load(word[i], state, err, sizeof err) != VF_OK) {
      free(state);
      return cli_error(s, "%s", err);
    }
    char name[32];
    snprintf(name, sizeof name, "with%d", i);
    if ((r = shape_datablock(j, name, &state->shape, u, half)) != CMD_OK) {
      free(state);
      return r;
    }
  }
  free(state);
  /* The axis of the flow horizontal, equal scales (the cells of the dumb terminal are
   * about twice as high as wide), a margin around the curve; the picture's own size
   * follows the shape's aspect (terminal_for). */
  fprintf(j->f, "set size ratio %s\n", j->dumb ? "-0.5" : "-1");
  const double zw = j->x1 - j->x0, rw = j->y1 - j->y0;
  const double pz = 0.04 * fmax(zw, rw), pr = 0.1 * rw + 0.01 * zw;
  j->aspect = zw > 0.0 ? (rw + 2.0 * pr) / (zw + (half ? 1.0 : 2.0) * pz) : 1.0;
  /* the half starts at the mid-plane, where the range cuts the curve */
  fprintf(j->f, "set xrange [%.17g:%.17g]\nset yrange [%.17g:%.17g]\n", half ? 0.0 : j->x0 - pz,
          j->x1 + pz, j->y0 - pr, j->y1 + pr);
  /* on the short axis of a long tube a tick mark every 30 pixels or more, not gnuplot's
   * dozen on top of each other */
  if (!j->dumb && rw > 0.0 && zw > 2.0 * rw) {
    int w, h;
    plot_canvas(j->aspect, &w, &h);
    const double ticks = fmin(4.0, fmax(2.0, floor((w - 140) * j->aspect / 30.0)));
    const double raw = (rw + 2.0 * pr) / ticks, p10 = pow(10.0, floor(log10(raw))), m = raw / p10;
    fprintf(j->f, "set ytics %.17g\n", (m >= 5.0 ? 5.0 : m >= 2.0 ? 2.0 : 1.0) * p10);
  }
  plot_labels(j, j->kind->xlabel, j->kind->ylabel);
  char t[240];
  plot_scene_caption(j, half ? "z >= 0" : NULL, t, sizeof t);
  plot_title(j, t);
  static const char *const colour[] = {"#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"};
  if (nword <= 1) {
    fputs("unset key\n"
          "plot $shape using 2:1 with lines lw 2 lc rgb \"#1f77b4\", \\\n"
          "     $shape using 2:(-$1) with lines lw 2 lc rgb \"#1f77b4\" notitle\n",
          j->f);
    return CMD_OK;
  }
  fputs("set key outside right top\n"
        "plot $shape using 2:1 with lines lw 2 lc rgb \"#1f77b4\" title 'current', \\\n"
        "     $shape using 2:(-$1) with lines lw 2 lc rgb \"#1f77b4\" notitle",
        j->f);
  for (int i = 1; i < nword; ++i) {
    const char *c = colour[(i - 1) % 5];
    fprintf(j->f, ", \\\n     $with%d using 2:1 with lines lw 2 dt %d lc rgb \"%s\" title ", i,
            1 + (i % 4), c);
    plot_gp_string(j->f, word[i]);
    fprintf(
        j->f,
        " noenhanced, \\\n     $with%d using 2:(-$1) with lines lw 2 dt %d lc rgb \"%s\" notitle",
        i, 1 + (i % 4), c);
  }
  fputc('\n', j->f);
  return CMD_OK;
}

/* ---- columns against a column: history, profile ---- */

/* Columns `names` of table `t` against column `x`, the x axis labelled `xlabel` (NULL: the
 * kind's label, else the column's name with its unit). */
static int draw_columns(plot_job *j, plot_table *t, const char *x, const char *xlabel,
                        const char **names, int n, const char *block) {
  vf_session *s = j->s;
  int cols[PLOT_WORDS + 1];
  char known[512];
  plot_table_names(t, 0, known, sizeof known);
  cols[0] = plot_table_col(t, x);
  for (int i = 0; i <= n; ++i) {
    const char *name = i ? names[i - 1] : x;
    const int c = i ? plot_table_col(t, name) : cols[0];
    if (c < 0) return cli_error(s, "%s: unknown column '%.40s' (%s)", j->kind->name, name, known);
    double v;
    int numeric = 0;
    for (int r = 0; r < t->nrow && !numeric; ++r) numeric = plot_table_num(t, r, c, &v);
    if (t->nrow > 0 && !numeric)
      return cli_error(s, "%s: column '%.40s' has no numbers to plot", j->kind->name, name);
    cols[i] = c;
  }
  plot_datablock(j, block, t, cols, n + 1, n, NULL, NULL);
  char lx[160], ly[160];
  if (xlabel || j->kind->xlabel)
    plot_with_unit(j, xlabel ? xlabel : j->kind->xlabel, lx, sizeof lx);
  else
    plot_column_label(j, x, lx, sizeof lx);
  /* the y label names every column drawn with its unit; the key sits outside the data */
  size_t k = 0;
  ly[0] = 0;
  for (int i = 0; i < n && k + 1 < sizeof ly; ++i) {
    char one[96];
    plot_column_label(j, names[i], one, sizeof one);
    k += (size_t)snprintf(ly + k, sizeof ly - k, "%s%s", i ? ",  " : "", one);
    if (k >= sizeof ly) k = sizeof ly - 1;
  }
  plot_labels(j, lx, ly);
  fputs(n > 1 ? "set key outside right top\n" : "unset key\n", j->f);
  /* a log axis where all values are positive and either the columns' scales differ by
   * more than two decades (drifts beside max |v.n|, which a linear axis draws as zero) or
   * they span two decades with half of them a decade below the largest (a decay, dt); not
   * for a profile whose few values at the poles alone are small (rho against s) */
  double ymin = HUGE_VAL, ymax = 0.0, colmax_lo = HUGE_VAL;
  int positive = 1, values = 0;
  for (int i = 1; i <= n && positive; ++i) {
    double colmax = 0.0;
    for (int r = 0; r < t->nrow; ++r) {
      double v;
      if (!plot_table_num(t, r, cols[i], &v)) continue;
      if (!(v > 0.0)) {
        positive = 0;
        break;
      }
      ymin = fmin(ymin, v), ymax = fmax(ymax, v), colmax = fmax(colmax, v);
      values++;
    }
    if (colmax > 0.0) colmax_lo = fmin(colmax_lo, colmax);
  }
  int small = 0;
  for (int i = 1; i <= n && positive && ymax > 0.0; ++i)
    for (int r = 0; r < t->nrow; ++r) {
      double v;
      if (plot_table_num(t, r, cols[i], &v) && v < 1e-1 * ymax) small++;
    }
  if (positive && ymax > 1e2 * ymin && (ymax > 1e2 * colmax_lo || 2 * small >= values))
    fputs("set logscale y\n", j->f);
  plot_fix_ranges(j);
  fputs("plot ", j->f);
  for (int i = 1; i <= n; ++i) {
    fprintf(j->f, "%s$%s using 1:%d with linespoints pt 7 ps 0.6 lw 2 title ",
            i > 1 ? ", \\\n     " : "", block, i + 1);
    plot_gp_string(j->f, names[i - 1]);
    fputs(" noenhanced", j->f);
  }
  fputc('\n', j->f);
  return CMD_OK;
}

static int draw_history(plot_job *j) {
  vf_session *s = j->s;
  if (j->nword == 0)
    return cli_error(s, "history: missing column name (t, L, R, Rmax, e, sigma0, area_drift, "
                        "volume_drift, vn, N, dt)");
  plot_table t;
  int r = plot_table_get(s, j->scene, j->kind->data, NULL, &t);
  if (r) return r;
  if (t.nrow == 0) {
    plot_table_free(&t);
    return cli_error(s, "history: no history yet (use run T)");
  }
  /* one name: against t; several: the others against the first */
  const char *x = j->nword == 1 ? "t" : j->word[0];
  const char **y = j->nword == 1 ? j->word : j->word + 1;
  char tt[240];
  plot_scene_caption(j, "history", tt, sizeof tt);
  plot_title(j, tt);
  r = draw_columns(j, &t, x, NULL, y, j->nword == 1 ? 1 : j->nword - 1, "history");
  plot_table_free(&t);
  return r;
}

/* plot profile Y... [against tau|s|z]: per-node columns against tau (the default), the arc
 * length s from the upper pole, or z */
static int draw_profile(plot_job *j) {
  vf_session *s = j->s;
  static const char *const axes[][2] = {
      {"tau", "tau"}, {"s", "s / %s  (arc length from the upper pole)"}, {"z", "z / %s"}};
  int n = j->nword, axis = 0;
  for (int i = 0; i < j->nword; ++i) {
    if (strcmp(j->word[i], "against") != 0) continue;
    if (i + 1 >= j->nword) return cli_error(s, "profile: missing tau, s or z after against");
    if (i + 2 < j->nword)
      return cli_error(s, "profile: unexpected argument '%.60s' after against %.20s",
                       j->word[i + 2], j->word[i + 1]);
    axis = -1;
    for (int k = 0; k < 3; ++k)
      if (strcmp(j->word[i + 1], axes[k][0]) == 0) axis = k;
    if (axis < 0)
      return cli_error(s, "profile: against '%.40s': expected tau, s (arc length) or z",
                       j->word[i + 1]);
    n = i;
    break;
  }
  if (n == 0)
    return cli_error(s, "profile: missing column name (rho, z, H, sigma, v_rho, v_z, v_n, s)");
  if (!j->scene->have_shape) return cli_error(s, "no shape yet (use sphere, spheroid or load)");
  plot_table t;
  int r = plot_table_get(s, j->scene, j->kind->data, NULL, &t);
  if (r) return r;
  char tt[240], what[40];
  snprintf(what, sizeof what, "profile against %s", axes[axis][0]);
  plot_scene_caption(j, what, tt, sizeof tt);
  plot_title(j, tt);
  r = draw_columns(j, &t, axes[axis][0], axes[axis][1], j->word, n, "profile");
  plot_table_free(&t);
  return r;
}

/* ---- plot equilibria: e against v, one curve per branch ---- */

static int same_branch(const plot_table *t, int i, const void *name) {
  return strcmp(plot_table_at(t, i, 0), name) == 0;
}

static int by_branch_v(const void *pa, const void *pb) {
  char *const *a = pa, *const *b = pb;
  int c = strcmp(a[0] ? a[0] : "", b[0] ? b[0] : "");
  if (c) return c;
  const double x = a[1] ? strtod(a[1], NULL) : 0.0, y = b[1] ? strtod(b[1], NULL) : 0.0;
  return (x > y) - (x < y);
}

static int draw_equilibria(plot_job *j) {
  vf_session *s = j->s;
  if (j->nword) return cli_error(s, "equilibria: unexpected argument '%.60s'", j->word[0]);
  plot_table t;
  int r = plot_table_get(s, j->scene, j->kind->data, NULL, &t);
  if (r) return r;
  if (t.nrow == 0) {
    plot_table_free(&t);
    return cli_error(s, "equilibria: no equilibria yet (use equilibrium v=X)");
  }
  /* rows sorted by branch, then v: each branch is a curve */
  const int cv = plot_table_col(&t, "v"), ce = plot_table_col(&t, "e");
  if (t.ncol >= 2 && cv == 1)
    qsort(t.cell + t.ncol, (size_t)t.nrow, (size_t)t.ncol * sizeof *t.cell, by_branch_v);
  static const char *const colour[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e"};
  const char *names[8];
  int nb = 0, cols[2] = {cv, ce}, valid[8];
  for (int i = 0; i < t.nrow && nb < 8; ++i) {
    int seen = 0;
    for (int k = 0; k < nb; ++k) seen |= strcmp(names[k], plot_table_at(&t, i, 0)) == 0;
    if (seen) continue;
    names[nb] = plot_table_at(&t, i, 0);
    char block[48];
    snprintf(block, sizeof block, "eq%d", nb);
    valid[nb] = plot_datablock(j, block, &t, cols, 2, 1, same_branch, names[nb]);
    ++nb;
  }
  plot_labels(j, j->kind->xlabel, j->kind->ylabel);
  plot_title(j, "equilibrium shapes");
  plot_fix_ranges(j);
  fputs("set key top right\nplot ", j->f);
  int first = 1;
  for (int k = 0; k < nb; ++k) {
    if (!valid[k]) continue;
    fprintf(j->f, "%s$eq%d using 1:2 with linespoints pt 7 ps 0.8 lw 2 lc rgb \"%s\" title ",
            first ? "" : ", \\\n     ", k, colour[k % 4]);
    plot_gp_string(j->f, names[k]);
    fputs(" noenhanced", j->f);
    first = 0;
  }
  fputc('\n', j->f);
  plot_table_free(&t);
  return CMD_OK;
}

/* ---- plot branch [Y]: Y against the rate, the unstable part dashed, folds marked ---- */

/* The columns of the branch table that draw_branch reads. */
typedef struct branch_columns {
  int rate, y, stability, point;
} branch_columns;

/* What branch_datablocks wrote: the points of each run and of the folds. */
typedef struct branch_counts {
  int stable, unstable, folds;
  int symmetric_only; /* stable only to the symmetric modes (continue without asym) */
} branch_counts;

/* The half-length L0 of the reference shape in the current unit, for L/L0. */
static int reference_half_length(const plot_job *j, double *l0) {
  vf_scene ref = *j->scene;
  ref.shape = j->scene->reference;
  vf_observables o;
  char err[256];
  double u;
  if (scene_length_unit(j->scene, &u, err, sizeof err) || scene_observables(&ref, &o) ||
      !(o.half_length > 0.0))
    return cli_error(j->s, "branch: no half-length L0 of the reference shape");
  *l0 = o.half_length / u;
  return CMD_OK;
}

/* The datablocks $stable and $unstable of the branch's runs (the point where the
 * stability changes is in both) and $fold of its folds, y divided by l0. */
static int branch_datablocks(plot_job *j, const plot_table *t, const branch_columns *c,
                             const char *y, double l0, branch_counts *n) {
  vf_session *s = j->s;
  char *stable = NULL, *unstable = NULL, *folds = NULL;
  size_t ls, lu, lf;
  FILE *fs = open_memstream(&stable, &ls), *fu = open_memstream(&unstable, &lu),
       *ff = open_memstream(&folds, &lf);
  if (!fs || !fu || !ff) {
    if (fs) fclose(fs);
    if (fu) fclose(fu);
    if (ff) fclose(ff);
    free(stable), free(unstable), free(folds);
    return cli_error(s, "out of memory");
  }
  int prev = -1;
  double px = 0, py = 0;
  memset(n, 0, sizeof *n);
  for (int i = 0; i < t->nrow; ++i) {
    double x, v;
    if (!plot_table_num(t, i, c->rate, &x) || !plot_table_num(t, i, c->y, &v)) {
      prev = -1;
      continue;
    }
    v /= l0;
    const int un = strcmp(plot_table_at(t, i, c->stability), "unstable") == 0;
    if (strcmp(plot_table_at(t, i, c->stability), "stable_sym") == 0) n->symmetric_only = 1;
    FILE *g = un ? fu : fs;
    if (prev >= 0 && prev != un) { /* join the runs */
      fprintf(g, "\n%.17g %.17g\n", px, py);
    } else if (prev < 0 && (un ? n->unstable : n->stable) > 0)
      fputc('\n', g);
    fprintf(g, "%.17g %.17g\n", x, v);
    plot_extent(j, x, v);
    un ? ++n->unstable : ++n->stable;
    if (strcmp(plot_table_at(t, i, c->point), "fold") == 0) {
      fprintf(ff, "%.17g %.17g\n", x, v);
      ++n->folds;
    }
    prev = un, px = x, py = v;
  }
  fclose(fs), fclose(fu), fclose(ff);
  int r = CMD_OK;
  if (n->stable + n->unstable == 0) {
    r = cli_error(s, "branch: column '%.40s' has no numbers to plot%s", y,
                  strcmp(y, "lambda_asym") == 0 ? " (continue with asym)" : "");
  } else {
    fprintf(j->f, "$stable << EOD\n# rate %s\n%sEOD\n", y, stable);
    fprintf(j->f, "$unstable << EOD\n# rate %s\n%sEOD\n", y, unstable);
    fprintf(j->f, "$fold << EOD\n# rate %s\n%sEOD\n", y, folds);
  }
  free(stable), free(unstable), free(folds);
  return r;
}

/* The axis labels; for L/L0 the label says whose L0 it is. */
static void branch_labels(plot_job *j, const char *y, int relative, double l0) {
  char lx[160], ly[160];
  plot_column_label(j, "rate", lx, sizeof lx);
  if (relative) {
    const double rr = j->scene->reference_rate;
    char at[64];
    if (rr == 0.0)
      snprintf(at, sizeof at, " at rest");
    else if (isfinite(rr)) {
      char err[256];
      double u = 1.0;
      (void)scene_length_unit(j->scene, &u, err, sizeof err); /* it worked for l0 */
      snprintf(at, sizeof at, ": the loaded state's, at rate %.6g", rr * u * u * u);
    } else
      snprintf(at, sizeof at, ": the reference shape's");
    snprintf(ly, sizeof ly, "L / L0  (L0 = %.6g %s%s)", l0, j->unit, at);
  } else {
    plot_column_label(j, y, ly, sizeof ly);
  }
  plot_labels(j, lx, ly);
}

/* The title and the plot command: the stable runs solid, the unstable dashed, the folds
 * marked. */
static void branch_plot_command(plot_job *j, const branch_counts *n) {
  char tt[80], vb[32];
  double v = 0.0;
  if (j->scene->have_shape && scene_value(j->s, j->scene, "v", &v) == 1)
    snprintf(tt, sizeof tt, "stationary branch, v = %s", fmt_num(4, v, vb));
  else
    snprintf(tt, sizeof tt, "stationary branch");
  plot_title(j, tt);
  plot_fix_ranges(j);
  fputs("set key top left\nset offsets 0, graph 0.05, graph 0.05, graph 0.05\nplot ", j->f);
  const char *sep = "";
  if (n->stable) {
    fprintf(j->f, "$stable using 1:2 with lines lw 2 dt 1 lc rgb \"#1f77b4\" title '%s'",
            n->symmetric_only ? "stable to symmetric modes" : "stable");
    sep = ", \\\n     ";
  }
  if (n->unstable) {
    fprintf(j->f, "%s$unstable using 1:2 with lines lw 2 dt 2 lc rgb \"#d62728\" title 'unstable'",
            sep);
    sep = ", \\\n     ";
  }
  if (n->folds)
    fprintf(j->f,
            "%s$fold using 1:2 with points pt 7 ps 1.5 lc rgb \"black\" title 'fold', \\\n"
            "     $fold using 1:2:(\"fold \") with labels right offset -1,0 notitle",
            sep);
  fputc('\n', j->f);
}

static int draw_branch(plot_job *j) {
  vf_session *s = j->s;
  if (j->nword > 1) return cli_error(s, "branch: unexpected argument '%.60s'", j->word[1]);
  const char *y = j->nword ? j->word[0] : "L/L0";
  plot_table t;
  int r = plot_table_get(s, j->scene, j->kind->data, NULL, &t);
  if (r) return r;
  if (t.nrow == 0) {
    plot_table_free(&t);
    return cli_error(s, "branch: no branch yet (use continue rate TO)");
  }
  const int relative = strcmp(y, "L/L0") == 0;
  const branch_columns c = {plot_table_col(&t, "rate"), plot_table_col(&t, relative ? "L" : y),
                            plot_table_col(&t, "stability"), plot_table_col(&t, "point")};
  if (c.y < 0 || c.y == c.stability || c.y == c.point || c.y == c.rate) {
    plot_table_free(&t);
    return cli_error(s,
                     "branch: unknown column '%.40s' (L/L0, L, R, Rmax, e, sigma0, lambda_sym, "
                     "lambda_asym)",
                     y);
  }
  double l0 = 1.0;
  branch_counts n;
  r = relative ? reference_half_length(j, &l0) : CMD_OK;
  if (r == CMD_OK) r = branch_datablocks(j, &t, &c, y, l0, &n);
  plot_table_free(&t);
  if (r != CMD_OK) return r;
  branch_labels(j, y, relative, l0);
  branch_plot_command(j, &n);
  return CMD_OK;
}

/* ---- plot spectrum [index] [n=K] ---- */

typedef struct mode_sel {
  const char *parity, *kind;
  int cp, ck, limit;
} mode_sel;

static int mode_keep(const plot_table *t, int i, const void *ctx) {
  const mode_sel *m = ctx;
  if (i >= m->limit) return 0;
  if (strcmp(plot_table_at(t, i, m->ck), m->kind) != 0) return 0;
  return !m->parity || strcmp(plot_table_at(t, i, m->cp), m->parity) == 0;
}

static int draw_spectrum(plot_job *j) {
  vf_session *s = j->s;
  int by_index = 0;
  if (j->nword > 0) {
    if (strcmp(j->word[0], "index") != 0)
      return cli_error(s, "spectrum: unexpected argument '%.60s' (expected index or n=K)",
                       j->word[0]);
    by_index = 1;
  }
  if (j->nword > 1) return cli_error(s, "spectrum: unexpected argument '%.60s'", j->word[1]);
  plot_table t;
  int r = plot_table_get(s, j->scene, j->kind->data, NULL, &t);
  if (r) return r;
  if (t.nrow == 0) {
    plot_table_free(&t);
    return cli_error(s, "spectrum: no spectrum yet (use spectrum)");
  }
  const int ck = plot_table_col(&t, "k"), cre = plot_table_col(&t, "re"),
            cim = plot_table_col(&t, "im");
  const int cols[3] = {by_index ? ck : cre, by_index ? cre : cim, ck};
  const int limit = j->n_modes > 0 ? j->n_modes : 8;
  mode_sel sym = {"sym", "shape", plot_table_col(&t, "parity"), plot_table_col(&t, "kind"), limit};
  mode_sel asym = sym, tr = sym;
  asym.parity = "asym";
  tr.parity = NULL;
  tr.kind = "translation";
  const int nsym = plot_datablock(j, "sym", &t, cols, 3, 1, mode_keep, &sym);
  const int nasym = plot_datablock(j, "asym", &t, cols, 3, 1, mode_keep, &asym);
  const int ntr = plot_datablock(j, "translation", &t, cols, 3, 1, mode_keep, &tr);
  char lx[160], ly[160];
  if (by_index) {
    snprintf(lx, sizeof lx, "mode k");
    snprintf(ly, sizeof ly, "Re lambda  [kappa/(eta %s^3)]", j->unit);
    fputs("set xzeroaxis\nset xtics 1\n", j->f);
  } else {
    snprintf(lx, sizeof lx, "Re lambda  [kappa/(eta %s^3)]", j->unit);
    snprintf(ly, sizeof ly, "Im lambda  [kappa/(eta %s^3)]", j->unit);
    fputs("set xzeroaxis\nset yzeroaxis\n", j->f);
  }
  plot_labels(j, lx, ly);
  /* the title counts the modes drawn (shape modes and the translation, not the area and
   * volume changes) of those the last spectrum holds */
  const int drawn = nsym + nasym + ntr;
  char what[96], sc[240];
  if (drawn < t.nrow)
    snprintf(what, sizeof what, "spectrum: the leading %d of %d modes", drawn, t.nrow);
  else
    snprintf(what, sizeof what, "spectrum: all %d modes", drawn);
  plot_scene_caption(j, NULL, sc, sizeof sc);
  plot_title_lines(j, what, sc);
  plot_fix_ranges(j);
  /* the key outside the data (inside it looked like modes); room for the label */
  fputs("set key outside right top\nset offsets graph 0.05, graph 0.12, graph 0.1, graph 0.1\n"
        "plot ",
        j->f);
  const char *sep = "";
  if (nsym) {
    fputs("$sym using 1:2 with points pt 7 ps 1.2 lc rgb \"#1f77b4\" title 'sym'", j->f);
    sep = ", \\\n     ";
  }
  if (nasym) {
    fprintf(j->f, "%s$asym using 1:2 with points pt 5 ps 1.2 lc rgb \"#d62728\" title 'asym'", sep);
    sep = ", \\\n     ";
  }
  if (ntr)
    fprintf(j->f,
            "%s$translation using 1:2 with points pt 6 ps 2 lc rgb \"black\" "
            "title 'translation', \\\n"
            "     $translation using 1:2:(\"translation\") with labels left offset 1,1 notitle",
            sep);
  fputc('\n', j->f);
  plot_table_free(&t);
  return CMD_OK;
}

/* ---- plot mode K ---- */

static int draw_mode(plot_job *j) {
  vf_session *s = j->s;
  if (j->nword == 0)
    return cli_error(s, "mode: missing mode number K (see the k column of spectrum)");
  if (j->nword > 1) return cli_error(s, "mode: unexpected argument '%.60s'", j->word[1]);
  plot_table sp, t;
  int r = plot_table_get(s, j->scene, j->kind->data, j->word[0], &t);
  if (r) return r;
  r = plot_table_get(s, j->scene, "spectrum", NULL, &sp);
  if (r) {
    plot_table_free(&t);
    return r;
  }
  const int k = atoi(j->word[0]);
  /* the growth rate at six digits with its unit (the table's are at full precision) */
  char tt[200], re[32], im[40];
  double x = 0.0, y = 0.0;
  plot_table_num(&sp, k, 1, &x);
  plot_table_num(&sp, k, 2, &y);
  fmt_num(6, x, re);
  if (y == 0.0)
    im[0] = 0;
  else {
    char b[32];
    snprintf(im, sizeof im, " %s %s i", y < 0.0 ? "-" : "+", fmt_num(6, fabs(y), b));
  }
  snprintf(tt, sizeof tt, "mode %d: lambda = %s%s kappa/(eta %s^3) (%s, %s)", k, re, im, j->unit,
           plot_table_at(&sp, k, plot_table_col(&sp, "parity")),
           plot_table_at(&sp, k, plot_table_col(&sp, "kind")));
  plot_table_free(&sp);
  plot_title(j, tt);
  const int cols[2] = {0, 1};
  plot_datablock(j, "mode", &t, cols, 2, 1, NULL, NULL);
  plot_labels(j, j->kind->xlabel, j->kind->ylabel);
  plot_fix_ranges(j);
  fputs("unset key\nset xzeroaxis\nset xrange [0:1]\n"
        "plot $mode using 1:2 with lines lw 2 lc rgb \"#1f77b4\"\n",
        j->f);
  plot_table_free(&t);
  return CMD_OK;
}

/* ---- plot path [Y...]: the barrier path, F_eff (or columns Y) against L, or against
 * the asymmetry s after barrier asym (its table starts with s) ---- */

static int draw_path(plot_job *j) {
  vf_session *s = j->s;
  plot_table t;
  int r = plot_table_get(s, j->scene, j->kind->data, NULL, &t);
  if (r) return r;
  static const char *defaults[] = {"F_eff"};
  const int asym = t.ncol > 0 && t.cell[0] && strcmp(t.cell[0], "s") == 0;
  plot_title(j, asym ? "asymmetric barrier path: work of the force holding the asymmetry s"
                     : "barrier path: work of the pulling force from the stable state");
  r = draw_columns(j, &t, asym ? "s" : "L", NULL, j->nword ? j->word : defaults,
                   j->nword ? j->nword : 1, "path");
  plot_table_free(&t);
  return r;
}

/* ---- plot field [speed|vz_over_z|psi|u_rho|u_z]: the fluid's velocity as a map, the
 * membrane drawn over it (both halves in rho, as the paper's flow figures) ---- */

static int draw_field(plot_job *j) {
  vf_session *s = j->s;
  static const char *const quantities[] = {"speed", "vz_over_z", "psi", "u_rho", "u_z"};
  const char *q = j->nword > 0 ? j->word[0] : "speed";
  int known = 0;
  for (int i = 0; i < 5; ++i) known |= strcmp(q, quantities[i]) == 0;
  if (!known)
    return cli_error(s, "field: unknown quantity '%.40s' (speed, vz_over_z, psi, u_rho, u_z)", q);
  if (j->nword > 1) return cli_error(s, "field: unexpected argument '%.60s'", j->word[1]);
  if (!j->scene->have_shape)
    return cli_error(s, "no shape yet (use equilibrium, spheroid or load)");
  char err[VF_STATE_ERROR_MAX];
  double u;
  int st = scene_length_unit(j->scene, &u, err, sizeof err);
  if (st) return cli_numeric(s, st, "%s", err);
  /* the stream function costs about a hundred velocities a point */
  const int psi = strcmp(q, "psi") == 0;
  const field_request fq = {.n = psi ? 48 : 120, .zmin = NAN, .psi = psi};
  plot_table t;
  int r = plot_table_get_field(s, j->scene, "field", NULL, &fq, &t);
  if (r) return r;
  /* scan lines of constant z apart by a blank line: the grid gnuplot contours */
  const int c = plot_table_col(&t, q);
  double lo = INFINITY, hi = -INFINITY;
  for (int i = 0; i < t.nrow; ++i) {
    double v;
    if (plot_table_num(&t, i, c, &v)) lo = fmin(lo, v), hi = fmax(hi, v);
  }
  fputs("$field << EOD\n", j->f);
  for (int i = 0; i < t.nrow; ++i) {
    if (i > 0 && strcmp(plot_table_at(&t, i, 1), plot_table_at(&t, i - 1, 1)) != 0)
      fputc('\n', j->f);
    fprintf(j->f, "%s %s %s\n", plot_table_at(&t, i, 0), plot_table_at(&t, i, 1),
            plot_table_at(&t, i, c));
  }
  fputs("EOD\n", j->f);
  plot_table_free(&t);
  if ((r = shape_datablock(j, "shape", &j->scene->shape, u, 0)) != CMD_OK) return r;
  fprintf(j->f, "set size ratio %s\n", j->dumb ? "-0.5" : "-1");
  plot_labels(j, j->kind->xlabel, j->kind->ylabel);
  char tt[160];
  snprintf(tt, sizeof tt, "%s of the flow, rate = %.6g", q, j->scene->rate * u * u * u);
  plot_title(j, tt);
  fputs("unset key\nset cblabel ", j->f);
  plot_gp_string(j->f, q);
  fputs(" noenhanced\n", j->f);
  /* the data hold z >= 0 for an up-down symmetric shape: mirrored in z too */
  const char *zm = j->scene->shape.symmetric ? "(-$2)" : NULL;
  /* psi and u_z are odd in z, the others even */
  const char *zv = strcmp(q, "psi") == 0 || strcmp(q, "u_z") == 0 ? "(-$3)" : "3";
  if (psi && hi > lo) {
    /* streamlines: 24 levels between the extremes, none at the ends (psi = 0 on the axis
     * and, at a stationary state, on the membrane and in the still interior) */
    const double d = (hi - lo) / 24;
    fprintf(j->f,
            "set contour base\nset cntrparam levels incremental %.17g, %.17g, %.17g\n"
            "unset surface\nset view map\nset table $lines\nsplot $field using 1:2:3 with "
            "lines\nunset table\nunset contour\n",
            lo + 0.5 * d, d, hi);
  }
  fputs("plot $field using 1:2:3 with image, $field using (-$1):2:3 with image", j->f);
  if (zm)
    fprintf(j->f, ", \\\n     $field using 1:%s:%s with image, $field using (-$1):%s:%s with image",
            zm, zv, zm, zv);
  if (psi && hi > lo) {
    fputs(", \\\n     $lines using 1:2 with lines lc rgb \"#404040\", $lines using (-$1):2 with "
          "lines lc rgb \"#404040\"",
          j->f);
    if (zm)
      fprintf(j->f,
              ", \\\n     $lines using 1:%s with lines lc rgb \"#404040\", $lines using (-$1):%s "
              "with lines lc rgb \"#404040\"",
              zm, zm);
  }
  fputs(", \\\n", j->f);
  fputs("     $shape using 1:2 with lines lw 2 lc rgb \"white\", \\\n"
        "     $shape using (-$1):2 with lines lw 2 lc rgb \"white\"\n",
        j->f);
  return CMD_OK;
}

const plot_kind plot_kinds[] = {
    {"shape", NULL, "z/%s", "rho/%s", draw_shape, 0, "[half] [with STATE...]"},
    {"history", "history", NULL, NULL, draw_history, 0, AUTOSAVE_HISTORY_NUMBERS("|")},
    {"equilibria", "equilibria", "reduced volume v", "e = E/(8 pi kappa)", draw_equilibria, 0, ""},
    {"profile", "profile", NULL, NULL, draw_profile, 0,
     "rho|z|H|sigma|v_rho|v_z|v_n [against tau|s|z]"},
    {"branch", "branch", NULL, NULL, draw_branch, 0, ""},
    {"spectrum", "spectrum", NULL, NULL, draw_spectrum, 1, "[index] [n=K]"},
    {"mode", "mode", "tau", "n . dR  (max |n . dR| = 1)", draw_mode, 0, "K"},
    {"path", "path", NULL, NULL, draw_path, 0, "F|e|R|Rmax"},
    {"field", "field", "rho/%s", "z/%s", draw_field, 0, "speed|vz_over_z|psi|u_rho|u_z"},
};
const int n_plot_kinds = sizeof plot_kinds / sizeof *plot_kinds;
