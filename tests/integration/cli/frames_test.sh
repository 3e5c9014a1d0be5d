#!/usr/bin/env bash
# frames: the tree as text, --dot to stdout and to a file, --png; no server → exit 1.
source "$(dirname "$0")/lib.sh"

expect_exit 1 "$FG" frames --domain "$D" --timeout 1
pass "no server: exit 1"

start_server
background "$FG" demo --domain "$D" --duration 30
"$FG" lookup map camera --domain "$D" --timeout 10 >/dev/null || fail "demo frames never connected"
sleep 1
expect_exit 0 "$FG" frames --domain "$D"
expect_in "$WORK/out" "FRAME"
grep -qE "^map +\(root\)" "$WORK/out" || { cat "$WORK/out"; fail "map is not a root"; }
grep -qE "^  odom +map +static" "$WORK/out" || { cat "$WORK/out"; fail "odom not under map"; }
grep -qE "^    base_link +odom +[0-9.]+ Hz" "$WORK/out" || { cat "$WORK/out"; fail "base_link not under odom with a rate"; }
grep -qE "^      camera +base_link +static" "$WORK/out" || { cat "$WORK/out"; fail "camera not under base_link"; }
grep -qE "^      laser +base_link +static" "$WORK/out" || { cat "$WORK/out"; fail "laser not under base_link"; }
rate=$(awk '$1 == "base_link" { print $3 }' "$WORK/out")
[[ $(echo "$rate > 30 && $rate < 70" | bc) -eq 1 ]] || fail "base_link rate $rate, want about 50"
pass "text tree (base_link at $rate Hz)"

expect_exit 0 "$FG" frames --dot --domain "$D"
expect_in "$WORK/out" "digraph frames {"
expect_in "$WORK/out" '"odom" -> "base_link"'
expect_exit 0 "$FG" frames --dot "$WORK/frames.gv" --domain "$D"
expect_in "$WORK/frames.gv" '"base_link" -> "camera"'
dot -Tsvg "$WORK/frames.gv" >/dev/null || fail "the .gv file is not valid Graphviz"
pass "--dot to stdout and to a file"

expect_exit 0 "$FG" frames --png "$WORK/frames.png" --domain "$D"
[[ "$(head -c 8 "$WORK/frames.png" | od -An -tx1 | tr -d ' \n')" == "89504e470d0a1a0a" ]] || fail "--png did not write a PNG"
expect_exit 1 "$FG" frames --png /nonexistent-dir/x.png --domain "$D"
pass "--png renders with dot; unwritable path → exit 1"
