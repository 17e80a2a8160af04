#!/bin/sh
# Golden tests: each scripts/NAME.vf with a tests/golden/NAME.out runs, and its output
# (standard output and error together) must equal the stored one.
# Numbers at round-off level (scientific notation with an exponent of -9 or less:
# residuals, drifts, velocities of stationary states) are masked as ~0 on both sides,
# since they depend on the order of floating-point operations of the BLAS in use.
# Regenerate one with: VF_GOLDEN_UPDATE=1 make check TESTS=tests/test_cli_golden.sh
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
# The tour takes minutes under AddressSanitizer (it finds a fold); its numbers are
# compared in the normal build, the code paths are exercised by the unit tests there.
build=$(dirname "$VESIFLOW")
grep -q "^SANITIZER_FLAGS = -f" "$build/Makefile" 2>/dev/null && { echo "ok 1 # SKIP sanitizer build"; echo "1..1"; exit 0; }
for exp in "$TOP"/tests/golden/*.out; do
  name=$(basename "$exp" .out)
  script=$TOP/scripts/$name.vf
  [ -f "$script" ] || { ok 1 "$name: scripts/$name.vf missing"; continue; }
  mkdir -p "$WORK/$name" && cd "$WORK/$name"
  "$VESIFLOW" -n "$script" > raw.out 2>&1; st=$?
  mask() { sed -E 's/[-+]?[0-9]+(\.[0-9]+)?e-(0?9|[1-9][0-9]+)/~0/g' "$1"; }
  mask raw.out > got.out
  if [ "${VF_GOLDEN_UPDATE:-0}" = 1 ]; then cp got.out "$exp"; fi
  mask "$exp" > want.out
  if cmp -s got.out want.out; then ok 0 "$name: output matches tests/golden/$name.out"
  else
    ok 1 "$name: output differs from tests/golden/$name.out"
    diff want.out got.out | head -20 | sed 's/^/# /'
  fi
  is $st 0 "$name: exit status"
  cd "$WORK"
done
done_testing
