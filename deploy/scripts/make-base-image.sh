#!/usr/bin/env bash
# Makes the local Debian 12 base image `localhost/bookworm-base` with mmdebstrap, because no
# container registry is reachable here. The tarball is cached in .cache/ (git-ignored), so a second
# run only re-imports it. Usage: make-base-image.sh [image-name]
set -euo pipefail
cd "$(dirname "$0")/../.."
image=${1:-localhost/bookworm-base}
export CONTAINERS_CONF=${CONTAINERS_CONF:-$PWD/deploy/podman/containers.conf}
cache=.cache/containers
tarball=$cache/bookworm-base.tar
mkdir -p "$cache"

if podman image exists "$image"; then
  echo "make-base-image: $image already present"
  exit 0
fi
if [[ ! -s "$tarball" ]]; then
  echo "make-base-image: building $tarball with mmdebstrap (about a minute)"
  # The machine's own sources, fed on stdin, so the image uses the same mirror and no host name
  # is written here. Docs, man pages and locales are left out to keep the image small.
  mmdebstrap --quiet --variant=minbase --format=tar \
    --dpkgopt='path-exclude=/usr/share/man/*' --dpkgopt='path-exclude=/usr/share/doc/*' \
    --dpkgopt='path-exclude=/usr/share/locale/*' --dpkgopt='path-include=/usr/share/locale/locale.alias' \
    bookworm "$tarball.partial" - < /etc/apt/sources.list.d/debian.sources
  mv "$tarball.partial" "$tarball"
fi
# An imported tarball has no image config: give it the PATH every Debian image has.
podman import --quiet --change 'ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin' \
  "$tarball" "$image" >/dev/null
echo "make-base-image: imported $image from $tarball"
