#!/usr/bin/env bash
# Runs a command on a DDS domain claimed for it (tests/testing/test_domain.sh): every argument
# "@DOMAIN@" is replaced by the id, and FRAMEGRAPH_TEST_DOMAIN is exported. For ctest entries
# whose command takes a --domain (e.g. the load tests).
set -euo pipefail
source "$(dirname "$0")/test_domain.sh"
claim_test_domain
args=()
for a in "$@"; do args+=("${a//@DOMAIN@/$FRAMEGRAPH_TEST_DOMAIN}"); done
exec "${args[@]}"
