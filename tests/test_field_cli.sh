#!/bin/sh
# table field: the fluid velocity from the workbench against exact statements: a state at
# rest moves no fluid, far away the flow is the imposed one, the cells marked inside add up
# to the volume, a stationary state's membrane is a streamline of the stream function.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
vf() { "$VESIFLOW" -n -q "$@"; }

# An equilibrium at rest: the membrane does not move and the fluid is at rest everywhere.
out=$(vf -e 'equilibrium v=0.8; table field n=12')
printf '%s\n' "$out" | awk -F'\t' '$1 == "rho" { h = 1; next } h { n++; if ($5 + 0 > m) m = $5 + 0 } END { exit !(n == 144 && m < 1e-8) }'
ok $? "equilibrium v=0.8 at rest: |u| < 1e-8 on 144 points, inside and out ($(printf '%s\n' "$out" | awk -F'\t' '$1 == "rho" { h = 1; next } h && $5 + 0 > m { m = $5 + 0 } END { print m }'))"

# The cells marked inside, each a ring of volume 2 pi rho drho dz over the half z > 0,
# add up to the volume 4 pi / 3 (the unit a is the radius of the sphere of that volume)
# to the grid's O(1/n) on the boundary.
out=$(vf -e 'equilibrium v=0.8; table field n=200 rmax=0.8 zmax=1.9')
printf '%s\n' "$out" | awk -F'\t' -v pi=3.141592653589793 '$1 == "rho" { h = 1; next } h && $7 == 1 { V += 2 * 2 * pi * $1 * (0.8 / 200) * (1.9 / 200) }
  END { e = V / (4 * pi / 3) - 1; if (e < 0) e = -e; print "# volume from the cells: " V " (" e ")"; exit !(e < 5e-3) }'
ok $? "the cells inside the meridian add up to the volume 4 pi / 3"

# At rate 2 on the stationary state: far from the vesicle (30 a) the flow is the imposed
# rate (-rho/2, z), the disturbance of a force-free body falling like 1/r^2.
out=$(vf -e 'equilibrium v=0.9; set rate 2; stationary; table field n=2 rmax=60 zmax=60')
printf '%s\n' "$out" | awk -F'\t' '$1 == "rho" { h = NR } h && NR == h + 4 { dr = $3 + 2 * $1 / 2; dz = $4 - 2 * $2; d = sqrt(dr * dr + dz * dz);
  s = 2 * sqrt($1 * $1 / 4 + $2 * $2); print "# at (" $1 ", " $2 "): |u - u_ext| / |u_ext| = " d / s; exit !(d / s < 1e-3) }'
ok $? "far from the vesicle the flow is the imposed extension"

# The stream function far away is the imposed flow's, psi = rate z rho^2 / 2
# (u_z = (1/rho) dpsi/drho = rate z, u_rho = -(1/rho) dpsi/dz = -rate rho / 2).
out=$(vf -e 'equilibrium v=0.9; set rate 2; stationary; table field n=2 rmax=60 zmax=60 psi')
printf '%s\n' "$out" | awk -F'\t' '$1 == "rho" { h = NR } h && NR == h + 4 { p = 2 * $2 * $1 * $1 / 2; e = ($7 - p) / p; if (e < 0) e = -e;
  print "# psi at (" $1 ", " $2 ") = " $7 " against " p; exit !(e < 1e-4) }'
ok $? "far from the vesicle psi is the imposed flow's rate z rho^2 / 2"

# table line: a profile through the same evaluation as the grid.  The line along rho at
# z = 0.75 through the grid's cell centres (0.25 .. 1.75) gives the grid's row there, and
# the line along z on the axis has u_rho = 0 (the axis is a streamline of the symmetry).
g=$(vf -e 'equilibrium v=0.9; set rate 1; table field n=4 rmax=2 zmax=2')
l=$(vf -e 'equilibrium v=0.9; set rate 1; table line rho at=0.75 from=0.25 to=1.75 n=4')
d=$(printf '%s\n%s\n' "$g" "$l" | awk -F'\t' 'BEGIN { m = 0 } $1 == "rho" { part++; next }
  part == 1 && $2 == 0.75 { u[$1] = $4 } part == 2 { e = $4 - u[$1]; if (e < 0) e = -e; if (!($1 in u)) e = 1; if (e > m) m = e; n++ }
  END { print (n == 4 ? m + 0 : 1) }')
awk -v d="$d" 'BEGIN { exit !(d != "" && d + 0 < 1e-12) }'; ok $? "table line rho at z = 0.75 is the grid's row there (max |u_z| difference $d)"
out=$(vf -e 'equilibrium v=0.9; set rate 1; table line z at=0 n=9')
printf '%s\n' "$out" | awk -F'\t' '$1 == "rho" { h = 1; next } h { n++; if ($3 != 0 || $1 != 0) bad = 1 } END { exit !(n == 9 && !bad) }'
ok $? "table line z on the axis: 9 points, u_rho = 0 on all"

# set bending off: at an equilibrium the bending force is a uniform tension plus a uniform
# pressure (the Euler-Lagrange equation), which the tension absorbs and which moves no fluid,
# so the field in flow is the same; on a spheroid, which is no equilibrium, it is not.  The
# setting is saved and loaded, and barrier, whose energy needs the bending force, refuses.
a=$(vf -e 'equilibrium v=0.9; set rate 2; table line rho at=0.5 n=5')
b=$(vf -e 'equilibrium v=0.9; set rate 2; set bending off; table line rho at=0.5 n=5')
d=$(printf '%s\n%s\n' "$a" "$b" | awk -F'\t' 'BEGIN { m = 0 } $1 == "rho" { part++; i = 0; next }
  part == 1 { u[++i] = $4 } part == 2 { e = $4 - u[++i]; if (e < 0) e = -e; if (e > m) m = e; if (u[i] * u[i] > s) s = u[i] * u[i] }
  END { printf "%.3g", (i == 5 && s > 0) ? m / sqrt(s) : 1 }')
awk -v d="$d" 'BEGIN { exit !(d + 0 < 1e-8) }'; ok $? "bending off at an equilibrium in flow: the same field (max |du_z| / max |u_z| = $d)"
a=$(vf -e 'spheroid v=0.8 N=24; set rate 2; table line rho at=0.5 n=3')
b=$(vf -e 'spheroid v=0.8 N=24; set rate 2; set bending off; table line rho at=0.5 n=3')
[ "$a" != "$b" ]; ok $? "bending off on a spheroid in flow: another field"
w=$(mktemp -d); trap 'rm -rf "$w"' EXIT
out=$(vf -e "spheroid v=0.8 N=24; set bending off; save $w/s.vf" -e "set bending on; load $w/s.vf; show bending; barrier rate=1" 2>&1)
printf '%s\n' "$out" | grep -q '^bending = off$' &&
  printf '%s\n' "$out" | grep -q 'barrier: the effective free energy needs the bending force (set bending on)'
ok $? "bending = off saved and loaded; barrier refused with it off"

# Bad input: a clear error, nothing else.
out=$(vf -e 'equilibrium v=0.9; table field n=1' 2>&1); rc=$?
[ $rc -ne 0 ] && printf '%s\n' "$out" | grep -q "points per side"; ok $? "table field n=1 refused: $out"
out=$(vf -e 'table field' 2>&1); rc=$?
[ $rc -ne 0 ] && printf '%s\n' "$out" | grep -q "no shape"; ok $? "table field without a shape refused: $out"
done_testing
