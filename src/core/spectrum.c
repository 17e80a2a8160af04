/* vesiflow: spectra of normal perturbations at stationary states (see spectrum.h). */
#include "vesiflow/spectrum.h"
#include "gsl_guard_impl.h"
#include "vesiflow/grid.h"
#include "vesiflow/status.h"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_eigen.h>
#include <gsl/gsl_linalg.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void vf_spectrum_options_default(vf_spectrum_options *o) {
  memset(o, 0, sizeof *o);
  o->parity = -1;
  o->fd_step = 1e-5;
  o->gauge_rate = 1.0;
}

/* Work shared by the spectrum and the mode profiles: eigen-decomposition of
 * Q^T J Q and, for each eigenvector, its coefficient perturbation Q u. */
typedef struct spec_work {
  int n, nw;
  gsl_vector_complex *eval;
  gsl_matrix_complex *evec;
  gsl_matrix *q; /* n x n, columns 2..n-1 span W */
} spec_work;

static void spec_free(spec_work *w) {
  if (w->eval) gsl_vector_complex_free(w->eval);
  if (w->evec) gsl_matrix_complex_free(w->evec);
  if (w->q) gsl_matrix_free(w->q);
}

static int spec_decompose(vf_velocity_fn velocity, void *vctx, const vf_shape *shape, double rate,
                          const vf_spectrum_options *o, spec_work *w) {
  memset(w, 0, sizeof *w);
  const int n = vf_dynamics_unknowns(shape);
  if (n < 4) return VF_EINVAL;
  const int nw = n - 2;
  w->n = n;
  w->nw = nw;
  double *jac = malloc(((size_t)n * n + 2 * (size_t)n) * sizeof *jac);
  if (!jac) return VF_ENOMEM;
  double *gA = jac + (size_t)n * n, *gV = gA + n;
  int st = VF_OK;
  if (o->jacobian_matrix)
    memcpy(jac, o->jacobian_matrix, (size_t)n * n * sizeof *jac);
  else
    st = o->jacobian ? o->jacobian(vctx, shape, rate, o->fd_step, NULL, jac)
                     : vf_dynamics_jacobian(velocity, vctx, shape, rate, o->fd_step, NULL, jac);
  if (!st) st = vf_dynamics_invariants(shape, 0, NULL, NULL, NULL, gA, gV, NULL);
  gsl_matrix *g = NULL, *b = NULL, *tmp = NULL;
  gsl_vector *tau = NULL;
  gsl_eigen_nonsymmv_workspace *ew = NULL;
  if (st) goto done;
  /* Orthonormal basis of the complement of span{grad A, grad V} (Householder QR). */
  g = gsl_matrix_alloc((size_t)n, 2);
  tau = gsl_vector_alloc(2);
  w->q = gsl_matrix_alloc((size_t)n, (size_t)n);
  gsl_matrix *r = gsl_matrix_alloc((size_t)n, 2);
  if (!g || !tau || !w->q || !r) {
    if (r) gsl_matrix_free(r);
    st = VF_ENOMEM;
    goto done;
  }
  for (int i = 0; i < n; ++i) {
    gsl_matrix_set(g, (size_t)i, 0, gA[i]);
    gsl_matrix_set(g, (size_t)i, 1, gV[i]);
  }
  if (gsl_linalg_QR_decomp(g, tau) || gsl_linalg_QR_unpack(g, tau, w->q, r)) st = VF_ESINGULAR;
  gsl_matrix_free(r);
  if (st) goto done;
  /* B = Q_W^T J Q_W */
  gsl_matrix_view J = gsl_matrix_view_array(jac, (size_t)n, (size_t)n);
  gsl_matrix_view QW = gsl_matrix_submatrix(w->q, 0, 2, (size_t)n, (size_t)nw);
  tmp = gsl_matrix_alloc((size_t)n, (size_t)nw);
  b = gsl_matrix_alloc((size_t)nw, (size_t)nw);
  w->eval = gsl_vector_complex_alloc((size_t)nw);
  w->evec = gsl_matrix_complex_alloc((size_t)nw, (size_t)nw);
  ew = gsl_eigen_nonsymmv_alloc((size_t)nw);
  if (!tmp || !b || !w->eval || !w->evec || !ew) {
    st = VF_ENOMEM;
    goto done;
  }
  gsl_blas_dgemm(CblasNoTrans, CblasNoTrans, 1.0, &J.matrix, &QW.matrix, 0.0, tmp);
  gsl_blas_dgemm(CblasTrans, CblasNoTrans, 1.0, &QW.matrix, tmp, 0.0, b);
  /* the QR iteration of the eigensolver gets finite numbers only */
  if (!vf__matrix_finite(b))
    st = VF_ENONFINITE;
  else if (gsl_eigen_nonsymmv(b, w->eval, w->evec, ew))
    st = VF_ENOCONV;
done:
  if (g) gsl_matrix_free(g);
  if (tau) gsl_vector_free(tau);
  if (tmp) gsl_matrix_free(tmp);
  if (b) gsl_matrix_free(b);
  if (ew) gsl_eigen_nonsymmv_free(ew);
  free(jac);
  if (st) spec_free(w);
  return st;
}

