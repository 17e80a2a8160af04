/* vesiflow: what the library needs of the machine's memory limits.
 *
 * The BLAS library (OpenBLAS) takes a work buffer of about 128 MB of address space for
 * each thread that calls it at once (the Stokes core splits its products over the
 * OpenMP threads) and, when the address-space limit (RLIMIT_AS, `ulimit -v`)
 * leaves no room for it, retries without end: a program under such a limit would hang
 * at its first computation instead of failing.  vf_memory_prepare makes the first
 * product itself: under a limit, first in a child process of the same address space
 * (fork), given 3 s, and only when the child's product returns, in the caller, so
 * that the buffer is held from then on; every later allocation that cannot be met is an
 * ordinary VF_ENOMEM of the function that needed it.  Call it once at the start of a
 * program, before threads, with OpenBLAS started on one thread (OPENBLAS_NUM_THREADS=1
 * in the environment before the program starts: its own threads take buffers too, at
 * load, and may spin on them where the caller cannot stop them).  A limit enforced by the system's
 * memory accounting (a container's cgroup) is not seen here: the system kills a process that passes
 * it. */
#ifndef VESIFLOW_MEMORY_H
#define VESIFLOW_MEMORY_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* VF_OK, or VF_ENOMEM with the limit and what it must be raised to in err. */
int vf_memory_prepare(char *err, size_t err_size);

/* The peak memory of the computations on a shape of N harmonics (the velocity, its
 * Jacobian, a step of the implicit integrator), in bytes: a model of the
 * measured peaks (docs/validation.md, Faults), 32 MB + c N^2 with c = 2.0 kB in the
 * symmetric subspace and 2.8 kB in the general space, above each measured peak from
 * N = 150 to 400. */
size_t vf_memory_estimate(int n_harmonics, int symmetric);

/* The peak of a spectrum (spectrum.h) on N harmonics: the velocity's estimate and the
 * eigenproblem's dense matrices, 0.9 kB N^2 more (docs/validation.md, Faults).  A fold's
 * solve (fold.h), a branch (continuation.h) and a pulling path (pulling.h) peak below the
 * velocity's estimate of their largest N. */
size_t vf_memory_estimate_spectrum(int n_harmonics, int symmetric);

/* The peak of the bending-energy equilibrium (equilibrium.h) on N harmonics above what
 * the program maps before it, which needs no Stokes operator: 8 MB + 0.75 kB N^2. */
size_t vf_memory_estimate_equilibrium(int n_harmonics);

/* The peak of the flow field (field.h) of a shape of N harmonics at `points` points,
 * tabulated: the velocity's estimate and 320 bytes a point (its coordinates, velocity
 * and stream function, and the table's text). */
size_t vf_memory_estimate_field(int n_harmonics, int symmetric, long points);

/* Whether that estimate fits under the address-space limit beside what the process
 * already maps (/proc/self/statm): VF_OK (also without a limit, or where the mapping
 * cannot be read), or VF_ENOMEM with the estimate, the limit and its use in err, so that
 * a command is refused before it starts rather than failing part way. */
int vf_memory_check(int n_harmonics, int symmetric, char *err, size_t err_size);

/* The same for any estimate: `need` bytes for `what` (e.g. "N=300 (symmetric subspace)",
 * named first in the message), with `remedy` (e.g. "lower N") closing it. */
int vf_memory_check_bytes(size_t need, const char *what, const char *remedy, char *err,
                          size_t err_size);

#ifdef __cplusplus
}
#endif
#endif
