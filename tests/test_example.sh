#!/bin/sh
# docs/examples/equilibrium_spectrum.c, built against libvesiflow without touching
# GSL's error handler, prints the numbers the workbench prints for the same scene.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
EX=$(dirname "$VESIFLOW")/docs/examples/equilibrium_spectrum
out=$("$EX" 2>&1); ok $? "the example runs"
ref=$("$VESIFLOW" -n -e 'equilibrium v=0.9; spectrum noerror' 2>&1); ok $? "the workbench runs"
e_ex=$(printf '%s\n' "$out" | sed -n 's/^e = //p')
e_wb=$(printf '%s\n' "$ref" | sed -n 's/.* e=\([^ ]*\) .*/\1/p')
close() { awk -v a="$1" -v b="$2" 'BEGIN { d = a - b; if (d < 0) d = -d; s = b < 0 ? -b : b;
  exit !(a != "" && b != "" && d <= 1e-8 * (s > 1 ? s : 1)) }'; }
close "$e_ex" "$e_wb"; ok $? "e: example $e_ex, workbench $e_wb"
rows() { printf '%s\n' "$1" | awk -F'\t' '$1 ~ /^[0-9]+$/ { print $1, $2, $4, $5 }'; }
rows "$out" > ex.txt; rows "$ref" > wb.txt
is "$(wc -l < ex.txt)" 8 "the example prints 8 growth rates"
is "$(cut -d' ' -f1,3,4 ex.txt)" "$(cut -d' ' -f1,3,4 wb.txt)" "the same parities and kinds, in the same order"
while read -r k re parity kind; do
  w=$(awk -v k="$k" '$1 == k { print $2 }' wb.txt)
  if [ "$kind" = translation ]; then
    awk -v a="$re" -v b="$w" 'BEGIN { exit !(a < 1e-9 && a > -1e-9 && b < 1e-9 && b > -1e-9) }'
    ok $? "k=$k translation: growth rate 0 at rest ($re, $w)"
  else
    close "$re" "$w"; ok $? "k=$k $parity: example $re, workbench $w"
  fi
done < ex.txt
done_testing
