#!/bin/sh
# `load contour FILE`: a meridian given as points (include/vesiflow/contour.h) against
# closed forms and the program's own shapes.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
V=$VESIFLOW
num() { sed -n "s/^$1 = //p" "$2" | sed 's/^\([-+]\{0,1\}[0-9][-+0-9.e]*\) [^ ].*/\1/'; }

# A v = 0.8 prolate spheroid from its closed form, rho = R sin(th), z = L cos(th) at
# unevenly spaced th, in other units (7x) and offset in z, bottom pole first, CSV with
# the columns in the order z, rho: e must be the closed form's 1.50496727727834 (the
# semi-axes are the program's spheroid of v = 0.8, a = 1).
$V -n -e 'spheroid v=0.8; set digits 17; show L R' > axes.txt 2>&1
L=$(num L axes.txt) R=$(num R axes.txt)
awk -v L="$L" -v R="$R" 'BEGIN { m = 100; print "z,rho";
  for (k = m - 1; k >= 0; k--) { th = 3.141592653589793 * (k + 0.5 + 0.3 * sin(1.7 * k)) / m;
    printf "%.16g,%.16g\n", 7 * L * cos(th) + 3, 7 * R * sin(th) } }' > spheroid.csv
$V -n -e 'load contour spheroid.csv; set digits 17; show e v L' > sph.txt 2>&1; st=$?
is $st 0 "load contour of a sampled spheroid"
e=$(num e sph.txt) v=$(num v sph.txt)
ok "$(awk -v e="$e" 'BEGIN { d = e - 1.50496727727834; print (d < 1e-8 && d > -1e-8) ? 0 : 1 }')" \
  "v = 0.8 spheroid from 100 uneven points (7x, offset, reversed): e = $e (closed form 1.50496727727834)"
ok "$(awk -v v="$v" 'BEGIN { d = v - 0.8; print (d < 1e-9 && d > -1e-9) ? 0 : 1 }')" "  v = $v"
grep -q 'taken in reverse' sph.txt; ok $? "  the reversed order is said"
a=$(sed -n 's/.*(a = \([^ ]*\) in.*/\1/p' sph.txt)
ok "$(awk -v a="$a" 'BEGIN { d = a - 7; print (d < 1e-8 && d > -1e-8) ? 0 : 1 }')" "  the scale found: a = $a (7)"
grep -q 'up-down symmetric' sph.txt; ok $? "  symmetric within the fit"

# The v = 0.6 equilibrium's own `table profile` (10 digits, Fejer nodes without the
# poles): e within 1e-8 of the equilibrium's.
$V -n -e 'equilibrium v=0.6; table profile p6.tsv; set digits 17; show e; load contour p6.tsv; show e' > eq.txt 2>&1
e0=$(sed -n 's/^e = //p' eq.txt | head -n 1) e1=$(sed -n 's/^e = //p' eq.txt | tail -n 1)
ok "$(awk -v a="$e0" -v b="$e1" 'BEGIN { d = a - b; print (d < 1e-8 && d > -1e-8) ? 0 : 1 }')" \
  "v = 0.6 equilibrium from its table profile: e = $e1 against $e0"

# A pear (the general space): a v = 0.8 spheroid with an even harmonic, sampled; the fit
# is general and its asymmetry that of the shape.
$V -n -e 'spheroid v=0.8; set symmetry general; set digits 17; show asym' > pear0.txt 2>&1
awk -v L="$L" -v R="$R" 'BEGIN { m = 120; print "rho z";
  for (k = 0; k < m; k++) { th = 3.141592653589793 * (k + 0.5) / m;
    printf "%.16g %.16g\n", R * sin(th) * (1 + 0.15 * cos(th)), L * cos(th) } }' > pear.tsv
$V -n -e 'load contour pear.tsv' > pear.txt 2>&1; st=$?
is $st 0 "load contour of a pear"
grep -q 'general shape' pear.txt; ok $? "  fitted in the general space"

# Noisy points (1e-4 of the size): N stops where the noise floor is met, the distance is
# the noise's, e is close.
awk -v L="$L" -v R="$R" 'BEGIN { srand(7); m = 400;
  for (k = 0; k < m; k++) { th = 3.141592653589793 * (k + 0.5) / m;
    printf "%.16g %.16g\n", R * sin(th) + 1e-4 * (rand() - 0.5), L * cos(th) + 1e-4 * (rand() - 0.5) } }' > noisy.txt
$V -n -e 'load contour noisy.txt; set digits 17; show e N' > noisy.out 2>&1
d=$(sed -n 's/.*rms distance \([^ ]*\) a.*/\1/p' noisy.out) N=$(num N noisy.out) e=$(num e noisy.out)
ok "$(awk -v d="$d" 'BEGIN { print (d > 2e-5 && d < 4e-5) ? 0 : 1 }')" \
  "noisy points (uniform, width 1e-4): rms distance $d (the noise's normal part 2.9e-5), N = $N"
ok "$(awk -v e="$e" 'BEGIN { d = e - 1.50496727727834; print (d < 1e-3 && d > -1e-3) ? 0 : 1 }')" \
  "  e = $e within 1e-3 of the closed form"
done_testing
