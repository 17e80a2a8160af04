/* libFuzzer harness: the state-file parser must reject or accept any bytes
 * without crashing, leaking or reading out of bounds, and what it accepts must
 * format and parse back to the same shape. */
#include "vesiflow/vesiflow.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  vf_state *st = malloc(sizeof *st);
  if (!st) return 0;
  char err[256];
  if (vf_state_parse((const char *)data, size, "fuzz", st, err, sizeof err) == VF_OK) {
    char *text = NULL;
    size_t len = 0;
    if (vf_state_format(st, &text, &len) == VF_OK) {
      vf_state *back = malloc(sizeof *back);
      if (back && vf_state_parse(text, len, "fuzz-back", back, err, sizeof err) != VF_OK) abort();
      if (back && memcmp(&back->shape, &st->shape, sizeof st->shape) != 0) abort();
      free(back);
    }
    free(text);
  }
  free(st);
  return 0;
}
