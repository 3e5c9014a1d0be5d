#!/usr/bin/env bash
# Expired certificates are refused: an identity whose certificate expired (yesterday) cannot join
# the domain at all, and a running client whose certificate expires gets no more answers after
# that moment (Cyclone ends the authenticated session at the certificate's end of validity).
source "$(dirname "$0")/lib.sh"

start_secure_server server

t0=$SECONDS
expect_exit 1 as expired "$FG" health --domain "$D" --timeout 5
expect_in "$WORK/err" "certificate has expired"
expect_in "$WORK/err" "cannot join DDS domain $D"
((SECONDS - t0 < 5)) || fail "the expired identity took $((SECONDS - t0)) s to be refused"
pass "an expired identity is refused at once"

# A client identity (the same subject and permissions as `client`) whose certificate expires in
# 25 s, issued by the deployment's CA in a copy of the PKI.
cp -r "$PKI/main" "$WORK/pki"
"$(dirname "$0")/../../deploy/security/make-pki.sh" "$WORK/pki" --expires-in short:client:25 >"$WORK/make-pki.log" ||
  { cat "$WORK/make-pki.log" >&2; fail "make-pki.sh --expires-in failed"; }
expires_at=$(date -d "$(openssl x509 -in "$WORK/pki/short/identity.pem" -noout -enddate | cut -d= -f2)" +%s)
short() { CYCLONEDDS_URI="file://$WORK/pki/short/cyclonedds.xml" "$@"; }
# A watch that asks once every 0.5 s, and prints a line per answer and per failure.
short timeout 60 "$FG" lookup world world --watch --rate 2 --domain "$D" --timeout 1 >"$WORK/watch.txt" 2>&1 &
watch_pid=$!
PIDS+=("$watch_pid")
now=$(date +%s)
((expires_at - now > 10)) || fail "too little of the short-lived certificate left ($((expires_at - now)) s): the machine is too slow"
expect_exit 0 short "$FG" health --domain "$D" --timeout 5
pass "the short-lived identity is served while valid"
sleep $((expires_at - $(date +%s) + 6))
kill -INT "$watch_pid"
wait "$watch_pid" 2>/dev/null || true
answered=$(grep -c "pose of world in world" "$WORK/watch.txt" || true)
((answered > 0)) || { cat "$WORK/watch.txt" >&2; fail "the watch never got an answer"; }
tail -4 "$WORK/watch.txt" | grep -q "lookup failed" || { tail -20 "$WORK/watch.txt" >&2; fail "the watch was still answered after the certificate expired"; }
expect_exit 1 short "$FG" health --domain "$D" --timeout 3
expect_in "$WORK/err" "certificate has expired"
pass "after expiry: no more answers to the running watch ($answered before), and a new process cannot join"
