#!/bin/sh
# The physics commands through the workbench: values against the core's own
# independent checks (equilibrium energy, translation rate = strain rate, units),
# tables written atomically, and failures that keep the state.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
vf() { "$VESIFLOW" -n -q "$@"; }
num() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; s = b < 0 ? -b : b; if (s < 1) s = 1; exit !(d <= t * s) }'; }

out=$(vf -e 'equilibrium v=0.9; show e L R vn sigma0')
e=$(printf '%s\n' "$out" | sed -n 's/^e = //p')
vn=$(printf '%s\n' "$out" | sed -n 's/^vn = \([^ ]*\).*/\1/p')
num "$e" 1.1896440328 1e-9; ok $? "equilibrium v=0.9: e = $e (1.1896440328 from the energy minimiser)"
awk -v x="$vn" 'BEGIN { exit !(x < 1e-9) }'; ok $? "equilibrium at rest does not move: vn = $vn"

out=$(vf -e 'equilibrium v=0.9; set rate 2; stationary; spectrum all n=3; show vn L')
tr=$(printf '%s\n' "$out" | awk -F'\t' '$5 == "translation" { print $2 }')
num "$tr" 2 1e-6; ok $? "spectrum lists the translation at the strain rate: $tr"
vn=$(printf '%s\n' "$out" | sed -n 's/^vn = \([^ ]*\).*/\1/p')
awk -v x="$vn" 'BEGIN { exit !(x < 1e-7) }'; ok $? "stationary state: vn = $vn"
L=$(printf '%s\n' "$out" | sed -n 's/^L = \([^ ]*\).*/\1/p')
awk -v x="$L" 'BEGIN { exit !(x > 1.4803725 && x < 1.6) }'; ok $? "the flow elongates the vesicle: L = $L"

# Units: a rate set in R0 units is rate * (a/R0)^3 internally, reported back unchanged.
out=$(vf -e 'equilibrium v=0.9; set units R0; set rate 0.5; show rate; set units a; show rate R')
r0=$(printf '%s\n' "$out" | sed -n 's/^rate = \([^ ]*\).*/\1/p' | sed -n 1p)
ra=$(printf '%s\n' "$out" | sed -n 's/^rate = \([^ ]*\).*/\1/p' | sed -n 2p)
R=$(printf '%s\n' "$out" | sed -n 's/^R = \([^ ]*\).*/\1/p')
is "$r0" "0.5" "rate in R0 units reads back"
awk -v ra="$ra" -v R="$R" 'BEGIN { w = 0.5 / (R * R * R); d = ra - w; if (d < 0) d = -d; exit !(d < 1e-8 * w) }'
ok $? "rate in a units = 0.5 / R0^3 ($ra, R0 = $R)"

# show prints a number with its unit in the units of set units (print stays a bare number);
# words carry none.
out=$(vf -e 'equilibrium v=0.9; set rate 0.5; show area volume L rate t sigma0 vn e v; print area; set units R0; show area rate t sigma0 vn; show kT grading autosave')
printf '%s\n' "$out" | awk -v pr="$(printf '%s\n' "$out" | grep '^[0-9]' | head -1)" '
  /^area = / { n++; if (n == 1 && $3 != pr) bad = 1; u[n] = $4 }
  /^volume = / { vol = $4 } /^L = / { l = $4 } /^e = / { e = NF } /^v = / { v = NF }
  /^rate = / { r[++nr] = $4 " " $5 } /^t = / { tt[++nt] = $4 " " $5 }
  /^sigma0 = / { s[++ns] = $4 } /^vn = / { w[++nw] = $4 " " $5 }
  /^kT = / { kt = $0 } /^grading = / { g = $0 } /^autosave = / { as = $0 }
  END { exit !(!bad && pr + 0 > 0 && u[1] == "a^2" && vol == "a^3" && l == "a" && e == 3 && v == 3 &&
    r[1] == "kappa/(eta a^3)" && tt[1] == "eta a^3/kappa" && s[1] == "kappa/a^2" && w[1] == "kappa/(eta a^2)" &&
    u[2] == "R0^2" && r[2] == "kappa/(eta R0^3)" && tt[2] == "eta R0^3/kappa" && s[2] == "kappa/R0^2" &&
    w[2] == "kappa/(eta R0^2)" && kt == "kT = unset" && g == "grading = auto (0)" && as == "autosave = 300 s") }'
