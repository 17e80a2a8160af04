#!/bin/sh
# The saddle-node of the v = 0.3 prolate (L0/R0 = 24.5): continuation from the equilibrium
# through the fold onto the unstable branch, the fold found again at 1.5 N, and the
# square-root laws.  N = 48 against N = 72 (both from scripts/branch-recipe.vf's recipe); the
# converged values (N = 96 against 144, rate_c = 0.333793 to 2e-6) are in docs/validation.md.
# Then the v = 0.2 prolate at N = 64 against 96, with the signs of its marginal modes.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
vf() { "$VESIFLOW" -n -q "$@"; }
# rate_c and L_c printed by `fold`, then those of its second resolution: "r1 l1 r2 l2"
fold_pair() {
  printf '%s\n' "$out" | sed -n 's/^rate_c = \([^ ]*\) +- .*/\1/p; s/^L_c = \([^ ]*\) +- .*/\1/p;
    s/^  at N=[0-9]*: rate_c = \([^,]*\), L_c = \([^,]*\),.*/\1 \2/p'
}
# agree LO HI RTOL LTOL r1 l1 r2 l2: LO < r1 < HI, the rates and lengths within RTOL, LTOL
agree() {
  awk -v lo="$1" -v hi="$2" -v rt="$3" -v lt="$4" -v r1="$5" -v l1="$6" -v r2="$7" -v l2="$8" 'BEGIN {
    exit !(r1 > lo && r1 < hi && (r1 - r2) / r2 < rt && (r2 - r1) / r2 < rt &&
           (l1 - l2) / l2 < lt && (l2 - l1) / l2 < lt) }'
}
build=$(dirname "$VESIFLOW")
# about 12 s here, minutes under AddressSanitizer: the code paths are the unit tests' there
grep -q "^SANITIZER_FLAGS = -f" "$build/Makefile" 2>/dev/null && { echo "ok 1 # SKIP sanitizer build"; echo "1..1"; exit 0; }

out=$(vf -e 'equilibrium v=0.3; resample N=48; set grading 0.8; continue rate 2 ds=0.5 folds=1 asym fixed; table branch b.tsv; fold N=48; fit fold window=0.2; stationary' 2>&1)
ok $? "continuation through the fold, fold at 1.5 N, fit and Newton at the last point succeed"
# the last point (past the fold, under-resolved at N = 48: its nodes sit 4 % off the gauge's
# target spacing) is a stationary state as it is: Newton from it converges at once
its=$(printf '%s\n' "$out" | sed -n 's/^stationary: \([0-9]*\) iterations, residuals \([^ ]*\) .*/\1 \2/p')
printf '%s\n' "$its" | awk '{ exit !(NF == 2 && $1 <= 3 && $2 < 1e-4) }'
ok $? "stationary from the continuation's last point: iterations and first residual ($its)"
printf '%s\n' "$out" | grep -E '^(fold|rate_c|L_c|  at|\||  with)' | sed 's/^/# /'
# rate_c and L_c at N = 48 and at N = 72
set -- $(fold_pair)
agree 0.3 0.4 5e-3 1e-2 "$@"
ok $? "rate_c and L_c agree between N = 48 and N = 72 to 0.5 % and 1 % ($1, $2; $3, $4)"
# the square-root laws, each exponent 1/2 within the fit's own uncertainty
beta_l=$(printf '%s\n' "$out" | grep -A1 '^|L - L_c|' | sed -n 's/^  with the normal form.s correction: beta = \([^ ]*\) +- \([^ ]*\)$/\1 \2/p')
beta_g=$(printf '%s\n' "$out" | sed -n 's/^|lambda - lambda_c| = .* beta = \([^ ]*\) +- \([^ ]*\)$/\1 \2/p')
printf '%s\n' "$beta_l" | awk '{ exit !(NF == 2 && ($1 - 0.5) <= $2 && (0.5 - $1) <= $2 && $2 < 0.2) }'
ok $? "L: exponent 1/2 within the corrected fit's uncertainty ($beta_l)"
printf '%s\n' "$beta_g" | awk '{ exit !(NF == 2 && ($1 - 0.5) <= $2 && (0.5 - $1) <= $2 && $2 < 0.2) }'
ok $? "leading symmetric growth rate: exponent 1/2 within the fit's uncertainty ($beta_g)"
# the branch: L grows monotonically; past the fold the rate falls and the state is unstable
# with a positive leading symmetric growth rate; before it that rate is negative
grep -v '^#' b.tsv | awk -F'\t' 'NR > 1 { if ($10 == "fold") fold = 1; else if (!fold) { if (!($7 < 0)) bad = 1; if ($2 <= L) bad = 1 }
  else { past++; if (!($7 > 0) || $1 >= rf) bad = 1 } L = $2; if ($10 == "fold") rf = $1 }
  END { exit !(fold && past >= 1 && !bad) }'
