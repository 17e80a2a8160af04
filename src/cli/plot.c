/* vesiflow workbench: plots through one long-lived gnuplot process per session.
 *
 * gnuplot is looked up first ($GNUPLOT, else `gnuplot` on the PATH), started once
 * with its standard input on a pipe from us and its standard error on a pipe to us
 * (its standard output, where the dumb terminal draws, is ours).  Every batch of
 * commands ends with `print "MARKER"`; whatever gnuplot writes to its standard error
 * before the marker is an error message, shown to the user (warnings are shown and
 * the plot stands).  Data travel as named datablocks.  SIGPIPE is ignored (main);
 * when the pipe breaks the process is reaped and started again on the next plot.
 * Files are drawn into a temporary name and renamed when gnuplot has finished.
 *
 * Every kind of plot is a row of `plot_kinds` below: its name, the table its data
 * come from (the same writer as the `table` command), its axis labels, and a
 * function that reads its arguments and writes the datablocks and the plot command.  The
 * text a kind writes is the same for the session's gnuplot and for a standalone
 * script (`plot ... script FILE`, or `to FILE` without gnuplot). */
#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "plot.h"

#include "args.h"
#include "diagnostics.h"
#include "physics_commands.h"
#include "scene.h"
#include "session.h"
#include "values.h"

struct vf_plot {
  pid_t pid;
  FILE *to;        /* gnuplot's standard input */
  int from;        /* gnuplot's standard error */
  long serial;     /* marker counter */
  char window[64]; /* gnuplot's own start-up terminal (a window, or "unknown") */
};

int cmd_plot(vf_session *s, vf_scene *scene, vf_args *a);

/* The gnuplot program: $GNUPLOT (a path, or a name on the PATH), else gnuplot. NULL if
 * not found; the result is malloc'ed. */
static char *find_gnuplot(void) {
  const char *name = getenv("GNUPLOT");
  if (!name || !*name) name = "gnuplot";
  if (strchr(name, '/')) return access(name, X_OK) == 0 ? strdup(name) : NULL;
  const char *path = getenv("PATH");
  if (!path) path = "/usr/bin:/bin";
  size_t nl = strlen(name);
  for (const char *p = path;;) {
    const char *e = strchr(p, ':');
    size_t dl = e ? (size_t)(e - p) : strlen(p);
    char *cand = malloc(dl + nl + 2);
    if (!cand) return NULL;
    if (dl == 0)
      snprintf(cand, nl + 3, "./%s", name);
    else {
      memcpy(cand, p, dl);
      cand[dl] = '/';
      memcpy(cand + dl + 1, name, nl + 1);
    }
    struct stat sb;
    if (stat(cand, &sb) == 0 && S_ISREG(sb.st_mode) && access(cand, X_OK) == 0) return cand;
    free(cand);
    if (!e) break;
    p = e + 1;
  }
  return NULL;
}

void plot_close(vf_session *s) {
  vf_plot *p = s->plot;
  if (!p) return;
  if (p->to) {
    fputs("exit\n", p->to);
    fclose(p->to);
  }
  if (p->from >= 0) close(p->from);
  if (p->pid > 0) {
    /* Give gnuplot a moment to exit, then make sure. */
    for (int i = 0; i < 50; ++i) {
      if (waitpid(p->pid, NULL, WNOHANG) != 0) {
        p->pid = 0;
        break;
      }
      struct timespec ts = {0, 20000000};
      nanosleep(&ts, NULL);
    }
    if (p->pid > 0) {
      kill(p->pid, SIGTERM);
      waitpid(p->pid, NULL, 0);
    }
  }
  free(p);
  s->plot = NULL;
}

static int plot_exchange(vf_session *s, const char *text, char *reply, size_t rsz);

static int plot_open(vf_session *s, const char *gp) {
  int in[2], err[2];
  if (pipe(in) != 0) return cli_error(s, "pipe: %s", strerror(errno));
  if (pipe(err) != 0) {
    close(in[0]);
    close(in[1]);
    return cli_error(s, "pipe: %s", strerror(errno));
  }
  fflush(NULL);
  pid_t pid = fork();
  if (pid < 0) {
    close(in[0]), close(in[1]), close(err[0]), close(err[1]);
    return cli_error(s, "fork: %s", strerror(errno));
  }
  if (pid == 0) {
    dup2(in[0], STDIN_FILENO);
    dup2(err[1], STDERR_FILENO);
    close(in[0]), close(in[1]), close(err[0]), close(err[1]);
    signal(SIGINT, SIG_IGN); /* Ctrl-C is for vesiflow */
    signal(SIGPIPE, SIG_DFL);
    execl(gp, gp, (char *)NULL);
    _exit(127);
  }
  close(in[0]);
  close(err[1]);
  fcntl(in[1], F_SETFD, FD_CLOEXEC);
  fcntl(err[0], F_SETFD, FD_CLOEXEC);
  vf_plot *p = calloc(1, sizeof *p);
  if (!p || session_on_free(s, plot_close) != 0 || !(p->to = fdopen(in[1], "w"))) {
    free(p);
    close(in[1]);
    close(err[0]);
    kill(pid, SIGTERM);
    waitpid(pid, NULL, 0);
    return cli_error(s, "out of memory");
  }
  p->pid = pid;
  p->from = err[0];
  s->plot = p;
  /* Keep gnuplot's start-up terminal (its window, when it has one) for `set terminal
   * window`. */
  char reply[256];
  int r = plot_exchange(s, "set terminal push\nprint GPVAL_TERM", reply, sizeof reply);
  if (r != CMD_OK) return r;
  const char *last = strrchr(reply, '\n'); /* after any start-up messages */
  snprintf(p->window, sizeof p->window, "%.63s", last ? last + 1 : reply);
  return CMD_OK;
}

/* Send `text` and wait for the marker.  With `reply`, what gnuplot printed before the
 * marker is returned there (a query); otherwise it is gnuplot's error: CMD_ERROR with
 * its message, or CMD_OK after showing its warnings. */
