#!/usr/bin/env bash
# stats: text and --json against a live server; no server → exit 1.
source "$(dirname "$0")/lib.sh"

expect_exit 1 "$FG" stats --domain "$D" --timeout 1
pass "no server: exit 1"

start_server
"$FG" publish --parent a --child b --rate 100 --count 20 --domain "$D" 2>/dev/null
"$FG" lookup a b --domain "$D" --timeout 5 >/dev/null
expect_exit 0 "$FG" stats --domain "$D"
expect_in "$WORK/out" "frames"
expect_in "$WORK/out" "reply latency"
expect_exit 0 "$FG" stats --json --domain "$D"
/usr/bin/python3 - "$WORK/out" <<'PY' || fail "stats --json"
import json, sys
s = json.load(open(sys.argv[1]))
for key in ("server_id", "frames", "transforms_total", "requests_total", "reply_latency_p50_us",
            "reply_latency_p99_us", "errors", "dropped_samples"):
    assert key in s, key
assert s["frames"] >= 1, s
assert s["transforms_total"] >= 1, s
assert s["requests_total"] >= 1, s
PY
pass "text and --json"
