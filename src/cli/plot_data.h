/* vesiflow workbench: what the kinds of plot share (plot.h is the command's).
 *
 * plot.c        the command, the gnuplot process, terminals and files;
 * plot_kinds.c  every kind of plot: its arguments, datablocks and plot command;
 * plot_data.c   what the kinds share: the `table` writers' text split into cells, axis
 *               labels with units, titles, ranges, datablocks.
 * Dependencies run one way: plot.c -> plot_kinds.c -> plot_data.c. */
#ifndef VF_PLOT_DATA_H
#define VF_PLOT_DATA_H

#include <stdio.h>

#include "args.h"
#include "physics_commands.h"
#include "scene.h"
#include "session.h"

/* ---- a table of the `table` command, split into cells (plot_data.c) ---- */

typedef struct plot_table {
  char *text;
  int ncol, nrow; /* nrow data rows after the header */
  char **cell;    /* (nrow + 1) x ncol, row 0 the header; NULL where a row is short */
} plot_table;

void plot_table_free(plot_table *t);
/* Table `what` (with `arg` for mode K, fq for field) from the writer of the `table`
 * command, at full precision. */
int plot_table_get_field(vf_session *s, vf_scene *scene, const char *what, const char *arg,
                         const field_request *fq, plot_table *t);
int plot_table_get(vf_session *s, vf_scene *scene, const char *what, const char *arg,
                   plot_table *t);
/* The column named `name`, or -1. */
int plot_table_col(const plot_table *t, const char *name);
/* Cell of data row i (0-based) in column c, or "-". */
const char *plot_table_at(const plot_table *t, int i, int c);
/* The numeric value of a cell; 0 when it is missing or not a number. */
int plot_table_num(const plot_table *t, int i, int c, double *x);
/* The header names, for error messages: "a, b, c". */
void plot_table_names(const plot_table *t, int from, char *buf, size_t n);

/* ---- a plot in the making ---- */

#define PLOT_WORDS 32

typedef struct plot_job {
  vf_session *s;
  vf_scene *scene;
  const struct plot_kind *kind;
  const char *word[PLOT_WORDS]; /* the arguments after the kind */
  int nword;
  int n_modes; /* plot spectrum n=K */
  int have_extent;
  double x0, x1, y0, y1;
  int dumb;      /* drawn in character cells */
  double aspect; /* height / width of the data drawn with equal axes (0: not such a plot) */
  const char *unit;
  FILE *f; /* datablocks and commands */
} plot_job;

typedef struct plot_kind {
  const char *name;
  const char *data;   /* the table its data come from (NULL: the shape itself) */
  const char *xlabel; /* axis labels ("%s" is the length unit); NULL: from the columns */
  const char *ylabel;
  int (*draw)(plot_job *j);
  int takes_n;       /* reads n=K (the number of modes) */
  const char *words; /* its arguments' words for completion, in synopsis form */
} plot_kind;

/* A single-quoted gnuplot string ('' stands for '). */
void plot_gp_string(FILE *f, const char *text);
/* The axis label of a table column, with its unit. */
void plot_column_label(const plot_job *j, const char *name, char *buf, size_t n);
/* `text` with "%s" replaced by the length unit. */
void plot_with_unit(const plot_job *j, const char *text, char *buf, size_t n);
/* The axis labels ("%s" is the length unit) and the title. */
void plot_labels(plot_job *j, const char *x, const char *y);
void plot_title(plot_job *j, const char *text);
/* A title of two lines (gnuplot's string concatenation around a newline). */
void plot_title_lines(plot_job *j, const char *first, const char *second);
/* "[what: ]branch, N = N: v = V, rate = X kappa/(eta u^3), t = T" of the current scene, in
 * the current units (the rate and t at six digits, v at four). */
void plot_scene_caption(const plot_job *j, const char *what, char *buf, size_t n);
/* The extent of the data drawn (for ranges gnuplot cannot choose: a single point). */
void plot_extent(plot_job *j, double x, double y);
/* Ranges around a single point, where gnuplot cannot choose them. */
void plot_fix_ranges(plot_job *j);
/* Datablock $name holding columns cols[0..n) of the table rows for which keep() is
 * true (all rows when keep is NULL); columns 1..ny are drawn against column 0.
 * Returns the number of rows whose first two columns are numbers. */
int plot_datablock(plot_job *j, const char *name, const plot_table *t, const int *cols, int n,
                   int ny, int (*keep)(const plot_table *, int, const void *), const void *ctx);
/* The canvas (pixels) of a plot of equal axes whose data are `aspect` times as high as
 * wide. */
void plot_canvas(double aspect, int *w, int *h);

#endif