/* Real and imaginary parts of the coefficient perturbation Q_W u_k. */
static void mode_coefficients(const spec_work *w, int k, double *re, double *im) {
  for (int i = 0; i < w->n; ++i) {
    double a = 0.0, b = 0.0;
    for (int j = 0; j < w->nw; ++j) {
      const gsl_complex u = gsl_matrix_complex_get(w->evec, (size_t)j, (size_t)k);
      const double q = gsl_matrix_get(w->q, (size_t)i, (size_t)(j + 2));
      a += q * GSL_REAL(u);
      b += q * GSL_IMAG(u);
    }
    re[i] = a;
    im[i] = b;
  }
}

/* Share of the even harmonics (asymmetric under z -> -z) in a coefficient vector. */
static double even_share(const vf_shape *s, const double *re, const double *im) {
  if (s->symmetric) return 0.0;
  const int N = s->n_harmonics;
  double even = 0.0, all = 0.0;
  for (int k = 0; k < 2 * N + 1; ++k) {
    const int j = k < N ? k + 1 : k - N; /* P_1..P_N then Z_0..Z_N */
    const double e2 = re[k] * re[k] + im[k] * im[k];
    all += e2;
    if (j % 2 == 0) even += e2;
  }
  return all > 0.0 ? even / all : 0.0;
}

static int cmp_modes(const void *a, const void *b) {
  const vf_mode *x = a, *y = b;
  return (x->re < y->re) - (x->re > y->re);
}

/* The node fields of all modes at once (BLAS): the coefficient perturbations C = Q_W U
 * (real and imaginary parts, n x nw) and their normal and tangential node
 * displacements B C (nodes x nw), with B the displacement basis of the unknowns; one
 * block. */
typedef struct mode_fields {
  int nodes;
  double *buf;
  double *nb, *tb;   /* nodes x n: normal and tangential displacement basis */
  double *er, *ei;   /* nw x nw: the eigenvectors, real and imaginary parts */
  double *cr, *ci;   /* n x nw: their coefficient perturbations */
  double *nre, *nim; /* nodes x nw: normal displacements */
  double *tre, *tim; /* nodes x nw: tangential displacements */
  double *dS, *nz;   /* nodes: surface weights, the normal's z part (n . e_z) */
  double *re, *im;   /* n: one mode's coefficient perturbation */
} mode_fields;

static int mode_fields_alloc(const spec_work *w, const vf_shape *shape, mode_fields *f) {
  /* 4N nodes, at most VF_MAX_NODES: more than 2N still integrate the products of two
   * displacement fields of harmonics up to N exactly */
  int nodes = 4 * shape->n_harmonics < 64 ? 64 : 4 * shape->n_harmonics;
  if (nodes > VF_MAX_NODES) nodes = VF_MAX_NODES;
  const int n = w->n, nw = w->nw;
  const size_t nb_size = (size_t)nodes * n, c_size = (size_t)n * nw, d_size = (size_t)nodes * nw;
  double *buf = malloc((2 * nb_size + 2 * (size_t)nw * nw + 2 * c_size + 4 * d_size +
                        2 * (size_t)nodes + 2 * (size_t)n) *
                       sizeof *buf);
  f->nodes = nodes;
  f->buf = buf;
  if (!buf) return VF_ENOMEM;
  f->nb = buf;
  f->tb = f->nb + nb_size;
  f->er = f->tb + nb_size;
  f->ei = f->er + (size_t)nw * nw;
  f->cr = f->ei + (size_t)nw * nw;
  f->ci = f->cr + c_size;
  f->nre = f->ci + c_size;
  f->nim = f->nre + d_size;
  f->tre = f->nim + d_size;
  f->tim = f->tre + d_size;
  f->dS = f->tim + d_size;
  f->nz = f->dS + nodes;
  f->re = f->nz + nodes;
  f->im = f->re + n;
  return VF_OK;
}

