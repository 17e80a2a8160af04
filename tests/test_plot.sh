#!/bin/sh
# plot KIND: files through gnuplot (skipped without it), gnuplot errors read back,
# standalone scripts that gnuplot parses, and the fallback when gnuplot is missing;
# table mode K.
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
# The shape's script: the flow axis horizontal at equal scales, a margin around the
# curve, a canvas as elongated as the shape, a title naming v, the rate and t.
out=$(GNUPLOT=/nonexistent/gnuplot $V -n -e 'spheroid v=0.7; set rate 0.5; plot shape to sh.png script sh.gp' 2>&1)
is "$(echo "$out" | head -1)" "plot: wrote sh.gp" "plot ... script says what it wrote"
grep -q '^set size ratio -1$' sh.gp; ok $? "  equal scales"
grep -q "^set xlabel 'z/a'" sh.gp && grep -q "^set ylabel 'rho/a'" sh.gp; ok $? "  z horizontal, rho vertical"
grep -q "^set title 'prolate, N = [0-9]*: v = 0.7, rate = 0.5 kappa/(eta a^3), t = 0'" sh.gp; ok $? "  the title names v, the rate and t"
size=$(sed -n 's/^set terminal pngcairo size \([0-9]*\),\([0-9]*\)$/\1 \2/p' sh.gp)
L=$($V -n -e 'spheroid v=0.7; print L' 2>&1)
R=$($V -n -e 'spheroid v=0.7; print Rmax' 2>&1)
awk -v s="$size" -v L="$L" -v R="$R" -v xr="$(sed -n 's/^set xrange \[\(.*\):\(.*\)\]$/\2/p' sh.gp)" \
  -v yr="$(sed -n 's/^set yrange \[\(.*\):\(.*\)\]$/\2/p' sh.gp)" 'BEGIN {
  split(s, a, " "); ok = a[1] > a[2] && a[2] >= 300 && xr > L && xr < 1.2 * L && yr > R && yr < 1.5 * R
  printf "# canvas %s, z range %s for L = %s, rho range %s for Rmax = %s\n", s, xr, L, yr, R
  exit !ok }'
