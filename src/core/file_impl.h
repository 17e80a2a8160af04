/* vesiflow: the error message of the file and state functions.  Internal to the core. */
#ifndef VESIFLOW_FILE_IMPL_H
#define VESIFLOW_FILE_IMPL_H

#include <stddef.h>

/* printf into err (size bytes, truncated); nothing when err is NULL or size 0. */
void vf__set_error(char *err, size_t size, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

#endif
