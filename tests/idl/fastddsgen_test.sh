#!/usr/bin/env bash
# Every .idl file of the wire contract is accepted verbatim by another vendor's generator: eProsima
# Fast DDS's fastddsgen (Debian's 2.3.0), which is stricter than Cyclone's idlc about IDL 4 (it
# rejects `set` as a member name, and members whose name equals a type's, IDL identifiers being
# case-insensitive). Skips (77) where fastddsgen is not installed.
set -euo pipefail
idl_dir=${1:?usage: fastddsgen_test.sh IDL_DIR}
if ! command -v fastddsgen >/dev/null 2>&1; then
  echo "SKIP: fastddsgen is not installed (Debian package fastddsgen)"
  exit 77
fi
work=$(mktemp -d "${TMPDIR:-/tmp}/framegraph-fastddsgen.XXXXXX")
trap 'rm -rf "$work"' EXIT
status=0
for idl in "$idl_dir"/*.idl; do
  if fastddsgen -replace -d "$work" "$idl" >"$work/out.log" 2>&1 && ! grep -qi "error" "$work/out.log"; then
    echo "ok: $(basename "$idl")"
  else
    echo "FAIL: fastddsgen rejected $(basename "$idl"):" >&2
    cat "$work/out.log" >&2
    status=1
  fi
done
exit $status
