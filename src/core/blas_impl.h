/* vesiflow core, internal: dense products shared over the OpenMP threads. */
#ifndef VESIFLOW_BLAS_IMPL_H
#define VESIFLOW_BLAS_IMPL_H

#include <gsl/gsl_cblas.h>
#ifdef _OPENMP
#include <omp.h>
#endif

/* C = alpha A B + beta C (row-major; A m x k, B k x cols, C m x cols) with the columns
 * shared over the OpenMP threads, each block a serial BLAS product: the BLAS itself is
 * kept serial (its threads would spin against OpenMP's, src/cli/main.c), and these
 * products (the single layer applied to the tension modes and to the Jacobian's
 * columns) are the largest of an evaluation.  Blocks of whole multiples of 8 columns. */
static inline void vf__gemm_columns(int m, int cols, int k, double alpha, const double *A, int lda,
                                    const double *B, int ldb, double beta, double *C, int ldc) {
#ifdef _OPENMP
  const long work = (long)m * cols * k;
#pragma omp parallel if (work > 4000000L && cols >= 16)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    const int blocks = (cols + 7) / 8;
    const int c0 = 8 * (int)((long)blocks * t / nt);
    int c1 = 8 * (int)((long)blocks * (t + 1) / nt);
    if (c1 > cols) c1 = cols;
    if (c1 > c0)
      cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, m, c1 - c0, k, alpha, A, lda, B + c0,
                  ldb, beta, C + c0, ldc);
  }
#else
  cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, m, cols, k, alpha, A, lda, B, ldb, beta, C,
              ldc);
#endif
}

#endif
