#!/bin/sh
# Accurate by default: the commands a new user types first, with no settings, against
# an independent reference (the energy minimiser, a finer resolution, the continuation),
# and the warnings of a resolution held low on purpose.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
vf() { "$VESIFLOW" -n -q "$@"; }
# the value of NAME in show's output, without its unit
val() { printf '%s\n' "$1" | sed -n "s/^$2 = //p" | tail -1 | sed 's/^\([-+]\{0,1\}[0-9][-+0-9.e]*\) [^ ].*/\1/'; }
lt() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a + 0 < b + 0) }'; }
absdiff() { awk -v a="$1" -v b="$2" 'BEGIN { d = a - b; if (d < 0) d = -d; printf "%.3g", d }'; }

# relax from a spheroid reaches the equilibrium (the energy minimiser) to 1e-8 in e;
# at the default N = 16 it used to stop at t = 0 with a drift.
eq=$(vf -e 'equilibrium v=0.8; show e')
out=$(vf -e 'spheroid v=0.8; relax; show e N resolution' 2>&1)
d=$(absdiff "$(val "$out" e)" "$(val "$eq" e)")
lt "$d" 1e-8; ok $? "spheroid v=0.8; relax: e = $(val "$out" e), the minimiser's $(val "$eq" e), |diff| = $d"
printf '%s\n' "$out" | grep -q '^resolution = N=.*grading'; ok $? "show resolution says what was chosen: $(val "$out" resolution | cut -c1-60)"

# stationary raises N until max |v.n| <= tol, no warning (v = 0.9 at a high rate)
out=$(vf -e 'equilibrium v=0.9; continue rate 200; stationary; show vn N' 2>&1)
vn=$(val "$out" vn)
lt "$vn" 1e-8; ok $? "continue rate 200; stationary: max |v.n| = $vn at N = $(val "$out" N)"
printf '%s\n' "$out" | grep -q warning; is $? 1 "no warning once resolved"
# ... and says so, naming the state and the fix, where nmax holds it low
out=$(vf -e 'equilibrium v=0.9; set nmax 12; set rate 200; stationary' 2>&1)
printf '%s\n' "$out" | grep -q 'warning: stationary: max |v.n| = .* under-resolved (N is at nmax: set nmax)'
ok $? "under-resolved on purpose (nmax 12): the warning names max |v.n| and the fix"

# the same state from two warm starts agrees within the printed tolerance: stationary
# after continue (N chosen by the branch) against stationary from the equilibrium
a=$(vf -e 'equilibrium v=0.7; set rate 4; stationary; show L')
b=$(vf -e 'equilibrium v=0.7; equilibrium v=0.9; equilibrium v=0.7; continue rate 4; stationary; show L')
d=$(absdiff "$(val "$a" L)" "$(val "$b" L)")
lt "$d" 1e-8; ok $? "v=0.7 at rate 4 from two histories: L = $(val "$a" L), $(val "$b" L)"

# a loaded shape (no known history): Newton at rate 200 fails, the rate at which its
# half-length is stationary is found (0, an equilibrium) and the branch followed from it
a=$(vf -e 'equilibrium v=0.9; continue rate 200; stationary; show L')
w=$(mktemp -d); trap 'rm -rf "$w"' EXIT
b=$("$VESIFLOW" -n -e "equilibrium v=0.9; save $w/e.vf; load $w/e.vf; set rate 200; stationary; show L" 2>&1)
printf '%s\n' "$b" | grep -q 'following the branch from rate 0 to 200'
ok $? "stationary from a loaded equilibrium at rate 200 follows the branch from rate 0"
d=$(absdiff "$(val "$a" L)" "$(val "$b" L)")
lt "$d" 1e-8; ok $? "  the same state as continue; stationary: L = $(val "$b" L), $(val "$a" L)"

# stability labels say what was computed
out=$(vf -e 'equilibrium v=0.9; continue rate 3; table branch')
printf '%s\n' "$out" | awk -F'\t' 'NF >= 11 && $1 != "rate" { n++; if ($9 != "stable_sym") bad = 1 } END { exit bad || n < 2 }'
ok $? "continue without asym labels its points stable_sym"
out=$(vf -e 'equilibrium v=0.9; continue rate 3 asym; table branch')
printf '%s\n' "$out" | awk -F'\t' 'NF >= 11 && $1 != "rate" { n++; if ($9 != "stable") bad = 1 } END { exit bad || n < 2 }'
ok $? "with asym, stable"

# an equilibrium from a warm start that changes no resolution still has an error estimate
out=$(vf -e 'equilibrium v=0.7; equilibrium v=0.9')
printf '%s\n' "$out" | tail -1 | grep -q '(error 0.0e+00)'; is $? 1 "warm-started equilibrium: $(printf '%s\n' "$out" | tail -1 | sed 's/.*(error/(error/; s/).*/)/')"