ok $? "show: numbers with their units in a, then in R0; print area the same number bare; words without a unit"

# show keeps its last unit and observables with what they came from: a change of units,
# shape or tolerance is seen at once.
out=$(vf -e 'spheroid v=0.5 N=24; show L L; set units R0; show L; set units a; show L; set tol 1e-6; show L; equilibrium v=0.9; show L')
printf '%s\n' "$out" | sed -n 's/^L = \([^ ]*\).*/\1/p' | awk '{ l[NR] = $1 } END {
  d = l[6] - 1.4803725; if (d < 0) d = -d
  exit !(NR == 6 && l[1] == l[2] && l[3] != l[1] && l[4] == l[1] && l[5] == l[1] && d < 1e-6) }'
ok $? "show after units, tolerance and shape change: $(printf '%s\n' "$out" | sed -n 's/^L = \([^ ]*\).*/\1/p' | tr '\n' ' ')"

# Dynamics at rest from a spheroid: energy falls; the history table is written atomically.
vf -e 'spheroid v=0.9 N=24; run 0.3 every=0.1; table history h.tsv' > run.out 2>&1
ok $? "run with history"
rows=$(grep -v '^#' h.tsv | awk 'NR > 1' | wc -l)
is "$rows" "4" "history has the start and one row per output"
grep -v '^#' h.tsv | awk -F'\t' 'NR > 2 && $5 > prev + 1e-12 { bad = 1 } NR > 1 { prev = $5 } END { exit bad }'
ok $? "energy decreases along the relaxation"
sed -n 2p h.tsv | grep -q "^t	L	R	Rmax	e	sigma0	area_drift	volume_drift	vn	N	dt	method$"
ok $? "history header"
head -1 h.tsv | grep -q "^# units: t eta a^3/kappa, L a, R a, Rmax a, e 1, sigma0 kappa/a^2, area_drift 1, volume_drift 1, vn kappa/(eta a^2), N 1, dt eta a^3/kappa$"
ok $? "  after a comment line with the columns' units"

# A v = 0.9 vesicle in flow (rate 2) relaxes to the same stationary shape from two starts,
# the equilibrium and the spheroid of the same v and volume (L differ by 0.09), and Newton
# (stationary) from the relaxed shape agrees: L and R to 1e-8 (relax stops at max |v.n|
# 1e-7, within about 1e-8 of the state for the leading decay rate -6.6).  At N = 24 the
# stationary state's own max |v.n| stays above 1e-7, so the equilibrium's N = 29 is used.
out=$(vf -e 'equilibrium v=0.9; show L; set rate 2; relax tol=1e-7; show L R; spheroid v=0.9 N=29; show L; set rate 2; relax tol=1e-7; show L R; stationary; show L R' 2>&1)
ok $? "relax in flow from the equilibrium and from the spheroid, then stationary"
printf '%s\n' "$out" | awk '$1 == "L" { L[++nl] = $3 } $1 == "R" { R[++nr] = $3 }
  function d(a, b) { return a > b ? a - b : b - a }
  END { printf "# starts L %s, %s; relaxed L %s, %s, Newton %s; R %s, %s, %s\n", L[1], L[3], L[2], L[4], L[5], R[1], R[2], R[3]
        exit !(nl == 5 && nr == 3 && d(L[1], L[3]) > 0.05 && d(L[2], L[4]) < 1e-8 && d(L[4], L[5]) < 1e-8 &&
               d(R[1], R[2]) < 1e-8 && d(R[2], R[3]) < 1e-8) }'
