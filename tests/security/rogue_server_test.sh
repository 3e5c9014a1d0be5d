#!/usr/bin/env bash
# A rogue framegraphd without a `server` identity cannot answer clients: one with an authenticated
# identity of another role (`rogue`, role client: no permission to read requests or write replies)
# and one with a `server` identity from a foreign CA, each serving other data (map->dock at
# x = 666), beside the real server (x = 3). Every client lookup gets the real answer, and with
# the real server gone nobody answers.
source "$(dirname "$0")/lib.sh"

config() {  # config X: a framegraphd config whose only static is map->dock at x = X
  cat >"$WORK/dock_$1.json" <<JSON
{"staticTransforms": [{"parent": "map", "child": "dock", "translation": {"x": $1, "y": 0, "z": 0},
  "rotation": {"w": 1, "x": 0, "y": 0, "z": 0}}]}
JSON
  echo "$WORK/dock_$1.json"
}

start_secure_server server --config "$(config 3)"

# The rogues, bounded; their logs say how they fare.
rogue_log=$WORK/rogue.log
timeout 60 "$FGD" --domain "$D" --no-ros2 --config "$(config 666)" --cyclone-config "$(xml rogue)" >"$rogue_log" 2>&1 &
rogue_pid=$!
PIDS+=("$rogue_pid")
foreign_log=$WORK/foreign-rogue.log
timeout 60 "$FGD" --domain "$D" --no-ros2 --config "$(config 666)" --cyclone-config "$(xml foreign/server)" \
  >"$foreign_log" 2>&1 &
foreign_pid=$!
PIDS+=("$foreign_pid")
sleep 3

# The foreign one runs (it is a valid server in its own PKI) but is in nobody's trust.
kill -0 "$foreign_pid" 2>/dev/null || { cat "$foreign_log" >&2; fail "the foreign-CA rogue server did not start"; }
expect_in "$foreign_log" "DDS Security on: identity CN=server,O=foreign org"
# The `rogue` identity may not read framegraph/request: Cyclone refuses the reader and the server
# exits at once.
rogue_rc=0
wait "$rogue_pid" || rogue_rc=$?
[[ $rogue_rc -ne 0 && $rogue_rc -ne 124 ]] || { cat "$rogue_log" >&2; fail "the rogue (client identity) server exited $rogue_rc"; }
pass "the rogue with a client identity cannot even start (exit $rogue_rc); the foreign-CA one runs"

for _ in $(seq 10); do
  expect_exit 0 as client "$FG" lookup map dock --domain "$D" --timeout 5
  expect_in "$WORK/out" "translation [m]      x 3.000000  y 0.000000  z 0.000000"
done
pass "10 fresh clients: every answer is the real server's (x = 3)"

stop_server
expect_exit 1 as client "$FG" health --domain "$D" --timeout 3
kill -0 "$foreign_pid" 2>/dev/null || fail "the foreign-CA rogue server stopped early"
pass "with the real server stopped, no one answers (the foreign-CA rogue is still running)"
