#!/bin/sh
# The workbench's files depend one way (docs/design.md section 4): scripts/cli-deps reads
# who calls whom from the object files and who includes whom from the sources, and fails
# on a cycle or on an edge up the layers.  It must also catch a violation: a copy of the
# sources with one upward #include, and one that closes a cycle.
. "${top_srcdir:-$(dirname "$0")/..}/tests/tap.sh"
build=$(dirname "$VESIFLOW")
"$TOP/scripts/cli-deps" "$build" > deps.out 2>&1
st=$?
[ $st = 0 ] || grep '^cli-deps' deps.out | sed 's/^/# /'
ok $st "src/cli: no cycle and no upward edge"
grep -q '^dispatch -> commands: .*command_find' deps.out
ok $? "the graph has the calls from the object files (dispatch -> commands: command_find)"

cp -r "$TOP/src/cli" upward
printf '#include "dispatch.h"\n' >> upward/scene.h
VF_CLI_SOURCES=$PWD/upward "$TOP/scripts/cli-deps" "$build" > upward.out 2>&1
st=$?
is "$st:$(grep -c '^cli-deps: upward: scene (layer 7) -> dispatch (layer 3)' upward.out)" "1:1" \
  "an #include up the layers is found"

cp -r "$TOP/src/cli" cycle
printf '#include "record.h"\n' >> cycle/progress.h
printf '#include "progress.h"\n' >> cycle/record.h
VF_CLI_SOURCES=$PWD/cycle "$TOP/scripts/cli-deps" "$build" > cycle.out 2>&1
st=$?
is "$st:$(grep -c '^cli-deps: cycle through: .*progress record' cycle.out)" "1:1" \
  "a cycle within a layer is found"
done_testing