ok $? "the same stationary shape from both starts, and from Newton, to 1e-8 in L and R"
# N follows the coefficient tail during a run in flow (16 -> more), and an end time
# that is a multiple of every= gives no extra row.
vf -e 'spheroid v=0.9 N=16; set rate 1; run 0.06 every=0.02; table history hn.tsv' > runn.out 2>&1
ok $? "run in flow with resolution changes"
is "$(grep -v '^#' hn.tsv | awk 'NR > 1' | wc -l | tr -d ' ')" "4" "the start and three outputs, no duplicate end row"
grep -v '^#' hn.tsv | awk -F'\t' 'NR > 1 { if ($10 > 16) up = 1; if ($7 > 1e-7 || $8 > 1e-7) bad = 1 } END { exit !(up && !bad) }'
ok $? "N raised from 16 and the drift stays below 1e-7"
vf -e 'equilibrium v=0.9; table profile p.tsv'
grep -v '^#' p.tsv | awk -F'\t' 'NR > 1 { n++ } END { exit !(n >= 48) }'; ok $? "profile table has a row per node"

# Equilibria table after a sweep, with continuation.
vf -e 'equilibrium v=0.95; equilibrium v=0.9; equilibrium v=0.85; table equilibria eq.tsv'
is "$(grep -v '^#' eq.tsv | awk -F'\t' 'NR > 1 { printf "%s ", $2 }')" "0.95 0.9 0.85 " "equilibria table rows"
grep -v '^#' eq.tsv | awk -F'\t' 'NR > 2 && $3 <= prev { bad = 1 } NR > 1 { prev = $3 } END { exit bad }'
ok $? "energy grows as v falls along the prolate branch"

# An interrupted or failing numerical command keeps the state: relax with no time.
out=$(vf -e 'spheroid v=0.9 N=24; relax tol=1e-12 tmax=0.01; show t' 2>&1)
st=$?
is "$st" "3" "relax that cannot reach its tolerance exits with the numerical-failure status"
printf '%s\n' "$out" | grep -q "still above" ; ok $? "and says why"
# A shape that needs more harmonics than `set nmax` allows stops the run in words,
# keeping the state of the last output (whose tail is then above the tolerance).
out=$(vf -k -e 'equilibrium v=0.9; set nmax 16; set tol 1e-10; set rate 2; run 1 every=0.05; show t N' 2>&1)
st=$?
is "$st" "3" "a run at the resolution limit exits with the numerical-failure status"
printf '%s\n' "$out" | grep -q 'error: run: stopped at t=[0-9.]* (last good state kept): the coefficient tail [0-9.e-]* is above 1e-09 and N = 29 cannot be raised (limit 16)'
ok $? "the resolution limit is reported in words"
tk=$(printf '%s\n' "$out" | sed -n 's/^t = \([^ ]*\).*/\1/p')
awk -v t="$tk" 'BEGIN { exit !(t > 0 && t < 1) }'; ok $? "the state of the stop is kept (t = $tk)"

# Newton on the stationary problem: a singular system (the exact sphere, where area and
# volume fix the shape) and a divergence (v = 0.4 far beyond its fold) are reported in
# words and keep the shape.
out=$(vf -k -e 'sphere; set rate 1; stationary; show v' 2>&1); st=$?
is "$st" "3" "stationary on the sphere: numerical-failure status"
printf '%s\n' "$out" | grep -q 'error: stationary: Newton failed after 0 iterations (residuals [0-9.e+-]*); shape kept: singular linear problem'
ok $? "  singular system said in words"
printf '%s\n' "$out" | grep -q '^v = 1$'; ok $? "  the sphere is kept"
out=$(vf -k -e 'equilibrium v=0.4; resample N=48; set nmax 48; set rate 5; stationary; show v L' 2>&1); st=$?
is "$st" "3" "stationary far beyond the fold: numerical-failure status"
printf '%s\n' "$out" | grep -q 'error: stationary: no stationary state at rate 5 on this branch: it turns back at a fold at rate 0.5[0-9]* (shape kept)'
ok $? "  said in words: the branch from the equilibrium turns back at its fold"
printf '%s\n' "$out" | grep -q '^L = 4.91409' ; ok $? "  the shape is kept (L = 4.91409...)"

