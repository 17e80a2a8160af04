#!/bin/sh
# Invocation: -e, -f, FILE ARGS, stdin, -D, -k, -n, rc file, exit statuses.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
V=$VESIFLOW

out=$($V -n -e 'sphere; show v N' 2>&1); st=$?
is "$out" "v = 1
N = 16" "-e runs commands separated by ;"
is $st 0 "-e success exits 0"

out=$($V -n -e 'sphere N=4' -e 'show N' 2>&1)
is "$out" "N = 4" "several -e run in order on one scene"

printf 'sphere N=6\nshow N # a comment\n' > s.vf
is "$($V -n -f s.vf 2>&1)" "N = 6" "-f FILE"
is "$($V -n s.vf 2>&1)" "N = 6" "FILE"
is "$(printf 'sphere N=7\nshow N\n' | $V -n 2>&1)" "N = 7" "standard input when not a terminal"
is "$(printf 'sphere N=7\nshow N\n' | $V -n -f - 2>&1)" "N = 7" "-f - reads standard input"

printf 'spheroid v=$1 N=$2\nshow v N\necho $name\n' > args.vf
is "$($V -n -D name=hello args.vf 0.5 3 2>&1)" "v = 0.5
N = 3
hello" "script arguments \$1 \$2 and -D NAME=VALUE"

out=$($V -n -D x=5 -e "echo \"it's \$x\" '\$x' \$\$ # \$undefined" 2>&1)
is "$out" "it's 5 \$x \$" "substitution in double quotes, not in single quotes or comments"

# Errors: location, exit status 1, the script stops.
printf 'sphere\nshow v\nbogus x\nshow N\n' > bad.vf
out=$($V -n bad.vf 2>&1); st=$?
is "$out" "v = 1
bad.vf:3: error: unknown command 'bogus' (type 'help' for the list)" "script error names FILE:LINE and stops"
is $st 1 "script error exits 1"
out=$($V -n -k bad.vf 2>&1); st=$?
is "$out" "v = 1
bad.vf:3: error: unknown command 'bogus' (type 'help' for the list)
N = 16" "-k keeps going"
is $st 1 "-k still exits 1 after an error"
out=$($V -n -e 'sphere; frob; show N' 2>&1); st=$?
is "$out" "-e:1: error: unknown command 'frob' (type 'help' for the list)" "-e error names -e:1 and stops the line"
is $st 1 "-e error exits 1"
out=$(printf 'sphere\n\nfrob\n' | $V -n 2>&1)
is "$out" "<stdin>:3: error: unknown command 'frob' (type 'help' for the list)" "stdin errors name <stdin>:LINE"

# Nested sources report the inner file and line.
printf 'echo outer\nsource inner.vf\necho not reached\n' > outer.vf
printf 'echo inner\nshow nothing\n' > inner.vf
out=$($V -n outer.vf 2>&1); st=$?
is "$out" "outer
inner
inner.vf:2: error: show: unknown name 'nothing' (see 'help show')" "error inside source names the inner file"
is $st 1 "nested error exits 1"
printf 'source self.vf\n' > self.vf
out=$($V -n self.vf 2>&1); st=$?
is "$out" "self.vf:1: error: source: self.vf: scripts nested deeper than 16" "source depth limit"
is $st 1 "depth limit exits 1"

# quit ends the session from inside a script.
printf 'echo a\nquit\necho b\n' > q.vf
is "$($V -n q.vf 2>&1)" "a" "quit ends the session"
is "$($V -n -e 'echo a; exit; echo b' 2>&1)" "a" "exit ends the session"

# Usage errors: 2.
$V -n -x >/dev/null 2>&1; is $? 2 "unknown option exits 2"
$V -n -e >/dev/null 2>&1; is $? 2 "missing option argument exits 2"
$V -n -D 1x=2 -e 'echo' >/dev/null 2>&1; is $? 2 "bad -D exits 2"
out=$($V -n no-such-script.vf 2>&1); st=$?
is "$out" "vesiflow: no-such-script.vf: No such file or directory" "missing script named"
is $st 2 "missing script exits 2"
$V --help | grep -q '^Usage: vesiflow'; ok $? "--help"
is "$($V --version)" "vesiflow 0.1.0" "--version"

# Numerical failure: 3 (a state file whose shape has no radius).
printf 'format = vesiflow-state\nversion = 1\nN = 1\nsymmetric = 1\n0 0 0\n1 0 0.5\nend\n' > flat.vf
out=$($V -n -e 'load flat.vf' 2>&1); st=$?
is $st 3 "numerical failure exits 3 ($out)"

