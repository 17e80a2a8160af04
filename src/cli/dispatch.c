/* vesiflow workbench: one line of input run -- lexer and dispatch through the command table.
 *
 * A line is: variables substituted ($1..$9, $NAME from -D, ${NAME}, $$ for a dollar;
 * nothing inside single quotes), then split into commands at ';' and cut at '#'
 * (both outside quotes), then each command into words separated by blanks, where
 * "..." or '...' group blanks into one word.  A word KEY=VALUE with an identifier
 * KEY is a keyword argument. */
#include <ctype.h>
#include <stdlib.h>
#include <string.h>

#include "dispatch.h"

#include "args.h"
#include "commands.h"
#include "diagnostics.h"
#include "record.h"
#include "session.h"

/* ---- variable substitution ---- */

static const char *lookup_var(vf_session *s, const char *name, size_t n) {
  if (n == 1 && name[0] >= '0' && name[0] <= '9') {
    int k = name[0] - '0';
    for (vf_input *in = s->input; in; in = in->parent)
      if (in->argv) return k < in->argc ? in->argv[k] : NULL;
    return NULL;
  }
  for (int i = 0; i < s->ndefines; ++i)
    if (strlen(s->defines[i].name) == n && memcmp(s->defines[i].name, name, n) == 0)
      return s->defines[i].value;
  return NULL;
}

/* Appends to a growing buffer; returns 0 on allocation failure. */
typedef struct {
  char *p;
  size_t n, cap;
} buf_t;

static int buf_add(buf_t *b, const char *t, size_t n) {
  if (b->n + n + 1 > b->cap) {
    size_t c = b->cap ? b->cap : 256;
    while (c < b->n + n + 1) c *= 2;
    char *q = realloc(b->p, c);
    if (!q) return 0;
    b->p = q;
    b->cap = c;
  }
  memcpy(b->p + b->n, t, n);
  b->n += n;
  b->p[b->n] = 0;
  return 1;
}

static char *substitute(vf_session *s, const char *line) {
  buf_t b = {0};
  int squote = 0, dquote = 0;
  if (!buf_add(&b, "", 0)) return NULL;
  for (const char *p = line; *p;) {
    if (*p == '\'' && !dquote)
      squote = !squote;
    else if (*p == '"' && !squote)
      dquote = !dquote;
    else if (*p == '\\' && dquote && p[1] == '"') { /* an escaped quote: copy both */
      if (!buf_add(&b, p, 2)) goto oom;
      p += 2;
      continue;
    } else if (*p == '#' && !squote && !dquote)
      break; /* a comment: nothing to substitute, and it is dropped anyway */
    if (*p != '$' || squote) {
      if (!buf_add(&b, p, 1)) goto oom;
      ++p;
      continue;
    }
    const char *name;
    size_t n;
    const char *next;
    if (p[1] == '$') {
      if (!buf_add(&b, "$", 1)) goto oom;
      p += 2;
      continue;
    } else if (p[1] == '{') {
      name = p + 2;
      const char *close = strchr(name, '}');
      if (!close) {
        cli_error(s, "unterminated ${ in '%.40s'", p);
        goto fail;
      }
      n = (size_t)(close - name);
      next = close + 1;
    } else if (isdigit((unsigned char)p[1])) {
      name = p + 1;
      n = 1;
      next = p + 2;
    } else if (isalpha((unsigned char)p[1]) || p[1] == '_') {
      name = p + 1;
      for (n = 0; isalnum((unsigned char)name[n]) || name[n] == '_'; ++n) {
      }
      next = name + n;
    } else {
      if (!buf_add(&b, p, 1)) goto oom;
      ++p;
      continue;
    }
    const char *v = lookup_var(s, name, n);
    if (!v) {
      if (n == 1 && isdigit((unsigned char)name[0]))
        cli_error(s, "$%c: no such script argument", name[0]);
      else
        cli_error(s, "$%.*s: undefined variable (define it with -D %.*s=VALUE)",
                  (int)(n > 40 ? 40 : n), name, (int)(n > 40 ? 40 : n), name);
      goto fail;
    }
    if (!buf_add(&b, v, strlen(v))) goto oom;
    p = next;
  }
  return b.p;
oom:
  cli_error(s, "out of memory");
fail:
  free(b.p);
  return NULL;
}

