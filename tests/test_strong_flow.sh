#!/bin/sh
# Area and volume are conserved while a v = 0.4 prolate is pulled apart by a flow
# of seven times its critical rate (rate_c = 0.566 in a units, see docs/validation.md): the
# paper's criterion is a drift below 1e-7.  The shape outgrows its harmonics
# between outputs (N 48 -> ~94 within one output interval), so this also checks
# that the resolution follows the shape at every accepted step and not only at
# output times: with N raised at outputs only, this run lost area beyond 1e-7 at
# t = 0.20.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
vf() { "$VESIFLOW" -n -q "$@"; }

out=$(vf -e 'equilibrium v=0.4; show L; resample N=48; set grading 0.8; set rate 4; run 0.22; table history h.tsv; show L N' 2>&1)
ok $? "run at rate 4 to t = 0.22 succeeds"
printf '%s\n' "$out" | sed -n 's/^/# /p'
L0=$(printf '%s\n' "$out" | sed -n 's/^L = \([^ ]*\).*/\1/p' | sed -n 1p)
L1=$(printf '%s\n' "$out" | sed -n 's/^L = \([^ ]*\).*/\1/p' | sed -n 2p)
N1=$(printf '%s\n' "$out" | sed -n 's/^N = //p')
awk -v a="$L0" -v b="$L1" 'BEGIN { exit !(b > 1.02 * a) }'; ok $? "the vesicle elongates: L $L0 -> $L1"
awk -v n="$N1" 'BEGIN { exit !(n >= 60) }'; ok $? "N raised from 48 within one output interval (N = $N1)"
grep -v '^#' h.tsv | awk -F'\t' 'NR > 1 { n++; if (!($7 < 1e-7 && $8 < 1e-7)) bad = 1 } END { exit !(n == 2 && !bad) }'
ok $? "area and volume drift below 1e-7 ($(grep -v '^#' h.tsv | awk -F'\t' 'NR > 1 { print $7, $8 }'))"
# the run reports the same drift in its summary line
printf '%s\n' "$out" | grep -q '^run: t=0.22 .* drift area=[0-9.]*e-\(0[89]\|1[0-9]\) volume=[0-9.]*e-\(0[89]\|1[0-9]\)'
ok $? "summary line reports the drift below 1e-7"
done_testing