ok $? "lambda_sym < 0 up to the fold, L increasing; past it lambda_sym > 0 and the rate falls"
# fold says when branch points lie above the fold it located (the tangent's zero depends on
# the Jacobian, the points do not): here none does, by the table, and fold says nothing
grep -v '^#' b.tsv | awk -F'\t' 'NR > 1 && $10 == "fold" { rc = $1 } NR > 1 { r[NR] = $1 } END {
  for (i in r) if (r[i] > rc * (1 + 1e-9)) exit 1; exit !(rc > 0) }'
above=$?
printf '%s\n' "$out" | grep -q 'rise above it\|lies .* above it'; said=$?
[ $above = 0 ] && [ $said = 1 ]
ok $? "no branch point above the located fold (by the table), and fold reports none"

# The fold solved for directly at the same N (fold N=48: the walk in L from the located
# fold, then Newton on the fold's equations) is the fold continuation located, the zero of
# the tangent's rate component: both are exact for the same discrete problem
out=$(vf -e 'equilibrium v=0.3; resample N=48; set grading 0.8; continue rate 2 ds=0.5 folds=1 fixed; show rate_c L_c; fold N=48' 2>&1)
set -- $(printf '%s\n' "$out" | sed -n '1,/^fold at/s/^\(rate_c\|L_c\) = \([^ ]*\) \(kappa\/(eta a^3)\|a\)$/\2/p') \
  $(printf '%s\n' "$out" | sed -n 's/^fold at N=48: rate_c = \([^,]*\), L_c = \([^,]*\),.*/\1 \2/p')
awk -v r1="$1" -v l1="$2" -v r2="$3" -v l2="$4" 'BEGIN {
  exit !(r1 > 0 && (r1 - r2) / r1 < 1e-9 && (r2 - r1) / r1 < 1e-9 && (l1 - l2) / l1 < 1e-6 && (l2 - l1) / l1 < 1e-6) }'
ok $? "fold solved for directly at N = 48: rate_c $3, L_c $4 against the located $1, $2"

# fold keep makes the fold the scene's state; stationary length=L holds the half-length and
# frees the rate, which reaches both sides of the fold from there (at a fixed rate near the
# fold Newton has two nearby solutions or none).  Both sides lie below rate_c, and Newton at
# the fixed rate found keeps the state where it is (L unchanged)
out=$(vf -e 'equilibrium v=0.3; resample N=48; set grading 0.8; continue rate 2 ds=0.5 folds=1 fixed; fold keep; show rate; stationary length=12.2; show rate; stationary; show L; stationary length=13.2; show rate L' 2>&1)
ok $? "fold keep, then stationary length= on both sides of the fold and stationary, succeed"
set -- $(printf '%s\n' "$out" | sed -n 's/^rate = \([^ ]*\).*/\1/p; s/^L = \([^ ]*\).*/\1/p') $(printf '%s\n' "$out" | sed -n 's/^stationary: \([0-9]*\) iterations, .*/\1/p' | sed -n 2p)
awk -v rc="$1" -v r1="$2" -v l1="$3" -v r2="$4" -v l2="$5" -v its="$6" 'BEGIN {
  d1 = (l1 - 12.2) / 12.2; d2 = (l2 - 13.2) / 13.2
  exit !(r1 < rc && r2 < rc && 1 - r1 / rc < 0.01 && 1 - r2 / rc < 0.01 && d1 * d1 < 1e-18 && d2 * d2 < 1e-18 && its <= 2) }'
