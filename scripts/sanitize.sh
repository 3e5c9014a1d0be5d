#!/usr/bin/env bash
# The suite (all but the container test) under AddressSanitizer + UndefinedBehaviorSanitizer, in
# build-asan/. Not part of CI (it adds ~8 min on 2 cores); run it after touching threads or
# lifetimes. It found the scheduler's wait_until use-after-free (server/src/server.cc).
#   ./scripts/sanitize.sh              # everything but the container test
#   ./scripts/sanitize.sh -L integration
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
build_dir=${FRAMEGRAPH_ASAN_DIR:-build-asan}
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Debug -DFRAMEGRAPH_BUILD_BENCHMARKS=OFF \
  -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined"
cmake --build "$build_dir" -j "$(nproc)"
# Leak checking is off: Cyclone's process-wide state is still allocated at exit.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1}
if [ "$#" -eq 0 ]; then set -- -LE container; fi
ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)" "$@"
