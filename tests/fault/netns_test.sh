#!/usr/bin/env bash
# Network partitions, delay and loss between framegraphd replicas (issue 13, label fault): three
# network namespaces as hosts A, B (a replica each) and C (the client), each joined to a bridge in a
# fourth namespace by a delay wire (tests/fault/delay_wire.py: a TAP fg0 in the host, a TAP w<host>
# on the bridge, frames copied between them, held for a fixed delay while switched on). Private
# addresses 10.231.0.{1,2,3} exist only inside those namespaces; the host's own interfaces are never
# touched. Cyclone: the namespace's interface, multicast off, peers listed. Steps:
#   1. a client in C looks up back to back (framegraph lookup --watch) while A's link and then
#      B's are cut (ip link set ... down) for 4 s each and restored: no failed lookup;
#   2. during B's cut, statics are set through the service (they land at A); after the link is
#      back, A and B list the same frames (converged: the partition healed);
#   3. the wires' delay switched on (WIRE_DELAY_MS each way on every host link, so 4x that on a
#      lookup's round trip host to host): the lookup round trip from C rises by at least that
#      much (the wire is in the path); then with 10% random UDP loss at every host's input as well
#      (iptables' statistic match), the client's lookups keep succeeding and a set is acknowledged
#      and replicated. This machine's kernel has no sch_netem, so the wire is the delay everywhere
#      (one mechanism, measured the same way on every machine).
# Usage: netns_test.sh FRAMEGRAPHD FRAMEGRAPH_CLI. Exit 77 (skip) without CAP_NET_ADMIN or
# /dev/net/tun; bounded (each wait has its own timeout, ctest TIMEOUT 60, a run takes ~35 s); everything it made goes
# in the EXIT trap (the wires die with their TAPs, and by themselves if this script is gone).
set -uo pipefail
FGD=$1
FG=$2
here=$(cd "$(dirname "$0")" && pwd)
source "$here/../testing/test_domain.sh"

tag="fgt$$"
probe="${tag}-probe"
if ! ip netns add "$probe" 2>/dev/null; then
  echo "SKIP: cannot create a network namespace (ip netns add needs CAP_NET_ADMIN)"
  exit 77
fi
ip netns del "$probe"
if [[ ! -c /dev/net/tun ]]; then
  echo "SKIP: no /dev/net/tun (the delay wires are TAP devices)"
  exit 77
fi
# Each way on every host link while the delay is on: host to host one way is 2x, a round trip 4x.
WIRE_DELAY_MS=20

claim_test_domain || exit 1
D=$FRAMEGRAPH_TEST_DOMAIN
WORK=$(mktemp -d)
pids=()
hosts=(a b c)
cleanup() {
  local p h
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done
  # `ip netns exec` forks: killing it leaves its child running (reparented to init), so every
  # process still inside one of our namespaces goes too, before the namespace does.
  for h in br "${hosts[@]}"; do
    for p in $(ip netns pids "${tag}-$h" 2>/dev/null); do kill -9 "$p" 2>/dev/null; done
  done
  wait 2>/dev/null
  for h in br "${hosts[@]}"; do ip netns del "${tag}-$h" 2>/dev/null; done
  rm -rf "$WORK"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for h in a b; do [[ -s $WORK/server-$h.log ]] && { echo "--- server $h:"; tail -20 "$WORK/server-$h.log"; }; done
  [[ -s $WORK/wire.err ]] && { echo "--- delay wire:"; tail -n 20 "$WORK/wire.err" "$WORK/wire.out"; }
  exit 1
}
ns() { ip netns exec "${tag}-$1" "${@:2}"; }

# ---- the hosts ------------------------------------------------------------------------------
ip netns add "${tag}-br" || fail "ip netns add"
ip -n "${tag}-br" link set lo up
ip -n "${tag}-br" link add br0 type bridge || fail "bridge"
ip -n "${tag}-br" link set br0 up
links=()
for h in "${hosts[@]}"; do
  ip netns add "${tag}-$h" || fail "ip netns add $h"
  ip -n "${tag}-$h" link set lo up
  links+=(--link "${tag}-$h:fg0:${tag}-br:w$h")
