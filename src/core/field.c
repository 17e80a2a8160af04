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
  if (!st) st = vf_quadrature_create(&quad, &grid);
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
    st = vf_single_layer_matrix(&quad, &grid, shape, &geo, A);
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

int vf_field_create(vf_field *field, const vf_velocity_workspace *ws,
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

int vf_field_velocity(const vf_field *field, const double *rho, const double *z, int m,
                      const vf_field_options *options, double *u_rho, double *u_z,
                      vf_field_info *info) {
  if (!field || !field->q_sin || m < 0) return VF_EINVAL;
  if (m > 0 && (!rho || !z || !u_rho || !u_z)) return VF_EINVAL;
  vf_field_options opt;
  vf_field_options_default(&opt);
  if (options) opt = *options;
  if (!(opt.tolerance > 0.0 && opt.tolerance < 1.0) || !(opt.snap_distance >= 0.0) ||
      !isfinite(opt.snap_distance) || opt.max_depth < 0 || opt.max_depth > 60)
    return VF_EINVAL;
  for (int k = 0; k < m; ++k)
    if (!isfinite(rho[k]) || !isfinite(z[k])) return VF_EINVAL;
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
            double dist, hl;
            panel_measure(q, pr, pz, pwl, x, y, &dist, &hl);
            const int depth = job.depth + 1;
            if (depth > inf.max_depth) inf.max_depth = depth;
            if (dist >= c_acc * hl || depth >= opt.max_depth) {
              if (dist < c_acc * hl) limited = 1;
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