static int plot_exchange(vf_session *s, const char *text, char *reply, size_t rsz) {
  vf_plot *p = s->plot;
  char marker[64];
  snprintf(marker, sizeof marker, "vf-done-%ld", ++p->serial);
  fflush(s->out);
  if (fputs(text, p->to) < 0 || fprintf(p->to, "\nprint \"%s\"\n", marker) < 0 ||
      fflush(p->to) != 0) {
    plot_close(s);
    return cli_error(s, "gnuplot stopped (broken pipe); it will be restarted by the next plot");
  }
  char buf[8192];
  size_t n = 0;
  int waited = 0;
  for (;;) {
    struct pollfd pf = {p->from, POLLIN, 0};
    int r = poll(&pf, 1, 100);
    if (r < 0 && errno != EINTR) break;
    if (vf_interrupted) {
      plot_close(s);
      return cli_error(s, "interrupted; gnuplot stopped");
    }
    if (r <= 0) {
      if (++waited > 600) { /* 60 s */
        plot_close(s);
        return cli_error(s, "gnuplot did not answer within 60 s; stopped it");
      }
      continue;
    }
    ssize_t k = read(p->from, buf + n, sizeof buf - 1 - n);
    if (k <= 0) {
      buf[n] = 0;
      plot_close(s);
      /* exec failure or a crash */
      return cli_error(s, "gnuplot exited%s%s", n ? ": " : "", buf);
    }
    n += (size_t)k;
    buf[n] = 0;
    char *m = strstr(buf, marker);
    if (m) {
      *m = 0;
      if (reply) {
        char *e = buf + strlen(buf);
        while (e > buf && (e[-1] == '\n' || e[-1] == ' ')) *--e = 0;
        snprintf(reply, rsz, "%s", buf);
        return CMD_OK;
      }
      /* Keep gnuplot's messages, drop its echo of the input and the caret lines. */
      char msg[1024], warn[1024];
      size_t ml = 0, wl = 0;
      msg[0] = warn[0] = 0;
      for (char *line = strtok(buf, "\n"); line; line = strtok(NULL, "\n")) {
        while (*line == ' ' || *line == '\t') ++line;
        if (!*line || strncmp(line, "gnuplot>", 8) == 0 || strspn(line, " ^") == strlen(line))
          continue;
        if (strncmp(line, "line ", 5) == 0 && strchr(line, ':')) line = strchr(line, ':') + 1;
        while (*line == ' ') ++line;
        const int is_warning = strncasecmp(line, "warning:", 8) == 0;
        if (is_warning) {
          line += 8;
          while (*line == ' ') ++line;
        }
        char *d = is_warning ? warn : msg;
        size_t *dl = is_warning ? &wl : &ml;
        int w = snprintf(d + *dl, sizeof msg - *dl, "%s%s", *dl ? "; " : "", line);
        if (w < 0 || (size_t)w >= sizeof msg - *dl) continue;
        *dl += (size_t)w;
      }
      if (ml) return cli_error(s, "gnuplot: %s", msg);
      if (wl) {
        char note[1100];
        snprintf(note, sizeof note, "plot: gnuplot: %s", warn);
        cli_diag(s, "warning", note);
      }
      return CMD_OK;
    }
    if (n >= sizeof buf - 1) { /* keep the tail, where the marker will be */
      memmove(buf, buf + n / 2, n - n / 2 + 1);
      n -= n / 2;
    }
  }
  plot_close(s);
  return cli_error(s, "lost contact with gnuplot");
}

/* ---- the data: a table of the `table` command, split into cells ---- */

typedef struct plot_table {
  char *text;
  int ncol, nrow; /* nrow data rows after the header */
  char **cell;    /* (nrow + 1) x ncol, row 0 the header; NULL where a row is short */
} plot_table;

static void table_free(plot_table *t) {
  free(t->text);
  free(t->cell);
  memset(t, 0, sizeof *t);
}

/* Table `what` (with `arg` for mode K, fq for field) from the writer of the `table`
 * command. */
static int table_get_field(vf_session *s, vf_scene *scene, const char *what, const char *arg,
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
    table_free(t);
    return r;
  }
  int lines = 0;
  for (char *c = t->text; *c; ++c) lines += *c == '\n';
  char *nl = strchr(t->text, '\n');
  t->ncol = 1;
  for (char *c = t->text; nl && c < nl; ++c) t->ncol += *c == '\t';
  t->cell = calloc((size_t)(lines + 1) * (size_t)t->ncol, sizeof *t->cell);
  if (!t->cell) {
    table_free(t);
    return cli_error(s, "out of memory");
  }
  int row = 0;
  for (char *line = t->text; *line && row <= lines;) {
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

static int table_get(vf_session *s, vf_scene *scene, const char *what, const char *arg,
                     plot_table *t) {
  const field_request fq = {.n = 40, .zmin = NAN};
  return table_get_field(s, scene, what, arg, &fq, t);
}

static int table_col(const plot_table *t, const char *name) {
  for (int c = 0; c < t->ncol; ++c)
    if (t->cell[c] && strcmp(t->cell[c], name) == 0) return c;
  return -1;
}

/* Cell of data row i (0-based) in column c, or "-". */
static const char *table_at(const plot_table *t, int i, int c) {
  const char *v = c >= 0 && i >= 0 && i < t->nrow ? t->cell[(i + 1) * t->ncol + c] : NULL;
  return v && *v ? v : "-";
}

/* The numeric value of a cell; 0 when it is missing or not a number. */
static int table_num(const plot_table *t, int i, int c, double *x) {
  const char *v = table_at(t, i, c), *why;
  return parse_number(v, x, &why);
}

/* The header names, for error messages: "a, b, c". */
static void table_names(const plot_table *t, int from, char *buf, size_t n) {
  size_t k = 0;
  buf[0] = 0;
  for (int c = from; c < t->ncol && k < n; ++c) {
    int w = snprintf(buf + k, n - k, "%s%s", k ? ", " : "", t->cell[c] ? t->cell[c] : "");
    if (w < 0) break;
    k += (size_t)w;
  }
}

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
  int dumb; /* drawn in character cells */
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
} plot_kind;

