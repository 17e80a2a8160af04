/* vesiflow: the flow field off the membrane (field.h). */
#include "vesiflow/field.h"
#include "kernel_impl.h"
#include "vesiflow/geometry.h"
#include "vesiflow/grid.h"
#include "vesiflow/quadrature.h"
#include "vesiflow/status.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void vf_field_options_default(vf_field_options *options) {
  if (!options) return;
  options->tolerance = 1e-10;
  options->snap_distance = 1e-10;
  options->max_depth = 48;
}

void vf_field_free(vf_field *field) {
  if (!field) return;
  free(field->q_sin);
  free(field->rho_g);
  memset(field, 0, sizeof *field);
}

/* The curve and the density at one theta: P, Z and their first two theta
 * derivatives (any of d1, d2 may be NULL) and q = (q_rho, q_z) (may be NULL), by
 * the angle-addition recurrence for cos(k theta), sin(k theta) (its rounding
 * grows like k eps, far below the rule's tolerance for k <= VF_MAX_NODES). */
static void curve_at(const vf_field *fd, double theta, double r[2], double d1[2], double d2[2],
                     double q[2]) {
  const vf_shape *s = &fd->shape;
  const int N = s->n_harmonics, n = fd->n, kmax = N > n ? N : n;
  const double c1 = cos(theta), s1 = sin(theta);
  double c = 1.0, sn = 0.0;
  double P = 0.0, Z = s->z[0], Pt = 0.0, Zt = 0.0, Ptt = 0.0, Ztt = 0.0;
  double qr = 0.0, qz = q ? fd->q_cos[0] : 0.0;
  for (int k = 1; k <= kmax; ++k) {
    const double ck = c * c1 - sn * s1, sk = sn * c1 + c * s1;
    c = ck;
    sn = sk;
    if (k <= N && !(s->symmetric && k % 2 == 0)) {
      const double a = 2.0 * s->rho[k], b = 2.0 * s->z[k];
      P += a * sk;
      Z += b * ck;
      Pt += k * a * ck;
      Zt -= k * b * sk;
      Ptt -= (double)k * k * a * sk;
      Ztt -= (double)k * k * b * ck;
    }
    if (q && k <= n) {
      qr += fd->q_sin[k - 1] * sk;
      if (k < n) qz += fd->q_cos[k] * ck;
    }
  }
  r[0] = P;
  r[1] = Z;
  if (d1) {
    d1[0] = Pt;
    d1[1] = Zt;
  }
  if (d2) {
    d2[0] = Ptt;
    d2[1] = Ztt;
  }
  if (q) {
    q[0] = qr;
    q[1] = qz;
  }
}

/* The membrane velocity's interpolant at theta (v_rho odd, v_z even). */
static void membrane_velocity_at(const vf_field *fd, double theta, double v[2]) {
  const int n = fd->n;
  const double c1 = cos(theta), s1 = sin(theta);
  double c = 1.0, sn = 0.0, vr = 0.0, vz = fd->v_cos[0];
  for (int k = 1; k <= n; ++k) {
    const double ck = c * c1 - sn * s1, sk = sn * c1 + c * s1;
    c = ck;
    sn = sk;
    vr += fd->v_sin[k - 1] * sk;
    if (k < n) vz += fd->v_cos[k] * ck;
  }
  v[0] = vr;
  v[1] = vz;
}

