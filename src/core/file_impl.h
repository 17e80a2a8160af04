/* vesiflow: the error message of the file and state functions.  Internal to the core
 * (inline: the state parser's fuzzing harness, scripts/fuzz, builds state.c alone). */
#ifndef VESIFLOW_FILE_IMPL_H
#define VESIFLOW_FILE_IMPL_H

#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

/* printf into err (size bytes, truncated); nothing when err is NULL or size 0. */
static inline void vf__set_error(char *err, size_t size, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static inline void vf__set_error(char *err, size_t size, const char *fmt, ...) {
  if (!err || size == 0) return;
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(err, size, fmt, ap);
  va_end(ap);
}

#endif
