#!/bin/sh
# barrier sweep's scheduler (vf_barrier_sweep, barrier.h): the rates of a sweep side by side on two
# threads, each path on one core until the others run out of rates, then on the cores they
# left.  One of the threaded tests of make check-tsan.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
vf() { "$VESIFLOW" -n -q "$@"; }

# A sweep's rates side by side on two threads: each rate still starts from the
# previous rate's stable state, so the rows are those of one thread within their error
# estimates, each L_stable is the free stationary state at its rate (the stable branch
# from below), and the scene is left at the last rate's state.
pre='equilibrium v=0.5 tol=1e-5; set nmax 43; resample N=43'
OMP_NUM_THREADS=1 vf -e "$pre; continue rate 2 ds=0.5 folds=1 fixed; save sweep0.vfs" > /dev/null 2>&1
one=$(OMP_NUM_THREADS=1 vf -e 'load sweep0.vfs; barrier sweep 0.966 0.962 n=3' 2>&1)
two=$(OMP_NUM_THREADS=2 vf -e 'load sweep0.vfs; barrier sweep 0.966 0.962 n=3; show rate L' 2>&1)
ref=$(OMP_NUM_THREADS=1 vf -e "$pre; continue rate 0.962 ds=0.5 fixed; show L" 2>&1 | sed -n 's/^L = \([^ ]*\).*/\1/p')
printf '%s\n%s\n' "$one" "$two" | awk -F'\t' -v ref="${ref:-0}" '
  function abs(x) { return x < 0 ? -x : x }
  /^0\.9/ && NF >= 5 { k = (r[$1] == "") ? 0 : 1; if (!k) { r[$1] = $2; e[$1] = $3; l[$1] = $4; n++ }
    else { m++; if (!(abs($2 - r[$1]) <= e[$1] + $3 + 1e-9 * $2 && abs($4 - l[$1]) <= 1e-8 * $4)) bad = 1;
      if ($2 + 0 <= 0) bad = 1; last = $4 } }
  /^rate = / { rate = $0; sub(/^rate = /, "", rate); sub(/ .*/, "", rate) }
  /^L = / { L = $0; sub(/^L = /, "", L); sub(/ .*/, "", L) }
  END { exit !(n == 3 && m == 3 && !bad && rate == 0.962 && abs(last - ref) <= 1e-8 * ref && L == last) }'
ok $? "barrier sweep on two threads: the rows of one thread within their errors, L_stable at 0.962 = $ref (the stable branch), the scene left there"
done_testing
