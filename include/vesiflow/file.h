/* vesiflow: files written atomically (docs/design.md section 6): every file the
 * programs write goes through vf_file_write_atomic. */
#ifndef VESIFLOW_FILE_H
#define VESIFLOW_FILE_H

#include "vesiflow/export.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Write `len` bytes to `path` atomically: a temporary file in the same directory,
 * fsync, rename, then the directory synced.  On failure (VF_EIO, VF_ENOMEM, VF_EINVAL)
 * `path` is as it was and err (err_size bytes, may be NULL) says why.  The file is
 * readable by all (0644); vf_file_write_atomic_mode gives it `mode` (0600 for a private
 * file: the temporary has that mode from its creation). */
VF_EXPORT int vf_file_write_atomic(const char *path, const char *data, size_t len, char *err,
                                   size_t err_size);
VF_EXPORT int vf_file_write_atomic_mode(const char *path, const char *data, size_t len,
                                        unsigned mode, char *err, size_t err_size);

/* An errno value in words (strerror() is not thread-safe, and strerror_r() has two
 * incompatible forms); "system error" for the values it does not name. */
VF_EXPORT const char *vf_file_errno_string(int errnum);

#ifdef __cplusplus
}
#endif
#endif
