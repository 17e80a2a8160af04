#!/bin/sh
# plot shape: files through gnuplot (skipped without it), gnuplot errors read back,
# standalone scripts that gnuplot parses, and the fallback when gnuplot is missing.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
V=$VESIFLOW
skip() { tap_n=$((tap_n + 1)); echo "ok $tap_n # SKIP $1"; }

# Without gnuplot: `to FILE` writes FILE.gp, plain plot is an error.
out=$(GNUPLOT=/nonexistent/gnuplot $V -n -e 'spheroid v=0.8; plot shape to s.png' 2>&1); st=$?
is "$out" "plot: gnuplot not found (install it or set GNUPLOT); wrote s.png.gp: run 'gnuplot s.png.gp' to make s.png" "missing gnuplot: FILE.gp written instead"
is $st 0 "  exit 0"
grep -q '^\$shape << EOD$' s.png.gp; ok $? "  the script holds the data as a datablock"
out=$(GNUPLOT=/nonexistent/gnuplot $V -n -e 'sphere; plot shape' 2>&1); st=$?
is "$out" "-e:1: error: plot: gnuplot not found (install it or set GNUPLOT); 'plot shape to FILE' or 'plot shape script FILE.gp' writes a script instead" "missing gnuplot: plot on a terminal is an error"
is $st 1 "  exit 1"

# Argument errors.
is "$($V -n -e 'sphere; plot curvature' 2>&1)" "-e:1: error: plot: unknown plot kind 'curvature' (known: shape)" "unknown plot kind"
is "$($V -n -e 'sphere; plot shape to s.jpg' 2>&1)" "-e:1: error: plot: s.jpg: expected a .png, .svg or .pdf file name" "unknown file type"
is "$($V -n -e 'sphere; plot shape to' 2>&1)" "-e:1: error: plot: missing FILE after to" "missing file name"
is "$($V -n -e 'plot shape' 2>&1)" "-e:1: error: plot: no shape yet (use sphere, spheroid or load)" "no shape"

if gp=$(command -v gnuplot); then
  $V -n -e 'spheroid v=0.7 oblate; plot shape to a.png; plot shape to b.svg; plot shape to c.pdf' 2>&1
  ok $? "plot to png, svg, pdf in one session"
  [ -s a.png ] && [ "$(head -c 4 a.png | tail -c 3)" = PNG ]; ok $? "  a.png is a PNG"
  grep -q '<svg' b.svg; ok $? "  b.svg is SVG"
  [ "$(head -c 4 c.pdf)" = "%PDF" ]; ok $? "  c.pdf is PDF"
  ls | grep -q '\.tmp\.'; ok $((1 - $?)) "  no temporary files left"
  out=$($V -n -e 'sphere; set terminal dumb; plot shape' 2>&1)
  echo "$out" | grep -q 'sphere, N = 16'; ok $? "dumb terminal draws on standard output"
  out=$($V -n -e 'sphere; set terminal nosuchterminal; plot shape' 2>&1); st=$?
  case $out in "-e:1: error: plot: gnuplot: unknown or ambiguous terminal type"*) ok 0 "gnuplot's error read back";;
    *) ok 1 "gnuplot's error read back: $out";; esac
  is $st 1 "  exit 1"
  $V -n -e 'spheroid v=0.9; plot shape script s.gp' 2>&1; ok $? "plot shape script"
  "$gp" s.gp > /dev/null 2> gp.err; ok $? "  gnuplot runs the standalone script"
  is "$(cat gp.err)" "" "  without errors"
  "$gp" s.png.gp 2> gp.err && [ -s s.png ]; ok $? "the fallback FILE.gp makes FILE"
else
  for i in 1 2 3 4 5 6 7 8 9 10 11 12; do skip "gnuplot not installed"; done
fi
done_testing
