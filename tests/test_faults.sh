#!/bin/sh
# Faults of the machine under the program: every file it writes meets a full disk or an
# I/O error at each step of the atomic write (the shim tests/fault_shim.c fails the first
# write, fsync, close, fchmod, rename or temporary-file creation), and the program is
# killed (SIGKILL) at random moments of its saves and autosaves.  Each time: the error
# names the file and the cause, the previous file is intact (or, killed, the file is
# the old or the new one, complete, and loads), no temporary file is left behind, and
# the scene is unchanged.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
build=$(dirname "$VESIFLOW")
shim=$build/tests/.libs/libfaultshim.so
[ -f "$shim" ] || { echo "1..0 # SKIP the fault shim was not built"; exit 0; }
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}verify_asan_link_order=0"
vf() { "$VESIFLOW" -n -q -k "$@"; }
faults="write:1:28:no.space.left.on.device fsync:1:5:input/output.error close:1:5:input/output.error
  fchmod:1:1:operation.not.permitted rename:1:18:cross-device.rename
  mkstemp:1:28:no.space.left.on.device"

# one writing command under one fault: CMD writes FILE (which holds the old contents)
try() { # try LABEL FILE CMD
  label=$1 file=$2 cmd=$3
  for f in $faults; do
    op=${f%:*} words=$(printf '%s' "${f##*:}" | tr . ' ')
    printf 'old contents\n' > "$file"
    out=$(LD_PRELOAD=$shim VF_FAULT=$op vf -e "spheroid v=0.8; show e N; $cmd; show e N" 2>&1)
    before=$(printf '%s\n' "$out" | grep -E '^(e|N) = ' | head -2)
    after=$(printf '%s\n' "$out" | grep -E '^(e|N) = ' | tail -2)
    left=$(ls "$file".tmp.* 2>/dev/null | wc -l)
    if printf '%s\n' "$out" | grep -q "error: .*$file.*$words" &&
      [ "$(cat "$file")" = "old contents" ] && [ "$left" = 0 ] && [ "$before" = "$after" ]; then
      ok 0 "$label, ${op%%:*} fails: '$words' named with the file, the old file intact, no temporary, scene kept"
    else
      ok 1 "$label, ${op%%:*} fails"
      printf '%s\n' "$out" "temporaries left: $left" "file: $(cat "$file")" | sed 's/^/# /'
    fi
  done
}
try "save" st.vf "save st.vf"
try "table profile" prof.tsv "table profile prof.tsv"
try "record" rec.vf "record rec.vf; show L; record stop"
try "plot script" pl.gp "plot shape script pl.gp"
try "table field" fld.tsv "set rate 1; table field n=8 fld.tsv"

# plot ... to FILE: gnuplot writes the picture into a temporary that the program renames
if command -v gnuplot >/dev/null 2>&1; then
  for f in rename:1:18:cross-device open:1:28:no.space.left.on.device; do
    op=${f%:*} words=$(printf '%s' "${f##*:}" | tr . ' ')
    printf 'old\n' > pic.png
    out=$(LD_PRELOAD=$shim VF_FAULT=$op vf -e "spheroid v=0.8; plot shape to pic.png; show e" 2>&1)
    printf '%s\n' "$out" | grep -qi "error: .*pic.png.*$words" && [ "$(cat pic.png)" = old ] &&
      [ "$(ls pic.png.tmp.* 2>/dev/null | wc -l)" = 0 ] && printf '%s\n' "$out" | grep -q '^e = '
    ok $? "plot shape to pic.png, ${op%%:*} fails: '$words' named, the old picture intact, no temporary"
  done
  # gnuplot itself meets the full disk while it writes the picture (through stdio), and
  # does not say so: the truncated picture is caught by its missing end
  for n in 1 3; do
    printf 'old\n' > pic.png
    out=$(LD_PRELOAD=$shim VF_FAULT=fwrite:$n:28 VF_FAULT_COMM=gnuplot vf -e "spheroid v=0.8; plot shape to pic.png; show e" 2>&1)
    [ "$(cat pic.png)" = old ] && [ "$(ls pic.png.tmp.* 2>/dev/null | wc -l)" = 0 ] &&
      printf '%s\n' "$out" | grep -qE 'error: plot: pic.png: (gnuplot wrote nothing|the picture gnuplot wrote is incomplete)'
    ok $? "plot to pic.png, gnuplot's write $n fails: $(printf '%s\n' "$out" | grep error | sed 's/.*error: //')"
  done
fi

# The history of an interactive session, written at its end (under tmux, where there is one)
if command -v tmux > /dev/null 2>&1; then
  sock=vffault$$
  trap 'tmux -L $sock kill-server 2> /dev/null' EXIT
  session() { # session ENV...: an interactive session that runs `show tol` and quits
    tmux -L $sock new-session -d -s h -x 200 -y 20 "env $* VESIFLOW_HISTORY=$PWD/hist TERM=xterm $VESIFLOW -n 2> hist.err; echo ENDED; sleep 30"
    i=0
    until tmux -L $sock capture-pane -p -t h | grep -q '^vesiflow>' || [ $i -gt 100 ]; do sleep 0.1; i=$((i + 1)); done
    tmux -L $sock send-keys -t h 'show tol' Enter 'quit' Enter
    i=0
    until tmux -L $sock capture-pane -p -t h | grep -q '^ENDED' || [ $i -gt 100 ]; do sleep 0.1; i=$((i + 1)); done
    tmux -L $sock kill-server 2> /dev/null
  }
  for f in $faults; do
    op=${f%:*} words=$(printf '%s' "${f##*:}" | tr . ' ')
    printf 'old history\n' > hist
    session LD_PRELOAD=$shim VF_FAULT=$op
    grep -q "warning: history not saved: $PWD/hist: .*$words" hist.err && [ "$(cat hist)" = "old history" ] &&
      [ "$(ls hist.tmp.* 2> /dev/null | wc -l)" = 0 ]
    ok $? "history, ${op%%:*} fails: '$words' named with the file, the old history intact, no temporary"
  done
  session
  [ "$(cat hist)" = "$(printf 'old history\nshow tol\nquit')" ] && [ "$(stat -c %a hist)" = 600 ] && [ ! -s hist.err ]
  ok $? "history written whole, private (mode $(stat -c %a hist)), read back at the next session's start"