# settings by hand are overrides, kept; auto gives the choice back
out=$(vf -e 'equilibrium v=0.9; set grading 0.3; stationary; show grading resolution')
is "$(val "$out" grading)" "0.3" "set grading by hand is kept"
printf '%s\n' "$out" | grep -q '^resolution = .*set by hand'; ok $? "and show resolution says so"
out=$(vf -e 'set grading 0.3; set grading auto; show grading')
printf '%s\n' "$out" | grep -q '^grading = auto'; ok $? "set grading auto"
out=$(vf -e 'set grading x' 2>&1)
printf '%s\n' "$out" | grep -q "grading x: .*(or auto)"; ok $? "bad grading named: $out"
# a branch whose N reaches nmax with the tail above its goal says so once, where it starts
# (v = 0.6 to rate 1.5 with nmax 40: the tail passes 1e-7 at rate 1.23; N = 57 and up
# resolves it)
out=$(vf -e 'equilibrium v=0.6; set nmax 40; continue rate 1.5' 2>&1)
n=$(printf '%s\n' "$out" | grep -c 'warning: continue: from rate=.* under-resolved: coefficient tail .* at N=40 (nmax)')
is "$n" 1 "continue at nmax 40: the under-resolved points are said once ($(printf '%s\n' "$out" | grep -o 'from rate=[^)]*)'))"
out=$(vf -e 'equilibrium v=0.6; continue rate 1.5' 2>&1)
printf '%s\n' "$out" | grep -q 'under-resolved'; is $? 1 "  and not at the default nmax"
# the fold from the equilibrium with no settings: exactly one fold, rate_c against the
# converged value of the fold ladder to tol 1e-10 at N = 216 (docs/validation.md, Folds: 0.1844815137).
# Seconds here, minutes under AddressSanitizer: there the unit tests cover the paths.
build=$(dirname "$VESIFLOW")
if grep -q "^SANITIZER_FLAGS = -f" "$build/Makefile" 2>/dev/null; then
  echo "ok $((tap_n + 1)) # SKIP sanitizer build"; tap_n=$((tap_n + 1))
else
  out=$(vf -e 'equilibrium v=0.2; continue rate 100; fold' 2>&1)
  nf=$(printf '%s\n' "$out" | sed -n 's/^continue: [0-9]* points, \([0-9]*\) folds*,.*/\1/p')
  rc=$(printf '%s\n' "$out" | sed -n 's/^rate_c = \([^ ]*\) +- .*/\1/p')
  d=$(absdiff "$rc" 0.1844815137)
  [ "$nf" = 1 ] && lt "$d" 1e-9
  ok $? "v=0.2, continue rate 100; fold with no settings: $nf fold, rate_c = $rc ($d from the converged)"
  # v = 0.4: the tube's necks are what the graded profiles resolve worst; the gauge takes
  # the local profile along the branch (gauge.h), and the fold converges in N as at v = 0.2
  out=$(vf -e 'equilibrium v=0.4; continue rate 100; fold; show resolution' 2>&1)
  nf=$(printf '%s\n' "$out" | sed -n 's/^continue: [0-9]* points, \([0-9]*\) folds*,.*/\1/p')
  rc=$(printf '%s\n' "$out" | sed -n 's/^rate_c = \([^ ]*\) +- .*/\1/p')
  lc=$(printf '%s\n' "$out" | sed -n 's/^L_c = \([^ ]*\) +- .*/\1/p')
  d=$(absdiff "$rc" 0.5693400133); dl=$(absdiff "$lc" 12.48822249)
  [ "$nf" = 1 ] && lt "$d" 1e-9 && lt "$dl" 1e-4 &&
    printf '%s\n' "$out" | grep -q '^resolution = .*the local profile of the shape'
  ok $? "v=0.4, continue rate 100; fold with no settings: $nf fold, rate_c = $rc ($d from the converged), L_c = $lc ($dl), in the local profile"
  # relax at 0.95 rate_c (v = 0.4): the soft mode near the fold decays at 0.04 per unit
  # time, which is no floor of the truncation (the velocity at 1.5 N agrees), so N is not
  # raised for it; the drift stays within the budget over the whole relaxation, and the
  # state it reaches is the branch's at that rate (continuation and Newton, another method)
  out=$(vf -e 'equilibrium v=0.4; set rate 0.5409; relax; show L vn' 2>&1)
  ref=$(vf -e 'equilibrium v=0.4; continue rate 0.5409; stationary; show L' 2>&1)
  l=$(val "$out" L); lr=$(val "$ref" L); d=$(absdiff "$l" "$lr")
  drift=$(printf '%s
' "$out" | sed -n 's/^relax: t=.* drift area=\([^ ]*\) volume=\([^ ]*\) .*/\1 \2/p')
  lt "$d" 1e-7 && lt "$(val "$out" vn)" 1e-6 &&
    printf '%s\n' "$drift" | awk '{ exit !(NF == 2 && $1 < 1e-7 && $2 < 1e-7) }' &&
    ! printf '%s\n' "$out" | grep -q 'stopped falling'
  ok $? "relax at 0.95 rate_c (v=0.4): L = $l, the branch's $lr; drift $drift; no floor raise"
fi
done_testing
