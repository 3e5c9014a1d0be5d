# shellcheck shell=bash
# Shared helpers of the DDS Security tests (sourced). On top of the CLI integration tests' helpers
# (tests/integration/cli/lib.sh: a claimed DDS domain, a work directory, every started process
# stopped at exit, expect_exit/expect_in/fail/pass), the PKI that the ctest fixture security_pki
# made once for this run (tests/security/make_test_pki.sh), and functions that run a binary under
# one of its identities.
source "$(dirname "${BASH_SOURCE[0]}")/../integration/cli/lib.sh"
: "${FRAMEGRAPH_SECURITY_PKI:?set FRAMEGRAPH_SECURITY_PKI to the directory tests/security/make_test_pki.sh made}"
PKI=$FRAMEGRAPH_SECURITY_PKI
# framegraphd's start-up line about security is at info level.
FRAMEGRAPH_TEST_LOG_LEVEL=${FRAMEGRAPH_TEST_LOG_LEVEL:-info}
[[ -f $PKI/main/server/cyclonedds.xml ]] || fail "no test PKI in $PKI (run the security_make_pki fixture)"

# xml [PKI/]IDENTITY: the Cyclone XML of an identity, e.g. `xml client` (main PKI) or `xml foreign/server`.
xml() {
  local id=$1
  [[ $id == */* ]] || id=main/$id
  [[ -f $PKI/$id/cyclonedds.xml ]] || fail "no identity $id in $PKI"
  echo "$PKI/$id/cyclonedds.xml"
}

# as IDENTITY CMD...: runs CMD with CYCLONEDDS_URI naming IDENTITY's Cyclone XML (what an operator
# does); the binaries themselves are unchanged. `as none CMD...`: without security (the embedded
# loopback default).
as() {
  if [[ $1 == none ]]; then
    shift
    env -u CYCLONEDDS_URI "$@"
    return
  fi
  local config
  config=$(xml "$1")
  shift
  CYCLONEDDS_URI="file://$config" "$@"
}

# bg_as IDENTITY CMD...: lib.sh's `background` (bounded, stopped at exit; pid in LAST_PID) as IDENTITY.
bg_as() {
  local id=$1
  shift
  if [[ $id == none ]]; then
    background env -u CYCLONEDDS_URI "$@"
  else
    background env "CYCLONEDDS_URI=file://$(xml "$id")" "$@"
  fi
}

# Probes (wait_healthy in lib.sh, used by start_server) need an identity the server answers.
PROBE_IDENTITY="admin"
wait_healthy() {
  local _
  for _ in $(seq 15); do
    as "$PROBE_IDENTITY" "$FG" health --domain "$D" --timeout 1 >/dev/null 2>&1 && return 0
  done
  return 1
}

# start_secure_server [IDENTITY [ARGS...]]: framegraphd as IDENTITY (default server) through
# --cyclone-config, waits until an admin probe gets an answer.
start_secure_server() {
  local id=${1:-server}
  shift || true
  start_server --cyclone-config "$(xml "$id")" "$@"
}

# A frame name no earlier run can have left anywhere: the graph's content is what the tests check.
unique_frame() { echo "$1_$$_$RANDOM"; }

# lookup_as IDENTITY TARGET SOURCE: `framegraph lookup` as IDENTITY, output in $WORK/out and
# $WORK/err; returns its exit code.
lookup_as() {
  local rc=0
  as "$1" "$FG" lookup "$2" "$3" --domain "$D" --timeout "${LOOKUP_TIMEOUT:-5}" >"$WORK/out" 2>"$WORK/err" || rc=$?
  return "$rc"
}

# expect_static_arrives FRAME: a `client` looks up world->FRAME (output in $WORK/out) until it
# succeeds, for up to 15 s; fails naming FRAME otherwise (a publisher's static did not arrive).
expect_static_arrives() {
  local deadline=$((SECONDS + 15))
  until lookup_as client world "$1"; do
    ((SECONDS < deadline)) || { cat "$WORK/err" >&2; fail "the publisher's static world->$1 did not reach the graph"; }
    sleep 0.5
  done
}

# expect_unknown_frame FRAME: the server answers an admin's `framegraph frames`, and FRAME is not
# among the frames it lists (absent, as opposed to "no answer").
expect_unknown_frame() {
  local rc=0
  as admin "$FG" frames --domain "$D" --timeout 5 >"$WORK/frames.txt" 2>&1 || rc=$?
  [[ $rc -eq 0 ]] || { cat "$WORK/frames.txt" >&2; fail "framegraph frames as admin got no answer (exit $rc)"; }
  if grep -qw -- "$1" "$WORK/frames.txt"; then
    cat "$WORK/frames.txt" >&2
    fail "$1 is in the graph"
  fi
}
