#!/usr/bin/env bash
# batch without --local: the same replies as --local, line for line, on a generated scenario of
# >= 1000 requests against a fresh server; acknowledged sets; no server → exit 1.
source "$(dirname "$0")/lib.sh"
HERE="$(cd "$(dirname "$0")" && pwd)"

expect_exit 1 "$FG" batch --domain "$D" --timeout 1 </dev/null
expect_in "$WORK/err" "no framegraphd answered"
pass "no server: exit 1"

/usr/bin/python3 "$HERE/gen_batch_scenario.py" 1500 >"$WORK/scenario.jsonl"
lines=$(wc -l <"$WORK/scenario.jsonl")
[[ $lines -ge 1000 ]] || fail "scenario has only $lines lines"
"$FG" batch --local <"$WORK/scenario.jsonl" >"$WORK/local.jsonl"

start_server
start=$(date +%s.%N)
"$FG" batch --domain "$D" <"$WORK/scenario.jsonl" >"$WORK/remote.jsonl" || fail "remote batch failed"
elapsed=$(echo "$(date +%s.%N) - $start" | bc)
[[ $(wc -l <"$WORK/remote.jsonl") -eq $lines ]] || fail "remote gave $(wc -l <"$WORK/remote.jsonl") replies for $lines requests"
if ! diff "$WORK/local.jsonl" "$WORK/remote.jsonl" >"$WORK/diff"; then
  head -20 "$WORK/diff" >&2
  fail "remote batch differs from --local ($(grep -c '^<' "$WORK/diff") lines)"
fi
# The scenario must really cover what it claims: every error code a batch can give, successes of
# every op, and each extrapolation side.
for needle in '"code":"LOOKUP"' '"code":"CONNECTIVITY"' '"code":"EXTRAPOLATION"' '"code":"INVALID_ARGUMENT"' \
              '"code":"PARSE"' '"detail":"past"' '"detail":"future"' '"possible":true' '"possible":false' \
              '"point":' '"pose":' '"frames":' '"result":' '"translation":' '"gimbal_lock":true'; do
  grep -qF -- "$needle" "$WORK/local.jsonl" || fail "scenario never produces $needle"
done
ok=$(grep -c '^{"ok":true' "$WORK/local.jsonl")
pass "$lines requests: remote == --local, line for line ($ok ok replies; remote took $elapsed s)"

# A set over the service is acknowledged: the very next line sees it.
printf '%s\n' '{"op":"set","parent":"p","child":"c","stamp":5,"translation":{"x":1,"y":2,"z":3}}' \
  '{"op":"lookup","target":"p","source":"c","time":5}' | "$FG" batch --domain "$D" >"$WORK/ack.jsonl"
expect_in "$WORK/ack.jsonl" '{"ok":true,"stamp":5.0,"translation":{"x":1.0,"y":2.0,"z":3.0}'
pass "set then lookup in one stream"

# One reply per line, flushed as it goes: an interactive peer gets each reply before sending more.
coproc BATCH { "$FG" batch --domain "$D"; }
echo '{"op":"lookup","target":"p","source":"c","time":5}' >&"${BATCH[1]}"
read -r -t 5 reply <&"${BATCH[0]}" || fail "no reply within 5 s while stdin stays open (not flushed?)"
[[ $reply == '{"ok":true,"stamp":5.0,'* ]] || fail "interactive reply: $reply"
exec {BATCH[1]}>&-
wait "$BATCH_PID" || fail "batch exited nonzero at end of input"
pass "replies are flushed per line"
