# e(v) = E/(8 pi kappa) of the equilibrium branches, from the table written by
# tests/table_equilibria (columns: branch v e sigma p L R Rmax L/R N residual).
# Usage: gnuplot -e "table='docs/equilibria.tsv'; out='docs/equilibria.png'" scripts/plot-equilibria.gp
if (!exists("table")) table = 'docs/equilibria.tsv'
if (!exists("out")) out = 'docs/equilibria.png'
set terminal pngcairo size 1100,500 font ",11"
set output out
set datafile separator "\t"
set multiplot layout 1,2
set xlabel "reduced volume v"
set ylabel "e = E / (8 pi kappa)"
set key top right
set grid
set title "Equilibrium branches"
set logscale y
set yrange [0.9:30]
plot "< grep '^prolate' ".table u 2:3 w lp pt 7 ps 0.5 lc rgb "#1f77b4" t "prolate", \
     "< grep '^oblate' ".table u 2:3 w lp pt 5 ps 0.5 lc rgb "#d62728" t "oblate / discocyte", \
     "< grep '^stomatocyte' ".table u 2:3 w lp pt 9 ps 0.7 lc rgb "#2ca02c" t "stomatocyte"
set title "Crossings: prolate/oblate 0.651, oblate/stomatocyte 0.591"
unset logscale y
set xrange [0.5:0.75]
set yrange [1.6:2.2]
replot
unset multiplot
