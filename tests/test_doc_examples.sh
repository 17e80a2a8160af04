#!/bin/sh
# The examples of the documentation run: every fenced block of README.md and docs/*.md
# and every .EX/.EE block of the EXAMPLES sections of the man pages, so that a renamed
# command, argument or setting, or a changed default, cannot leave an example broken.
#
# How a block is marked, and what is done with it (docs/design.md, section 8):
#   ```vesiflow        workbench commands, one session: the lines run in order through
#                      `vesiflow -n` in an empty scratch directory; run in full.
#   ```vesiflow slow   the same, too slow for make check (minutes): only parsed, with
#                      `vesiflow -n --syntax-only` (variables, quotes, command names).
#   ```sh              shell command lines: run in full by sh -e in an empty scratch
#                      directory, the built vesiflow first on PATH; skipped, in words,
#                      when a line starts with an optional program that is missing
#                      (GNU parallel, gnuplot); any other missing program fails.
#   ```sh norun        shell command lines not run here (they install, build, need an
#                      installed library, a cluster, or hold placeholders); the -e
#                      commands of each line that starts with `vesiflow` are parsed.
#   ```text, ```c, ... output, formats, code: not run.
#   man pages          the .EX/.EE blocks of the EXAMPLES section run in full: in
#                      vesiflow(1) as ```sh blocks, in vesiflow-commands(7) as
#                      ```vesiflow blocks; .nf/.fi there is refused.
# A block fails, named FILE:LINE of its opening line, when the program exits non-zero,
# prints an error line (`error: ...`, `FILE:LINE: error: ...`) or prints NaN.  A fence
# without an info string, an indented fence, an unknown ```vesiflow or ```sh marker
# and an indented (unmarked) code block fail too.  The program's own FILE:LINE of an error in a
# ```vesiflow block is translated to the document's line.  In a sanitizer build the
# ```vesiflow blocks are parsed only.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
V=$VESIFLOW
# Minutes under AddressSanitizer: there the vesiflow blocks are parsed only, as the slow
# ones (the unit tests exercise their code paths), and the sh blocks run.
sanitized=0
grep -q "^SANITIZER_FLAGS = -f" "$(dirname "$V")/Makefile" 2>/dev/null && sanitized=1
skip() { tap_n=$((tap_n + 1)); echo "ok $tap_n # SKIP $1"; }

# The tool the slow blocks rely on: --syntax-only finds what a run would refuse before
# running, and runs nothing.
out=$("$V" -n --syntax-only -e 'sphere; save never.vf' -e 'equilibrum v=0.9' 2>&1); st=$?
is "$out" "-e:2: error: unknown command 'equilibrum' (type 'help' for the list)" \
  "--syntax-only reports an unknown command with its line"
is "$st" 1 "  exit 1"
[ ! -e never.vf ]; ok $? "  and runs nothing (no file saved)"
out=$("$V" -n --syntax-only -e 'show $nothing' 2>&1)
is "$out" "-e:1: error: \$nothing: undefined variable (define it with -D nothing=VALUE)" \
  "--syntax-only substitutes variables"
out=$("$V" -n --syntax-only -D v=0.5 -e 'equilibrium v=$v; show "v' 2>&1)
is "$out" "-e:1: error: unterminated double quote" "--syntax-only splits words"

# A wrapper of the built program (a libtool script) on PATH for the shell blocks, and a
# checker that parses only the -e commands of a `vesiflow` line.
mkdir bin check
printf '#!/bin/sh\nexec "%s" "$@"\n' "$V" > bin/vesiflow
cat > check/vesiflow << EOF
#!/bin/sh
# keep -D and -e with their values, drop the rest (scripts, placeholders)
n=\$#; ne=0
while [ \$n -gt 0 ]; do
  a=\$1; shift; n=\$((n - 1))
  case \$a in
    -e | -D) [ \$n -gt 0 ] || exit 2
      [ "\$a" = -e ] && ne=\$((ne + 1))
      set -- "\$@" "\$a" "\$1"; shift; n=\$((n - 1)) ;;
  esac
done
[ \$ne -gt 0 ] || exit 0
echo checked >> "$WORK/checked"
exec "$V" -n --syntax-only "\$@" < /dev/null
EOF
chmod +x bin/vesiflow check/vesiflow
BIN=$WORK/bin CHECK=$WORK/check