ok $? "stable side at L = 12.2: rate $2, unstable side at L = 13.2: rate $4, both below rate_c = $1; Newton at the stable side's rate keeps L = $3 ($6 iterations)"

# The same fold with the resolution following the branch (continue ... refine): from
# N = 32 (tail 2e-5) N is raised by half whenever a point's tail passes 10 tol = 1e-5;
# the fold then agrees with the one found again at 1.5 N (its own N) to 2e-5 in the rate,
# where the fixed N = 48 branch above is off by 3e-3
out=$(vf -e 'equilibrium v=0.3; resample N=32; set grading 0.8; set tol 1e-6; continue rate 2 ds=0.5 folds=1 refine; show N; fold' 2>&1)
ok $? "continue refine from N = 32 through the fold, and fold, succeed"
printf '%s\n' "$out" | grep -E '^(N =|rate_c|L_c|  at|  \()' | sed 's/^/# /'
set -- $(printf '%s\n' "$out" | sed -n 's/^N = \([0-9]*\)$/\1/p; s/^rate_c = \([^ ]*\) +- .*/\1/p; s/^L_c = \([^ ]*\) +- .*/\1/p;
  s/^  at N=\([0-9]*\): rate_c = \([^,]*\), L_c = \([^,]*\),.*/\1 \2 \3/p')
awk -v n="$1" -v r1="$2" -v l1="$3" -v n2="$4" -v r2="$5" -v l2="$6" 'BEGIN {
  exit !(n > 48 && n2 >= n && (r1 - r2) / r2 < 2e-5 && (r2 - r1) / r2 < 2e-5 &&
         (l1 - l2) / l2 < 1e-3 && (l2 - l1) / l2 < 1e-3) }'
ok $? "refined fold: N = $1 at the end, rate_c $2 and L_c $3 against $5 and $6 at N = $4"

# The v = 0.4 prolate (L0/R0 = 13.6), a thin tube between end bulbs at its fold, with the
# gauge's neck term (set neck auto): continuation at N = 48 to the fold, then the fold solved
# for directly at N raised by half until two resolutions agree to 1e-5 in rate_c.  N = 48
# is far from converged (rate_c 0.5661, L_c 10.0), and the ladder 72, 108, 162, 243 walks to
# the fold of each N from the last one (0.9 in L from 108 to 162).  The converged fold,
# 0.569340013 at N = 365 (1.2e-9 from N = 243), is in docs/validation.md.
out=$(vf -e 'equilibrium v=0.4; resample N=48; set grading 0.5; set neck auto; continue rate 0.6 ds=0.5 folds=1 fixed; fold tol=1e-5 keep; fit fold lengths asym; spectrum asym n=2 noerror' 2>&1)
ok $? "v = 0.4: continuation at N = 48 through the fold, fold tol=1e-5 and fit fold lengths succeed"
printf '%s\n' "$out" | grep -E '^(fold at|rate_c|L_c|  at|  \()' | sed 's/^/# /'
# the ladder: N, rate_c, L_c of each resolution
ladder=$(printf '%s\n' "$out" | sed -n 's/^fold at N=\([0-9]*\): rate_c = \([^,]*\), L_c = \([^,]*\),.*/\1 \2 \3/p')
printf '%s\n' "$ladder" | awk '{ n[NR] = $1; r[NR] = $2; l[NR] = $3 }
  function ab(x) { return x < 0 ? -x : x }
  END {
    k = NR; if (k < 3) exit 1
    d1 = ab(r[k] - r[k-1]) / r[k]; d0 = ab(r[k-1] - r[k-2]) / r[k]
    exit !(n[k] >= 1.4 * n[k-1] && d1 < 1e-5 && d1 < d0 / 30 && ab(l[k] - l[k-1]) / l[k] < 1e-3 &&
           r[k] > 0.55 && r[k] < 0.59) }'
