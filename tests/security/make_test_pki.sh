#!/usr/bin/env bash
# The security tests' PKI, made once per ctest run (fixture security_pki, tests/security/CMakeLists.txt)
# with deploy/security/make-pki.sh, into DIR (removed again by the fixture's cleanup):
#   DIR/main     the deployment's PKI: server, client, publisher, admin, plus "expired" (role
#                client, certificate validity ended yesterday) and "rogue" (role client: an
#                authenticated identity that tries to serve)
#   DIR/foreign  the same roles under a second, unrelated identity and permissions CA
#   DIR/plain    a third PKI whose governance protects nothing (--protection NONE): authenticated
#                and access-controlled, but sent in clear text (the capture test's control)
set -euo pipefail
dir=${1:?usage: make_test_pki.sh DIR}
make_pki=$(cd "$(dirname "$0")/../../deploy/security" && pwd)/make-pki.sh
rm -rf "$dir"
mkdir -p "$dir"
# Short validity: these identities live for one test run.
"$make_pki" "$dir/main" --days 2 --ca-days 2 --expired expired:client --identity rogue:client >"$dir/main.log"
"$make_pki" "$dir/foreign" --days 2 --ca-days 2 --org "foreign org" >"$dir/foreign.log"
"$make_pki" "$dir/plain" --days 2 --ca-days 2 --protection NONE >"$dir/plain.log"
for p in main foreign plain; do
  for role in server client publisher admin; do
    [[ -f $dir/$p/$role/cyclonedds.xml ]] || { cat "$dir/$p.log"; echo "make_test_pki: $p/$role missing" >&2; exit 1; }
  done
done
echo "test PKI in $dir: main (with expired, rogue), foreign, plain"
