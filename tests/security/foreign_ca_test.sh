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