ok $? "  the canvas is wider than high; the ranges hold the curve with a margin"
# Columns against a column: every name with its unit on the axis, the key outside, a log
# axis where the values span decades; the title names the scene.
GNUPLOT=/nonexistent/gnuplot $V -n -e 'equilibrium v=0.9; set rate 2; run 0.3 every=0.03; plot history vn script h.gp; plot history t L R script h2.gp; plot profile H sigma script p.gp' > /dev/null 2>&1
grep -q '^set logscale y$' h.gp; ok $? "history vn (1.0 to 0.004): a log axis"
grep -q '^set logscale y$' h2.gp; ok $((1 - $?)) "history L R: a linear axis"
GNUPLOT=/nonexistent/gnuplot $V -n -e 'spheroid v=0.8; plot profile rho against s script prho.gp; run 0.2 every=0.02; plot history t area_drift vn script hd.gp' > /dev/null 2>&1
grep -q '^set logscale y$' prho.gp; ok $((1 - $?)) "profile rho against s (small only at the poles): a linear axis"
grep -q '^set logscale y$' hd.gp; ok $? "history area_drift beside vn (scales decades apart): a log axis"
grep -q "^set ylabel 'L / a,  R / a'" h2.gp && grep -q '^set key outside right top$' h2.gp; ok $? "  both names and the unit on the axis, the key outside"
grep -q "^set title 'profile against tau: prolate, N = [0-9]*: v = 0.9, rate = 2 kappa/(eta a^3), t = 0.3'" p.gp; ok $? "profile: the title names the scene"
# plot profile Y... against s|z: the arc length from the upper pole (table profile's s
# column) or z on the x axis, in the current length unit.
GNUPLOT=/nonexistent/gnuplot $V -n -e 'spheroid v=0.8; set units R0; plot profile H against s script ps.gp; plot profile rho against z script pz.gp' > /dev/null 2>&1
grep -q "^set xlabel 's / R0  (arc length from the upper pole)'" ps.gp && grep -q "^set title 'profile against s: " ps.gp; ok $? "profile against s: the x axis is the arc length in R0"
awk '/^\$profile << EOD$/ { on = 1; getline; ok = $0 == "# s H"; next } on && /^EOD$/ { exit } on { n++; if ($1 < prev) ok = 0; prev = $1 } END { exit !(ok && n > 10) }' ps.gp; ok $? "  its datablock holds s and H, s increasing"
grep -q "^set xlabel 'z / R0'" pz.gp && grep -q "^set ylabel 'rho / R0'" pz.gp; ok $? "profile against z: z on the x axis, in R0"
is "$($V -n -e 'sphere; plot profile H against rho' 2>&1)" "-e:1: error: plot: profile: against 'rho': expected tau, s (arc length) or z" "profile against an unknown axis"
is "$($V -n -e 'sphere; plot profile H against' 2>&1)" "-e:1: error: plot: profile: missing tau, s or z after against" "profile: against without an axis"
is "$($V -n -e 'sphere; plot profile against s' 2>&1)" "-e:1: error: plot: profile: missing column name (rho, z, H, sigma, v_rho, v_z, v_n, s)" "profile: no column before against"
# table profile's s: the sphere's s = pi a tau at every node; an up-down symmetric
# spheroid's s at mirror nodes adds up to its meridian length, 2 L E(1 - R^2/L^2) for the
# prolate ellipse of half-length L and radius R (E by the arithmetic-geometric mean).
$V -n -e 'sphere; set digits 17; table profile sp.tsv' > /dev/null 2>&1
is "$(sed -n 2p sp.tsv | tr '\t' ' ')" "tau rho z H sigma v_rho v_z v_n s" "table profile: s is the last column"
is "$(head -n 1 sp.tsv)" "# units: tau 1, rho a, z a, H 1/a, sigma kappa/a^2, v_rho kappa/(eta a^2), v_z kappa/(eta a^2), v_n kappa/(eta a^2), s a" "  the header follows a comment line of the units"
grep -v '^#' sp.tsv | awk -F '\t' 'NR > 1 { d = $9 - 3.14159265358979324 * $1; if (d < 0) d = -d; if (d > m) m = d; n++ }
  END { printf "# sphere: max |s - pi tau| = %.3g over %d nodes\n", m, n; exit !(n > 10 && m < 1e-13) }'
ok $? "  sphere: s = pi a tau at every node"
$V -n -e 'spheroid v=0.8; set digits 17; set units R0; table profile el.tsv; print L; print R' > el.txt 2>&1
grep -q '^# units: tau 1, rho R0, z R0, .*, s R0$' el.tsv; ok $? "  in the units of set units (R0)"
grep -v '^#' el.tsv | awk -F '\t' -v L="$(sed -n 1p el.txt)" -v R="$(sed -n 2p el.txt)" 'NR > 1 { s[NR - 1] = $9; n = NR - 1 } END {
  m = 1 - R * R / (L * L); a = 1; b = sqrt(1 - m); c2 = m; sum = c2 / 2; p = 1
  for (k = 0; k < 8; k++) { c = (a - b) / 2; t = (a + b) / 2; b = sqrt(a * b); a = t; sum += p * c * c; p *= 2 }
  E = 3.14159265358979324 / (2 * a) * (1 - sum); want = 2 * L * E; worst = 0
  for (i = 1; i <= n; i++) { d = s[i] + s[n + 1 - i] - want; if (d < 0) d = -d; if (d > worst) worst = d }
  printf "# spheroid v = 0.8: meridian length %.15g, max |s_i + s_(n+1-i) - length| = %.3g\n", want, worst
  exit !(n > 10 && worst < 1e-12 * want) }'
