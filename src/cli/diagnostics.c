/* vesiflow workbench: the bottom layer -- the error of the current command, the
 * diagnostics with their location, Ctrl-C's flag, and the session's clean-up registry.
 * It uses nothing else of the workbench. */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "diagnostics.h"

#include "session.h"

volatile sig_atomic_t vf_interrupted = 0;

int session_on_free(vf_session *s, vf_cleanup_fn fn) {
  for (int i = 0; i < s->n_cleanups; ++i)
    if (s->cleanups[i] == fn) return 0;
  if (s->n_cleanups == VF_CLEANUP_MAX) return -1;
  s->cleanups[s->n_cleanups++] = fn;
  return 0;
}

void session_run_cleanups(vf_session *s) {
  /* the last registered first: a module may use what was set up before it */
  while (s->n_cleanups > 0) s->cleanups[--s->n_cleanups](s);
}

int cli_error(vf_session *s, const char *fmt, ...) {
  if (s->err_set) return CMD_ERROR; /* keep the first, most precise message */
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(s->err, sizeof s->err, fmt, ap);
  va_end(ap);
  s->err_set = 1;
  return CMD_ERROR;
}

int cli_numeric(vf_session *s, int status, const char *fmt, ...) {
  if (!s->err_set) {
    char msg[768];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    snprintf(s->err, sizeof s->err, "%s: %s", msg, vf_status_string(status));
    s->err_set = 1;
  }
  return CMD_NUMERIC;
}

/* A numerical failure described in full by the caller (no status string appended). */
int cli_numeric_text(vf_session *s, const char *fmt, ...) {
  if (!s->err_set) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(s->err, sizeof s->err, fmt, ap);
    va_end(ap);
    s->err_set = 1;
  }
  return CMD_NUMERIC;
}

/* Print `msg` with control bytes escaped, so garbage input cannot corrupt the terminal. */
static void put_clean(FILE *f, const char *msg) {
  for (const unsigned char *p = (const unsigned char *)msg; *p; ++p) {
    if (*p < 0x20 || *p == 0x7f)
      fprintf(f, "\\x%02x", *p);
    else
      fputc(*p, f);
  }
}

void cli_diag(vf_session *s, const char *kind, const char *msg) {
  fflush(s->out);
  if (s->input && !s->input->interactive)
    fprintf(stderr, "%s:%ld: ", s->input->name, s->input->line);
  fprintf(stderr, "%s: ", kind);
  put_clean(stderr, msg);
  fputc('\n', stderr);
  fflush(stderr);
}
