/* vesiflow workbench: the full-screen dashboard of `watch` (ncursesw).
 *
 * It is a progress hook (progress_display.h): the screen is entered when the command begins its
 * computation and left when it ends, so readline never runs inside curses.  The
 * computation stays in this thread; the hook is called at every history row or
 * branch point and, throttled, between them from the velocity provider: there the
 * keys are polled (nodelay getch) and the screen redrawn at about 10 Hz.
 *
 *   p  pause / resume (the computation waits inside the hook)
 *   i  interrupt: sets vf_interrupted, the same path as Ctrl-C (last good state kept)
 *   q  leave the view; the command goes on with line-mode progress on stderr
 *
 * Ctrl-C stays a signal (cbreak mode, not raw).  While the screen is up the dashboard
 * alone handles SIGWINCH: its handler sets a flag, and the next poll reads the new
 * size, resizes the screen and redraws (the previous handler is restored after).  What the command
 * prints on the session's output meanwhile is captured, shown in the message panel and written to
 * the real output when the screen is left.  The meridian is drawn in Unicode braille cells (2 x 4
 * dots per cell) when the locale is UTF-8, else in ASCII half cells. */
#include "config.h"

#ifdef HAVE_CURSES
#include <curses.h>
#include <langinfo.h>
#include <locale.h>
#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include "dashboard.h"

#include "diagnostics.h"
#include "progress_display.h"
#include "session.h"

#define TREND 24   /* values kept for the trend of each observable */
#define NOBS 8     /* observables shown */
#define NMSG 32    /* messages kept */
#define REDRAW 0.1 /* seconds between redraws */
#define CANVAS_MAX 1024

typedef struct dash {
  SCREEN *screen;
  int up, utf8;
  int paused;
  vf_task task;
  double wall0, pause_start, paused_total, last_draw;
  double vn0;
  vf_progress_point point;
  int have_point;
  vf_shape shape;
  int have_shape;
  double scale; /* dots per length unit, shrinks only: the stretching stays visible */
  double trend[NOBS][TREND];
  int ntrend;
  char msgs[NMSG][200];
  int nmsg;
  FILE *saved_out, *mem;
  char *membuf;
  size_t memlen, mem_seen;
  unsigned char dots[CANVAS_MAX * CANVAS_MAX / 8 + 1];
} dash;

static dash D;
static volatile sig_atomic_t winch_seen;
static struct sigaction old_winch;

static void on_winch(int sig) {
  (void)sig;
  winch_seen = 1;
}