ok $? "  spheroid v = 0.8: s at the lower pole is the ellipse's meridian length"
# plot shape half: z >= 0 only (the range starts at the mid-plane), overlays kept.
GNUPLOT=/nonexistent/gnuplot $V -n -e 'spheroid v=0.7; save hs.vf; set rate 0.5; plot shape half with hs.vf script hh.gp' > /dev/null 2>&1
grep -q '^set xrange \[0:' hh.gp && grep -q "^set title 'z >= 0: prolate, N = " hh.gp; ok $? "shape half: the range starts at z = 0, the title says so"
grep -q "title 'hs.vf'" hh.gp && grep -q '^set key outside right top$' hh.gp; ok $? "  the saved state drawn over it, the key outside"
GNUPLOT=/nonexistent/gnuplot $V -n -e 'spheroid v=0.7; plot shape half to h1.png script h1.gp; plot shape to f1.png script f1.gp' > /dev/null 2>&1
awk -v a="$(sed -n 's/^set terminal pngcairo size \(.*\)$/\1/p' h1.gp)" -v b="$(sed -n 's/^set terminal pngcairo size \(.*\)$/\1/p' f1.gp)" 'BEGIN {
  split(a, x, ","); split(b, y, ","); printf "# canvas half %s, whole %s\n", a, b; exit !(x[2] / x[1] > y[2] / y[1]) }'
ok $? "  the half's canvas is less elongated than the whole shape's"
$V -n -e 'equilibrium v=0.9; set symmetry off; set rate 1; run 0.01; plot shape half script x.gp' > /dev/null 2>&1; ok $? "shape half of a shape with symmetry off but symmetric: drawn"
is "$($V -n -e 'sphere; plot curvature' 2>&1)" "-e:1: error: plot: unknown plot kind 'curvature' (known: shape, history, equilibria, profile, branch, spectrum, mode, path, field)" "unknown plot kind"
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
  # An output file that cannot be created: a clear error, nothing on standard output.
  $V -n -e 'sphere; plot shape to /nonexistent/s.png' > out.txt 2> err.txt; st=$?
  is "$(cat err.txt)" "-e:1: error: plot: cannot write /nonexistent/s.png: No such file or directory" "unwritable output file: the file and the reason"
  is $st 1 "  exit 1"
  is "$(wc -c < out.txt | tr -d ' ')" 0 "  nothing on standard output"
  mkdir d.png
  $V -n -e 'sphere; plot shape to d.png' > out.txt 2> err.txt; st=$?
  is "$(cat err.txt)" "-e:1: error: plot: d.png: Is a directory" "output file is a directory"
  is "$(wc -c < out.txt | tr -d ' ')-$st" 0-1 "  exit 1, nothing on standard output"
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
  for i in 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18; do skip "gnuplot not installed"; done
fi

# Every kind, on small fast scenes.  KINDS: file stem and plot arguments.
export OPENBLAS_NUM_THREADS=1
KINDS='eq:equilibria
pr:profile H sigma
ps:profile H against s
pz:profile rho v_n against z
br:branch
br2:branch sigma0
sp:spectrum
spi:spectrum index n=3
m1:mode 1
fi:field vz_over_z
hi:history L
hi2:history t L R
sh:shape
shw:shape with st.vf
shh:shape half with st.vf
pa:path
pa2:path F e'
scene() { # the scene, with one plot command per kind: $1 the command, ARGS and STEM
  # standing for the kind's arguments and file stem
  line() { for k in "$@"; do
    args=$(echo "$KINDS" | sed -n "s/^$k://p")
    echo "$cmd" | sed "s/ARGS/$args/g; s/STEM/$k/g"
  done; }
  cmd=$1
  echo 'equilibrium v=0.9'
  line eq pr ps pz
  echo 'continue rate 1 ds=1'
  line br br2
  echo 'spectrum n=4; table spectrum sp-table.tsv'
  line sp spi m1 fi
  echo 'save st.vf; spheroid v=0.9 N=24; run 0.05 every=0.01'
  line hi hi2 sh shw shh
  echo 'equilibrium v=0.4; set model slender; barrier rate=0.3'
  line pa pa2
}
stems=$(echo "$KINDS" | sed 's/:.*//')

