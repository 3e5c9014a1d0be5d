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

# CYCLONEDDS_URI, when set, replaces the embedded default: a broken one makes health fail with the
# DDS error on stderr; a valid loopback file of our own works against the (embedded-config) server.
start_server
CYCLONEDDS_URI=file:///nonexistent/framegraph-test.xml expect_exit 1 "$FG" health --domain "$D" --timeout 1
expect_in "$WORK/err" "cannot join DDS domain $D"
cat >"$WORK/lo.xml" <<'XML'
<CycloneDDS><Domain id="any">
  <General><Interfaces><NetworkInterface name="lo"/></Interfaces><AllowMulticast>false</AllowMulticast></General>
  <Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>100</MaxAutoParticipantIndex>
    <Peers><Peer address="127.0.0.1"/></Peers></Discovery>
</Domain></CycloneDDS>
XML
CYCLONEDDS_URI="file://$WORK/lo.xml" expect_exit 0 "$FG" health --domain "$D" --timeout 5
expect_exit 0 "$FG" health --domain "$D" --timeout 5 --cyclone-config "$WORK/lo.xml"
expect_exit 1 "$FG" health --domain "$D" --timeout 1 --cyclone-config /nonexistent/x.xml
pass "CYCLONEDDS_URI and --cyclone-config replace the embedded config"