int vf_field_from_density(vf_field *field, const vf_shape *shape, int n, const double *f,
                          const double *v_membrane, double rate) {
  if (!field || !shape || !f || !isfinite(rate) || n < 8) return VF_EINVAL;
  if (n > VF_MAX_NODES) return VF_ERANGE;
  if (shape->n_harmonics < 1 || shape->n_harmonics >= n || !vf_shape_is_finite(shape))
    return VF_EINVAL;
  for (int k = 0; k < 2 * n; ++k)
    if (!isfinite(f[k]) || (v_membrane && !isfinite(v_membrane[k]))) return VF_EINVAL;
  vf_grid grid;
  vf_geometry geo;
  vf_quadrature quad;
  int st = vf_geometry_grid_alloc(&grid, &geo, n);
  if (st) return st;
  st = vf_geometry_compute(shape, &grid, &geo);
  if (!st) st = vf_quadrature_alloc(&quad, &grid);
  if (st) {
    vf_geometry_free(&geo);
    vf_grid_free(&grid);
    return st;
  }
  vf_field fd;
  memset(&fd, 0, sizeof fd);
  fd.n = n;
  fd.shape = *shape;
  fd.rate = rate;
  fd.q = quad.q;
  fd.n_panels = quad.n_panels;
  fd.panel = quad.panel;
  const int P = quad.n_points;
  const size_t nn = (size_t)n * n;
  fd.q_sin = malloc((4 * (size_t)n + 2 * (size_t)fd.q) * sizeof(double));
  fd.rho_g = malloc(5 * (size_t)P * sizeof(double));
  double *work = malloc((4 * (size_t)n + (v_membrane ? 0 : 4 * nn)) * sizeof(double));
  if (!fd.q_sin || !fd.rho_g || !work) {
    st = VF_ENOMEM;
    goto done;
  }
  fd.q_cos = fd.q_sin + n;
  fd.v_sin = fd.q_cos + n;
  fd.v_cos = fd.v_sin + n;
  fd.gl_u = fd.v_cos + n;
  fd.gl_w = fd.gl_u + fd.q;
  memcpy(fd.gl_u, quad.u, (size_t)fd.q * sizeof(double));
  memcpy(fd.gl_w, quad.w, (size_t)fd.q * sizeof(double));
  fd.z_g = fd.rho_g + P;
  fd.wq_rho = fd.z_g + P;
  fd.wq_z = fd.wq_rho + P;
  fd.wlen = fd.wq_z + P;
  double *qn = work, *vn = work + 2 * n;
  if (v_membrane) {
    memcpy(vn, v_membrane, 2 * (size_t)n * sizeof *vn);
  } else {
    /* the membrane velocity by the membrane's own rule, v = v_ext + A f */
    double *A = work + 4 * n;
    st = vf_quadrature_single_layer(&quad, &grid, shape, &geo, A);
    if (st) goto done;
    for (int i = 0; i < 2 * n; ++i) {
      double s = 0.0;
      for (int j = 0; j < 2 * n; ++j) s += A[(size_t)i * 2 * n + j] * f[j];
      vn[i] = s;
    }
    for (int i = 0; i < n; ++i) {
      vn[i] += -0.5 * rate * geo.rho[i];
      vn[n + i] += rate * geo.z[i];
    }
  }
  for (int i = 0; i < n; ++i) {
    qn[i] = f[i] * geo.speed[i];
    qn[n + i] = f[n + i] * geo.speed[i];
  }
  double vmax = 1.0;
  for (int k = 0; k < n; ++k) {
    double a = 0.0, b = 0.0, c = 0.0, d = 0.0;
    for (int i = 0; i < n; ++i) {
      const double ws = quad.sin_coef[(size_t)k * n + i], wc = quad.cos_coef[(size_t)k * n + i];
      a += ws * qn[i];
      b += wc * qn[n + i];
      c += ws * vn[i];
      d += wc * vn[n + i];
    }
    fd.q_sin[k] = a;
    fd.q_cos[k] = b;
    fd.v_sin[k] = c;
    fd.v_cos[k] = d;
    vmax = fmax(vmax, hypot(vn[k], vn[n + k]));
  }
  fd.vscale = vmax;
  /* the global panels' points, shared by every target */
  const double pref = 1.0 / (8.0 * M_PI * M_PI);
  double zlo = INFINITY, zhi = -INFINITY, rhi = 0.0;
  for (int p = 0; p < P; ++p) {
    double r[2], d1[2], q[2];
    curve_at(&fd, quad.theta_g[p], r, d1, NULL, q);
    const double w = quad.weight_g[p];
    fd.rho_g[p] = r[0];
    fd.z_g[p] = r[1];
    fd.wq_rho[p] = pref * w * q[0];
    fd.wq_z[p] = pref * w * q[1];
    fd.wlen[p] = w * hypot(d1[0], d1[1]);
    zlo = fmin(zlo, r[1]);
    zhi = fmax(zhi, r[1]);
    rhi = fmax(rhi, r[0]);
  }
  fd.size = fmax(zhi - zlo, 2.0 * rhi);
  if (!isfinite(fd.size) || !(fd.size > 0.0)) st = VF_EBADSHAPE;
done:
  free(work);
  vf_quadrature_free(&quad);
  vf_geometry_free(&geo);
  vf_grid_free(&grid);
  if (st) {
    vf_field_free(&fd);
    return st;
  }
  *field = fd;
  return VF_OK;
}

