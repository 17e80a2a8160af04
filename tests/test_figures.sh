#!/bin/sh
# scripts/figures in its quick mode (coarse grids, short runs, into a scratch directory):
# every figure of the script is made the same way as for docs/figures/, so a change that
# breaks a figure's commands or its gnuplot script fails here.  The numbers of the quick
# runs are not converged; what is checked is what holds at any resolution.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
if ! command -v gnuplot >/dev/null 2>&1; then echo "1..0 # SKIP gnuplot is not installed"; exit 0; fi
export VESIFLOW OMP_NUM_THREADS=2
mkdir -p figs
VF_FIGURES_QUICK=1 VF_FIGURES_OUT=$PWD/figs "$TOP/scripts/figures" flow-vz flow-edge elongation kantsler v077 > figures.log 2>&1
st=$?
sed 's/^/# /' figures.log
is "$st" 0 "scripts/figures (quick) flow-vz flow-edge elongation kantsler v077: exit status"
for f in flow-vz flow-edge elongation flow-profile slowdown kantsler v077-states v077-flow v077-elongation; do
  [ -s "figs/$f.png" ] && [ "$(head -c 4 "figs/$f.png" | tail -c 3)" = PNG ]
  ok $? "  $f.png written"
done
# the prepared v = 0.77 state has the half-length asked for, and the meridian tables close
# at the axis (the first and last nodes near rho = 0)
grep -q '^pull: held at L = 3.6 ' figs/v077.txt
ok $? "  v077: the prepared state is held at L = 3.6 R0"
grep -v '^#' figs/v077-prepared.tsv | awk -F'\t' 'NR == 2 { a = $2 } END { exit !(a < 0.1 && $2 < 0.1) }'
ok $? "  v077: the prepared meridian runs from pole to pole"
# the run's history starts at the prepared state (L = 3.6 at t = 0) and keeps its drift
grep -v '^#' figs/v077-elongation.tsv | awk -F"\t" 'NR == 2 { d = $2 - 3.6; ok = ($1 == 0 && d < 1e-6 && d > -1e-6) } NR > 1 && ($7 > 1e-7 || $8 > 1e-7) { ok = 0 } END { exit !ok }'
ok $? "  v077: the run's history starts at L = 3.6, area and volume drift below 1e-7"
# the flow table: every cell's speed finite, the cells inside marked
grep -v '^#' figs/v077-flow.tsv | awk -F'\t' 'NR > 1 { n++; if ($5 != $5 + 0) bad++; if ($8 == 1) in_++ } END { exit !(n == 64 && !bad && in_ > 0) }'
ok $? "  v077: the flow table has 8 x 8 finite cells, some inside the membrane"
done_testing
