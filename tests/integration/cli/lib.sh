# Shared helpers of the CLI integration tests (sourced). Each test runs real framegraphd and
# framegraph processes on loopback (the embedded default config: CYCLONEDDS_URI is unset) on its
# own DDS domain, claimed for it (tests/testing/test_domain.sh: unique on this machine while the
# test runs, so suites side by side never share one), and stops every process it started.
set -euo pipefail
unset CYCLONEDDS_URI
: "${FRAMEGRAPH_BIN:?set FRAMEGRAPH_BIN to the bin directory of the build}"
source "$(dirname "${BASH_SOURCE[0]}")/../../testing/test_domain.sh"
claim_test_domain
FG="$FRAMEGRAPH_BIN/framegraph"
FGD="$FRAMEGRAPH_BIN/framegraphd"
D="$FRAMEGRAPH_TEST_DOMAIN"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/framegraph-cli-test.XXXXXX")"
PIDS=()

cleanup() {
  local pid
  for pid in "${PIDS[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${PIDS[@]}"; do wait "$pid" 2>/dev/null || true; done
  rm -rf "$WORK"
}
trap cleanup EXIT

fail() { echo "FAIL: $*" >&2; exit 1; }
pass() { echo "ok: $*"; }

# Starts framegraphd on the test's domain (ROS 2 interop off: nothing else on this domain anyway),
# bounded by `timeout` as a safety net, and waits until it answers.
start_server() {
  timeout 120 "$FGD" --domain "$D" --no-ros2 --log-level "${FRAMEGRAPH_TEST_LOG_LEVEL:-warn}" "$@" >"$WORK/server.log" 2>&1 &
  SERVER_PID=$!
  PIDS+=("$SERVER_PID")
  wait_healthy || { cat "$WORK/server.log" >&2; fail "framegraphd did not come up"; }
}

# Up to ~15 s of `health --timeout 1`, each a fresh client. (Fresh clients rather than one long
# wait: before service commit 5a26cd3 re-checked parked replies, a client that joined while
# framegraphd was creating its reply writer could miss the reply-matched event and wait in vain;
# fresh clients keep the tests independent of that class of discovery race.)
wait_healthy() {
  local i
  for i in $(seq 15); do
    "$FG" health --domain "$D" --timeout 1 >/dev/null 2>&1 && return 0
  done
  return 1
}

stop_server() {
  kill -TERM "$SERVER_PID"
  local rc=0
  wait "$SERVER_PID" || rc=$?
  [[ $rc -eq 0 ]] || fail "framegraphd exited $rc on SIGTERM"
}

# Runs a background process (bounded), remembering its pid in LAST_PID.
background() {
  timeout 120 "$@" &
  LAST_PID=$!
  PIDS+=("$LAST_PID")
}

# expect_exit CODE CMD...: runs CMD with stdout/stderr in $WORK/out and $WORK/err, checks its exit code.
expect_exit() {
  local want=$1
  shift
  local rc=0
  "$@" >"$WORK/out" 2>"$WORK/err" || rc=$?
  if [[ $rc -ne $want ]]; then
    echo "--- stdout" >&2; cat "$WORK/out" >&2; echo "--- stderr" >&2; cat "$WORK/err" >&2
    fail "'$*' exited $rc, want $want"
  fi
}

expect_in() {  # expect_in FILE TEXT
  grep -qF -- "$2" "$1" || { echo "--- $1:" >&2; cat "$1" >&2; fail "'$2' not in $1"; }
}
