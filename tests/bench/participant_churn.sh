#!/usr/bin/env bash
# What framegraphd keeps of a DDS participant that came and went, with no framegraph endpoint at
# all (issue 11 §2): RSS before and after N processes that only create a Cyclone participant for
# 150 ms. Tells Cyclone's own per-peer bookkeeping from framegraph's per-client state (compare with
# tests/bench/abuse.sh's client processes). Loopback, on a claimed domain; stops by itself.
#
#   bash tests/bench/participant_churn.sh [BUILD_DIR] [N=1000]
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
bin=${1:-$repo/build}/bin
n=${2:-1000}
source "$repo/tests/testing/test_domain.sh"
claim_test_domain
D=$FRAMEGRAPH_TEST_DOMAIN
work=$(mktemp -d)
cat >"$work/participant.c" <<'C'
#include <stdlib.h>
#include <unistd.h>
#include <dds/dds.h>
int main(int argc, char** argv) {
  (void)argc;
  dds_entity_t p = dds_create_participant((dds_domainid_t)atoi(argv[1]), NULL, NULL);
  if (p < 0) return 1;
  usleep(150000);
  dds_delete(p);
  return 0;
}
C
cc -O1 -o "$work/participant" "$work/participant.c" -lddsc
# The embedded default of framegraphd (loopback, no multicast), for the bare participants too.
export CYCLONEDDS_URI='<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface name="lo"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>160</MaxAutoParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'
"$bin/framegraphd" --domain "$D" --no-ros2 --log-level warn &
server=$!
trap 'kill -TERM $server 2>/dev/null || true; wait $server 2>/dev/null || true; rm -rf "$work"' EXIT
sleep 2
rss() { awk '/VmRSS/ {print $2}' "/proc/$server/status"; }
echo "start: RSS $(rss) kB"
pids=()
for i in $(seq "$n"); do
  "$work/participant" "$D" &
  pids+=($!)
  if ((i % 20 == 0)); then wait "${pids[@]}" || true; pids=(); fi
done
((${#pids[@]} > 0)) && { wait "${pids[@]}" || true; }
sleep 12  # the last participants' leases expire
echo "after $n participant-only processes: RSS $(rss) kB"
