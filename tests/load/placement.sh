#!/bin/bash
# Where a round trip's time goes, by CPU placement: the kernel's UDP round trip
# (framegraph-udp-floor), ddsperf's, framegraph's single blocking client and its single callback
# client (one request in flight, each completion sends the next: ddsperf's structure), each with
# every thread free to run on any CPU ("free") and with every thread of both ends on CPU 0
# ("one cpu"). On one CPU no hop wakes another (idle) CPU, so the figure there is the work of a
# round trip, user and kernel, plus the context switches; "free" adds the wake-ups of the other
# CPU. Interleaved rounds; prints each configuration's round-trip p50 per round and the median,
# and what one cache line costs to move between CPU 0 and 1 (framegraph-cache-bounce).
#
#   tests/load/placement.sh [BUILD] [--rounds N] [--seconds S]
#
# Loopback only (tests/load/loopback.xml, multicast off); domains claimed like the tests'; every
# run bounded by its own duration and by `timeout`. About 2-3 minutes with the defaults (3 rounds
# of 3 s). A measurement, never a test: it judges nothing.
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
build=$repo/build
rounds=3
seconds=3
while [[ $# -gt 0 ]]; do
  case $1 in
    --rounds) [[ $# -ge 2 && $2 =~ ^[1-9][0-9]?$ ]] || { echo "placement.sh: --rounds needs 1-99" >&2; exit 2; }
              rounds=$2; shift 2 ;;
    --seconds) [[ $# -ge 2 && $2 =~ ^[1-9][0-9]?$ ]] || { echo "placement.sh: --seconds needs 1-99" >&2; exit 2; }
               seconds=$2; shift 2 ;;
    -h | --help) sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "placement.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) build=$1; shift ;;
  esac
done
for b in framegraph-load framegraph-udp-floor framegraph-cache-bounce framegraphd; do
  [[ -x $build/bin/$b ]] || { echo "placement.sh: $build/bin/$b not found" >&2; exit 2; }
done
command -v ddsperf >/dev/null || { echo "placement.sh: ddsperf is not installed (cyclonedds-tools)" >&2; exit 2; }
[[ $(nproc) -ge 2 ]] || { echo "placement.sh: needs at least 2 CPUs" >&2; exit 2; }
export CYCLONEDDS_URI=file://$repo/tests/load/loopback.xml
# shellcheck source=../testing/test_domain.sh
source "$repo/tests/testing/test_domain.sh"
claim_test_domain DOM_DDSPERF
claim_test_domain DOM_LOAD
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

json_field() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))$2)" "$1"; }
udp() {  # udp CPU|-: round-trip p50 in us
  local pin=()
  [[ $1 != - ]] && pin=(--ping-cpu "$1" --pong-cpu "$1")
  timeout -k 5 60 "$build/bin/framegraph-udp-floor" --round-trips $((seconds * 20000)) "${pin[@]}" >"$out/udp.json"
  json_field "$out/udp.json" "['rt_p50_us']"
}
dds() {  # dds CPU|-: ddsperf's round-trip p50 (twice what it prints) in us
  local pin=()
  [[ $1 != - ]] && pin=(taskset -c "$1")
  "${pin[@]}" ddsperf -i "$DOM_DDSPERF" pong >/dev/null 2>&1 &
  local pong=$!
  timeout -k 5 60 "${pin[@]}" ddsperf -i "$DOM_DDSPERF" -D $((seconds + 1)) ping >"$out/ping.txt" 2>&1 || true
  kill $pong 2>/dev/null || true
  wait $pong 2>/dev/null || true
  python3 - "$out/ping.txt" <<'EOF'
import re, statistics, sys
v = [float(m.group(1)) for line in open(sys.argv[1]) for m in [re.search(r"50% ([\d.]+)us", line)] if m]
v = v[1:] if len(v) > 2 else v  # the first interval includes discovery
print(f"{2 * statistics.median(v):.2f}" if v else "nan")
EOF
}
fg() {  # fg CPU|- ARGS...: framegraph-load's 1-client p50 in us
  local cpu=$1 pin=()
  shift
  [[ $cpu != - ]] && pin=(--server-cpus "$cpu" --client-cpus "$cpu")
  timeout -k 5 120 "$build/bin/framegraph-load" --server spawn --domain "$DOM_LOAD" --clients 1 --mix lookup --frames 100 \
    --publish-hz 100 --duration "$seconds" --json "${pin[@]}" "$@" >"$out/fg.json" 2>"$out/fg.err" || { echo nan; return; }
  json_field "$out/fg.json" "['latency_us']['p50']"
}

configs=("UDP floor|udp -" "UDP floor|udp 0" "ddsperf|dds -" "ddsperf|dds 0"
         "framegraph blocking|fg -" "framegraph blocking|fg 0"
         "framegraph callback, 1 in flight|fg - --api callback --pipeline 1"
         "framegraph callback, 1 in flight|fg 0 --api callback --pipeline 1")
declare -A results
bounce=""
for r in $(seq 1 "$rounds"); do
  echo "round $r of $rounds" >&2
  timeout -k 5 60 "$build/bin/framegraph-cache-bounce" --cpus 0,1 >"$out/bounce.json"
  bounce+="$(json_field "$out/bounce.json" "['one_way_ns']") "
  for i in "${!configs[@]}"; do
    read -r -a cmd <<<"${configs[$i]#*|}"
    results[$i]+="$("${cmd[@]}") "
  done
done
printf "%-36s %-8s %-10s %s\n" "round trip p50 (us)" placement median "per round"
for i in "${!configs[@]}"; do
  read -r -a cmd <<<"${configs[$i]#*|}"
  where=free
  [[ ${cmd[1]} != - ]] && where="one cpu"
  # shellcheck disable=SC2086  # the round's values, one word each
  median=$(python3 -c "import statistics,sys; v=[float(x) for x in sys.argv[1:] if x!='nan']; print(f'{statistics.median(v):.1f}' if v else 'nan')" ${results[$i]})
  printf "%-36s %-8s %-10s %s\n" "${configs[$i]%%|*}" "$where" "$median" "${results[$i]}"
done
echo "one cache line, CPU 0 to CPU 1 (ns, one way, per round): $bounce"