int vf_field_alloc(vf_field *field, const vf_velocity_workspace *ws,
                   const vf_velocity_result *result, double rate) {
  if (!field || !ws || !result || !isfinite(rate)) return VF_EINVAL;
  const int n = ws->n;
  double *buf = malloc(4 * (size_t)n * sizeof *buf);
  if (!buf) return VF_ENOMEM;
  int st = vf_velocity_force_density(ws, result, buf);
  if (!st) {
    memcpy(buf + 2 * n, result->v_rho, (size_t)n * sizeof *buf);
    memcpy(buf + 3 * n, result->v_z, (size_t)n * sizeof *buf);
    st = vf_field_from_density(field, &ws->shape, n, buf, buf + 2 * n, rate);
  }
  free(buf);
  return st;
}

/* The closest point of the meridian to x = (rho, z): the nearest global point,
 * then Newton on D(theta) = |R - x|^2 / 2 (clamped to [0, pi]). */
static double closest_point(const vf_field *fd, double rho, double z, double *theta_out) {
  const int P = fd->q * fd->n_panels;
  double best = INFINITY;
  int pb = 0;
  for (int p = 0; p < P; ++p) {
    const double dr = fd->rho_g[p] - rho, dz = fd->z_g[p] - z, d2 = dr * dr + dz * dz;
    if (d2 < best) {
      best = d2;
      pb = p;
    }
  }
  const int panel = pb / fd->q;
  double theta = fd->panel * (panel + fd->gl_u[pb % fd->q]);
  for (int it = 0; it < 30; ++it) {
    double r[2], d1[2], d2[2];
    curve_at(fd, theta, r, d1, d2, NULL);
    const double ex = r[0] - rho, ez = r[1] - z;
    const double g = ex * d1[0] + ez * d1[1];
    const double h = d1[0] * d1[0] + d1[1] * d1[1] + ex * d2[0] + ez * d2[1];
    double step = h > 0.0 ? g / h : g / (d1[0] * d1[0] + d1[1] * d1[1]);
    double next = fmin(M_PI, fmax(0.0, theta - step));
    if (fabs(next - theta) < 1e-15) {
      theta = next;
      break;
    }
    theta = next;
  }
  double r[2];
  curve_at(fd, theta, r, NULL, NULL, NULL);
  const double d = hypot(r[0] - rho, r[1] - z);
  if (d * d <= best) {
    *theta_out = theta;
    return d;
  }
  *theta_out = fd->panel * (panel + fd->gl_u[pb % fd->q]);
  return sqrt(best);
}

typedef struct panel_job {
  double a, b;
  int depth;
} panel_job;

/* The minimum distance of x from a panel's q points and the panel's half arc length. */
static void panel_measure(int q, const double *rg, const double *zg, const double *wl, double rho,
                          double z, double *dist, double *half) {
  double d2 = INFINITY, len = 0.0;
  for (int j = 0; j < q; ++j) {
    const double dr = rg[j] - rho, dz = zg[j] - z;
    d2 = fmin(d2, dr * dr + dz * dz);
    len += wl[j];
  }
  *dist = sqrt(d2);
  *half = 0.5 * len;
}

