/* A fault shim for tests/test_faults.sh, loaded with LD_PRELOAD: the Nth call of one
 * file operation fails with a chosen errno, in the processes whose name contains
 * VF_FAULT_COMM (default "vesiflow"), so that a test can make every write path of the
 * program meet a full disk or an I/O error at each of its steps.
 *   VF_FAULT=OP:N:ERRNO   OP one of write, fwrite, fsync, close, rename, mkstemp, fchmod, open
 * write, fwrite, fsync, close and fchmod count only calls on regular files (not the terminal,
 * pipes or gnuplot's pipe), close only on files open for writing (not the files read, such
 * as readline's history and inputrc); open counts only opens that create a file.  Without
 * VF_FAULT the calls pass through unchanged. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char fault_op[16];
static long fault_at, fault_errno;
static int fault_state; /* 0: not read yet, 1: armed, 2: off */
static long calls;

static void fault_read(void) {
  if (fault_state) return;
  fault_state = 2;
  const char *spec = getenv("VF_FAULT");
  if (!spec || sscanf(spec, "%15[a-z]:%ld:%ld", fault_op, &fault_at, &fault_errno) != 3) return;
  const char *want = getenv("VF_FAULT_COMM");
  if (!want || !*want) want = "vesiflow";
  char comm[64] = "";
  FILE *f = fopen("/proc/self/comm", "r");
  if (f) {
    if (!fgets(comm, sizeof comm, f)) comm[0] = 0;
    fclose(f);
  }
  if (strstr(comm, want)) fault_state = 1;
}

static int regular(int fd) {
  struct stat sb;
  return fd > 2 && fstat(fd, &sb) == 0 && S_ISREG(sb.st_mode);
}

static int written(int fd) {
  const int flags = regular(fd) ? fcntl(fd, F_GETFL) : -1;
  return flags >= 0 && (flags & O_ACCMODE) != O_RDONLY;
}

/* 1 when this call of `op` is the one to fail (errno set) */
static int fault_now(const char *op, int counts) {
  fault_read();
  if (fault_state != 1 || strcmp(op, fault_op) != 0 || !counts) return 0;
  if (++calls != fault_at) return 0;
  errno = (int)fault_errno;
  return 1;
}

/* the next definition of `name` (libc's), of the function type name##_fn */
#define REAL(name)                                                                                 \
  static name##_fn real_##name;                                                                    \
  if (!real_##name) real_##name = (name##_fn)dlsym(RTLD_NEXT, #name)
typedef ssize_t (*write_fn)(int, const void *, size_t);
typedef int (*fsync_fn)(int);
typedef int (*close_fn)(int);
typedef int (*fchmod_fn)(int, mode_t);
typedef int (*rename_fn)(const char *, const char *);
typedef int (*mkstemp_fn)(char *);
typedef int (*open_fn)(const char *, int, ...);
typedef size_t (*fwrite_fn)(const void *, size_t, size_t, FILE *);

ssize_t write(int fd, const void *buf, size_t n) {
  REAL(write);
  if (fault_now("write", regular(fd))) return -1;
  return real_write(fd, buf, n);
}

int fsync(int fd) {
  REAL(fsync);
  if (fault_now("fsync", regular(fd))) return -1;
  return real_fsync(fd);
}

int close(int fd) {
  REAL(close);
  if (fault_now("close", written(fd))) {
    const int e = errno;
    real_close(fd); /* the descriptor is gone either way, as close(2) says */
    errno = e;
    return -1;
  }
  return real_close(fd);
}

int fchmod(int fd, mode_t mode) {
  REAL(fchmod);
  if (fault_now("fchmod", regular(fd))) return -1;
  return real_fchmod(fd, mode);
}

int rename(const char *from, const char *to) {
  REAL(rename);
  if (fault_now("rename", 1)) return -1;
  return real_rename(from, to);
}

int mkstemp(char *template) {
  REAL(mkstemp);
  if (fault_now("mkstemp", 1)) return -1;
  return real_mkstemp(template);
}

int open(const char *path, int flags, ...) {
  REAL(open);
  mode_t mode = 0;
  if (flags & O_CREAT) {
    va_list ap;
    va_start(ap, flags);
    mode = (mode_t)va_arg(ap, int);
    va_end(ap);
  }
  if (fault_now("open", (flags & O_CREAT) != 0)) return -1;
  return real_open(path, flags, mode);
}

/* stdio's writes reach write(2) inside libc, past this shim: gnuplot's pictures (cairo,
 * libpng) are written so */
size_t fwrite(const void *buf, size_t size, size_t n, FILE *f) {
  REAL(fwrite);
  if (fault_now("fwrite", regular(fileno(f)))) return 0;
  return real_fwrite(buf, size, n, f);
}