# Above v_c the stationary shape tends to the spheroid of the same v as the rate grows
# (Narsimhan et al. 2014): the distance is 0 for a spheroid (identity) and falls
# steadily along the v = 0.9 branch.
out=$(vf -e 'spheroid v=0.8; show spheroid_distance')
awk -v d="${out#spheroid_distance = }" 'BEGIN { exit !(d < 1e-13) }'; ok $? "a spheroid is at distance 0 from itself ($out)"
out=$(vf -e 'equilibrium v=0.9; show spheroid_distance; set rate 3; stationary; show spheroid_distance; set rate 10; stationary; show spheroid_distance; set rate 30; stationary; show spheroid_distance' 2>&1)
ds=$(printf '%s\n' "$out" | sed -n 's/^spheroid_distance = //p' | tr '\n' ' ')
printf '%s\n' "$ds" | awk '{ exit !(NF == 4 && $1 > $2 && $2 > $3 && $3 > $4 && $4 < 0.01 && $1 > 0.05) }'
ok $? "v = 0.9: spheroid_distance at rates 0, 3, 10, 30 falls to below 0.01: $ds"

# spectrum ... error: each growth rate with the difference to the spectrum at 1.5 N (at the
# stationary state of that resolution); checked against the actual error, the difference
# to an independent finer resolution N = 40.
out=$(vf -e 'equilibrium v=0.9; resample N=16; set rate 1.5; stationary; spectrum sym n=2 error; resample N=40; stationary; spectrum sym n=2 noerror' 2>/dev/null)
printf '%s\n' "$out" | grep -q '^# error: |lambda(N=16) - lambda(N=24)|'; ok $? "spectrum error: second resolution N = 24"
printf '%s\n' "$out" | awk -F'\t' '
  $1 == "k" { block++; next }
  block == 1 && $4 == "sym" { re16[$1] = $2; est[$1] = $6 }
  block == 2 && $4 == "sym" { re40[$1] = $2 }
  END { for (k = 0; k < 2; k++) { d = re16[k] - re40[k]; if (d < 0) d = -d
          printf "# mode %d: estimate %s, actual %.4g\n", k, est[k], d
          if (!(est[k] > 0.5 * d && est[k] < 2 * d)) bad = 1 }
        exit bad }'
ok $? "the error estimates of the two leading modes are within a factor 2 of the actual errors"

# the error column is the default; noerror leaves it out, and table spectrum carries
# the last spectrum's column ("-" without one)
out=$(vf -e 'equilibrium v=0.9; resample N=16; set rate 1.5; stationary; spectrum sym n=2; table spectrum; spectrum sym n=2 noerror; table spectrum' 2>/dev/null)
printf '%s
' "$out" | awk -F'\t' '
  $1 == "k" { block++; cols[block] = NF; next }
  block == 1 && $1 == 0 { e1 = $6 } block == 2 && $1 == 0 { t1 = $6 }
  block == 4 && $1 == 0 { t2 = $6 }
  END { exit !(cols[1] == 6 && cols[2] == 6 && cols[3] == 5 && cols[4] == 6 && e1 > 0 && t1 == e1 && t2 == "-") }'
ok $? "spectrum: error column by default (6 columns), noerror 5; table spectrum with the same error, '-' after noerror"

# stationary and continue start from the gauge's own parametrisation of the curve: from an
# equilibrium (arc-length nodes) with graded nodes, in the general space at rate 0 (where
# the translation is neutral), Newton needs two iterations, not a failed twenty.
out=$(vf -e 'equilibrium v=0.5; resample N=40; set grading 0.8; set symmetry off; stationary' 2>&1)
printf '%s\n' "$out" | grep -q '^stationary: [1-3] iterations'; ok $? "graded general-space stationary from the equilibrium: $(printf '%s\n' "$out" | grep '^stationary' | cut -c1-60)"

# A moderately deflated vesicle (v = 0.7, between 0.65 and v_c = 0.75) loses stability to an
# asymmetric mode before any symmetric fold (Zhao & Shaqfeh 2013, Narsimhan et al. 2014): along
# the branch the leading asymmetric growth rate crosses zero between rates 5 and 5.2.
out=$(vf -e 'equilibrium v=0.7; resample N=48; continue rate 5 ds=1 fixed; spectrum asym n=2; continue rate 5.2 ds=1 fixed; spectrum asym n=2' 2>&1)
set -- $(printf '%s\n' "$out" | awk -F'\t' '$4 == "asym" && $5 == "shape" && $1 == 1 { print $2 }')
folds=$(printf '%s\n' "$out" | sed -n 's/^continue: .* \([0-9]*\) folds.*/\1/p' | tr '\n' ' ')
awk -v a="$1" -v b="$2" 'BEGIN { exit !(a < 0 && b > 0) }' && [ "$folds" = "0 0 " ]
ok $? "v = 0.7: leading asymmetric rate $1 at rate 5, $2 at 5.2, no symmetric fold ($folds); crossing at $(awk -v a="$1" -v b="$2" 'BEGIN { printf "%.4f", 5 + 0.2 * a / (a - b) }')"

