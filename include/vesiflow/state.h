/* vesiflow: state files, a versioned text format for a shape and its scene parameters.
 *
 * Format (version 2; version 1 is the same without tables), one item per line,
 * '\n' line ends:
 *
 *   format = vesiflow-state          first line, exactly
 *   version = 1                      second line; a larger number is a newer format
 *   N = 16                           number of harmonics, 1..VF_MAX_HARMONICS
 *   symmetric = 1                    0 or 1 (1: only odd harmonics are nonzero)
 *   KEY = VALUE                      scene parameters chosen by the caller, any order
 *   ...
 *   0 0 Z_0                          coefficient lines: j P_j Z_j for j = 0..N in order,
 *   1 P_1 Z_1                        written with %.17g so that a round trip is
 *   ...                              bit-exact (P_0 is always 0)
 *   table NAME ROWS COLUMNS          version 2: optional numeric tables (a run's
 *   COLUMN_NAME ...                  history), each a header, one line of column
 *   x x ...                          names (identifiers) and ROWS lines of COLUMNS
 *   ...                              finite numbers written with %.17g
 *   end                              last line: marks a complete file
 *
 * Lines starting with '#' and blank lines are ignored.  Keys are identifiers
 * ([A-Za-z_][A-Za-z0-9_.-]*, at most VF_STATE_KEY_MAX-1 characters) and appear once;
 * values are the rest of the line with surrounding blanks removed (at most
 * VF_STATE_VALUE_MAX-1 characters).  Lines are at most VF_STATE_LINE_MAX characters.
 * Coefficients must be finite; a symmetric shape must have zero even harmonics.
 *
 * Loading never changes the caller's state on failure.  Errors are described
 * in the caller's buffer as "PATH:LINE: reason" (or "PATH: reason").  Writing
 * is atomic: a temporary file in the same directory, fsync, then rename.
 * A file is written as version 1 when it has no tables, so that older programs
 * read it; version 2 otherwise.  Version 1 and 2 files are read.
 * All functions are thread-safe (no globals). */
#ifndef VESIFLOW_STATE_H
#define VESIFLOW_STATE_H

#include <stddef.h>

#include "vesiflow/shape.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VF_STATE_VERSION 2
#define VF_STATE_MAX_PARAMS 64
#define VF_STATE_KEY_MAX 32
#define VF_STATE_VALUE_MAX 128
#define VF_STATE_LINE_MAX 4096
#define VF_STATE_ERROR_MAX 256 /* a sufficient size for the error buffer */
#define VF_STATE_TABLE_COLUMNS 32
#define VF_STATE_TABLE_ROWS 10000000L

typedef struct vf_state_param {
  char key[VF_STATE_KEY_MAX];
  char value[VF_STATE_VALUE_MAX];
} vf_state_param;

/* A plain value: may be copied by assignment. */
typedef struct vf_state {
  vf_shape shape;
  int n_params;
  vf_state_param params[VF_STATE_MAX_PARAMS];
} vf_state;

/* A numeric table of a state file (version 2).  values holds n_rows x n_columns
 * numbers row by row; the loaders allocate it (free with vf_state_tables_free). */
typedef struct vf_state_table {
  char name[VF_STATE_KEY_MAX];
  int n_columns;
  char columns[VF_STATE_TABLE_COLUMNS][VF_STATE_KEY_MAX];
  long n_rows;
  double *values;
} vf_state_table;

/* An empty state holding `shape` and no parameters. */
int vf_state_init(vf_state *state, const vf_shape *shape);

/* Add or replace a parameter.  VF_EINVAL for a malformed or reserved key
 * (format, version, N, symmetric, end) or a value with a newline; VF_ERANGE when
 * the key, value or table is too long. */
int vf_state_set(vf_state *state, const char *key, const char *value);

/* The value of `key`, or NULL. */
const char *vf_state_get(const vf_state *state, const char *key);

/* Parse a state from `len` bytes of `text`; `name` is used in messages. */
int vf_state_parse(const char *text, size_t len, const char *name, vf_state *state, char *err,
                   size_t err_size);

/* Read a state file.  VF_EIO when the file cannot be read (missing, a directory,
 * unreadable), VF_EFORMAT when it is malformed. */
int vf_state_load(const char *path, vf_state *state, char *err, size_t err_size);

/* Format a state into a malloc'ed string (*text, freed by the caller). */
int vf_state_format(const vf_state *state, char **text, size_t *len);

/* Write a state file atomically (mode 0644). */
int vf_state_save(const char *path, const vf_state *state, char *err, size_t err_size);

/* The same with tables: n_tables tables after the coefficients (0: as above).
 * VF_EINVAL for a bad table name or column name, VF_ENONFINITE for a value that
 * is not finite. */
int vf_state_format_tables(const vf_state *state, const vf_state_table *tables, int n_tables,
                           char **text, size_t *len);
int vf_state_save_tables(const char *path, const vf_state *state, const vf_state_table *tables,
                         int n_tables, char *err, size_t err_size);

/* Parse or read a state and up to max_tables of its tables (*n_tables of them
 * filled; tables beyond max_tables are checked and skipped).  vf_state_parse and
 * vf_state_load are these with max_tables = 0.  On failure nothing is allocated. */
int vf_state_parse_tables(const char *text, size_t len, const char *name, vf_state *state,
                          vf_state_table *tables, int max_tables, int *n_tables, char *err,
                          size_t err_size);
int vf_state_load_tables(const char *path, vf_state *state, vf_state_table *tables, int max_tables,
                         int *n_tables, char *err, size_t err_size);
void vf_state_tables_free(vf_state_table *tables, int n_tables);

/* Write `len` bytes to `path` atomically: a temporary file in the same directory,
 * fsync, rename, then the directory synced.  Used for every file the programs write.
 * The file is readable by all (0644); vf_write_file_atomic_mode gives it `mode` (0600
 * for a private file: the temporary has that mode from its creation). */
int vf_write_file_atomic(const char *path, const char *data, size_t len, char *err,
                         size_t err_size);
int vf_write_file_atomic_mode(const char *path, const char *data, size_t len, unsigned mode,
                              char *err, size_t err_size);

#ifdef __cplusplus
}
#endif
#endif
