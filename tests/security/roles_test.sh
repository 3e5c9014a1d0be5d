#!/usr/bin/env bash
# What each role may do on the topics (docs/security.md): a `client`'s transforms on
# framegraph/tf and framegraph/tf_static never reach the graph (its permissions have no
# transform writing, so Cyclone refuses even to create the topic), a `publisher`'s static and dynamic
# transforms do, and a `client` cannot read the transform topics.
# (A client's `set` request is refused by the server itself: authorization_test.sh.)
source "$(dirname "$0")/lib.sh"

start_secure_server server

# client: publish is refused, whatever the flags; the frames stay out of the graph.
frame=$(unique_frame client_static)
rc=0
as client timeout 30 "$FG" publish --static --parent world --child "$frame" --x 666 --domain "$D" --duration 3 \
  >"$WORK/out" 2>"$WORK/err" || rc=$?
[[ $rc -ne 0 ]] || fail "framegraph publish --static as client exited 0: $(cat "$WORK/err")"
expect_in "$WORK/err" "Not Allowed By Security"
rc=0
as client timeout 30 "$FG" publish --parent world --child "${frame}_dyn" --x 666 --rate 50 --count 25 --domain "$D" \
  --timeout 1 >"$WORK/out" 2>"$WORK/err" || rc=$?
[[ $rc -ne 0 ]] || fail "framegraph publish as client exited 0: $(cat "$WORK/err")"
expect_in "$WORK/err" "Not Allowed By Security"
expect_unknown_frame "$frame"
expect_unknown_frame "${frame}_dyn"
pass "a client cannot write transforms (Cyclone refuses the topic; nothing reaches the graph)"

# publisher: its static reaches the graph and stays (TRANSIENT_LOCAL); its dynamic too.
frame=$(unique_frame publisher_static)
bg_as publisher "$FG" publish --static --parent world --child "$frame" --x 1 --y 2 --z 3 --domain "$D" --duration 20
expect_static_arrives "$frame"
expect_in "$WORK/out" "translation [m]      x 1.000000  y 2.000000  z 3.000000"
expect_exit 0 as publisher "$FG" publish --parent "$frame" --child "${frame}_dyn" --x 0.5 --rate 50 --count 25 \
  --domain "$D" --timeout 5
expect_exit 0 as client "$FG" lookup world "${frame}_dyn" --domain "$D" --timeout 5
expect_in "$WORK/out" "translation [m]      x 1.500000  y 2.000000  z 3.000000"
pass "a publisher's static and dynamic transforms reach the graph"

# client: no transform reading either (framegraph monitor subscribes to framegraph/tf).
rc=0
as client timeout 30 "$FG" monitor --domain "$D" --duration 2 >"$WORK/out" 2>"$WORK/err" || rc=$?
[[ $rc -ne 0 ]] || { cat "$WORK/out" >&2; fail "framegraph monitor as client exited 0"; }
expect_in "$WORK/err" "Not Allowed By Security"
pass "a client cannot read the transform topics"