# The asymmetric escape of the same vesicle (barrier asym, paper appendix C): below the
# crossing the symmetric state is guarded by a barrier through an asymmetric saddle, which
# vanishes at the crossing as (1 - rate/rate_a)^2 (times rate_a/rate); above it there is none.
out=$(vf -e 'equilibrium v=0.7; resample N=32; barrier asym rate=4.5; table path; barrier asym rate=5.3; barrier sweep 4 5 n=5 asym' 2>&1)
b=$(printf '%s\n' "$out" | sed -n 's/^barrier = //p' | sed -n 1p)
ss=$(printf '%s\n' "$out" | sed -n 's/^s_saddle = //p' | sed -n 1p)
hdr=$(printf '%s\n' "$out" | grep '^s	F_s	F_eff	e	L	R	Rmax$')
awk -v b="$b" -v s="$ss" 'BEGIN { exit !(b > 0.02 && b < 0.03 && s > 0.02 && s < 0.035) }' && [ -n "$hdr" ]
ok $? "barrier asym at rate 4.5: barrier = $b kappa at s_saddle = $ss; table path is s F_s F_eff e L R Rmax"
printf '%s\n' "$out" | grep -q '^barrier: the symmetric stationary state is unstable to the asymmetric perturbation at this rate'
ok $? "barrier asym at rate 5.3 (past the crossing): unstable in words, no barrier"
fit=$(printf '%s\n' "$out" | sed -n 's/^fit: barrier x rate\/rate_a against 1 - rate\/rate_a: exponent \([^ ]*\) +- \([^ ]*\) over.*/\1 \2/p')
ra=$(printf '%s\n' "$out" | sed -n 's/^fit: rate_a = \([^ ]*\) .*/\1/p')
set -- $fit
awk -v x="$1" -v ra="$ra" 'BEGIN { exit !(x > 1.95 && x < 2.05 && ra > 5.1 && ra < 5.2) }'
ok $? "barrier sweep asym: rate_a = $ra (the spectrum's crossing: 5.147), exponent $1 +- $2 (appendix C: 2)"

# The gauge's neck term (set neck, gauge.h): the v = 0.4 prolate at rate 0.56, near its fold,
# a tube with end bulbs whose coefficients are limited by the two necks.  With the nodes
# graded to the poles (0.8), N = 128 is 2.5e-4 off in L; with grading 0.5 and the density
# raised at the necks, N = 128 is 2e-6 off and N = 96 3e-5 (against the neck gauge at N = 160).
out=$(vf -e 'equilibrium v=0.4; resample N=64; set grading 0.8; continue rate 0.56 ds=0.5 fixed; save c64.vfs; resample N=128; stationary; show L; load c64.vfs; set grading 0.5; set neck auto; show neck; resample N=96; stationary; show L; resample N=128; stationary; show L; resample N=160; stationary; show L' 2>&1)
printf '%s\n' "$out" | grep -E '^(neck|L) = ' | sed 's/^/# /'
set -- $(printf '%s\n' "$out" | sed -n 's/^L = \([^ ]*\).*/\1/p')
awk -v g="$1" -v a="$2" -v b="$3" -v c="$4" 'BEGIN { eg = g - c; ea = a - c; eb = b - c
  if (eg < 0) eg = -eg; if (ea < 0) ea = -ea; if (eb < 0) eb = -eb
  exit !(NF = 1 && c > 9 && c < 9.5 && eb < eg / 30 && eb < ea / 5 && eb < 1e-5) }'
ok $? "neck gauge at v = 0.4, rate 0.56: L at N = 96, 128 off by $(awk -v a="$2" -v c="$4" 'BEGIN { printf "%.1e", a - c }'), $(awk -v a="$3" -v c="$4" 'BEGIN { printf "%.1e", a - c }') from N = 160; pole-graded N = 128 off by $(awk -v a="$1" -v c="$4" 'BEGIN { printf "%.1e", a - c }')"

