/* vesiflow: inline ring Stokeslet (see kernel.h), private to the library. */
#ifndef VESIFLOW_KERNEL_IMPL_H
#define VESIFLOW_KERNEL_IMPL_H

#include "elliptic_impl.h"

#include <math.h>

/* Power series of F11 and F31 in m (from K = (pi/2) sum a_n^2 m^n and
 * E = (pi/2) sum a_n^2 m^n / (1 - 2n), A&S 17.3.11-12; 40-digit coefficients).
 * Used for m < 0.5, where the direct forms lose digits to cancellation. */
#define VF_F_TERMS 62
static const double f11_coef[VF_F_TERMS] = {
    9.8174770424681038702e-2,  7.36310778185107790265e-2, 5.75242795457115461144e-2,
    4.69781616289977626601e-2, 3.96378238744668622445e-2, 3.42584049200749309399e-2,
    3.01545334973576215044e-2, 2.6923690622640733486e-2,  2.43154580935724124296e-2,
    2.21663645752011133512e-2, 2.03653474534660228914e-2, 1.88343860190271435482e-2,
    1.75171000921011379726e-2, 1.6371751239925294336e-2,  1.53667888312245229203e-2,
    1.44779255556929083592e-2, 1.36861640018659524333e-2, 1.29764325869085075316e-2,
    1.23366223690817686185e-2, 1.17568938742940915218e-2, 1.12291696606183908228e-2,
    1.07467570923827146125e-2, 1.03040639735203584708e-2, 9.89638144239411820088e-3,
    9.51971628332863693923e-3, 9.17066001960658691813e-3, 8.84628571259440338359e-3,
    8.54406586225992025395e-3, 8.26180654359597645984e-3, 7.99759415413170023824e-3,
    7.74975204362605640273e-3, 7.51680495140562508857e-3, 7.29744965985495542262e-3,
    7.09053063270322400262e-3, 6.89501967775736304667e-3, 6.70999887945460755179e-3,
    6.53464620405950358982e-3, 6.36822330177316488093e-3, 6.21006512437715371366e-3,
    6.05957105085019016994e-3, 5.91619727152203834895e-3, 5.77945022738447563612e-3,
    5.64888093788593566978e-3, 5.52408007995589755614e-3, 5.40467370470981528436e-3,
    5.29031949748250358981e-3, 5.1807035024599381282e-3,  5.07553724595103578018e-3,
    4.97455520282846829747e-3, 4.87751255931590814161e-3, 4.78418323245976720698e-3,
    4.69435811257544120411e-3, 4.60784349992381047679e-3, 4.52445971103153569029e-3,
    4.4440398335619771442e-3,  4.36642861158828711274e-3, 4.29148144561044012797e-3,
    4.21906349377029963517e-3, 4.14904886251592181795e-3, 4.08131987649958105474e-3,
    4.01576641880580418162e-3, 3.95228533373100516938e-3};
static const double f31_coef[VF_F_TERMS] = {
    2.94524311274043116106e-1, 7.36310778185107790265e-2, 3.45145677274269276687e-2,
    2.013349784099904114e-2,   1.32126079581556207482e-2, 9.34320134183861752905e-3,
    6.95873849939022034716e-3, 5.38473812452814669721e-3, 4.29096319298336689934e-3,
    3.49995230134754421335e-3, 2.90933535049514612735e-3, 2.45665904596006220194e-3,
    2.10205201105213655672e-3, 1.81908347110281048177e-3, 1.58966781012667478485e-3,
    1.40108956990576532508e-3, 1.24419672744235931212e-3, 1.11226565030644350271e-3,
    1.00026667857419745556e-3, 9.04376451868776270909e-4, 8.21646560533052987036e-4,
    7.49773750631352182269e-4, 6.86937598234690564721e-4, 6.3168392185494371495e-4,
    5.82839772448692057504e-4, 5.3945058938862275989e-4,  5.00733153543079436807e-4,
    4.66039956123268377488e-4, 4.34831923347156655781e-4, 4.06657329871103401944e-4,
    3.81135346407838839479e-4, 3.5794309292407738517e-4,  3.36805368916382557967e-4,
    3.17486446240442865789e-4, 2.99783464250320132464e-4, 2.83521079413574966977e-4,
    2.68547104276417955746e-4, 2.54728932070926595237e-4, 2.41950589261447547285e-4,
    2.301102930702603862e-4,   2.19118417463779198109e-4, 2.0889579135124610733e-4,
    1.9937226839597420011e-4,  1.90485519998479226074e-4, 1.82180012518308380372e-4,
    1.74406137279642975488e-4, 1.67119467821288326716e-4, 1.60280123556348498321e-4,
    1.53852222767890772087e-4, 1.47803410888360852776e-4, 1.42104452449300016049e-4,
    1.36728877065304112741e-4, 1.31652671426394585051e-4, 1.26854010589669224961e-4,
    1.22313022942072765437e-4, 1.18011584096980732777e-4, 1.13933135724170976849e-4,
    1.10062525924442599178e-4, 1.06385868269639020973e-4, 1.02890417054611287094e-4,
    9.95644566646067152467e-5, 9.63972032617318333994e-5};

