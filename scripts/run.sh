#!/usr/bin/env bash
# The README's run command: installs what is missing, builds, and runs the main job on the
# embedded default configuration. Until framegraphd exists that is a short demonstration of
# `framegraph batch --local` and `framegraph convert`.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
./scripts/build.sh
bin=${FRAMEGRAPH_BUILD_DIR:-build}/bin

echo "== framegraph batch --local  (requests from scripts/demo/batch_demo.jsonl)"
# One stream, so the graph persists across requests; requests (>) and replies (<) interleaved.
paste -d '\n' scripts/demo/batch_demo.jsonl <("$bin/framegraph" batch --local < scripts/demo/batch_demo.jsonl) |
  awk 'NR % 2 == 1 { print "> " $0; next } { print "< " $0 }'

echo
echo "== framegraph convert --from rpy 0.1 0.2 0.3 --to all"
"$bin/framegraph" convert --from rpy 0.1 0.2 0.3 --to all
