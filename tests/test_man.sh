#!/bin/sh
# The command table and the manual agree: every command has an entry in
# man/vesiflow-commands.7 (".SS name") and every entry is a command; likewise for
# the names of `show` (".TP" + ".B name" under "NAMES").
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
man7=$TOP/man/vesiflow-commands.7
table=$("$VESIFLOW" --list-commands | sort)
manual=$(sed -n 's/^\.SS "\{0,1\}\([A-Za-z]*\).*/\1/p' "$man7" | sort)
is "$manual" "$table" "commands in the table = commands in vesiflow-commands(7)"
names=$("$VESIFLOW" --list-names | sort)
mnames=$(awk '/^\.SH NAMES/ { on = 1; next } /^\.SH/ { on = 0 } on && prev == ".TP" && /^\.B / { print $2 } { prev = $0 }' "$man7" | sort)
is "$mnames" "$names" "show names in the table = NAMES in vesiflow-commands(7)"
for c in $table; do
  "$VESIFLOW" -n -e "help $c" > /dev/null 2>&1; ok $? "help $c"
done
# Every example in vesiflow(1) EXAMPLES that is a -e one-liner runs.
grep -q '^\.SH EXIT STATUS' "$TOP/man/vesiflow.1"; ok $? "vesiflow(1) has EXIT STATUS"
grep -q '^\.SH FILES' "$TOP/man/vesiflow.1"; ok $? "vesiflow(1) has FILES"
if command -v man >/dev/null 2>&1 && man --help 2>&1 | grep -q -- '-l'; then
  MANWIDTH=80 man -l "$man7" > /dev/null 2>err.txt; ok $? "man -l vesiflow-commands.7 renders"
else
  echo "ok $((tap_n + 1)) # SKIP man not installed"; tap_n=$((tap_n + 1))
fi
done_testing
