#!/usr/bin/env bash
# The rotation and pose algebra (docs/batch.md, "Algebra") against scipy, through `batch --local`
# and through a real framegraphd (remote batch): the same random cases in every representation and
# the same refusals. Then the `rot`/`pose` subcommands, whose --local and remote lines must be equal.
source "$(dirname "$0")/lib.sh"
HERE="$(cd "$(dirname "$0")" && pwd)"
CHECK=(/usr/bin/python3 "$HERE/algebra_crosscheck.py" --cases 40 --seed 16 --)

"${CHECK[@]}" "$FG" batch --local >"$WORK/local.txt" || { cat "$WORK/local.txt" >&2; fail "--local disagrees with scipy"; }
pass "--local: $(tail -2 "$WORK/local.txt" | tr '\n' ' ')"

start_server
"${CHECK[@]}" "$FG" batch --domain "$D" >"$WORK/remote.txt" || { cat "$WORK/remote.txt" >&2; fail "framegraphd disagrees with scipy"; }
pass "framegraphd: $(tail -2 "$WORK/remote.txt" | tr '\n' ' ')"

# CLI: the reply line of the contract, the same --local and remote.
cli_case() {  # cli_case WANT_EXIT ARGS...
  local want=$1
  shift
  expect_exit "$want" "$FG" "$@" --local
  cp "$WORK/out" "$WORK/cli_local"
  expect_exit "$want" "$FG" "$@" --domain "$D"
  diff "$WORK/cli_local" "$WORK/out" >/dev/null || fail "'$*': --local and remote differ: $(cat "$WORK/cli_local") vs $(cat "$WORK/out")"
}
cli_case 0 rot compose -r rpy 0 0 90 -d -r rpy 90 0 0 -d --to rpy --out-degrees
expect_in "$WORK/out" '{"ok":true,"result":{"rpy":{"roll":89.99999999999999,"pitch":0.0,"yaw":89.99999999999999,"degrees":true}}}'
cli_case 0 rot slerp -a rpy 0 0 0 -b rpy 0 0 90 -d -t 0 0.5 1 --to rpy
expect_in "$WORK/out" '"yaw":45.00000000000001'
cli_case 0 rot apply -r axis_angle 0 0 1 90 -d -v 1 0 0 -v 0 2 0
expect_in "$WORK/out" '{"ok":true,"vectors":[[2.220446049250313e-16,1.0,0.0],[-2.0,4.440892098500626e-16,0.0]]}'
cli_case 0 rot angle -a rpy 0 0 0.25 -b rpy 0 0 -0.5
expect_in "$WORK/out" '"angle":0.750000000000000'
cli_case 0 rot mean -r rotation_vector 0 0 0.1 -r rotation_vector 0 0 0.3 --to rotation_vector
expect_in "$WORK/out" '"rotation_vector":[0.0,0.0,0.2'
cli_case 0 rot inverse -r rotation_vector 0 0 1 --to rotation_vector
expect_in "$WORK/out" '{"ok":true,"result":{"rotation_vector":[0.0,0.0,-1.0]}}'
cli_case 0 pose inverse -p 1 2 3 rpy 0 0 90 -d
expect_in "$WORK/out" '"translation":{"x":-2.0,"y":0.9999999999999996,"z":-3.0}'
cli_case 0 pose compose -p 1 0 0 rpy 0 0 90 -d -p 1 0 0 quaternion 1 0 0 0 --to matrix
expect_in "$WORK/out" '"translation":{"x":1.0000000000000002,"y":1.0,"z":0.0}'
cli_case 0 pose interpolate -a 0 0 0 rpy 0 0 0 -b 2 4 -6 rpy 0 0 90 -d -t 0.5
expect_in "$WORK/out" '{"ok":true,"poses":[{"translation":{"x":1.0,"y":2.0,"z":-3.0}'
pass "rot and pose subcommands: --local == remote, expected values"

cli_case 1 rot angle -a quaternion 0 0 0 0 -b rpy 0 0 1
expect_in "$WORK/out" '"code":"INVALID_ARGUMENT","message":"a.quaternion: quaternion norm 0 is below 1e-12'
expect_in "$WORK/err" "framegraph rot angle: a.quaternion: quaternion norm 0"
cli_case 1 rot slerp -a rpy 0 0 0 -b rpy 0 0 1 -t 0.5 1.5
expect_in "$WORK/out" 'field \"t[1]\" must be in [0, 1], got 1.5'
cli_case 1 rot mean -r rpy 0 0 0 -r rpy 0 0 1 -w 1 -1
expect_in "$WORK/out" 'field \"weights[1]\" must not be negative, got -1'
expect_exit 1 "$FG" rot inverse --local -r rpy 1 2
expect_in "$WORK/err" "--rotation #1 rpy takes 3 values (ROLL PITCH YAW), got 2"
expect_exit 2 "$FG" rot compose --local
pass "refusals: INVALID_ARGUMENT naming the field (exit 1), usage errors exit 2"
