#!/bin/sh
# set digits D: show, print and table print D significant digits (default 10); with 17
# every printed number reads back as the same double; plots and state files keep 17.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
V=$VESIFLOW
is "$($V -n -e 'print 4*pi/3' 2>&1)" "4.188790205" "default: 10 significant digits"
is "$($V -n -e 'show digits' 2>&1)" "digits = 10" "show digits: the default"
is "$($V -n -e 'set digits 3; print 4*pi/3' 2>&1)" "4.19" "set digits 3"
is "$($V -n -e 'set digits=3; show digits' 2>&1)" "digits = 3" "set digits=3; show digits"
got=$($V -n -e 'set digits 17; print 4*pi/3' 2>&1)
is "$got" "4.1887902047863905" "set digits 17: %.17g"
# the text reads back as the double that was printed: 4 pi / 3 computed again by the
# C library's strtod and printf
back=$(awk -v x="$got" 'BEGIN { printf "%.17g", x + 0 }')
is "$back" "$got" "  the 17 digits read back to the same double"
rt=$(awk 'BEGIN { printf "%.17g", 4 * atan2(0, -1) / 3 }')
is "$got" "$rt" "  the same double as 4 pi / 3 computed by awk"
vol=$($V -n -e 'set digits 17; sphere; show volume' 2>&1)
num=${vol#volume = }; num=${num% a^3}
is "$vol" "volume = $(awk -v x="$num" 'BEGIN { printf "%.17g", x + 0 }') a^3" "show at 17 digits reads back, with its unit ($vol)"
is "${#num}" 18 "  17 significant digits"
# tables follow digits; plot data do not (a table's first row follows its units and header)
t10=$($V -n -e 'equilibrium v=0.9; table equilibria' 2>&1 | sed -n 4p)
t4=$($V -n -e 'equilibrium v=0.9; set digits 4; table equilibria' 2>&1 | sed -n 4p)
e10=$(printf '%s\n' "$t10" | cut -f3)
e4=$(printf '%s\n' "$t4" | cut -f3)
is "$e4" "$(awk -v x="$e10" 'BEGIN { printf "%.4g", x }')" "table equilibria: e with 4 digits"
is "${#e10}" 11 "  and with 10 by default ($e10)"
p17=$($V -n -e 'sphere; set digits 17; table profile' 2>&1 | sed -n 3p | cut -f2)
p3=$($V -n -e 'sphere; set digits 3; table profile' 2>&1 | sed -n 3p | cut -f2)
is "$p3" "$(awk -v x="$p17" 'BEGIN { printf "%.3g", x }')" "table profile follows digits"
GNUPLOT=/nonexistent/gnuplot $V -n -e 'sphere; set digits 3; plot profile rho to p.png' > /dev/null 2>&1
row=$(sed -n '/^\$profile << EOD/,/^EOD/p' p.png.gp | sed -n 3p | cut -d' ' -f2)
is "$row" "$p17" "plot data at 17 digits under set digits 3"
# state files keep 17 digits
$V -n -e 'sphere; set digits 2; set rate 0.123456789012345678; save s.vf' 2>&1
grep -q '^rate = 0.12345678901234568$' s.vf; ok $? "save keeps 17 digits under set digits 2"
# a bad value leaves digits as it was
out=$($V -n -k -e 'set digits 5; set digits 18; show digits' 2>&1)
is "$out" "-e:1: error: set: digits 18: digits must be an integer in [1, 17]
digits = 5" "set digits 18: error, digits unchanged"
done_testing
