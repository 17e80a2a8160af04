#!/bin/sh
# scripts/sweep: a parameter grid fanned out (in this shell, under xargs -P, under GNU
# parallel where it is installed, as a Slurm array run here task by task) and gathered into
# one TSV; its rows against the direct runs of the same commands.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
sweep=$TOP/scripts/sweep
# same FILE: FILE is the serial sweep's TSV (four rows and a header, byte for byte)
same() { [ "$(wc -l < "$1")" = 5 ] && cmp -s serial.tsv "$1"; }
export VESIFLOW OMP_NUM_THREADS=1
grid="v=0.9,0.8 rate=0,2"

# shellcheck disable=SC2086
"$sweep" --serial $grid > serial.tsv; st=$?
is "$st $(wc -l < serial.tsv)" "0 5" "serial: four points and a header"
is "$(cut -f1,2,9 serial.tsv | tr '\t\n' ' /')" "v rate status/0.9 0 ok/0.9 2 ok/0.8 0 ok/0.8 2 ok/" \
  "  in the grid's order, the first list slowest, each ok"
# the rows are the direct runs' values
direct=$($VESIFLOW -n -q -e 'equilibrium v=0.8; show e; set rate 2; stationary; show L R sigma0' |
  grep '^[A-Za-z0-9_]* = ' | sed 's/^\([^ ]* = [^ ]*\) .*/\1/')
row=$(awk -F'\t' '$1 == 0.8 && $2 == 2 { print "e = " $3; print "L = " $4; print "R = " $5; print "sigma0 = " $6 }' serial.tsv)
is "$row" "$direct" "  the row v=0.8 rate=2 is the direct run's e, L, R, sigma0"

# shellcheck disable=SC2086
"$sweep" --xargs -j 2 $grid > xargs.tsv
same xargs.tsv; ok $? "xargs -P 2: the same TSV"

if command -v parallel >/dev/null 2>&1; then
  # shellcheck disable=SC2086
  "$sweep" -j 2 -o parallel.tsv $grid
  same parallel.tsv; ok $? "GNU parallel -j 2 (and -o FILE): the same TSV"
else
  tap_n=$((tap_n + 1)); echo "ok $tap_n # SKIP GNU parallel is not installed"
fi

# the Slurm array job, its tasks run here one by one as Slurm would, then gathered
# shellcheck disable=SC2086
"$sweep" --slurm array.sh $grid 2> slurm.err
grep -q '^#SBATCH --array=1-4$' array.sh; ok $? "the array job has one task a point"
for i in 1 2 3 4; do SLURM_ARRAY_TASK_ID=$i sh array.sh; done
"$sweep" --gather array.sh.rows > slurm.tsv
same slurm.tsv; ok $? "its rows gathered: the same TSV"

# a point that fails keeps its row with the error, the others are computed, exit 1
"$sweep" --serial v=0.9,0.05 rate=0 > fail.tsv 2> fail.err; st=$?
is "$st $(awk -F'\t' 'NR == 2 { print $1, $NF }' fail.tsv)" "1 0.9 ok" "a failing point: exit 1, the good row kept"
awk -F'\t' 'NR == 3 && $1 == 0.05 && $NF ~ /error: equilibrium: no converged/' fail.tsv | grep -q .
ok $? "  the failed row says why ($(sed -n 3p fail.tsv | cut -c1-60)...)"
grep -q "1 of 2 points failed" fail.err; ok $? "  and the sweep says how many failed"

# bad grids and options
"$sweep" v 2> e1.txt; st=$?
is "$st $(cat e1.txt)" "2 sweep: 'v' is not NAME=V1,V2,..." "a grid entry without values"
"$sweep" -j 0 v=0.9 2> e2.txt; st=$?
is "$st $(cat e2.txt)" "2 sweep: -j 0: not a positive number of jobs" "-j 0"
"$sweep" -s nonexistent.vf v=0.9 2> e3.txt; st=$?
is "$st $(cat e3.txt)" "2 sweep: cannot read the script 'nonexistent.vf'" "a missing script"
done_testing
