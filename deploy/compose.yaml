# framegraph on one host: two framegraphd replicas, the demo publisher (a robot driving a circle,
# map->odom->base_link->{laser,camera}) and a checker that exits 0 only if the service's answers
# are right. Every container uses the host network and the loopback Cyclone config, so nothing
# leaves the host. Needs podman-compose >= 1.0.6 (1.0.3 cannot do network_mode: host).
#
#   export CONTAINERS_CONF=$PWD/deploy/podman/containers.conf    # on the machines of this project
#   podman build -f deploy/Containerfile -t localhost/framegraph .
#   podman-compose -f deploy/compose.yaml up -d
#   podman wait framegraph_checker_1          # prints the checker's exit code: 0 = all right
#   podman logs framegraph_checker_1
#   podman-compose -f deploy/compose.yaml down
#
# Environment (all optional): FRAMEGRAPH_IMAGE (default localhost/framegraph:latest),
# FRAMEGRAPH_DOMAIN (DDS domain id, default 0), FRAMEGRAPH_LOG_LEVEL (default info),
# FRAMEGRAPH_HTTP (framegraphd's metrics, health and status page; default 127.0.0.1:9464, on the
# host's loopback since the stack uses the host network: open http://127.0.0.1:9464/),
# FRAMEGRAPH_HTTP_2 (the second replica's, default 127.0.0.1:9465). Two replicas on one domain
# are safe: each request is answered by one (docs/reliability.md); kill either and clients move
# to the other within ~100 ms.
# For a real network use the overlay compose.lan.yaml (docs/deploy.md).
# No healthchecks: Podman 4.3 needs systemd for them; the checker waits with a retry loop.
# Shared memory (docs/shared-memory.md): both replicas keep their graph in a segment in the volume
# `shm`, a tmpfs mounted at /dev/shm in each replica and, read-only, in the checker, so the checker
# (a client container on this host) reads the first replica's segment instead of asking over DDS.
# A client without the volume (another host, or this host outside the stack) uses DDS by itself.
# podman-compose 1.0.6 ignores `ipc:`, hence the volume; it works the same with docker compose.
name: framegraph

x-framegraph: &framegraph
  image: ${FRAMEGRAPH_IMAGE:-localhost/framegraph:latest}
  network_mode: host
  environment: &environment
    FRAMEGRAPH_DOMAIN: ${FRAMEGRAPH_DOMAIN:-0}
    CYCLONEDDS_URI: file:///etc/framegraph/cyclonedds.xml
  volumes:
    - ./cyclonedds/loopback.xml:/etc/framegraph/cyclonedds.xml:ro

services:
  framegraphd:
    <<: *framegraph
    build:
      context: ..
      dockerfile: deploy/Containerfile
    environment:
      <<: *environment
      FRAMEGRAPH_LOG_LEVEL: ${FRAMEGRAPH_LOG_LEVEL:-info}
      FRAMEGRAPH_HTTP: ${FRAMEGRAPH_HTTP:-127.0.0.1:9464}
    volumes:
      - ./cyclonedds/loopback.xml:/etc/framegraph/cyclonedds.xml:ro
      - ./config/framegraph.json:/etc/framegraph/config.json:ro
      - shm:/dev/shm
    stop_grace_period: 10s

  # The second replica: the same image, config and domain; only its HTTP port and its segment's
  # instance differ (host network; one /dev/shm volume).
  framegraphd-2:
    <<: *framegraph
    environment:
      <<: *environment
      FRAMEGRAPH_LOG_LEVEL: ${FRAMEGRAPH_LOG_LEVEL:-info}
      FRAMEGRAPH_HTTP: ${FRAMEGRAPH_HTTP_2:-127.0.0.1:9465}
    command: [--shm-instance, replica-2]
    volumes:
      - ./cyclonedds/loopback.xml:/etc/framegraph/cyclonedds.xml:ro
      - ./config/framegraph.json:/etc/framegraph/config.json:ro
      - shm:/dev/shm
    stop_grace_period: 10s

  demo:
    <<: *framegraph
    depends_on: [framegraphd]
    command: [framegraph, demo, --domain, "${FRAMEGRAPH_DOMAIN:-0}", --rate, "50", --radius, "2.0", --speed, "0.5"]

  checker:
    <<: *framegraph
    depends_on: [framegraphd, framegraphd-2, demo]
    environment:
      <<: *environment
      CHECK_TIMEOUT_S: "60"
      DEMO_RADIUS_M: "2.0"
    volumes:
      - ./cyclonedds/loopback.xml:/etc/framegraph/cyclonedds.xml:ro
      - shm:/dev/shm:ro
    command: ["framegraph-check"]
    restart: "no"

volumes:
  # Memory-backed and owned by the image's user (uid 10001), who creates the segments. No size
  # option: Podman 4.3 refuses `size` on local volumes; tmpfs then allows half the host's RAM,
  # and each segment reserves its own size when it is made (docs/shared-memory.md, "Capacity").
  shm:
    driver_opts: {type: tmpfs, device: tmpfs, o: "uid=10001,gid=10001"}
