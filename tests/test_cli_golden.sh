#!/bin/sh
# Golden tests: each scripts/NAME.vf with a tests/golden/NAME.out runs, and its output
# (standard output and error together) must equal the stored one.
# Small numbers (scientific notation with an exponent of -7 or less: residuals, drifts,
# velocities of stationary states, error estimates at the solver tolerance) are masked
# as ~0 on both sides, since they depend on the order of floating-point operations of
# the BLAS in use; the rest are compared to 6 significant digits.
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
  # and every other number is compared to 6 significant digits: the tenth digit of a
  # point next to a fold, and the seventh of an error estimate there, move with the
  # rounding of a changed summation order.  The progress lines of a sweep's paths side
  # by side (`path rate=...`) come in the order the threads reach them: left out.
  mask() { sed -E '/^path rate=/d; s/[-+]?[0-9]+(\.[0-9]+)?e-(0?[7-9]|[1-9][0-9]+)/~0/g' "$1" |
    perl -pe 's/(?<![\w.])([-+]?[0-9]+\.[0-9]+(?:e[-+]?[0-9]+)?)/sprintf("%.6g", $1)/ge'; }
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
