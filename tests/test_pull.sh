#!/bin/sh
# pull: the state held at a set half-length by the pulling force.  Checked against what
# must hold whatever the path: the length reached is the one asked for, a path back to the
# start's length ends on the stationary state (the force vanishes, the energy is the
# equilibrium's), and the released state runs.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
vf() { "$VESIFLOW" -n -q "$@"; }

# v = 0.77 at rest pulled to L = 3.6 R0 (L0 = 3.2518), then back to L0: the force at L0
# vanishes and e is the equilibrium's, 1.453866212 (to the equilibrium's own tolerance).
out=$(vf -e 'equilibrium v=0.77; set units R0; show e L; pull length=3.6 rate=0; show L
  pull length=3.251836256; show e' 2>&1)
printf '%s\n' "$out" | sed 's/^/# /'
L=$(printf '%s\n' "$out" | sed -n 's/^L = \([^ ]*\).*/\1/p' | sed -n 2p)
awk -v L="$L" 'BEGIN { d = L - 3.6; if (d < 0) d = -d; exit !(d < 1e-9) }'
ok $? "pull length=3.6: the half-length reached is 3.6 R0 ($L)"
F=$(printf '%s\n' "$out" | sed -n 's/^pull: held at L = [^ ]* by the force F = \([^ ]*\) .*/\1/p' | tail -1)
awk -v F="$F" 'BEGIN { if (F < 0) F = -F; exit !(F < 1e-5) }'
ok $? "pulled back to L0 the force vanishes (F = $F kappa/R0, the pulling at 3.6 about 38)"
e0=$(printf '%s\n' "$out" | sed -n 's/^e = //p' | head -1)
e1=$(printf '%s\n' "$out" | sed -n 's/^e = //p' | tail -1)
awk -v a="$e0" -v b="$e1" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d < 1e-8) }'
ok $? "back at L0 the state is the equilibrium: e = $e1 against $e0"

# Released in flow at rate 7 (R0 units) the stretched state keeps its area and volume.
out=$(vf -e 'equilibrium v=0.77; set units R0; pull length=3.6 rate=0; set rate 7; run 0.002' 2>&1)
printf '%s\n' "$out" | grep -q '^run: t=0.002 ' && printf '%s\n' "$out" | awk '/^run: t=/ {
  for (i = 1; i <= NF; i++) { if ($i == "area=" || $i ~ /^area=/) { split($i, a, "="); da = a[2] } if ($i ~ /^volume=/) { split($i, b, "="); dv = b[2] } }
  exit !(da + 0 < 1e-7 && dv + 0 < 1e-7) }'
ok $? "the pulled state released at rate 7 runs with area and volume held"

# stationary length=L where Newton from the shape alone fails walks along the branch in the
# half-length: L = 3.68 R0 from the v = 0.77 equilibrium (L0 = 3.25) is stationary at the
# rate the walk finds, which the branch followed in the rate (continue) confirms.
out=$(vf -e 'equilibrium v=0.77; set units R0; stationary length=3.68; show rate' 2>&1)
printf '%s\n' "$out" | sed 's/^/# /'
r=$(printf '%s\n' "$out" | sed -n 's/^rate = \([^ ]*\).*/\1/p')
L=$(vf -e "equilibrium v=0.77; set units R0; continue rate $r; show L" 2>&1 | sed -n 's/^L = \([^ ]*\).*/\1/p')
awk -v L="$L" 'BEGIN { d = L - 3.68; if (d < 0) d = -d; exit !(d < 1e-7) }'
ok $? "stationary length=3.68 (walked from L0): rate $r, where continue finds L = $L"
# Past the branch's limit (L -> 3.69 R0 as the rate grows) it says so and names pull.
out=$(vf -k -e 'equilibrium v=0.77; set units R0; show L; stationary length=4.5; show L rate' 2>&1)
printf '%s\n' "$out" | grep -q 'where the rate grows without bound.*no stationary state of this branch at L = 4.5 (shape kept); to hold the shape there by a force: pull length=4.5' &&
  [ "$(printf '%s\n' "$out" | sed -n 's/^L = \([^ ]*\).*/\1/p' | sort -u | wc -l)" = 1 ] && printf '%s\n' "$out" | grep -q '^rate = 0 kappa/(eta R0^3)$'
ok $? "stationary length=4.5 at v = 0.77: beyond the branch's limit, said in words, pull named, the scene kept"

# From a pulled state past that limit there is no stationary state to walk from: said so.
out=$(vf -k -e 'equilibrium v=0.77; set units R0; pull length=3.8 rate=0; stationary length=4.5; show L' 2>&1)
printf '%s\n' "$out" | grep -qE "Newton found no stationary state at the shape's own half-length L = 3.(8|7999)[0-9]* .* \(shape kept\)" &&
  printf '%s\n' "$out" | grep -q '^L = 3.8 R0$' && ! printf '%s\n' "$out" | grep -q undefined
ok $? "stationary length=4.5 from a state pulled to 3.8 R0: no state to walk from, in words, the scene kept"