# rc file, -n.
printf 'set tol 0.001\n' > "$HOME/.vesiflowrc"
is "$($V -e 'show tol' 2>&1)" "tol = 0.001" "~/.vesiflowrc is read"
is "$($V -n -e 'show tol' 2>&1)" "tol = 1e-08" "-n skips ~/.vesiflowrc"
# a bad line in it is reported with its FILE:LINE, and the commands still run and decide
# the exit status
printf 'set tol 0.001\nset tol banana\nset nmax 100\n' > "$HOME/.vesiflowrc"
out=$($V -e 'print 1+1' -e 'show tol nmax' 2>"$HOME/rc.err"); st=$?
is "$st $(printf '%s' "$out" | tr '\n' ' ')" "0 2 tol = 0.001 nmax = 400" \
  "a bad ~/.vesiflowrc line: the commands run, exit 0, the lines before it applied"
grep -q "vesiflowrc:2: error: set: tol banana" "$HOME/rc.err"
ok $? "and the error names ~/.vesiflowrc:2 ($(head -1 "$HOME/rc.err"))"
rm -f "$HOME/.vesiflowrc" "$HOME/rc.err"

# cd / pwd, echo, print.
mkdir -p sub
is "$($V -n -e 'cd sub; pwd' 2>&1)" "$WORK/sub" "cd and pwd"
is "$($V -n -e 'echo "a  b" c' 2>&1)" "a  b c" "echo with quotes"
is "$($V -n -e 'sphere; print 2*pi*R - 2*pi; print 2^3^2; print -(1+2)*3; print sqrt(16)/2' 2>&1)" "0
512
-9
2" "print arithmetic on numbers and observables"
is "$($V -n -e 'print nmax; print tol*10' 2>&1)" "400
1e-07" "print takes settings: nmax, tol"
# Every name show gives a number for, print gives the same number.
scene='equilibrium v=0.9; set neck 0.3; set kT 25'
bad=""
for name in $($V --list-names); do
  shown=$($V -n -q -e "$scene" -e "show $name" 2>/dev/null | sed -n "s/^$name = //p" | sed 's/^\([-+]\{0,1\}[0-9][-+0-9.e]*\) [^ ].*/\1/')
  case $shown in ''|*[!0-9.e+-]*) continue ;; esac
  printed=$($V -n -q -e "$scene" -e "print $name" 2>&1 | tail -n 1)
  [ "$printed" = "$shown" ] || bad="$bad $name ($printed, shown $shown)"
done
is "$bad" "" "print gives every number show gives"

# help comes from the command table.
$V -n -e 'help' | grep -q '^  spheroid v=X'; ok $? "help lists commands with their synopsis"
is "$($V -n -e 'help sphere' | head -1)" "sphere [N=n]" "help CMD"
# help show and help set list every name show and set accept.
hs=$($V -n -e 'help show' | tr -s ' ,.\n' '\n\n\n\n')
missing=""
for name in $($V --list-names); do printf '%s\n' "$hs" | grep -qx -- "$name" || missing="$missing $name"; done
is "$missing" "" "help show names every name show accepts"
hset=$($V -n -e 'help set' | sed -n '/^  Settings:/,$p')
missing=""
for name in $($V --list-settings); do
  printf '%s\n' "$hset" | tr -s ' ,.' '\n\n\n' | grep -qx -- "$name" || missing="$missing $name"
done
is "$missing" "" "help set lists every setting"
# help set's defaults are a fresh session's: set to its default, a setting shows as before.
bad=""
$V -n -e 'help set' | sed -n 's/^  \([A-Za-z_]*\)  *.*(default \([^ )]*\).*/\1 \2/p' > defaults.txt
while read -r name def; do
  fresh=$($V -n -e "show $name" 2>&1)
  [ "$fresh" = "$name = $def" ] && continue
  [ "$($V -n -e "set $name $def" -e "show $name" 2>&1)" = "$fresh" ] || bad="$bad $name=$def"
done < defaults.txt
is "$bad" "" "help set: the defaults are those of a fresh session"
is "$(wc -l < defaults.txt | tr -d ' ')" "$($V --list-settings | wc -l | tr -d ' ')" "  (the default of every setting read)"
is "$($V -n -e 'help nope' 2>&1)" "-e:1: error: help: no command 'nope' (type 'help' for the list)" "help of an unknown command"

# record writes a replayable script atomically.
$V -n -e 'record rec.vf; spheroid v=0.75 N=5; set rate 0.25; show v; help; record stop' >/dev/null 2>&1
is "$(cat rec.vf)" "# vesiflow session record
spheroid v=0.75 N=5
set rate 0.25
show v" "record writes successful commands"
is "$($V -n rec.vf 2>&1)" "v = 0.75" "the record replays"
$V -n -e 'record rec2.vf; sphere N=3; bogus' >/dev/null 2>&1
is "$(cat rec2.vf)" "# vesiflow session record
sphere N=3" "record is written at exit, failed commands left out"
ls | grep -q 'tmp\.' ; ok $((1 - $?)) "no temporary files left behind"

# A newline inside -e separates commands, and errors name the line.
out=$("$VESIFLOW" -n -e 'sphere
bogus' 2>&1); st=$?
is "$st" "1" "-e with two lines runs both (exit 1 from the second)"
is "$out" "-e:2: error: unknown command 'bogus' (type 'help' for the list)" "-e line numbers"
done_testing