done
# One wire process for the three links: it makes the TAPs (fg0 in each host, w<host> on the bridge)
# and holds them; they vanish with it. Undelayed until SIGUSR1 (step 3).
/usr/bin/python3 "$here/delay_wire.py" "${links[@]}" --delay-ms "$WIRE_DELAY_MS" \
  --ready-file "$WORK/wire.ready" >"$WORK/wire.out" 2>"$WORK/wire.err" &
wire_pid=$!
pids+=($wire_pid)
for _ in $(seq 50); do [[ -s $WORK/wire.ready ]] && break; sleep 0.1; done
[[ -s $WORK/wire.ready ]] || fail "the delay wire did not come up"
i=0
for h in "${hosts[@]}"; do
  i=$((i + 1))
  ip -n "${tag}-br" link set "w$h" master br0 up || fail "w$h on the bridge"
  ip -n "${tag}-$h" addr add "10.231.0.$i/24" dev fg0
  ip -n "${tag}-$h" link set fg0 up
  cat >"$WORK/cyclone-$h.xml" <<XML
<CycloneDDS><Domain id="any">
  <General><Interfaces><NetworkInterface name="fg0"/></Interfaces><AllowMulticast>false</AllowMulticast></General>
  <Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
    <SPDPInterval>1s</SPDPInterval>
    <Peers><Peer address="10.231.0.1"/><Peer address="10.231.0.2"/><Peer address="10.231.0.3"/></Peers>
  </Discovery>
</Domain></CycloneDDS>
XML
done
# Each replica answers "frames" to a client of its own host only (peers: itself): to compare them.
for h in a b; do
  addr=$([[ $h == a ]] && echo 10.231.0.1 || echo 10.231.0.2)
  sed "s#<Peers>.*</Peers>#<Peers><Peer address=\"$addr\"/></Peers>#" "$WORK/cyclone-$h.xml" >"$WORK/self-$h.xml"
done

# ---- replicas on A and B, a watching client on C ---------------------------------------------
for h in a b; do
  ns "$h" "$FGD" --domain "$D" --no-ros2 --log-level warn --cyclone-config "$WORK/cyclone-$h.xml" \
    >"$WORK/server-$h.log" 2>&1 &
  pids+=($!)
done
# The CLI on host C, or on replica host $1 talking to that replica only: fgc/fgself SUBCOMMAND ARGS.
fgc() { ns c "$FG" "$1" --domain "$D" --cyclone-config "$WORK/cyclone-c.xml" "${@:2}"; }
fgself() { ns "$1" "$FG" "$2" --domain "$D" --cyclone-config "$WORK/self-$1.xml" "${@:3}"; }
ok=0
for _ in $(seq 50); do
  if fgc health --timeout 1 >/dev/null 2>&1; then ok=1; break; fi
  sleep 0.2
done
[[ $ok == 1 ]] || fail "no replica answered the client on C"
echo '{"op":"set","parent":"world","child":"mount","stamp":0,"static":true,"translation":{"x":0.5,"y":0,"z":0},"rotation":{"w":1,"x":0,"y":0,"z":0}}' |
  fgc batch --timeout 5 >"$WORK/set0.out" 2>&1
grep -q error "$WORK/set0.out" && fail "the first set failed: $(cat "$WORK/set0.out")"
# at_both_replicas FRAME WHAT: world -> FRAME answers at A and at B, each within 10 s.
at_both_replicas() {
  local h ok
  for h in a b; do
    ok=0
    for _ in $(seq 50); do
      fgself "$h" lookup world "$1" --timeout 2 >/dev/null 2>&1 && { ok=1; break; }
      sleep 0.2
    done
    [[ $ok == 1 ]] || fail "replica $h lacks $2"
  done
}
# Both replicas have it before the cuts begin.
at_both_replicas mount "world -> mount"

fgc lookup world mount --watch --rate 20 --duration 16 --timeout 2 >"$WORK/watch.out" 2>&1 &
watch_pid=$!
pids+=($watch_pid)
sleep 1
t0=$(date +%s.%N)
ip -n "${tag}-a" link set fg0 down
sleep 4
ip -n "${tag}-a" link set fg0 up
sleep 2
ip -n "${tag}-b" link set fg0 down
# During B's cut: sets through the service, which only A can take.
for k in 1 2 3; do
  echo "{\"op\":\"set\",\"parent\":\"mount\",\"child\":\"cut$k\",\"stamp\":0,\"static\":true,\"translation\":{\"x\":$k,\"y\":0,\"z\":0},\"rotation\":{\"w\":1,\"x\":0,\"y\":0,\"z\":0}}"
