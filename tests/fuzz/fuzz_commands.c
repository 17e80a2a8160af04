/* libFuzzer harness: any input line through the command language (lexer,
 * variables, splitting, dispatch, argument getters of the cheap commands) must
 * give a result or an error, never a crash.  Commands that compute for long or
 * touch files are dispatched but not run (session.fuzz_safe). */
#include "../../src/cli/dispatch.h"
#include "../../src/cli/input.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  static FILE *sink = NULL;
  if (!sink) sink = fopen("/dev/null", "w");
  char *line = malloc(size + 1);
  if (!line) return 0;
  memcpy(line, data, size);
  line[size] = 0;
  vf_session s;
  session_init(&s);
  s.out = sink;
  s.fuzz_safe = 1;
  s.keep_going = 1;
  s.quiet = 1;
  vf_input in = {"fuzz", 1, 0, NULL, 0, NULL};
  s.input = &in;
  FILE *saved = stderr;
  stderr = sink;
  run_line(&s, line);
  stderr = saved;
  session_free(&s);
  free(line);
  return 0;
}
