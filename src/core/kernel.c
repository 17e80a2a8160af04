/* vesiflow: ring Stokeslet (Pozrikidis 1992 section 2.4) and its log split. */
#include "vesiflow/kernel.h"
#include "kernel_impl.h"
#include "vesiflow/status.h"

#include <math.h>

int vf_kernel_ring_stokeslet(double rho, double z, double rho1, double z1, double S[4]) {
  if (!S || !(rho >= 0.0) || !(rho1 >= 0.0) || !isfinite(z) || !isfinite(z1) || !isfinite(rho) ||
      !isfinite(rho1))
    return VF_EINVAL;
  vf__ring_geom g;
  vf__ring_geom_set(&g, rho, z, rho1, z1);
  if (!(g.r2 > 0.0)) return VF_EDOMAIN;
  double s[4];
  vf__ring_stokeslet(&g, s);
  for (int k = 0; k < 4; ++k) S[k] = s[k];
  return VF_OK;
}

int vf_kernel_ring_stokeslet_split(double rho, double z, double rho1, double z1, double S_reg[4],
                                   double S_log[4], double *m1) {
  if (!(rho > 0.0) || !(rho1 > 0.0) || !isfinite(z) || !isfinite(z1) || !isfinite(rho) ||
      !isfinite(rho1))
    return VF_EINVAL;
  vf__ring_geom g;
  vf__ring_geom_set(&g, rho, z, rho1, z1);
  if (!(g.r2 > 0.0)) return VF_EDOMAIN;
  double sr[4], sl[4];
  vf__ring_split(&g, sr, sl);
  for (int k = 0; k < 4; ++k) {
    if (S_reg) S_reg[k] = sr[k];
    if (S_log) S_log[k] = sl[k];
  }
  if (m1) *m1 = g.m1;
  return VF_OK;
}
