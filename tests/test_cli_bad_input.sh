#!/bin/sh
# Every bad input of tests/bad_inputs.tsv gives its exact error, exit status 1, and
# leaves the scene unchanged (the `show` output before and after is identical).
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
V=$VESIFLOW
setup='spheroid v=0.7 N=16; set rate 0.5; set tol 1e-6'

# State files for the load cases.
$V -n -e 'sphere; save good.vf' || exit 1
: > empty.vf
head -n 24 good.vf > truncated.vf
sed 's/^version = 1$/version = 3/' good.vf > newer.vf
sed 's/^1 \([^ ]*\) /1 nan /' good.vf > nan.vf
sed 's/^1 \([^ ]*\) \(.*\)$/1 \1/' good.vf > fields.vf
printf 'hello\n' > notstate.vf
sed 's/^rate = .*/rate = inf/' good.vf > badrate.vf
# Contours for `load contour` (points of a meridian): a v = 0.8 spheroid's, then spoiled.
awk 'BEGIN { for (k = 0; k < 40; k++) { t = 3.141592653589793 * (k + 0.5) / 40;
  printf "%.15g %.15g\n", 0.71 * sin(t), 1.98 * cos(t) } }' > contour.txt
head -n 5 contour.txt > short.txt
sed '7s/.*/0.3 nan/' contour.txt > nanpoint.txt
sed '7s/.*/0.3 abc/' contour.txt > wordpoint.txt
sed '7s/^/-/' contour.txt > negative.txt
head -n 30 contour.txt > open.txt
awk 'NR == 10 { print "0.6 -1.5" } { print }' contour.txt > crossing.txt
printf 'x y\n1 2\n' > header.txt

before=$($V -n -e "$setup" -e 'show' 2>&1)
tab=$(printf '\t')
while IFS="$tab" read -r cmd msg; do
  case $cmd in '#'*|'') continue ;; esac
  after=$($V -n -k -e "$setup" -e "$cmd" -e 'show' 2>err.txt); st=$?
  is "$(cat err.txt)" "-e:2: error: $msg" "$cmd"
  if [ "$after" = "$before" ] && [ $st = 1 ]; then ok 0 "  state unchanged, exit 1"
  else ok 1 "  state unchanged, exit 1 (status $st)"; fi
done < "$TOP/tests/bad_inputs.tsv"

# Binary garbage and NUL bytes on standard input.
printf 'sphere\nshow v\n\001\002garbage\n' | $V -n > out.txt 2> err.txt; st=$?
is "$(cat err.txt)" "<stdin>:3: error: control character 0x01 in the input (binary data?)" "control bytes"
is $st 1 "  exit 1"
printf 'show tol\000\nshow tol\n' | $V -n -k > out.txt 2> err.txt
is "$(cat err.txt)" "<stdin>:1: error: NUL byte in the input (binary data?)" "NUL byte"
is "$(cat out.txt)" "tol = 1e-08" "  the next line still runs with -k"
head -c 200000 /dev/urandom > garbage.bin
$V -n -k < garbage.bin > /dev/null 2>&1; st=$?
is $st 1 "random binary data: errors, no crash"
$V -n -k -f garbage.bin > /dev/null 2>&1; st=$?
is $st 1 "random binary data as a script: errors, no crash"

# An over-long line (over 1 MB), then a normal one.
rep() { head -c "$1" /dev/zero | tr '\0' "$2"; }
{ printf 'echo '; rep 1100000 a; printf '\nshow tol\n'; } > long.vf
$V -n -k long.vf > out.txt 2> err.txt; st=$?
is "$(cat err.txt)" "long.vf:1: error: line longer than 1048576 bytes" "over-long line"
is "$(cat out.txt)" "tol = 1e-08" "  the next line still runs"
is $st 1 "  exit 1"
# A long line under the limit is fine.
{ printf 'echo '; rep 500000 b; echo; } > ok.vf
is "$($V -n ok.vf | wc -c | tr -d ' ')" 500001 "a 500 kB line is accepted"
# Many commands on one line, deep parentheses.
{ yes 'set tol 0.1;' | head -n 20000 | tr -d '\n'; echo 'show tol'; } > many.vf
is "$($V -n many.vf 2>&1)" "tol = 0.1" "20000 commands on one line"
{ printf 'print '; rep 5000 '('; printf 1; rep 5000 ')'; echo; } > deep.vf
is "$($V -n deep.vf 2>&1)" "deep.vf:1: error: print: expression nested too deeply" "deep nesting in print"

done_testing
