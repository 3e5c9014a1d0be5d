#!/usr/bin/env bash
# health: nonzero with no server, 0 with one, nonzero again after it stopped.
source "$(dirname "$0")/lib.sh"

expect_exit 1 "$FG" health --domain "$D" --timeout 1
expect_in "$WORK/err" "unhealthy"
[[ $(wc -l <"$WORK/err") -eq 1 ]] || fail "health printed more than one line"
pass "no server: exit 1, one line"

start_server
expect_exit 0 "$FG" health --domain "$D" --timeout 2
expect_in "$WORK/out" "healthy: framegraphd answered on DDS domain $D"
[[ $(wc -l <"$WORK/out") -eq 1 ]] || fail "health printed more than one line"
pass "server up: exit 0, one line"

stop_server
expect_exit 1 "$FG" health --domain "$D" --timeout 1
pass "server stopped: exit 1"

expect_exit 2 "$FG" health --domain "$D" --timeout -1
expect_exit 0 "$FG" health --help
pass "usage"
