#!/usr/bin/env bash
# demo: the circle robot's frames answer lookups; it stops by --duration and on SIGINT.
source "$(dirname "$0")/lib.sh"

start_server
background "$FG" demo --domain "$D" --duration 8
DEMO_PID=$LAST_PID
expect_exit 0 "$FG" lookup map camera --domain "$D" --timeout 10
expect_in "$WORK/out" "pose of camera in map"
# The robot stays on its circle: |p_odom_base| = radius 2.
expect_exit 0 "$FG" lookup odom base_link --domain "$D" --timeout 5
x=$(awk '/translation/ { print $4 }' "$WORK/out"); y=$(awk '/translation/ { print $6 }' "$WORK/out")
r=$(echo "sqrt($x^2 + $y^2)" | bc -l)
[[ $(echo "$r > 1.999 && $r < 2.001" | bc) -eq 1 ]] || fail "robot off its circle: r = $r"
pass "map->camera connected, base_link on the circle (r = $r)"
# Two lookups a second apart see the robot move.
"$FG" lookup odom base_link --domain "$D" >"$WORK/a"; sleep 1; "$FG" lookup odom base_link --domain "$D" >"$WORK/b"
! diff -q <(grep translation "$WORK/a") <(grep translation "$WORK/b") >/dev/null || fail "the robot does not move"
pass "the robot moves"
rc=0; wait "$DEMO_PID" || rc=$?
[[ $rc -eq 0 ]] || fail "demo --duration exited $rc"
pass "--duration ends it with exit 0"

"$FG" demo --domain "$D" 2>/dev/null &
DEMO_PID=$!
PIDS+=("$DEMO_PID")
sleep 1
kill -INT "$DEMO_PID"
rc=0; wait "$DEMO_PID" || rc=$?
[[ $rc -eq 0 ]] || fail "demo exited $rc on SIGINT"
pass "SIGINT ends it with exit 0"