# set neck auto with continue ... refine: at each raise of N the neck term moves to the
# refined shape's neck, and the scene keeps the gauge of its shape (Newton from the last
# point converges at once; with the neck where it was set it would first move the nodes)
out=$(vf -e 'equilibrium v=0.4; resample N=24; set grading 0.5; set neck auto; show neck; set tol 1e-5; continue rate 0.45 ds=0.5 refine; show N neck; stationary' 2>&1)
printf '%s\n' "$out" | grep -E '^(neck|N) = |moved' | sed 's/^/# /'
set -- $(printf '%s\n' "$out" | sed -n 's/^neck = //p') $(printf '%s\n' "$out" | sed -n 's/^N = //p') $(printf '%s\n' "$out" | sed -n 's/^stationary: \([0-9]*\) iterations, residuals \([^ ]*\) .*/\1 \2/p')
awk -v n0="$1" -v n1="$2" -v N="$3" -v it="$4" -v r="$5" 'BEGIN {
  exit !(n1 != n0 && n1 > 0.1 && n1 < 0.4 && N > 24 && it <= 2 && r < 1e-6) }'
ok $? "neck auto follows N: moved from $1 to $2 as N rose to $3; Newton from the last point: $4 iteration(s), first residual $5"

# Between raises of N (here none: nmax is the start's N) the neck term is placed again
# where the branch's neck has drifted by a quarter of its width: from tau = 0.208 at the
# equilibrium to 0.26 at rate 0.5.  The stationary state at N = 32 then has the smaller
# normal velocity (the under-resolution of the discrete shape) than with the neck left.
out=$("$VESIFLOW" -n -e 'equilibrium v=0.4; resample N=32; set grading 0.5; set neck auto; set tol 1e-5; set nmax 32; continue rate 0.5 ds=0.5 refine; show neck; stationary; set neck auto' 2>&1)
moves=$(printf '%s\n' "$out" | sed -n 's/^continue: the neck of the gauge moved \([0-9]*\) time.*/\1/p')
set -- $(printf '%s\n' "$out" | sed -n 's/^neck = \([^ ]*\).*/\1/p') $(printf '%s\n' "$out" | sed -n 's/.*max |v.n| = \([^,]*\), N=.*/\1/p')
out2=$(vf -e 'equilibrium v=0.4; resample N=32; set grading 0.5; set neck auto; set tol 1e-5; continue rate 0.5 ds=0.5 fixed; stationary' 2>&1)
fixed=$(printf '%s\n' "$out2" | sed -n 's/.*max |v.n| = \([^,]*\), N=.*/\1/p')
awk -v m="${moves:-0}" -v n0="$1" -v n1="$2" -v n2="$3" -v v="$4" -v vf="$fixed" 'BEGIN {
  d = n1 - n2; if (d < 0) d = -d
  exit !(m >= 1 && n1 - n0 > 0.03 && d < 0.015 && v > 0 && v < 0.5 * vf) }'
ok $? "neck follows the branch at fixed N = 32: moved $moves times, $1 -> $2 (the shape's neck: $3); max |v.n| $4 against $fixed with the neck left"

# A barrier below a fold from a scene just past it on the unstable side (where
# `continue ... folds=1` stops): Newton from there does not reach a stationary state at
# 0.99 rate_c, so the start is carried along the branch, back through the fold to the
# stable state, which equals the one the branch reaches from the stable side.
out=$(vf -e 'equilibrium v=0.4; resample N=48; set grading 0.5; set neck auto; set neck_density 10; set nmax 48; continue rate 0.6 ds=0.5 folds=1 fixed; barrier rate=0.561453 Lmax=9.6' 2>&1)
ls=$(printf '%s\n' "$out" | sed -n 's/^L_stable = //p')
led=$(printf '%s\n' "$out" | grep -c "its branch was followed there first")
ref=$(vf -e 'equilibrium v=0.4; resample N=48; set grading 0.5; set neck auto; set neck_density 10; set nmax 48; continue rate 0.561453 ds=0.5 fixed; show L' 2>&1 | sed -n 's/^L = \([^ ]*\).*/\1/p')
num "${ls:-0}" "${ref:-1}" 1e-8 && [ "$led" = 1 ]
ok $? "barrier from just past the fold: the start led back through it, L_stable = $ls (the stable branch: $ref)"