static void panel_sum(int q, const double *rg, const double *zg, const double *wr, const double *wz,
                      double rho, double z, double u[2]) {
  for (int j = 0; j < q; ++j) {
    vf__ring_geom g;
    double S[4];
    vf__ring_geom_set(&g, rho, z, rg[j], zg[j]);
    vf__ring_stokeslet(&g, S);
    u[0] += S[0] * wr[j] + S[1] * wz[j];
    u[1] += S[2] * wr[j] + S[3] * wz[j];
  }
}

/* The options (the defaults for NULL) if they are valid and every point is finite. */
static int checked_options(const vf_field_options *options, const double *rho, const double *z,
                           int m, vf_field_options *opt) {
  vf_field_options_default(opt);
  if (options) *opt = *options;
  if (!(opt->tolerance > 0.0 && opt->tolerance < 1.0) || !(opt->snap_distance >= 0.0) ||
      !isfinite(opt->snap_distance) || opt->max_depth < 0 || opt->max_depth > 60)
    return VF_EINVAL;
  for (int k = 0; k < m; ++k)
    if (!isfinite(rho[k]) || !isfinite(z[k])) return VF_EINVAL;
  return VF_OK;
}

int vf_field_velocity(const vf_field *field, const double *rho, const double *z, int m,
                      const vf_field_options *options, double *u_rho, double *u_z,
                      vf_field_info *info) {
  if (!field || !field->q_sin || m < 0) return VF_EINVAL;
  if (m > 0 && (!rho || !z || !u_rho || !u_z)) return VF_EINVAL;
  vf_field_options opt;
  if (checked_options(options, rho, z, m, &opt)) return VF_EINVAL;
  vf_field_info inf = {0, 0, 0, 0, INFINITY};
  if (m == 0) {
    if (info) *info = inf;
    return VF_OK;
  }
  const int q = field->q, Q = 2 * q;
  /* Acceptance: a panel of half arc length l at distance >= c l from x has its
   * integrand's nearest singularity on the Bernstein ellipse of parameter
   * rho_c = c + sqrt(1 + c^2), where the q-point Gauss error is ~ rho_c^(-2q);
   * tolerance / 100 covers the constants and the gap between the panel's points
   * (the distance is measured at them). */
  const double rho_c = pow(opt.tolerance / 100.0, -1.0 / (2.0 * q));
  const double c_acc = 0.5 * (rho_c - 1.0 / rho_c);
  const double snap = opt.snap_distance * field->size;
  double *out = malloc(2 * (size_t)m * sizeof *out);
  panel_job *stack = malloc((size_t)(2 * opt.max_depth + 4) * sizeof *stack);
  double *pts = malloc(5 * (size_t)Q * sizeof *pts); /* rho, z, w q_rho, w q_z, w |R_theta| */
  if (!out || !stack || !pts) {
    free(out);
    free(stack);
    free(pts);
    return VF_ENOMEM;
  }
  const double pref = 1.0 / (8.0 * M_PI * M_PI);
  int st = VF_OK;
  for (int k = 0; k < m && !st; ++k) {
    const double sgn = rho[k] < 0.0 ? -1.0 : 1.0, x = fabs(rho[k]), y = z[k];
    double theta_c;
    const double d = closest_point(field, x, y, &theta_c);
    inf.min_distance = fmin(inf.min_distance, d);
    double u[2] = {0.0, 0.0};
    if (d <= snap) {
      membrane_velocity_at(field, theta_c, u);
      ++inf.snapped;
    } else {
      int limited = 0;
      for (int g = 0; g < field->n_panels; ++g) {
        const size_t o = (size_t)g * q;
        double dist, half;
        panel_measure(q, field->rho_g + o, field->z_g + o, field->wlen + o, x, y, &dist, &half);
        if (dist >= c_acc * half || opt.max_depth == 0) {
          panel_sum(q, field->rho_g + o, field->z_g + o, field->wq_rho + o, field->wq_z + o, x, y,
                    u);
          inf.kernel_evaluations += q;
          if (dist < c_acc * half) limited = 1;
          continue;
        }
        int top = 0;
        stack[top++] = (panel_job){field->panel * g, field->panel * (g + 1), 0};
        while (top > 0) {
          const panel_job job = stack[--top];
          const double mid = 0.5 * (job.a + job.b);
          for (int half_i = 0; half_i < 2; ++half_i) {
            const double a = half_i ? mid : job.a, b = half_i ? job.b : mid, h = b - a;
            double *pr = pts, *pz = pts + q, *pwr = pts + 2 * q, *pwz = pts + 3 * q,
                   *pwl = pts + 4 * q;
            for (int j = 0; j < q; ++j) {
              double r[2], d1[2], qq[2];
              curve_at(field, a + h * field->gl_u[j], r, d1, NULL, qq);
              const double w = h * field->gl_w[j];
              pr[j] = r[0];
              pz[j] = r[1];
              pwr[j] = pref * w * qq[0];
              pwz[j] = pref * w * qq[1];
              pwl[j] = w * hypot(d1[0], d1[1]);
            }
            double panel_dist, hl;
            panel_measure(q, pr, pz, pwl, x, y, &panel_dist, &hl);
            const int depth = job.depth + 1;
            if (depth > inf.max_depth) inf.max_depth = depth;
            if (panel_dist >= c_acc * hl || depth >= opt.max_depth) {
              if (panel_dist < c_acc * hl) limited = 1;
              panel_sum(q, pr, pz, pwr, pwz, x, y, u);
              inf.kernel_evaluations += q;
            } else {
              stack[top++] = (panel_job){a, b, depth};
            }
          }
        }
      }
      inf.depth_limited += limited;
    }
    if (d > snap) {
      u[0] += -0.5 * field->rate * x;
      u[1] += field->rate * y;
    }
    if (!isfinite(u[0]) || !isfinite(u[1])) st = VF_ENONFINITE;
    out[2 * k] = sgn * u[0];
    out[2 * k + 1] = u[1];
  }
  free(stack);
  free(pts);
  if (!st) {
    for (int k = 0; k < m; ++k) {
      u_rho[k] = out[2 * k];
      u_z[k] = out[2 * k + 1];
    }
    if (info) *info = inf;
  }
  free(out);
  return st;
}