# A long pull changes the gauge (the local profile of the stretched tube, taken along the
# path); the held shape is resolved in the path's last gauge, so the scene must take it too.
# Saved after the pull to L = 6 R0 and pulled on to 6.05, the state gives the force that
# the same pull gives without the save (the path's F is independent of how it got there).
out=$(vf -e 'equilibrium v=0.77; set units R0; pull length=6 rate=0; save pulled6.vfs
  pull length=6.05 rate=0' 2>&1)
printf '%s\n' "$out" | sed 's/^/# /'
F1=$(printf '%s\n' "$out" | sed -n 's/^pull: held at L = 6.05 by the force F = \([^ ]*\) .*/\1/p')
grep -q '^gauge.modes = ' pulled6.vfs
ok $? "the pull to 6 R0 leaves the scene in the path's gauge, its local profile (saved)"
out=$(vf -e 'load pulled6.vfs; pull length=6.05 rate=0' 2>&1)
F2=$(printf '%s\n' "$out" | sed -n 's/^pull: held at L = 6.05 by the force F = \([^ ]*\) .*/\1/p')
awk -v a="$F1" -v b="$F2" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(a != "" && d < 1e-6 * a) }'
ok $? "pulled on from the saved state: F = $F2 against $F1 in one session"
rm -f pulled6.vfs

# Through the saddle: from the stable state the barrier leaves (v = 0.5, N = 43, rate 0.964,
# L_saddle = 6.7408 there) the pull to 6.8 passes the saddle, where the holding force changes
# sign, and goes on to the length asked; pulled back to the barrier's L_saddle the force
# vanishes and the held state is stationary there (Newton from it, no branch followed).
out=$(vf -e 'equilibrium v=0.5 tol=1e-5; set nmax 43; resample N=43
  continue rate 2 ds=0.5 folds=1 fixed; set rate 0.964; barrier
  pull length=6.8; pull length=6.740843411; stationary; show L' 2>&1)
printf '%s\n' "$out" | grep -v '^path' | sed 's/^/# /'
Ls=$(printf '%s\n' "$out" | sed -n 's/^L_saddle = \([^ ]*\).*/\1/p')
F68=$(printf '%s\n' "$out" | sed -n 's/^pull: held at L = 6.8 by the force F = \([^ ]*\) .*/\1/p')
Fs=$(printf '%s\n' "$out" | sed -n 's/^pull: held at L = 6.74[0-9]* by the force F = \([^ ]*\) .*/\1/p')
L=$(printf '%s\n' "$out" | sed -n 's/^L = \([^ ]*\).*/\1/p' | tail -1)
awk -v F="$F68" 'BEGIN { exit !(F != "" && F < 0) }'
ok $? "pulled past the saddle (L_saddle = $Ls) to 6.8: held, by a force pushing in (F = $F68)"
printf '%s\n' "$out" | grep -q '^stationary: [1-3] iterations' &&
  awk -v F="$Fs" -v L="$L" -v Ls="$Ls" 'BEGIN { if (F == "" || L == "") exit 1
    if (F < 0) F = -F; d = L - Ls; if (d < 0) d = -d; exit !(F < 1e-6 && d < 1e-8) }'
ok $? "pulled back to L_saddle: F = $Fs, and stationary from there converges at L = $L"

# A rate far from the shape's: Newton from the equilibrium finds no held state at rate 33.7
# (R0 units, v = 0.77, near its fold); the error says so and how to get there.
out=$(vf -e 'equilibrium v=0.77; set units R0; show L; pull length=3.68 rate=33.67904366; show L rate' -k 2>&1)
printf '%s\n' "$out" | sed 's/^/# /'
printf '%s\n' "$out" | grep -q 'pull: no state held at the .* at rate 33.679.*reach the rate first.*shape kept' &&
  [ "$(printf '%s\n' "$out" | sed -n 's/^L = \([^ ]*\).*/\1/p' | sort -u | wc -l)" -eq 1 ] &&
  printf '%s\n' "$out" | grep -q '^rate = 0 '
ok $? "pull at a rate the shape is far from: the reason in words, the scene kept"

# Bad input: the scene is left as it was.
out=$(vf -e 'equilibrium v=0.77; show L; pull length=0; pull p=3 length=2; pull; pull length=2 rate=-1; show L' -k 2>&1)
printf '%s\n' "$out" | sed 's/^/# /'
printf '%s\n' "$out" | grep -q "pull: length=0: half-length must be" &&
  printf '%s\n' "$out" | grep -q 'pull: p=3: profile power must be even' &&
  printf '%s\n' "$out" | grep -q 'pull: missing length=L' &&
  printf '%s\n' "$out" | grep -q 'pull: rate=-1' &&
  [ "$(printf '%s\n' "$out" | sed -n 's/^L = \([^ ]*\).*/\1/p' | sort -u | wc -l)" -eq 1 ]
ok $? "bad pull arguments: clear errors, the shape unchanged"
out=$(vf -e 'pull length=2' 2>&1)
printf '%s\n' "$out" | grep -q 'pull: no shape yet'
ok $? "pull without a shape: $out"
done_testing
