#!/usr/bin/env bash
# A/B of two whole builds (client library and framegraphd both), side by side: in each round,
# each build's framegraph-service-bench spawns its own framegraphd and measures one blocking
# client's lookup and ping round trips, alternating which build goes first. Prints each round and
# the medians, and the median over rounds of B's lookup p50 over A's. ab_servers.sh compares two
# servers under one client; this is for changes on both sides of the wire.
#
#   tests/load/ab_builds.sh BUILD_A BUILD_B [--rounds N] [--requests K]
#
# BUILD_* are build directories holding bin/framegraph-service-bench (e.g. a worktree of the
# parent commit built with `cmake --build DIR --target framegraph-service-bench framegraphd`).
# About 6 s per round. Domains are claimed (tests/testing/test_domain.sh).
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
rounds=20
requests=5000
args=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --rounds) [[ $# -ge 2 && $2 =~ ^[1-9][0-9]*$ ]] || { echo "ab_builds.sh: --rounds needs a positive number" >&2; exit 2; }
              rounds=$2; shift 2 ;;
    --requests) [[ $# -ge 2 && $2 =~ ^[1-9][0-9]*$ ]] || { echo "ab_builds.sh: --requests needs a positive number" >&2; exit 2; }
                requests=$2; shift 2 ;;
    -h | --help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) args+=("$1"); shift ;;
  esac
done
if [[ ${#args[@]} -ne 2 ]]; then
  echo "ab_builds.sh: needs two build directories (see --help)" >&2
  exit 2
fi
for b in "${args[@]}"; do
  [[ -x $b/bin/framegraph-service-bench ]] || { echo "ab_builds.sh: $b/bin/framegraph-service-bench not found" >&2; exit 2; }
done

# shellcheck source=../testing/test_domain.sh
source "$repo/tests/testing/test_domain.sh"
claim_test_domain DOM_A
claim_test_domain DOM_B
export CYCLONEDDS_URI="file://$repo/tests/load/loopback.xml"
out=$(mktemp)
trap 'rm -f "$out"' EXIT

run() {  # run LABEL BUILD DOMAIN: "LABEL lookup_p50 lookup_p99 ping_p50" (us)
  local text
  text=$(timeout -k 5 120 "$2/bin/framegraph-service-bench" --domain "$3" --spawn --requests "$requests" --fresh 0 2>&1) || true
  local lookup ping
  lookup=$(grep '^lookup (sync)' <<<"$text" | sed -E 's/.*p50=([0-9.]+) p90=[0-9.]+ p99=([0-9.]+).*/\1 \2/' || true)
  ping=$(grep '^ping (sync)' <<<"$text" | sed -E 's/.*p50=([0-9.]+).*/\1/' || true)
  if [[ -z $lookup || -z $ping ]]; then
    echo "$1 no result"
  else
    echo "$1 $lookup $ping"
  fi
}

echo "A: ${args[0]}"
echo "B: ${args[1]}"
for r in $(seq 1 "$rounds"); do
  if ((r % 2 == 1)); then
    a=$(run A "${args[0]}" "${DOM_A:?}"); b=$(run B "${args[1]}" "${DOM_B:?}")
  else
    b=$(run B "${args[1]}" "${DOM_B:?}"); a=$(run A "${args[0]}" "${DOM_A:?}")
  fi
  echo "round $r: $a | $b"
  echo "$r $a $b" >>"$out"
done
python3 - "$out" <<'PY'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1])]
rows = [r for r in rows if len(r) == 9]  # round, A p50 p99 ping, B p50 p99 ping
if not rows:
    sys.exit("ab_builds.sh: no round gave both results")
a = [[float(x) for x in r[2:5]] for r in rows]
b = [[float(x) for x in r[6:9]] for r in rows]
med = lambda xs: statistics.median(xs)
print(f"{len(rows)} rounds. lookup p50 median: A {med([x[0] for x in a]):.1f} us, B {med([x[0] for x in b]):.1f} us; "
      f"p99 A {med([x[1] for x in a]):.1f}, B {med([x[1] for x in b]):.1f}; ping p50 A {med([x[2] for x in a]):.1f}, B {med([x[2] for x in b]):.1f}")
ratios = [y[0] / x[0] for x, y in zip(a, b)]
print(f"B/A lookup p50 per round: median {med(ratios):.3f}; B faster in {sum(q < 1 for q in ratios)} of {len(ratios)}")
PY
