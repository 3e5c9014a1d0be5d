#!/usr/bin/env bash
# What DDS Security costs, measured side by side in one run on loopback (docs/security.md):
#   - the floor: ddsperf ping/pong's round trip (twice what it prints: ddsperf prints half),
#     without security and under the same security configuration (the same governance, so the
#     same protection of every message; identity admin, since ddsperf's topics are not
#     framegraph's);
#   - framegraph: framegraphd (identity server) and one blocking client
#     (framegraph-service-bench, identity admin: its setup sets transforms) doing K lookups, p50,
#     p99 and lookups/s; then one callback client with one request in flight, each completion
#     sending the next (framegraph-load --api callback --pipeline 1, identity publisher): the
#     structure of ddsperf's listener-mode ping, where the blocking client pays one wake-up of its
#     caller per lookup more; then framegraph-load with 4 callback clients, 4 requests in flight
#     each (identity publisher: it publishes what it looks up), for throughput.
# Security off and on alternate within each round (the order flips every round), and the figures
# are medians over the rounds: the machine is shared and noisy, so only ratios measured side by
# side mean anything.
#
#   tests/security/cost.sh [--rounds N] [--requests K] [--seconds S] [--build DIR] [--protection KIND]
#
# --protection (default ENCRYPT) is make-pki.sh's: SIGN or NONE measure the cheaper governances.
# Needs a build (framegraphd, framegraph-service-bench, framegraph-load) and ddsperf
# (cyclonedds-tools). About (20 + 4 S) s per round and mode.
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
rounds=3
requests=20000
seconds=5
build=$repo/build
protection=ENCRYPT
while (($#)); do
  case "$1" in
    --rounds) rounds=$2; shift 2 ;;
    --requests) requests=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --protection) protection=$2; shift 2 ;;
    -h | --help) sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "cost.sh: unknown argument '$1' (--help)" >&2; exit 2 ;;
  esac
done
((seconds >= 3)) || { echo "cost.sh: --seconds must be at least 3 (the first of ddsperf's 1 s intervals includes discovery)" >&2; exit 2; }
bin=$build/bin
for b in framegraphd framegraph-service-bench framegraph-load; do
  [[ -x $bin/$b ]] || { echo "cost.sh: $bin/$b missing (build first, or --build DIR)" >&2; exit 1; }
done
command -v ddsperf >/dev/null || { echo "cost.sh: ddsperf missing (apt-get install cyclonedds-tools)" >&2; exit 1; }

# The CLI tests' helpers: a claimed domain ($D), a work directory ($WORK), every process in PIDS
# stopped at exit.
export FRAMEGRAPH_BIN=$bin
source "$repo/tests/integration/cli/lib.sh"
claim_test_domain PERF_DOMAIN
work=$WORK

"$repo/deploy/security/make-pki.sh" "$work/pki" --days 1 --ca-days 1 --protection "$protection" >"$work/make-pki.log"
# The embedded loopback configuration, for ddsperf without security (it reads only CYCLONEDDS_URI).
plain_xml='<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface name="lo"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>160</MaxAutoParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'

# uri MODE ROLE: the CYCLONEDDS_URI of a role with security on, or the plain loopback config.
uri() { if [[ $1 == on ]]; then echo "file://$work/pki/$2/cyclonedds.xml"; else echo "$plain_xml"; fi; }

median() { sort -g | awk '{v[NR] = $1} END {if (NR == 0) print "nan"; else print v[int((NR + 1) / 2)]}'; }