/* A single-quoted gnuplot string ('' stands for '). */
static void gp_string(FILE *f, const char *text) {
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
static void column_label(const plot_job *j, const char *name, char *buf, size_t n) {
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
static void with_unit(const plot_job *j, const char *text, char *buf, size_t n) {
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

static void labels(plot_job *j, const char *x, const char *y) {
  char bx[160], by[160];
  with_unit(j, x, bx, sizeof bx);
  with_unit(j, y, by, sizeof by);
  fputs("set xlabel ", j->f);
  gp_string(j->f, bx);
  fputs(" noenhanced\nset ylabel ", j->f);
  gp_string(j->f, by);
  fputs(" noenhanced\n", j->f);
}

static void title(plot_job *j, const char *text) {
  fputs("set title ", j->f);
  gp_string(j->f, text);
  fputs(" noenhanced\n", j->f);
}

/* "[what: ]branch, N = N: v = V, rate = X kappa/(eta u^3), t = T" of the current scene, in
 * the current units (the rate and t at six digits, v at four). */
static void scene_caption(const plot_job *j, const char *what, char *buf, size_t n) {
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
static void extent(plot_job *j, double x, double y) {
  if (!j->have_extent) {
    j->x0 = j->x1 = x;
    j->y0 = j->y1 = y;
    j->have_extent = 1;
  }
  j->x0 = fmin(j->x0, x), j->x1 = fmax(j->x1, x);
  j->y0 = fmin(j->y0, y), j->y1 = fmax(j->y1, y);
}

static void fix_ranges(plot_job *j) {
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
static int datablock(plot_job *j, const char *name, const plot_table *t, const int *cols, int n,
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
      const char *v = table_at(t, i, cols[c]);
      if (c < 2 && !table_num(t, i, cols[c], c ? &y : &x)) numeric = 0;
      if (c > 0 && c <= ny && table_num(t, i, cols[0], &x) && table_num(t, i, cols[c], &y))
        extent(j, x, y);
      fprintf(j->f, "%s%s", c ? " " : "", v);
    }
    fputc('\n', j->f);
    valid += numeric;
  }
  fputs("EOD\n", j->f);
  return valid;
}

/* ---- plot shape [with STATE...] ---- */

/* The canvas (pixels) of a plot of equal axes whose data are `aspect` times as high as
 * wide: 900 wide and as high as the data ask (from a strip to a square), wider for the
 * longest tubes. */
static void equal_axes_canvas(double aspect, int *w, int *h) {
  *w = aspect >= 0.12 ? 900 : (int)lround(fmin(1800.0, 900.0 * sqrt(0.12 / aspect)));
  *h = (int)lround(fmin(fmax((*w - 140) * aspect + 130, 300), 900));
}

/* The meridian as a datablock in the current units, rho >= 0 half; its extent in z and
 * rho widens j's (extent()). */
static int shape_datablock(plot_job *j, const char *name, const vf_shape *shape, double u) {
  vf_session *s = j->s;
  fprintf(j->f, "$%s << EOD\n# rho z\n", name);
  const int m = 401;
  for (int i = 0; i < m; ++i) {
    double tau = (double)i / (m - 1), rho, z;
    int st = vf_shape_point(shape, tau, &rho, &z, NULL, NULL);
    if (st) return cli_numeric(s, st, "shape");
    if (!isfinite(rho) || !isfinite(z)) return cli_numeric(s, VF_ENONFINITE, "shape");
    fprintf(j->f, "%.17g %.17g\n", rho / u == 0.0 ? 0.0 : rho / u, z / u == 0.0 ? 0.0 : z / u);
    extent(j, z / u, rho / u);
    extent(j, z / u, -rho / u);
  }
  fprintf(j->f, "EOD\n");
  return CMD_OK;
}

static int draw_shape(plot_job *j) {
  vf_session *s = j->s;
  const vf_scene *scene = j->scene;
  if (!scene->have_shape) return cli_error(s, "no shape yet (use sphere, spheroid or load)");
  if (j->nword > 0 && strcmp(j->word[0], "with") != 0)
    return cli_error(s, "shape: unexpected argument '%.60s' (expected with STATE...)", j->word[0]);
  if (j->nword == 1) return cli_error(s, "shape: missing STATE file after with");
  char err[VF_STATE_ERROR_MAX];
  double u;
  int st = scene_length_unit(scene, &u, err, sizeof err);
  if (st) return cli_numeric(s, st, "%s", err);
  int r = shape_datablock(j, "shape", &scene->shape, u);
  if (r) return r;
  vf_state *state = j->nword > 1 ? malloc(sizeof *state) : NULL;
  if (j->nword > 1 && !state) return cli_error(s, "out of memory");
  for (int i = 1; i < j->nword; ++i) {
    if (vf_state_load(j->word[i], state, err, sizeof err) != VF_OK) {
      free(state);
      return cli_error(s, "%s", err);
    }
    char name[32];
    snprintf(name, sizeof name, "with%d", i);
    if ((r = shape_datablock(j, name, &state->shape, u)) != CMD_OK) {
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
  j->aspect = zw > 0.0 ? (rw + 2.0 * pr) / (zw + 2.0 * pz) : 1.0;
  fprintf(j->f, "set xrange [%.17g:%.17g]\nset yrange [%.17g:%.17g]\n", j->x0 - pz, j->x1 + pz,
          j->y0 - pr, j->y1 + pr);
  /* on the short axis of a long tube a tick mark every 30 pixels or more, not gnuplot's
   * dozen on top of each other */
  if (!j->dumb && rw > 0.0 && zw > 2.0 * rw) {
    int w, h;
    equal_axes_canvas(j->aspect, &w, &h);
    const double ticks = fmin(4.0, fmax(2.0, floor((w - 140) * j->aspect / 30.0)));
    const double raw = (rw + 2.0 * pr) / ticks, p10 = pow(10.0, floor(log10(raw))), m = raw / p10;
    fprintf(j->f, "set ytics %.17g\n", (m >= 5.0 ? 5.0 : m >= 2.0 ? 2.0 : 1.0) * p10);
  }
  labels(j, j->kind->xlabel, j->kind->ylabel);
  char t[240];
  scene_caption(j, NULL, t, sizeof t);
  title(j, t);
  static const char *const colour[] = {"#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"};
  if (j->nword <= 1) {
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
  for (int i = 1; i < j->nword; ++i) {
    const char *c = colour[(i - 1) % 5];
    fprintf(j->f, ", \\\n     $with%d using 2:1 with lines lw 2 dt %d lc rgb \"%s\" title ", i,
            1 + (i % 4), c);
    gp_string(j->f, j->word[i]);
    fprintf(
        j->f,
        " noenhanced, \\\n     $with%d using 2:(-$1) with lines lw 2 dt %d lc rgb \"%s\" notitle",
        i, 1 + (i % 4), c);
  }
  fputc('\n', j->f);
  return CMD_OK;
}

/* ---- columns against a column: history, profile ---- */

/* Columns `names` of table `t` against column `x`; `what` names the plot. */
static int draw_columns(plot_job *j, plot_table *t, const char *x, const char **names, int n,
                        const char *block) {
  vf_session *s = j->s;
  int cols[PLOT_WORDS + 1];
  char known[512];
  table_names(t, 0, known, sizeof known);
  cols[0] = table_col(t, x);
  for (int i = 0; i <= n; ++i) {
    const char *name = i ? names[i - 1] : x;
    const int c = i ? table_col(t, name) : cols[0];
    if (c < 0) return cli_error(s, "%s: unknown column '%.40s' (%s)", j->kind->name, name, known);
    double v;
    int numeric = 0;
    for (int r = 0; r < t->nrow && !numeric; ++r) numeric = table_num(t, r, c, &v);
    if (t->nrow > 0 && !numeric)
      return cli_error(s, "%s: column '%.40s' has no numbers to plot", j->kind->name, name);
    cols[i] = c;
  }
  datablock(j, block, t, cols, n + 1, n, NULL, NULL);
  char lx[160], ly[160];
  if (j->kind->xlabel)
    with_unit(j, j->kind->xlabel, lx, sizeof lx);
  else
    column_label(j, x, lx, sizeof lx);
  /* the y label names every column drawn with its unit; the key sits outside the data */
  size_t k = 0;
  ly[0] = 0;
  for (int i = 0; i < n && k + 1 < sizeof ly; ++i) {
    char one[96];
    column_label(j, names[i], one, sizeof one);
    k += (size_t)snprintf(ly + k, sizeof ly - k, "%s%s", i ? ",  " : "", one);
    if (k >= sizeof ly) k = sizeof ly - 1;
  }
  labels(j, lx, ly);
  fputs(n > 1 ? "set key outside right top\n" : "unset key\n", j->f);
  /* a log axis where all values are positive and span more than two decades (drifts,
   * max |v.n|, dt), where a linear one draws them as zero */
  double ymin = HUGE_VAL, ymax = 0.0;
  int positive = 1;
  for (int i = 1; i <= n && positive; ++i)
    for (int r = 0; r < t->nrow; ++r) {
      double v;
      if (!table_num(t, r, cols[i], &v)) continue;
      if (!(v > 0.0)) {
        positive = 0;
        break;
      }
      ymin = fmin(ymin, v), ymax = fmax(ymax, v);
    }
  if (positive && ymax > 0.0 && ymax > 1e2 * ymin) fputs("set logscale y\n", j->f);
  fix_ranges(j);
  fputs("plot ", j->f);
  for (int i = 1; i <= n; ++i) {
    fprintf(j->f, "%s$%s using 1:%d with linespoints pt 7 ps 0.6 lw 2 title ",
            i > 1 ? ", \\\n     " : "", block, i + 1);
    gp_string(j->f, names[i - 1]);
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
  int r = table_get(s, j->scene, j->kind->data, NULL, &t);
  if (r) return r;
  if (t.nrow == 0) {
    table_free(&t);
    return cli_error(s, "history: no history yet (use run T)");
  }
  /* one name: against t; several: the others against the first */
  const char *x = j->nword == 1 ? "t" : j->word[0];
  const char **y = j->nword == 1 ? j->word : j->word + 1;
  char tt[240];
  scene_caption(j, "history", tt, sizeof tt);
  title(j, tt);
  r = draw_columns(j, &t, x, y, j->nword == 1 ? 1 : j->nword - 1, "history");
  table_free(&t);
  return r;
}

static int draw_profile(plot_job *j) {
  vf_session *s = j->s;
  if (j->nword == 0)
    return cli_error(s, "profile: missing column name (rho, z, H, sigma, v_rho, v_z, v_n)");
  if (!j->scene->have_shape) return cli_error(s, "no shape yet (use sphere, spheroid or load)");
  plot_table t;
  int r = table_get(s, j->scene, j->kind->data, NULL, &t);
  if (r) return r;
  char tt[240];
  scene_caption(j, "profile", tt, sizeof tt);
  title(j, tt);
  r = draw_columns(j, &t, "tau", j->word, j->nword, "profile");
  table_free(&t);
  return r;
}

/* ---- plot equilibria: e against v, one curve per branch ---- */

static int same_branch(const plot_table *t, int i, const void *name) {
  return strcmp(table_at(t, i, 0), name) == 0;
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
  int r = table_get(s, j->scene, j->kind->data, NULL, &t);
  if (r) return r;
  if (t.nrow == 0) {
    table_free(&t);
    return cli_error(s, "equilibria: no equilibria yet (use equilibrium v=X)");
  }
  /* rows sorted by branch, then v: each branch is a curve */
  const int cv = table_col(&t, "v"), ce = table_col(&t, "e");
  if (t.ncol >= 2 && cv == 1)
    qsort(t.cell + t.ncol, (size_t)t.nrow, (size_t)t.ncol * sizeof *t.cell, by_branch_v);
  static const char *const colour[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e"};
  const char *names[8];
  int nb = 0, cols[2] = {cv, ce}, valid[8];
  for (int i = 0; i < t.nrow && nb < 8; ++i) {
    int seen = 0;
    for (int k = 0; k < nb; ++k) seen |= strcmp(names[k], table_at(&t, i, 0)) == 0;
    if (seen) continue;
    names[nb] = table_at(&t, i, 0);
    char block[48];
    snprintf(block, sizeof block, "eq%d", nb);
    valid[nb] = datablock(j, block, &t, cols, 2, 1, same_branch, names[nb]);
    ++nb;
  }
  labels(j, j->kind->xlabel, j->kind->ylabel);
  title(j, "equilibrium shapes");
  fix_ranges(j);
  fputs("set key top right\nplot ", j->f);
  int first = 1;
  for (int k = 0; k < nb; ++k) {
    if (!valid[k]) continue;
    fprintf(j->f, "%s$eq%d using 1:2 with linespoints pt 7 ps 0.8 lw 2 lc rgb \"%s\" title ",
            first ? "" : ", \\\n     ", k, colour[k % 4]);
    gp_string(j->f, names[k]);
    fputs(" noenhanced", j->f);
    first = 0;
  }
  fputc('\n', j->f);
  table_free(&t);
  return CMD_OK;
}

/* ---- plot branch [Y]: Y against the rate, the unstable part dashed, folds marked ---- */

static int draw_branch(plot_job *j) {
  vf_session *s = j->s;
  if (j->nword > 1) return cli_error(s, "branch: unexpected argument '%.60s'", j->word[1]);
  const char *y = j->nword ? j->word[0] : "L/L0";
  plot_table t;
  int r = table_get(s, j->scene, j->kind->data, NULL, &t);
  if (r) return r;
  if (t.nrow == 0) {
    table_free(&t);
    return cli_error(s, "branch: no branch yet (use continue rate TO)");
  }
  const int relative = strcmp(y, "L/L0") == 0;
  const int cr = table_col(&t, "rate"), cy = table_col(&t, relative ? "L" : y);
  const int cs = table_col(&t, "stability"), cp = table_col(&t, "point");
  if (cy < 0 || cy == cs || cy == cp || cy == cr) {
    table_free(&t);
    return cli_error(s,
                     "branch: unknown column '%.40s' (L/L0, L, R, Rmax, e, sigma0, lambda_sym, "
                     "lambda_asym)",
                     y);
  }
  double l0 = 1.0;
  if (relative) {
    vf_scene ref = *j->scene;
    ref.shape = j->scene->reference;
    vf_observables o;
    char err[256];
    double u;
    if (scene_length_unit(j->scene, &u, err, sizeof err) || scene_observables(&ref, &o) ||
        !(o.half_length > 0.0)) {
      table_free(&t);
      return cli_error(s, "branch: no half-length L0 of the reference shape");
    }
    l0 = o.half_length / u;
  }
  /* stable and unstable runs; the point where the stability changes is in both */
  char *stable = NULL, *unstable = NULL, *folds = NULL;
  size_t ls, lu, lf;
  FILE *fs = open_memstream(&stable, &ls), *fu = open_memstream(&unstable, &lu),
       *ff = open_memstream(&folds, &lf);
  if (!fs || !fu || !ff) {
    if (fs) fclose(fs);
    if (fu) fclose(fu);
    if (ff) fclose(ff);
    free(stable), free(unstable), free(folds);
    table_free(&t);
    return cli_error(s, "out of memory");
  }
  int ns = 0, nu = 0, nf = 0, prev = -1, symmetric_only = 0;
  double px = 0, py = 0;
  for (int i = 0; i < t.nrow; ++i) {
    double x, v;
    if (!table_num(&t, i, cr, &x) || !table_num(&t, i, cy, &v)) {
      prev = -1;
      continue;
    }
    v /= l0;
    const int un = strcmp(table_at(&t, i, cs), "unstable") == 0;
    if (strcmp(table_at(&t, i, cs), "stable_sym") == 0) symmetric_only = 1;
    FILE *g = un ? fu : fs;
    if (prev >= 0 && prev != un) { /* join the runs */
      fprintf(g, "\n%.17g %.17g\n", px, py);
    } else if (prev < 0 && (un ? nu : ns) > 0)
      fputc('\n', g);
    fprintf(g, "%.17g %.17g\n", x, v);
    extent(j, x, v);
    un ? ++nu : ++ns;
    if (strcmp(table_at(&t, i, cp), "fold") == 0) {
      fprintf(ff, "%.17g %.17g\n", x, v);
      ++nf;
    }
    prev = un, px = x, py = v;
  }
  fclose(fs), fclose(fu), fclose(ff);
  if (ns + nu == 0) {
    free(stable), free(unstable), free(folds);
    table_free(&t);
    return cli_error(s, "branch: column '%.40s' has no numbers to plot%s", y,
                     strcmp(y, "lambda_asym") == 0 ? " (continue with asym)" : "");
  }
  fprintf(j->f, "$stable << EOD\n# rate %s\n%sEOD\n", y, stable);
  fprintf(j->f, "$unstable << EOD\n# rate %s\n%sEOD\n", y, unstable);
  fprintf(j->f, "$fold << EOD\n# rate %s\n%sEOD\n", y, folds);
  free(stable), free(unstable), free(folds);
  char lx[160], ly[160];
  column_label(j, "rate", lx, sizeof lx);
  if (relative) {
    const double rr = j->scene->reference_rate;
    char at[64];
    if (rr == 0.0)
      snprintf(at, sizeof at, " at rest");
    else if (isfinite(rr)) {
      char err[256];
      double u = 1.0;
      (void)scene_length_unit(j->scene, &u, err, sizeof err); /* it worked for l0 above */
      snprintf(at, sizeof at, ": the loaded state's, at rate %.6g", rr * u * u * u);
    } else
      snprintf(at, sizeof at, ": the reference shape's");
    snprintf(ly, sizeof ly, "L / L0  (L0 = %.6g %s%s)", l0, j->unit, at);
  } else {
    column_label(j, y, ly, sizeof ly);
  }
  labels(j, lx, ly);
  title(j, "stationary branch");
  fix_ranges(j);
  fputs("set key top left\nset offsets 0, graph 0.05, graph 0.05, graph 0.05\nplot ", j->f);
  const char *sep = "";
  if (ns) {
    fprintf(j->f, "$stable using 1:2 with lines lw 2 dt 1 lc rgb \"#1f77b4\" title '%s'",
            symmetric_only ? "stable to symmetric modes" : "stable");
    sep = ", \\\n     ";
  }
  if (nu) {
    fprintf(j->f, "%s$unstable using 1:2 with lines lw 2 dt 2 lc rgb \"#d62728\" title 'unstable'",
            sep);
    sep = ", \\\n     ";
  }
  if (nf)
    fprintf(j->f,
            "%s$fold using 1:2 with points pt 7 ps 1.5 lc rgb \"black\" title 'fold', \\\n"
            "     $fold using 1:2:(\"fold \") with labels right offset -1,0 notitle",
            sep);
  fputc('\n', j->f);
  table_free(&t);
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
  if (strcmp(table_at(t, i, m->ck), m->kind) != 0) return 0;
  return !m->parity || strcmp(table_at(t, i, m->cp), m->parity) == 0;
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
  int r = table_get(s, j->scene, j->kind->data, NULL, &t);
  if (r) return r;
  if (t.nrow == 0) {
    table_free(&t);
    return cli_error(s, "spectrum: no spectrum yet (use spectrum)");
  }
  const int ck = table_col(&t, "k"), cre = table_col(&t, "re"), cim = table_col(&t, "im");
  const int cols[3] = {by_index ? ck : cre, by_index ? cre : cim, ck};
  const int limit = j->n_modes > 0 ? j->n_modes : 8;
  mode_sel sym = {"sym", "shape", table_col(&t, "parity"), table_col(&t, "kind"), limit};
  mode_sel asym = sym, tr = sym;
  asym.parity = "asym";
  tr.parity = NULL;
  tr.kind = "translation";
  const int nsym = datablock(j, "sym", &t, cols, 3, 1, mode_keep, &sym);
  const int nasym = datablock(j, "asym", &t, cols, 3, 1, mode_keep, &asym);
  const int ntr = datablock(j, "translation", &t, cols, 3, 1, mode_keep, &tr);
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
  labels(j, lx, ly);
  char tt[96];
  snprintf(tt, sizeof tt, "spectrum: the leading %d modes", limit < t.nrow ? limit : t.nrow);
  title(j, tt);
  fix_ranges(j);
  fputs("set key top left\nset offsets graph 0.05, graph 0.05, graph 0.1, graph 0.1\nplot ", j->f);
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
  table_free(&t);
  return CMD_OK;
}

/* ---- plot mode K ---- */

static int draw_mode(plot_job *j) {
  vf_session *s = j->s;
  if (j->nword == 0)
    return cli_error(s, "mode: missing mode number K (see the k column of spectrum)");
  if (j->nword > 1) return cli_error(s, "mode: unexpected argument '%.60s'", j->word[1]);
  plot_table sp, t;
  int r = table_get(s, j->scene, j->kind->data, j->word[0], &t);
  if (r) return r;
  r = table_get(s, j->scene, "spectrum", NULL, &sp);
  if (r) {
    table_free(&t);
    return r;
  }
  const int k = atoi(j->word[0]);
  char tt[160];
  const char *im = table_at(&sp, k, 2);
  snprintf(tt, sizeof tt, "mode %d: lambda = %s%s%s%s (%s, %s)", k, table_at(&sp, k, 1),
           strcmp(im, "0") == 0 ? ""
           : im[0] == '-'       ? " "
                                : " + ",
           strcmp(im, "0") == 0 ? "" : im, strcmp(im, "0") == 0 ? "" : " i",
           table_at(&sp, k, table_col(&sp, "parity")), table_at(&sp, k, table_col(&sp, "kind")));
  table_free(&sp);
  title(j, tt);
  const int cols[2] = {0, 1};
  datablock(j, "mode", &t, cols, 2, 1, NULL, NULL);
  labels(j, j->kind->xlabel, j->kind->ylabel);
  fix_ranges(j);
  fputs("unset key\nset xzeroaxis\nset xrange [0:1]\n"
        "plot $mode using 1:2 with lines lw 2 lc rgb \"#1f77b4\"\n",
        j->f);
  table_free(&t);
  return CMD_OK;
}

/* ---- plot path [Y...]: the barrier path, F_eff (or columns Y) against L, or against
 * the asymmetry s after barrier asym (its table starts with s) ---- */

static int draw_path(plot_job *j) {
  vf_session *s = j->s;
  plot_table t;
  int r = table_get(s, j->scene, j->kind->data, NULL, &t);
  if (r) return r;
  static const char *defaults[] = {"F_eff"};
  const int asym = t.ncol > 0 && t.cell[0] && strcmp(t.cell[0], "s") == 0;
  title(j, asym ? "asymmetric barrier path: work of the force holding the asymmetry s"
                : "barrier path: work of the pulling force from the stable state");
  r = draw_columns(j, &t, asym ? "s" : "L", j->nword ? j->word : defaults, j->nword ? j->nword : 1,
                   "path");
  table_free(&t);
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
  int r = table_get_field(s, j->scene, "field", NULL, &fq, &t);
  if (r) return r;
  /* scan lines of constant z apart by a blank line: the grid gnuplot contours */
  const int c = table_col(&t, q);
  double lo = INFINITY, hi = -INFINITY;
  for (int i = 0; i < t.nrow; ++i) {
    double v;
    if (table_num(&t, i, c, &v)) lo = fmin(lo, v), hi = fmax(hi, v);
  }
  fputs("$field << EOD\n", j->f);
  for (int i = 0; i < t.nrow; ++i) {
    if (i > 0 && strcmp(table_at(&t, i, 1), table_at(&t, i - 1, 1)) != 0) fputc('\n', j->f);
    fprintf(j->f, "%s %s %s\n", table_at(&t, i, 0), table_at(&t, i, 1), table_at(&t, i, c));
  }
  fputs("EOD\n", j->f);
  table_free(&t);
  if ((r = shape_datablock(j, "shape", &j->scene->shape, u)) != CMD_OK) return r;
  fprintf(j->f, "set size ratio %s\n", j->dumb ? "-0.5" : "-1");
  labels(j, j->kind->xlabel, j->kind->ylabel);
  char tt[160];
  snprintf(tt, sizeof tt, "%s of the flow, rate = %.6g", q, j->scene->rate * u * u * u);
  title(j, tt);
  fputs("unset key\nset cblabel ", j->f);
  gp_string(j->f, q);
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

static const plot_kind plot_kinds[] = {
    {"shape", NULL, "z/%s", "rho/%s", draw_shape},
    {"history", "history", NULL, NULL, draw_history},
    {"equilibria", "equilibria", "reduced volume v", "e = E/(8 pi kappa)", draw_equilibria},
    {"profile", "profile", "tau", NULL, draw_profile},
    {"branch", "branch", NULL, NULL, draw_branch},
    {"spectrum", "spectrum", NULL, NULL, draw_spectrum},
    {"mode", "mode", "tau", "n . dR  (max |n . dR| = 1)", draw_mode},
    {"path", "path", NULL, NULL, draw_path},
    {"field", "field", "rho/%s", "z/%s", draw_field},
};
static const int n_plot_kinds = sizeof plot_kinds / sizeof *plot_kinds;

/* ---- terminals and files ---- */

/* gnuplot terminal for a file name from its extension. */
/* The terminal of a picture file, NULL for an unknown extension.  aspect > 0: a plot of
 * equal axes whose data are aspect times as high as wide; the canvas follows it (between
 * a strip and a square) instead of leaving the data a strip on a fixed canvas. */
static const char *terminal_for(const char *path, double aspect, char *buf, size_t n) {
  const char *dot = strrchr(path, '.');
  if (!dot) return NULL;
  int w = 800, h = 600;
  if (aspect > 0.0) equal_axes_canvas(aspect, &w, &h);
  if (strcmp(dot, ".png") == 0)
    snprintf(buf, n, "pngcairo size %d,%d", w, h);
  else if (strcmp(dot, ".svg") == 0)
    snprintf(buf, n, "svg size %d,%d", w, h);
  else if (strcmp(dot, ".pdf") == 0)
    snprintf(buf, n, "pdfcairo size %.2fin,%.2fin", 7.0, 7.0 * h / w);
  else
    return NULL;
  return buf;
}

/* 1 when the picture gnuplot wrote ends as its format ends: a full disk or a write error
 * inside gnuplot leaves a truncated file that gnuplot does not report (PNG: the IEND chunk
 * and its CRC; PDF: %%EOF near the end; SVG: the closing </svg>). */
static int picture_complete(const char *tmp, const char *to) {
  const char *dot = strrchr(to, '.');
  FILE *f = fopen(tmp, "rb");
  if (!f || !dot) {
    if (f) fclose(f);
    return 0;
  }
  unsigned char tail[64];
  size_t n = 0;
  if (fseek(f, -(long)sizeof tail, SEEK_END) != 0) rewind(f);
  n = fread(tail, 1, sizeof tail, f);
  fclose(f);
  static const unsigned char iend[12] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82};
  if (strcmp(dot, ".png") == 0) return n >= 12 && memcmp(tail + n - 12, iend, 12) == 0;
  const char *mark = strcmp(dot, ".pdf") == 0 ? "%%EOF" : "</svg>";
  const size_t m = strlen(mark);
  for (size_t i = 0; i + m <= n; ++i)
    if (memcmp(tail + i, mark, m) == 0) return 1;
  return 0;
}

static int quotable(const char *path) {
  for (const char *c = path; *c; ++c)
    if (*c == '"' || *c == '\\' || *c == '\n' || *c == '`') return 0;
  return *path != 0;
}

void plot_default_terminal(vf_session *s) {
  const char *d = getenv("DISPLAY"), *w = getenv("WAYLAND_DISPLAY");
  if (((d && *d) || (w && *w)) && strcmp(s->scene.terminal, "dumb") == 0)
    snprintf(s->scene.terminal, sizeof s->scene.terminal, "window");
}

/* Write a standalone script: the terminal, the data, the plot. */
static int write_script(vf_session *s, const char *path, const char *line, const char *term,
                        const char *to, const char *body) {
  char *text = NULL;
  size_t tlen = 0;
  FILE *g = open_memstream(&text, &tlen);
  if (!g) return cli_error(s, "out of memory");
  fprintf(g, "# vesiflow: plot %s (gnuplot >= 5; run with: gnuplot -p %s)\n", line, path);
  if (to)
    fprintf(g, "set terminal %s\nset output \"%s\"\n", term, to);
  else if (strcmp(term, "window") != 0)
    fprintf(g, "set terminal %s\n", term);
  fputs(body, g);
  if (to) fprintf(g, "unset output\n");
  fclose(g);
  char err[VF_STATE_ERROR_MAX];
  int status = CMD_OK;
  if (vf_file_write_atomic(path, text, tlen, err, sizeof err) != VF_OK)
    status = cli_error(s, "%s", err);
  free(text);
  return status;
}

int cmd_plot(vf_session *s, vf_scene *scene, vf_args *a) {
  const char *what = NULL, *to = NULL, *script = NULL;
  plot_job j;
  memset(&j, 0, sizeof j);
  j.s = s;
  j.scene = scene;
  char known[160];
  size_t kl = 0;
  for (int i = 0; i < n_plot_kinds; ++i)
    kl +=
        (size_t)snprintf(known + kl, sizeof known - kl, "%s%s", i ? ", " : "", plot_kinds[i].name);
  char need[200];
  snprintf(need, sizeof need, "WHAT (%s)", known);
  if (arg_word(s, a, need, 1, &what) < 0) return CMD_ERROR;
  for (int i = 0; i < n_plot_kinds; ++i)
    if (strcmp(what, plot_kinds[i].name) == 0) j.kind = &plot_kinds[i];
  if (!j.kind) return cli_error(s, "unknown plot kind '%.60s' (known: %s)", what, known);
  for (;;) {
    const char *kw;
    if (arg_word(s, a, "", 0, &kw) <= 0) break;
    const char **slot = strcmp(kw, "to") == 0 ? &to : strcmp(kw, "script") == 0 ? &script : NULL;
    if (!slot) {
      if (j.nword == PLOT_WORDS) return cli_error(s, "too many arguments");
      j.word[j.nword++] = kw;
      continue;
    }
    if (*slot) return cli_error(s, "%s given twice", kw);
    if (arg_word(s, a, kw[0] == 't' ? "FILE after to" : "FILE after script", 1, slot) < 0)
      return CMD_ERROR;
  }
  if (j.kind->draw == draw_spectrum &&
      arg_int_range(s, a, "n", 1, VF_SPECTRUM_MAX, "number of modes", &j.n_modes) < 0)
    return CMD_ERROR;
  if (arg_finish(s, a) < 0) return CMD_ERROR;
  const char *term = NULL;
  char term_buf[64];
  if (to) {
    if (!quotable(to)) return cli_error(s, "%.60s: file name not usable in gnuplot", to);
    if (!terminal_for(to, 0.0, term_buf, sizeof term_buf))
      return cli_error(s, "%.60s: expected a .png, .svg or .pdf file name", to);
  }
  if (script && !*script) return cli_error(s, "empty file name after script");
  /* The plot as gnuplot text. */
  char *body = NULL;
  size_t blen = 0;
  j.f = open_memstream(&body, &blen);
  if (!j.f) return cli_error(s, "out of memory");
  j.unit = scene->units == UNITS_R0 ? "R0" : "a";
  j.dumb = !to && strncmp(scene->terminal, "dumb", 4) == 0;
  if (j.kind->data) fputs("set datafile missing \"-\"\n", j.f);
  int r = j.kind->draw(&j);
  fclose(j.f);
  if (r) {
    free(body);
    return r;
  }
  if (to) term = terminal_for(to, j.aspect, term_buf, sizeof term_buf);
  char *gp = find_gnuplot();
  if (!gp && !to && !script) {
    free(body);
    return cli_error(s,
                     "gnuplot not found (install it or set GNUPLOT); 'plot %s to FILE' "
                     "or 'plot %s script FILE.gp' writes a script instead",
                     what, what);
  }
  /* the command as typed, for the script's first line */
  char line[256];
  snprintf(line, sizeof line, "%.250s", a->rest && *a->rest ? a->rest : what);
  for (char *c = line; *c; ++c)
    if (*c == '\n' || *c == '\r') *c = ' ';

  int status = CMD_OK;
  if (script) {
    status = write_script(s, script, line, to ? term : scene->terminal, to, body);
    if (status == CMD_OK && !s->quiet) fprintf(s->out, "plot: wrote %s\n", script);
    if (status != CMD_OK || !to) {
      free(body);
      free(gp);
      return status;
    }
  }
  if (!gp) { /* `to FILE` without gnuplot: the script instead */
    char *path = NULL;
    if (!script) {
      path = malloc(strlen(to) + 4);
      if (!path) {
        free(body);
        return cli_error(s, "out of memory");
      }
      sprintf(path, "%s.gp", to);
      status = write_script(s, path, line, term, to, body);
    }
    if (status == CMD_OK) {
      fflush(s->out);
      fprintf(stderr,
              "plot: gnuplot not found (install it or set GNUPLOT); wrote %s: run "
              "'gnuplot %s' to make %s\n",
              path ? path : script, path ? path : script, to);
    }
    free(path);
    free(body);
    return status;
  }
  if (!s->plot && (r = plot_open(s, gp)) != CMD_OK) {
    free(gp);
    free(body);
    return r;
  }
  free(gp);
  char *tmp = NULL;
  char *cmds = NULL;
  size_t clen = 0;
  FILE *c = open_memstream(&cmds, &clen);
  if (!c) {
    free(body);
    return cli_error(s, "out of memory");
  }
  if (to) {
    tmp = malloc(strlen(to) + 32);
    if (!tmp) {
      fclose(c);
      free(cmds);
      free(body);
      return cli_error(s, "out of memory");
    }
    sprintf(tmp, "%s.tmp.%ld", to, (long)getpid());
    /* Create the temporary here: when gnuplot cannot open its output it draws on
     * standard output instead, which would pour the image onto the terminal. */
    int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (fd < 0) {
      int e = errno;
      fclose(c);
      free(cmds);
      free(body);
      free(tmp);
      return cli_error(s, "cannot write %.200s: %s", to, strerror(e));
    }
    close(fd);
    fprintf(c, "reset\nset terminal %s\nset output \"%s\"\n", term, tmp);
  } else if (strcmp(scene->terminal, "window") == 0) {
    if (strcmp(s->plot->window, "unknown") == 0 || !s->plot->window[0]) {
      fclose(c);
      free(cmds);
      free(body);
      return cli_error(s, "this gnuplot has no window terminal (set terminal dumb, or plot to "
                          "FILE)");
    }
    fprintf(c, "reset\nset terminal pop\nset terminal push\n");
  } else {
    fprintf(c, "reset\nset terminal %s\n", scene->terminal);
  }
  fputs(body, c);
  if (to) fprintf(c, "unset output\n");
  fclose(c);
  free(body);
  status = plot_exchange(s, cmds, NULL, 0);
  free(cmds);
  if (to && tmp) {
    if (status == CMD_OK) {
      struct stat sb;
      if (stat(tmp, &sb) != 0 || sb.st_size == 0)
        status = cli_error(s, "%s: gnuplot wrote nothing", to);
      else if (!picture_complete(tmp, to))
        status = cli_error(s,
                           "%s: the picture gnuplot wrote is incomplete (%lld bytes: a full disk "
                           "or a write error); the old file kept",
                           to, (long long)sb.st_size);
      else if (rename(tmp, to) != 0)
        status = cli_error(s, "%s: %s", to, strerror(errno));
      else if (!s->quiet)
        fprintf(s->out, "plot: wrote %s\n", to);
    }
    if (status != CMD_OK) unlink(tmp);
  }
  free(tmp);
  return status;
}
