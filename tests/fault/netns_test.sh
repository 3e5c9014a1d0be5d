#!/usr/bin/env bash
# Network partitions between framegraphd replicas (issue 13, label fault): three network
# namespaces as hosts A, B (a replica each) and C (the client), each with a veth to a bridge in a
# fourth namespace. Private addresses 10.231.0.{1,2,3} exist only inside those namespaces; the
# host's own interfaces are never touched. Cyclone: the namespace's interface, multicast off,
# peers listed. Steps:
#   1. a client in C looks up back to back (framegraph lookup --watch) while A's link and then
#      B's are cut (ip link set ... down) for 4 s each and restored: no failed lookup;
#   2. during B's cut, statics are set through the service (they land at A); after the link is
#      back, A and B list the same frames (converged: the partition healed);
#   3. with netem loss and delay on every host link (or, without netem, 10% random UDP loss from
#      iptables), the client's lookups keep succeeding and a set is acknowledged and replicated.
# Usage: netns_test.sh FRAMEGRAPHD FRAMEGRAPH_CLI. Exit 77 (skip) without CAP_NET_ADMIN; bounded
# (each wait has its own timeout, ctest TIMEOUT 60); everything it made goes in the EXIT trap.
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
  exit 1
}
ns() { ip netns exec "${tag}-$1" "${@:2}"; }

# ---- the hosts ------------------------------------------------------------------------------
ip netns add "${tag}-br" || fail "ip netns add"
ip -n "${tag}-br" link set lo up
ip -n "${tag}-br" link add br0 type bridge || fail "bridge"
ip -n "${tag}-br" link set br0 up
i=0
for h in "${hosts[@]}"; do
  i=$((i + 1))
  ip netns add "${tag}-$h" || fail "ip netns add $h"
  ip -n "${tag}-$h" link set lo up
  # Made inside the bridge's namespace, the other end moved straight into the host's: neither end
  # ever exists in the namespace this script runs in.
  ip -n "${tag}-br" link add "p$h" type veth peer name fg0 netns "${tag}-$h" || fail "veth $h"
  ip -n "${tag}-br" link set "p$h" master br0 up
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

# ---- loss and delay ---------------------------------------------------------------------------
# netem (delay and loss) when the kernel has it; otherwise loss alone, from iptables' statistic
# match dropping a random share of the UDP each host receives (this machine's kernel has no
# sch_netem, but has xt_statistic). Either way: lookups keep succeeding (RELIABLE resends what was
# lost), and a set made under loss is acknowledged and reaches both replicas.
impair=""
if ip netns exec "${tag}-br" tc qdisc add dev pa root netem delay 20ms 5ms loss 5% 2>"$WORK/tc.err"; then
  for h in b c; do ip netns exec "${tag}-br" tc qdisc add dev "p$h" root netem delay 20ms 5ms loss 5%; done
  impair="netem (20 ms +- 5 ms delay, 5% loss on each host link)"
else
  echo "netem unavailable ($(head -c 200 "$WORK/tc.err" | tr '\n' ' ')); using iptables random drop for loss, no delay"
  impair="iptables (10% of UDP dropped at each host's input, no delay)"
  for h in a b c; do
    if ! ns "$h" iptables -A INPUT -i fg0 -p udp -m statistic --mode random --probability 0.10 -j DROP 2>"$WORK/ipt.err"; then
      echo "SKIP (loss part only): neither netem nor iptables' statistic match: $(cat "$WORK/ipt.err")"
      exit 0
    fi
  done
fi
fgc lookup world cut3 --watch --rate 20 --duration 5 --timeout 2 >"$WORK/loss.out" 2>&1
lookups=$(grep -c "^pose of" "$WORK/loss.out" || true)
failed=$(grep -c "lookup failed" "$WORK/loss.out" || true)
echo "$impair: $lookups lookups printed, $failed failed"
[[ $lookups -gt 20 ]] || fail "too few lookups under loss: $(tail -3 "$WORK/loss.out")"
[[ $failed == 0 ]] || fail "lookups failed under loss: $(grep -m3 "lookup failed" "$WORK/loss.out")"
# A set under loss: acknowledged, then at both replicas.
echo '{"op":"set","parent":"mount","child":"lossy","stamp":0,"static":true,"translation":{"x":7,"y":0,"z":0},"rotation":{"w":1,"x":0,"y":0,"z":0}}' |
  fgc batch --timeout 10 >"$WORK/set2.out" 2>&1
grep -q '"ok":true' "$WORK/set2.out" || fail "a set under loss was not acknowledged: $(cat "$WORK/set2.out")"
at_both_replicas lossy "the set made under loss"
if [[ $impair == iptables* ]]; then
  dropped=$(for h in a b c; do ns "$h" iptables -L INPUT -v -n -x | awk '/statistic/ {print $1}'; done | awk '{n += $1} END {print n + 0}')
  echo "packets dropped by the three hosts: $dropped"
  [[ $dropped -gt 0 ]] || fail "iptables dropped nothing: the loss was not applied"
fi
echo "PASS: lookups and an acknowledged, replicated set under loss"