# ddsperf MODE: prints "p50 p99 roundtrips_per_s" (round trip = twice ddsperf's printed latency;
# medians of the 1 s intervals after the first, which includes discovery).
ddsperf_run() {
  local u
  u=$(uri "$1" admin)
  CYCLONEDDS_URI=$u timeout $((seconds + 20)) ddsperf -i "$PERF_DOMAIN" pong >/dev/null 2>&1 &
  local pong=$!
  PIDS+=("$pong")
  CYCLONEDDS_URI=$u timeout $((seconds + 20)) ddsperf -i "$PERF_DOMAIN" -D "$seconds" ping >"$work/ddsperf.txt" 2>&1 || true
  kill -TERM "$pong" 2>/dev/null || true
  wait "$pong" 2>/dev/null || true
  grep -E '50% [0-9.]+us 90% [0-9.]+us 99% [0-9.]+us' "$work/ddsperf.txt" | tail -n +2 >"$work/ddsperf.lines" || true
  [[ -s $work/ddsperf.lines ]] || { cat "$work/ddsperf.txt" >&2; echo "cost.sh: ddsperf ($1) printed no intervals" >&2; exit 1; }
  local p50 p99 cnt
  p50=$(sed -E 's/.* 50% ([0-9.]+)us.*/\1/' "$work/ddsperf.lines" | awk '{print 2 * $1}' | median)
  p99=$(sed -E 's/.* 99% ([0-9.]+)us.*/\1/' "$work/ddsperf.lines" | awk '{print 2 * $1}' | median)
  cnt=$(sed -E 's/.* cnt ([0-9]+).*/\1/' "$work/ddsperf.lines" | median)
  echo "$p50 $p99 $cnt"
}

# framegraph MODE: prints "lookup_p50 lookup_p99 lookups_per_s load_rps load_p50 load_p99 chain_p50
# chain_p99" (chain: the one callback client).
framegraph_run() {
  local mode=$1 server_args=()
  [[ $mode == on ]] && server_args=(--cyclone-config "$work/pki/server/cyclonedds.xml")
  env -u CYCLONEDDS_URI timeout 300 "$bin/framegraphd" --domain "$D" --no-ros2 --log-level warn "${server_args[@]}" \
    >"$work/server.log" 2>&1 &
  local server=$!
  PIDS+=("$server")
  # The bench fails on any failed call (framegraph-load --check below also asserts correct replies
  # under the same configuration).
  CYCLONEDDS_URI=$(uri "$mode" admin) timeout 240 "$bin/framegraph-service-bench" --domain "$D" --requests "$requests" \
    --fresh 0 >"$work/bench.txt" 2>&1 ||
    { cat "$work/bench.txt" "$work/server.log" >&2; echo "cost.sh: bench ($mode) failed" >&2; exit 1; }
  CYCLONEDDS_URI=$(uri "$mode" publisher) timeout 240 "$bin/framegraph-load" --server connect --domain "$D" --clients 1 \
    --client-mode threads --api callback --pipeline 1 --mix lookup --frames 10 --publish-hz 50 --duration "$seconds" \
    --timeout-ms 10000 --check >"$work/chain.txt" 2>&1 ||
    { cat "$work/chain.txt" >&2; echo "cost.sh: framegraph-load, 1 callback client ($mode) failed" >&2; exit 1; }
  CYCLONEDDS_URI=$(uri "$mode" publisher) timeout 240 "$bin/framegraph-load" --server connect --domain "$D" --clients 4 \
    --client-mode threads --api callback --pipeline 4 --mix lookup --frames 10 --publish-hz 50 --duration "$seconds" \
    --timeout-ms 10000 --check >"$work/load.txt" 2>&1 ||
    { cat "$work/load.txt" >&2; echo "cost.sh: framegraph-load ($mode) failed" >&2; exit 1; }
  kill -TERM "$server"
  wait "$server" 2>/dev/null || true
  local line
  line=$(grep '^lookup (sync)' "$work/bench.txt")
  local p50 p99 rps
  p50=$(sed -E 's/.* p50=([0-9.]+).*/\1/' <<<"$line")
  p99=$(sed -E 's/.* p99=([0-9.]+).*/\1/' <<<"$line")
  rps=$(sed -E 's/.*\(([0-9.]+) req\/s\).*/\1/' <<<"$line")
  local load_rps load_p50 load_p99 chain_p50 chain_p99
  load_rps=$(awk '/^  throughput/ {print $2}' "$work/load.txt")
  load_p50=$(awk '/^  latency us/ {print $4}' "$work/load.txt")
  load_p99=$(awk '/^  latency us/ {print $8}' "$work/load.txt")
  chain_p50=$(awk '/^  latency us/ {print $4}' "$work/chain.txt")
  chain_p99=$(awk '/^  latency us/ {print $8}' "$work/chain.txt")
  echo "$p50 $p99 $rps $load_rps $load_p50 $load_p99 $chain_p50 $chain_p99"
}

