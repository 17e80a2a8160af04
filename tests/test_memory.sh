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
printf '%s\n' "$out" | grep -q 'error: step: N=500 (symmetric subspace) needs about [0-9]* MB and the address-space limit (ulimit -v) of 58[56] MB has [0-9]* MB left: lower N (resample, set nmax) or raise the limit; scene kept' &&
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

# Each command that raises N (or tabulates a grid) is refused before it starts where the
# arrays of its largest N (or grid) would not fit: the message names the command, that N
# or grid, the memory needed and what the limit leaves; a script run stops there with
# exit 3 (with -k it goes on, exit 3 at the end) and the scene is as before.
refused() { # refused LABEL KB SETUP CMD PATTERN...: each PATTERN an error line of CMD
  label=$1 kb=$2 setup=$3 cmd=$4
  shift 4
  out=$(limited "$kb" "$setup; show N e; $cmd; show N e"); st=$?
  shown=$(printf '%s\n' "$out" | grep -E '^(N|e) = ')
  before=$(printf '%s\n' "$shown" | head -2) after=$(printf '%s\n' "$shown" | tail -2)
  good=1
  for pat in "$@"; do printf '%s\n' "$out" | grep -qE "error: $pat; scene kept\$" || good=0; done
  if [ $good = 1 ] && [ $st = 3 ] && [ "$(printf '%s\n' "$shown" | wc -l)" = 4 ] &&
    [ "$before" = "$after" ]; then
    ok 0 "$label: refused up front in words, exit 3, N and e unchanged ($(printf '%s\n' "$before" | tr '\n' ' '))"
  else
    ok 1 "$label (exit $st)"
    printf '%s\n' "$out" | sed 's/^/# /'
  fi
}
need='needs about [0-9]+ MB and the address-space limit \(ulimit -v\) of [0-9]+ MB has [0-9]+ MB left'

# fold: the ladder's last rung is nmax; fold N=K solves at 1.5 K too (capped at 512)
out=$(limited 600000 'equilibrium v=0.6; resample N=24; continue rate 3 folds=1 fixed; show N e; set nmax 512; fold; show N e; fold N=400; show N e')
st=$?
shown=$(printf '%s\n' "$out" | grep -E '^(N|e) = ' | sort | uniq -c | wc -l)
printf '%s\n' "$out" | grep -qE "error: fold: N=512 \(the ladder's last rung, nmax, symmetric subspace\) $need: lower nmax \(set nmax\) or raise the limit; scene kept" &&
  printf '%s\n' "$out" | grep -qE "error: fold: N=512 \(the fold at 1.5 N of the error estimate, symmetric subspace\) $need: lower N=K or raise the limit; scene kept" &&
  [ $st = 3 ] && [ "$shown" = 2 ] && [ "$(printf '%s\n' "$out" | grep -c '^N = 24')" = 3 ]
ok $? "fold and fold N=400 under 600 MB: refused before the first rung, exit 3, the branch's N and e kept"
[ $? = 0 ] || printf '%s\n' "$out" | sed 's/^/# /'

refused "continue under 600 MB, N raised up to nmax = 512" 600000 \
  'equilibrium v=0.6; resample N=24; set nmax 512' 'continue rate 3 folds=1' \
  "continue: N=512 \(nmax, symmetric subspace\) $need: lower nmax \(set nmax\), hold N \(fixed\) or raise the limit"
refused "spectrum at N = 400 under 600 MB (its error column at 1.5 N; noerror in the symmetric subspace)" \
  600000 'equilibrium v=0.6; resample N=400' 'spectrum; spectrum sym noerror' \
  "spectrum: N=512 \(1.5 N of the error column, general subspace\) $need: lower N \(resample\), noerror or raise the limit" \
  "spectrum: N=400 \(the shape's, symmetric subspace\) $need: lower N \(resample\) or raise the limit"
refused "barrier and pull under 600 MB, the path's N raised up to nmax = 512" 600000 \
  'equilibrium v=0.6; set rate 1; set nmax 512' 'barrier; barrier asym; pull length=2' \
  "barrier: N=512 \(nmax, symmetric subspace\) $need: lower nmax \(set nmax\) or raise the limit" \
  "barrier: N=512 \(nmax, general subspace\) $need: lower nmax \(set nmax\) or raise the limit" \
  "pull: N=512 \(nmax, symmetric subspace\) $need: lower nmax \(set nmax\) or raise the limit"
refused "equilibrium under 230 MB: its arrays at its cap N = 340 do not fit" 230000 \
  'spheroid v=0.8' 'equilibrium v=0.6' \
  "equilibrium: N=340 \(the equilibrium's largest\) $need: raise the limit"
refused "table field n=400 and table line n=100000 under 230 MB" 230000 \
  'spheroid v=0.8; set rate 1' 'table field n=400 f.tsv; table line z at=0 n=100000 l.tsv' \
  "table: the field on 400 x 400 points at N=[0-9]+ \(symmetric subspace\) $need: fewer points \(n=K\), lower N or raise the limit" \
  "table: the line of 100000 points at N=[0-9]+ \(symmetric subspace\) $need: fewer points \(n=K\), lower N or raise the limit"
[ ! -e f.tsv ] && [ ! -e l.tsv ]
ok $? "the refused tables wrote no file"
# without -k the script stops at the refusal, exit 3
out=$( (ulimit -v 230000 && timeout 60 "$VESIFLOW" -n -q -e 'spheroid v=0.8; equilibrium v=0.6; show N') 2>&1); st=$?
[ $st = 3 ] && ! printf '%s\n' "$out" | grep -q '^N = '
ok $? "a script stops at the refused command with exit 3 (exit $st)"
# what fits runs: the field on 40 x 40 points and a fold at N = 24 (and 36) under the same limits
out=$(limited 230000 'spheroid v=0.8; set rate 1; table field n=40 f.tsv'); st=$?
[ $st = 0 ] && [ "$(grep -vc "^#" f.tsv)" = 1601 ]
ok $? "table field n=40 under 230 MB runs (exit $st)"
done_testing
