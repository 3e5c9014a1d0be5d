#!/usr/bin/env bash
# client/examples/minimal.cc against a real server: the documented example keeps working.
source "$(dirname "$0")/lib.sh"

EXAMPLE="$FRAMEGRAPH_BIN/framegraph-example-minimal"
expect_exit 1 "$EXAMPLE" --domain "$D"
expect_in "$WORK/err" "no framegraphd answered"
pass "no server: exit 1"

start_server
expect_exit 0 "$EXAMPLE" --domain "$D"
# X_MC = X_MB * X_BC with X_MB = (yaw 1.57, (2, 1, 0)) and X_BC = (identity, (0.1, 0, 0.3)).
expect_in "$WORK/out" "map <- camera: t = (2.000, 1.100, 0.300), q(wxyz) = (0.7074, 0.0000, 0.0000, 0.7068)"
pass "set, set, lookup through the client library"
