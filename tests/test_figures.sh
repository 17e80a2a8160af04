#!/bin/sh
# scripts/figures in its quick mode (coarse grids, short runs, low tolerances, into a
# scratch directory): every figure, the flow figures of docs/figures/ and those of the
# older scripts (plot-branches, plot-modes, plot-equilibria), is made the same way as for
# docs/, so a change that breaks a figure's commands or its gnuplot script fails here.  The numbers of the quick
# runs are not converged; what is checked is what holds at any resolution.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
if ! command -v gnuplot >/dev/null 2>&1; then echo "1..0 # SKIP gnuplot is not installed"; exit 0; fi
export VESIFLOW OMP_NUM_THREADS=2
mkdir -p figs
VF_FIGURES_QUICK=1 VF_FIGURES_OUT=$PWD/figs "$TOP/scripts/figures" > figures.log 2>&1
st=$?
sed 's/^/# /' figures.log
is "$st" 0 "scripts/figures (quick), every figure: exit status"
for f in flow-vz flow-edge elongation flow-profile slowdown kantsler v077-states v077-flow v077-elongation \
  branches fold-shapes modes equilibria; do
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
# the older figure scripts' tables: their columns, and numbers that hold at the quick
# resolution.  branches: the v = 0.2 fold converged in N to the quick mode's tol 1e-5
# against the ladder to 1e-8 of docs/validation.md (rate_c = 0.1844815137 kappa/(eta a^3)),
# and the saddle-node's exponent 1/2 of |L - L_c|.
is "$(head -1 figs/folds.tsv)" "$(printf 'v\tL0/R0\tN\trate_c_a\trate_c_R0\trate_c_error\tL_c/L0\tnu_L\tnu_L_err\tnu_lambda\tnu_lambda_err\tasym_stable\tseconds')" \
  "  branches: folds.tsv columns"
awk -F'\t' 'NR == 2 { d = $4 / 0.1844815137 - 1; e = $8 - 0.5; ok = $1 == 0.2 && d * d < 1e-10 && e * e < 1e-6 && $12 == "6/6" }
  END { exit !(NR == 2 && ok) }' figs/folds.tsv
ok $? "  branches: v = 0.2 rate_c within 1e-5 of 0.1844815137, nu_L = 1/2 to 1e-3, asym stable 6/6"
# modes: the same fold, lambda_sym rising through it (A > 0) and lambda_asym negative there (c0 < 0)
is "$(head -1 figs/modes.tsv)" "$(printf 'quantity\tvalue\terror\twindow\tpoints\tnote')" "  modes: modes.tsv columns"
awk -F'\t' '$1 == "rate_c_a" { d = $2 / 0.1844815137 - 1; r = d * d < 1e-10 } $1 == "A" { a = $2 > 0 } $1 == "c0" { c = $2 < 0 }
  END { exit !(r && a && c) }' figs/modes.tsv
ok $? "  modes: rate_c within 1e-5 of 0.1844815137, A > 0, c0 < 0"
# equilibria: e >= 1 on every branch (the Willmore bound of a closed surface), and the
# prolate/oblate crossing (linear between the quick table's points 0.05 apart) within 0.01
# of Seifert, Berndl & Lipowsky 1991's 0.652
is "$(head -1 figs/equilibria.tsv)" "$(printf 'branch\tv\te\tsigma\tp\tL\tR\tRmax\tL/R\tN\tresidual')" \
  "  equilibria: equilibria.tsv columns"
awk -F'\t' '/^(prolate|oblate|stomatocyte)\t/ { n++; if (!($3 >= 1)) bad++ }
  $1 == "prolate" { p[$2] = $3 } $1 == "oblate" { o[$2] = $3 }
  END { for (v in p) if (v in o) { d = p[v] - o[v]
      for (w in p) if ((w in o) && w - v > 0.049 && w - v < 0.051 && d * (p[w] - o[w]) < 0) x = v + (w - v) * d / (d - p[w] + o[w]) }
    exit !(n > 20 && !bad && x > 0.642 && x < 0.662) }' figs/equilibria.tsv
ok $? "  equilibria: e >= 1 everywhere, the prolate/oblate crossing within 0.01 of 0.652"
done_testing