static inline double vf__horner(const double *c, int n, double x) {
  double s = c[n - 1];
  for (int k = n - 2; k >= 0; --k) s = s * x + c[k];
  return s;
}

/* Geometry of a field point / ring pair. */
typedef struct vf__ring_geom {
  double s, s0, dz, rp2, r2, rp, m, m1;
} vf__ring_geom;

static inline void vf__ring_geom_set(vf__ring_geom *g, double rho, double z, double rho1,
                                     double z1) {
  g->s = rho1;
  g->s0 = rho;
  g->dz = z1 - z;
  const double sp = rho1 + rho, sm = rho1 - rho;
  g->rp2 = g->dz * g->dz + sp * sp;
  g->r2 = g->dz * g->dz + sm * sm;
  g->rp = sqrt(g->rp2);
  g->m = 4.0 * rho * rho1 / g->rp2;
  g->m1 = g->r2 / g->rp2; /* not 1 - m: exact for tiny m1 */
}

/* The near-coincidence forms (kernel.h), linear in (K, E, F11, F31). */
static inline void vf__ring_near(const vf__ring_geom *g, double K, double E, double F11, double F31,
                                 double S[4]) {
  const double s = g->s, s0 = g->s0, dz = g->dz, r2 = g->r2, rp = g->rp;
  const double ds2 = s * s - s0 * s0;
  S[3] = 4.0 * s * (K + dz * dz * E / r2) / rp;
  S[2] = 2.0 * dz * (K + E * (ds2 - dz * dz) / r2) / rp;
  S[1] = 2.0 * s * dz / s0 * (-K + E * (dz * dz + ds2) / r2) / rp;
  S[0] = 32.0 * s * s * s0 * (F11 - dz * dz * F31 / r2) / (g->rp2 * rp);
}

/* F11 and F31 from K, E at parameter m (direct forms; m >= 0.5). */
static inline void vf__f_direct(double m, double m1, double K, double E, double *F11, double *F31) {
  const double im2 = 1.0 / (m * m), h = 1.0 - 0.5 * m;
  *F11 = (h * K - E) * im2;
  *F31 = (h * E - m1 * K) * im2;
}

/* S at the pair g (not coincident). */
static inline void vf__ring_stokeslet(const vf__ring_geom *g, double S[4]) {
  if (g->s == 0.0) {
    S[0] = S[1] = S[2] = S[3] = 0.0;
    return;
  }
  double K, E;
  vf__ke(g->m, g->m1, &K, &E);
  if (g->m1 < 0.5) {
    double F11, F31;
    vf__f_direct(g->m, g->m1, K, E, &F11, &F31);
    vf__ring_near(g, K, E, F11, F31, S);
    return;
  }
  /* Far forms: free of 1/rho, and of cancellation when m -> 0. */
  double F11, F31;
  if (g->m < 0.5) {
    /* terms needed for 1e-17: the coefficients are O(0.1) and decay slowly */
    const int nt = g->m < 0.1 ? 18 : g->m < 0.3 ? 34 : VF_F_TERMS;
    F11 = vf__horner(f11_coef, nt, g->m);
    F31 = vf__horner(f31_coef, nt, g->m);
  } else {
    vf__f_direct(g->m, g->m1, K, E, &F11, &F31);
  }
  const double s = g->s, s0 = g->s0, dz = g->dz, r2 = g->r2, rp = g->rp, rp2 = g->rp2;
  S[3] = 4.0 * s * (K + dz * dz * E / r2) / rp;
  S[2] = 4.0 * s * s * dz / (rp * r2) * (E - 8.0 * s0 * s0 * F31 / rp2);
  S[1] = 4.0 * s * s0 * dz / (rp * r2) * (8.0 * s * s * F31 / rp2 - E);
  S[0] = 32.0 * s * s * s0 * (F11 - dz * dz * F31 / r2) / (rp2 * rp);
}