/* ---- words ---- */

static int is_ident(const char *k, size_t n) {
  if (n == 0 || !(isalpha((unsigned char)k[0]) || k[0] == '_')) return 0;
  for (size_t i = 0; i < n; ++i)
    if (!(isalnum((unsigned char)k[i]) || k[i] == '_')) return 0;
  return 1;
}

/* Split one command (no ';' or '#' outside quotes) into words in place. Returns the
 * number of words, -1 on error. */
static int split_words(vf_session *s, char *cmd, char **words, int max) {
  int n = 0;
  char *r = cmd, *w = cmd;
  for (;;) {
    while (*r == ' ' || *r == '\t' || *r == '\r') ++r;
    if (!*r) break;
    if (n == max) {
      cli_error(s, "too many words in one command (more than %d)", max);
      return -1;
    }
    words[n++] = w;
    while (*r && *r != ' ' && *r != '\t' && *r != '\r') {
      if (*r == '"' || *r == '\'') {
        char q = *r++;
        while (*r && *r != q) {
          if (q == '"' && *r == '\\' && (r[1] == '"' || r[1] == '\\')) ++r;
          *w++ = *r++;
        }
        if (!*r) {
          cli_error(s, "unterminated %s quote", q == '"' ? "double" : "single");
          return -1;
        }
        ++r;
      } else {
        *w++ = *r++;
      }
    }
    int end = *r == 0;
    *w++ = 0;
    if (end) break;
    ++r;
  }
  return n;
}

