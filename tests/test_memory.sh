#!/bin/sh
# Memory limits: under an address-space limit (ulimit -v) the program never hangs or is
# killed: a limit too small for the BLAS library's work buffer is refused at start, a
# command whose arrays would not fit is refused before it starts with what it needs,
# the scene unchanged, and what fits still runs.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
build=$(dirname "$VESIFLOW")
# AddressSanitizer maps terabytes of shadow memory: no address-space limit can hold it
if grep -q '^SANITIZER_FLAGS = -f' "$build/Makefile" 2>/dev/null; then
  echo "1..0 # SKIP sanitizer build (its shadow memory needs an unlimited address space)"; exit 0
fi
limited() { # limited KB CMDS: the program under ulimit -v KB, cut off after 60 s
  (ulimit -v "$1" && timeout 60 "$VESIFLOW" -n -q -k -e "$2") 2>&1
}
# under a limit the program runs on one thread unless OMP_NUM_THREADS says otherwise
unset OMP_NUM_THREADS
out=$(limited 100000 'print 1'); st=$?
printf '%s\n' "$out" | sed 's/^/# /'
[ $st = 2 ] && printf '%s\n' "$out" | grep -q 'address-space limit (ulimit -v) of 97 MB leaves no room'
ok $? "ulimit -v 100 MB: refused at start in words (exit $st, not a hang: 124 would be the timeout)"

out=$(limited 600000 'equilibrium v=0.6; show e; resample N=500; set rate 1; step 1e-6; show e N t; resample N=50; step 1e-6; show N t'); st=$?
printf '%s\n' "$out" | sed 's/^/# /'
printf '%s\n' "$out" | grep -q 'error: step: N=500 needs about [0-9]* MB (symmetric subspace) and the address-space limit (ulimit -v) of 58[56] MB has [0-9]* MB left: lower N (resample, set nmax) or raise the limit; scene kept' &&
  [ "$(printf '%s\n' "$out" | sed -n 's/^e = //p' | sort -u | wc -l)" = 1 ] &&
  printf '%s\n' "$out" | grep -q '^N = 500' && printf '%s\n' "$out" | grep -q '^t = 1e-06'
ok $? "ulimit -v 600 MB: step at N = 500 refused up front with what it needs, the scene kept; at N = 50 it runs"

# The estimate is above what a step takes (its measured peak): at N = 200 in the symmetric
# subspace it runs under a limit that leaves the estimate and no more than 40 MB besides.
out=$(limited 400000 'equilibrium v=0.6; resample N=200; set rate 1; step 1e-6; show N t'); st=$?
printf '%s\n' "$out" | sed 's/^/# /'
printf '%s\n' "$out" | grep -q '^t = 1e-06'
ok $? "ulimit -v 400 MB: a step from N = 200 (estimate 100 MB) runs"
# Two threads asked for: under a limit the program runs on one all the same (two BLAS
# buffers that do not both fit would hang), and the step runs.
out=$(OMP_NUM_THREADS=2 limited 400000 'equilibrium v=0.6; resample N=200; set rate 1; step 1e-6; show N t'); st=$?
printf '%s\n' "$out" | sed 's/^/# /'
[ $st = 0 ] && printf '%s\n' "$out" | grep -q '^t = 1e-06'
ok $? "ulimit -v 400 MB, OMP_NUM_THREADS=2: runs on one thread (exit $st)"
done_testing
