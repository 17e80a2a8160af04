/* e(v) on the three branches as a tab-separated table for scripts/plot-equilibria.gp:
 * branch, v, e, sigma, p, L, R, Rmax, L/R, N, residual.  Each branch is followed by
 * continuation; a branch stops where it ends (or where the solver fails, said in a
 * comment line).  Stomatocytes are accepted with a residual limit of 1e-4. */
#include "vesiflow/vesiflow.h"

#include <gsl/gsl_errno.h>
#include <stdio.h>
#include <stdlib.h>

static void branch(int b, double v0, double v1, double dv) {
  vf_equilibrium_options o;
  vf_equilibrium_options_default(&o);
  if (b == VF_BRANCH_STOMATOCYTE) o.residual_limit = 1e-4;
  vf_equilibrium prev;
  int have = 0;
  for (double v = v0; dv < 0 ? v >= v1 - 1e-12 : v <= v1 + 1e-12; v += dv) {
    vf_equilibrium r;
    int st = vf_equilibrium_solve(v, b, &o, have ? &prev : NULL, &r);
    if (st) {
      printf("# %s v=%g: %s\n", vf_equilibrium_branch_name(b), v, vf_status_string(st));
      break;
    }
    printf("%s\t%.6f\t%.12g\t%.10g\t%.10g\t%.8g\t%.8g\t%.8g\t%.8g\t%d\t%.2e\n",
           vf_equilibrium_branch_name(b), r.reduced_volume, r.e, r.tension, r.pressure,
           r.half_length, r.central_radius, r.max_radius, r.half_length / r.central_radius,
           r.n_harmonics, r.residual);
    fflush(stdout);
    prev = r;
    have = 1;
  }
}

/* table_equilibria [DV]: the step in v, 0.01 by default (scripts/plot-equilibria; its quick
 * mode takes a coarser one). */
int main(int argc, char **argv) {
  gsl_set_error_handler_off();
  double dv = 0.01;
  if (argc > 1) {
    char *end;
    dv = strtod(argv[1], &end);
    if (*end || !(dv > 0 && dv <= 0.1)) {
      fprintf(stderr, "table_equilibria: the step '%s' is not a number in (0, 0.1]\n", argv[1]);
      return 2;
    }
  }
  printf("branch\tv\te\tsigma\tp\tL\tR\tRmax\tL/R\tN\tresidual\n");
  branch(VF_BRANCH_PROLATE, 0.99, 0.15, -dv);
  branch(VF_BRANCH_OBLATE, 0.99, 0.50, -dv);
  branch(VF_BRANCH_STOMATOCYTE, 0.60, 0.70, dv);
  branch(VF_BRANCH_STOMATOCYTE, 0.59, 0.40, -dv);
  return 0;
}
