#!/bin/sh
# Bounded fuzzing (libFuzzer) of the state-file parser and of the command language by
# scripts/fuzz, when clang's libFuzzer is available and the build is not the sanitizer
# build.  Seeds are in tests/fuzz/corpus_*, with the corpus of the longer campaign
# (docs/validation.md); inputs that once crashed are kept there as regressions.
# VF_FUZZ_SECONDS (default 60) bounds each run; 0 skips.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
secs=${VF_FUZZ_SECONDS:-60}
build=$(dirname "$VESIFLOW") # tap.sh resolved it before moving to a scratch directory
skip() { echo "ok 1 # SKIP $1"; echo "1..1"; exit 0; }
[ "$secs" = 0 ] && skip "VF_FUZZ_SECONDS=0"
for t in state commands; do
  "$TOP/scripts/fuzz" -t "$secs" -b "$build" -d "$WORK/fuzz" "$t" > "fuzz_$t.out" 2> "fuzz_$t.err"
  st=$?
  [ $st = 77 ] && skip "$(cat "fuzz_$t.err")"
  [ $st = 0 ] || sed 's/^/# /' "fuzz_$t.out" "fuzz_$t.err"
  ok $st "$(head -1 "fuzz_$t.out")"
done
done_testing
