#!/bin/sh
# `watch` under tmux: the dashboard frame, the meridian in braille cells, the progress
# bar, p (pause: t stays), i (interrupt: the prompt returns, the state is kept); Ctrl-C
# during a plain run and at the prompt; q (line mode); the fallback to line mode
# without a terminal; the autosave on interrupt and after a kill -9, and `resume`
# reaching the same final shape as an uninterrupted run.  The tmux part is skipped
# without tmux.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
V=$VESIFLOW
OPENBLAS_NUM_THREADS=1
export OPENBLAS_NUM_THREADS
# tol 1e-11: steps small enough that the runs below last seconds of wall time (run 0.3
# takes 3.7 s on an idle machine; at the default tol it took 0.8 s and ended before the
# interrupts the test sends)
scene='equilibrium v=0.9; set rate 1; set tol 1e-11'

# ---- line mode: standard output is not a terminal ----
echo "$scene; watch run 0.04 every=0.02" | $V -n > lm.out 2> lm.err
grep -q '^<stdin>:1: note: watch: no dashboard (standard output is not a terminal): progress on standard error$' lm.err
ok $? "watch without a terminal says so"
grep -q '^run: t=0.04 of 0.04 (100%) L=.* N=[0-9]* ETA 0s$' lm.err; ok $? "  and prints line-mode progress on stderr"
grep -q '^run: t=0.04 steps=' lm.out; ok $? "  and runs the command"
grep -q 'nan' lm.err; ok $((1 - $?)) "  no NaN in the progress lines"

# ---- autosave on interrupt, load, resume ----
$V -n -e "$scene; run 0.3 every=0.02; save full.vf; table history full.tsv" > full.out 2>&1
ok $? "uninterrupted run"
$V -n -e "$scene; set autosave 0.5; set autosave_file int.vf; run 0.3 every=0.02" > int.out 2> int.err &
pid=$!
i=0
while [ ! -s int.vf ] && [ $i -lt 300 ]; do sleep 0.1; i=$((i + 1)); done
sleep 0.5
kill -INT $pid
wait $pid; st=$?
is "$st" 3 "an interrupted run exits with the numeric status"
grep -q '^-e:1: note: autosave: int.vf (resume continues the command)$' int.err; ok $? "  the autosave is written on interrupt"
grep -q '^resume = run$' int.vf && grep -q '^table history ' int.vf && grep -q '^table reference ' int.vf
ok $? "  it records the command to resume, the history and the reference shape"
t_int=$(sed -n 's/^t = \([^ ]*\).*/\1/p' int.vf)
$V -n -e 'load int.vf; show t' > load.out 2>&1
tl=$(sed -n 's/^t = \([^ ]*\).*/\1/p' load.out)
awk -v a="$t_int" -v b="$tl" 'BEGIN { exit !(a > 0 && a < 0.3 && b > 0 && b < 0.3) }'; ok $? "  load restores t ($tl)"
$V -n -e 'load int.vf; resume; show t; save resumed.vf; table history' > resumed.out 2>&1; ok $? "resume in a fresh session"
grep -q '^t = 0.3 eta a^3/kappa$' resumed.out; ok $? "  reaches the original end t = 0.3"
# max |difference| of the coefficients j P_j Z_j of two state files
cmp_states() {
  awk '/^table / { tab = 1 } /^end$/ { tab = 0 } FNR == 1 { f++; tab = 0 }
       !tab && NF == 3 && $1 ~ /^[0-9]+$/ {
         if (f == 1) { p[$1] = $2; z[$1] = $3 }
         else { d = $2 - p[$1]; if (d < 0) d = -d; if (d > m) m = d
                d = $3 - z[$1]; if (d < 0) d = -d; if (d > m) m = d; n++ } }
       END { printf "%.2e %d\n", m, n }' "$1" "$2"
}
d=$(cmp_states full.vf resumed.vf)
echo "# interrupted at t=$t_int, resumed: max coefficient difference, count: $d"
awk -v d="${d% *}" -v n="${d#* }" 'BEGIN { exit !(d <= 1e-8 && n > 10) }'
ok $? "  final shape agrees with the uninterrupted run to 1e-8 ($d)"
# the history rows fall at the same times as in the uninterrupted run
tab=$(printf '\t')
sed -n "/^t${tab}L/,\$p" resumed.out | cut -f1 > resumed.t
grep -v '^#' full.tsv | cut -f1 > full.t # the rows after the units line
is "$(cat resumed.t)" "$(cat full.t)" "  history rows at the same times, none lost"

