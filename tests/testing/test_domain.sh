# Sourced by shell tests: claims a DDS domain id unique on this machine for as long as this shell
# (and the processes it starts, which inherit the lock) runs. Same lock files as
# tests/testing/include/framegraph/testing/test_domain.h, which explains why.
#
#   claim_test_domain        sets FRAMEGRAPH_TEST_DOMAIN (and returns 1 if every id is taken)
#   claim_test_domain VAR    sets VAR instead, for a second domain
claim_test_domain() {
  local var=${1:-FRAMEGRAPH_TEST_DOMAIN}
  local dir=/tmp/framegraph-test-domains first=20 last=229
  mkdir -p "$dir" && chmod 1777 "$dir" 2>/dev/null || true
  local span=$((last - first + 1)) start=$(($$ % (last - first + 1))) k id fd
  for ((k = 0; k < span; k++)); do
    id=$((first + (start + k) % span))
    exec {fd}>>"$dir/$id.lock" || continue
    if flock -n "$fd"; then
      printf -v "$var" '%s' "$id"
      export "${var?}"
      return 0
    fi
    exec {fd}>&-
  done
  echo "claim_test_domain: every domain id in $first-$last is in use" >&2
  return 1
}

# claim_fixed_test_domain ID: waits (up to 10 min) until the given id is free and holds it, for a
# test whose id is baked into a file it deploys (tests/container's Pod manifest).
claim_fixed_test_domain() {
  local dir=/tmp/framegraph-test-domains fd
  mkdir -p "$dir" && chmod 1777 "$dir" 2>/dev/null || true
  exec {fd}>>"$dir/$1.lock"
  flock -w 600 "$fd" || { echo "claim_fixed_test_domain: domain $1 stayed in use for 10 min" >&2; return 1; }
}
