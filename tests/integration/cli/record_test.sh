#!/usr/bin/env bash
# record, replay, lookup --mcap and batch --local --mcap, against real processes: the demo is
# recorded while a server listens; the offline answers from the file equal the live server's; a
# replay into a fresh server (second domain) gives the same answers; --start skips; bad files fail
# with an error naming the offset; progress is drawn on a terminal only.
source "$(dirname "$0")/lib.sh"
claim_test_domain D2
claim_test_domain D3

start_server
background "$FG" demo --domain "$D" --duration 90
"$FG" lookup map camera --domain "$D" --timeout 10 >/dev/null || fail "demo frames never connected"
expect_exit 0 "$FG" record --domain "$D" -o "$WORK/demo.mcap" --duration 3
expect_in "$WORK/err" "framegraph record: $WORK/demo.mcap: "
expect_in "$WORK/err" "framegraph/tf_static 1"
if grep -q $'\r' "$WORK/err"; then fail "record drew progress although stderr is not a terminal"; fi
pass "record 3 s of the demo: $(cat "$WORK/err")"

expect_exit 1 "$FG" record --domain "$D" -o "$WORK/demo.mcap" --duration 1
expect_in "$WORK/err" "already exists (pass --overwrite to replace it)"
pass "an existing file is not overwritten"

