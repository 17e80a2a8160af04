/* vesiflow: state files (format described in include/vesiflow/state.h and vesiflow(1)). */
#include "vesiflow/state.h"
#include "file_impl.h"
#include "vesiflow/file.h"
#include "vesiflow/status.h"

#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const char *const reserved[] = {"format", "version", "N", "symmetric", "end"};

static int key_ok(const char *k) {
  if (!k || !(isalpha((unsigned char)k[0]) || k[0] == '_')) return 0;
  for (const char *p = k; *p; ++p)
    if (!(isalnum((unsigned char)*p) || *p == '_' || *p == '.' || *p == '-')) return 0;
  return 1;
}

static int is_reserved(const char *k) {
  for (size_t i = 0; i < sizeof reserved / sizeof *reserved; ++i)
    if (strcmp(k, reserved[i]) == 0) return 1;
  return 0;
}

int vf_state_init(vf_state *state, const vf_shape *shape) {
  if (!state || !shape) return VF_EINVAL;
  if (shape->n_harmonics < 1 || shape->n_harmonics > VF_MAX_HARMONICS) return VF_ERANGE;
  memset(state, 0, sizeof *state);
  state->shape = *shape;
  return VF_OK;
}

static int value_ok(const char *v) {
  for (const char *p = v; *p; ++p)
    if (*p == '\n' || *p == '\r' || (unsigned char)*p < 0x20) return 0;
  /* Surrounding blanks would not survive a round trip. */
  size_t n = strlen(v);
  if (n && (v[0] == ' ' || v[n - 1] == ' ')) return 0;
  return 1;
}

int vf_state_set(vf_state *state, const char *key, const char *value) {
  if (!state || !key || !value) return VF_EINVAL;
  if (!key_ok(key) || is_reserved(key) || !value_ok(value)) return VF_EINVAL;
  if (strlen(key) >= VF_STATE_KEY_MAX || strlen(value) >= VF_STATE_VALUE_MAX) return VF_ERANGE;
  for (int i = 0; i < state->n_params; ++i)
    if (strcmp(state->params[i].key, key) == 0) {
      strcpy(state->params[i].value, value);
      return VF_OK;
    }
  if (state->n_params >= VF_STATE_MAX_PARAMS) return VF_ERANGE;
  vf_state_param *p = &state->params[state->n_params++];
  strcpy(p->key, key);
  strcpy(p->value, value);
  return VF_OK;
}

const char *vf_state_get(const vf_state *state, const char *key) {
  if (!state || !key) return NULL;
  for (int i = 0; i < state->n_params; ++i)
    if (strcmp(state->params[i].key, key) == 0) return state->params[i].value;
  return NULL;
}

/* ---- parsing ---- */

/* A finite double filling the whole token. */
static int parse_double(const char *s, double *out) {
  if (!*s) return 0;
  char *end;
  errno = 0;
  double x = strtod(s, &end);
  if (*end || end == s) return 0;
  if (!isfinite(x)) return 0;
  if (errno == ERANGE && fabs(x) > 1.0) return 0; /* overflow; underflow to subnormal is kept */
  *out = x;
  return 1;
}

static int parse_long(const char *s, long *out) {
  if (!*s) return 0;
  char *end;
  errno = 0;
  long x = strtol(s, &end, 10);
  if (*end || end == s || errno == ERANGE) return 0;
  *out = x;
  return 1;
}

