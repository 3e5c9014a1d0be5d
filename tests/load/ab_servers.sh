#!/usr/bin/env bash
# A/B of two framegraphd binaries, side by side: in each round, ddsperf's round trip, then one
# blocking client (framegraph-load, 3 s, lookups of 100 frames published at 100 Hz) against server A
# and against server B (alternating which goes first), on loopback. Prints each round's three p50s;
# judge A against B within rounds, since this machine's speed moves in phases lasting minutes.
#
#   tests/load/ab_servers.sh SERVER_A SERVER_B [--rounds N] [--build DIR]
#
# E.g. to check a change for a p50 regression: build the parent commit's framegraphd, copy it
# aside, build the change, and pass both. Takes about 15 s per round. Domains are claimed
# (tests/testing/test_domain.sh), so it can run beside a test suite.
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
rounds=6
build="$repo/build"
args=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --rounds) [[ $# -ge 2 && $2 =~ ^[1-9][0-9]*$ ]] || { echo "ab_servers.sh: --rounds needs a positive number" >&2; exit 2; }
              rounds=$2; shift 2 ;;
    --build) [[ $# -ge 2 ]] || { echo "ab_servers.sh: --build needs a directory" >&2; exit 2; }
             build=$2; shift 2 ;;
    -h | --help) sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) args+=("$1"); shift ;;
  esac
done
if [[ ${#args[@]} -ne 2 ]]; then
  echo "ab_servers.sh: needs two framegraphd binaries (see --help)" >&2
  exit 2
fi
for b in "${args[@]}"; do
  [[ -x $b ]] || { echo "ab_servers.sh: $b is not an executable" >&2; exit 2; }
done
load="$build/bin/framegraph-load"
[[ -x $load ]] || { echo "ab_servers.sh: $load not found (build first, or --build DIR)" >&2; exit 2; }
command -v ddsperf >/dev/null || { echo "ab_servers.sh: ddsperf not found (Debian package cyclonedds-tools)" >&2; exit 2; }

# shellcheck source=../testing/test_domain.sh
source "$repo/tests/testing/test_domain.sh"
claim_test_domain DOM_PERF
claim_test_domain DOM_FG
dom_perf=${DOM_PERF:?}
dom_fg=${DOM_FG:?}
xml="$repo/tests/load/loopback.xml"
export CYCLONEDDS_URI="file://$xml"
tmp=$(mktemp -d)
server=""
cleanup() {
  [[ -n $server ]] && kill "$server" 2>/dev/null && wait "$server" 2>/dev/null
  rm -rf "$tmp"
}
trap cleanup EXIT

p50_of() {  # p50_of SERVER: one blocking client's lookup p50 (us) against SERVER, then "ok errors"
  "$1" --domain "$dom_fg" --log-level warn --cyclone-config "$xml" &
  server=$!
  sleep 1.5
  timeout -k 5 60 "$load" --server connect --domain "$dom_fg" --cyclone-config "$xml" --clients 1 --mix lookup \
    --frames 100 --publish-hz 100 --duration 3 --json >"$tmp/load.json" 2>/dev/null || true
  kill "$server" 2>/dev/null || true
  wait "$server" 2>/dev/null || true
  server=""
  python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); print(j["latency_us"]["p50"], "(ok", j["ok"], "errors", str(j["errors"]) + ")")' \
    "$tmp/load.json" 2>/dev/null || echo "no result"
}

echo "A: ${args[0]}"
echo "B: ${args[1]}"
for r in $(seq 1 "$rounds"); do
  ddsperf -i "$dom_perf" pong >/dev/null 2>&1 &
  pong=$!
  timeout -k 5 30 ddsperf -i "$dom_perf" -D 4 ping >"$tmp/ping.txt" 2>&1 || true
  kill "$pong" 2>/dev/null || true
  wait "$pong" 2>/dev/null || true
  half=$(grep -oE '50% [0-9.]+us' "$tmp/ping.txt" | tail -1 | sed -E 's/^50% ([0-9.]+)us$/\1/' || true)
  # The server that runs first after ddsperf has an edge (seen: whichever binary went first won 5
  # or 7 of 8 rounds), so the order alternates: A first in odd rounds, B first in even ones.
  if ((r % 2 == 1)); then
    a=$(p50_of "${args[0]}")
    b=$(p50_of "${args[1]}")
    order="A then B"
  else
    b=$(p50_of "${args[1]}")
    a=$(p50_of "${args[0]}")
    order="B then A"
  fi
  echo "round $r ($order): ddsperf round trip p50 $(python3 -c "print(round(2*float('$half'),1))" 2>/dev/null || echo "?") us | A p50 $a us | B p50 $b us"
done