# plot field: the quantity is one of the table's columns
is "$($V -n -e 'sphere; plot field pressure' 2>&1)" "-e:1: error: plot: field: unknown quantity 'pressure' (speed, vz_over_z, psi, u_rho, u_z)" "plot field: unknown quantity"

# table mode K
out=$($V -n -e 'equilibrium v=0.9; spectrum n=4; table mode 1 m.tsv; table mode 99' 2>&1 >/dev/null)
is "$out" "-e:1: error: table: mode 99: the last spectrum has 22 modes (K = 0..21)" "table mode K out of range"
is "$(sed -n 2p m.tsv)" "$(printf 'tau\tnormal_displacement')" "table mode K: header after the units"
is "$(wc -l < m.tsv | tr -d ' ')" 202 "  200 nodes"
is "$(awk -F '\t' 'NR > 2 && ($2 > 1 || $2 < -1 || $2 != $2 + 0) { bad++ } END { print bad + 0 }' m.tsv)" 0 "  normalised, numbers only"

# Without gnuplot: `to FILE` writes FILE.gp for every kind, and says so.
mkdir nogp && cd nogp
GNUPLOT=/nonexistent $V -n -f /dev/stdin > out.txt 2> err.txt <<EOF2
$(scene 'plot ARGS to STEM.png')
EOF2
is $? 0 "missing gnuplot: every kind exits 0"
for k in $stems; do
  [ -s $k.png.gp ] && grep -q "wrote $k.png.gp: run 'gnuplot $k.png.gp' to make $k.png" err.txt
  ok $? "  $k: $k.png.gp written, and said so"
done
cd ..

# Standalone scripts: `script FILE` with `to FILE`, run by gnuplot afterwards.
mkdir scripts && cd scripts
GNUPLOT=/nonexistent $V -n -f /dev/stdin > out.txt 2> err.txt <<EOF2
$(scene 'plot ARGS script STEM.gp to STEM.png')
EOF2
is $? 0 "plot KIND script FILE: exit 0"
for k in $stems; do
  grep -q '<< EOD$' $k.gp; ok $? "  $k.gp holds its data as datablocks"
done
# the spectrum's key outside the data, its title the number of modes drawn and the scene
grep -q '^set key outside right top$' sp.gp; ok $? "spectrum: the key outside the data"
n=$(grep -v '^#' sp-table.tsv | awk -F '\t' 'NR > 1 { n++ } END { print n }')
grep -q "^set title 'spectrum: the leading 8 of $n modes'.\"\\\\n\".'prolate, N = [0-9]*: v = 0.9, rate = 1 kappa/(eta a^3), t = 0'" sp.gp
ok $? "  the title: the leading 8 of the $n modes, v, rate and N"
grep -q "^set title 'spectrum: the leading 3 of $n modes'" spi.gp && grep -q "^set ylabel 'Re lambda  \[kappa/(eta a^3)\]'" spi.gp
ok $? "  n=3: the leading 3; the growth rate in kappa/(eta a^3)"
grep -q "^set title 'mode 1: lambda = -\{0,1\}[0-9.e-]* kappa/(eta a^3) (" m1.gp; ok $? "mode: its growth rate at six digits with its unit in the title"
grep -q "^set ylabel 'F  \[kappa/a\],  e = E/(8 pi kappa)'" pa2.gp && grep -q "^set title 'stationary branch, v = 0.9'" br.gp
ok $? "path: the force in kappa/a; branch: the title names v"
cd ..