# T: one second before the last recorded stamp of the moving frame; a second time half a second
# earlier. Both are inside the live server's 10 s cache.
echo '{"op":"frames"}' | "$FG" batch --local --mcap "$WORK/demo.mcap" >"$WORK/frames.jsonl"
latest=$(/usr/bin/python3 -c '
import json, sys
frames = json.load(open(sys.argv[1]))["frames"]
print(max(f["latest_stamp"] for f in frames if f["name"] == "base_link"))' "$WORK/frames.jsonl")
T=$(echo "$latest - 1.0" | bc)
T2=$(echo "$latest - 1.5" | bc)
T3=$(echo "$latest - 0.2" | bc)
noage() { sed -E 's/  \(age [^)]*\)//' "$1"; }

expect_exit 0 "$FG" lookup map camera --time "$T" --mcap "$WORK/demo.mcap"
noage "$WORK/out" >"$WORK/offline.txt"
expect_in "$WORK/offline.txt" "pose of camera in map"
expect_exit 0 "$FG" lookup map camera --time "$T" --domain "$D" --timeout 5
noage "$WORK/out" >"$WORK/live.txt"
diff "$WORK/offline.txt" "$WORK/live.txt" >"$WORK/diff" || { cat "$WORK/diff" >&2; fail "lookup --mcap differs from the live lookup"; }
pass "lookup --mcap at $T prints what the live lookup prints"

expect_exit 2 "$FG" lookup map camera --watch --mcap "$WORK/demo.mcap"
expect_in "$WORK/err" "--watch needs the live service"
expect_exit 1 "$FG" lookup map nowhere --mcap "$WORK/demo.mcap"
expect_in "$WORK/err" "framegraph lookup: map <- nowhere: LOOKUP: "
pass "lookup --mcap: --watch refused, unknown frame exit 1"

cat >"$WORK/requests.jsonl" <<JSON
{"id":1,"op":"lookup","target":"map","source":"camera","time":$T}
{"id":2,"op":"lookup","target":"odom","source":"laser","time":$T2}
{"id":3,"op":"can_transform","target":"map","source":"laser","time":$T}
{"id":4,"op":"transform_point","target":"map","source":"camera","time":$T2,"point":{"x":1,"y":2,"z":3}}
{"id":5,"op":"lookup","target":"map","source":"nowhere","time":$T}
JSON
"$FG" batch --local --mcap "$WORK/demo.mcap" <"$WORK/requests.jsonl" >"$WORK/batch_offline.jsonl"
"$FG" batch --domain "$D" <"$WORK/requests.jsonl" >"$WORK/batch_live.jsonl"
diff "$WORK/batch_offline.jsonl" "$WORK/batch_live.jsonl" >"$WORK/diff" || { cat "$WORK/diff" >&2; fail "batch --local --mcap differs from the live batch"; }
[[ $(grep -c '"ok":true' "$WORK/batch_offline.jsonl") -eq 4 ]] || { cat "$WORK/batch_offline.jsonl"; fail "want 4 ok replies"; }
expect_in "$WORK/batch_offline.jsonl" '"code":"LOOKUP"'
expect_exit 2 "$FG" batch --mcap "$WORK/demo.mcap"
pass "batch --local --mcap answers as the live batch, line for line"

# Replay into a fresh server on another domain: the same answers again.
timeout 120 "$FGD" --domain "$D2" --no-ros2 --log-level warn >"$WORK/server2.log" 2>&1 &
PIDS+=("$!")
for _ in $(seq 15); do "$FG" health --domain "$D2" --timeout 1 >/dev/null 2>&1 && break; done
expect_exit 0 "$FG" replay "$WORK/demo.mcap" --domain "$D2" --rate 2
expect_in "$WORK/err" "static messages published"
if grep -q $'\r' "$WORK/err"; then fail "replay drew progress although stderr is not a terminal"; fi
expect_exit 0 "$FG" lookup map camera --time "$T" --domain "$D2" --timeout 5
noage "$WORK/out" >"$WORK/replayed.txt"
diff "$WORK/offline.txt" "$WORK/replayed.txt" >"$WORK/diff" || { cat "$WORK/diff" >&2; fail "the replayed server answers differently"; }
"$FG" batch --domain "$D2" <"$WORK/requests.jsonl" >"$WORK/batch_replayed.jsonl"
diff "$WORK/batch_offline.jsonl" "$WORK/batch_replayed.jsonl" >"$WORK/diff" || { cat "$WORK/diff" >&2; fail "the replayed server's batch differs"; }
pass "replay --rate 2 into a fresh server: same lookup, same batch"

# --start skips the beginning (the statics still come first).
timeout 120 "$FGD" --domain "$D3" --no-ros2 --log-level warn >"$WORK/server3.log" 2>&1 &
PIDS+=("$!")
for _ in $(seq 15); do "$FG" health --domain "$D3" --timeout 1 >/dev/null 2>&1 && break; done
expect_exit 0 "$FG" replay "$WORK/demo.mcap" --domain "$D3" --start 2.5 --rate 4
expect_exit 0 "$FG" lookup odom camera --time "$T3" --domain "$D3" --timeout 5
expect_exit 1 "$FG" lookup odom base_link --time "$T2" --domain "$D3" --timeout 0.5
pass "replay --start 2.5: what came before is not replayed, the statics are"

# Bad files: each an error naming the offset, from every command that reads files.
size=$(stat -c %s "$WORK/demo.mcap")
head -c $((size / 2)) "$WORK/demo.mcap" >"$WORK/cut.mcap"
expect_exit 1 "$FG" lookup map camera --mcap "$WORK/cut.mcap"
expect_in "$WORK/err" "truncated: no MCAP magic at the end of the file (offset $((size / 2 - 8));"
expect_exit 1 "$FG" replay "$WORK/cut.mcap" --domain "$D2"
expect_in "$WORK/err" "truncated: no MCAP magic at the end of the file"
printf 'PK\003\004 this is a zip file, not a recording' >"$WORK/zip.mcap"
expect_exit 1 "$FG" batch --local --mcap "$WORK/zip.mcap" </dev/null
expect_in "$WORK/err" "not an MCAP file: bad magic at offset 0"
/usr/bin/python3 - "$WORK/demo.mcap" "$WORK/flipped.mcap" <<'PY'
import sys
data = bytearray(open(sys.argv[1], "rb").read())
data[200] ^= 0x20  # inside the first chunk's records
open(sys.argv[2], "wb").write(data)
PY
expect_exit 1 "$FG" lookup map camera --mcap "$WORK/flipped.mcap"
expect_in "$WORK/err" "CRC mismatch in the Chunk record at offset"
expect_exit 1 "$FG" lookup map camera --mcap "$WORK/missing.mcap"
expect_in "$WORK/err" "cannot open $WORK/missing.mcap"
pass "truncated, wrong magic, CRC mismatch, missing: exit 1 naming the offset"

# On a terminal, record and replay draw a progress line (messages, MB, elapsed time).
script -qec "$FG record --domain $D -o $WORK/tty.mcap --duration 2" /dev/null >"$WORK/tty.txt" 2>&1 ||
  fail "record under a terminal failed: $(cat "$WORK/tty.txt")"
grep -q $'\r''recording  [0-9]* msgs  [0-9.]* MB  0:00:0' "$WORK/tty.txt" || { cat -v "$WORK/tty.txt"; fail "no progress line on a terminal"; }
script -qec "$FG replay $WORK/tty.mcap --domain $D2 --rate 2" /dev/null >"$WORK/tty.txt" 2>&1 ||
  fail "replay under a terminal failed: $(cat "$WORK/tty.txt")"
grep -q $'\r''replaying  [0-9]* msgs  [0-9.]* MB  0:00:0' "$WORK/tty.txt" || { cat -v "$WORK/tty.txt"; fail "no replay progress on a terminal"; }
pass "progress on a terminal only"
