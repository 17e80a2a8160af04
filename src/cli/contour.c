/* vesiflow workbench: `load contour FILE`, a meridian given as points (contour.h). */
#include "diagnostics.h"
#include "physics.h"
#include "physics_commands.h"
#include "scene.h"
#include "session.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define CONTOUR_MAX_POINTS 20000

/* Split a line at blanks, tabs and commas into at most `cap` fields. */
static int split_fields(char *line, char **field, int cap) {
  int n = 0;
  char *p = line;
  while (*p && n < cap) {
    while (*p == ' ' || *p == '\t' || *p == ',' || *p == '\r' || *p == '\n') ++p;
    if (!*p) break;
    field[n++] = p;
    while (*p && *p != ' ' && *p != '\t' && *p != ',' && *p != '\r' && *p != '\n') ++p;
    if (*p) *p++ = 0;
  }
  return n;
}

static int is_number(const char *w, double *x) {
  char *end;
  errno = 0;
  *x = strtod(w, &end);
  return end != w && *end == 0;
}

/* The points: lines of numbers, `#` comments and blank lines skipped; a first line of
 * words is a header, whose columns named rho and z are the ones taken (else the first
 * two columns). */
static int read_points(vf_session *s, const char *path, double **rho_out, double **z_out,
                       int *m_out, int **line_out) {
  FILE *f = fopen(path, "r");
  if (!f) return cli_error(s, "%s: %s", path, strerror(errno));
  double *rho = malloc(CONTOUR_MAX_POINTS * sizeof *rho),
         *z = malloc(CONTOUR_MAX_POINTS * sizeof *z);
  int *lines = malloc(CONTOUR_MAX_POINTS * sizeof *lines);
  if (!rho || !z || !lines) {
    fclose(f);
    free(rho);
    free(z);
    free(lines);
    return cli_error(s, "out of memory");
  }
  char buf[4096];
  int m = 0, lineno = 0, cr = 0, cz = 1, seen_data = 0, r = CMD_OK;
  while (fgets(buf, sizeof buf, f)) {
    ++lineno;
    if (!strchr(buf, '\n') && !feof(f)) {
      r = cli_error(s, "%s:%d: line longer than %d characters", path, lineno, (int)sizeof buf - 2);
      break;
    }
    char *hash = strchr(buf, '#');
    if (hash) *hash = 0;
    char *field[64];
    const int nf = split_fields(buf, field, 64);
    if (nf == 0) continue;
    double x;
    if (!seen_data && !is_number(field[0], &x)) { /* a header */
      int fr = -1, fz = -1;
      for (int k = 0; k < nf; ++k) {
        if (!strcmp(field[k], "rho")) fr = k;
        if (!strcmp(field[k], "z")) fz = k;
      }
      if (fr < 0 || fz < 0) {
        r = cli_error(s, "%s:%d: a header needs the columns rho and z", path, lineno);
        break;
      }
      cr = fr;
      cz = fz;
      seen_data = 1;
      continue;
    }
    seen_data = 1;
    const int need = (cr > cz ? cr : cz) + 1;
    if (nf < need) {
      r = cli_error(s, "%s:%d: expected %d columns (rho in column %d, z in column %d), found %d",
                    path, lineno, need, cr + 1, cz + 1, nf);
      break;
    }
    double pr, pz;
    if (!is_number(field[cr], &pr) || !is_number(field[cz], &pz)) {
      r = cli_error(s, "%s:%d: '%.40s' is not a number", path, lineno,
                    is_number(field[cr], &pr) ? field[cz] : field[cr]);
      break;
    }
    if (!isfinite(pr) || !isfinite(pz)) {
      r = cli_error(s, "%s:%d: the point (%g, %g) is not finite", path, lineno, pr, pz);
      break;
    }
    if (pr < 0.0) {
      r = cli_error(s, "%s:%d: rho = %g < 0: the meridian lies in the half-plane rho >= 0", path,
                    lineno, pr);
      break;
    }
    if (m == CONTOUR_MAX_POINTS) {
      r = cli_error(s, "%s:%d: more than %d points", path, lineno, CONTOUR_MAX_POINTS);
      break;
    }
    rho[m] = pr;
    z[m] = pz;
    lines[m++] = lineno;
  }
  if (r == CMD_OK && ferror(f)) r = cli_error(s, "%s: %s", path, strerror(errno));
  fclose(f);
  if (r == CMD_OK && m < 8)
    r = cli_error(s, "%s: %d points: a contour needs at least 8 (from pole to pole)", path, m);
  if (r != CMD_OK) {
    free(rho);
    free(z);
    free(lines);
    return r;
  }
  *rho_out = rho;
  *z_out = z;
  *m_out = m;
  *line_out = lines;
  return CMD_OK;
}

int contour_load(vf_session *s, vf_scene *scene, const char *path) {
  double *rho = NULL, *z = NULL;
  int m = 0, *lines = NULL;
  int r = read_points(s, path, &rho, &z, &m, &lines);
  if (r != CMD_OK) return r;
  vf_shape shape;
  vf_contour_info info;
  int bad;
  const int st = vf_contour_fit(rho, z, m, &shape, &info, &bad);
  if (st == VF_EINVAL && bad >= 0) {
    const int a = info.reversed ? m - 2 - bad : bad, b = info.reversed ? m - 1 - bad : bad + 1;
    r = cli_error(s, "%s:%d: the contour crosses itself (the segment from line %d to line %d)",
                  path, lines[a < b ? a : b], lines[a < b ? a : b], lines[a < b ? b : a]);
  } else if (st == VF_EINVAL) {
    double rmax = 0.0;
    for (int k = 0; k < m; ++k) rmax = fmax(rmax, rho[k]);
    r = cli_error(s,
                  "%s: the contour does not close at the axis: its ends are at rho = %g and %g, "
                  "the largest radius %g (give the points from pole to pole)",
                  path, rho[0], rho[m - 1], rmax);
  } else if (st) {
    r = cli_numeric(s, st, "%s: no Fourier meridian fits the %d points", path, m);
  }
  if (r == CMD_OK) {
    vf_scene next = *scene;
    r = scene_new_shape(s, &next, &shape, "contour");
    if (r == CMD_OK) {
      *scene = next;
      char b1[32], b2[32], err[64];
      if (isfinite(info.e_error))
        snprintf(err, sizeof err, "error %.1e, from the neighbouring N", info.e_error);
      else
        snprintf(err, sizeof err, "no error estimate: too few points for a second N");
      fprintf(s->out,
              "load contour: %d points%s, N=%d (%s), rms distance %.2g a from the fitted "
              "meridian; scaled to a = 1 (a = %s in the file's units); e = %s (%s)\n",
              m, info.reversed ? " (bottom pole first: taken in reverse)" : "", info.n_harmonics,
              info.symmetric ? "up-down symmetric within the fit" : "general shape", info.residual,
              fmt_num(scene->digits, info.scale, b1), fmt_num(scene->digits, info.e, b2), err);
    }
  }
  free(rho);
  free(z);
  free(lines);
  return r;
}
