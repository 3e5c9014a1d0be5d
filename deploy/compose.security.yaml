# Overlay of compose.yaml: DDS Security on (docs/security.md). Each container mounts its own
# identity's directory of a PKI made by deploy/security/make-pki.sh read-only at
# /etc/framegraph/pki and runs with the complete Cyclone XML in it; FRAMEGRAPH_PKI_DIR tells that
# XML where its files are now. framegraphd is `server`, the demo `publisher`, the checker `client`.
#
#   sudo deploy/security/make-pki.sh /srv/framegraph-pki --owner 10001:10001   # once; the image's user reads the keys
#   export FRAMEGRAPH_PKI=/srv/framegraph-pki
#   podman-compose -f deploy/compose.yaml -f deploy/compose.security.yaml up -d
#   podman logs framegraph_framegraphd_1 | grep 'DDS Security'   # "DDS Security on: identity CN=server,O=framegraph ..."
#
# The CA keys (FRAMEGRAPH_PKI/ca/) are mounted nowhere. For a real network, make the PKI with
# --interface (and --peer) instead of the loopback default: the XMLs carry the network settings, so
# this overlay replaces compose.lan.yaml's Cyclone config too.
x-pki: &pki
  CYCLONEDDS_URI: file:///etc/framegraph/pki/cyclonedds.xml
  FRAMEGRAPH_PKI_DIR: /etc/framegraph/pki
  FRAMEGRAPH_DOMAIN: ${FRAMEGRAPH_DOMAIN:-0}

services:
  framegraphd:
    environment:
      <<: *pki
      FRAMEGRAPH_LOG_LEVEL: ${FRAMEGRAPH_LOG_LEVEL:-info}
    volumes:
      - ${FRAMEGRAPH_PKI:?set FRAMEGRAPH_PKI to the directory make-pki.sh made}/server:/etc/framegraph/pki:ro
  framegraphd-2:  # the second replica: the same `server` identity
    environment:
      <<: *pki
      FRAMEGRAPH_LOG_LEVEL: ${FRAMEGRAPH_LOG_LEVEL:-info}
    volumes:
      - ${FRAMEGRAPH_PKI:?set FRAMEGRAPH_PKI to the directory make-pki.sh made}/server:/etc/framegraph/pki:ro
  demo:
    environment: *pki
    volumes:
      - ${FRAMEGRAPH_PKI:?set FRAMEGRAPH_PKI to the directory make-pki.sh made}/publisher:/etc/framegraph/pki:ro
  checker:
    environment:
      <<: *pki
      CHECK_TIMEOUT_S: "60"
      DEMO_RADIUS_M: "2.0"
    volumes:
      - ${FRAMEGRAPH_PKI:?set FRAMEGRAPH_PKI to the directory make-pki.sh made}/client:/etc/framegraph/pki:ro
