/* vesiflow workbench: the one input loop and its sources of lines, the nested inputs, and
 * the session's set-up and end (input.c). */
#ifndef VF_INPUT_H
#define VF_INPUT_H

#include "session.h"

/* A source of input lines for process_input. */
enum {
  VF_READ_EOF = -1,      /* no more lines */
  VF_READ_TOO_LONG = -2, /* a line longer than VF_LINE_MAX (skipped) */
  VF_READ_NUL = -3,      /* a line with a NUL byte */
  VF_READ_NOMEM = -4,
  VF_READ_AGAIN = -5 /* nothing read (Ctrl-C at the prompt): ask again */
};
typedef struct vf_line_source vf_line_source;
struct vf_line_source {
  /* reads the next line into `line` (NUL-terminated, `cap` bytes allocated): its length,
   * or one of VF_READ_* */
  long (*next)(vf_line_source *src);
  char *line;
  size_t cap;
  int interactive;          /* the terminal: errors and Ctrl-C do not end the input */
  int stop_on_interrupt;    /* a script: Ctrl-C ends it, an error */
  FILE *file;               /* input_file's stream (its read errors are reported) */
  const char *const *texts; /* input_texts' strings */
  int n_texts, text;
  const char *at;
};
/* Lines of a stream (a script, standard input); of strings cut at newlines (-e). */
vf_line_source input_file(FILE *f);
vf_line_source input_texts(const char *const *texts, int n);
/* The input loop: reads the lines of `src` as input `in` (its name, its line count,
 * script arguments) and runs them; returns the worst status.  Every input of the
 * session goes through it. */
int process_input(vf_session *s, vf_line_source *src, vf_input *in);
/* Run a file as a nested input (used by `source` and for the FILE argument). */
int run_file(vf_session *s, const char *path, int argc, char **argv);
void session_init(vf_session *s);
/* Runs the clean-ups the modules registered, then frees the session's own. */
void session_free(vf_session *s);

#endif