# A scene just past the fold of the v = 0.5 branch (the start of the two-thread sweep in
# tests/test_barrier_threads.sh too).
pre='equilibrium v=0.5 tol=1e-5; set nmax 43; resample N=43'
OMP_NUM_THREADS=1 vf -e "$pre; continue rate 2 ds=0.5 folds=1 fixed; save sweep0.vfs" > /dev/null 2>&1

# From the same scene just past the fold, at a rate between its own and the fold's,
# Newton reaches the unstable state (the saddle): the path runs down from it, and the
# barrier is the one from the stable state below (the branch from the equilibrium).
down=$(vf -e 'load sweep0.vfs; barrier rate=0.9675' 2>&1)
up=$(vf -e "$pre; continue rate 0.9675 ds=0.5 fixed; barrier rate=0.9675" 2>&1)
printf '%s\n%s\n' "$down" "$up" | awk '
  function abs(x) { return x < 0 ? -x : x }
  /the stationary state reached is the saddle/ { saddle++ }
  /^barrier = / { b[++nb] = $3 } /^barrier_error = / { e[++ne] = $3 }
  /^L_stable = / { s[++ns] = $3 } /^L_saddle = / { u[++nu] = $3 }
  END { exit !(saddle == 1 && nb == 2 && abs(b[1] - b[2]) <= 10 * (e[1] + e[2]) + 1e-10 &&
               abs(s[1] - s[2]) <= 1e-8 * s[2] && abs(u[1] - u[2]) <= 1e-8 * u[2]) }'
ok $? "barrier from the saddle (Newton from just past the fold at 0.9675): $(printf '%s\n' "$down" | sed -n 's/^barrier = //p'), from the stable state $(printf '%s\n' "$up" | sed -n 's/^barrier = //p')"

# Near the asymmetry's threshold the saddle lies within the path's first steps: a path
# of under five points has no halving estimate, so barrier runs it again with smaller
# steps until its error is within the tolerance (1e-6 relative).  The result agrees with a
# path of steps forty times smaller (ds=0.0005) to that tolerance; the single path of four
# points was 1.3e-3 off.
pre='equilibrium v=0.7; resample N=32; barrier asym rate=4.5; barrier asym rate=4.75'
near=$(vf -e "$pre; barrier asym rate=5" 2>&1 | tail -n 9)
fine=$(vf -e "$pre; barrier asym rate=5 ds=0.0005" 2>&1 | tail -n 9)
printf '%s\n%s\n' "$near" "$fine" | awk '
  function abs(x) { return x < 0 ? -x : x }
  /^barrier = / { b[++nb] = $3 } /^barrier_error = / { e[++ne] = $3 }
  /path points/ { p = $0; sub(/ path points.*/, "", p); sub(/.* /, "", p); n[++np] = p }
  END { exit !(nb == 2 && ne == 2 && n[1] + 0 >= 5 && e[1] > 0 && e[1] <= 1e-6 * b[1] &&
               abs(b[1] - b[2]) <= 1e-6 * b[2]) }'
ok $? "barrier asym at rate 5 (saddle near the start): $(printf '%s\n' "$near" | sed -n 's/^barrier = //p') +- $(printf '%s\n' "$near" | sed -n 's/^barrier_error = //p'), with steps of 0.0005: $(printf '%s\n' "$fine" | sed -n 's/^barrier = //p')"
# From the equilibrium at rate 0 Newton finds no state at rate 5: the symmetric branch is
# followed there first (N raised along it as its tail asks), and the asymmetric barrier is
# the one above within the two printed errors.
led=$(vf -e 'equilibrium v=0.7; resample N=32; barrier asym rate=5' 2>&1)
printf '%s\n%s\n' "$near" "$led" | awk '
  function abs(x) { return x < 0 ? -x : x }
  /^barrier = / { b[++nb] = $3 } /^barrier_error = / { e[++ne] = $3 }
  /its branch was followed there first/ { led++ }
  END { exit !(nb == 2 && ne == 2 && led == 1 && e[2] <= 1e-5 * b[2] &&
               abs(b[1] - b[2]) <= e[1] + e[2]) }'