/* d/dm of a power series sum_k c_k m^k (term by term, Horner). */
static inline double vf__horner_deriv(const double *c, int n, double x) {
  double s = (n - 1) * c[n - 1];
  for (int k = n - 2; k >= 1; --k) s = s * x + k * c[k];
  return s;
}

/* S at the pair g (s, s0 > 0, not coincident) and its derivatives dS[dir] with respect
 * to the ring radius rho1 = s (dir 0), the ring height z1 (dir 1) and the field
 * radius rho = s0 (dir 2), dr = s - s0 being given without cancellation (as r2 is).
 * The chain rule through the forms of vf__ring_stokeslet, branch by branch, with
 *     dK/dm = (E - m1 K) / (2 m m1),  dE/dm = (E - K) / (2 m)  (DLMF 19.4.1),
 * which give for the direct forms of F11 and F31 (m1 = 1 - m)
 *     dF11/dm = (E - m1 K) / (4 m1 m^2) - 2 F11 / m,  dF31/dm = 3 (K - E) / (4 m^2) - 2 F31 / m,
 * and the series differentiated term by term for m < 0.5 (as F11, F31 themselves).
 * dm is taken as -dm1 = -(dr2 - m1 drp2) / rp2 where m1 < 0.5 (the form 4 d(s s0) / rp2
 * - m drp2 / rp2 cancels to O(r) at coincidence) and from that form elsewhere.  The
 * relative rounding of dK, dE for small m (E - m1 K and E - K are O(m)) is multiplied
 * by dm = O(m), so it stays at eps of the gradient. */
