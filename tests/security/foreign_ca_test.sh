#!/usr/bin/env bash
# Participants whose certificates and permissions come from another CA (a second make-pki.sh run:
# the same role names and documents, other keys) are refused: no answers, no transforms in.
source "$(dirname "$0")/lib.sh"

start_secure_server server

expect_exit 1 as foreign/client "$FG" health --domain "$D" --timeout 3
expect_in "$WORK/err" "no framegraphd answered"
expect_exit 1 as foreign/admin "$FG" lookup world world --domain "$D" --timeout 2
pass "foreign client and admin get no answer"

frame=$(unique_frame foreign_static)
bg_as foreign/publisher "$FG" publish --static --parent world --child "$frame" --x 666 --domain "$D" --duration 8
expect_exit 0 as foreign/publisher "$FG" publish --parent world --child "${frame}_dyn" --x 666 --rate 50 --count 50 \
  --domain "$D" --timeout 1
sleep 1
expect_unknown_frame "$frame"
expect_unknown_frame "${frame}_dyn"
pass "a foreign publisher's transforms do not reach the graph"

# The control: the same commands with the deployment's own publisher identity do reach it.
expect_exit 0 as publisher "$FG" publish --parent world --child "${frame}_own" --x 1 --rate 50 --count 50 \
  --domain "$D" --timeout 5
expect_exit 0 as client "$FG" lookup world "${frame}_own" --domain "$D" --timeout 5
pass "the control (own CA's publisher) reaches the graph"

# Forged permissions: the deployment's `client` certificate (it authenticates) with a permissions
# document granting everything, signed by another permissions CA that this participant trusts
# locally. framegraphd checks remote permissions against its own permissions CA: refused.
forged=$WORK/forged
cp -r "$PKI/main/client" "$forged"
sed 's|<subject_name>CN=admin,O=framegraph</subject_name>|<subject_name>CN=client,O=framegraph</subject_name>|' \
  "$PKI/main/admin/permissions.xml" >"$forged/permissions.xml"
grep -q "CN=client,O=framegraph" "$forged/permissions.xml" || fail "cannot forge the permissions document"
openssl smime -sign -text -in "$forged/permissions.xml" -out "$forged/permissions.p7s" \
  -signer "$PKI/foreign/ca/permissions_ca.pem" -inkey "$PKI/foreign/ca/permissions_ca_key.pem"
cp "$PKI/foreign/ca/permissions_ca.pem" "$forged/permissions_ca.pem"
cp "$PKI/foreign/governance.p7s" "$forged/governance.p7s"
forged_as() { CYCLONEDDS_URI="file://$forged/cyclonedds.xml" FRAMEGRAPH_PKI_DIR=$forged "$@"; }
expect_exit 1 forged_as "$FG" health --domain "$D" --timeout 3
expect_in "$WORK/err" "no framegraphd answered"
frame=$(unique_frame forged)
expect_exit 0 forged_as "$FG" publish --parent world --child "$frame" --x 666 --rate 50 --count 50 --domain "$D" --timeout 1
expect_unknown_frame "$frame"
pass "a client with forged (foreign-signed) admin permissions gets no answer and publishes nothing into the graph"
