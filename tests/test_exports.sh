#!/bin/sh
# libvesiflow exports its public API and nothing else: every function of its dynamic
# symbol table is declared VF_EXPORT in include/vesiflow/*.h and every such declaration
# is exported; the internal vf__ functions and the *_impl.h helpers are not.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
lib=$(dirname "$VESIFLOW")/.libs/libvesiflow.so
skip() { echo "ok 1 # SKIP $1"; echo "1..1"; exit 0; }
[ -f "$lib" ] || skip "no shared library ($lib)"
command -v nm >/dev/null 2>&1 || skip "nm not installed"
nm -D --defined-only "$lib" > syms.txt 2> nm.err
ok $? "nm -D lists the shared library's symbols"
# the functions (T) and data (B, D, R) it defines; OpenMP's locks of the named critical
# sections (.gomp_critical_user_*) are the runtime's, global by design
awk '$2 ~ /^[TBDRVWi]$/ && $3 !~ /^\.gomp_critical_user_/ && $3 !~ /^_/ { print $3 }' syms.txt |
  sort -u > exported.txt
cat "$TOP"/include/vesiflow/*.h |
  awk '/VF_EXPORT/ { on = 1; text = "" } on { text = text " " $0 } on && /[;{]/ {
    if (match(text, /vf_[a-z0-9_]+[ ]*\(/)) { s = substr(text, RSTART, RLENGTH); sub(/[ ]*\($/, "", s); print s }
    on = 0 }' | sort -u > declared.txt
[ -s declared.txt ] && [ -s exported.txt ]
ok $? "$(wc -l < exported.txt) symbols exported, $(wc -l < declared.txt) VF_EXPORT declarations"
extra=$(comm -23 exported.txt declared.txt | head -20 | tr '\n' ' ')
is "$extra" "" "every exported symbol is a VF_EXPORT declaration of a public header"
missing=$(comm -13 exported.txt declared.txt | head -20 | tr '\n' ' ')
is "$missing" "" "every VF_EXPORT declaration is exported"
internal=$(grep -E '^vf__' exported.txt | head -20 | tr '\n' ' ')
is "$internal" "" "no internal vf__ function is exported"
# every function declared in a public header carries VF_EXPORT (none left hidden)
bare=$(grep -hE '^(const |unsigned )?[a-z_][a-z0-9_]*[ *]+\**vf_[a-z0-9_]+\(' "$TOP"/include/vesiflow/*.h |
  grep -v '^typedef' | head -5)
is "$bare" "" "no public declaration without VF_EXPORT"
done_testing
