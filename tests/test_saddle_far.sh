#!/bin/sh
# A saddle far from the fold: v = 0.2 at rate 0.1291 = 0.70 rate_c (rate_c = 0.1844815137),
# where the barrier is 1899 kappa and the saddle a tube of L = 69.6 (5.5 L0).  The states in
# tests/data were made by scripts/saddle-far.vf (the barrier's path from the stable state,
# pulled to L_saddle and solved by stationary; pulled to L = 69 and 69.72 on either side).
# Checked here by what must hold of any saddle, whatever made it: the velocity vanishes on
# it, its spectrum has exactly one unstable symmetric mode, and released on either side it
# falls back (shorter) or elongates (longer).
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
vf() { "$VESIFLOW" -n -q "$@"; }
data="${top_srcdir:-$(dirname "$0")/..}/tests/data"

out=$(vf -e "load $data/saddle-v0.2-rate0.1291.vfs; show vn N; spectrum sym" 2>&1)
printf '%s\n' "$out" | sed 's/^/# /'
vn=$(printf '%s\n' "$out" | sed -n 's/^vn = \([^ ]*\).*/\1/p')
awk -v x="$vn" 'BEGIN { exit !(x != "" && x < 1e-8) }'
ok $? "the saddle is stationary: max |v.n| = $vn kappa/(eta a^2) at rate 0.1291"
# the spectrum's rows: k re im parity kind error
printf '%s\n' "$out" | awk -F'\t' '$4 == "sym" && $5 == "shape" {
    n++; if ($2 > 0) { up++; lam = $2; err = $6 } else if (!neg || $2 > neg) neg = $2 }
  END { printf "# %d modes, %d unstable (%s, error %s), the next %s\n", n, up, lam, err, neg
        exit !(n >= 4 && up == 1 && err < 1e-6 && lam > 10 * err) }'
ok $? "exactly one unstable symmetric mode, its growth rate resolved (error against N = 512)"

# Released either side of L_saddle = 69.627: the shorter state retracts, the longer grows,
# with area and volume held (the run says so in its drift).
for side in 69:shorter 69.72:longer; do
  L0=${side%%:*}
  out=$(vf -e "load $data/held-v0.2-rate0.1291-L$L0.vfs; run 5; show L" 2>&1)
  printf '%s\n' "$out" | sed 's/^/# /'
  L=$(printf '%s\n' "$out" | sed -n 's/^L = \([^ ]*\).*/\1/p')
  drift=$(printf '%s\n' "$out" | sed -n 's/^run: .* drift area=\([^ ]*\) volume=\([^ ]*\) .*/\1 \2/p')
  awk -v L="$L" -v L0="$L0" -v side="${side#*:}" -v d="$drift" 'BEGIN {
    split(d, x, " "); if (L == "" || d == "" || x[1] > 1e-7 || x[2] > 1e-7) exit 1
    exit !(side == "shorter" ? L < L0 - 1e-3 : L > L0 + 1e-3) }'
  ok $? "released at L = $L0, the ${side#*:} side: L = $L after t = 5 (drift $drift)"
done
done_testing