# kill -9 with a short autosave interval: the periodic autosave survives
$V -n -e "$scene; set autosave 0.5; set autosave_file k9.vf; run 0.3 every=0.02" > k9.out 2>&1 &
pid=$!
i=0
while [ ! -s k9.vf ] && [ $i -lt 300 ]; do sleep 0.1; i=$((i + 1)); done
sleep 1
kill -9 $pid
wait $pid 2>/dev/null
tail -n 1 k9.vf | grep -qx end; ok $? "after kill -9 the autosave is complete (written atomically)"
$V -n -e 'load k9.vf; resume; show t; save k9-resumed.vf' > k9r.out 2>&1; ok $? "  load and resume the periodic autosave"
d=$(cmp_states full.vf k9-resumed.vf)
echo "# after kill -9: max coefficient difference, count: $d"
awk -v d="${d% *}" 'BEGIN { exit !(d <= 1e-8) }'; ok $? "  same final shape to 1e-8 ($d)"
$V -n -e 'set autosave 0; sphere; step 0.01' > /dev/null 2>&1
[ ! -e vesiflow-autosave.vf ]; ok $? "set autosave 0: no autosave"

# resume of a continuation keeps `refine` (N follows the branch: 10 -> 23 here); a file
# without resume.refine (written before it was kept) resumes at fixed N
$V -n -q -e 'equilibrium v=0.9; resample N=10; set tol 1e-6; save c.vf' > /dev/null 2>&1
sed '/^# j P_j Z_j/i resume = continue\nresume.rate_end = 2\nresume.ds = 1\nresume.folds = 0\nresume.asym = 0\nresume.refine = 1' c.vf > c1.vf
grep -v '^resume.refine' c1.vf > c0.vf
n1=$($V -n -q -e 'load c1.vf; resume; show N' 2>&1 | tail -n 1)
n0=$($V -n -q -e 'load c0.vf; resume; show N' 2>&1 | tail -n 1)
fresh=$($V -n -q -e 'equilibrium v=0.9; resample N=10; set tol 1e-6; continue rate 2 ds=1 refine; show N' 2>&1 | tail -n 1)
[ "$n1" = "$fresh" ] && [ "$n1" != "N = 10" ] && [ "$n0" = "N = 10" ]
ok $? "resume continue refine: $n1 as without the interruption ($fresh); old files at fixed N ($n0)"

# ---- the dashboard under tmux ----
if ! command -v tmux >/dev/null 2>&1; then
  echo "ok $((tap_n + 1)) # SKIP tmux not installed"; tap_n=$((tap_n + 1))
  done_testing
  exit $?
fi
# braille needs a UTF-8 locale; fall back to the ASCII drawing without one
loc=C
for l in C.UTF-8 C.utf8 en_US.UTF-8 en_US.utf8; do
  if locale -a 2>/dev/null | grep -qx "$l"; then loc=$l; break; fi
done
sock=vfwatch$$
T="tmux -L $sock"
trap '$T kill-server 2>/dev/null; rm -rf "$WORK"' EXIT
$T -u new-session -d -s w -x 100 -y 36 "cd $WORK && env HOME=$HOME VESIFLOW_HISTORY= LC_ALL=$loc TERM=xterm OPENBLAS_NUM_THREADS=1 $V -n; echo SESSION-ENDED; sleep 30"
screen() { $T capture-pane -p -t w; }
wait_for() { # wait_for PATTERN [TENTHS]: until a screen line matches (default 20 s)
  i=0
  while [ $i -lt "${2:-200}" ]; do
    screen | grep -q -- "$1" && return 0
    sleep 0.1; i=$((i + 1))
  done
  return 1
}
tline() { screen | sed -n 's/^ t  *\([0-9.e+-]*\) .*/\1/p'; }
wait_for '^vesiflow>'; ok $? "prompt"
$T send-keys -t w "$scene" Enter
wait_for '^equilibrium prolate v=0.9'; ok $? "scene ready"
$T send-keys -t w 'watch run 20 every=0.02' Enter
wait_for 'vesiflow watch: run to t=20 every=0.02 .*p pause  i interrupt  q leave'; ok $? "the dashboard frame"
wait_for '^ t  *0\.[0-9]'; ok $? "  t is shown"
wait_for '^ \[#*\.*\]  *[0-9]*%  ETA '; ok $? "  the progress bar with ETA"
if [ "$loc" != C ]; then
  n=$(screen | grep -c '[⠁⠂⠄⡀⠈⠐⠠⢀⠉⠒⠤⣀⠃⠆⡄⠘⠰⢠⣠⣄⡤⠴⠖⠚⠋⠙]')
  [ "$n" -ge 8 ]; ok $? "  the meridian in braille cells ($n rows)"
