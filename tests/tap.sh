# Minimal TAP helpers for the shell tests (sourced).
# Environment from make check: top_srcdir, top_builddir.
: "${top_srcdir:=$(cd "$(dirname "$0")/.." && pwd)}"
: "${top_builddir:=.}"
VESIFLOW=${VESIFLOW:-$(cd "$top_builddir" && pwd)/vesiflow}
TOP=$(cd "$top_srcdir" && pwd)
tap_n=0
tap_failed=0
ok() { # ok COND-STATUS DESCRIPTION
  tap_n=$((tap_n + 1))
  if [ "$1" = 0 ]; then echo "ok $tap_n - $2"; else echo "not ok $tap_n - $2"; tap_failed=$((tap_failed + 1)); fi
}
is() { # is GOT WANT DESCRIPTION
  tap_n=$((tap_n + 1))
  if [ "$1" = "$2" ]; then echo "ok $tap_n - $3"
  else
    echo "not ok $tap_n - $3"
    printf '%s\n' "# got:  $1" "# want: $2" | head -40
    tap_failed=$((tap_failed + 1))
  fi
}
done_testing() { echo "1..$tap_n"; [ $tap_failed = 0 ]; }
# A private HOME and working directory for each test script.
WORK=$(mktemp -d "${TMPDIR:-/tmp}/vf-test.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
HOME=$WORK/home
mkdir -p "$HOME"
export HOME
unset VESIFLOW_HISTORY GNUPLOT
cd "$WORK"
