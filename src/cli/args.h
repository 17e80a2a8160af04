/* vesiflow workbench: the arguments of a command and their getters (args.c). */
#ifndef VF_ARGS_H
#define VF_ARGS_H

#include "session.h"

#define VF_ARGS_MAX 64

typedef struct vf_arg {
  char *text;  /* the whole word, as typed (after quote removal) */
  char *key;   /* key of key=value, or NULL for a plain word */
  char *value; /* value of key=value, or the word */
  int used;
} vf_arg;

typedef struct vf_args {
  const char *command; /* the command name as typed */
  const char *rest;    /* the raw text after the command name (for echo, print) */
  int argc;
  vf_arg argv[VF_ARGS_MAX];
} vf_args;

/* Argument getters.  Each returns 1 when the argument is present and valid, 0 when it
 * is absent (the output is then unchanged), and -1 after reporting an error that names
 * the argument. */
int arg_double(struct vf_session *s, vf_args *a, const char *key, double *out);
/* A double in [lo, hi] (lo_open/hi_open make the ends open); `what` names it in words. */
int arg_double_range(struct vf_session *s, vf_args *a, const char *key, double lo, int lo_open,
                     double hi, int hi_open, const char *what, double *out);
int arg_int_range(struct vf_session *s, vf_args *a, const char *key, long lo, long hi,
                  const char *what, int *out);
/* A plain word equal to `word` (a flag such as `oblate`). */
int arg_flag(struct vf_session *s, vf_args *a, const char *word);
/* The next unused plain word (positional argument); `what` names it for errors when
 * `required`. */
int arg_word(struct vf_session *s, vf_args *a, const char *what, int required, const char **out);
/* Error for the first argument no getter used. Returns 0 when all were used, -1 otherwise. */
int arg_finish(struct vf_session *s, vf_args *a);

/* Parse a number token (finite, whole token); on failure a reason in words. */
int parse_number(const char *text, double *out, const char **reason);

#endif
