# Overlay of compose.yaml for a real network (several hosts on one LAN): every container uses the
# LAN Cyclone config baked into the image (/etc/framegraph/cyclonedds/lan.xml = deploy/cyclonedds/lan.xml)
# on the interface named by FRAMEGRAPH_DDS_INTERFACE, in the domain FRAMEGRAPH_DOMAIN. Never used
# by tests (they are loopback-only).
#
#   export FRAMEGRAPH_DOMAIN=17 FRAMEGRAPH_DDS_INTERFACE=eth0
#   podman-compose -f deploy/compose.yaml -f deploy/compose.lan.yaml up -d framegraphd
#
# On the other hosts, run publishers and clients with the same domain and Cyclone config, e.g.
#   podman run --rm --network host -e CYCLONEDDS_URI=file:///etc/framegraph/cyclonedds/lan.xml \
#     -e FRAMEGRAPH_DDS_INTERFACE=eth0 localhost/framegraph framegraph lookup --domain 17 map base_link
# Without multicast on the LAN, copy lan.xml, list the peers in it and mount the copy (docs/deploy.md).
x-lan-environment: &lan
  CYCLONEDDS_URI: file:///etc/framegraph/cyclonedds/lan.xml
  FRAMEGRAPH_DDS_INTERFACE: ${FRAMEGRAPH_DDS_INTERFACE:-eth0}
  FRAMEGRAPH_DOMAIN: ${FRAMEGRAPH_DOMAIN:-0}

services:
  framegraphd:
    environment: *lan
  framegraphd-2:
    environment: *lan
  demo:
    environment: *lan
  checker:
    environment: *lan
