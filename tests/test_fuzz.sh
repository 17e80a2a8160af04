#!/bin/sh
# Bounded fuzzing (libFuzzer) of the state-file parser and of the command
# language, when clang's libFuzzer is available and the build is not the
# sanitizer build (its gcc runtime cannot be mixed with clang's).  Seeds are in
# tests/fuzz/corpus_*; inputs that once crashed are kept there as regressions.
# VF_FUZZ_SECONDS (default 60) bounds each run; 0 skips.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
secs=${VF_FUZZ_SECONDS:-60}
build=$(dirname "$VESIFLOW") # tap.sh resolved it before moving to a scratch directory
skip() { echo "ok 1 # SKIP $1"; echo "1..1"; exit 0; }
[ "$secs" = 0 ] && skip "VF_FUZZ_SECONDS=0"
grep -q 'fsanitize' "$build/Makefile" 2>/dev/null && grep -q '^SANITIZER_FLAGS = -f' "$build/Makefile" && skip "sanitizer build"
command -v clang >/dev/null 2>&1 || skip "clang not installed"
printf '#include <stdint.h>\n#include <stddef.h>\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }\n' > probe.c
clang -fsanitize=fuzzer probe.c -o probe >/dev/null 2>&1 || skip "libFuzzer not available (Debian: libclang-rt-14-dev)"
CF="-g -O1 -std=c11 -D_DEFAULT_SOURCE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -I$TOP/include -I$build"
LIBS="-L$build/.libs -lvesiflow $(pkg-config --libs gsl) -lm"
export LD_LIBRARY_PATH="$build/.libs${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export ASAN_OPTIONS=detect_leaks=1
clang $CF "$TOP/tests/fuzz/fuzz_state.c" "$TOP/src/core/state.c" $LIBS -o fuzz_state 2> build_state.err
ok $? "build the state-file fuzzer"
# every workbench source but main.c (the harness has its own entry point)
srcs=""
for f in "$TOP"/src/cli/*.c; do [ "$(basename "$f")" = main.c ] || srcs="$srcs $f"; done
curses=$(pkg-config --libs ncursesw 2>/dev/null || pkg-config --libs ncurses 2>/dev/null)
clang $CF "$TOP/tests/fuzz/fuzz_commands.c" $srcs $LIBS $(pkg-config --libs readline 2>/dev/null || echo -lreadline) $curses -o fuzz_commands 2> build_commands.err
ok $? "build the command-language fuzzer"
for t in state commands; do
  mkdir -p "corpus_$t"
  cp "$TOP/tests/fuzz/corpus_$t"/* "corpus_$t"/ 2>/dev/null
  ./fuzz_"$t" -max_total_time="$secs" -rss_limit_mb=2048 -timeout=10 -max_len=4096 \
    -artifact_prefix="$PWD/crash-$t-" "corpus_$t" > "fuzz_$t.log" 2>&1
  st=$?
  [ $st = 0 ] || { tail -30 "fuzz_$t.log" | sed 's/^/# /'; ls crash-$t-* 2>/dev/null | sed 's/^/# artifact: /'; }
  ok $st "fuzz $t for ${secs}s: $(grep -o 'stat::number_of_executed_units: [0-9]*' "fuzz_$t.log" | head -1) $(tail -1 "fuzz_$t.log" | cut -c1-80)"
done
done_testing
