#!/usr/bin/env bash
# publish: flag validation, static before the server starts (TRANSIENT_LOCAL), dynamic with --count.
source "$(dirname "$0")/lib.sh"

expect_exit 2 "$FG" publish --parent a --child b --roll 1 --qw 1 --qx 0 --qy 0 --qz 0 --domain "$D"
expect_in "$WORK/err" "cannot give both"
expect_exit 2 "$FG" publish --parent a --domain "$D"
expect_in "$WORK/err" "--child is required"
expect_exit 2 "$FG" publish --child b --domain "$D"
expect_in "$WORK/err" "--parent is required"
expect_exit 2 "$FG" publish --parent a --child a --domain "$D"
expect_exit 2 "$FG" publish --parent a --child b --qz 1 --domain "$D"
expect_in "$WORK/err" "all four"
expect_exit 2 "$FG" publish --parent a --child b --qw 0 --qx 0 --qy 0 --qz 0 --domain "$D"
expect_exit 2 "$FG" publish --parent a --child b 1 2 3 0 0 0 --domain "$D"
expect_exit 2 "$FG" publish --static --count 3 --parent a --child b --domain "$D"
expect_exit 0 "$FG" publish --help
pass "flag validation"

# Static, published before the server exists: the server still gets it (TRANSIENT_LOCAL).
background "$FG" publish --static --parent world --child mount --x 1 --y 2 --z 3 --roll 0.1 --pitch 0.2 --yaw 0.3 \
  --domain "$D" --duration 20
STATIC_PID=$LAST_PID
sleep 1.5
start_server
expect_exit 0 "$FG" lookup world mount --domain "$D" --timeout 5
expect_in "$WORK/out" "translation [m]      x 1.000000  y 2.000000  z 3.000000"
# tf2's setRPY(0.1, 0.2, 0.3) = (w 0.983347, x 0.034271, y 0.106021, z 0.143572).
expect_in "$WORK/out" "quaternion (w x y z) 0.983347 0.034271 0.106021 0.143572"
pass "static published before the server started is seen"
kill -INT "$STATIC_PID"
rc=0; wait "$STATIC_PID" || rc=$?
[[ $rc -eq 0 ]] || fail "publish --static exited $rc on SIGINT"
pass "publish --static stops cleanly on SIGINT"

# Quaternion flags, dynamic, bounded by --count.
expect_exit 0 "$FG" publish --parent world --child arm --x -1 --qw 0 --qx 1 --qy 0 --qz 0 --rate 20 --count 5 --domain "$D"
expect_in "$WORK/err" "sent 5 samples"
expect_exit 0 "$FG" lookup world arm --domain "$D" --timeout 5
expect_in "$WORK/out" "translation [m]      x -1.000000  y 0.000000  z 0.000000"
expect_in "$WORK/out" "quaternion (w x y z) 0.000000 1.000000 0.000000 0.000000"
pass "dynamic --count 5 with quaternion flags"

# --duration bounds a dynamic publisher.
start=$(date +%s.%N)
expect_exit 0 "$FG" publish --parent world --child arm --rate 100 --duration 1 --domain "$D"
elapsed=$(echo "$(date +%s.%N) - $start" | bc)
[[ $(echo "$elapsed < 4" | bc) -eq 1 ]] || fail "--duration 1 took $elapsed s"
pass "dynamic --duration 1"
