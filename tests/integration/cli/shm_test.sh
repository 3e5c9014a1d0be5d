#!/usr/bin/env bash
# batch --via shm against framegraphd --shm: the same replies as --local and as --via dds, line for
# line, on the tf2 scenario file and on a generated scenario of >= 1000 requests (sets go over DDS,
# every read is answered from the shared-memory segment: with --via shm a read never goes to DDS).
# Then lookup --via shm, and --via shm with no segment: an error that says why.
source "$(dirname "$0")/lib.sh"
HERE="$(cd "$(dirname "$0")" && pwd)"
DATA="$HERE/../../data/batch"

/usr/bin/python3 "$HERE/gen_batch_scenario.py" 1500 >"$WORK/generated.jsonl"
for scenario in "$DATA/tf2_semantics.in.jsonl" "$WORK/generated.jsonl"; do
  name=$(basename "$scenario" .jsonl)
  "$FG" batch --local <"$scenario" >"$WORK/$name.local"
  for via in shm dds; do
    start_server --shm
    "$FG" batch --domain "$D" --via "$via" <"$scenario" >"$WORK/$name.$via" || fail "batch --via $via failed"
    kill "$SERVER_PID"; wait "$SERVER_PID" 2>/dev/null || true
  done
  lines=$(wc -l <"$scenario")
  # --via shm against --via dds always; against --local on the generated scenario only (the tf2
  # file has a set whose stamp the DDS wire refuses before sending, with a text of its own).
  against=("$WORK/$name.dds")
  [[ $name == generated ]] && against+=("$WORK/$name.local")
  for other in "${against[@]}"; do
    if ! diff "$other" "$WORK/$name.shm" >"$WORK/diff"; then
      head -20 "$WORK/diff" >&2
      fail "$name: batch --via shm differs from $(basename "$other") ($(grep -c '^<' "$WORK/diff") lines)"
    fi
  done
  pass "$name: $lines requests, --via shm == ${against[*]##*.}, line for line"
done

start_server --shm
printf '%s\n' '{"op":"set","parent":"map","child":"base","stamp":7,"static":true,"translation":{"x":1,"y":2,"z":3}}' |
  "$FG" batch --domain "$D" >"$WORK/set.jsonl" || fail "set failed"
expect_in "$WORK/set.jsonl" '{"ok":true}'
"$FG" lookup map base --domain "$D" --via shm >"$WORK/lookup.out" 2>"$WORK/lookup.err" || fail "lookup --via shm failed: $(cat "$WORK/lookup.err")"
"$FG" lookup map base --domain "$D" --via dds >"$WORK/lookup.dds" 2>&1 || fail "lookup --via dds failed"
diff "$WORK/lookup.out" "$WORK/lookup.dds" >/dev/null || fail "lookup --via shm printed $(cat "$WORK/lookup.out"), dds $(cat "$WORK/lookup.dds")"
pass "lookup --via shm prints what --via dds prints"
kill "$SERVER_PID"; wait "$SERVER_PID" 2>/dev/null || true

start_server  # no --shm: no segment
printf '%s\n' '{"op":"lookup","target":"a","source":"b"}' | "$FG" batch --domain "$D" --via shm >"$WORK/noshm.jsonl"
expect_in "$WORK/noshm.jsonl" '--via shm: shared memory /framegraph.'
printf '%s\n' '{"op":"lookup","target":"a","source":"b"}' | "$FG" batch --domain "$D" --via auto >"$WORK/auto.jsonl"
expect_in "$WORK/auto.jsonl" '"code":"LOOKUP"'
pass "no segment: --via shm says why, --via auto asks the service"
# lookup waits for its first answer with wait_for_transform, a DDS call: with --via shm it must
# poll the segment instead, and fail here although the service has the frame.
printf '%s\n' '{"op":"set","parent":"map","child":"base","stamp":7,"static":true,"translation":{"x":1,"y":2,"z":3}}' |
  "$FG" batch --domain "$D" >"$WORK/set2.jsonl" || fail "set failed"
expect_in "$WORK/set2.jsonl" '{"ok":true}'
"$FG" lookup map base --domain "$D" --via shm --timeout 0.5 >"$WORK/noshm.out" 2>"$WORK/noshm.err" &&
  fail "lookup --via shm was answered without a segment: $(cat "$WORK/noshm.out")"
expect_in "$WORK/noshm.err" '--via shm: shared memory /framegraph.'
"$FG" lookup map base --domain "$D" --via auto >"$WORK/auto.out" 2>&1 || fail "lookup --via auto failed: $(cat "$WORK/auto.out")"
pass "no segment: lookup --via shm fails and says why, --via auto is answered over DDS"
