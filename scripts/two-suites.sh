#!/usr/bin/env bash
# Two full test suites side by side on this machine, as two clones' CI (or a developer's ctest
# beside CI) would run them: clones the current repository's committed HEAD twice into a temporary
# directory, builds both, then runs both `ctest -LE container` at the same time and reports both
# results. Exit 0 only if both suites pass. Proves the suites share nothing: DDS domains are
# claimed (tests/testing/), temporary files live in each build tree, nothing binds a fixed port.
#
#   scripts/two-suites.sh [--jobs N] [--keep]
#     --jobs N   ctest parallelism of each suite (default: nproc, what CI uses)
#     --keep     keep the clones and logs (printed) instead of deleting them
# Builds use ccache when it is installed (the two clones then share its cache).
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
jobs=$(nproc)
keep=0
while [[ $# -gt 0 ]]; do
  case $1 in
    --jobs) [[ $# -ge 2 && $2 =~ ^[1-9][0-9]*$ ]] || { echo "two-suites.sh: --jobs needs a positive number" >&2; exit 2; }
            jobs=$2; shift 2 ;;
    --keep) keep=1; shift ;;
    -h | --help) sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "two-suites.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

work=$(mktemp -d "${TMPDIR:-/tmp}/framegraph-two-suites.XXXXXX")
pids=()
cleanup() {
  local rc=$? pid
  for pid in "${pids[@]}"; do kill -TERM -- "-$pid" 2>/dev/null || kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  if ((keep)); then echo "two-suites.sh: kept $work"; else rm -rf "$work"; fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
log() { printf '[two-suites %4ds] %s\n' "$SECONDS" "$*"; }

"$repo/scripts/setup.sh"
rev=$(git -C "$repo" rev-parse HEAD)
launcher=()
if command -v ccache >/dev/null 2>&1; then
  export CCACHE_BASEDIR=$work CCACHE_NOHASHDIR=1  # the clones share hits despite -g
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
for s in a b; do
  log "clone $s of $(git -C "$repo" log -1 --format='%h %s' "$rev" | cut -c1-70)"
  git clone -q "$repo" "$work/$s"
  git -C "$work/$s" checkout -q --detach "$rev"
  log "build $s"
  (cd "$work/$s" && ./scripts/build.sh "${launcher[@]}") >"$work/$s.build.log" 2>&1 ||
    { tail -30 "$work/$s.build.log" >&2; log "build $s FAILED ($work/$s.build.log)"; keep=1; exit 1; }
done

log "both suites start (ctest -LE container -j $jobs each)"
for s in a b; do
  # Its own process group, so that cleanup can stop a suite and everything it started.
  setsid ctest --test-dir "$work/$s/build" -LE container -j "$jobs" --output-on-failure >"$work/$s.ctest.log" 2>&1 &
  pids+=($!)
done
declare -A rc
i=0
for s in a b; do
  rc[$s]=0
  wait "${pids[$i]}" || rc[$s]=$?
  i=$((i + 1))
done
pids=()

status=0
for s in a b; do
  summary=$(grep -E '^[0-9]+% tests passed' "$work/$s.ctest.log" || echo "no ctest summary")
  log "suite $s: exit ${rc[$s]}: $summary"
  if ((rc[$s] != 0)); then
    status=1
    keep=1
    sed -n '/^The following tests FAILED:/,$p' "$work/$s.ctest.log" | head -40
  fi
done
((status == 0)) && log "both suites passed side by side" || log "FAILED: logs in $work/{a,b}.ctest.log"
exit "$status"