static int mode_displacements(const vf_shape *shape, const spec_work *w, const mode_fields *f) {
  const int n = w->n, nw = w->nw, nodes = f->nodes;
  int st = vf_dynamics_displacement_basis(shape, nodes, NULL, f->nb, f->tb, f->dS, f->nz);
  if (st) return st;
  for (int j = 0; j < nw; ++j)
    for (int k = 0; k < nw; ++k) {
      const gsl_complex u = gsl_matrix_complex_get(w->evec, (size_t)j, (size_t)k);
      f->er[(size_t)j * nw + k] = GSL_REAL(u);
      f->ei[(size_t)j * nw + k] = GSL_IMAG(u);
    }
  gsl_matrix_const_view QW = gsl_matrix_const_submatrix(w->q, 0, 2, (size_t)n, (size_t)nw);
  gsl_matrix_view ER = gsl_matrix_view_array(f->er, (size_t)nw, (size_t)nw),
                  EI = gsl_matrix_view_array(f->ei, (size_t)nw, (size_t)nw),
                  CR = gsl_matrix_view_array(f->cr, (size_t)n, (size_t)nw),
                  CI = gsl_matrix_view_array(f->ci, (size_t)n, (size_t)nw),
                  NB = gsl_matrix_view_array(f->nb, (size_t)nodes, (size_t)n),
                  TB = gsl_matrix_view_array(f->tb, (size_t)nodes, (size_t)n);
  gsl_blas_dgemm(CblasNoTrans, CblasNoTrans, 1.0, &QW.matrix, &ER.matrix, 0.0, &CR.matrix);
  gsl_blas_dgemm(CblasNoTrans, CblasNoTrans, 1.0, &QW.matrix, &EI.matrix, 0.0, &CI.matrix);
  double *dest[4] = {f->nre, f->nim, f->tre, f->tim};
  const gsl_matrix *basis[4] = {&NB.matrix, &NB.matrix, &TB.matrix, &TB.matrix};
  const gsl_matrix *coef[4] = {&CR.matrix, &CI.matrix, &CR.matrix, &CI.matrix};
  for (int q = 0; q < 4; ++q) {
    gsl_matrix_view D = gsl_matrix_view_array(dest[q], (size_t)nodes, (size_t)nw);
    gsl_blas_dgemm(CblasNoTrans, CblasNoTrans, 1.0, basis[q], coef[q], 0.0, &D.matrix);
  }
  return VF_OK;
}

/* Mode k into res, unless it is a gauge mode (counted as removed; mostly tangential,
 * or at -gamma and not mostly normal) or of the other parity than asked for. */
static void classify_mode(const vf_shape *shape, const vf_spectrum_options *o, const spec_work *w,
                          const mode_fields *f, int k, vf_spectrum *res) {
  const int n = w->n, nw = w->nw;
  const double *nre = f->nre, *nim = f->nim, *tre = f->tre, *tim = f->tim, *dS = f->dS;
  const double *nz = f->nz;
  double *re = f->re, *im = f->im;
  const gsl_complex lam = gsl_vector_complex_get(w->eval, (size_t)k);
  for (int i = 0; i < n; ++i) {
    re[i] = f->cr[(size_t)i * nw + k];
    im[i] = f->ci[(size_t)i * nw + k];
  }
  double nn = 0.0, tt = 0.0, cz_re = 0.0, cz_im = 0.0, zz = 0.0;
  for (int i = 0; i < f->nodes; ++i) {
    const size_t ik = (size_t)i * nw + k;
    nn += (nre[ik] * nre[ik] + nim[ik] * nim[ik]) * dS[i];
    tt += (tre[ik] * tre[ik] + tim[ik] * tim[ik]) * dS[i];
    cz_re += nre[ik] * nz[i] * dS[i];
    cz_im += nim[ik] * nz[i] * dS[i];
    zz += nz[i] * nz[i] * dS[i];
  }
  const double frac = sqrt(nn / (nn + tt));
  const double g = o->gauge_rate;
  const int at_gauge = g > 0.0 && hypot(GSL_REAL(lam) + g, GSL_IMAG(lam)) < 1e-3 * fmax(1.0, g);
  if (!(frac > 1e-6) || (at_gauge && frac < 0.05)) {
    res->gauge_modes_removed++;
    return;
  }
  vf_mode m;
  m.re = GSL_REAL(lam);
  m.im = GSL_IMAG(lam);
  m.normal_fraction = frac;
  m.gauge_shift = 0.0;
  m.parity = even_share(shape, re, im) > 0.5 ? VF_PARITY_ASYM : VF_PARITY_SYM;
  const double corr = sqrt((cz_re * cz_re + cz_im * cz_im) / (nn * zz));
  m.kind = corr > 0.999 ? VF_MODE_TRANSLATION : VF_MODE_SHAPE;
  if (o->parity >= 0 && (int)m.parity != o->parity) return;
  if (res->count < VF_SPECTRUM_MAX) res->modes[res->count++] = m;
}

/* The modes of res that the spectrum in the other gauge (o->compare_ctx at
 * o->compare_gauge_rate) has too: the others depend on the gauge and are removed. */
