#!/usr/bin/env bash
# Installs what the container tooling needs: podman, runc, catatonit, uidmap, mmdebstrap (bookworm)
# and podman-compose >= 1.0.6 (bookworm-backports; 1.0.3 cannot do network_mode: host).
# Idempotent; quick when everything is present.
set -euo pipefail
cd "$(dirname "$0")/../.."
./scripts/setup.sh containers

compose_ok() {
  command -v podman-compose >/dev/null 2>&1 || return 1
  local v
  v=$(dpkg-query -W -f='${Version}' podman-compose 2>/dev/null || echo 0)
  dpkg --compare-versions "$v" ge 1.0.6
}
compose_ok && exit 0

# Add bookworm-backports by copying this machine's own Debian stanza with the suite changed, so the
# mirror is whatever the machine already uses and no host name is written into the repository.
src=/etc/apt/sources.list.d/debian.sources
dst=/etc/apt/sources.list.d/framegraph-bookworm-backports.sources
if [[ ! -f "$dst" ]]; then
  [[ -f "$src" ]] || { echo "setup-containers.sh: $src not found; cannot derive a backports source" >&2; exit 1; }
  awk 'BEGIN { RS = ""; ORS = "\n\n" }
       /Suites:[^\n]*bookworm([ \n]|$)/ && !/security/ {
         sub(/Suites:[^\n]*/, "Suites: bookworm-backports"); print; exit }' "$src" > "$dst"
  [[ -s "$dst" ]] || { rm -f "$dst"; echo "setup-containers.sh: no bookworm stanza in $src" >&2; exit 1; }
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends -t bookworm-backports podman-compose
compose_ok || { echo "setup-containers.sh: podman-compose >= 1.0.6 still missing" >&2; exit 1; }
