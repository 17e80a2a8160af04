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
 * The kinds of plot and their data are in plot_kinds.c and plot_data.c (plot.h). */
#include <errno.h>
#include <fcntl.h>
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
#include "plot_kinds.h"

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

/* ---- terminals and files ---- */

/* The terminal of a picture file, NULL for an unknown extension.  aspect > 0: a plot of
 * equal axes whose data are aspect times as high as wide; the canvas follows it (between
 * a strip and a square) instead of leaving the data a strip on a fixed canvas. */
static const char *terminal_for(const char *path, double aspect, char *buf, size_t n) {
  const char *dot = strrchr(path, '.');
  if (!dot) return NULL;
  int w = 800, h = 600;
  if (aspect > 0.0) plot_canvas(aspect, &w, &h);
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

/* plot WHAT [WORD...] [to FILE] [script FILE] [n=K]: the kind and its words into `j`. */
static int parse_plot_args(vf_session *s, vf_args *a, plot_job *j, const char **what,
                           const char **to, const char **script) {
  char known[160];
  size_t kl = 0;
  for (int i = 0; i < n_plot_kinds; ++i)
    kl +=
        (size_t)snprintf(known + kl, sizeof known - kl, "%s%s", i ? ", " : "", plot_kinds[i].name);
  char need[200];
  snprintf(need, sizeof need, "WHAT (%s)", known);
  if (arg_word(s, a, need, 1, what) < 0) return CMD_ERROR;
  for (int i = 0; i < n_plot_kinds; ++i)
    if (strcmp(*what, plot_kinds[i].name) == 0) j->kind = &plot_kinds[i];
  if (!j->kind) return cli_error(s, "unknown plot kind '%.60s' (known: %s)", *what, known);
  for (;;) {
    const char *kw;
    if (arg_word(s, a, "", 0, &kw) <= 0) break;
    const char **slot = strcmp(kw, "to") == 0 ? to : strcmp(kw, "script") == 0 ? script : NULL;
    if (!slot) {
      if (j->nword == PLOT_WORDS) return cli_error(s, "too many arguments");
      j->word[j->nword++] = kw;
      continue;
    }
    if (*slot) return cli_error(s, "%s given twice", kw);
    if (arg_word(s, a, kw[0] == 't' ? "FILE after to" : "FILE after script", 1, slot) < 0)
      return CMD_ERROR;
  }
  if (j->kind->takes_n &&
      arg_int_range(s, a, "n", 1, VF_SPECTRUM_MAX, "number of modes", &j->n_modes) < 0)
    return CMD_ERROR;
  if (arg_finish(s, a) < 0) return CMD_ERROR;
  return CMD_OK;
}

/* `to FILE` must name a picture gnuplot can be told to write, `script FILE` a file. */
static int check_output_names(vf_session *s, const char *to, const char *script) {
  if (to) {
    char term[64];
    if (!quotable(to)) return cli_error(s, "%.60s: file name not usable in gnuplot", to);
    if (!terminal_for(to, 0.0, term, sizeof term))
      return cli_error(s, "%.60s: expected a .png, .svg or .pdf file name", to);
  }
  if (script && !*script) return cli_error(s, "empty file name after script");
  return CMD_OK;
}

/* The plot as gnuplot text, the same for the session's gnuplot and for a script: in
 * *body, which the caller frees (NULL on failure). */
static int draw_plot(plot_job *j, const char *to, char **body) {
  size_t blen = 0;
  *body = NULL;
  j->f = open_memstream(body, &blen);
  if (!j->f) return cli_error(j->s, "out of memory");
  j->unit = j->scene->units == UNITS_R0 ? "R0" : "a";
  j->dumb = !to && strncmp(j->scene->terminal, "dumb", 4) == 0;
  if (j->kind->data) fputs("set datafile missing \"-\"\n", j->f);
  int r = j->kind->draw(j);
  fclose(j->f);
  if (r) {
    free(*body);
    *body = NULL;
  }
  return r;
}

/* The command as typed, on one line, for a script's first line. */
static void typed_command(const vf_args *a, const char *what, char *line, size_t n) {
  snprintf(line, n, "%.250s", a->rest && *a->rest ? a->rest : what);
  for (char *c = line; *c; ++c)
    if (*c == '\n' || *c == '\r') *c = ' ';
}

/* `to FILE` without gnuplot: the script that makes it instead (`script FILE` when given,
 * else FILE.gp), and how to run it. */
static int write_script_instead(vf_session *s, const char *script, const char *line,
                                const char *term, const char *to, const char *body) {
  int status = CMD_OK;
  char *path = NULL;
  if (!script) {
    path = malloc(strlen(to) + 4);
    if (!path) return cli_error(s, "out of memory");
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
  return status;
}

/* The temporary beside `to` that gnuplot draws into, created here: when gnuplot cannot
 * open its output it draws on standard output instead, which would pour the image onto
 * the terminal. */
static int create_temporary(vf_session *s, const char *to, char **tmp) {
  *tmp = malloc(strlen(to) + 32);
  if (!*tmp) return cli_error(s, "out of memory");
  sprintf(*tmp, "%s.tmp.%ld", to, (long)getpid());
  int fd = open(*tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) {
    int e = errno;
    free(*tmp);
    *tmp = NULL;
    return cli_error(s, "cannot write %.200s: %s", to, strerror(e));
  }
  close(fd);
  return CMD_OK;
}

/* What the session's gnuplot is sent: its terminal (the picture into the temporary *tmp
 * beside `to`, or the scene's terminal), then the plot. */
static int gnuplot_commands(vf_session *s, const vf_scene *scene, const char *to, const char *term,
                            const char *body, char **cmds, char **tmp) {
  size_t clen = 0;
  *cmds = *tmp = NULL;
  FILE *c = open_memstream(cmds, &clen);
  if (!c) return cli_error(s, "out of memory");
  int r = CMD_OK;
  if (to) {
    r = create_temporary(s, to, tmp);
    if (r == CMD_OK) fprintf(c, "reset\nset terminal %s\nset output \"%s\"\n", term, *tmp);
  } else if (strcmp(scene->terminal, "window") == 0) {
    if (strcmp(s->plot->window, "unknown") == 0 || !s->plot->window[0])
      r = cli_error(s, "this gnuplot has no window terminal (set terminal dumb, or plot to "
                       "FILE)");
    else
      fprintf(c, "reset\nset terminal pop\nset terminal push\n");
  } else {
    fprintf(c, "reset\nset terminal %s\n", scene->terminal);
  }
  if (r == CMD_OK) {
    fputs(body, c);
    if (to) fprintf(c, "unset output\n");
  }
  fclose(c);
  if (r != CMD_OK) {
    free(*cmds);
    *cmds = NULL;
  }
  return r;
}

/* The picture gnuplot drew into `tmp` replaces `to` when it is complete; else the old
 * file stays and the temporary goes. */
static int finish_picture(vf_session *s, const char *tmp, const char *to, int status) {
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
  return status;
}

/* The plot drawn by the session's gnuplot (started by the first plot): on its terminal,
 * or into `to`. */
static int plot_with_gnuplot(vf_session *s, const vf_scene *scene, const char *gp, const char *to,
                             const char *term, const char *body) {
  int r;
  if (!s->plot && (r = plot_open(s, gp)) != CMD_OK) return r;
  char *cmds, *tmp;
  if ((r = gnuplot_commands(s, scene, to, term, body, &cmds, &tmp)) != CMD_OK) return r;
  int status = plot_exchange(s, cmds, NULL, 0);
  free(cmds);
  if (to && tmp) status = finish_picture(s, tmp, to, status);
  free(tmp);
  return status;
}

int cmd_plot(vf_session *s, vf_scene *scene, vf_args *a) {
  const char *what = NULL, *to = NULL, *script = NULL;
  plot_job j;
  memset(&j, 0, sizeof j);
  j.s = s;
  j.scene = scene;
  int r = parse_plot_args(s, a, &j, &what, &to, &script);
  if (r == CMD_OK) r = check_output_names(s, to, script);
  char *body = NULL;
  if (r == CMD_OK) r = draw_plot(&j, to, &body);
  if (r != CMD_OK) return r;
  char term_buf[64];
  const char *term = to ? terminal_for(to, j.aspect, term_buf, sizeof term_buf) : NULL;
  char *gp = find_gnuplot();
  if (!gp && !to && !script) {
    free(body);
    return cli_error(s,
                     "gnuplot not found (install it or set GNUPLOT); 'plot %s to FILE' "
                     "or 'plot %s script FILE.gp' writes a script instead",
                     what, what);
  }
  char line[256];
  typed_command(a, what, line, sizeof line);
  int status = CMD_OK;
  if (script) {
    status = write_script(s, script, line, to ? term : scene->terminal, to, body);
    if (status == CMD_OK && !s->quiet) fprintf(s->out, "plot: wrote %s\n", script);
  }
  /* beside a script, a picture only for `to FILE` */
  if (status == CMD_OK && (to || !script))
    status = gp ? plot_with_gnuplot(s, scene, gp, to, term, body)
                : write_script_instead(s, script, line, term, to, body);
  free(body);
  free(gp);
  return status;
}
