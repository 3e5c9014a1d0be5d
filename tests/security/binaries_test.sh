#!/usr/bin/env bash
# Every binary runs secured unchanged, with the identity its job needs (docs/security.md's table):
# framegraphd as server; health, stats, frames, lookup (also --watch), batch as client; publish and
# demo as publisher; monitor as admin; convert needs no DDS; framegraph-load (connect, as publisher:
# it publishes and asks) and framegraph-load --server spawn (everything as admin); the minimal
# example as admin (it sets through requests).
source "$(dirname "$0")/lib.sh"
LOAD="$FRAMEGRAPH_BIN/framegraph-load"
EXAMPLE="$FRAMEGRAPH_BIN/framegraph-example-minimal"

start_secure_server server

expect_exit 0 as client "$FG" health --domain "$D" --timeout 5
expect_in "$WORK/out" "healthy: framegraphd answered on DDS domain $D"
expect_exit 0 as client "$FG" stats --domain "$D" --timeout 5
pass "health and stats as client"

bg_as publisher "$FG" demo --domain "$D" --duration 60
demo_pid=$LAST_PID
deadline=$((SECONDS + 20))
until lookup_as client map camera; do
  ((SECONDS < deadline)) || { cat "$WORK/err" >&2; fail "the demo's map->camera never resolved"; }
  sleep 0.5
done
pass "demo as publisher, lookup map camera as client"

expect_exit 0 as client "$FG" frames --domain "$D" --timeout 5
expect_in "$WORK/out" "base_link"
expect_exit 0 as client "$FG" lookup map laser --watch --count 3 --rate 10 --domain "$D" --timeout 5
[[ $(grep -c "translation" "$WORK/out") -eq 3 ]] || { cat "$WORK/out" >&2; fail "lookup --watch --count 3 printed not 3 poses"; }
expect_exit 0 as client "$FG" batch --domain "$D" --timeout 5 <<<'{"op":"lookup","target":"base_link","source":"laser"}'
expect_in "$WORK/out" '"ok":true'
pass "frames, lookup --watch, batch as client"

expect_exit 0 as client "$FG" convert --from rpy 0.1 0.2 0.3 --to quaternion
pass "convert (no DDS) with a secured CYCLONEDDS_URI"

frame=$(unique_frame published)
expect_exit 0 as publisher "$FG" publish --parent map --child "$frame" --y 1 --rate 50 --count 25 --domain "$D" --timeout 5
expect_exit 0 as client "$FG" lookup map "$frame" --domain "$D" --timeout 5
as admin timeout 60 "$FG" monitor --domain "$D" --duration 2 >"$WORK/monitor.txt" 2>&1 || fail "monitor as admin failed: $(cat "$WORK/monitor.txt")"
grep -q "base_link" "$WORK/monitor.txt" || { cat "$WORK/monitor.txt" >&2; fail "monitor as admin saw no demo frame"; }
pass "publish as publisher, monitor as admin"

# The load check below counts every transform the server receives: the demo stops first.
kill -TERM "$demo_pid"
wait "$demo_pid" 2>/dev/null || true

expect_exit 0 as admin "$EXAMPLE" --domain "$D"
expect_in "$WORK/out" "map <- camera"
pass "the minimal example as admin"

expect_exit 0 as publisher "$LOAD" --server connect --domain "$D" --clients 2 --client-mode threads --mix mixed \
  --frames 10 --publish-hz 50 --duration 2 --timeout-ms 10000 --check
pass "framegraph-load --server connect as publisher (2 clients, every reply checked)"

claim_test_domain SPAWN_DOMAIN
expect_exit 0 env -u CYCLONEDDS_URI "$LOAD" --server spawn --domain "$SPAWN_DOMAIN" --cyclone-config "$(xml admin)" \
  --clients 2 --mix lookup --frames 10 --publish-hz 50 --duration 2 --timeout-ms 10000 --check
pass "framegraph-load --server spawn --cyclone-config (admin)"
