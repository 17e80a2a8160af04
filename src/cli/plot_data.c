/* vesiflow workbench: what the kinds of plot share (plot.h): tables split into cells,
 * axis labels with units, titles, ranges and datablocks. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "plot_data.h"

#include "diagnostics.h"
#include "values.h"

/* ---- the data: a table of the `table` command, split into cells ---- */

void plot_table_free(plot_table *t) {
  free(t->text);
  free(t->cell);
  memset(t, 0, sizeof *t);
}

/* Table `what` (with `arg` for mode K, fq for field) from the writer of the `table`
 * command, its header the first line after the comments. */
int plot_table_get_field(vf_session *s, vf_scene *scene, const char *what, const char *arg,
                         const field_request *fq, plot_table *t) {
  memset(t, 0, sizeof *t);
  size_t len = 0;
  FILE *f = open_memstream(&t->text, &len);
  if (!f) return cli_error(s, "out of memory");
  /* gnuplot gets the data at full precision, whatever `set digits` shows */
  const int digits = scene->digits;
  scene->digits = VF_DIGITS_FULL;
  int r = physics_table(s, scene, what, arg, fq, f);
  scene->digits = digits;
  fclose(f);
  if (r != CMD_OK) {
    plot_table_free(t);
    return r;
  }
  /* the comment lines before the header (the units) are not cells */
  char *head = t->text;
  while (*head == '#') {
    char *e = strchr(head, '\n');
    head = e ? e + 1 : head + strlen(head);
  }
  int lines = 0;
  for (char *c = head; *c; ++c) lines += *c == '\n';
  char *nl = strchr(head, '\n');
  t->ncol = 1;
  for (char *c = head; nl && c < nl; ++c) t->ncol += *c == '\t';
  t->cell = calloc((size_t)(lines + 1) * (size_t)t->ncol, sizeof *t->cell);
  if (!t->cell) {
    plot_table_free(t);
    return cli_error(s, "out of memory");
  }
  int row = 0;
  for (char *line = head; *line && row <= lines;) {
    char *end = strchr(line, '\n');
    if (end) *end = 0;
    int col = 0;
    for (char *c = line; c && col < t->ncol; ++col) {
      t->cell[row * t->ncol + col] = c;
      c = strchr(c, '\t');
      if (c) *c++ = 0;
    }
    ++row;
    if (!end) break;
    line = end + 1;
  }
  t->nrow = row > 0 ? row - 1 : 0;
  return CMD_OK;
}

int plot_table_get(vf_session *s, vf_scene *scene, const char *what, const char *arg,
                   plot_table *t) {
  const field_request fq = {.n = 40, .zmin = NAN};
  return plot_table_get_field(s, scene, what, arg, &fq, t);
}

int plot_table_col(const plot_table *t, const char *name) {
  for (int c = 0; c < t->ncol; ++c)
    if (t->cell[c] && strcmp(t->cell[c], name) == 0) return c;
  return -1;
}

/* Cell of data row i (0-based) in column c, or "-". */
const char *plot_table_at(const plot_table *t, int i, int c) {
  const char *v = c >= 0 && i >= 0 && i < t->nrow ? t->cell[(i + 1) * t->ncol + c] : NULL;
  return v && *v ? v : "-";
}

/* The numeric value of a cell; 0 when it is missing or not a number. */
int plot_table_num(const plot_table *t, int i, int c, double *x) {
  const char *v = plot_table_at(t, i, c), *why;
  return parse_number(v, x, &why);
}

/* The header names, for error messages: "a, b, c". */
void plot_table_names(const plot_table *t, int from, char *buf, size_t n) {
  size_t k = 0;
  buf[0] = 0;
  for (int c = from; c < t->ncol && k < n; ++c) {
    int w = snprintf(buf + k, n - k, "%s%s", k ? ", " : "", t->cell[c] ? t->cell[c] : "");
    if (w < 0) break;
    k += (size_t)w;
  }
}

