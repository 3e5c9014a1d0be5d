#!/usr/bin/env bash
# A participant without DDS Security (the embedded loopback config, the default of every binary)
# on a secured domain gets nothing: no answer (within its timeout), no transform of the secured
# publishers, and its own transforms never enter the graph.
source "$(dirname "$0")/lib.sh"

start_secure_server server

t0=$(date +%s.%N)
expect_exit 1 env -u CYCLONEDDS_URI "$FG" health --domain "$D" --timeout 3
elapsed=$(echo "$(date +%s.%N) - $t0" | bc)
expect_in "$WORK/err" "no framegraphd answered on DDS domain $D within 3.000 s"
[[ $(echo "$elapsed < 8" | bc) -eq 1 ]] || fail "the unauthenticated health check took $elapsed s (timeout 3 s)"
expect_exit 1 env -u CYCLONEDDS_URI "$FG" lookup world world --domain "$D" --timeout 2
pass "no answer to an unauthenticated client, within its timeout ($elapsed s)"

# Its transforms, static (TRANSIENT_LOCAL: kept for late joiners) and dynamic, never enter the graph.
static_frame=$(unique_frame intruder_static)
dynamic_frame=$(unique_frame intruder_dynamic)
bg_as none "$FG" publish --static --parent world --child "$static_frame" --x 666 \
  --domain "$D" --duration 8
expect_exit 0 env -u CYCLONEDDS_URI "$FG" publish --parent world --child "$dynamic_frame" --x 666 --rate 50 --count 50 \
  --domain "$D" --timeout 1
sleep 1
expect_unknown_frame "$static_frame"
expect_unknown_frame "$dynamic_frame"
pass "an unauthenticated publisher's transforms do not reach the graph"

# Nor can it read what secured publishers send (a snoop with `framegraph monitor`), while an admin
# monitor beside it, the control, does see it.
secret=$(unique_frame secret)
bg_as publisher "$FG" publish --parent world --child "$secret" --rate 20 --duration 10 --domain "$D"
env -u CYCLONEDDS_URI timeout 60 "$FG" monitor --domain "$D" --duration 5 >"$WORK/snoop.txt" 2>&1 &
snoop_pid=$!
PIDS+=("$snoop_pid")
as admin timeout 60 "$FG" monitor --domain "$D" --duration 5 >"$WORK/admin-monitor.txt" 2>&1 &
admin_pid=$!
PIDS+=("$admin_pid")
wait "$snoop_pid" || fail "the snooping monitor failed: $(cat "$WORK/snoop.txt")"
wait "$admin_pid" || fail "the admin monitor failed: $(cat "$WORK/admin-monitor.txt")"
grep -q "$secret" "$WORK/admin-monitor.txt" || { cat "$WORK/admin-monitor.txt" >&2; fail "the admin monitor did not see $secret"; }
grep -q "$secret" "$WORK/snoop.txt" && { cat "$WORK/snoop.txt" >&2; fail "the unauthenticated monitor saw $secret"; }
pass "an unauthenticated monitor does not see $secret (an admin monitor beside it does)"