# Extract the blocks: blocks/K.body and a line "K<TAB>FILE<TAB>LINE<TAB>MARKER" in
# blocks/list; problems of marking in blocks/bad ("FILE:LINE: reason").
mkdir blocks
for f in $(cd "$TOP" && echo README.md docs/*.md); do
  awk -v name="$f" -v dir="$WORK/blocks" '
    function body() { return dir "/" (++k0 + base) ".body" }
    BEGIN { base = 0; while ((getline l < (dir "/list")) > 0) base++; close(dir "/list") }
    !in_fence && /^```/ {
      info = substr($0, 4); sub(/^[ \t]+/, "", info); sub(/[ \t]+$/, "", info)
      if (info == "") print name ":" NR ": a fence without an info string (vesiflow, sh, text, ...)" >> (dir "/bad")
      else if (info ~ /^(vesiflow|sh)([ \t]|$)/ && info !~ /^(vesiflow|vesiflow slow|sh|sh norun)$/)
        print name ":" NR ": unknown marker \"" info "\" (vesiflow, vesiflow slow, sh, sh norun)" >> (dir "/bad")
      in_fence = 1; start = NR; file = body(); printf "" > file
      printf "%d\t%s\t%d\t%s\n", k0 + base, name, NR, info >> (dir "/list"); blank = 0; next }
    in_fence && /^```[ \t]*$/ { in_fence = 0; close(file); blank = 1; next }
    in_fence { print > file; next }
    /^[ \t]+```/ { print name ":" NR ": an indented fence: start it at the line start" >> (dir "/bad") }
    # an indented line after a blank one is code unless it continues a list item
    /^(    |\t)/ && blank && !in_list {
      print name ":" NR ": an indented code block: fence it with an info string" >> (dir "/bad") }
    /^([-*+]|[0-9]+\.)[ \t]/ { in_list = 1 }
    /^[^-*+0-9 \t]/ { in_list = 0 }
    { blank = $0 ~ /^[ \t]*$/ }
    END { if (in_fence) print name ":" start ": the fence is not closed" >> (dir "/bad") }
  ' "$TOP/$f"
done
# The man pages: .EX/.EE in EXAMPLES, roff escapes undone; a request inside is refused.
for f in man/vesiflow.1 man/vesiflow-commands.7; do
  case $f in *.1) kind=sh ;; *) kind=vesiflow ;; esac
  awk -v name="$f" -v kind="$kind" -v dir="$WORK/blocks" -v q="'" '
    BEGIN { base = 0; while ((getline l < (dir "/list")) > 0) base++; close(dir "/list") }
    /^\.SH/ { ex = ($0 ~ /^\.SH "?EXAMPLES"?$/); if (ex) seen = 1; next }
    ex && /^\.(nf|fi)/ { print name ":" NR ": .nf/.fi in EXAMPLES: use .EX/.EE" >> (dir "/bad"); next }
    ex && /^\.EX/ { in_ex = 1; file = dir "/" (++k + base) ".body"; printf "" > file
      printf "%d\t%s\t%d\t%s\n", k + base, name, NR, kind >> (dir "/list"); next }
    in_ex && /^\.EE/ { in_ex = 0; close(file); next }
    in_ex && /^\.\\"/ { print "" > file; next }
    in_ex && (/^\./ || substr($0, 1, 1) == q) { print name ":" NR ": a request inside .EX/.EE" >> (dir "/bad"); print "" > file; next }
    in_ex { l = $0; gsub(/\\e/, "\001", l); gsub(/\\-/, "-", l); gsub(/\\\(aq/, q, l)
      gsub(/\\\(dq/, "\"", l); gsub(/\\&/, "", l); gsub(/\\f[BIRP]/, "", l)
      if (l ~ /\\/) print name ":" NR ": a roff escape this test does not know" >> (dir "/bad")
      gsub(/\001/, "\\", l); print l > file; next }
    END { if (!seen) print name ": no EXAMPLES section" >> (dir "/bad")
      else if (!k) print name ": no .EX block in EXAMPLES" >> (dir "/bad") }
  ' "$TOP/$f"
done
bad=$(cat blocks/bad 2>/dev/null)
is "$bad" "" "every example block is marked (fenced with an info string; .EX in man EXAMPLES)"
nrun=$(awk -F'\t' '$4 ~ /^(vesiflow|sh)/' blocks/list | wc -l)
[ "$nrun" -ge 10 ]; ok $? "the documents hold $nrun vesiflow and sh blocks"

# Messages of a failed block: the program's stderr, a vesiflow error's script line
# translated to the document's.
report() { # report FILE LINE SCRIPT ERRFILE
  awk -v doc="$1" -v at="$2" -v script="$3" '
    index($0, script ":") == 1 { rest = substr($0, length(script) + 2); n = rest + 0
      sub(/^[0-9]+/, "", rest); $0 = doc ":" (at + n) rest }
    NR <= 20 { print "# " $0 }' "$4"
}
# A failure in the output: an error line, or NaN anywhere.
failed_output() { # failed_output OUTFILE ERRFILE
  grep -Eq '(^|: )error: ' "$2" && return 0
  grep -Eiq '(^|[^A-Za-z_])-?nan([^A-Za-z_]|$)' "$1" "$2"
}

while IFS='	' read -r k file line marker; do
  body=$WORK/blocks/$k.body
  where="$file:$line"
  [ -s "$body" ] || { ok 1 "$where: an empty block"; continue; }
  run=$WORK/run-$k
  mkdir "$run"
  why="a slow block"
  [ "$marker" = vesiflow ] && [ $sanitized = 1 ] && marker="vesiflow slow" why="sanitizer build"
  case $marker in
    vesiflow)
      script=$WORK/blocks/$k.vf
      cp "$body" "$script"
      (cd "$run" && "$V" -n "$script" < /dev/null > "$WORK/out-$k" 2> "$WORK/err-$k"); st=$?
      if [ $st != 0 ] || failed_output "$WORK/out-$k" "$WORK/err-$k"; then
        ok 1 "$where: the vesiflow block runs (exit $st)"; report "$file" "$line" "$script" "$WORK/err-$k"
      else ok 0 "$where: the vesiflow block runs"; fi ;;
    "vesiflow slow")
      script=$WORK/blocks/$k.vf
      cp "$body" "$script"
      (cd "$run" && "$V" -n --syntax-only "$script" < /dev/null > "$WORK/out-$k" 2> "$WORK/err-$k"); st=$?
      if [ $st != 0 ] || failed_output "$WORK/out-$k" "$WORK/err-$k"; then
        ok 1 "$where: the vesiflow block parses (exit $st)"; report "$file" "$line" "$script" "$WORK/err-$k"
      else ok 0 "$where: the vesiflow block parses (not run: $why)"; fi ;;
    sh)
      missing="" unknown=""
      for prog in $(sed -n 's/^[[:space:]]*\([A-Za-z0-9_./-][A-Za-z0-9_./-]*\).*/\1/p' "$body" | sort -u); do
        PATH=$BIN:$PATH command -v "$prog" > /dev/null 2>&1 && continue
        case $prog in
          parallel | gnuplot) missing="$missing $prog" ;; # optional packages (scripts/setup)
          *) unknown="$unknown $prog" ;;
        esac
      done
      if [ -n "$unknown" ]; then ok 1 "$where: the sh block runs:$unknown not found"; continue; fi
      if [ -n "$missing" ]; then skip "$where: the sh block needs$missing (not installed)"; continue; fi
      (cd "$run" && PATH=$BIN:$PATH sh -e "$body" < /dev/null > "$WORK/out-$k" 2> "$WORK/err-$k"); st=$?
      if [ $st != 0 ] || failed_output "$WORK/out-$k" "$WORK/err-$k"; then
        ok 1 "$where: the sh block runs (exit $st)"; report "$file" "$line" "$body" "$WORK/err-$k"
      else ok 0 "$where: the sh block runs"; fi ;;
    "sh norun")
      grep -E '^[[:space:]]*vesiflow([[:space:]]|$)' "$body" > "$WORK/lines-$k"
      [ -s "$WORK/lines-$k" ] || continue
      rm -f "$WORK/checked"
      st=0
      : > "$WORK/err-$k"
      while IFS= read -r cmd; do
        (cd "$run" && PATH=$CHECK:$PATH sh -c "$cmd" < /dev/null > /dev/null 2>> "$WORK/err-$k") || st=1
      done < "$WORK/lines-$k"
      nchecked=$(cat "$WORK/checked" 2>/dev/null | wc -l)
      if [ $st != 0 ] || grep -q . "$WORK/err-$k"; then
        ok 1 "$where: the -e commands of its vesiflow lines parse"; report "$file" "$line" /nonexistent "$WORK/err-$k"
      else ok 0 "$where: the -e commands of its vesiflow lines parse ($nchecked of $(wc -l < "$WORK/lines-$k") lines have -e)"; fi ;;
  esac
done < blocks/list
done_testing
