#!/bin/sh
# State files through the command line: save/load round trips bit for bit, a bad file
# leaves the scene as it was.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
V=$VESIFLOW
$V -n -e 'spheroid v=0.6 oblate N=9; set rate 0.123456789012345678; set tol 1e-10; set units R0; save a.vf' 2>&1
ok $? "save"
$V -n -e 'load a.vf; save b.vf' 2>&1
cmp -s a.vf b.vf; ok $? "load then save reproduces the file byte for byte"
is "$(head -n 2 a.vf)" "format = vesiflow-state
version = 1" "header lines"
grep -q '^rate = 0.12345678901234568$' a.vf; ok $? "rate stored with 17 digits"
grep -q '^units = R0$' a.vf; ok $? "units stored"
is "$($V -n -e 'load a.vf; show branch units tol N symmetric' 2>&1)" "branch = oblate
units = R0
tol = 1e-10
N = 9
symmetric = 1" "scene parameters restored"
is "$($V -n -e 'spheroid v=0.6 oblate N=9; show v e L R' 2>&1)" "$($V -n -e 'load a.vf; set units a; show v e L R' 2>&1)" "observables identical after load"
# the settings that define the discrete problem travel with the shape: a stationary
# state is stationary for its own gauge
$V -n -e 'spheroid v=0.6 oblate N=9; set grading 0.7; set neck 0.15; set neck_density 3; set neck_width 0.05; set method dopri5; set nmax 40; save g.vf' 2>&1
is "$($V -n -e 'set grading 0.2; load g.vf; show grading neck neck_density neck_width method nmax' 2>&1)" "grading = 0.7
neck = 0.15
neck_density = 3
neck_width = 0.05
method = dopri5
nmax = 40" "grading, the neck of the gauge, method and nmax saved and restored"

# Editing a number by hand changes the shape; a broken line is rejected with its number.
sed 's/^3 .*/3 0.01 oops/' a.vf > broken.vf
line=$(grep -n '^3 ' a.vf | cut -d: -f1)
before=$($V -n -e 'sphere N=5' -e 'show' 2>&1)
after=$($V -n -k -e 'sphere N=5' -e 'load broken.vf' -e 'show' 2>err.txt)
is "$(cat err.txt)" "-e:2: error: load: broken.vf:$line: Z_3 is not a finite number: 'oops'" "corrupt line named"
is "$after" "$before" "scene unchanged after a failed load"

# Saving over an existing file replaces it atomically (no temporary file left).
$V -n -e 'sphere; save a.vf' 2>&1
is "$(ls | grep -v "^home$")" "a.vf
b.vf
broken.vf
err.txt
g.vf" "no temporary files"
grep -q '^branch = sphere$' a.vf; ok $? "file replaced"
# A read-only directory: the save fails, the old file survives.
mkdir ro && cp a.vf ro/ && chmod 555 ro
if [ "$(id -u)" != 0 ]; then
  $V -n -e 'spheroid v=0.9; save ro/a.vf' >/dev/null 2>&1; st=$?
  is $st 1 "save into a read-only directory fails"
  cmp -s a.vf ro/a.vf; ok $? "the old file is intact"
else
  echo "ok $((tap_n + 1)) # SKIP running as root"; tap_n=$((tap_n + 1))
fi
chmod 755 ro
# After load, show resolution says where N came from (it used to say "not chosen yet").
"$VESIFLOW" -n -e 'spheroid v=0.8; resample N=20; save res.vf' > /dev/null 2>&1
out=$("$VESIFLOW" -n -e 'load res.vf; show resolution' 2>&1)
is "$out" "resolution = N=20 as loaded from res.vf; the next command that makes or follows a state checks it against tol" "show resolution after load"
done_testing