/* The rho of the crossings of the line z = z0 with the meridian in (0, rmax),
 * ascending (at most `cap`): sign changes of Z - z0 on a uniform sampling of
 * theta, refined by bisection. */
static int line_crossings(const vf_field *fd, double z0, double rmax, double *out, int cap) {
  const int M = 4 * (fd->n > fd->shape.n_harmonics ? fd->n : fd->shape.n_harmonics);
  int c = 0;
  double r[2], tp = 0.0;
  curve_at(fd, 0.0, r, NULL, NULL, NULL);
  double fp = r[1] - z0;
  for (int k = 1; k <= M; ++k) {
    const double t = M_PI * k / M;
    curve_at(fd, t, r, NULL, NULL, NULL);
    const double fv = r[1] - z0;
    if ((fp < 0.0) != (fv < 0.0) && fp != 0.0) {
      double a = tp, b = t, fa = fp;
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (a + b);
        curve_at(fd, mid, r, NULL, NULL, NULL);
        if ((r[1] - z0 < 0.0) == (fa < 0.0)) {
          a = mid;
          fa = r[1] - z0;
        } else {
          b = mid;
        }
      }
      curve_at(fd, 0.5 * (a + b), r, NULL, NULL, NULL);
      if (r[0] > 0.0 && r[0] < rmax && c < cap) out[c++] = r[0];
    }
    tp = t;
    fp = fv;
  }
  for (int i = 1; i < c; ++i) /* insertion sort: a few crossings */
    for (int j = i; j > 0 && out[j] < out[j - 1]; --j) {
      const double t = out[j];
      out[j] = out[j - 1];
      out[j - 1] = t;
    }
  return c;
}