fi

# An autosave that fails at each step of its write is reported once, with the file and
# the cause, the run goes on, and the autosave file before it is intact.
for f in $faults; do
  op=${f%:*} words=$(printf '%s' "${f##*:}" | tr . ' ')
  printf 'old contents\n' > auto.vf
  out=$(LD_PRELOAD=$shim VF_FAULT=$op vf -e 'spheroid v=0.8; show e N; set autosave 1e-9; set autosave_file auto.vf; set rate 1; run 0.002 every=0.002; show t' 2>&1)
  [ "$(printf '%s\n' "$out" | grep -c "warning: autosave failed: auto.vf: .*$words")" = 1 ] &&
    printf '%s\n' "$out" | grep -q '^t = 0.002' && [ "$(cat auto.vf)" = "old contents" ] &&
    [ "$(ls auto.vf.tmp.* 2>/dev/null | wc -l)" = 0 ]
  ok $? "autosave, ${op%%:*} fails: '$words' named once with the file, the run finishes, the old autosave intact, no temporary"
done

# An autosave that fails is reported and the run goes on (the next autosave writes).
out=$(LD_PRELOAD=$shim VF_FAULT=write:1:28 vf -e 'spheroid v=0.8; set autosave 1e-9; set autosave_file auto.vf; set rate 1; run 0.02 every=0.002; show t' 2>&1)
printf '%s\n' "$out" | grep -q 'warning: autosave failed: auto.vf: no space left on device' &&
  printf '%s\n' "$out" | grep -q '^t = 0.02' && vf -e 'load auto.vf' > /dev/null 2>&1
ok $? "a failed autosave is reported, the run finishes, the next autosave loads"

# SIGKILL at random moments of a process that saves two states in turn into one file:
# afterwards the file is one of the two, complete.  Each kill comes 0 - 49 ms after the
# saves have begun (the file turned from b to a), whatever the start took on a busy machine.
vf -e 'equilibrium v=0.6; save a.vf; set rate 1; stationary; save b.vf' > /dev/null 2>&1
cmds="load a.vf"
i=0
while [ $i -lt 40 ]; do cmds="$cmds; load a.vf; save k.vf; load b.vf; save k.vf"; i=$((i + 1)); done
# kill_when_changed FILE OLD MS CMDS: run CMDS, wait until FILE differs from OLD (10 s at
# most), then SIGKILL the program MS ms later; 1 if FILE never changed
kill_when_changed() {
  "$VESIFLOW" -n -q -e "$4" > /dev/null 2>&1 &
  pid=$! n=0
  while cmp -s "$1" "$2" && [ $n -lt 1000 ]; do sleep 0.01; n=$((n + 1)); done
  sleep "$(printf '0.%03d' "$3")"
  kill -KILL $pid 2> /dev/null
  wait $pid 2> /dev/null
  [ $n -lt 1000 ]
}
kills=${VF_KILLS:-200}
k=0 bad=0 hits=0 late=0 seed=1
while [ $k -lt $kills ]; do
  seed=$(( (seed * 1103515245 + 12345) % 2147483648 ))
  cp b.vf k.vf
  kill_when_changed k.vf b.vf $((seed % 50)) "$cmds" || late=$((late + 1))
  if cmp -s k.vf a.vf || cmp -s k.vf b.vf; then :; else bad=$((bad + 1)); fi
  n_tmp=$(ls k.vf.tmp.* 2>/dev/null | wc -l)
  [ "$n_tmp" -gt 0 ] && hits=$((hits + 1)) && rm -f k.vf.tmp.*
  k=$((k + 1))
done
vf -e 'load k.vf' > /dev/null 2>&1
ok $(( bad != 0 || late != 0 || $? != 0 )) "SIGKILL $kills times during saves: the file always the old or the new one, complete, and loads ($hits kills left a temporary behind: the save in flight, the file untouched; $late before any save)"

# SIGKILL during runs that autosave at every output, 0 - 199 ms after the first autosave
# replaced a saved state: the autosave file is always complete and loads.
# (scripts/stress kills 200 times)
vf -e 'spheroid v=0.9; save ak0.vf' > /dev/null 2>&1
k=0 bad=0 late=0
akills=${VF_AUTOSAVE_KILLS:-30}
while [ $k -lt $akills ]; do
  seed=$(( (seed * 1103515245 + 12345) % 2147483648 ))
  cp ak0.vf ak.vf
  kill_when_changed ak.vf ak0.vf $((seed % 200)) 'spheroid v=0.95; set grading 0; set autosave 1e-9; set autosave_file ak.vf; set rate 1; run 1 every=0.0005' ||
    late=$((late + 1))
  vf -e 'load ak.vf' > load.err 2>&1 || { bad=$((bad + 1)); sed 's/^/# /' load.err; }
  rm -f ak.vf.tmp.*
  k=$((k + 1))
done
[ $late = 0 ] && [ $bad = 0 ]
ok $? "SIGKILL $akills times during autosaving runs: the autosave file always loads ($bad failed; $late before the first autosave)"
done_testing
