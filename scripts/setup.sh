#!/usr/bin/env bash
# Installs the Debian 12 packages framegraph needs to build, test and demo.
# Idempotent and non-interactive: when every package is present it only runs dpkg-query.
set -euo pipefail

# What building framegraph and running its unit tests needs (the container build stage installs
# only this: `setup.sh --build-only`).
build_packages=(
  build-essential cmake pkg-config
  libeigen3-dev
  cyclonedds-dev cyclonedds-tools
  libprotobuf-dev protobuf-compiler
  libspdlog-dev libcli11-dev nlohmann-json3-dev
  libcivetweb-dev  # framegraphd's HTTP endpoint: metrics, health probes, status page
  libgtest-dev libgmock-dev
  libssl-dev  # transport: subject names hashed for the server's authorization (libcrypto)
)
packages=(
  "${build_packages[@]}"
  libbenchmark-dev
  libtf2-dev python3-scipy
  # The Python module (python/): pybind11 and the Python headers to build it, numpy for its
  # arrays, pytest for its tests (ctest -L python).
  pybind11-dev python3-dev python3-numpy python3-pytest
  graphviz gnuplot-nox
  fastddsgen  # tests/idl: another vendor's generator must take the wire contract verbatim
  openssl tcpdump  # tests/security: make-pki.sh, the capture test
  iproute2 iptables  # tests/fault/netns_test.sh: namespaces, link cuts, random packet loss
  python3  # tests/fault/delay_wire.py (standard library only): the delay between the hosts
  # The fuzz test (scripts/fuzz.sh: clang + libFuzzer, in a build directory of its own).
  clang-14 libfuzzer-14-dev libclang-rt-14-dev
  # The recording test's check with Foxglove's MCAP readers (installed by the test with npm);
  # test-time only, the product never uses them.
  nodejs npm
  prometheus  # promtool check metrics (tests/integration/http_test.cc)
  chromium    # headless browser for the status page test (tests/integration/http/)
)
# Extra sets, named on the command line (e.g. `setup.sh containers`).
for extra in "$@"; do
  case "$extra" in
    --build-only) packages=("${build_packages[@]}") ;;
    containers) packages+=(podman runc catatonit uidmap mmdebstrap) ;;
    *) echo "setup.sh: unknown package set '$extra'" >&2; exit 2 ;;
  esac
done

# Packages a command already provides: NodeSource's nodejs (on some machines) bundles npm and
# conflicts with Debian's npm, so asking apt for npm there fails ("held broken packages").
declare -A provided_by_command=([nodejs]=node [npm]=npm)
missing=()
for p in "${packages[@]}"; do
  if [[ -n ${provided_by_command[$p]:-} ]] && command -v "${provided_by_command[$p]}" >/dev/null; then continue; fi
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done

if ((${#missing[@]} == 0)); then
  exit 0
fi

if [[ $(id -u) -ne 0 ]]; then
  echo "setup.sh: missing packages (${missing[*]}); run as root to install them" >&2
  exit 1
fi
echo "setup.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
