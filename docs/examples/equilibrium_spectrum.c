/* A first program with libvesiflow: the prolate equilibrium at reduced volume 0.9 and
 * the leading growth rates of its normal perturbations, at rest (strain rate 0).
 *
 * Build against an installed library:
 *   cc -std=c11 equilibrium_spectrum.c $(pkg-config --cflags --libs vesiflow) -lm
 *
 * Nothing here touches GSL's error handler: the library never aborts its caller, and
 * every failure comes back as a status (vesiflow/status.h). */
#include <stdio.h>
#include <stdlib.h>

#include <vesiflow/vesiflow.h>

int main(void) {
  /* 1. The least-bending-energy shape at v = 0.9 on the prolate branch (default
   * options: energy converged to 1e-10).  Lengths are in units of the
   * volume-equivalent radius a, energies in kappa, times in eta a^3 / kappa. */
  vf_equilibrium eq;
  int st = vf_equilibrium_solve(0.9, VF_BRANCH_PROLATE, NULL, NULL, &eq);
  if (st) {
    fprintf(stderr, "equilibrium: %s\n", vf_status_string(st));
    return 1;
  }
  printf("e = %.10g\n", eq.e); /* E / (8 pi kappa) */
  printf("N = %d\n", eq.n_harmonics);

  /* 2. The velocity provider: boundary integral for the membrane velocity.  A second
   * one with another gauge relaxation rate tells the physical modes (the same in
   * both) from those of the tangential gauge. */
  vf_flow flow, compare;
  vf_flow_alloc(&flow, 0);
  vf_flow_alloc(&compare, 0);
  compare.gauge_rate = 2.5;
  compare.gauge_partner = &flow; /* it reuses the flow's Jacobian at the same shape */

  vf_spectrum_options o;
  vf_spectrum_options_default(&o);
  o.jacobian = vf_flow_jacobian;
  o.parity = -1; /* symmetric and antisymmetric modes */
  o.gauge_rate = flow.gauge_rate;
  o.compare_ctx = &compare;
  o.compare_gauge_rate = compare.gauge_rate;

  /* the antisymmetric modes live in the general space, not the odd-harmonic one */
  vf_shape shape = eq.shape;
  shape.symmetric = 0;

  /* 3. The spectrum (a large struct: on the heap) */
  vf_spectrum *sp = malloc(sizeof *sp);
  if (!sp) return 1;
  st = vf_spectrum_compute(vf_flow_velocity, &flow, &shape, 0.0, &o, sp);
  if (st) {
    fprintf(stderr, "spectrum: %s\n", vf_status_string(st));
    free(sp);
    return 1;
  }
  printf("k\tre\tim\tparity\tkind\n");
  for (int k = 0; k < sp->count && k < 8; ++k) {
    const vf_mode *m = &sp->modes[k];
    printf("%d\t%.10g\t%.10g\t%s\t%s\n", k, m->re, m->im,
           m->parity == VF_PARITY_SYM ? "sym" : "asym",
           m->kind == VF_MODE_TRANSLATION ? "translation" : "shape");
  }
  free(sp);
  vf_flow_free(&compare);
  vf_flow_free(&flow);
  return 0;
}
