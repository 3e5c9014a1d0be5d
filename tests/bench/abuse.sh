#!/usr/bin/env bash
# Figures for issue 11 §2 and §6: framegraphd's RSS and its client state (reply writers) before
# and after 20,000 made-up client ids, after 1,000 client processes have come and gone in two
# halves (both must stay flat; the second half's growth per process is printed), and during and after one client's 8 s burst of pipelined 4096-op batches (bounded by
# the queue caps, and given back). Loopback, on a claimed domain; stops by itself.
#
#   bash tests/bench/abuse.sh [BUILD_DIR] [MADEUP=20000] [PROCESSES=1000]
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
bin=${1:-$repo/build}/bin
madeup=${2:-20000}
processes=${3:-1000}
source "$repo/tests/testing/test_domain.sh"
claim_test_domain
D=$FRAMEGRAPH_TEST_DOMAIN
unset CYCLONEDDS_URI
"$bin/framegraphd" --domain "$D" --no-ros2 --log-level warn &
server=$!
trap 'kill -TERM $server 2>/dev/null || true; wait $server 2>/dev/null || true' EXIT
for _ in $(seq 30); do "$bin/framegraph" health --domain "$D" --timeout 1 >/dev/null 2>&1 && break; done

rss_kb() { awk '/VmRSS/ {print $2}' "/proc/$server/status"; }
# Cyclone entities are file-descriptor free, so count what the server says it keeps (one reply
# writer per client) and the threads and descriptors of the process.
report() {
  local label=$1 stats
  stats=$("$bin/framegraph" stats --domain "$D" --json --timeout 5)
  printf '%-34s RSS %7s kB  threads %3s  fds %3s  %s\n' "$label" "$(rss_kb)" \
    "$(ls /proc/$server/task | wc -l)" "$(ls /proc/$server/fd | wc -l)" \
    "$(python3 -c 'import json,sys; s=json.loads(sys.argv[1]); print("clients %d reply_writers %d refused %d dropped_replies %d" % (s["clients"], s["reply_writers"], s["refused_requests"], s["dropped_replies"]))' "$stats")"
}

report "start"
"$bin/framegraph-abuse-client" madeup --domain "$D" --count "$madeup"
sleep 4  # past the 3 s verification window
report "after $madeup made-up ids"
# The client processes in two halves: the first also makes the reply buckets' writers (up to 256,
# kept for the server's life), so the second half's growth per process is what a client that
# came and went leaves behind.
half=$((processes / 2))
for part in first second; do
  start=$SECONDS
  before=$(rss_kb)
  for ((i = 0; i < half; i += 4)); do
    for j in 0 1 2 3; do "$bin/framegraph-abuse-client" once --domain "$D" & done
    wait $(jobs -p | grep -v "^$server$") 2>/dev/null || true
  done
  sleep 12  # the last clients' leases (10 s) expire, their reply state goes
  echo "($half client processes in $((SECONDS - start)) s, $part half)"
  report "after the $part $half client processes"
  [[ $part == second ]] && awk -v a="$before" -v b="$(rss_kb)" -v n="$half" \
    'BEGIN {printf "second half: %+.2f kB of RSS per client process that came and went\n", (b - a) / n}'
done

# One client, 8 in flight, 4096-op batches of lookups that succeed (world -> base, published
# static) for 8 s; the server's peak RSS is sampled meanwhile.
"$bin/framegraph" publish --domain "$D" --static --parent world --child base --x 1 --duration 30 >/dev/null 2>&1 &
publisher=$!
for _ in $(seq 50); do
  "$bin/framegraph" lookup world base --domain "$D" --timeout 1 >/dev/null 2>&1 && break
done
"$bin/framegraph-abuse-client" batches --domain "$D" --ms 8000 --depth 8 --count 4096 &
burst=$!
peak=0
while kill -0 $burst 2>/dev/null; do
  r=$(rss_kb); ((r > peak)) && peak=$r
  sleep 0.2
done
wait $burst || true
echo "peak RSS during the batch burst: $peak kB"
kill -INT $publisher 2>/dev/null || true
wait $publisher 2>/dev/null || true
sleep 3  # a stats period or two: the server trims freed memory once its queues are empty
report "after the batch burst"