else
  screen | grep -q "[.:']\{3,\}"; ok $? "  the meridian in ASCII (no UTF-8 locale)"
fi
screen | grep -q '^ L  *[0-9]' && screen | grep -q 'max|v.n|' && screen | grep -q 'sigma0'
ok $? "  the observables"
$T send-keys -t w p
wait_for 'PAUSED'; ok $? "p pauses"
sleep 0.3
t1=$(tline); sleep 1.2; t2=$(tline)
[ -n "$t1" ] && [ "$t1" = "$t2" ]; ok $? "  t unchanged over 1 s while paused ($t1, $t2)"
$T send-keys -t w p
wait_for ' running  elapsed'; ok $? "p resumes"
i=0
while [ "$(tline)" = "$t2" ] && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
t3=$(tline)
[ "$t3" != "$t2" ]; ok $? "  t advances again ($t3)"
$T send-keys -t w i
wait_for '^error: interrupted; the scene is the last good state$'; ok $? "i interrupts: the prompt returns"
screen | grep -q '^error: watch: run: stopped at t=.* (last good state kept): '; ok $? "  with the run's message"
screen | grep -q '^note: autosave: vesiflow-autosave.vf'; ok $? "  and the autosave"
$T send-keys -t w 'show t' Enter
wait_for '^t = '; tv=$(screen | sed -n 's/^t = \([^ ]*\).*/\1/p' | tail -1)
awk -v t="$tv" 'BEGIN { exit !(t > 0) }'; ok $? "  the state is kept: t = $tv > 0"
[ -s "$WORK/vesiflow-autosave.vf" ]; ok $? "  the autosave file exists"

# Ctrl-C during a plain run, then twice at the prompt: the session goes on
$T send-keys -t w C-l
sleep 0.3
# (a run long enough that the Ctrl-C 3 s later finds it running on any machine: run 2
# took under 3 s on an idle one)
$T send-keys -t w 'run 50 every=0.02' Enter
sleep 3
$T send-keys -t w C-c
wait_for '^error: run: stopped at t=.* (last good state kept): ' ; ok $? "Ctrl-C stops a plain run"
wait_for '^error: interrupted; the scene is the last good state$'; ok $? "  and the prompt returns"
$T send-keys -t w 'show t' Enter
sleep 0.5
tv2=$(screen | sed -n 's/^t = \([^ ]*\).*/\1/p' | tail -1)
awk -v a="$tv2" -v b="$tv" 'BEGIN { exit !(a > b) }'; ok $? "  the state is kept and advanced: t = $tv2"
$T send-keys -t w C-c
sleep 0.3
$T send-keys -t w C-c
sleep 0.3
$T send-keys -t w 'echo still-alive' Enter
wait_for '^still-alive$'; ok $? "a second Ctrl-C at the prompt does not end the session"
screen | grep -q SESSION-ENDED; ok $((1 - $?)) "  (no exit)"

# q leaves the view; the command goes on in line mode; resume continues it
$T send-keys -t w C-l
sleep 0.3
$T send-keys -t w 'watch resume' Enter
wait_for 'vesiflow watch: run to t=[0-9]'; ok $? "watch resume shows the dashboard"
$T send-keys -t w q
wait_for '^watch: view left; the command goes on'; ok $? "q leaves the view"
wait_for '^run: t=[0-9.]* of [0-9.]* ([0-9]*%) L='; ok $? "  line-mode progress follows"
$T send-keys -t w C-c
wait_for '^error: interrupted; the scene is the last good state$'; ok $? "  Ctrl-C still interrupts"
$T send-keys -t w 'quit' Enter
wait_for '^SESSION-ENDED$'; ok $? "quit"

# TERM=dumb on a terminal: line mode
$T new-window -t w "cd $WORK && env TERM=dumb OPENBLAS_NUM_THREADS=1 $V -n -e 'sphere; set rate 0.1; watch step 0.01'; echo DUMB-ENDED; sleep 30"
wait_for 'DUMB-ENDED'
screen | grep -q 'note: watch: no dashboard (TERM is unset or dumb)'; ok $? "TERM=dumb: line mode"
done_testing
