/* vesiflow workbench: plots through one long-lived gnuplot process per session.
 *
 * gnuplot is looked up first ($GNUPLOT, else `gnuplot` on the PATH), started once
 * with its standard input on a pipe from us and its standard error on a pipe to us
 * (its standard output, where the dumb terminal draws, is ours).  Every batch of
 * commands ends with `print "MARKER"`; whatever gnuplot writes to its standard error
 * before the marker is an error message, shown to the user.  Data travel as named
 * datablocks.  SIGPIPE is ignored (main); when the pipe breaks the process is reaped
 * and started again on the next plot.  Files are drawn into a temporary name and
 * renamed when gnuplot has finished. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"

struct vf_plot {
  pid_t pid;
  FILE *to;    /* gnuplot's standard input */
  int from;    /* gnuplot's standard error */
  long serial; /* marker counter */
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
  if (!p || !(p->to = fdopen(in[1], "w"))) {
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
  return CMD_OK;
}

/* Send `text` and wait for the marker. Returns CMD_OK, or CMD_ERROR with gnuplot's
 * message. */
static int plot_send(vf_session *s, const char *text) {
  vf_plot *p = s->plot;
  char marker[64];
  snprintf(marker, sizeof marker, "vesiflow-marker-%ld", ++p->serial);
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
      /* Keep gnuplot's messages, drop its echo of the input and the caret lines. */
      char msg[1024];
      size_t ml = 0;
      msg[0] = 0;
      for (char *line = strtok(buf, "\n"); line; line = strtok(NULL, "\n")) {
        while (*line == ' ' || *line == '\t') ++line;
        if (!*line || strncmp(line, "gnuplot>", 8) == 0 || strspn(line, " ^") == strlen(line))
          continue;
        if (strncmp(line, "line ", 5) == 0 && strchr(line, ':')) line = strchr(line, ':') + 1;
        while (*line == ' ') ++line;
        int w = snprintf(msg + ml, sizeof msg - ml, "%s%s", ml ? "; " : "", line);
        if (w < 0 || (size_t)w >= sizeof msg - ml) break;
        ml += (size_t)w;
      }
      if (ml) return cli_error(s, "gnuplot: %s", msg);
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

/* The meridian as a datablock in the current units, rho >= 0 half. */
static int shape_datablock(vf_session *s, const vf_scene *scene, FILE *f, double *unit) {
  char err[256];
  double u;
  int st = scene_length_unit(scene, &u, err, sizeof err);
  if (st) return cli_numeric(s, st, "%s", err);
  *unit = u;
  fprintf(f, "$shape << EOD\n# rho z\n");
  const int m = 401;
  for (int i = 0; i < m; ++i) {
    double tau = (double)i / (m - 1), rho, z;
    st = vf_shape_point(&scene->shape, tau, &rho, &z, NULL, NULL);
    if (st) return cli_numeric(s, st, "shape");
    if (!isfinite(rho) || !isfinite(z)) return cli_numeric(s, VF_ENONFINITE, "shape");
    fprintf(f, "%.10g %.10g\n", rho / u == 0.0 ? 0.0 : rho / u, z / u == 0.0 ? 0.0 : z / u);
  }
  fprintf(f, "EOD\n");
  return CMD_OK;
}

static void shape_plot_commands(const vf_scene *scene, int dumb, FILE *f) {
  const char *u = scene->units == UNITS_R0 ? "R0" : "a";
  /* Equal aspect; the cells of the dumb terminal are about twice as high as wide. */
  fprintf(f, "set size ratio %s\n", dumb ? "-0.5" : "-1");
  fprintf(f,
          "set xlabel \"rho/%s\"\nset ylabel \"z/%s\"\n"
          "set title \"%s, N = %d\"\nunset key\n"
          "plot $shape using 1:2 with lines lw 2 lc rgb \"#1f77b4\", \\\n"
          "     $shape using (-$1):2 with lines lw 2 lc rgb \"#1f77b4\" notitle\n",
          u, u, scene->branch, scene->shape.n_harmonics);
}

/* gnuplot terminal for a file name from its extension. */
static const char *terminal_for(const char *path) {
  const char *dot = strrchr(path, '.');
  if (!dot) return NULL;
  if (strcmp(dot, ".png") == 0) return "pngcairo size 800,800";
  if (strcmp(dot, ".svg") == 0) return "svg size 800,800";
  if (strcmp(dot, ".pdf") == 0) return "pdfcairo";
  return NULL;
}

static int quotable(const char *path) {
  for (const char *c = path; *c; ++c)
    if (*c == '"' || *c == '\\' || *c == '\n' || *c == '`') return 0;
  return *path != 0;
}

int cmd_plot(vf_session *s, vf_scene *scene, vf_args *a) {
  const char *what = NULL, *to = NULL, *script = NULL;
  if (arg_word(s, a, "WHAT (shape)", 1, &what) < 0) return CMD_ERROR;
  for (;;) {
    const char *kw;
    if (arg_word(s, a, "", 0, &kw) <= 0) break;
    const char **slot = strcmp(kw, "to") == 0 ? &to : strcmp(kw, "script") == 0 ? &script : NULL;
    if (!slot)
      return cli_error(s, "unexpected argument '%.60s' (expected to FILE or script FILE)", kw);
    if (*slot) return cli_error(s, "%s given twice", kw);
    if (arg_word(s, a, kw[0] == 't' ? "FILE after to" : "FILE after script", 1, slot) < 0)
      return CMD_ERROR;
  }
  if (arg_finish(s, a) < 0) return CMD_ERROR;
  if (strcmp(what, "shape") != 0)
    return cli_error(s, "unknown plot kind '%.60s' (known: shape)", what);
  if (!scene->have_shape) return cli_error(s, "no shape yet (use sphere, spheroid or load)");
  const char *term = NULL;
  if (to) {
    if (!quotable(to)) return cli_error(s, "%.60s: file name not usable in gnuplot", to);
    term = terminal_for(to);
    if (!term) return cli_error(s, "%.60s: expected a .png, .svg or .pdf file name", to);
  }
  /* The plot as gnuplot text. */
  char *body = NULL;
  size_t blen = 0;
  FILE *f = open_memstream(&body, &blen);
  if (!f) return cli_error(s, "out of memory");
  double unit;
  int r = shape_datablock(s, scene, f, &unit);
  if (r) {
    fclose(f);
    free(body);
    return r;
  }
  shape_plot_commands(scene, !to && strncmp(scene->terminal, "dumb", 4) == 0, f);
  fclose(f);

  char *gp = NULL;
  int status = CMD_OK;
  char err[VF_STATE_ERROR_MAX];
  if (script || (to && !(gp = find_gnuplot()))) {
    /* A standalone script: the data, the terminal, the plot. */
    char *path = NULL;
    if (script)
      path = strdup(script);
    else {
      path = malloc(strlen(to) + 4);
      if (path) sprintf(path, "%s.gp", to);
    }
    char *text = NULL;
    size_t tlen = 0;
    FILE *g = path ? open_memstream(&text, &tlen) : NULL;
    if (!g) {
      free(path);
      free(body);
      return cli_error(s, "out of memory");
    }
    fprintf(g, "# vesiflow plot shape (gnuplot >= 5)\n");
    if (to)
      fprintf(g, "set terminal %s\nset output \"%s\"\n", term, to);
    else
      fprintf(g, "set terminal %s\n", scene->terminal);
    fputs(body, g);
    if (to) fprintf(g, "unset output\n");
    fclose(g);
    if (vf_write_file_atomic(path, text, tlen, err, sizeof err) != VF_OK)
      status = cli_error(s, "%s", err);
    else if (!script) {
      fflush(s->out);
      fprintf(stderr,
              "plot: gnuplot not found (install it or set GNUPLOT); wrote %s: run "
              "'gnuplot %s' to make %s\n",
              path, path, to);
    }
    free(text);
    free(path);
    free(gp);
    free(body);
    return status;
  }
  if (!gp) gp = find_gnuplot();
  if (!gp) {
    free(body);
    return cli_error(s, "gnuplot not found (install it or set GNUPLOT); 'plot shape to FILE' "
                        "or 'plot shape script FILE.gp' writes a script instead");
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
    if (tmp) sprintf(tmp, "%s.tmp.%ld", to, (long)getpid());
    fprintf(c, "reset\nset terminal %s\nset output \"%s\"\n", term, tmp ? tmp : to);
  } else {
    fprintf(c, "reset\nset terminal %s\n", scene->terminal);
  }
  fputs(body, c);
  if (to) fprintf(c, "unset output\n");
  fclose(c);
  free(body);
  status = plot_send(s, cmds);
  free(cmds);
  if (to && tmp) {
    if (status == CMD_OK) {
      struct stat sb;
      if (stat(tmp, &sb) != 0 || sb.st_size == 0)
        status = cli_error(s, "%s: gnuplot wrote nothing", to);
      else if (rename(tmp, to) != 0)
        status = cli_error(s, "%s: %s", to, strerror(errno));
    }
    if (status != CMD_OK) unlink(tmp);
  }
  free(tmp);
  return status;
}
