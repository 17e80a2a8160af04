/* vesiflow workbench: the one input loop of the session (process_input), for every source
 * of lines -- the terminal (repl.c), script files and standard input, nested `source`
 * files, the -e strings -- and the session's set-up and end.
 *
 * The loop numbers the lines for the diagnostics (FILE:LINE), runs each line, and keeps
 * the worst status.  A script stops at its first error (unless -k) and at Ctrl-C; the
 * terminal goes on after both. */
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "input.h"

#include "diagnostics.h"
#include "dispatch.h"
#include "scene.h"
#include "session.h"

void session_init(vf_session *s) {
  memset(s, 0, sizeof *s);
  scene_init(&s->scene);
  s->out = stdout;
  s->run_file = run_file;
}

void session_free(vf_session *s) {
  session_run_cleanups(s);
  for (int i = 0; i < s->ndefines; ++i) {
    free(s->defines[i].name);
    free(s->defines[i].value);
  }
  free(s->defines);
  s->defines = NULL;
  s->ndefines = 0;
}

static int worse(int a, int b) {
  if (a == CMD_NUMERIC || b == CMD_NUMERIC) return CMD_NUMERIC;
  return a > b ? a : b;
}

int process_input(vf_session *s, vf_line_source *src, vf_input *in) {
  in->parent = s->input;
  s->input = in;
  int status = CMD_OK;
  while (!s->quit) {
    if (src->interactive) vf_interrupted = 0; /* a Ctrl-C at the prompt is spent there */
    long n = src->next(src);
    if (n == VF_READ_EOF) break;
    if (n == VF_READ_AGAIN) continue;
    ++in->line;
    int r;
    if (n == VF_READ_TOO_LONG) {
      cli_diag(s, "error", "line longer than 1048576 bytes");
      r = CMD_ERROR;
    } else if (n == VF_READ_NUL) {
      cli_diag(s, "error", "NUL byte in the input (binary data?)");
      r = CMD_ERROR;
    } else if (n == VF_READ_NOMEM) {
      cli_diag(s, "error", "out of memory");
      r = CMD_ERROR;
    } else {
      r = run_line(s, src->line);
    }
    status = worse(status, r);
    if (src->interactive) {
      if (vf_interrupted) {
        vf_interrupted = 0;
        cli_diag(s, "error", "interrupted; the scene is the last good state");
      }
      continue;
    }
    if (vf_interrupted && src->stop_on_interrupt) {
      cli_diag(s, "error", "interrupted");
      status = worse(status, CMD_ERROR);
      break;
    }
    if (r != CMD_OK && !s->keep_going) break;
  }
  if (src->file && ferror(src->file)) {
    cli_diag(s, "error", "read error");
    status = worse(status, CMD_ERROR);
  }
  free(src->line);
  src->line = NULL;
  src->cap = 0;
  s->input = in->parent;
  return status;
}

/* Read one line of any length up to VF_LINE_MAX: its length, or VF_READ_EOF,
 * VF_READ_TOO_LONG (the line consumed), VF_READ_NUL, VF_READ_NOMEM. */
static long read_line(FILE *f, char **buf, size_t *cap) {
  size_t n = 0;
  int c, toolong = 0, nul = 0, any = 0;
  while ((c = getc(f)) != EOF) {
    any = 1;
    if (c == '\n') break;
    if (c == 0) nul = 1;
    if (n >= VF_LINE_MAX) {
      toolong = 1;
      continue;
    }
    if (n + 2 > *cap) {
      size_t nc = *cap ? *cap * 2 : 256;
      char *q = realloc(*buf, nc);
      if (!q) return VF_READ_NOMEM;
      *buf = q;
      *cap = nc;
    }
    (*buf)[n++] = (char)c;
  }
  if (!any) return VF_READ_EOF;
  if (!*buf) {
    *buf = malloc(1);
    if (!*buf) return VF_READ_NOMEM;
    *cap = 1;
  }
  (*buf)[n] = 0;
  if (toolong) return VF_READ_TOO_LONG;
  if (nul) return VF_READ_NUL;
  return (long)n;
}

static long next_file_line(vf_line_source *src) {
  return read_line(src->file, &src->line, &src->cap);
}

vf_line_source input_file(FILE *f) {
  return (vf_line_source){.next = next_file_line, .file = f, .stop_on_interrupt = 1};
}

/* The next line of the texts: each text is cut at its newlines, and the lines of all
 * are numbered on (so -e:LINE names a line of the -e options taken together). */
static long next_text_line(vf_line_source *src) {
  if (!src->at) {
    if (src->text == src->n_texts) return VF_READ_EOF;
    src->at = src->texts[src->text++];
  }
  const char *nl = strchr(src->at, '\n');
  const size_t n = nl ? (size_t)(nl - src->at) : strlen(src->at);
  if (n > VF_LINE_MAX) {
    src->at = nl ? nl + 1 : NULL;
    return VF_READ_TOO_LONG;
  }
  if (n + 1 > src->cap) {
    char *q = realloc(src->line, n + 1);
    if (!q) return VF_READ_NOMEM;
    src->line = q;
    src->cap = n + 1;
  }
  memcpy(src->line, src->at, n);
  src->line[n] = 0;
  src->at = nl ? nl + 1 : NULL;
  return (long)n;
}

vf_line_source input_texts(const char *const *texts, int n) {
  return (vf_line_source){.next = next_text_line, .texts = texts, .n_texts = n};
}

int run_file(vf_session *s, const char *path, int argc, char **argv) {
  if (s->depth >= VF_SOURCE_DEPTH_MAX)
    return cli_error(s, "%s: scripts nested deeper than %d", path, VF_SOURCE_DEPTH_MAX);
  struct stat sb;
  if (stat(path, &sb) == 0 && S_ISDIR(sb.st_mode)) return cli_error(s, "%s: is a directory", path);
  FILE *f = strcmp(path, "-") == 0 ? stdin : fopen(path, "r");
  if (!f) return cli_error(s, "%s: %s", path, strerror(errno));
  vf_input in = {.name = strcmp(path, "-") == 0 ? "<stdin>" : path, .argc = argc, .argv = argv};
  vf_line_source src = input_file(f);
  ++s->depth;
  int r = process_input(s, &src, &in);
  --s->depth;
  if (f != stdin) fclose(f);
  return r;
}