done | fgc batch --timeout 5 >"$WORK/set1.out" 2>&1
grep -q error "$WORK/set1.out" && fail "a set during B's cut failed: $(cat "$WORK/set1.out")"
sleep 3
ip -n "${tag}-b" link set fg0 up
t1=$(date +%s.%N)
wait "$watch_pid"
lookups=$(grep -c "^pose of" "$WORK/watch.out" || true)
failed=$(grep -c "lookup failed" "$WORK/watch.out" || true)
echo "link cuts (A 4 s, then B 4 s; $(awk "BEGIN{printf \"%.1f\", $t1 - $t0}") s): $lookups lookups printed, $failed failed"
[[ $failed == 0 ]] || fail "the client saw failed lookups: $(grep -m3 "lookup failed" "$WORK/watch.out")"
[[ $lookups -gt 100 ]] || fail "too few lookups ($lookups): $(tail -3 "$WORK/watch.out")"

# Converged: the same frames at A and B (B gets the statics set during its cut once it is back).
frames_of() {
  echo '{"op":"frames"}' | fgself "$1" batch --timeout 2 2>/dev/null |
    grep -o '"name":"[^"]*"' | sort | tr '\n' ' '
}
converged=0
for _ in $(seq 50); do
  fa=$(frames_of a)
  fb=$(frames_of b)
  if [[ -n $fa && $fa == "$fb" && $fa == *cut3* ]]; then converged=1; break; fi
  sleep 0.2
done
echo "frames at A: $fa"
echo "frames at B: $fb"
[[ $converged == 1 ]] || fail "A and B did not converge after the partition healed"
echo "PASS: failover across link cuts, no failed lookup; replicas converged after the partition"

# ---- delay, then delay and loss -------------------------------------------------------------
# Round trips of lookups from C, one at a time through one batch client (discovered once, so only
# the round trips are timed). --via dds: the network is what is under test, never shared memory.
coproc LOOKER { fgc batch --via dds --timeout 5 2>"$WORK/looker.err"; }
pids+=($LOOKER_PID)
# lookup_rtts N LABEL: N lookups world -> cut3; every one must answer. Prints
# "LABEL: N lookups, round trip p50 P ms, min M ms, max X ms"; sets rtt_p50 and rtt_min (ms).
lookup_rtts() {
  local k t0 t1 line
  : >"$WORK/rtt.txt"
  for ((k = 0; k < $1; k++)); do
    t0=$EPOCHREALTIME
    echo '{"op":"lookup","target":"world","source":"cut3","time":0}' >&"${LOOKER[1]}"
    IFS= read -r -t 10 line <&"${LOOKER[0]}" || fail "$2: no reply from the batch client in 10 s"
    t1=$EPOCHREALTIME
    [[ $line == *'"ok":true'* ]] || fail "$2: a lookup failed: $line"
    echo "$t0 $t1" >>"$WORK/rtt.txt"
  done
  read -r rtt_p50 rtt_min rtt_max < <(awk '{print ($2 - $1) * 1000}' "$WORK/rtt.txt" | sort -g |
    awk '{v[NR] = $1} END {printf "%.1f %.1f %.1f\n", v[int((NR + 1) / 2)], v[1], v[NR]}')
  echo "$2: $1 lookups, round trip p50 $rtt_p50 ms, min $rtt_min ms, max $rtt_max ms"
}
lookup_rtts 1 "first lookup (discovery)"
lookup_rtts 30 "undelayed"
base_p50=$rtt_p50
# wire_says TEXT: wait (5 s at most) for the wire to log TEXT, i.e. to have taken the signal.
wire_says() {
  for _ in $(seq 50); do grep -q "$1" "$WORK/wire.err" && return 0; sleep 0.1; done
  fail "the delay wire did not log '$1'"
}
kill -USR1 "$wire_pid"
wire_says "impairment on"
lookup_rtts 30 "delayed ($WIRE_DELAY_MS ms each way per link)"
# A lookup crosses C's link and a replica's link both ways: at least 4 delays more than undelayed,
# as the wire never releases a frame early. Fails when the wire is not in the path.
rise_floor=$((4 * WIRE_DELAY_MS))
awk "BEGIN {exit !($rtt_min - $base_p50 >= 0.95 * $rise_floor)}" ||
  fail "the delay is not in the path: delayed round trip min $rtt_min ms, undelayed p50 $base_p50 ms (want a rise of >= $rise_floor ms)"
