/* State files: bit-exact round trip, atomic write, every corruption rejected with its line. */
#include "tap.h"
#include "vesiflow/vesiflow.h"

#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static int same_bits(const vf_shape *a, const vf_shape *b) {
  if (a->n_harmonics != b->n_harmonics || a->symmetric != b->symmetric) return 0;
  for (int j = 0; j <= a->n_harmonics; ++j)
    if (memcmp(&a->rho[j], &b->rho[j], sizeof(double)) ||
        memcmp(&a->z[j], &b->z[j], sizeof(double)))
      return 0;
  return 1;
}

static void write_text(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  fputs(text, f);
  fclose(f);
}

/* A valid N = 2 general file, to be corrupted line by line. */
static const char *good = "format = vesiflow-state\n"
                          "version = 1\n"
                          "N = 2\n"
                          "symmetric = 0\n"
                          "branch = prolate\n"
                          "# j P_j Z_j\n"
                          "0 0 0.25\n"
                          "1 0.5 0.5\n"
                          "2 0.001 -0.002\n"
                          "end\n";

struct bad {
  const char *text;
  int status;
  const char *message; /* expected error after "bad.vf" */
};

int main(void) {
  char dir[] = "/tmp/vf-state-XXXXXX";
  if (!mkdtemp(dir)) return 1;
  char path[256], err[VF_STATE_ERROR_MAX];

  /* Round trip of awkward numbers: subnormals, -0, values needing 17 digits. */
  vf_shape s;
  vf_shape_init(&s, 40, 0);
  srand(7);
  for (int j = 0; j <= 40; ++j) {
    s.rho[j] = j ? (rand() / (double)RAND_MAX - 0.5) * pow(10.0, -j % 17) : 0.0;
    s.z[j] = (rand() / (double)RAND_MAX - 0.5) / 3.0;
  }
  s.rho[1] = 0.1 + 0.2;
  s.z[3] = -0.0;
  s.z[4] = 4.9406564584124654e-324;
  s.rho[5] = 1.7976931348623157e308;
  vf_state st, back;
  vf_state_init(&st, &s);
  tap_ok(vf_state_set(&st, "branch", "prolate") == VF_OK, "set a parameter");
  tap_ok(vf_state_set(&st, "rate", "0.30000000000000004") == VF_OK, "set a second parameter");
  tap_ok(vf_state_set(&st, "branch", "oblate") == VF_OK && st.n_params == 2, "replace a parameter");
  tap_ok(vf_state_set(&st, "N", "3") == VF_EINVAL, "reserved key refused");
  tap_ok(vf_state_set(&st, "a b", "3") == VF_EINVAL, "malformed key refused");
  tap_ok(vf_state_set(&st, "x", "1\n2") == VF_EINVAL, "value with newline refused");
  snprintf(path, sizeof path, "%s/rt.vf", dir);
  tap_ok(vf_state_save(path, &st, err, sizeof err) == VF_OK, "save");
  memset(&back, 0, sizeof back);
  int rc = vf_state_load(path, &back, err, sizeof err);
  tap_ok(rc == VF_OK, "load: %s", rc ? err : "ok");
  tap_ok(same_bits(&s, &back.shape), "round trip is bit-exact (incl. -0, subnormal, DBL_MAX)");
  tap_ok(signbit(back.shape.z[3]), "-0 keeps its sign");
  tap_ok(back.n_params == 2 && strcmp(vf_state_get(&back, "branch"), "oblate") == 0 &&
             strcmp(vf_state_get(&back, "rate"), "0.30000000000000004") == 0,
         "parameters round trip");
  struct stat sb;
  stat(path, &sb);
  tap_ok((sb.st_mode & 0777) == 0644, "mode 0644");

  /* Symmetric sphere and a spheroid. */
  vf_shape sp;
  vf_shape_spheroid(&sp, 0.7, 1, 16, NULL);
  vf_state_init(&st, &sp);
  vf_state_save(path, &st, err, sizeof err);
  rc = vf_state_load(path, &back, err, sizeof err);
  tap_ok(rc == VF_OK && same_bits(&sp, &back.shape), "symmetric spheroid round trip");

  /* Saving twice leaves no temporary files behind. */
  vf_state_save(path, &st, err, sizeof err);
  char cmd[512];
  snprintf(cmd, sizeof cmd, "test $(ls -A %s | wc -l) = 1", dir);
  tap_ok(system(cmd) == 0, "no temporary file left after save");

  /* Save into a missing directory fails and says why. */
  snprintf(path, sizeof path, "%s/nodir/x.vf", dir);
  rc = vf_state_save(path, &st, err, sizeof err);
  tap_ok(rc == VF_EIO && strstr(err, "x.vf") != NULL, "save to a missing directory: %s", err);
  rc = vf_state_save(dir, &st, err, sizeof err);
  tap_ok(rc == VF_EIO && strstr(err, "is a directory"), "save onto a directory: %s", err);
  vf_shape nan_shape = sp;
  nan_shape.rho[1] = NAN;
  vf_state_init(&st, &nan_shape);
  snprintf(path, sizeof path, "%s/nan.vf", dir);
  tap_ok(vf_state_save(path, &st, err, sizeof err) == VF_ENONFINITE && access(path, F_OK) != 0,
         "a NaN shape is not saved");

  /* The good text parses. */
  rc = vf_state_parse(good, strlen(good), "bad.vf", &back, err, sizeof err);
  tap_ok(rc == VF_OK && back.shape.n_harmonics == 2 && back.shape.z[0] == 0.25 &&
             back.shape.rho[2] == 0.001,
         "reference text parses");

  /* Corruptions: each with its status and exact message. */
  const struct bad bads[] = {
      {"", VF_EFORMAT, "bad.vf: empty file"},
      {"\n\n", VF_EFORMAT, "bad.vf: empty file"},
      {"hello\n", VF_EFORMAT,
       "bad.vf:1: not a vesiflow state file (expected 'format = vesiflow-state')"},
      {"format = other\n", VF_EFORMAT,
       "bad.vf:1: not a vesiflow state file (expected 'format = vesiflow-state')"},
      {"format = vesiflow-state\n", VF_EFORMAT, "bad.vf:1: truncated: no 'version' line"},
      {"format = vesiflow-state\nversion = 3\n", VF_EFORMAT,
       "bad.vf:2: format version 3 is newer than this program reads (2)"},
      {"format = vesiflow-state\nversion = x\n", VF_EFORMAT, "bad.vf:2: bad version 'x'"},
      {"format = vesiflow-state\nN = 2\n", VF_EFORMAT, "bad.vf:2: expected 'version = 2'"},
      {"format = vesiflow-state\nversion = 1\nN = 2\nsymmetric = 0\n", VF_EFORMAT,
       "bad.vf:4: truncated: no coefficients"},
      {"format = vesiflow-state\nversion = 1\nN = 0\n", VF_EFORMAT,
       "bad.vf:3: N must be an integer in 1..512, got '0'"},
      {"format = vesiflow-state\nversion = 1\nN = 99999999999999999999\n", VF_EFORMAT,
       "bad.vf:3: N must be an integer in 1..512, got '99999999999999999999'"},
      {"format = vesiflow-state\nversion = 1\nN = 2\nN = 3\n", VF_EFORMAT,
       "bad.vf:4: duplicate key 'N'"},
      {"format = vesiflow-state\nversion = 1\nN = 2\nsymmetric = 2\n", VF_EFORMAT,
       "bad.vf:4: symmetric must be 0 or 1, got '2'"},
      {"format = vesiflow-state\nversion = 1\nsymmetric = 0\n0 0 0\n", VF_EFORMAT,
       "bad.vf:4: missing 'N = ...' before the coefficients"},
      {"format = vesiflow-state\nversion = 1\nN = 1\nsymmetric = 0\nx = 1\nx = 2\n", VF_EFORMAT,
       "bad.vf:6: duplicate key 'x'"},
      {"format = vesiflow-state\nversion = 1\nN = 1\nsymmetric = 0\n0 0 0\n1 0.5\n", VF_EFORMAT,
       "bad.vf:6: expected 3 fields 'j P_j Z_j', got 2"},
      {"format = vesiflow-state\nversion = 1\nN = 1\nsymmetric = 0\n0 0 0\n1 0.5 0.5 9\n",
       VF_EFORMAT, "bad.vf:6: expected 3 fields 'j P_j Z_j', got more than 3"},
      {"format = vesiflow-state\nversion = 1\nN = 1\nsymmetric = 0\n0 0 0\n1 nan 0.5\nend\n",
       VF_EFORMAT, "bad.vf:6: P_1 is not a finite number: 'nan'"},
      {"format = vesiflow-state\nversion = 1\nN = 1\nsymmetric = 0\n0 0 0\n1 0.5 inf\nend\n",
       VF_EFORMAT, "bad.vf:6: Z_1 is not a finite number: 'inf'"},
      {"format = vesiflow-state\nversion = 1\nN = 1\nsymmetric = 0\n0 0 0\n1 1e999 0.5\nend\n",
       VF_EFORMAT, "bad.vf:6: P_1 is not a finite number: '1e999'"},
      {"format = vesiflow-state\nversion = 1\nN = 1\nsymmetric = 0\n0 0 0\n1 0.5x 0.5\nend\n",
       VF_EFORMAT, "bad.vf:6: P_1 is not a finite number: '0.5x'"},
      {"format = vesiflow-state\nversion = 1\nN = 1\nsymmetric = 0\n0 0 0\n2 0.5 0.5\nend\n",
       VF_EFORMAT, "bad.vf:6: expected harmonic 1, got 2"},
      {"format = vesiflow-state\nversion = 1\nN = 1\nsymmetric = 0\n0 0 0\n1 0.5 0.5\n2 0 0\nend\n",
       VF_EFORMAT, "bad.vf:7: more coefficient lines than N = 1"},
      {"format = vesiflow-state\nversion = 1\nN = 1\nsymmetric = 0\n0 0 0\nend\n", VF_EFORMAT,
       "bad.vf:6: 'end' after 1 of 2 coefficient lines"},
      {"format = vesiflow-state\nversion = 1\nN = 1\nsymmetric = 0\n0 0 0\n1 0.5 0.5\n", VF_EFORMAT,
       "bad.vf:6: truncated: missing 'end'"},
      {"format = vesiflow-state\nversion = 1\nN = 2\nsymmetric = 0\n0 0 0\n1 0.5 0.5\n", VF_EFORMAT,
       "bad.vf:6: truncated: 2 of 3 coefficient lines"},
      {"format = vesiflow-state\nversion = 1\nN = 1\nsymmetric = 0\n0 0.1 0\n1 0.5 0.5\nend\n",
       VF_EFORMAT, "bad.vf:5: P_0 must be 0"},
      {"format = vesiflow-state\nversion = 1\nN = 2\nsymmetric = 1\n0 0 0\n1 0.5 0.5\n2 0 "
       "1e-9\nend\n",
       VF_EFORMAT, "bad.vf:7: even harmonic 2 is nonzero in a symmetric shape"},
      {"format = vesiflow-state\nversion = 1\nN = 1\nsymmetric = 0\n0 0 0\n1 0.5 0.5\nend\nmore\n",
       VF_EFORMAT, "bad.vf:8: text after 'end'"},
      {"format = vesiflow-state\nversion = 1\nN = 1\nsymmetric = 0\n0 0 0\nk = v\n", VF_EFORMAT,
       "bad.vf:6: header line among the coefficients"},
      {"format = vesiflow-state\nversion = 1\nN = 1\n1x = 2\n", VF_EFORMAT,
       "bad.vf:4: bad key '1x'"},
      {"format = vesiflow-state\nversion = 1\nN = 1\nend = 2\n", VF_EFORMAT,
       "bad.vf:4: key 'end' not allowed here"},
      /* tables (version 2) */
      {"format = vesiflow-state\nversion = 1\nN = 1\nsymmetric = 0\n0 0 0\n1 0.5 0.5\n"
       "table h 1 2\nt L\n0 1\nend\n",
       VF_EFORMAT, "bad.vf:7: a table needs format version 2"},
      {"format = vesiflow-state\nversion = 2\nN = 1\nsymmetric = 0\n0 0 0\n1 0.5 0.5\n"
       "table h 1\nend\n",
       VF_EFORMAT, "bad.vf:7: expected 'table NAME ROWS COLUMNS'"},
      {"format = vesiflow-state\nversion = 2\nN = 1\nsymmetric = 0\n0 0 0\n1 0.5 0.5\n"
       "table h 2 2\nt L\n0 1\nend\n",
       VF_EFORMAT, "bad.vf:10: 'end' inside table 'h' after 1 of 2 rows"},
      {"format = vesiflow-state\nversion = 2\nN = 1\nsymmetric = 0\n0 0 0\n1 0.5 0.5\n"
       "table h 1 2\nt L\n0 nan\nend\n",
       VF_EFORMAT, "bad.vf:9: table 'h': not a finite number: 'nan'"},
      {"format = vesiflow-state\nversion = 2\nN = 1\nsymmetric = 0\n0 0 0\n1 0.5 0.5\n"
       "table h 1 2\nt L\n0 1 2\nend\n",
       VF_EFORMAT, "bad.vf:9: table 'h': expected 2 fields, got 3"},
      {"format = vesiflow-state\nversion = 2\nN = 1\nsymmetric = 0\n0 0 0\n1 0.5 0.5\n"
       "table h 1 2\nt 9L\n0 1\nend\n",
       VF_EFORMAT, "bad.vf:8: table 'h': bad column name '9L'"},
      {"format = vesiflow-state\nversion = 2\nN = 1\nsymmetric = 0\n0 0 0\n1 0.5 0.5\n"
       "table h 99999 2\nt L\n0 1\nend\n",
       VF_EFORMAT, "bad.vf:7: truncated: table 'h' of 99999 rows does not fit in the file"},
      {"format = vesiflow-state\nversion = 2\nN = 1\nsymmetric = 0\n0 0 0\n1 0.5 0.5\n"
       "table h 1 2\nt L\n",
       VF_EFORMAT, "bad.vf:8: truncated: table 'h' has 0 of 1 rows"},
  };
  const int nb = sizeof bads / sizeof *bads;
  for (int i = 0; i < nb; ++i) {
    vf_state keep;
    memset(&keep, 0x5a, sizeof keep);
    vf_state before = keep;
    err[0] = 0;
    rc = vf_state_parse(bads[i].text, strlen(bads[i].text), "bad.vf", &keep, err, sizeof err);
    tap_ok(rc == bads[i].status && strcmp(err, bads[i].message) == 0 &&
               memcmp(&keep, &before, sizeof keep) == 0,
           "corruption %d rejected, state untouched: '%s'", i, err);
  }

  /* A NUL byte and an over-long line. */
  const char nul[] = "format = vesiflow-state\nversion = 1\n\0\n";
  rc = vf_state_parse(nul, sizeof nul - 1, "bad.vf", &back, err, sizeof err);
  tap_ok(rc == VF_EFORMAT && strcmp(err, "bad.vf:3: NUL byte in a text file") == 0, "NUL: %s", err);
  size_t ll = 10000;
  char *longtext = malloc(ll + 64);
  strcpy(longtext, "format = vesiflow-state\nversion = 1\nx = ");
  size_t off = strlen(longtext);
  memset(longtext + off, 'a', ll);
  longtext[off + ll] = 0;
  rc = vf_state_parse(longtext, strlen(longtext), "bad.vf", &back, err, sizeof err);
  tap_ok(rc == VF_EFORMAT && strcmp(err, "bad.vf:3: line longer than 4096 characters") == 0,
         "long line: %s", err);
  free(longtext);

  /* Every truncation of a valid file is rejected with a line number (never accepted). */
  int all = 1;
  size_t glen = strlen(good);
  for (size_t cut = 0; cut < glen - 1; ++cut) {
    rc = vf_state_parse(good, cut, "bad.vf", &back, err, sizeof err);
    if (rc != VF_EFORMAT || strncmp(err, "bad.vf", 6) != 0) all = 0;
  }
  tap_ok(all, "every truncation of a valid file is rejected");

  /* Files: missing, a directory, empty. */
  snprintf(path, sizeof path, "%s/missing.vf", dir);
  rc = vf_state_load(path, &back, err, sizeof err);
  tap_ok(rc == VF_EIO && strstr(err, "no such file or directory"), "missing file: %s", err);
  rc = vf_state_load(dir, &back, err, sizeof err);
  tap_ok(rc == VF_EIO && strstr(err, "is a directory"), "directory: %s", err);
  snprintf(path, sizeof path, "%s/empty.vf", dir);
  write_text(path, "");
  rc = vf_state_load(path, &back, err, sizeof err);
  tap_ok(rc == VF_EFORMAT && strstr(err, "empty.vf: empty file"), "empty file: %s", err);
  rc = vf_state_load("/dev/null", &back, err, sizeof err);
  tap_ok(rc == VF_EIO && strstr(err, "not a regular file"), "device: %s", err);

  /* Tables (version 2): bit-exact round trip; files without tables stay version 1. */
  {
    vf_state_table tab[2];
    memset(tab, 0, sizeof tab);
    snprintf(tab[0].name, sizeof tab[0].name, "history");
    tab[0].n_columns = 3;
    snprintf(tab[0].columns[0], VF_STATE_KEY_MAX, "t");
    snprintf(tab[0].columns[1], VF_STATE_KEY_MAX, "L");
    snprintf(tab[0].columns[2], VF_STATE_KEY_MAX, "N");
    tab[0].n_rows = 4;
    double vals[12] = {0.0,   1.25, 16,  0.1 + 0.2, -0.0, 16, 4.9406564584124654e-324,
                       1e300, 20,   2.0, 1.0 / 3.0, 24};
    tab[0].values = vals;
    snprintf(tab[1].name, sizeof tab[1].name, "empty");
    tab[1].n_columns = 1;
    snprintf(tab[1].columns[0], VF_STATE_KEY_MAX, "x");
    vf_state ts;
    vf_state_init(&ts, &sp);
    vf_state_set(&ts, "t", "2");
    snprintf(path, sizeof path, "%s/tables.vf", dir);
    rc = vf_state_save_tables(path, &ts, tab, 2, err, sizeof err);
    vf_state_table in[2];
    int nt = -1;
    vf_state tb;
    if (!rc) rc = vf_state_load_tables(path, &tb, in, 2, &nt, err, sizeof err);
    int same = rc == VF_OK && nt == 2 && in[0].n_rows == 4 && in[0].n_columns == 3 &&
               strcmp(in[0].name, "history") == 0 && strcmp(in[0].columns[1], "L") == 0 &&
               memcmp(in[0].values, vals, sizeof vals) == 0 && in[1].n_rows == 0 &&
               same_bits(&tb.shape, &sp) && strcmp(vf_state_get(&tb, "t"), "2") == 0;
    tap_ok(same, "tables round-trip bit for bit (%s)", rc ? err : "ok");
    if (rc == VF_OK) vf_state_tables_free(in, nt);
    rc = vf_state_load(path, &tb, err, sizeof err);
    tap_ok(rc == VF_OK && same_bits(&tb.shape, &sp), "vf_state_load reads a file with tables");
    rc = vf_state_load_tables(path, &tb, in, 1, &nt, err, sizeof err);
    tap_ok(rc == VF_OK && nt == 1 && in[0].n_rows == 4, "tables beyond max_tables are skipped");
    if (rc == VF_OK) vf_state_tables_free(in, nt);
    char *txt = NULL;
    size_t n = 0;
    rc = vf_state_format_tables(&ts, tab, 2, &txt, &n);
    tap_ok(rc == VF_OK && strstr(txt, "version = 2\n") && strstr(txt, "table history 4 3\nt L N\n"),
           "a file with tables is version 2");
    free(txt);
    rc = vf_state_format(&ts, &txt, &n);
    tap_ok(rc == VF_OK && strstr(txt, "version = 1\n"), "a file without tables is version 1");
    free(txt);
    vals[4] = NAN;
    tap_ok(vf_state_format_tables(&ts, tab, 1, &txt, &n) == VF_ENONFINITE,
           "a NaN in a table is not written");
  }

  snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
  system(cmd);
  {
    /* Regression (found by fuzzing): '-0' for P_0 or for an even harmonic of a
     * symmetric shape must read back bit-identically after save. */
    const char txt[] = "format = vesiflow-state\nversion = 1\nN = 3\nsymmetric = 1\n"
                       "0 -0 0\n1 0.5 0.5\n2 -0 -0\n3 0 0\nend\n";
    vf_state *a = malloc(sizeof *a), *b = malloc(sizeof *b);
    char e[256], *out = NULL;
    size_t n = 0;
    int st = vf_state_parse(txt, sizeof txt - 1, "neg0", a, e, sizeof e);
    if (!st) st = vf_state_format(a, &out, &n);
    if (!st) st = vf_state_parse(out, n, "neg0-back", b, e, sizeof e);
    tap_ok(st == VF_OK && memcmp(&a->shape, &b->shape, sizeof a->shape) == 0,
           "negative zeros in unused coefficients round-trip bit-identically");
    free(out);
    free(a);
    free(b);
  }
  return tap_done();
}
