#!/usr/bin/env bash
# Authenticated identities of the deployment's PKI are served: framegraphd as `server` says so at
# start-up, `admin` sets and looks up, `client` looks up (through CYCLONEDDS_URI and through
# --cyclone-config alike).
source "$(dirname "$0")/lib.sh"

start_secure_server server
expect_in "$WORK/server.log" "DDS Security on: identity CN=server,O=framegraph (certificate $PKI/main/server/identity.pem, valid until"
pass "framegraphd logs that security is on and its identity"

frame=$(unique_frame base)
set_line='{"op":"set","parent":"world","child":"'$frame'","static":true,"translation":{"x":1,"y":2,"z":3},"rotation":{"w":1,"x":0,"y":0,"z":0}}'
expect_exit 0 as admin "$FG" batch --domain "$D" --timeout 5 <<<"$set_line"
expect_in "$WORK/out" '{"ok":true}'
expect_exit 0 as admin "$FG" lookup world "$frame" --domain "$D" --timeout 5
expect_in "$WORK/out" "translation [m]      x 1.000000  y 2.000000  z 3.000000"
pass "admin sets and looks up"

expect_exit 0 as client "$FG" lookup world "$frame" --domain "$D" --timeout 5
expect_in "$WORK/out" "translation [m]      x 1.000000  y 2.000000  z 3.000000"
pass "client looks up (CYCLONEDDS_URI)"
expect_exit 0 env -u CYCLONEDDS_URI "$FG" lookup world "$frame" --domain "$D" --timeout 5 --cyclone-config "$(xml client)"
expect_in "$WORK/out" "translation [m]      x 1.000000  y 2.000000  z 3.000000"
pass "client looks up (--cyclone-config)"

# The same with the PKI's files mounted elsewhere (a container's volume or Secret): the XML reads
# them from $FRAMEGRAPH_PKI_DIR.
cp -r "$PKI/main/client" "$WORK/mounted-client"
chmod -R go-rwx "$WORK/mounted-client"
expect_exit 0 env CYCLONEDDS_URI="file://$WORK/mounted-client/cyclonedds.xml" FRAMEGRAPH_PKI_DIR="$WORK/mounted-client" \
  "$FG" lookup world "$frame" --domain "$D" --timeout 5
expect_in "$WORK/out" "translation [m]      x 1.000000  y 2.000000  z 3.000000"
rm "$WORK/mounted-client/identity_key.pem"
expect_exit 1 env CYCLONEDDS_URI="file://$WORK/mounted-client/cyclonedds.xml" FRAMEGRAPH_PKI_DIR="$WORK/mounted-client" \
  "$FG" lookup world "$frame" --domain "$D" --timeout 5
pass "FRAMEGRAPH_PKI_DIR relocates the identity's files (and a missing key is refused)"

# And without security, framegraphd says so (on a second domain of its own).
claim_test_domain PLAIN_DOMAIN
env -u CYCLONEDDS_URI timeout 60 "$FGD" --domain "$PLAIN_DOMAIN" --no-ros2 >"$WORK/plain-server.log" 2>&1 &
plain_pid=$!
PIDS+=("$plain_pid")
deadline=$((SECONDS + 15))
until grep -q "serving on domain" "$WORK/plain-server.log"; do
  ((SECONDS < deadline)) || { cat "$WORK/plain-server.log" >&2; fail "the plain framegraphd did not start"; }
  sleep 0.2
done
expect_in "$WORK/plain-server.log" "DDS Security off: any participant on DDS domain $PLAIN_DOMAIN can read and write"
pass "framegraphd without security logs that it is off"