static int keep_gauge_invariant(vf_velocity_fn velocity, const vf_shape *shape, double rate,
                                const vf_spectrum_options *o, vf_spectrum *res) {
  vf_spectrum *other = malloc(sizeof *other);
  vf_spectrum_options o2 = *o;
  o2.compare_ctx = NULL;
  o2.jacobian_matrix = NULL; /* the other gauge has its own */
  o2.gauge_rate = o->compare_gauge_rate;
  int st;
  if (!other)
    st = VF_ENOMEM;
  else
    st = vf_spectrum_compute(velocity, o->compare_ctx, shape, rate, &o2, other);
  if (!st) {
    int kept = 0;
    for (int k = 0; k < res->count; ++k) {
      vf_mode m = res->modes[k];
      double best = INFINITY;
      for (int q = 0; q < other->count; ++q)
        best = fmin(best, hypot(m.re - other->modes[q].re, m.im - other->modes[q].im));
      const double scale = fmax(1.0, hypot(m.re, m.im));
      /* near-marginal modes (|lambda| below a tenth of the gauge rate, far from the
       * spurious cluster at -gamma) decide stability: for them a larger shift is the
       * discretisation error of an under-resolved state, not a gauge mode */
      const int marginal = hypot(m.re, m.im) < 0.1 * fmin(o->gauge_rate, o->compare_gauge_rate);
      if (best <= 1e-6 * scale || (marginal && best <= 1e-2 && m.normal_fraction >= 0.2)) {
        m.gauge_shift = best;
        res->modes[kept++] = m;
      } else {
        res->gauge_modes_removed++;
      }
    }
    res->count = kept;
  }
  free(other);
  return st;
}

int vf_spectrum_compute(vf_velocity_fn velocity, void *vctx, const vf_shape *shape, double rate,
                        const vf_spectrum_options *o, vf_spectrum *out) {
  if (!velocity || !shape || !o || !out || !isfinite(rate)) return VF_EINVAL;
  if (o->parity == VF_PARITY_ASYM && shape->symmetric) return VF_EINVAL;
  spec_work w;
  int st = spec_decompose(velocity, vctx, shape, rate, o, &w);
  if (st) return st;
  mode_fields f;
  st = mode_fields_alloc(&w, shape, &f);
  vf_spectrum *res = malloc(sizeof *res);
  if (st || !res) {
    free(f.buf);
    free(res);
    spec_free(&w);
    return VF_ENOMEM;
  }
  memset(res, 0, sizeof *res);
  st = mode_displacements(shape, &w, &f);
  for (int k = 0; k < w.nw && !st; ++k) classify_mode(shape, o, &w, &f, k, res);
  spec_free(&w);
  if (!st && o->compare_ctx) st = keep_gauge_invariant(velocity, shape, rate, o, res);
  if (!st) {
    qsort(res->modes, (size_t)res->count, sizeof *res->modes, cmp_modes);
    *out = *res;
  }
  free(res);
  free(f.buf);
  return st;
}

int vf_spectrum_mode_profile(vf_velocity_fn velocity, void *vctx, const vf_shape *shape,
                             double rate, const vf_spectrum_options *o, int k, int n_points,
                             double *tau, double *normal) {
  if (!velocity || !shape || !o || !tau || !normal || k < 0) return VF_EINVAL;
  vf_spectrum *sp = malloc(sizeof *sp);
  if (!sp) return VF_ENOMEM;
  int st = vf_spectrum_compute(velocity, vctx, shape, rate, o, sp);
  if (!st && k >= sp->count) st = VF_EINVAL;
  vf_mode target;
  if (!st) target = sp->modes[k];
  free(sp);
  if (st) return st;
  spec_work w;
  st = spec_decompose(velocity, vctx, shape, rate, o, &w);
  if (st) return st;
  /* the eigenvector whose eigenvalue matches the k-th kept mode */
  int best = -1;
  double dist = INFINITY;
  for (int j = 0; j < w.nw; ++j) {
    const gsl_complex lam = gsl_vector_complex_get(w.eval, (size_t)j);
    const double d = hypot(GSL_REAL(lam) - target.re, GSL_IMAG(lam) - target.im);
    if (d < dist) dist = d, best = j;
  }
  double *re = malloc(2 * (size_t)w.n * sizeof *re);
  if (!re) {
    spec_free(&w);
    return VF_ENOMEM;
  }
  mode_coefficients(&w, best, re, re + w.n);
  st = vf_dynamics_displacement(shape, re, n_points, tau, normal, NULL, NULL, NULL);
  if (!st) {
    /* normalise: max |n.dR| = 1 with a positive value at the largest excursion */
    double m = 0.0;
    for (int i = 0; i < n_points; ++i)
      if (fabs(normal[i]) > fabs(m)) m = normal[i];
    if (m != 0.0)
      for (int i = 0; i < n_points; ++i) normal[i] /= m;
  }
  free(re);
  spec_free(&w);
  return st;
}