if gp=$(command -v gnuplot); then
  # With gnuplot: every kind to every picture type gnuplot has a terminal for (type from
  # the extension, checked by the file's magic bytes), and on the dumb terminal, in one
  # session.
  terms=$("$gp" -e 'set terminal' 2>&1)
  have() { echo "$terms" | grep -q "^ *$1 "; }
  mkdir png && cd png
  { echo 'set terminal dumb'
    scene 'plot ARGS to STEM.png; plot ARGS to STEM.svg; plot ARGS to STEM.pdf; echo @STEM; plot ARGS'; } > all.vf
  if ! have pngcairo || ! have svg || ! have pdfcairo; then
    sed -i 's/; plot [^;]* to [a-z0-9]*\.\(png\|svg\|pdf\)//g' all.vf # only the dumb terminal
  fi
  $V -n -f all.vf > out.txt 2> err.txt
  is $? 0 "every kind to PNG, SVG, PDF and the dumb terminal in one session"
  is "$(cat err.txt)" "" "  no errors or warnings"
  magic() { # FILE TYPE: the file begins as its type does
    case $2 in
      png) [ "$(head -c 4 "$1" | tail -c 3)" = PNG ] ;;
      svg) head -c 400 "$1" | grep -q '<svg' ;;
      pdf) [ "$(head -c 5 "$1")" = "%PDF-" ] ;;
    esac; }
  for type in png svg pdf; do
    term=$type; [ $type = svg ] || term=${type}cairo
    for k in $stems; do
      if ! have pngcairo || ! have svg || ! have pdfcairo; then skip "gnuplot has no $term terminal"; continue; fi
      [ -s $k.$type ] && magic $k.$type $type; ok $? "  $k.$type is a non-empty $type"
    done
  done
  for k in $stems; do
    awk -v k="@$k" '$0 == k { on = 1; next } /^@/ { on = 0 } on && /[+|]/ { n++ } END { exit !(n >= 8) }' out.txt
    ok $? "  $k on the dumb terminal"
  done
  ls | grep -q '\.tmp\.'; ok $((1 - $?)) "  no temporary files left"
  cd ..
  for k in $stems; do
    (cd nogp && rm -f $k.png && "$gp" $k.png.gp > /dev/null 2> gp.err && [ -s $k.png ] && [ ! -s gp.err ])
    ok $? "the fallback $k.png.gp makes $k.png"
    (cd scripts && rm -f $k.png && "$gp" $k.gp > /dev/null 2> gp.err && [ -s $k.png ] && [ ! -s gp.err ])
    ok $? "gnuplot runs the standalone $k.gp"
  done
  # gnuplot's errors come back for any kind; the session goes on.
  out=$($V -n -k -e 'equilibrium v=0.9; set terminal nosuchterminal; plot equilibria; set terminal dumb; plot equilibria' 2>&1 >/dev/null); st=$?
  case $out in "-e:1: error: plot: gnuplot: unknown or ambiguous terminal type"*) ok 0 "gnuplot's error read back (equilibria)";;
    *) ok 1 "gnuplot's error read back (equilibria): $out";; esac
  is $st 1 "  exit 1"
  out=$($V -n -e 'equilibrium v=0.9; spectrum n=4; set terminal dumb; plot spectrum' 2>&1)
  echo "$out" | grep -q 'translation'; ok $? "dumb terminal: the translation is labelled"
  out=$($V -n -e 'sphere; set terminal window; plot shape' 2>&1); st=$?
  case $st:$out in 0:*|"1:-e:1: error: plot: this gnuplot has no window terminal"*) ok 0 "set terminal window: a window or a clear error";;
    *) ok 1 "set terminal window: $out";; esac
else
  n=$(( $(echo "$stems" | wc -l) * 6 + 7 ))
  i=0; while [ $i -lt $n ]; do skip "gnuplot not installed"; i=$((i + 1)); done
fi
# L0 of `plot branch` says what it is: at rest from an equilibrium, the loaded state's own
# (at its rate) after `load` of a state in flow (it was labelled "at rest" there too).
$V -n -q -e 'equilibrium v=0.9; set rate 2; stationary; save flow.vf' > /dev/null 2>&1
$V -n -q -e 'load flow.vf; continue rate 2.2 ds=1; plot branch script lb.gp' > /dev/null 2>&1
grep -q "L0 = 1.52871 a: the loaded state''s, at rate 2)" lb.gp
ok $? "plot branch after load of a state in flow: L0 is the loaded state's, at rate 2"
$V -n -q -e 'equilibrium v=0.9; continue rate 0.5 ds=1; plot branch script rb.gp' > /dev/null 2>&1
grep -q "L0 = 1.48037 a at rest)" rb.gp; ok $? "  and at rest from an equilibrium"
done_testing