echo "round trip rise: p50 $(awk "BEGIN {printf \"%.1f\", $rtt_p50 - $base_p50}") ms (at least $rise_floor ms expected)"

# Loss on top: iptables' statistic match drops a random 10% of the UDP each host receives (the
# wire keeps every frame: loss stays the kernel's, counted by iptables). A new client (discovery,
# its first ping and every lookup under delay and loss, the round trip above the client's 10 ms
# probe ping) keeps looking up without a failure: RELIABLE resends what was lost, and its 5 s
# timeout covers discovery's round trips and resends. A set made under delay and loss is
# acknowledged and reaches both replicas.
for h in a b c; do
  if ! ns "$h" iptables -A INPUT -i fg0 -p udp -m statistic --mode random --probability 0.10 -j DROP 2>"$WORK/ipt.err"; then
    echo "SKIP (loss part only): no iptables statistic match: $(cat "$WORK/ipt.err")"
    exit 0
  fi
done
impair="$WIRE_DELAY_MS ms each way per link (delay wire) and 10% of UDP dropped at each host's input (iptables)"
fgc lookup world cut3 --via dds --watch --rate 20 --duration 8 --timeout 5 >"$WORK/loss.out" 2>&1
lookups=$(grep -c "^pose of" "$WORK/loss.out" || true)
failed=$(grep -c "lookup failed" "$WORK/loss.out" || true)
echo "$impair: lookup --watch --rate 20 --duration 8 (a new client): $lookups lookups printed, $failed failed"
[[ $lookups -gt 20 ]] || fail "too few lookups under delay and loss: $(tail -3 "$WORK/loss.out")"
[[ $failed == 0 ]] || fail "lookups failed under delay and loss: $(grep -m3 "lookup failed" "$WORK/loss.out")"
lookup_rtts 30 "delayed and lossy"
# A set under delay and loss: acknowledged, then at both replicas.
echo '{"op":"set","parent":"mount","child":"lossy","stamp":0,"static":true,"translation":{"x":7,"y":0,"z":0},"rotation":{"w":1,"x":0,"y":0,"z":0}}' |
  fgc batch --timeout 10 >"$WORK/set2.out" 2>&1
grep -q '"ok":true' "$WORK/set2.out" || fail "a set under delay and loss was not acknowledged: $(cat "$WORK/set2.out")"
at_both_replicas lossy "the set made under delay and loss"
dropped=$(for h in a b c; do ns "$h" iptables -L INPUT -v -n -x | awk '/statistic/ {print $1}'; done | awk '{n += $1} END {print n + 0}')
echo "packets dropped by the three hosts: $dropped"
[[ $dropped -gt 0 ]] || fail "iptables dropped nothing: the loss was not applied"

# The delay switched off again, then the wire stopped: its counters show the delay was applied.
kill -USR2 "$wire_pid"
wire_says "impairment off"
lookup_rtts 30 "undelayed again (loss still on)"
kill -TERM "$wire_pid"
wait "$wire_pid"
totals=$(grep "^delay_wire totals:" "$WORK/wire.out") || fail "the delay wire printed no counters"
echo "$totals"
delayed=$(grep -o ' delayed=[0-9]*' <<<"$totals" | cut -d= -f2)
held_min=$(grep -o 'held_min_ms=[0-9.]*' <<<"$totals" | cut -d= -f2)
[[ ${delayed:-0} -gt 0 ]] || fail "the wire delayed no frame"
awk "BEGIN {exit !(${held_min:-0} >= $WIRE_DELAY_MS)}" || fail "the wire held a delayed frame less than $WIRE_DELAY_MS ms: $totals"
echo "PASS: delay measured on the lookup round trip; lookups and an acknowledged, replicated set under delay and loss"
