#!/bin/sh
# A representative script under valgrind's memcheck: no invalid access, no
# definite or indirect leak (OpenMP's thread stacks are 'possibly lost' by design).
# Skipped without valgrind and in the sanitizer build.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
build=$(dirname "$VESIFLOW")
skip() { echo "ok 1 # SKIP $1"; echo "1..1"; exit 0; }
command -v valgrind >/dev/null 2>&1 || skip "valgrind not installed"
grep -q '^SANITIZER_FLAGS = -f' "$build/Makefile" && skip "sanitizer build"
bin=$build/.libs/vesiflow
[ -x "$bin" ] || bin=$VESIFLOW
LD_LIBRARY_PATH="$build/.libs${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" OMP_NUM_THREADS=1 \
  valgrind --leak-check=full --errors-for-leak-kinds=definite,indirect --error-exitcode=9 -q \
  "$bin" -n -k -e 'equilibrium v=0.95; show e vn sigma0; save s.vf; load s.vf; table profile p.tsv;
                spheroid v=0.9 N=8; set rate 1; print L/R; bogus; show nothing' > vg.out 2> vg.err
st=$?
[ $st = 9 ] && sed 's/^/# /' vg.err | head -40
ok $([ $st != 9 ]; echo $?) "memcheck clean (exit $st; 1 is the deliberate script errors)"
is "$st" "1" "the script's deliberate errors give exit status 1"
done_testing
