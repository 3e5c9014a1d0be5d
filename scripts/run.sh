#!/usr/bin/env bash
# The README's run command: installs what is missing, builds, then runs the service demo on the
# embedded default configuration (loopback only, DDS domain $FRAMEGRAPH_DOMAIN, default 0):
#   1. framegraphd;
#   2. the demo publisher (`framegraph demo`: a robot driving a circle, map→odom→base_link→{laser,camera},
#      odom→base_link at 50 Hz, static sensor mounts);
#   3. a live `framegraph lookup --watch map camera`.
# Ctrl-C stops everything (every child is signalled and waited for).
#
# It stops by itself after N seconds with `--seconds N` or FRAMEGRAPH_DEMO_SECONDS=N; when stdin is
# not a terminal (CI, a script) and neither is given, N defaults to 10, so it never hangs a pipeline.
set -euo pipefail
cd "$(dirname "$0")/.."

usage() { sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; }
seconds=${FRAMEGRAPH_DEMO_SECONDS:-}
while [[ $# -gt 0 ]]; do
  case $1 in
    --seconds) [[ $# -ge 2 ]] || { echo "run.sh: --seconds needs a value" >&2; exit 2; }; seconds=$2; shift 2 ;;
    --seconds=*) seconds=${1#--seconds=}; shift ;;
    -h | --help) usage; exit 0 ;;
    *) echo "run.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
if [[ -n $seconds && ! $seconds =~ ^[0-9]+([.][0-9]+)?$ ]]; then
  echo "run.sh: --seconds / FRAMEGRAPH_DEMO_SECONDS must be a number of seconds, got '$seconds'" >&2
  exit 2
fi
if [[ -z $seconds && ! -t 0 ]]; then seconds=10; fi

./scripts/setup.sh
./scripts/build.sh
bin=${FRAMEGRAPH_BUILD_DIR:-build}/bin
domain=${FRAMEGRAPH_DOMAIN:-0}

pids=()
cleanup() {
  trap - EXIT INT TERM
  local pid
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  echo "run.sh: stopped framegraphd and the demo publisher"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

echo "== framegraphd (domain $domain, embedded loopback config)"
"$bin/framegraphd" --domain "$domain" --log-level warn &
pids+=($!)
# Fresh `health` clients until one is answered (robust against discovery races at start-up).
for attempt in $(seq 20); do
  "$bin/framegraph" health --domain "$domain" --timeout 1 && break
  [[ $attempt -lt 20 ]] || { echo "run.sh: framegraphd did not answer" >&2; exit 1; }
done

echo "== framegraph demo (a robot driving a circle at 50 Hz)"
"$bin/framegraph" demo --domain "$domain" &
pids+=($!)

watch=(--watch --rate 2 --timeout 10)
if [[ -n $seconds ]]; then
  watch+=(--duration "$seconds")
  echo "== framegraph lookup --watch map camera  (for $seconds s; Ctrl-C stops earlier)"
else
  echo "== framegraph lookup --watch map camera  (Ctrl-C stops)"
fi
"$bin/framegraph" lookup map camera "${watch[@]}" --domain "$domain"
echo
"$bin/framegraph" frames --domain "$domain"