/* int_a^b u_z(s, z0) s ds by q-point Gauss-Legendre on [a, b]. */
static int line_panel(const vf_field *fd, double a, double b, double z0,
                      const vf_field_options *opt, double *work, double *value,
                      vf_field_info *inf) {
  const int q = fd->q;
  double *x = work, *y = x + q, *ur = y + q, *uz = ur + q;
  for (int j = 0; j < q; ++j) {
    x[j] = a + (b - a) * fd->gl_u[j];
    y[j] = z0;
  }
  vf_field_info pi;
  const int st = vf_field_velocity(fd, x, y, q, opt, ur, uz, &pi);
  if (st) return st;
  double s = 0.0;
  for (int j = 0; j < q; ++j) s += (b - a) * fd->gl_w[j] * uz[j] * x[j];
  *value = s;
  inf->kernel_evaluations += pi.kernel_evaluations;
  inf->max_depth = pi.max_depth > inf->max_depth ? pi.max_depth : inf->max_depth;
  inf->snapped += pi.snapped;
  inf->depth_limited += pi.depth_limited;
  inf->min_distance = fmin(inf->min_distance, pi.min_distance);
  return VF_OK;
}

int vf_field_stream_function(const vf_field *field, const double *rho, const double *z, int m,
                             const vf_field_options *options, double *psi, vf_field_info *info) {
  if (!field || !field->q_sin || m < 0) return VF_EINVAL;
  if (m > 0 && (!rho || !z || !psi)) return VF_EINVAL;
  vf_field_options opt;
  if (checked_options(options, rho, z, m, &opt)) return VF_EINVAL;
  vf_field_info inf = {0, 0, 0, 0, INFINITY};
  enum { CAP = 64, LINE_DEPTH = 30 };
  const int q = field->q;
  double *out = malloc(((size_t)m + 4 * (size_t)q) * sizeof *out);
  if (!out) return VF_ENOMEM;
  double *work = out + m;
  int st = VF_OK;
  for (int k = 0; k < m && !st; ++k) {
    const double x = fabs(rho[k]), y = z[k];
    double cut[CAP + 2];
    cut[0] = 0.0;
    const int c = line_crossings(field, y, x, cut + 1, CAP);
    cut[c + 1] = x;
    double total = 0.0;
    for (int p = 0; p <= c && !st; ++p) {
      /* adaptive bisection on [cut[p], cut[p+1]], depth first (stack of pieces) */
      struct {
        double a, b, whole;
        int depth;
      } stack[2 * LINE_DEPTH + 4];
      int top = 0;
      double whole;
      if (!(cut[p + 1] > cut[p])) continue;
      st = line_panel(field, cut[p], cut[p + 1], y, &opt, work, &whole, &inf);
      if (st) break;
      stack[top].a = cut[p];
      stack[top].b = cut[p + 1];
      stack[top].whole = whole;
      stack[top++].depth = 0;
      while (top > 0 && !st) {
        const double a = stack[top - 1].a, b = stack[top - 1].b, w = stack[top - 1].whole;
        const int depth = stack[--top].depth;
        const double mid = 0.5 * (a + b);
        double left, right;
        st = line_panel(field, a, mid, y, &opt, work, &left, &inf);
        if (!st) st = line_panel(field, mid, b, y, &opt, work, &right, &inf);
        if (st) break;
        const double scale = opt.tolerance * field->vscale * b * (b - a);
        if (fabs(left + right - w) <= scale || depth + 1 >= LINE_DEPTH) {
          if (fabs(left + right - w) > scale) inf.depth_limited++;
          total += left + right;
        } else {
          stack[top].a = a;
          stack[top].b = mid;
          stack[top].whole = left;
          stack[top++].depth = depth + 1;
          stack[top].a = mid;
          stack[top].b = b;
          stack[top].whole = right;
          stack[top++].depth = depth + 1;
        }
      }
    }
    if (!st && !isfinite(total)) st = VF_ENONFINITE;
    out[k] = total;
  }
  if (!st) {
    memcpy(psi, out, (size_t)m * sizeof *psi);
    if (info) *info = inf;
  }
  free(out);
  return st;
}
