#!/usr/bin/env bash
# Configures and builds framegraph into build/ (or $FRAMEGRAPH_BUILD_DIR), build type
# $CMAKE_BUILD_TYPE (default RelWithDebInfo), with warnings as errors: the project's own builds
# (CI, the README's commands) hold the code to -Werror, while a plain `cmake` leaves it off.
# Extra arguments go to the configure step, e.g. -DCMAKE_CXX_COMPILER=clang++-14.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${FRAMEGRAPH_BUILD_DIR:-build}
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE="${CMAKE_BUILD_TYPE:-RelWithDebInfo}" -DFRAMEGRAPH_WERROR=ON "$@" >/dev/null
cmake --build "$build_dir" -j "$(nproc)"