static void check_resize(void) {
  if (!winch_seen || !D.up) return;
  winch_seen = 0;
  struct winsize ws;
  if (ioctl(STDOUT_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_row > 0 && ws.ws_col > 0)
    resizeterm(ws.ws_row, ws.ws_col);
  clearok(stdscr, TRUE);
}

static void push_message(const char *msg) {
  if (D.nmsg == NMSG) {
    memmove(D.msgs[0], D.msgs[1], sizeof D.msgs[0] * (NMSG - 1));
    D.nmsg--;
  }
  snprintf(D.msgs[D.nmsg++], sizeof D.msgs[0], "%s", msg);
}

/* New complete lines the command printed on the captured output. */
static void collect_output(void) {
  if (!D.mem) return;
  fflush(D.mem);
  while (D.mem_seen < D.memlen) {
    const char *start = D.membuf + D.mem_seen;
    const char *nl = memchr(start, '\n', D.memlen - D.mem_seen);
    if (!nl) break;
    char line[200];
    size_t n = (size_t)(nl - start);
    if (n >= sizeof line) n = sizeof line - 1;
    memcpy(line, start, n);
    line[n] = 0;
    push_message(line);
    D.mem_seen = (size_t)(nl - D.membuf) + 1;
  }
}

static double elapsed(void) {
  double now = progress_clock();
  double paused = D.paused_total + (D.paused ? now - D.pause_start : 0.0);
  return now - D.wall0 - paused;
}

/* ---- drawing ---- */

static void put_utf8(unsigned cp) {
  char b[5];
  if (cp < 0x80) {
    b[0] = (char)cp, b[1] = 0;
  } else if (cp < 0x800) {
    b[0] = (char)(0xc0 | (cp >> 6)), b[1] = (char)(0x80 | (cp & 0x3f)), b[2] = 0;
  } else {
    b[0] = (char)(0xe0 | (cp >> 12)), b[1] = (char)(0x80 | ((cp >> 6) & 0x3f));
    b[2] = (char)(0x80 | (cp & 0x3f)), b[3] = 0;
  }
  addstr(b);
}

static void set_dot(int w, int h, int x, int y) {
  if (x < 0 || y < 0 || x >= w || y >= h) return;
  const long k = (long)y * w + x;
  D.dots[k >> 3] |= (unsigned char)(1u << (k & 7));
}

static int get_dot(int w, int h, int x, int y) {
  if (x < 0 || y < 0 || x >= w || y >= h) return 0;
  const long k = (long)y * w + x;
  return (D.dots[k >> 3] >> (k & 7)) & 1;
}

/* The meridian and its mirror image, z along the rows (the extension axis drawn
 * horizontally), in the box at (top, left) of rows x cols cells. */
static void draw_shape(int top, int left, int rows, int cols) {
  if (rows < 3 || cols < 6) return;
  const int sx = D.utf8 ? 2 : 1, sy = D.utf8 ? 4 : 2;
  int w = cols * sx, h = rows * sy;
  if (w > CANVAS_MAX) w = CANVAS_MAX;
  if (h > CANVAS_MAX) h = CANVAS_MAX;
  memset(D.dots, 0, ((size_t)w * h + 7) / 8);
  /* the axis, dotted */
  for (int x = 0; x < w; x += 3) set_dot(w, h, x, h / 2);
  if (D.have_shape) {
    enum { M = 1600 };
    double zmax = 0.0, rmax = 0.0, zc = 0.0;
    double rho[M + 1], z[M + 1];
    int ok = 1;
    for (int i = 0; i <= M; ++i) {
      if (vf_shape_point(&D.shape, (double)i / M, &rho[i], &z[i], NULL, NULL) ||
          !isfinite(rho[i]) || !isfinite(z[i]))
        ok = 0;
    }
    if (ok) {
      double zlo = z[0], zhi = z[0];
      for (int i = 0; i <= M; ++i) {
        if (z[i] < zlo) zlo = z[i];
        if (z[i] > zhi) zhi = z[i];
        if (fabs(rho[i]) > rmax) rmax = fabs(rho[i]);
      }
      zc = 0.5 * (zlo + zhi);
      zmax = 0.5 * (zhi - zlo);
      if (zmax > 0.0 && rmax > 0.0) {
        double sc = fmin((w / 2 - 2) / zmax, (h / 2 - 1) / rmax);
        if (!(D.scale > 0.0) || sc < D.scale) D.scale = sc;
        for (int i = 0; i <= M; ++i) {
          const int x = (int)lround(w / 2 + (z[i] - zc) * D.scale);
          set_dot(w, h, x, (int)lround(h / 2 - rho[i] * D.scale));
          set_dot(w, h, x, (int)lround(h / 2 + rho[i] * D.scale));
        }
      }
    }
  }
  static const unsigned bit[4][2] = {{0x01, 0x08}, {0x02, 0x10}, {0x04, 0x20}, {0x40, 0x80}};
  for (int r = 0; r < rows && r * sy < h; ++r) {
    move(top + r, left);
    for (int c = 0; c < cols && c * sx < w; ++c) {
      unsigned b = 0;
      if (D.utf8) {
        for (int dy = 0; dy < 4; ++dy)
          for (int dx = 0; dx < 2; ++dx)
            if (get_dot(w, h, c * 2 + dx, r * 4 + dy)) b |= bit[dy][dx];
        if (b)
          put_utf8(0x2800 + b);
        else
          addch(' ');
      } else {
        const int up = get_dot(w, h, c, r * 2), down = get_dot(w, h, c, r * 2 + 1);
        addch(up && down ? ':' : up ? '\'' : down ? '.' : ' ');
      }
    }
  }
}

static void draw_spark(const double *v, int n, int width) {
  if (n <= 0 || width <= 0) return;
  if (n > width) v += n - width, n = width;
  double lo = v[0], hi = v[0];
  for (int i = 0; i < n; ++i) {
    if (!isfinite(v[i])) continue;
    if (!isfinite(lo) || v[i] < lo) lo = v[i];
    if (!isfinite(hi) || v[i] > hi) hi = v[i];
  }
  static const char ascii[] = "_.,-~=*#";
  for (int i = 0; i < n; ++i) {
    int k = 0;
    if (!isfinite(v[i])) {
      addch(' ');
      continue;
    }
    if (hi > lo) k = (int)lround(7.0 * (v[i] - lo) / (hi - lo));
    k = k < 0 ? 0 : k > 7 ? 7 : k;
    if (D.utf8)
      put_utf8(0x2581 + (unsigned)k);
    else
      addch(ascii[k]);
  }
}

static const char *num(double x, const char *fmt, char buf[32]) {
  if (!isfinite(x)) return "-";
  snprintf(buf, 32, fmt, x == 0.0 ? 0.0 : x);
  return buf;
}

static void title(char *buf, size_t n) {
  const vf_task *t = &D.task;
  const double u = t->u > 0.0 ? t->u : 1.0, u3 = u * u * u;
  char b[3][32];
  switch (t->kind) {
  case VF_TASK_STEP:
  case VF_TASK_RUN:
    snprintf(buf, n, "%s to t=%s%s%s", progress_task_name(t->kind),
             num(t->t_end / u3, "%.6g", b[0]), t->every > 0.0 ? " every=" : "",
             t->every > 0.0 ? num(t->every / u3, "%.4g", b[1]) : "");
    break;
  case VF_TASK_RELAX:
    snprintf(buf, n, "relax to max|v.n| <= %s", num(t->vn_tol * u * u, "%.3g", b[0]));
    break;
  case VF_TASK_CONTINUE:
    snprintf(buf, n, "continue rate %s -> %s", num(t->rate0 * u3, "%.6g", b[0]),
             num(t->rate_end * u3, "%.6g", b[1]));
    break;
  case VF_TASK_STATIONARY:
    snprintf(buf, n, "stationary at rate %s (Newton)", num(t->rate0 * u3, "%.6g", b[0]));
    break;
  default: snprintf(buf, n, "?");
  }
}

static void draw(void) {
  if (!D.up) return;
  collect_output();
  D.last_draw = progress_clock();
  erase();
  const int W = COLS, H = LINES;
  if (W < 40 || H < 16) {
    mvaddstr(0, 0, "vesiflow watch: terminal too small (40x16)");
    mvaddstr(1, 0, "p pause  i interrupt  q leave");
    refresh();
    return;
  }
  char line[512], b[8][32];
  /* title */
  attron(A_REVERSE);
  mvhline(0, 0, ' ', W);
  title(line, sizeof line);
  mvprintw(0, 1, "vesiflow watch: %.*s%s", W - 40, line, D.paused ? "  [PAUSED]" : "");
  mvaddstr(0, W - 31 > 0 ? W - 31 : 0, "p pause  i interrupt  q leave");
  attroff(A_REVERSE);
  /* layout: canvas, observables (4 rows), progress, messages */
  const int nmsg = H >= 24 ? 4 : 2;
  const int canvas_rows = H - 1 - 2 - 4 - 1 - nmsg - 1;
  /* canvas box */
  const int ctop = 1;
  mvhline(ctop, 0, D.utf8 ? '-' : '-', W);
  mvaddstr(ctop, 2, " meridian (z horizontal) ");
  draw_shape(ctop + 1, 1, canvas_rows, W - 2);
  mvhline(ctop + 1 + canvas_rows, 0, '-', W);
  /* observables */
  const vf_task *t = &D.task;
  const vf_progress_point *p = &D.point;
  const double u = t->u > 0.0 ? t->u : 1.0, u3 = u * u * u;
  const int cont = t->kind == VF_TASK_CONTINUE;
  const char *labels[NOBS] = {cont ? "rate" : "t", "L",     "R", "e", "sigma0",
                              "max|v.n|",          "drift", "N"};
  double vals[NOBS] = {cont ? p->rate * u3 : p->t / u3,
                       p->L / u,
                       p->R / u,
                       p->e,
                       p->sigma0 * u * u,
                       p->have_vn ? p->vn * u * u : NAN,
                       p->have_vn ? p->drift : NAN,
                       p->N};
  const char *fmts[NOBS] = {"%.8g", "%.8g", "%.8g", "%.8g", "%.6g", "%.3e", "%.2e", "%.0f"};
  const int orow = ctop + 2 + canvas_rows, half = W / 2;
  for (int k = 0; k < NOBS; ++k) {
    const int r = orow + k % 4, c = (k / 4) * half;
    mvprintw(r, c + 1, "%-8s %-14s", labels[k], D.have_point ? num(vals[k], fmts[k], b[0]) : "-");
    move(r, c + 25);
    int n = D.ntrend < TREND ? D.ntrend : TREND;
    double v[TREND];
    for (int i = 0; i < n; ++i) v[i] = D.trend[k][(D.ntrend - n + i) % TREND];
    draw_spark(v, n, half - 27);
  }
  /* progress */
  const int prow = orow + 4;
  double f =
      D.have_point ? progress_fraction(t, p, D.vn0) : (t->kind == VF_TASK_STATIONARY ? -1 : 0);
  char eta[32];
  progress_eta(elapsed(), f, eta, sizeof eta);
  const int barw = W - 34 > 10 ? W - 34 : 10;
  move(prow, 1);
  addch('[');
  const int fill = f >= 0.0 ? (int)lround(f * barw) : 0;
  for (int i = 0; i < barw; ++i) addch(f < 0.0 ? (i % 8 == 0 ? '?' : ' ') : i < fill ? '#' : '.');
  addch(']');
  if (f >= 0.0)
    printw(" %3.0f%%  ETA %s", 100.0 * f, eta);
  else
    printw(" ETA -");
  /* messages */
  for (int i = 0; i < nmsg; ++i) {
    int k = D.nmsg - nmsg + i;
    if (k < 0) continue;
    mvprintw(prow + 1 + i, 1, "%.*s", W - 2, D.msgs[k]);
  }
  attron(A_DIM);
  mvprintw(H - 1, 1, "%s  elapsed %.0fs", D.paused ? "PAUSED (p resumes)" : "running", elapsed());
  attroff(A_DIM);
  refresh();
}

/* ---- entering and leaving the screen ---- */

static void leave_screen(vf_session *s) {
  if (D.up) {
    endwin();
    delscreen(D.screen);
    D.screen = NULL;
    D.up = 0;
    sigaction(SIGWINCH, &old_winch, NULL);
  }
  if (D.mem) {
    fclose(D.mem);
    D.mem = NULL;
    s->out = D.saved_out;
    if (D.membuf && D.memlen) fwrite(D.membuf, 1, D.memlen, s->out);
    fflush(s->out);
    free(D.membuf);
    D.membuf = NULL;
    D.memlen = D.mem_seen = 0;
  }
}

void dashboard_leave(vf_session *s) { leave_screen(s); }

static void dash_begin(void *ctx, vf_session *s, const vf_task *task);

static void handle_key(vf_session *s, int ch) {
  switch (ch) {
  case 'p':
  case 'P':
    if (D.paused) {
      D.paused_total += progress_clock() - D.pause_start;
      D.paused = 0;
      push_message("resumed");
    } else {
      D.paused = 1;
      D.pause_start = progress_clock();
      push_message("paused: p resumes, i interrupts");
    }
    break;
  case 'i':
  case 'I':
  case 3: /* Ctrl-C delivered as a key */
    vf_interrupted = 1;
    if (D.paused) D.paused_total += progress_clock() - D.pause_start;
    D.paused = 0;
    push_message("interrupting: the last good state is kept");
    break;
  case 'q':
  case 'Q':
    if (D.paused) D.paused_total += progress_clock() - D.pause_start;
    D.paused = 0;
    leave_screen(s);
    fprintf(stderr, "watch: view left; the command goes on (progress below, Ctrl-C interrupts)\n");
    progress_set_hook(s, &vf_line_progress);
    if (vf_line_progress.begin) vf_line_progress.begin(vf_line_progress.ctx, s, &D.task);
    break;
  case KEY_RESIZE: clearok(stdscr, TRUE); break; /* if ncurses saw it first */
  default: break;
  }
}

static void poll_keys(vf_session *s) {
  int ch;
  if (winch_seen && D.up) {
    check_resize();
    draw();
  }
  while (D.up && (ch = getch()) != ERR) {
    handle_key(s, ch);
    if (D.up) draw();
  }
  if (D.up && D.paused) {
    timeout(100);
    while (D.up && D.paused && !vf_interrupted) {
      check_resize();
      draw();
      ch = getch();
      if (ch != ERR) handle_key(s, ch);
    }
    if (D.up) nodelay(stdscr, TRUE);
    if (D.paused) { /* interrupted by Ctrl-C while paused */
      D.paused_total += progress_clock() - D.pause_start;
      D.paused = 0;
    }
  }
}

/* The terminal is restored even if the program exits with the screen up. */
static void restore_at_exit(void) {
  if (D.up) endwin();
}

static void dash_begin(void *ctx, vf_session *s, const vf_task *task) {
  (void)ctx;
  static int registered;
  if (!registered) registered = atexit(restore_at_exit) == 0;
  if (D.up) return;
  memset(&D, 0, sizeof D);
  D.task = *task;
  D.wall0 = progress_clock();
  D.vn0 = -1.0;
  setlocale(LC_CTYPE, "");
#ifdef HAVE_NCURSESW
  const char *cs = nl_langinfo(CODESET);
  D.utf8 = cs && (strcmp(cs, "UTF-8") == 0 || strcmp(cs, "utf8") == 0);
#endif
  fflush(stdout);
  D.screen = newterm(NULL, stdout, stdin);
  if (!D.screen) {
    cli_diag(s, "note", "watch: cannot start the dashboard on this terminal: line mode");
    progress_set_hook(s, &vf_line_progress);
    vf_line_progress.begin(vf_line_progress.ctx, s, task);
    return;
  }
  D.up = 1;
  set_term(D.screen);
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_winch;
  sigemptyset(&sa.sa_mask);
  winch_seen = 0;
  sigaction(SIGWINCH, &sa, &old_winch);
  cbreak();
  noecho();
  nonl();
  keypad(stdscr, TRUE);
  nodelay(stdscr, TRUE);
  curs_set(0);
  /* capture what the command prints meanwhile */
  D.saved_out = s->out;
  D.mem = open_memstream(&D.membuf, &D.memlen);
  if (D.mem) s->out = D.mem;
  char t[160];
  title(t, sizeof t);
  push_message(t);
  draw();
}

static void dash_update(void *ctx, vf_session *s, const vf_task *task,
                        const vf_progress_point *pt) {
  (void)ctx, (void)task;
  if (!D.up) return;
  D.point = *pt;
  D.point.shape = NULL;
  D.have_point = 1;
  if (pt->shape) {
    D.shape = *pt->shape;
    D.have_shape = 1;
  }
  if (task->kind == VF_TASK_RELAX && D.vn0 < 0.0 && pt->have_vn) D.vn0 = pt->vn;
  const double u = D.task.u > 0.0 ? D.task.u : 1.0, u3 = u * u * u;
  const double v[NOBS] = {task->kind == VF_TASK_CONTINUE ? pt->rate * u3 : pt->t / u3,
                          pt->L / u,
                          pt->R / u,
                          pt->e,
                          pt->sigma0 * u * u,
                          pt->have_vn ? log10(fmax(pt->vn * u * u, 1e-300)) : NAN,
                          pt->have_vn ? log10(fmax(pt->drift, 1e-300)) : NAN,
                          pt->N};
  for (int k = 0; k < NOBS; ++k) D.trend[k][D.ntrend % TREND] = v[k];
  D.ntrend++;
  poll_keys(s);
  if (D.up && progress_clock() - D.last_draw >= REDRAW) draw();
}

static void dash_tick(void *ctx, vf_session *s, const vf_task *task, const vf_shape *shape) {
  (void)ctx, (void)task;
  if (!D.up) return;
  if (shape && !D.have_point) { /* before the first row: show where it starts */
    D.shape = *shape;
    D.have_shape = 1;
  }
  poll_keys(s);
  if (D.up && progress_clock() - D.last_draw >= REDRAW) draw();
}

static void dash_message(void *ctx, vf_session *s, const char *msg) {
  (void)ctx, (void)s;
  push_message(msg);
  if (D.up && progress_clock() - D.last_draw >= REDRAW) draw();
}

static void dash_end(void *ctx, vf_session *s, const vf_task *task, int status) {
  (void)ctx, (void)task, (void)status;
  leave_screen(s);
}

static const vf_progress_hook dash_hook = {NULL,      dash_begin,   dash_update,
                                           dash_tick, dash_message, dash_end};

const vf_progress_hook *dashboard_hook(vf_session *s, const char **why) {
  (void)s;
  *why = NULL;
  return &dash_hook;
}

#endif /* HAVE_CURSES */