/* ---- a plot in the making ---- */

/* A single-quoted gnuplot string ('' stands for '). */
void plot_gp_string(FILE *f, const char *text) {
  fputc('\'', f);
  for (const unsigned char *c = (const unsigned char *)text; *c; ++c) {
    if (*c == '\'')
      fputs("''", f);
    else
      fputc(*c < 0x20 || *c == 0x7f ? '?' : *c, f);
  }
  fputc('\'', f);
}

/* The axis label of a table column, with its unit. */
void plot_column_label(const plot_job *j, const char *name, char *buf, size_t n) {
  static const char *const length[] = {"L", "R", "Rmax", "rho", "z", NULL};
  static const char *const rate[] = {"rate", "lambda_sym", "lambda_asym", "re", "im", NULL};
  static const char *const velocity[] = {"v_rho", "v_z", "v_n", "vn", NULL};
  const char *u = j->unit;
  for (int i = 0; length[i]; ++i)
    if (strcmp(name, length[i]) == 0) {
      snprintf(buf, n, "%s / %s", name, u);
      return;
    }
  for (int i = 0; rate[i]; ++i)
    if (strcmp(name, rate[i]) == 0) {
      snprintf(buf, n, "%s  [kappa/(eta %s^3)]", name, u);
      return;
    }
  for (int i = 0; velocity[i]; ++i)
    if (strcmp(name, velocity[i]) == 0) {
      snprintf(buf, n, "%s  [kappa/(eta %s^2)]", name, u);
      return;
    }
  if (strcmp(name, "t") == 0 || strcmp(name, "dt") == 0)
    snprintf(buf, n, "%s  [eta %s^3/kappa]", name, u);
  else if (strcmp(name, "F_eff") == 0 || strcmp(name, "F_s") == 0)
    snprintf(buf, n, "%s  [kappa]", name);
  else if (strcmp(name, "F") == 0)
    snprintf(buf, n, "F  [kappa/%s]", u);
  else if (strcmp(name, "sigma") == 0 || strcmp(name, "sigma0") == 0)
    snprintf(buf, n, "%s  [kappa/%s^2]", name, u);
  else if (strcmp(name, "H") == 0)
    snprintf(buf, n, "H  [1/%s]", u);
  else if (strcmp(name, "e") == 0)
    snprintf(buf, n, "e = E/(8 pi kappa)");
  else
    snprintf(buf, n, "%s", name);
}

/* `text` with "%s" replaced by the length unit. */
void plot_with_unit(const plot_job *j, const char *text, char *buf, size_t n) {
  size_t k = 0;
  for (const char *c = text ? text : ""; *c && k + 1 < n; ++c) {
    if (c[0] == '%' && c[1] == 's') {
      for (const char *u = j->unit; *u && k + 1 < n; ++u) buf[k++] = *u;
      ++c;
    } else
      buf[k++] = *c;
  }
  buf[k] = 0;
}

void plot_labels(plot_job *j, const char *x, const char *y) {
  char bx[160], by[160];
  plot_with_unit(j, x, bx, sizeof bx);
  plot_with_unit(j, y, by, sizeof by);
  fputs("set xlabel ", j->f);
  plot_gp_string(j->f, bx);
  fputs(" noenhanced\nset ylabel ", j->f);
  plot_gp_string(j->f, by);
  fputs(" noenhanced\n", j->f);
}

void plot_title(plot_job *j, const char *text) {
  fputs("set title ", j->f);
  plot_gp_string(j->f, text);
  fputs(" noenhanced\n", j->f);
}

void plot_title_lines(plot_job *j, const char *first, const char *second) {
  fputs("set title ", j->f);
  plot_gp_string(j->f, first);
  fputs(".\"\\n\".", j->f);
  plot_gp_string(j->f, second);
  fputs(" noenhanced\n", j->f);
}

