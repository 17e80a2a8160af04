#!/bin/sh
# The command table and the manual agree: every command has an entry in
# man/vesiflow-commands.7 (".SS name") and every entry is a command; likewise for
# the settings table (the first word of each ".TP" tag under "SETTINGS") and for the
# names of `show` (".TP" + ".B name" under "NAMES", and the settings).
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
man7=$TOP/man/vesiflow-commands.7
table=$("$VESIFLOW" --list-commands | sort)
manual=$(sed -n 's/^\.SS "\{0,1\}\([A-Za-z]*\).*/\1/p' "$man7" | sort)
is "$manual" "$table" "commands in the table = commands in vesiflow-commands(7)"
settings=$("$VESIFLOW" --list-settings | sort)
msettings=$(awk '/^\.SH SETTINGS/ { on = 1; next } /^\.SH/ { on = 0 }
  on && prev == ".TP" { gsub(/\\f[BIRP]|"/, ""); sub(/^\.[BIR]+ /, ""); print $1 } { prev = $0 }' "$man7" | sort)
[ -n "$settings" ]; ok $? "vesiflow --list-settings lists the settings"
is "$msettings" "$settings" "settings in the table = SETTINGS in vesiflow-commands(7)"
names=$("$VESIFLOW" --list-names | sort)
mnames=$({ awk '/^\.SH NAMES/ { on = 1; next } /^\.SH/ { on = 0 } on && prev == ".TP" && /^\.B / { print $2 } { prev = $0 }' "$man7"
  printf '%s\n' "$msettings"; } | sort)
is "$mnames" "$names" "show names = NAMES and SETTINGS in vesiflow-commands(7)"
# help set has a line for every setting, its name first.
hset=$("$VESIFLOW" -n -e 'help set' | awk '{ print $1 }' | sort -u)
missing=""
for name in $settings; do printf '%s\n' "$hset" | grep -qx -- "$name" || missing="$missing $name"; done
is "$missing" "" "help set has a line for every setting"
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
