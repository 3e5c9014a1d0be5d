#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ with clang in a build directory of their own and runs each
# one for a bounded time on its seed corpus (fuzz/corpus/<name>/).
#
#   scripts/fuzz.sh [--seconds N] [--build-dir DIR] [NAME...]
#
# --seconds N   run time per target (default 20: the CI run; use e.g. 3600 for a real campaign)
# --build-dir   default: build-fuzz/ in the repository. ctest passes <build>/fuzz-clang.
# NAME          targets to run (default: every fuzz/<name>_fuzzer.cc)
#
# Exit 0 when no target found anything, 1 when one did (the crashing input is kept in
# DIR/artifacts/<name>/ and named in the output), 77 (ctest's skip) when clang or libFuzzer is
# missing: install clang-14, libfuzzer-14-dev and libclang-rt-14-dev (scripts/setup.sh fuzz).
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
seconds=20
build_dir="$repo/build-fuzz"
names=()
while (($#)); do
  case "$1" in
    --seconds) seconds=$2; shift 2 ;;
    --build-dir) build_dir=$2; shift 2 ;;
    -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
    *) names+=("$1"); shift ;;
  esac
done

cxx=$(command -v clang++-14 || command -v clang++ || true)
cc=$(command -v clang-14 || command -v clang || true)
if [[ -z "$cxx" || -z "$cc" ]]; then
  echo "SKIP: clang is not installed (apt-get install clang-14 libfuzzer-14-dev libclang-rt-14-dev)"
  exit 77
fi
probe=$(mktemp -d)
trap 'rm -rf "$probe"' EXIT
echo 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }' >"$probe/p.cc"
if ! "$cxx" -fsanitize=fuzzer,address,undefined "$probe/p.cc" -o "$probe/p" 2>"$probe/err"; then
  echo "SKIP: $cxx cannot link a libFuzzer target (install libfuzzer-14-dev libclang-rt-14-dev):"
  cat "$probe/err"
  exit 77
fi

if ((${#names[@]} == 0)); then
  for f in "$repo"/fuzz/*_fuzzer.cc; do
    n=$(basename "$f" _fuzzer.cc)
    names+=("$n")
  done
fi

launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$repo}"
fi
start=$(date +%s)
# Only the fuzz targets and what they link are built (not the server, CLI or tests). Warnings
# stay on, but not as errors: clang warns about things g++ does not, in code this run does not own.
cmake -S "$repo" -B "$build_dir" -DCMAKE_C_COMPILER="$cc" -DCMAKE_CXX_COMPILER="$cxx" "${launcher[@]}" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFRAMEGRAPH_BUILD_FUZZERS=ON -DFRAMEGRAPH_BUILD_TESTS=OFF \
  -DFRAMEGRAPH_BUILD_BENCHMARKS=OFF -DFRAMEGRAPH_WERROR=OFF \
  -DFRAMEGRAPH_SANITIZE=address,undefined,fuzzer-no-link >"$build_dir.configure.log" 2>&1 ||
  { cat "$build_dir.configure.log"; exit 1; }
targets=()
for n in "${names[@]}"; do targets+=(--target "framegraph_fuzz_$n"); done
cmake --build "$build_dir" -j2 "${targets[@]}" >"$build_dir.build.log" 2>&1 || { tail -50 "$build_dir.build.log"; exit 1; }
echo "fuzz: built ${names[*]} in $(($(date +%s) - start)) s ($build_dir)"

status=0
for n in "${names[@]}"; do
  seeds="$repo/fuzz/corpus/$n"
  work="$build_dir/corpus/$n"        # what this machine's runs found, kept between runs
  artifacts="$build_dir/artifacts/$n/"
  mkdir -p "$work" "$artifacts"
  [[ -d "$seeds" ]] || { echo "fuzz: no seed corpus $seeds"; status=1; continue; }
  log="$build_dir/$n.log"
  # UBSan findings abort, so they count as crashes too.
  if UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 "$build_dir/bin/framegraph_fuzz_$n" \
      -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$artifacts" "$work" "$seeds" >"$log" 2>&1; then
    runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
    cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 || true)
    echo "fuzz: $n: ${seconds} s, $runs inputs, $cov, nothing found"
  else
    echo "fuzz: $n FOUND A FAILURE (log $log, input in $artifacts):"
    grep -E "ERROR|SUMMARY|Test unit written" "$log" | head -20
    status=1
  fi
done
exit $status
