#!/usr/bin/env bash
# lookup: once (with the wait-for-transform), --watch, time travel, and failures.
source "$(dirname "$0")/lib.sh"

expect_exit 1 "$FG" lookup map laser --domain "$D" --timeout 1
expect_in "$WORK/err" "no framegraphd answered"
# The message names the likely causes, DDS Security among them.
expect_in "$WORK/err" "Likely causes"
expect_in "$WORK/err" "if the server runs with DDS Security, this participant may lack a valid identity/permissions"
pass "no server: exit 1, the likely causes named"

start_server
# The lookup starts first and waits on the server until the transform arrives.
"$FG" lookup base_link laser --domain "$D" --timeout 10 >"$WORK/once" 2>"$WORK/once.err" &
LOOKUP_PID=$!
PIDS+=("$LOOKUP_PID")
sleep 0.5
"$FG" publish --static --parent base_link --child laser --x 0.2 --y 0 --z 0.15 --yaw 90 --degrees \
  --domain "$D" --duration 4 2>/dev/null &
PIDS+=("$!")
wait "$LOOKUP_PID" || { cat "$WORK/once.err" >&2; fail "lookup that waited for its frames failed"; }
expect_in "$WORK/once" "pose of laser in base_link (maps points in laser to base_link"
expect_in "$WORK/once" "translation [m]      x 0.200000  y 0.000000  z 0.150000"
expect_in "$WORK/once" "quaternion (w x y z) 0.707107 0.000000 0.000000 0.707107"
expect_in "$WORK/once" "RPY [deg]            roll 0.0000  pitch 0.0000  yaw 90.0000"
expect_in "$WORK/once" "matrix 4x4 (X_base_link_laser)"
expect_in "$WORK/once" "[  0.000000 -1.000000  0.000000  0.200000 ]"
expect_in "$WORK/once" "at time 0  (static transforms only: valid at all times)"
pass "lookup waits for the frames, prints every representation"

# The inverse direction is the inverse transform.
expect_exit 0 "$FG" lookup laser base_link --domain "$D" --timeout 5
expect_in "$WORK/out" "pose of base_link in laser"
expect_in "$WORK/out" "translation [m]      x 0.000000  y 0.200000  z -0.150000"
pass "inverse direction"

# --watch on a dynamic transform, bounded by --count.
background "$FG" publish --parent odom --child base_link --x 1 --rate 50 --duration 60 --domain "$D"
expect_exit 0 "$FG" lookup odom laser --watch --rate 5 --count 3 --domain "$D" --timeout 5
[[ $(grep -c "^pose of laser in odom" "$WORK/out") -eq 3 ]] || { cat "$WORK/out"; fail "--watch --count 3 printed $(grep -c '^pose of' "$WORK/out") poses"; }
expect_in "$WORK/out" "translation [m]      x 1.200000"
grep -qE "^  at time .*\(age 0\.[0-9]{3} s\)" "$WORK/out" || { cat "$WORK/out"; fail "a dynamic chain's age is not under a second"; }
pass "--watch --count 3"

# --watch --duration ends by itself; SIGINT ends it cleanly too.
"$FG" lookup odom laser --watch --rate 10 --domain "$D" --timeout 5 >"$WORK/watch" 2>&1 &
WATCH_PID=$!
PIDS+=("$WATCH_PID")
# Wait (bounded) for two prints, so a loaded machine's slow start-up does not fail the test.
for _ in $(seq 100); do
  [[ $(grep -c "^pose of" "$WORK/watch" || true) -ge 2 ]] && break
  sleep 0.1
done
kill -INT "$WATCH_PID"
rc=0; wait "$WATCH_PID" || rc=$?
[[ $rc -eq 0 ]] || fail "lookup --watch exited $rc on SIGINT"
[[ $(grep -c "^pose of" "$WORK/watch") -ge 2 ]] || fail "lookup --watch printed too little before SIGINT"
pass "--watch stops cleanly on SIGINT"

# Unknown frame: the wait times out, exit 1 with the error on stderr.
expect_exit 1 "$FG" lookup odom nowhere --domain "$D" --timeout 0.5
expect_in "$WORK/err" "framegraph lookup: odom <- nowhere"
pass "unknown frame: exit 1"

# Time in the far past of a dynamic frame: tf2's extrapolation error, naming the time asked for.
expect_exit 1 "$FG" lookup odom base_link --time 1000 --domain "$D" --timeout 0.5
expect_in "$WORK/err" "framegraph lookup: odom <- base_link: EXTRAPOLATION: Lookup would require extrapolation into the past."
expect_in "$WORK/err" "Requested time 1000.000000 but the earliest data is at time"
pass "--time outside the data: exit 1, extrapolation into the past"

# Time travel through a fixed frame (base_link stands still in odom: same answer).
expect_exit 0 "$FG" lookup odom laser --source-time 0 --fixed odom --domain "$D" --timeout 5
expect_in "$WORK/out" "pose of laser in odom"
pass "time travel"

expect_exit 2 "$FG" lookup odom --domain "$D"
expect_exit 2 "$FG" lookup odom laser --source-time 5 --domain "$D"
expect_exit 0 "$FG" lookup --help
pass "usage errors exit 2"
