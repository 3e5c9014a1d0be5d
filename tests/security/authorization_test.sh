#!/usr/bin/env bash
# Authorization in the server (docs/security.md, "Authorization in the server"): with the PKI of
# make-pki.sh and the default config, `admin` can set and look up; a `client` can look up but its
# set is refused with an error naming its subject and the config field, and never reaches the
# graph; a `publisher`'s static (on framegraph/tf_static) reaches the graph though its set request
# is refused too. Then authorization.mutatingSubjects replaces the default: the publisher may set,
# the admin may not.
source "$(dirname "$0")/lib.sh"

# batch_as IDENTITY LINE...: `framegraph batch` as IDENTITY with the JSON lines; replies in $WORK/out.
batch_as() {
  local id=$1
  shift
  printf '%s\n' "$@" | as "$id" "$FG" batch --domain "$D" --timeout 5 >"$WORK/out" 2>"$WORK/err" || true
  [[ -s $WORK/out ]] || { cat "$WORK/err" >&2; fail "framegraph batch as $id gave no reply"; }
}
set_line() { echo "{\"op\":\"set\",\"parent\":\"world\",\"child\":\"$1\",\"stamp\":5,\"translation\":{\"x\":$2,\"y\":0,\"z\":0}}"; }
lookup_line() { echo "{\"op\":\"lookup\",\"target\":\"world\",\"source\":\"$1\",\"time\":5}"; }

start_secure_server server
expect_in "$WORK/server.log" "authorization on: only CN=admin,O=framegraph (the default"

# admin: its set is acknowledged, and it and a client look it up.
admin_frame=$(unique_frame admin_set)
batch_as admin "$(set_line "$admin_frame" 1)" "$(lookup_line "$admin_frame")"
[[ $(grep -c '^{"ok":true' "$WORK/out") -eq 2 ]] || { cat "$WORK/out" >&2; fail "admin's set and lookup were not both ok"; }
expect_in "$WORK/out" '"translation":{"x":1.0,"y":0.0,"z":0.0}'
lookup_as client world "$admin_frame" || { cat "$WORK/err" >&2; fail "a client cannot look up the admin's frame"; }
expect_in "$WORK/out" "translation [m]      x 1.000000"
pass "admin sets and looks up; a client looks up what the admin set"

# client: its set is refused with the error, alone and inside a batch; nothing reaches the graph.
client_frame=$(unique_frame client_set)
batch_as client "$(set_line "$client_frame" 666)"
expect_in "$WORK/out" '"code":"INVALID_ARGUMENT"'
expect_in "$WORK/out" "set refused: subject CN=client,O=framegraph may not change the graph"
expect_in "$WORK/out" "authorization.mutatingSubjects"
batch_as client "$(lookup_line "$admin_frame")" "$(set_line "${client_frame}_batch" 666)"
[[ $(head -1 "$WORK/out") == '{"ok":true'* ]] || { cat "$WORK/out" >&2; fail "the client's lookup in a batch failed"; }
expect_in "$WORK/out" "set refused: subject CN=client,O=framegraph"
expect_unknown_frame "$client_frame"
expect_unknown_frame "${client_frame}_batch"
pass "a client's set is refused with its subject and the config field, and never reaches the graph"

# publisher: its static transform on framegraph/tf_static reaches the graph; its set request does not.
pub_frame=$(unique_frame publisher_static)
bg_as publisher "$FG" publish --static --parent world --child "$pub_frame" --x 2 --domain "$D" --duration 20
expect_static_arrives "$pub_frame"
expect_in "$WORK/out" "translation [m]      x 2.000000"
batch_as publisher "$(set_line "${pub_frame}_set" 3)"
expect_in "$WORK/out" "set refused: subject CN=publisher,O=framegraph"
expect_unknown_frame "${pub_frame}_set"
pass "a publisher's static reaches the graph; its set request is refused by default"
stop_server

# The configured list replaces the default: only the publisher may mutate now.
echo '{"authorization": {"mutatingSubjects": ["CN=publisher,O=framegraph"]}}' >"$WORK/authz.json"
start_secure_server server --config "$WORK/authz.json"
expect_in "$WORK/server.log" "authorization on: only CN=publisher,O=framegraph (authorization.mutatingSubjects)"
listed_frame=$(unique_frame listed_set)
batch_as publisher "$(set_line "$listed_frame" 4)" "$(lookup_line "$listed_frame")"
[[ $(grep -c '^{"ok":true' "$WORK/out") -eq 2 ]] || { cat "$WORK/out" >&2; fail "the listed publisher's set was not ok"; }
batch_as admin "$(set_line "${listed_frame}_admin" 5)"
expect_in "$WORK/out" "set refused: subject CN=admin,O=framegraph"
expect_unknown_frame "${listed_frame}_admin"
pass "authorization.mutatingSubjects decides: the listed publisher sets, the unlisted admin is refused"