ok $? "v = 0.4: the last two resolutions agree in rate_c to 1e-5 and in L_c to 1e-3, 30 times closer than the two before ($(printf '%s\n' "$ladder" | tail -n 3 | tr '\n' ';'))"
# The square-root laws at the converged fold (N = 243) from fixed-length pairs on its two
# sides, L_c (1 -+ d), d = 0.001 .. 0.032 (fit fold lengths): the exponents of L - L_c and of
# the leading symmetric growth rate against 1 - rate/rate_c are 1/2 within their errors.
pairs() { printf '%s\n' "$out" | sed -n "s/^|$1| ~ (1 - rate\/rate_c)^nu from the pair means: nu = \([^ ]*\) +- \([^ ]*\) .*/\1 \2/p"; }
nl=$(pairs 'L - L_c')
ng=$(pairs 'lambda_sym')
printf '%s\n' "$out" | grep -A7 '^fit fold lengths' | sed 's/^/# /'
printf '%s\n' "$nl" | awk '{ d = $1 - 0.5; if (d < 0) d = -d; exit !(NF == 2 && d <= $2 && $2 < 0.01) }'
ok $? "v = 0.4, N = 243: |L - L_c| ~ (1 - rate/rate_c)^nu, nu = 1/2 within its error ($nl)"
printf '%s\n' "$ng" | awk '{ d = $1 - 0.5; if (d < 0) d = -d; exit !(NF == 2 && d <= $2 && $2 < 0.01) }'
ok $? "v = 0.4, N = 243: leading symmetric growth rate ~ (1 - rate/rate_c)^nu, nu = 1/2 within its error ($ng)"
# and the asymmetric modes decay at the six stable-side states and at the fold itself (the
# paper's claim for v <= 0.5)
la=$(printf '%s\n' "$out" | awk -F'\t' '$4 == "asym" && $5 == "shape" { print $2; exit }')
las=$(printf '%s\n' "$out" | awk -F'\t' '/^fit fold lengths/ { on = 1; next } on && NF == 8 && $1 != "d" { printf "%s ", $8 } /^\|/ { on = 0 }')
printf '%s\n' "$out" | grep -q '^lambda_asym < 0 at 6 of the 6 stable-side states$' &&
  awk -v x="$la" 'BEGIN { exit !(x < 0 && x > -1e-3) }'
ok $? "v = 0.4, N = 243: leading asymmetric growth rate negative at L_c (1 - d), d = 0.001 .. 0.032 ($las) and at the fold ($la)"

