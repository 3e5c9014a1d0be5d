#!/usr/bin/env bash
# The README's test command: installs what is missing, builds, and runs the whole suite.
#
# It also builds one optimised Release tree (build-release/, or $FRAMEGRAPH_RELEASE_BUILD_DIR)
# with -Werror, as scripts/build.sh does every build: warnings that only optimisation raises
# (g++ 12's false -Wrestrict at -O3, GCC bug 105329, once broke a user's plain Release build) then
# fail CI rather than a user's first build. It costs one more full compile (see README.md,
# "Testing"); FRAMEGRAPH_CI_RELEASE=0 skips it.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
./scripts/build.sh
if [[ ${FRAMEGRAPH_CI_RELEASE:-1} != 0 ]]; then
  release_start=$SECONDS
  FRAMEGRAPH_BUILD_DIR=${FRAMEGRAPH_RELEASE_BUILD_DIR:-build-release} CMAKE_BUILD_TYPE=Release ./scripts/build.sh
  echo "test.sh: the Release build (-Werror) took $((SECONDS - release_start)) s"
fi
build_dir=${FRAMEGRAPH_BUILD_DIR:-build}
ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)" "$@"
