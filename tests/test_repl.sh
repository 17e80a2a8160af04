#!/bin/sh
# The interactive prompt under tmux: prompt, plain error messages, tab completion,
# Ctrl-C clearing the line, history file, quit. Skipped without tmux.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
V=$VESIFLOW
if ! command -v tmux >/dev/null 2>&1; then
  echo "1..0 # SKIP tmux not installed"
  exit 0
fi
sock=vftest$$
T="tmux -L $sock"
trap '$T kill-server 2>/dev/null; rm -rf "$WORK"' EXIT
$T new-session -d -s repl -x 100 -y 40 "env HOME=$HOME VESIFLOW_HISTORY=$WORK/hist TERM=xterm $V -n; echo SESSION-ENDED; sleep 30"
screen() { $T capture-pane -p -t repl -S -100; }
wait_for() { # wait_for PATTERN: until a screen line matches (5 s)
  i=0
  while [ $i -lt 50 ]; do
    screen | grep -q -- "$1" && return 0
    sleep 0.1; i=$((i + 1))
  done
  return 1
}
wait_for '^vesiflow>'; ok $? "prompt"
$T send-keys -t repl 'spheroid v=0.8' Enter 'show v' Enter
wait_for '^v = 0.8$'; ok $? "commands run"
$T send-keys -t repl 'frob' Enter
wait_for "^error: unknown command 'frob' (type 'help' for the list)$"; ok $? "errors are plain 'error: ...' and the prompt returns"
$T send-keys -t repl 'sho' Tab 'N' Enter
wait_for '^N = 16$'; ok $? "tab completes a command name"
$T send-keys -t repl 'show term' Tab Enter
wait_for '^terminal = dumb$'; ok $? "tab completes a show name"
$T send-keys -t repl 'set un' Tab 'R' Tab Enter 'show units' Enter
wait_for '^units = R0$'; ok $? "tab completes set names and values"
$T send-keys -t repl 'set meth' Tab 's' Tab Enter 'show method' Enter
wait_for '^method = semi-implicit$'; ok $? "tab completes the words of a setting from the settings table"
$T send-keys -t repl 'set model=sl' Tab Enter 'show model' Enter
wait_for '^model = slender$'; ok $? "  and after NAME="
: > compl-target.vf
$T send-keys -t repl 'load compl-t' Tab Enter
wait_for "error: load: compl-target.vf: empty file"; ok $? "tab completes file names after load"
# the words of a command's synopsis (help's text): literals, alternatives, key= and its values
$T send-keys -t repl 'spheroid v=0.8 obl' Tab Enter 'show branch' Enter
wait_for '^branch = oblate$'; ok $? "tab completes a synopsis alternative (spheroid ... oblate)"
$T send-keys -t repl 'equilibrium v=0.9 bra' Tab 'pro' Tab Enter
wait_for '^equilibrium prolate v=0.9: '; ok $? "  a key= (no space after it) and its enumerated value"
$T send-keys -t repl 'table pro' Tab 'compl-profile.tsv' Enter 'echo table-done' Enter
wait_for '^table-done$'; [ -s compl-profile.tsv ]; ok $? "  table's kinds before the file name"
$T send-keys -t repl 'plot sha' Tab 'ha' Tab 'scr' Tab 'compl-shape.gp' Enter
wait_for 'plot: wrote compl-shape.gp'; ok $? "  plot's kinds, then the kind's own words (shape half) and script"
$T send-keys -t repl 'echo never-run' C-c
sleep 0.3
$T send-keys -t repl 'echo after-interrupt' Enter
wait_for '^after-interrupt$'; ok $? "Ctrl-C at the prompt clears the line, the session goes on"
screen | grep -q '^never-run$'; ok $((1 - $?)) "  the cleared line did not run"
$T send-keys -t repl 'quit' Enter
wait_for '^SESSION-ENDED$'; ok $? "quit ends the session"
grep -q '^show v$' "$WORK/hist"; ok $? "history written to \$VESIFLOW_HISTORY"
# No history when not interactive.
echo 'show tol' | VESIFLOW_HISTORY=$WORK/hist2 $V -n > /dev/null
[ ! -e "$WORK/hist2" ]; ok $? "no history in batch mode"
done_testing