echo "cost.sh: $rounds rounds, $requests lookups per run, ${seconds} s ddsperf and load per run, protection $protection"
echo "         domains $D (framegraph) and $PERF_DOMAIN (ddsperf), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
: >"$work/results"
for ((r = 1; r <= rounds; r++)); do
  order=(off on)
  ((r % 2 == 0)) && order=(on off)
  for mode in "${order[@]}"; do
    dp=$(ddsperf_run "$mode")
    fg=$(framegraph_run "$mode")
    echo "$mode $dp $fg" >>"$work/results"
    # shellcheck disable=SC2086 # $dp and $fg are the numbers, one word each
    printf '  round %d %-3s ddsperf rtt p50 %6.1f p99 %6.1f us %6.0f rt/s | lookup p50 %6.1f p99 %6.1f us %6.0f/s | load %7.0f req/s p50 %6.1f p99 %7.1f us | chain p50 %6.1f p99 %6.1f us\n' \
      "$r" "$mode" $dp $fg
  done
done

# Medians per mode, column by column: ddsperf p50 p99 rt/s, lookup p50 p99 rps, load rps p50 p99.
col() { awk -v m="$1" -v c="$2" '$1 == m {print $(c + 1)}' "$work/results" | median; }
echo
echo "medians over $rounds rounds (round trips in us; ddsperf's are twice its printed half-round-trip):"
printf '  %-28s %12s %12s %10s\n' "" "security off" "security on" "on / off"
row() {  # row LABEL COLUMN
  local off on
  off=$(col off "$2")
  on=$(col on "$2")
  printf '  %-28s %12.1f %12.1f %9.2fx\n' "$1" "$off" "$on" "$(awk -v a="$on" -v b="$off" 'BEGIN {print a / b}')"
}
row "ddsperf round trip p50" 1
row "ddsperf round trip p99" 2
row "ddsperf round trips/s" 3
row "lookup p50" 4
row "lookup p99" 5
row "lookups/s (1 blocking client)" 6
row "load req/s (4x4 in flight)" 7
row "load p50" 8
row "load p99" 9
row "lookup p50 (1 callback chain)" 10
row "lookup p99 (1 callback chain)" 11
# The ratio to the floor two ways: of the medians, and the median of each round's own ratio (its
# ddsperf and its lookups ran seconds apart, so a noisy moment weighs on both alike).
for mode in off on; do
  per_round=$(awk -v m="$mode" '$1 == m {print $5 / $2}' "$work/results" | median)
  printf '  security %-3s: lookup p50 / ddsperf round trip p50 = %.2fx (median of the rounds'"'"' own ratios %.2fx), p99 / p99 = %.2fx\n' \
    "$mode" "$(awk -v a="$(col "$mode" 4)" -v b="$(col "$mode" 1)" 'BEGIN {print a / b}')" "$per_round" \
    "$(awk -v a="$(col "$mode" 5)" -v b="$(col "$mode" 2)" 'BEGIN {print a / b}')"
  per_round=$(awk -v m="$mode" '$1 == m {print $11 / $2}' "$work/results" | median)
  printf '  security %-3s: callback chain p50 / ddsperf round trip p50 = %.2fx (median of the rounds'"'"' own ratios %.2fx), p99 / p99 = %.2fx\n' \
    "$mode" "$(awk -v a="$(col "$mode" 10)" -v b="$(col "$mode" 1)" 'BEGIN {print a / b}')" "$per_round" \
    "$(awk -v a="$(col "$mode" 11)" -v b="$(col "$mode" 2)" 'BEGIN {print a / b}')"
done
