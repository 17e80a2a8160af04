/* vesiflow: the memory limit against the BLAS library's work buffer (memory.h). */
#include "vesiflow/memory.h"
#include "vesiflow/status.h"

#include <gsl/gsl_cblas.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#ifdef _OPENMP
#include <omp.h>
#endif

/* The first products: OpenBLAS takes a buffer for each thread that calls it at once (the
 * Stokes core's products are split over the OpenMP threads), so every thread makes one
 * at the same time, each long enough (256 x 256) that they are likely to overlap past the
 * barrier (likely, not certain: the workbench runs on one thread under a limit). */
static int first_product(void) {
  enum { M = 256 };
  int ok = 1;
#ifdef _OPENMP
#pragma omp parallel reduction(&& : ok)
#endif
  {
    double *a = calloc((size_t)M * M, sizeof *a), *c = malloc((size_t)M * M * sizeof *c);
    if (a && c) {
      for (int i = 0; i < M; ++i) a[i * M + i] = 1.0;
#ifdef _OPENMP
#pragma omp barrier
#endif
      cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, M, M, M, 1.0, a, M, a, M, 0.0, c, M);
      ok = c[0] == 1.0 && c[M * M - 1] == 1.0;
    } else {
      ok = 0;
#ifdef _OPENMP
#pragma omp barrier
#endif
    }
    free(a);
    free(c);
  }
  return ok;
}

static int threads(void) {
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

int vf_memory_prepare(char *err, size_t err_size) {
  struct rlimit rl;
  if (getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY) {
    /* Whether the buffer fits cannot be seen from outside (OpenBLAS may have taken it at
     * load already), and where it does not, the product never returns: so a child with
     * the same address space and limit makes it first, and is given 3 s. */
    const pid_t child = fork();
    if (child == 0) _exit(first_product() ? 0 : 1);
    if (child > 0) {
      int status = 0, done = 0;
      for (int k = 0; k < 300 && !done; ++k) {
        const pid_t w = waitpid(child, &status, WNOHANG);
        if (w == child)
          done = 1;
        else if (w < 0)
          break;
        else {
          struct timespec ts = {0, 10000000L};
          nanosleep(&ts, NULL);
        }
      }
      if (!done) {
        kill(child, SIGKILL);
        waitpid(child, &status, 0);
      }
      if (!done || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        if (err && err_size)
          snprintf(err, err_size,
                   "the address-space limit (ulimit -v) of %lu MB leaves no room for the BLAS "
                   "library's work buffers (about 128 MB for each of the %d threads) beside the "
                   "program: raise it, or set OMP_NUM_THREADS=1",
                   (unsigned long)(rl.rlim_cur >> 20), threads());
        return VF_ENOMEM;
      }
    }
    /* fork failed: no way to look first; the product below is the test */
  }
  return first_product() ? VF_OK : VF_EINVAL;
}
size_t vf_memory_estimate(int n_harmonics, int symmetric) {
  const double n = n_harmonics > 0 ? (double)n_harmonics : 0.0;
  return (size_t)(32.0 * 1048576.0 + (symmetric ? 2.0e3 : 2.8e3) * n * n);
}

size_t vf_memory_estimate_spectrum(int n_harmonics, int symmetric) {
  const double n = n_harmonics > 0 ? (double)n_harmonics : 0.0;
  return vf_memory_estimate(n_harmonics, symmetric) + (size_t)(0.9e3 * n * n);
}

size_t vf_memory_estimate_equilibrium(int n_harmonics) {
  const double n = n_harmonics > 0 ? (double)n_harmonics : 0.0;
  return (size_t)(8.0 * 1048576.0 + 0.75e3 * n * n);
}

size_t vf_memory_estimate_field(int n_harmonics, int symmetric, long points) {
  return vf_memory_estimate(n_harmonics, symmetric) + (size_t)(points > 0 ? points : 0) * 320u;
}

int vf_memory_check(int n_harmonics, int symmetric, char *err, size_t err_size) {
  char what[64];
  snprintf(what, sizeof what, "N=%d (%s subspace)", n_harmonics,
           symmetric ? "symmetric" : "general");
  return vf_memory_check_bytes(vf_memory_estimate(n_harmonics, symmetric), what,
                               "lower N (resample, set nmax) or raise the limit", err, err_size);
}

int vf_memory_check_bytes(size_t need_bytes, const char *what, const char *remedy, char *err,
                          size_t err_size) {
  struct rlimit rl;
  if (getrlimit(RLIMIT_AS, &rl) != 0 || rl.rlim_cur == RLIM_INFINITY) return VF_OK;
  FILE *f = fopen("/proc/self/statm", "r");
  if (!f) return VF_OK;
  unsigned long pages = 0;
  const int got = fscanf(f, "%lu", &pages);
  fclose(f);
  if (got != 1) return VF_OK;
  const double page = (double)sysconf(_SC_PAGESIZE);
  const double used = (double)pages * (page > 0.0 ? page : 4096.0);
  const double need = (double)need_bytes;
  const double limit = (double)rl.rlim_cur;
  if (used + need <= limit) return VF_OK;
  if (err && err_size)
    snprintf(err, err_size,
             "%s needs about %.0f MB and the address-space limit (ulimit -v) of %.0f MB has %.0f "
             "MB left: %s",
             what ? what : "the computation", need / 1048576.0, limit / 1048576.0,
             limit > used ? (limit - used) / 1048576.0 : 0.0, remedy ? remedy : "raise the limit");
  return VF_ENOMEM;
}