static int run_command(vf_session *s, char *text) {
  /* trim */
  while (*text == ' ' || *text == '\t' || *text == '\r') ++text;
  size_t len = strlen(text);
  while (len && (text[len - 1] == ' ' || text[len - 1] == '\t' || text[len - 1] == '\r'))
    text[--len] = 0;
  if (!len) return CMD_OK;
  char *record_text = strdup(text);
  char *copy = strdup(text);
  char *words[VF_ARGS_MAX + 1];
  if (!record_text || !copy) {
    free(record_text);
    free(copy);
    cli_error(s, "out of memory");
    return CMD_ERROR;
  }
  /* The raw text after the command name, for echo and print. */
  const char *rest = text;
  while (*rest && *rest != ' ' && *rest != '\t') ++rest;
  while (*rest == ' ' || *rest == '\t') ++rest;
  int status = CMD_ERROR;
  int nw = split_words(s, copy, words, VF_ARGS_MAX + 1);
  if (nw < 0) goto done;
  if (nw == 0) {
    status = CMD_OK;
    goto done;
  }
  const vf_command *c = command_find(words[0]);
  if (!c) {
    const vf_command *guess = NULL;
    int many = 0;
    size_t wl = strlen(words[0]);
    for (int i = 0; i < vf_n_commands; ++i)
      if (wl && strncmp(vf_commands[i].name, words[0], wl) == 0) {
        if (guess) many = 1;
        guess = &vf_commands[i];
      }
    if (guess && !many)
      cli_error(s, "unknown command '%.60s' (did you mean '%s'?)", words[0], guess->name);
    else
      cli_error(s, "unknown command '%.60s' (type 'help' for the list)", words[0]);
    goto done;
  }
  if (s->syntax_only) { /* the words split and the name found: nothing is run */
    status = CMD_OK;
    goto done;
  }
  vf_args *a = calloc(1, sizeof *a);
  vf_scene *work = malloc(sizeof *work);
  if (!a || !work) {
    free(a);
    free(work);
    cli_error(s, "out of memory");
    goto done;
  }
  a->command = c->name;
  a->rest = rest;
  a->argc = nw - 1;
  if (a->argc > VF_ARGS_MAX) a->argc = VF_ARGS_MAX;
  for (int i = 0; i < a->argc; ++i) {
    char *wd = words[i + 1];
    vf_arg *g = &a->argv[i];
    g->text = wd;
    char *eq = strchr(wd, '=');
    if (eq && is_ident(wd, (size_t)(eq - wd))) {
      /* Keep `text` intact: copy the key. */
      size_t kl = (size_t)(eq - wd);
      g->key = malloc(kl + 1);
      if (g->key) {
        memcpy(g->key, wd, kl);
        g->key[kl] = 0;
      }
      g->value = eq + 1;
    } else {
      g->value = wd;
    }
  }
  *work = s->scene;
  s->current_line = record_text;
  const int skip = s->fuzz_safe && (c->flags & VF_CMD_HEAVY);
  status = skip ? CMD_OK : c->handler(s, work, a);
  s->current_line = NULL;
  if (status == CMD_OK || status == CMD_QUIT) {
    s->scene = *work;
    if (!(c->flags & VF_CMD_NO_RECORD)) record_command(s, record_text);
  } else if (s->err_set) {
    /* Prefix handler messages with the command name. */
    size_t nl = strlen(c->name) + 2, el = strlen(s->err);
    if (el + nl >= sizeof s->err) el = sizeof s->err - nl - 1;
    memmove(s->err + nl, s->err, el);
    s->err[nl + el] = 0;
    memcpy(s->err, c->name, nl - 2);
    s->err[nl - 2] = ':';
    s->err[nl - 1] = ' ';
  }
  for (int i = 0; i < a->argc; ++i) free(a->argv[i].key);
  free(a);
  free(work);
done:
  if (status != CMD_OK && status != CMD_QUIT && s->err_set) cli_diag(s, "error", s->err);
  s->err_set = 0;
  free(copy);
  free(record_text);
  if (status == CMD_QUIT) s->quit = 1;
  return status == CMD_QUIT ? CMD_OK : status;
}

static int worse(int a, int b) {
  if (a == CMD_NUMERIC || b == CMD_NUMERIC) return CMD_NUMERIC;
  return a > b ? a : b;
}

int run_line(vf_session *s, const char *line) {
  s->err_set = 0;
  for (const unsigned char *p = (const unsigned char *)line; *p; ++p)
    if ((*p < 0x20 && *p != '\t' && *p != '\r' && *p != '\n') || *p == 0x7f) {
      cli_error(s, "control character 0x%02x in the input (binary data?)", *p);
      cli_diag(s, "error", s->err);
      s->err_set = 0;
      return CMD_ERROR;
    }
  char *sub = substitute(s, line);
  if (!sub) {
    cli_diag(s, "error", s->err);
    s->err_set = 0;
    return CMD_ERROR;
  }
  int status = CMD_OK;
  /* Split at ';' and cut at '#', outside quotes. */
  char *start = sub;
  char q = 0;
  for (char *p = sub;; ++p) {
    if (q) {
      if (*p == q)
        q = 0;
      else if (*p == '\\' && q == '"' && p[1])
        ++p;
      else if (!*p) {
        /* unterminated quote: let the word splitter report it */
        status = worse(status, run_command(s, start));
        break;
      }
      continue;
    }
    if (*p == '"' || *p == '\'') {
      q = *p;
      continue;
    }
    if (*p == ';' || *p == '#' || *p == 0 || *p == '\n') {
      char c = *p;
      *p = 0;
      int r = run_command(s, start);
      status = worse(status, r);
      if (s->quit || vf_interrupted) break;
      if (r != CMD_OK && !s->keep_going) break;
      if (c != ';') break;
      start = p + 1;
    }
  }
  free(sub);
  return status;
}
