/* vesiflow: files written atomically (see file.h). */
#include "vesiflow/file.h"
#include "file_impl.h"
#include "vesiflow/status.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* strerror() is not thread-safe and strerror_r() has two incompatible forms. */
const char *vf_file_errno_string(int e) {
  switch (e) {
  case ENOENT: return "no such file or directory";
  case EACCES: return "permission denied";
  case EISDIR: return "is a directory";
  case ENOTDIR: return "a path component is not a directory";
  case ENOSPC: return "no space left on device";
  case EROFS: return "read-only file system";
  case ENAMETOOLONG: return "file name too long";
  case EEXIST: return "file exists";
  case ELOOP: return "too many symbolic links";
  case EMFILE: return "too many open files";
  case EDQUOT: return "disk quota exceeded";
  case EIO: return "input/output error";
  case EXDEV: return "cross-device rename";
  case EPERM: return "operation not permitted";
  case EFBIG: return "file too large";
  case ENOMEM: return "out of memory";
  case EBUSY: return "device or resource busy";
  case EINVAL: return "invalid argument";
  default: return "system error";
  }
}

int vf_file_write_atomic(const char *path, const char *data, size_t len, char *err, size_t esz) {
  return vf_file_write_atomic_mode(path, data, len, 0644, err, esz);
}

/* The directory's entry made durable (the rename survives a power loss, not only a
 * kill): best effort, since the new file is in place whether or not this succeeds. */
static void sync_directory(const char *path) {
  const char *slash = strrchr(path, '/');
  char *dir = slash ? strndup(path, slash == path ? 1 : (size_t)(slash - path)) : strdup(".");
  if (!dir) return;
  const int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    (void)fsync(fd);
    close(fd);
  }
  free(dir);
}

int vf_file_write_atomic_mode(const char *path, const char *data, size_t len, unsigned mode,
                              char *err, size_t esz) {
  if (!path || !*path || (!data && len)) return VF_EINVAL;
  size_t pl = strlen(path);
  char *tmp = malloc(pl + 16);
  if (!tmp) return VF_ENOMEM;
  memcpy(tmp, path, pl);
  memcpy(tmp + pl, ".tmp.XXXXXX", 12);
  struct stat sb;
  if (stat(path, &sb) == 0 && S_ISDIR(sb.st_mode)) {
    vf__set_error(err, esz, "%s: is a directory", path);
    free(tmp);
    return VF_EIO;
  }
  int fd = mkstemp(tmp);
  if (fd < 0) {
    vf__set_error(err, esz, "%s: cannot create a temporary file: %s", path,
                  vf_file_errno_string(errno));
    free(tmp);
    return VF_EIO;
  }
  const char *p = data;
  size_t left = len;
  while (left > 0) {
    ssize_t w = write(fd, p, left);
    if (w < 0) {
      if (errno == EINTR) continue;
      goto fail;
    }
    p += w;
    left -= (size_t)w;
  }
  if (fchmod(fd, (mode_t)(mode & 07777)) != 0) goto fail;
  if (fsync(fd) != 0) goto fail;
  if (close(fd) != 0) {
    fd = -1;
    goto fail;
  }
  fd = -1;
  if (rename(tmp, path) != 0) goto fail;
  free(tmp);
  sync_directory(path);
  return VF_OK;
fail:;
  int e = errno;
  if (fd >= 0) close(fd);
  unlink(tmp);
  free(tmp);
  vf__set_error(err, esz, "%s: %s", path, vf_file_errno_string(e));
  return VF_EIO;
}