/* "[what: ]branch, N = N: v = V, rate = X kappa/(eta u^3), t = T" of the current scene, in
 * the current units (the rate and t at six digits, v at four). */
void plot_scene_caption(const plot_job *j, const char *what, char *buf, size_t n) {
  const vf_scene *scene = j->scene;
  double v = 0.0, u = 1.0;
  char err[256], b1[32], b2[32], b3[32];
  if (scene_length_unit(scene, &u, err, sizeof err)) u = 1.0;
  const double uu = u * u * u;
  if (!scene->have_shape || scene_value(j->s, scene, "v", &v) != 1) v = 0.0;
  snprintf(buf, n, "%s%s%s, N = %d: v = %s, rate = %s kappa/(eta %s^3), t = %s", what ? what : "",
           what ? ": " : "", scene->branch, scene->shape.n_harmonics, fmt_num(4, v, b1),
           fmt_num(6, scene->rate * uu, b2), j->unit, fmt_num(6, scene->t / uu, b3));
}

/* The extent of the data drawn (for ranges gnuplot cannot choose: a single point). */
void plot_extent(plot_job *j, double x, double y) {
  if (!j->have_extent) {
    j->x0 = j->x1 = x;
    j->y0 = j->y1 = y;
    j->have_extent = 1;
  }
  j->x0 = fmin(j->x0, x), j->x1 = fmax(j->x1, x);
  j->y0 = fmin(j->y0, y), j->y1 = fmax(j->y1, y);
}

void plot_fix_ranges(plot_job *j) {
  if (!j->have_extent) return;
  const double lo[2] = {j->x0, j->y0}, hi[2] = {j->x1, j->y1};
  for (int i = 0; i < 2; ++i) {
    const double m = fmax(fabs(lo[i]), fabs(hi[i]));
    if (hi[i] - lo[i] > 1e-9 * fmax(m, 1e-300)) continue;
    const double d = m > 0.0 ? 0.05 * m : 1.0;
    fprintf(j->f, "set %srange [%.10g:%.10g]\n", i ? "y" : "x", lo[i] - d, hi[i] + d);
  }
}

/* Datablock $name holding columns cols[0..n) of the table rows for which keep() is
 * true (all rows when keep is NULL); columns 1..ny are drawn against column 0.
 * Returns the number of rows whose first two columns are numbers. */
int plot_datablock(plot_job *j, const char *name, const plot_table *t, const int *cols, int n,
                   int ny, int (*keep)(const plot_table *, int, const void *), const void *ctx) {
  int valid = 0;
  fprintf(j->f, "$%s << EOD\n#", name);
  for (int c = 0; c < n; ++c) fprintf(j->f, " %s", t->cell[cols[c]]);
  fputc('\n', j->f);
  for (int i = 0; i < t->nrow; ++i) {
    if (keep && !keep(t, i, ctx)) continue;
    double x = 0.0, y;
    int numeric = 1;
    for (int c = 0; c < n; ++c) {
      const char *v = plot_table_at(t, i, cols[c]);
      if (c < 2 && !plot_table_num(t, i, cols[c], c ? &y : &x)) numeric = 0;
      if (c > 0 && c <= ny && plot_table_num(t, i, cols[0], &x) &&
          plot_table_num(t, i, cols[c], &y))
        plot_extent(j, x, y);
      fprintf(j->f, "%s%s", c ? " " : "", v);
    }
    fputc('\n', j->f);
    valid += numeric;
  }
  fputs("EOD\n", j->f);
  return valid;
}

/* The canvas (pixels) of a plot of equal axes whose data are `aspect` times as high as
 * wide: 900 wide and as high as the data ask (from a strip to a square), wider for the
 * longest tubes. */
void plot_canvas(double aspect, int *w, int *h) {
  *w = aspect >= 0.12 ? 900 : (int)lround(fmin(1800.0, 900.0 * sqrt(0.12 / aspect)));
  *h = (int)lround(fmin(fmax((*w - 140) * aspect + 130, 300), 900));
}
