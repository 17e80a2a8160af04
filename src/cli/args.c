/* vesiflow workbench: numbers and key=value arguments with typed getters. */
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "args.h"

#include "diagnostics.h"
#include "session.h"

int parse_number(const char *text, double *out, const char **reason) {
  const char *why = NULL;
  if (!text || !*text) {
    why = "empty number";
    goto bad;
  }
  char *end;
  errno = 0;
  double x = strtod(text, &end);
  if (end == text || *end) {
    why = "not a number";
    goto bad;
  }
  if (isnan(x)) {
    why = "NaN is not a number here";
    goto bad;
  }
  if (isinf(x)) {
    why = errno == ERANGE ? "number out of range" : "infinite value";
    goto bad;
  }
  if (errno == ERANGE && x == 0.0) {
    why = "number out of range (underflow)";
    goto bad;
  }
  if (x == 0.0) x = 0.0; /* -0 is 0 */
  *out = x;
  return 1;
bad:
  if (reason) *reason = why;
  return 0;
}

static vf_arg *find_key(vf_session *s, vf_args *a, const char *key, int *dup) {
  vf_arg *found = NULL;
  *dup = 0;
  for (int i = 0; i < a->argc; ++i)
    if (a->argv[i].key && strcmp(a->argv[i].key, key) == 0) {
      if (found) {
        *dup = 1;
        cli_error(s, "%s given twice", key);
        return NULL;
      }
      found = &a->argv[i];
    }
  return found;
}

int arg_double(vf_session *s, vf_args *a, const char *key, double *out) {
  int dup;
  vf_arg *g = find_key(s, a, key, &dup);
  if (dup) return -1;
  if (!g) return 0;
  g->used = 1;
  const char *why;
  double x;
  if (!parse_number(g->value, &x, &why)) {
    cli_error(s, "%s: %s", g->text, why);
    return -1;
  }
  *out = x;
  return 1;
}

static void fmt_bound(char *buf, size_t n, double x) {
  if (isinf(x))
    snprintf(buf, n, "%s", x > 0 ? "inf" : "-inf");
  else
    snprintf(buf, n, "%.10g", x);
}

int arg_double_range(vf_session *s, vf_args *a, const char *key, double lo, int lo_open, double hi,
                     int hi_open, const char *what, double *out) {
  double x;
  int r = arg_double(s, a, key, &x);
  if (r <= 0) return r;
  if ((lo_open ? !(x > lo) : !(x >= lo)) || (hi_open ? !(x < hi) : !(x <= hi))) {
    char l[32], h[32];
    fmt_bound(l, sizeof l, lo);
    fmt_bound(h, sizeof h, hi);
    int i;
    for (i = 0; i < a->argc && !(a->argv[i].key && strcmp(a->argv[i].key, key) == 0); ++i) {
    }
    if (isinf(hi))
      cli_error(s, "%s: %s must be %s %s", a->argv[i].text, what, lo_open ? ">" : ">=", l);
    else
      cli_error(s, "%s: %s must be in %c%s, %s%c", a->argv[i].text, what, lo_open ? '(' : '[', l, h,
                hi_open ? ')' : ']');
    return -1;
  }
  *out = x;
  return 1;
}

int arg_int_range(vf_session *s, vf_args *a, const char *key, long lo, long hi, const char *what,
                  int *out) {
  double x;
  int r = arg_double(s, a, key, &x);
  if (r <= 0) return r;
  const char *text = NULL;
  for (int i = 0; i < a->argc; ++i)
    if (a->argv[i].key && strcmp(a->argv[i].key, key) == 0) text = a->argv[i].text;
  if (x != floor(x)) {
    cli_error(s, "%s: %s must be an integer", text, what);
    return -1;
  }
  if (x < (double)lo || x > (double)hi) {
    cli_error(s, "%s: %s must be in %ld..%ld", text, what, lo, hi);
    return -1;
  }
  *out = (int)x;
  return 1;
}

int arg_flag(vf_session *s, vf_args *a, const char *word) {
  (void)s;
  int n = 0;
  for (int i = 0; i < a->argc; ++i)
    if (!a->argv[i].key && !a->argv[i].used && strcmp(a->argv[i].value, word) == 0) {
      a->argv[i].used = 1;
      ++n;
    }
  return n > 0;
}

int arg_word(vf_session *s, vf_args *a, const char *what, int required, const char **out) {
  for (int i = 0; i < a->argc; ++i)
    if (!a->argv[i].key && !a->argv[i].used) {
      a->argv[i].used = 1;
      *out = a->argv[i].value;
      return 1;
    }
  if (required) {
    cli_error(s, "missing %s", what);
    return -1;
  }
  return 0;
}

int arg_finish(vf_session *s, vf_args *a) {
  for (int i = 0; i < a->argc; ++i)
    if (!a->argv[i].used) {
      if (a->argv[i].key)
        cli_error(s, "unknown argument '%s'", a->argv[i].text);
      else
        cli_error(s, "unexpected argument '%s'", a->argv[i].text);
      return -1;
    }
  return 0;
}