# The v = 0.2 prolate (L0/R0 = 55.8): the fold at N = 64 against N = 96, the leading
# growth rates along the branch (paper section 2.2: the symmetric one vanishes like
# sqrt(1 - rate/rate_c), the asymmetric one stays negative up to the fold)
# (on past the fold to 1 - rate/rate_c = 0.05 on the unstable branch, for the half-width)
out=$(vf -e 'equilibrium v=0.2; resample N=64; set grading 0.8; continue rate 2 ds=0.5 folds=1 beyond=0.05 asym fixed; table branch b2.tsv; fold N=64; fit fold window=0.2' 2>&1)
ok $? "v = 0.2: continuation through the fold, fold at 1.5 N and fit succeed"
printf '%s\n' "$out" | grep -E '^(rate_c|L_c|  at|\||  with|half)' | sed 's/^/# /'
set -- $(fold_pair)
agree 0.15 0.25 1e-4 1e-3 "$@"
ok $? "v = 0.2: rate_c and L_c agree between N = 64 and N = 96 to 1e-4 and 1e-3 ($1, $2; $3, $4)"
# the leading-order fits over the window are biased by the next order (0.41 for L, 0.58
# for lambda); the fits with the normal form's correction are the test
corrected() { printf '%s\n' "$out" | grep -A1 "$1" | sed -n 's/^  with the normal form.s correction: beta = \([^ ]*\) +- \([^ ]*\)$/\1 \2/p'; }
beta_l=$(corrected '^|L - L_c|')
beta_g=$(corrected '^|lambda - lambda_c|')
printf '%s\n' "$beta_l" | awk '{ exit !(NF == 2 && ($1 - 0.5) <= $2 && (0.5 - $1) <= $2 && $2 < 0.05) }'
ok $? "v = 0.2: L - L_c with exponent 1/2 within the corrected fit's uncertainty ($beta_l)"
printf '%s\n' "$beta_g" | awk '{ exit !(NF == 2 && ($1 - 0.5) <= $2 && (0.5 - $1) <= $2 && $2 < 0.05) }'
ok $? "v = 0.2: leading symmetric growth rate vanishes with exponent 1/2 within the corrected fit's uncertainty ($beta_g)"
# the half-width between the stable and unstable branch at equal rate: A x^(1/2) (1 + O(x)),
# with neither L_c nor lambda_c in it (each side paired with the other's interpolant: the
# mean of the two, the error with half their difference)
width() { printf '%s\n' "$out" | sed -n "s/^half-width |$1.* beta = \([^ ]*\) +- \([^ ]*\) (\([0-9]*\) and [0-9]* pairs.*/\1 \2 \3/p"; }
wl=$(width L_u)
wg=$(width lambda_u)
printf '%s\n' "$wl" | awk '{ exit !(NF == 3 && ($1 - 0.5) <= 2 * $2 && (0.5 - $1) <= 2 * $2 && $2 < 0.05 && $3 >= 10) }'
ok $? "v = 0.2: half-width in L with exponent 1/2 within twice its uncertainty (beta, error, pairs: $wl)"
printf '%s\n' "$wg" | awk '{ exit !(NF == 3 && ($1 - 0.5) <= 2 * $2 && (0.5 - $1) <= 2 * $2 && $2 < 0.05 && $3 >= 10) }'
ok $? "v = 0.2: half-width in lambda_sym with exponent 1/2 within twice its uncertainty ($wg)"
grep -v '^#' b2.tsv | awk -F'\t' 'NR > 1 && !fold { n++; if (!($8 < 0)) bad = 1; if ($10 == "fold") fold = 1 }
  END { exit !(fold && n >= 10 && !bad) }'
ok $? "v = 0.2: the leading asymmetric growth rate is negative at every branch point up to the fold"

# The v = 0.2 fold converged in N to 1e-10 (fold tol=): the located fold solved for at
# N = 64, then 96, 144 and 216, by half each time; once the last two differences predict
# the rung at 216 within tol/4 (they fall from 5e-8 to 3e-10), a raise by a quarter only
# (270) has to confirm it, and the stop is still its measured difference.
out=$(vf -e 'equilibrium v=0.2; resample N=64; set grading 0.8; set nmax 400; continue rate 2 ds=0.5 folds=1 fixed; fold tol=1e-10' 2>&1)
ok $? "v = 0.2: fold tol=1e-10 succeeds"
printf '%s\n' "$out" | grep -E '^(fold at|rate_c|L_c|  \()' | sed 's/^/# /'
ladder=$(printf '%s\n' "$out" | sed -n 's/^fold at N=\([0-9]*\): rate_c = \([^,]*\), L_c = \([^,]*\),.*/\1 \2 \3/p')
err=$(printf '%s\n' "$out" | sed -n 's/^rate_c = \([^ ]*\) +- \([^ ]*\)$/\1 \2/p')
printf '%s\n' "$ladder" | awk -v e="$err" '{ n[NR] = $1; r[NR] = $2; l[NR] = $3 }
  END {
    split(e, x, " ")
    exit !(NR == 5 && n[1] == 64 && n[2] == 96 && n[3] == 144 && n[4] == 216 && n[5] == 270 &&
           x[2] < 1e-10 * x[1] && x[1] == r[5] && r[5] == r[4] && l[5] == l[4]) }'
ok $? "v = 0.2: ladder 64, 96, 144, 216 and a quarter to 270, last difference below 1e-10 ($(printf '%s\n' "$ladder" | cut -d' ' -f1 | tr '\n' ' ')| $err)"
done_testing
