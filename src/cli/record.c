/* vesiflow workbench: `record FILE`, the commands of the session written to a script. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "record.h"

#include "diagnostics.h"
#include "session.h"

static void record_cleanup(vf_session *s) { record_stop(s); }

int record_start(vf_session *s, const char *path) {
  if (s->record) {
    int r = record_stop(s);
    if (r != CMD_OK) return r;
  }
  if (session_on_free(s, record_cleanup) != 0)
    return cli_error(s, "the session's clean-up registry is full");
  /* Create the file now, so that a bad path is reported at once. */
  static const char header[] = "# vesiflow session record\n";
  char err[VF_STATE_ERROR_MAX];
  if (vf_write_file_atomic(path, header, sizeof header - 1, err, sizeof err) != VF_OK)
    return cli_error(s, "%s", err);
  char *p = strdup(path);
  if (!p) return cli_error(s, "out of memory");
  s->record_buf = NULL;
  s->record_len = 0;
  FILE *f = open_memstream(&s->record_buf, &s->record_len);
  if (!f) {
    free(p);
    return cli_error(s, "out of memory");
  }
  s->record = f;
  s->record_path = p;
  s->record_depth = s->depth;
  fputs(header, f);
  return CMD_OK;
}

/* Writes the recorded commands atomically; returns CMD_OK or CMD_ERROR. */
int record_stop(vf_session *s) {
  if (!s->record) return CMD_OK;
  FILE *f = s->record;
  s->record = NULL;
  int bad = fclose(f) != 0;
  int status = CMD_OK;
  char err[VF_STATE_ERROR_MAX];
  if (bad || !s->record_buf)
    status = cli_error(s, "%s: out of memory while recording", s->record_path);
  else if (vf_write_file_atomic(s->record_path, s->record_buf, s->record_len, err, sizeof err) !=
           VF_OK)
    status = cli_error(s, "%s", err);
  free(s->record_buf);
  free(s->record_path);
  s->record_path = s->record_buf = NULL;
  s->record_len = 0;
  return status;
}

void record_command(vf_session *s, const char *text) {
  if (!s->record || s->depth != s->record_depth) return;
  fprintf(s->record, "%s\n", text);
}