static char *trim(char *s) {
  while (*s == ' ' || *s == '\t') ++s;
  size_t n = strlen(s);
  while (n && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\r')) s[--n] = 0;
  return s;
}

/* Split on blanks into at most `max` fields; returns the count (max + 1 means more). */
static int split(char *s, char **f, int max) {
  int n = 0;
  for (char *p = s;;) {
    while (*p == ' ' || *p == '\t') ++p;
    if (!*p) break;
    if (n == max) return max + 1;
    f[n++] = p;
    while (*p && *p != ' ' && *p != '\t') ++p;
    if (*p) *p++ = 0;
  }
  return n;
}

int vf_state_parse(const char *text, size_t len, const char *name, vf_state *out, char *err,
                   size_t esz) {
  return vf_state_parse_tables(text, len, name, out, NULL, 0, NULL, err, esz);
}

void vf_state_tables_free(vf_state_table *tables, int n) {
  for (int i = 0; tables && i < n; ++i) {
    free(tables[i].values);
    tables[i].values = NULL;
    tables[i].n_rows = 0;
  }
}

/* The parser of a state text: where it is in the file and what it has read. */
typedef enum {
  WANT_FORMAT,
  WANT_VERSION,
  HEADER,
  COEFFS,
  TABLE_COLS,
  TABLE_ROWS,
  DONE
} parse_phase;

typedef struct state_parser {
  const char *name; /* for the messages */
  char *err;
  size_t esz;
  parse_phase phase;
  long n_harm, symmetric, next_j, ln, version;
  /* the table being read: its shape, the next row, where it is stored (or NULL) */
  long tab_rows, tab_cols, tab_row;
  char tab_name[VF_STATE_KEY_MAX];
  vf_state_table *cur;
  vf_state_table *tables;
  int max_tables, n_tab;
  size_t remaining; /* bytes after the current line */
  vf_state *st;
  char *fields[VF_STATE_TABLE_COLUMNS + 1];
} state_parser;

/* the message of a malformed file, and its status */
#define FAIL(...) return (vf__set_error(p->err, p->esz, __VA_ARGS__), VF_EFORMAT)

/* A line of a table: its column names, then its rows. */
static int parse_table_line(state_parser *p, char *s) {
  const char *name = p->name;
  const long ln = p->ln;
  char **fields = p->fields;
  if (strcmp(s, "end") == 0)
    FAIL("%s:%ld: 'end' inside table '%s' after %ld of %ld rows", name, ln, p->tab_name, p->tab_row,
         p->tab_rows);
  int nf = split(s, fields, VF_STATE_TABLE_COLUMNS);
  if (nf != p->tab_cols)
    FAIL("%s:%ld: table '%s': expected %ld fields, got %s%d", name, ln, p->tab_name, p->tab_cols,
         nf > VF_STATE_TABLE_COLUMNS ? "more than " : "",
         nf > VF_STATE_TABLE_COLUMNS ? VF_STATE_TABLE_COLUMNS : nf);
  if (p->phase == TABLE_COLS) {
    for (int k = 0; k < nf; ++k) {
      if (!key_ok(fields[k]) || strlen(fields[k]) >= VF_STATE_KEY_MAX)
        FAIL("%s:%ld: table '%s': bad column name '%.40s'", name, ln, p->tab_name, fields[k]);
      if (p->cur) strcpy(p->cur->columns[k], fields[k]);
    }
    p->phase = p->tab_rows > 0 ? TABLE_ROWS : COEFFS;
    return VF_OK;
  }
  for (int k = 0; k < nf; ++k) {
    double x;
    if (!parse_double(fields[k], &x))
      FAIL("%s:%ld: table '%s': not a finite number: '%.40s'", name, ln, p->tab_name, fields[k]);
    if (p->cur) p->cur->values[p->tab_row * p->tab_cols + k] = x;
  }
  if (++p->tab_row == p->tab_rows) p->phase = COEFFS;
  return VF_OK;
}

/* A 'key = value' line of the header after the format and version lines. */
static int parse_header_key(state_parser *p, const char *key, const char *val) {
  const char *name = p->name;
  const long ln = p->ln;
  vf_state *st = p->st;
  if (!key_ok(key)) FAIL("%s:%ld: bad key '%s'", name, ln, key);
  if (strcmp(key, "N") == 0) {
    if (p->n_harm >= 0) FAIL("%s:%ld: duplicate key 'N'", name, ln);
    if (!parse_long(val, &p->n_harm) || p->n_harm < 1 || p->n_harm > VF_MAX_HARMONICS)
      FAIL("%s:%ld: N must be an integer in 1..%d, got '%s'", name, ln, VF_MAX_HARMONICS, val);
  } else if (strcmp(key, "symmetric") == 0) {
    if (p->symmetric >= 0) FAIL("%s:%ld: duplicate key 'symmetric'", name, ln);
    if (strcmp(val, "0") && strcmp(val, "1"))
      FAIL("%s:%ld: symmetric must be 0 or 1, got '%s'", name, ln, val);
    p->symmetric = val[0] == '1';
  } else if (is_reserved(key)) {
    FAIL("%s:%ld: key '%s' not allowed here", name, ln, key);
  } else {
    if (vf_state_get(st, key)) FAIL("%s:%ld: duplicate key '%s'", name, ln, key);
    if (strlen(key) >= VF_STATE_KEY_MAX) FAIL("%s:%ld: key too long", name, ln);
    if (strlen(val) >= VF_STATE_VALUE_MAX) FAIL("%s:%ld: value of '%s' too long", name, ln, key);
    if (vf_state_set(st, key, val)) {
      if (st->n_params >= VF_STATE_MAX_PARAMS)
        FAIL("%s:%ld: more than %d parameters", name, ln, VF_STATE_MAX_PARAMS);
      FAIL("%s:%ld: bad value of '%s'", name, ln, key);
    }
  }
  return VF_OK;
}

/* A line of the header: the format, the version, then 'key = value' (eq at its '='). */
static int parse_header_line(state_parser *p, char *s, char *eq) {
  const char *name = p->name;
  const long ln = p->ln;
  if (!eq) {
    if (p->phase == WANT_FORMAT)
      FAIL("%s:%ld: not a vesiflow state file (expected 'format = vesiflow-state')", name, ln);
    FAIL("%s:%ld: expected 'key = value'", name, ln);
  }
  *eq = 0;
  char *key = trim(s), *val = trim(eq + 1);
  if (p->phase == WANT_FORMAT) {
    if (strcmp(key, "format") || strcmp(val, "vesiflow-state"))
      FAIL("%s:%ld: not a vesiflow state file (expected 'format = vesiflow-state')", name, ln);
    p->phase = WANT_VERSION;
    return VF_OK;
  }
  if (p->phase == WANT_VERSION) {
    long v = 0;
    if (strcmp(key, "version")) FAIL("%s:%ld: expected 'version = %d'", name, ln, VF_STATE_VERSION);
    if (!parse_long(val, &v) || v < 1) FAIL("%s:%ld: bad version '%s'", name, ln, val);
    if (v > VF_STATE_VERSION)
      FAIL("%s:%ld: format version %ld is newer than this program reads (%d)", name, ln, v,
           VF_STATE_VERSION);
    p->version = v;
    p->phase = HEADER;
    return VF_OK;
  }
  return parse_header_key(p, key, val);
}

/* The line 'table NAME ROWS COLUMNS' that opens a table. */
static int parse_table_start(state_parser *p, char *s) {
  const char *name = p->name;
  const long ln = p->ln;
  char **fields = p->fields;
  if (p->version < 2) FAIL("%s:%ld: a table needs format version 2", name, ln);
  int nf = split(s, fields, 4);
  long rows, cols;
  if (nf != 4) FAIL("%s:%ld: expected 'table NAME ROWS COLUMNS'", name, ln);
  if (!key_ok(fields[1]) || strlen(fields[1]) >= VF_STATE_KEY_MAX)
    FAIL("%s:%ld: bad table name '%.40s'", name, ln, fields[1]);
  if (!parse_long(fields[2], &rows) || rows < 0 || rows > VF_STATE_TABLE_ROWS)
    FAIL("%s:%ld: table '%s': bad row count '%.40s'", name, ln, fields[1], fields[2]);
  if (!parse_long(fields[3], &cols) || cols < 1 || cols > VF_STATE_TABLE_COLUMNS)
    FAIL("%s:%ld: table '%s': the column count must be in 1..%d, got '%.40s'", name, ln, fields[1],
         VF_STATE_TABLE_COLUMNS, fields[3]);
  /* every number takes at least two bytes: a count the text cannot hold is corrupt */
  if ((double)rows * (double)cols * 2.0 > (double)p->remaining + 1.0)
    FAIL("%s:%ld: truncated: table '%s' of %ld rows does not fit in the file", name, ln, fields[1],
         rows);
  snprintf(p->tab_name, sizeof p->tab_name, "%s", fields[1]);
  p->tab_rows = rows, p->tab_cols = cols, p->tab_row = 0;
  p->cur = NULL;
  if (p->n_tab < p->max_tables) {
    vf_state_table *cur = p->cur = &p->tables[p->n_tab];
    memset(cur, 0, sizeof *cur);
    cur->values = malloc((size_t)(rows > 0 ? rows : 1) * (size_t)cols * sizeof(double));
    if (!cur->values) {
      vf__set_error(p->err, p->esz, "%s: out of memory", name);
      return VF_ENOMEM;
    }
    snprintf(cur->name, sizeof cur->name, "%s", p->tab_name);
    cur->n_columns = (int)cols;
    cur->n_rows = rows;
    ++p->n_tab;
  }
  p->phase = TABLE_COLS;
  return VF_OK;
}

/* A coefficient line 'j P_j Z_j'. */
static int parse_coefficient_line(state_parser *p, char *s) {
  const char *name = p->name;
  const long ln = p->ln, n_harm = p->n_harm, next_j = p->next_j;
  const int symmetric = (int)p->symmetric;
  char *f[3];
  int nf = split(s, f, 3);
  if (nf != 3)
    FAIL("%s:%ld: expected 3 fields 'j P_j Z_j', got %s%d", name, ln, nf > 3 ? "more than " : "",
         nf > 3 ? 3 : nf);
  long j;
  double rho, z;
  if (!parse_long(f[0], &j)) FAIL("%s:%ld: bad harmonic index '%s'", name, ln, f[0]);
  if (j != next_j) {
    if (j > n_harm && next_j == n_harm + 1)
      FAIL("%s:%ld: more coefficient lines than N = %ld", name, ln, n_harm);
    FAIL("%s:%ld: expected harmonic %ld, got %ld", name, ln, next_j, j);
  }
  if (next_j > n_harm) FAIL("%s:%ld: more coefficient lines than N = %ld", name, ln, n_harm);
  if (!parse_double(f[1], &rho))
    FAIL("%s:%ld: P_%ld is not a finite number: '%s'", name, ln, j, f[1]);
  if (!parse_double(f[2], &z))
    FAIL("%s:%ld: Z_%ld is not a finite number: '%s'", name, ln, j, f[2]);
  if (j == 0 && rho != 0.0) FAIL("%s:%ld: P_0 must be 0", name, ln);
  if (symmetric && j > 0 && j % 2 == 0 && (rho != 0.0 || z != 0.0))
    FAIL("%s:%ld: even harmonic %ld is nonzero in a symmetric shape", name, ln, j);
  /* P_0 is not a coefficient and the even harmonics of a symmetric shape are
   * zero: store them as +0 so that '-0' there reads back bit-identically
   * (found by fuzzing: tests/fuzz/corpus_state/crash-roundtrip-*). */
  const int zero = j == 0 || (symmetric && j % 2 == 0);
  p->st->shape.rho[j] = zero ? 0.0 : rho;
  p->st->shape.z[j] = (symmetric && j > 0 && j % 2 == 0) ? 0.0 : z;
  ++p->next_j;
  return VF_OK;
}

/* A line after the header: a coefficient line, 'end', or the start of a table. */
static int parse_body_line(state_parser *p, char *s, const char *eq) {
  const char *name = p->name;
  const long ln = p->ln;
  if (p->phase == HEADER) {
    if (p->n_harm < 0) FAIL("%s:%ld: missing 'N = ...' before the coefficients", name, ln);
    if (p->symmetric < 0)
      FAIL("%s:%ld: missing 'symmetric = ...' before the coefficients", name, ln);
    p->phase = COEFFS;
    p->st->shape.n_harmonics = (int)p->n_harm;
    p->st->shape.symmetric = (int)p->symmetric;
  }
  if (strcmp(s, "end") == 0) {
    if (p->next_j <= p->n_harm)
      FAIL("%s:%ld: 'end' after %ld of %ld coefficient lines", name, ln, p->next_j, p->n_harm + 1);
    p->phase = DONE;
    return VF_OK;
  }
  if (p->next_j > p->n_harm && strncmp(s, "table", 5) == 0 && (s[5] == ' ' || s[5] == '\t'))
    return parse_table_start(p, s);
  if (eq) FAIL("%s:%ld: header line among the coefficients", name, ln);
  return parse_coefficient_line(p, s);
}

/* One line, trimmed. */
static int parse_line(state_parser *p, char *s) {
  if (p->phase == DONE) {
    if (*s && *s != '#') FAIL("%s:%ld: text after 'end'", p->name, p->ln);
    return VF_OK;
  }
  if (!*s || *s == '#') return VF_OK;
  if (p->phase == TABLE_COLS || p->phase == TABLE_ROWS) return parse_table_line(p, s);
  char *eq = strchr(s, '=');
  if (p->phase == WANT_FORMAT || p->phase == WANT_VERSION || (p->phase == HEADER && eq))
    return parse_header_line(p, s, eq);
  return parse_body_line(p, s, eq);
}

/* After the last line: the file must have ended at its 'end'. */
static int parse_finish(const state_parser *p) {
  const char *name = p->name;
  const long ln = p->ln;
  switch (p->phase) {
  case WANT_FORMAT: FAIL("%s: empty file", name);
  case WANT_VERSION: FAIL("%s:%ld: truncated: no 'version' line", name, ln);
  case HEADER: FAIL("%s:%ld: truncated: no coefficients", name, ln);
  case TABLE_COLS:
  case TABLE_ROWS:
    FAIL("%s:%ld: truncated: table '%s' has %ld of %ld rows", name, ln, p->tab_name, p->tab_row,
         p->tab_rows);
  case COEFFS:
    if (p->next_j <= p->n_harm)
      FAIL("%s:%ld: truncated: %ld of %ld coefficient lines", name, ln, p->next_j, p->n_harm + 1);
    FAIL("%s:%ld: truncated: missing 'end'", name, ln);
  case DONE: break;
  }
  return VF_OK;
}

#undef FAIL

int vf_state_parse_tables(const char *text, size_t len, const char *name, vf_state *out,
                          vf_state_table *tables, int max_tables, int *n_tables, char *err,
                          size_t esz) {
  if (!text || !out || max_tables < 0 || (max_tables > 0 && !tables)) return VF_EINVAL;
  if (n_tables) *n_tables = 0;
  if (!name) name = "<state>";
  if (len == 0) {
    vf__set_error(err, esz, "%s: empty file", name);
    return VF_EFORMAT;
  }
  if (memchr(text, 0, len)) {
    size_t off = (const char *)memchr(text, 0, len) - text;
    long ln = 1;
    for (size_t i = 0; i < off; ++i) ln += text[i] == '\n';
    vf__set_error(err, esz, "%s:%ld: NUL byte in a text file", name, ln);
    return VF_EFORMAT;
  }
  state_parser p = {.name = name,
                    .err = err,
                    .esz = esz,
                    .phase = WANT_FORMAT,
                    .n_harm = -1,
                    .symmetric = -1,
                    .tables = tables,
                    .max_tables = max_tables};
  p.st = calloc(1, sizeof *p.st);
  char *line = malloc(VF_STATE_LINE_MAX + 1);
  if (!p.st || !line) {
    free(p.st);
    free(line);
    vf__set_error(err, esz, "%s: out of memory", name);
    return VF_ENOMEM;
  }
  int status = VF_OK;
  size_t pos = 0;
  while (pos < len && !status) {
    ++p.ln;
    const char *nl = memchr(text + pos, '\n', len - pos);
    size_t ll = nl ? (size_t)(nl - (text + pos)) : len - pos;
    if (ll > VF_STATE_LINE_MAX) {
      vf__set_error(err, esz, "%s:%ld: line longer than %d characters", name, p.ln,
                    VF_STATE_LINE_MAX);
      status = VF_EFORMAT;
      break;
    }
    memcpy(line, text + pos, ll);
    line[ll] = 0;
    pos += ll + (nl ? 1 : 0);
    p.remaining = len - pos;
    status = parse_line(&p, trim(line));
  }
  if (!status) status = parse_finish(&p);
  if (!status) {
    *out = *p.st;
    if (n_tables) *n_tables = p.n_tab;
  } else
    vf_state_tables_free(tables, p.n_tab);
  free(line);
  free(p.st);
  return status;
}

int vf_state_load(const char *path, vf_state *state, char *err, size_t esz) {
  return vf_state_load_tables(path, state, NULL, 0, NULL, err, esz);
}

int vf_state_load_tables(const char *path, vf_state *state, vf_state_table *tables, int max_tables,
                         int *n_tables, char *err, size_t esz) {
  if (!path || !state) return VF_EINVAL;
  int fd = open(path, O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) {
    vf__set_error(err, esz, "%s: %s", path, vf_file_errno_string(errno));
    return VF_EIO;
  }
  struct stat sb;
  if (fstat(fd, &sb) != 0) {
    vf__set_error(err, esz, "%s: %s", path, vf_file_errno_string(errno));
    close(fd);
    return VF_EIO;
  }
  if (S_ISDIR(sb.st_mode)) {
    vf__set_error(err, esz, "%s: is a directory", path);
    close(fd);
    return VF_EIO;
  }
  if (!S_ISREG(sb.st_mode)) {
    vf__set_error(err, esz, "%s: not a regular file", path);
    close(fd);
    return VF_EIO;
  }
  /* A state file of VF_MAX_HARMONICS lines is well below this; tables (version 2)
   * may hold a long history: 1 GiB at most. */
  const size_t limit = (size_t)1 << 30;
  if ((unsigned long long)sb.st_size > limit) {
    vf__set_error(err, esz, "%s: too large for a state file (%lld bytes)", path,
                  (long long)sb.st_size);
    close(fd);
    return VF_EFORMAT;
  }
  size_t cap = (size_t)sb.st_size + 4096, len = 0;
  char *buf = malloc(cap);
  if (!buf) {
    close(fd);
    vf__set_error(err, esz, "%s: out of memory", path);
    return VF_ENOMEM;
  }
  for (;;) {
    if (len == cap) { /* the file grew while being read */
      char *q = cap <= limit ? realloc(buf, 2 * cap) : NULL;
      if (!q) {
        vf__set_error(err, esz, "%s: too large for a state file", path);
        free(buf);
        close(fd);
        return VF_EFORMAT;
      }
      buf = q;
      cap *= 2;
    }
    ssize_t r = read(fd, buf + len, cap - len);
    if (r < 0) {
      if (errno == EINTR) continue;
      vf__set_error(err, esz, "%s: %s", path, vf_file_errno_string(errno));
      free(buf);
      close(fd);
      return VF_EIO;
    }
    if (r == 0) break;
    len += (size_t)r;
    if (len > limit) {
      vf__set_error(err, esz, "%s: too large for a state file", path);
      free(buf);
      close(fd);
      return VF_EFORMAT;
    }
  }
  close(fd);
  int st = vf_state_parse_tables(buf, len, path, state, tables, max_tables, n_tables, err, esz);
  free(buf);
  return st;
}

int vf_state_format(const vf_state *state, char **text, size_t *len) {
  return vf_state_format_tables(state, NULL, 0, text, len);
}

int vf_state_format_tables(const vf_state *state, const vf_state_table *tables, int n_tables,
                           char **text, size_t *len) {
  if (!state || !text || n_tables < 0 || (n_tables > 0 && !tables)) return VF_EINVAL;
  const vf_shape *s = &state->shape;
  if (s->n_harmonics < 1 || s->n_harmonics > VF_MAX_HARMONICS) return VF_ERANGE;
  if (!vf_shape_is_finite(s)) return VF_ENONFINITE;
  for (int i = 0; i < state->n_params; ++i)
    if (!key_ok(state->params[i].key) || is_reserved(state->params[i].key) ||
        !value_ok(state->params[i].value))
      return VF_EINVAL;
  for (int i = 0; i < n_tables; ++i) {
    const vf_state_table *t = &tables[i];
    if (!key_ok(t->name) || strlen(t->name) >= VF_STATE_KEY_MAX) return VF_EINVAL;
    if (t->n_columns < 1 || t->n_columns > VF_STATE_TABLE_COLUMNS) return VF_ERANGE;
    if (t->n_rows < 0 || t->n_rows > VF_STATE_TABLE_ROWS) return VF_ERANGE;
    if (t->n_rows > 0 && !t->values) return VF_EINVAL;
    for (int k = 0; k < t->n_columns; ++k)
      if (!key_ok(t->columns[k]) || strlen(t->columns[k]) >= VF_STATE_KEY_MAX) return VF_EINVAL;
    for (long r = 0; r < t->n_rows * t->n_columns; ++r)
      if (!isfinite(t->values[r])) return VF_ENONFINITE;
  }
  char *buf = NULL;
  size_t size = 0;
  FILE *f = open_memstream(&buf, &size);
  if (!f) return VF_ENOMEM;
  /* the oldest version that holds the content, so that older programs read it */
  fprintf(f, "format = vesiflow-state\nversion = %d\nN = %d\nsymmetric = %d\n",
          n_tables > 0 ? 2 : 1, s->n_harmonics, s->symmetric ? 1 : 0);
  for (int i = 0; i < state->n_params; ++i)
    fprintf(f, "%s = %s\n", state->params[i].key, state->params[i].value);
  fprintf(f, "# j P_j Z_j\n");
  for (int j = 0; j <= s->n_harmonics; ++j)
    fprintf(f, "%d %.17g %.17g\n", j, j == 0 ? 0.0 : s->rho[j], s->z[j]);
  for (int i = 0; i < n_tables; ++i) {
    const vf_state_table *t = &tables[i];
    fprintf(f, "table %s %ld %d\n", t->name, t->n_rows, t->n_columns);
    for (int k = 0; k < t->n_columns; ++k) fprintf(f, "%s%s", k ? " " : "", t->columns[k]);
    fputc('\n', f);
    for (long r = 0; r < t->n_rows; ++r)
      for (int k = 0; k < t->n_columns; ++k)
        fprintf(f, "%.17g%c", t->values[r * t->n_columns + k], k + 1 < t->n_columns ? ' ' : '\n');
  }
  fprintf(f, "end\n");
  if (fclose(f) != 0) {
    free(buf);
    return VF_ENOMEM;
  }
  *text = buf;
  if (len) *len = size;
  return VF_OK;
}

int vf_state_save(const char *path, const vf_state *state, char *err, size_t esz) {
  return vf_state_save_tables(path, state, NULL, 0, err, esz);
}

int vf_state_save_tables(const char *path, const vf_state *state, const vf_state_table *tables,
                         int n_tables, char *err, size_t esz) {
  if (!path || !state) return VF_EINVAL;
  char *text = NULL;
  size_t len = 0;
  int st = vf_state_format_tables(state, tables, n_tables, &text, &len);
  if (st) {
    vf__set_error(err, esz, "%s: %s", path, vf_status_string(st));
    return st;
  }
  st = vf_file_write_atomic(path, text, len, err, esz);
  free(text);
  return st;
}