static inline void vf__ring_stokeslet_gradient(const vf__ring_geom *g, double dr, double S[4],
                                               double dS[3][4]) {
  const double s = g->s, s0 = g->s0, dz = g->dz, r2 = g->r2, rp = g->rp, rp2 = g->rp2;
  const double m = g->m, m1 = g->m1, sp = s + s0;
  double K, E, F11, F31, F11p, F31p;
  vf__ke(m, m1, &K, &E);
  const double Kp = (E - m1 * K) / (2.0 * m * m1), Ep = (E - K) / (2.0 * m);
  const int near = m1 < 0.5;
  if (near || m >= 0.5) {
    const double im2 = 1.0 / (m * m), h = 1.0 - 0.5 * m;
    F11 = (h * K - E) * im2;
    F31 = (h * E - m1 * K) * im2;
    F11p = (E - m1 * K) / (4.0 * m1) * im2 - 2.0 * F11 / m;
    F31p = 0.75 * (K - E) * im2 - 2.0 * F31 / m;
  } else {
    const int nt = m < 0.1 ? 18 : m < 0.3 ? 34 : VF_F_TERMS;
    F11 = vf__horner(f11_coef, nt, m);
    F31 = vf__horner(f31_coef, nt, m);
    F11p = vf__horner_deriv(f11_coef, nt, m);
    F31p = vf__horner_deriv(f31_coef, nt, m);
  }
  const double dz2 = dz * dz, ds2 = dr * sp; /* s^2 - s0^2 */
  const double A3 = K + dz2 * E / r2, A0 = F11 - dz2 * F31 / r2;
  S[3] = 4.0 * s * A3 / rp;
  S[0] = 32.0 * s * s * s0 * A0 / (rp2 * rp);
  double A2, A1;
  if (near) {
    A2 = K + E * (ds2 - dz2) / r2;
    A1 = -K + E * (dz2 + ds2) / r2;
    S[2] = 2.0 * dz * A2 / rp;
    S[1] = 2.0 * s * dz / s0 * A1 / rp;
  } else {
    A2 = E - 8.0 * s0 * s0 * F31 / rp2; /* B2, B1 of the far forms */
    A1 = 8.0 * s * s * F31 / rp2 - E;
    S[2] = 4.0 * s * s * dz / (rp * r2) * A2;
    S[1] = 4.0 * s * s0 * dz / (rp * r2) * A1;
  }
  static const double d_s[3] = {1.0, 0.0, 0.0}, d_z[3] = {0.0, 1.0, 0.0}, d_s0[3] = {0.0, 0.0, 1.0};
  static const double d_r[3] = {1.0, 0.0, -1.0};
  for (int dir = 0; dir < 3; ++dir) {
    const double ds = d_s[dir], ddz = d_z[dir], ds0 = d_s0[dir], ddr = d_r[dir];
    const double dr2 = 2.0 * (dz * ddz + dr * ddr), drp2 = 2.0 * (dz * ddz + sp * (ds + ds0));
    const double drp = drp2 / (2.0 * rp);
    const double dm =
        near ? -(dr2 - m1 * drp2) / rp2 : (4.0 * (ds * s0 + s * ds0) - m * drp2) / rp2;
    const double dK = Kp * dm, dE = Ep * dm, dF11 = F11p * dm, dF31 = F31p * dm;
    const double ddz2 = 2.0 * dz * ddz, dds2 = 2.0 * (s * ds - s0 * ds0);
    const double dA3 = dK + (ddz2 * E + dz2 * dE) / r2 - dz2 * E * dr2 / (r2 * r2);
    const double dA0 = dF11 - (ddz2 * F31 + dz2 * dF31) / r2 + dz2 * F31 * dr2 / (r2 * r2);
    dS[dir][3] = 4.0 * (ds * A3 + s * dA3) / rp - S[3] * drp / rp;
    dS[dir][0] = 32.0 * s * ((2.0 * ds * s0 + s * ds0) * A0 + s * s0 * dA0) / (rp2 * rp) -
                 3.0 * S[0] * drp / rp;
    if (near) {
      const double dA2 =
          dK + (dE * (ds2 - dz2) + E * (dds2 - ddz2)) / r2 - E * (ds2 - dz2) * dr2 / (r2 * r2);
      const double dA1 =
          -dK + (dE * (dz2 + ds2) + E * (ddz2 + dds2)) / r2 - E * (dz2 + ds2) * dr2 / (r2 * r2);
      dS[dir][2] = 2.0 * (ddz * A2 + dz * dA2) / rp - S[2] * drp / rp;
      dS[dir][1] = 2.0 * ((ds * dz + s * ddz) * A1 + s * dz * dA1) / (s0 * rp) -
                   S[1] * (ds0 / s0 + drp / rp);
    } else {
      const double dA2 = dE - 8.0 * (2.0 * s0 * ds0 * F31 + s0 * s0 * dF31) / rp2 +
                         8.0 * s0 * s0 * F31 * drp2 / (rp2 * rp2);
      const double dA1 = 8.0 * (2.0 * s * ds * F31 + s * s * dF31) / rp2 -
                         8.0 * s * s * F31 * drp2 / (rp2 * rp2) - dE;
      const double ir = 1.0 / (rp * r2), dl = drp / rp + dr2 / r2;
      dS[dir][2] =
          4.0 * ((2.0 * s * ds * dz + s * s * ddz) * A2 + s * s * dz * dA2) * ir - S[2] * dl;
      dS[dir][1] =
          4.0 * ((ds * s0 * dz + s * ds0 * dz + s * s0 * ddz) * A1 + s * s0 * dz * dA1) * ir -
          S[1] * dl;
    }
  }
}

/* Log split S = S_reg + S_log ln(m1) (s, s0 > 0): the near forms applied to
 * the regular and log parts of K, E (truncated split) and of F11, F31. */
static inline void vf__ring_split(const vf__ring_geom *g, double S_reg[4], double S_log[4]) {
  double K, E, kr, kl, er, el;
  vf__split_truncated(g->m1, &K, &E, &kr, &kl, &er, &el);
  double F11r, F31r, F11l, F31l;
  vf__f_direct(g->m, g->m1, -kl, -el, &F11l, &F31l); /* K = K_reg - K_log ln m1 */
  vf__ring_near(g, -kl, -el, F11l, F31l, S_log);
  if (g->m1 <= VF__SERIES_M1 && g->m >= 0.5) {
    vf__f_direct(g->m, g->m1, kr, er, &F11r, &F31r);
    vf__ring_near(g, kr, er, F11r, F31r, S_reg);
  } else {
    /* |ln m1| < 1.7: no cancellation in S - S_log ln m1 */
    double S[4];
    vf__ring_stokeslet(g, S);
    const double l = log(g->m1);
    for (int k = 0; k < 4; ++k) S_reg[k] = S[k] - S_log[k] * l;
  }
}

#endif
