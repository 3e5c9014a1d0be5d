#!/usr/bin/env bash
# Instructions per lookup round trip, counted by callgrind on both sides: framegraphd under
# callgrind, framegraph-service-bench under callgrind against it (--requests K --fresh 0: 1,101
# warm-up calls, then K lookups, K pings and K interpolated lookups). Instruction counts do not
# move with the host's load, unlike every timing on a shared machine; compare builds with them.
#
#   tests/load/callgrind_round_trip.sh BUILD [--requests K] [--out DIR]
#
# Prints each side's whole-process count per call and the main functions' inclusive counts per
# call (start-up included in the whole-process figures: ~6,000 per call at K=3000 on the server).
# Keeps the profiles in DIR (default: a temporary directory, printed) for callgrind_annotate.
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
requests=3000
out=
args=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --requests) [[ $# -ge 2 && $2 =~ ^[1-9][0-9]*$ ]] || { echo "callgrind_round_trip.sh: --requests needs a positive number" >&2; exit 2; }
                requests=$2; shift 2 ;;
    --out) [[ $# -ge 2 ]] || { echo "callgrind_round_trip.sh: --out needs a directory" >&2; exit 2; }
           out=$2; shift 2 ;;
    -h | --help) sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) args+=("$1"); shift ;;
  esac
done
[[ ${#args[@]} -eq 1 ]] || { echo "callgrind_round_trip.sh: needs one build directory (see --help)" >&2; exit 2; }
build=${args[0]}
for b in framegraphd framegraph-service-bench; do
  [[ -x $build/bin/$b ]] || { echo "callgrind_round_trip.sh: $build/bin/$b not found" >&2; exit 2; }
done
command -v valgrind >/dev/null || { echo "callgrind_round_trip.sh: valgrind is not installed" >&2; exit 2; }
[[ -n $out ]] || out=$(mktemp -d)
mkdir -p "$out"

# shellcheck source=../testing/test_domain.sh
source "$repo/tests/testing/test_domain.sh"
claim_test_domain DOM
valgrind --tool=callgrind --callgrind-out-file="$out/server.out" "$build/bin/framegraphd" --domain "$DOM" \
  --cyclone-config "$repo/tests/load/loopback.xml" >"$out/server.log" 2>&1 &
server=$!
trap 'kill -INT $server 2>/dev/null || true' EXIT
sleep 4  # framegraphd under callgrind takes ~2 s to serve
CYCLONEDDS_URI="file://$repo/tests/load/loopback.xml" timeout -k 5 600 valgrind --tool=callgrind \
  --callgrind-out-file="$out/client.out" "$build/bin/framegraph-service-bench" --domain "$DOM" \
  --requests "$requests" --fresh 0 >"$out/client.log" 2>&1 || { cat "$out/client.log" >&2; exit 1; }
kill -INT $server
wait $server || true
trap - EXIT

calls=$((1101 + 3 * requests))
per_call() {  # per_call FILE REGEX...: "count  function" per call, for the inclusive lines matching
  local file=$1; shift
  callgrind_annotate --inclusive=yes "$file" 2>/dev/null | grep -E "$@" | grep -v '=>' |
    awk -v n=$calls '{gsub(",", "", $1); printf "  %8d  %s\n", $1 / n, substr($0, index($0, $3), 100)}'
}
echo "profiles in $out; $calls calls"
for side in server client; do
  total=$(callgrind_annotate "$out/$side.out" 2>/dev/null | awk '/PROGRAM TOTALS/ {gsub(",", "", $1); print $1}')
  echo "$side: $((total / calls)) instructions per call, whole process"
done
echo "server:"
per_call "$out/server.out" 'ServerChannel::OnRequestData\(int, void\*\) \[|ServerChannel::WriteReply\(int|\?\?\?:dds_write \['
echo "client:"
per_call "$out/client.out" 'ClientChannel::TrySend\(framegraph::transport::Guid128|ClientChannel::OnReplyData\(int, void\*\) \[|\?\?\?:dds_write \['
