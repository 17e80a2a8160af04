#!/bin/sh
# Golden tests: each scripts/NAME.vf with a tests/golden/NAME.out runs, and its output
# (standard output and error together) must equal the stored one.
# Regenerate one with: VF_GOLDEN_UPDATE=1 make check TESTS=tests/test_cli_golden.sh
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
for exp in "$TOP"/tests/golden/*.out; do
  name=$(basename "$exp" .out)
  script=$TOP/scripts/$name.vf
  [ -f "$script" ] || { ok 1 "$name: scripts/$name.vf missing"; continue; }
  mkdir -p "$WORK/$name" && cd "$WORK/$name"
  "$VESIFLOW" -n "$script" > got.out 2>&1; st=$?
  if [ "${VF_GOLDEN_UPDATE:-0}" = 1 ]; then cp got.out "$exp"; fi
  if cmp -s got.out "$exp"; then ok 0 "$name: output matches tests/golden/$name.out"
  else
    ok 1 "$name: output differs from tests/golden/$name.out"
    diff "$exp" got.out | head -20 | sed 's/^/# /'
  fi
  is $st 0 "$name: exit status"
  cd "$WORK"
done
done_testing