ok $? "barrier asym rate=5 from the equilibrium: led along the branch, $(printf '%s\n' "$led" | sed -n 's/^barrier = //p')"

# The barrier's error in flow: barrier_error is the quadrature's estimate plus the
# resolution's (the integrand's change where N was raised, over each stretch by the tail,
# and the last point at 1.5 N).  At tol 1e-6 it must be within a factor 2 below and 10
# above the difference to tol 1e-8 (2.7e-3 on 144.17); at tol 1e-8 it is smaller.
OMP_NUM_THREADS=2 vf -e 'equilibrium v=0.2; resample N=64; set grading 0.8; set nmax 400; continue rate 0.16603 ds=0.5 fixed; save barrier02.vfs' > /dev/null 2>&1
b6=$(OMP_NUM_THREADS=2 vf -e 'load barrier02.vfs; set tol 1e-6; barrier rate=0.16603' 2>&1)
b8=$(OMP_NUM_THREADS=2 vf -e 'load barrier02.vfs; set tol 1e-8; barrier rate=0.16603' 2>&1)
printf '%s\n%s\n' "$b6" "$b8" | awk '
  function abs(x) { return x < 0 ? -x : x }
  /^barrier = / { b[++nb] = $3 } /^barrier_error = / { e[++ne] = $3 }
  /^barrier: error = quadrature .* \+ resolution / { r++ }
  END { d = abs(b[1] - b[2]); exit !(nb == 2 && ne == 2 && r == 2 && e[1] >= 0.5 * d && e[1] <= 10 * d && e[2] < e[1] / 3) }'
ok $? "barrier_error in flow (v = 0.2, 0.9 rate_c): $(printf '%s\n' "$b6" | sed -n 's/^barrier_error = //p') at tol 1e-6, $(printf '%s\n' "$b8" | sed -n 's/^barrier_error = //p') at 1e-8; the barriers $(printf '%s\n' "$b6" | sed -n 's/^barrier = //p') and $(printf '%s\n' "$b8" | sed -n 's/^barrier = //p')"

# A sphere's spectrum is empty, and says why.
out=$(vf -e 'sphere; spectrum' 2>&1); st=$?
is $st 0 "sphere; spectrum: exit 0"
printf '%s\n' "$out" | grep -q '^# no modes: at the sphere (v = 1) every perturbation keeps area and volume to first order'
ok $? "  the empty spectrum is explained"
is "$(printf '%s\n' "$out" | grep -c '^[0-9]')" 0 "  and has no rows"

# The history starts with the state the run starts from, and has a row at every output.
out=$(vf -e 'equilibrium v=0.9; show L; set rate 2; run 1 every=0.1; table history' 2>&1)
L0=$(printf '%s\n' "$out" | sed -n 's/^L = \([^ ]*\).*/\1/p')
is "$(printf '%s\n' "$out" | awk -F'\t' '$1 == "t" { h = 1; next } h { printf "%s ", $1 }')" "0 0.1 0.2 0.3 0.4 0.5 0.6 0.7 0.8 0.9 1 " "run 1 every=0.1: history rows at t = 0 and every multiple of 0.1"
is "$(printf '%s\n' "$out" | awk -F'\t' '$1 == "0" { print $2 }')" "$L0" "  the t = 0 row holds the equilibrium's L ($L0)"

# Below the prolate branch's reach: said in words, with v, and no uninitialised numbers.
for v in 0.001 0.05; do
  out=$(vf -e "equilibrium v=$v" 2>&1); st=$?
  is "$out" "-e:1: error: equilibrium: no converged prolate shape for v = $v: below v = 0.1, the smallest reduced volume the equilibrium's resolution (N <= 340 harmonics) reaches; thinner tubes need more harmonics" "equilibrium v=$v: the reach of the resolution, in words"
  is $st 3 "  exit 3 (numerical failure)"
  echo "$out" | grep -Eq 'e-[0-9]{3}|N=[0-9]{4}'; ok $((1 - $?)) "  no absurd residual or N"
done

done_testing
