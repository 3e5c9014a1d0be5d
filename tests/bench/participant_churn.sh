#!/usr/bin/env bash
# What framegraphd keeps of a DDS participant that came and went, with no framegraph endpoint at
# all (issue 11 §2): RSS before and after N processes that only create a Cyclone participant for
# 150 ms. Tells Cyclone's own per-peer bookkeeping from framegraph's per-client state (compare with
# tests/bench/abuse.sh's client processes). With ENDPOINTS > 0, each participant also creates that
# many plain Cyclone endpoints (alternately a writer and a reader, on a topic of its own that
# framegraphd never subscribes to), so what the server keeps per remote endpoint shows apart from
# any framegraph logic. Loopback, on a claimed domain; stops by itself.
#
#   bash tests/bench/participant_churn.sh [BUILD_DIR] [N=1000] [ENDPOINTS=0]
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
bin=${1:-$repo/build}/bin
n=${2:-1000}
endpoints=${3:-0}
build=${1:-$repo/build}
source "$repo/tests/testing/test_domain.sh"
claim_test_domain
D=$FRAMEGRAPH_TEST_DOMAIN
work=$(mktemp -d)
cat >"$work/participant.c" <<'C'
#include <stdlib.h>
#include <unistd.h>
#include <dds/dds.h>
#include "framegraph.h"
int main(int argc, char** argv) {
  (void)argc;
  dds_entity_t p = dds_create_participant((dds_domainid_t)atoi(argv[1]), NULL, NULL);
  if (p < 0) return 1;
  const int endpoints = atoi(argv[2]);
  if (endpoints > 0) {
    // Any type will do: the wire contract's, as generated in the build tree.
    dds_entity_t t = dds_create_topic(p, &framegraph_wire_Request_desc, "churn/probe", NULL, NULL);
    if (t < 0) return 1;
    for (int i = 0; i < endpoints; ++i) {
      if ((i % 2 == 0 ? dds_create_writer(p, t, NULL, NULL) : dds_create_reader(p, t, NULL, NULL)) < 0) return 1;
    }
  }
  usleep(150000);
  dds_delete(p);
  return 0;
}
C
cc -O1 -I "$build/idl" -o "$work/participant" "$work/participant.c" "$build/idl/framegraph.c" -lddsc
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
  "$work/participant" "$D" "$endpoints" &
  pids+=($!)
  if ((i % 20 == 0)); then wait "${pids[@]}" || true; pids=(); fi
done
((${#pids[@]} > 0)) && { wait "${pids[@]}" || true; }
sleep 12  # the last participants' leases expire
echo "after $n processes of a participant and $endpoints endpoints each: RSS $(rss) kB"
