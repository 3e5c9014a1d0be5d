#!/usr/bin/env bash
# The container test (ctest label `container`): proves the deployment in deploy/ works here.
#   1. installs what is missing (deploy/scripts/setup-containers.sh);
#   2. makes the base image (mmdebstrap tarball cached in .cache/containers/, git-ignored);
#   3. builds the image (deploy/Containerfile; its build stage runs the unit tests);
#   4. runs the compose stack (framegraphd, demo, checker) and checks the checker's exit code,
#      that a client container sharing the stack's /dev/shm volume reads the segment while the host
#      uses DDS, then stops framegraphd with SIGTERM and checks it exits 0, quickly;
#   4b. runs the same stack with DDS Security (deploy/compose.security.yaml over a PKI made by
#      deploy/security/make-pki.sh, mounted read-only): the checker's verdict again, framegraphd's
#      log names its identity, the host CLI is answered with the client identity and not without;
#   5. runs the Pod manifest deploy/k8s/pod-test.yaml with `podman play kube` and queries it from
#      the host with the host-built `framegraph lookup`; its reader container must be answered from
#      the segment through the pod's shared /dev/shm; then tears it down;
#      and runs the Kubernetes Deployment (deploy/k8s/) the same way, on loopback;
#   6. always removes the containers, pods and images it made (trap).
# Host networking only (no bridge networks, no firewall changes); every DDS participant is on
# loopback, in domains 160 (compose), 161 (pod) and 162 (Deployment), claimed through tests/testing/test_domain.sh so no other test shares them.
#
# Usage: tests/container/run.sh [path/to/host/framegraph]   (default build/bin/framegraph)
# Exit: 0 pass, 1 fail, 77 skipped (podman cannot run on this machine: ctest SKIP_RETURN_CODE).
# Kept between runs, as caches: the base tarball and image localhost/bookworm-base, and podman's
# build-layer cache (so a second run reuses the dependency installs). Set
# FRAMEGRAPH_CONTAINER_TEST_PRUNE=1 to also remove the dangling build layers at the end.
set -euo pipefail

readonly kSkip=77
repo=$(cd "$(dirname "$0")/../.." && pwd)
cd "$repo"
cli=${1:-$repo/build/bin/framegraph}
export CONTAINERS_CONF=$repo/deploy/podman/containers.conf
readonly compose_domain=160 pod_domain=161 deployment_domain=162
# The ids are baked into deploy/k8s/pod-test.yaml, so they are claimed as they are (waiting while
# another suite's test holds one) rather than picked: see tests/testing/test_domain.sh.
source "$repo/tests/testing/test_domain.sh"
for d in $compose_domain $pod_domain $deployment_domain; do claim_fixed_test_domain "$d"; done
readonly tag=localhost/framegraph:ctest-$$
readonly project=framegraph-ctest-$$
readonly secure_project=framegraph-ctest-secure-$$
readonly pod=framegraph-ctest-$$
work=$(mktemp -d /tmp/framegraph-container-test.XXXXXX)
start=$SECONDS
pause_image_existed=1

log() { printf '[container-test %4ds] %s\n' $((SECONDS - start)) "$*"; }
# http_get URL OUT: GETs URL (from the host; the containers share its network) into OUT and prints
# the HTTP status, or 000 if nothing answered.
http_get() {
  /usr/bin/python3 - "$1" "$2" <<'PY'
import sys, urllib.error, urllib.request
url, out = sys.argv[1:]
try:
    with urllib.request.urlopen(url, timeout=10) as r:
        status, body = r.status, r.read()
except urllib.error.HTTPError as e:
    status, body = e.code, e.read()
except OSError:
    status, body = 0, b""
open(out, "wb").write(body)
print("%03d" % status)
PY
}
free_port() { /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
fail() { log "FAIL: $*"; exit 1; }
skip() { log "SKIP: $*"; exit "$kSkip"; }

cleanup() {
  local rc=$?
  set +e
  log "cleanup"
  if command -v podman >/dev/null 2>&1; then
    if [[ -f $work/pod.yaml ]]; then podman play kube --down "$work/pod.yaml" >/dev/null 2>&1; fi
    if [[ -f $work/deployment.yaml ]]; then podman play kube --down "$work/deployment.yaml" >/dev/null 2>&1; fi
    podman pod rm -f "$pod" >/dev/null 2>&1
    local ids
    ids=$(podman ps -aq --filter "label=io.podman.compose.project=$project" 2>/dev/null)
    [[ -n $ids ]] && podman rm -f $ids >/dev/null 2>&1
    ids=$(podman ps -aq --filter "label=io.podman.compose.project=$secure_project" 2>/dev/null)
    [[ -n $ids ]] && podman rm -f $ids >/dev/null 2>&1
    local p v
    for p in "$project" "$secure_project"; do
      for v in $(podman volume ls -q --filter "label=io.podman.compose.project=$p" 2>/dev/null); do
        podman volume rm -f "$v" >/dev/null 2>&1
      done
    done
    podman image exists "$tag" && podman rmi -f "$tag" >/dev/null 2>&1
    if ((pause_image_existed == 0)); then
      podman images -q --filter reference=localhost/podman-pause | xargs -r podman rmi -f >/dev/null 2>&1
    fi
    if [[ ${FRAMEGRAPH_CONTAINER_TEST_PRUNE:-0} == 1 ]]; then podman image prune -f >/dev/null 2>&1; fi
  fi
  rm -rf "$work"
  log "done, exit $rc, total $((SECONDS - start)) s"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# One container test at a time on a machine: the DDS domains and the layer cache are shared.
exec 9>/tmp/framegraph-container-test.lock
flock -w 600 9 || fail "another container test holds /tmp/framegraph-container-test.lock"

[[ -x $cli ]] || fail "host CLI $cli not found (build the project first)"

# 1. What is missing.
if [[ $(id -u) -eq 0 ]]; then
  ./deploy/scripts/setup-containers.sh || fail "setup-containers.sh failed"
elif ! command -v podman >/dev/null 2>&1; then
  skip "podman is not installed and this user cannot install it"
fi
for tool in podman podman-compose mmdebstrap; do
  command -v "$tool" >/dev/null 2>&1 || fail "$tool missing after setup"
done
podman info >/dev/null 2>&1 || skip "podman cannot run here: $(podman info 2>&1 | tail -1)"
podman image exists localhost/podman-pause:"$(podman version --format '{{.Client.Version}}')"-0 || pause_image_existed=0
log "1. tools present"

# 2. Base image.
./deploy/scripts/make-base-image.sh || fail "make-base-image.sh failed"
log "2. base image localhost/bookworm-base present"

# 3. The image (its build stage compiles framegraph and runs ctest -L unit).
# The build stage's DDS unit tests claim their domain ids from the host's lock directory
# (tests/testing/test_domain.sh), mounted in, so they never share a domain with a suite running
# on the host beside them (the build's RUN steps use the host's network).
t=$SECONDS
mkdir -p /tmp/framegraph-test-domains
podman build --layers --jobs 2 -v /tmp/framegraph-test-domains:/tmp/framegraph-test-domains \
  -f deploy/Containerfile -t "$tag" --build-arg JOBS=2 . >"$work/build.log" 2>&1 || {
  tail -60 "$work/build.log"
  fail "podman build failed"
}
size=$(podman image inspect --format '{{.Size}}' "$tag")
log "3. built $tag in $((SECONDS - t)) s, $((size / 1000000)) MB"
grep -E '^[0-9]+% tests passed|tests failed' "$work/build.log" | sed 's/^/    unit tests in the image: /' || true

# 4. The compose stack: the checker's exit code is the verdict.
t=$SECONDS
compose=(podman-compose -p "$project" -f deploy/compose.yaml)
compose_http=127.0.0.1:$(free_port)
export FRAMEGRAPH_HTTP=$compose_http
FRAMEGRAPH_HTTP_2=127.0.0.1:$(free_port)
export FRAMEGRAPH_HTTP_2
FRAMEGRAPH_IMAGE=$tag FRAMEGRAPH_DOMAIN=$compose_domain "${compose[@]}" up -d --no-build >"$work/compose.log" 2>&1 || {
  cat "$work/compose.log"
  fail "podman-compose up failed"
}
checker=${project}_checker_1
server=${project}_framegraphd_1
rc=$(timeout 120 podman wait "$checker") || rc=timeout
podman logs "$checker" 2>&1 | sed 's/^/    checker: /'
if [[ $rc != 0 ]]; then
  podman logs "$server" 2>&1 | tail -30 | sed 's/^/    framegraphd: /'
  podman logs "${project}_demo_1" 2>&1 | tail -10 | sed 's/^/    demo: /'
  fail "compose checker exit code $rc"
fi
log "4. compose stack: checker exit 0 in $((SECONDS - t)) s"
# framegraphd's HTTP endpoint from the image (FRAMEGRAPH_HTTP -> --http): probes, metrics with the
# demo's traffic, and the status page's drawing (the image's graphviz).
[[ $(http_get "http://$compose_http/readyz" "$work/readyz") == 200 ]] || { cat "$work/readyz"; fail "compose: /readyz"; }
[[ $(http_get "http://$compose_http/healthz" "$work/healthz") == 200 ]] || { cat "$work/healthz"; fail "compose: /healthz"; }
[[ $(http_get "http://$compose_http/metrics" "$work/metrics") == 200 ]] || fail "compose: /metrics"
grep -q "^framegraph_server_info{.*domain=\"$compose_domain\"" "$work/metrics" || fail "compose: /metrics has no server_info of domain $compose_domain"
awk '/^framegraph_transforms_ingested_total / { exit !($2 > 0) }' "$work/metrics" || fail "compose: no transforms ingested in /metrics"
if command -v promtool >/dev/null; then promtool check metrics <"$work/metrics" || fail "compose: promtool rejects /metrics"; fi
[[ $(http_get "http://$compose_http/graph.svg" "$work/graph.svg") == 200 ]] || { cat "$work/graph.svg"; fail "compose: /graph.svg"; }
grep -q '<title>base_link</title>' "$work/graph.svg" || fail "compose: the drawing lacks base_link"
log "4. compose stack: /readyz, /healthz, /metrics (promtool), /graph.svg answer on $compose_http"

# Shared memory between containers on one host: a client container given the stack's /dev/shm
# volume, read-only, is answered from the first replica's segment (`--via shm` never falls back to
# DDS, so its answer proves the read); the host, which has not got the volume, finds no segment
# (`--via shm` fails) and its default `--via auto` is answered over DDS without being told.
shm_volume=$(podman volume ls --filter "label=io.podman.compose.project=$project" --format '{{.Name}}' | grep -m1 'shm$') ||
  fail "compose: no shm volume of project $project"
podman run --rm --network host -v "$shm_volume:/dev/shm:ro" \
  -v "$repo/deploy/cyclonedds/loopback.xml:/etc/framegraph/cyclonedds.xml:ro" -e CYCLONEDDS_URI=file:///etc/framegraph/cyclonedds.xml \
  "$tag" framegraph lookup --via shm --domain "$compose_domain" --timeout 5 map dock >"$work/shm-dock.txt" 2>&1 &&
  grep -Eq 'translation \[m\] +x 3\.000000  y -1\.500000  z 0\.000000' "$work/shm-dock.txt" || {
  cat "$work/shm-dock.txt"
  fail "compose: a client container with the shm volume was not answered map->dock from the segment"
}
"$cli" lookup --via shm --domain "$compose_domain" --timeout 2 map dock >"$work/host-shm.txt" 2>&1 && {
  cat "$work/host-shm.txt"
  fail "compose: the host read a segment outside its /dev/shm"
}
"$cli" lookup --via auto --domain "$compose_domain" --timeout 5 map dock >"$work/host-auto.txt" 2>&1 &&
  grep -Eq 'translation \[m\] +x 3\.000000  y -1\.500000  z 0\.000000' "$work/host-auto.txt" || {
  cat "$work/host-auto.txt"
  fail "compose: the host's --via auto lookup was not answered over DDS"
}
log "4. compose stack: a client container reads the segment (--via shm); the host has none ($(head -c 120 "$work/host-shm.txt" | tr '\n' ' ')) and is answered over DDS"

# Two replicas: kill -9 of the second while a host client looks up back to back; every lookup
# must be answered (the client moves to the first replica). The first stays for the SIGTERM check.
[[ $(http_get "http://$FRAMEGRAPH_HTTP_2/readyz" "$work/readyz2") == 200 ]] || { cat "$work/readyz2"; fail "compose: replica 2 /readyz"; }
"$cli" lookup --domain "$compose_domain" --timeout 2 --watch --rate 20 --duration 4 map base_link >"$work/failover.txt" 2>&1 &
watch_pid=$!
sleep 1.5
podman kill -s KILL "${project}_framegraphd-2_1" >/dev/null || fail "cannot kill replica 2"
wait "$watch_pid" || { tail -5 "$work/failover.txt"; fail "compose: the watching lookup exited non-zero"; }
answered=$(grep -c '^pose of' "$work/failover.txt" || true)
failed=$(grep -c 'lookup failed' "$work/failover.txt" || true)
[[ $failed == 0 && $answered -ge 40 ]] || { grep -m3 'lookup failed' "$work/failover.txt"; fail "compose: $failed failed lookups, $answered answered across the kill of replica 2"; }
log "4. compose stack: kill -9 of replica 2: $answered lookups answered, none failed"

# SIGTERM: podman stop sends the image's STOPSIGNAL (SIGTERM) to catatonit, which forwards it;
# framegraphd must exit 0 well before the 10 s kill timeout.
t_ns=$(date +%s%N)
podman stop -t 10 "$server" >/dev/null
stop_ms=$((($(date +%s%N) - t_ns) / 1000000))
exit_code=$(podman inspect --format '{{.State.ExitCode}}' "$server")
podman logs "$server" >"$work/server.log" 2>&1
tail -3 "$work/server.log" | sed 's/^/    framegraphd: /'
[[ $exit_code == 0 ]] || fail "framegraphd exit code $exit_code after SIGTERM"
((stop_ms < 5000)) || fail "framegraphd took $stop_ms ms to stop on SIGTERM"
grep -q 'signal 15: shutting down' "$work/server.log" || fail "framegraphd did not log its SIGTERM shutdown"
log "4. SIGTERM: framegraphd exited 0 in $stop_ms ms"
FRAMEGRAPH_IMAGE=$tag FRAMEGRAPH_DOMAIN=$compose_domain "${compose[@]}" down -v -t 5 >>"$work/compose.log" 2>&1 ||
  fail "podman-compose down failed"

# 4b. The stack with DDS Security: each container mounts its own identity's directory (the image's
# user, uid 10001, owns it: make-pki.sh --owner). Same domain as step 4, whose stack is down.
t=$SECONDS
./deploy/security/make-pki.sh "$work/pki" --days 1 --owner 10001:10001 >"$work/make-pki.log" 2>&1 || {
  cat "$work/make-pki.log"
  fail "make-pki.sh failed"
}
secure_compose=(podman-compose -p "$secure_project" -f deploy/compose.yaml -f deploy/compose.security.yaml)
FRAMEGRAPH_IMAGE=$tag FRAMEGRAPH_DOMAIN=$compose_domain FRAMEGRAPH_PKI=$work/pki "${secure_compose[@]}" up -d --no-build \
  >"$work/secure-compose.log" 2>&1 || {
  cat "$work/secure-compose.log"
  fail "podman-compose up (compose.security.yaml) failed"
}
secure_checker=${secure_project}_checker_1
secure_server=${secure_project}_framegraphd_1
rc=$(timeout 120 podman wait "$secure_checker") || rc=timeout
podman logs "$secure_checker" 2>&1 | tail -3 | sed 's/^/    secure checker: /'
podman logs "$secure_server" >"$work/secure-server.log" 2>&1
if [[ $rc != 0 ]]; then
  tail -30 "$work/secure-server.log" | sed 's/^/    framegraphd: /'
  podman logs "${secure_project}_demo_1" 2>&1 | tail -10 | sed 's/^/    demo: /'
  fail "secured compose checker exit code $rc"
fi
grep -q 'DDS Security on: identity CN=server,O=framegraph' "$work/secure-server.log" ||
  fail "the secured framegraphd does not log its identity: $(grep -i security "$work/secure-server.log")"
(unset CYCLONEDDS_URI; "$cli" health --domain "$compose_domain" --timeout 3 >/dev/null 2>&1) &&
  fail "the secured stack answered a host client without security"
CYCLONEDDS_URI=file://$work/pki/client/cyclonedds.xml "$cli" lookup --domain "$compose_domain" --timeout 10 map dock \
  >"$work/secure-dock.txt" 2>&1 && grep -Eq 'translation \[m\] +x 3\.000000  y -1\.500000' "$work/secure-dock.txt" || {
  cat "$work/secure-dock.txt"
  fail "the host CLI with the client identity did not get map->dock from the secured stack"
}
log "4b. secured compose stack: checker exit 0, identity logged, host client answered with the client identity only, in $((SECONDS - t)) s"
FRAMEGRAPH_IMAGE=$tag FRAMEGRAPH_DOMAIN=$compose_domain FRAMEGRAPH_PKI=$work/pki "${secure_compose[@]}" down -v -t 5 \
  >>"$work/secure-compose.log" 2>&1 || fail "podman-compose down (compose.security.yaml) failed"

# 5. The Pod manifest with podman play kube, queried from the host.
t=$SECONDS
sed -e "s|image: localhost/framegraph:latest|image: $tag|" -e "s|name: framegraph-test$|name: $pod|" \
  deploy/k8s/pod-test.yaml >"$work/pod.yaml"
grep -q "value: \"$pod_domain\"" "$work/pod.yaml" || fail "pod-test.yaml is not on domain $pod_domain"
podman play kube "$work/pod.yaml" >"$work/play.log" 2>&1 || {
  cat "$work/play.log"
  fail "podman play kube failed"
}
# The host side uses the host build's embedded loopback default, like the pod's ConfigMap.
unset CYCLONEDDS_URI
deadline=$((SECONDS + 60))
until "$cli" health --domain "$pod_domain" --timeout 2 >/dev/null 2>&1; do
  ((SECONDS < deadline)) || {
    podman pod logs "$pod" 2>&1 | tail -30
    fail "framegraphd in the pod did not answer on domain $pod_domain"
  }
  sleep 1
done
"$cli" lookup --domain "$pod_domain" --timeout 10 map dock >"$work/dock.txt" 2>&1 || {
  cat "$work/dock.txt"
  fail "framegraph lookup map dock against the pod failed"
}
sed 's/^/    lookup map dock: /' "$work/dock.txt"
grep -Eq 'translation \[m\] +x 3\.000000  y -1\.500000  z 0\.000000' "$work/dock.txt" &&
  grep -Eq 'quaternion \(w x y z\) 0\.707107 0\.000000 0\.000000 0\.707107' "$work/dock.txt" ||
  fail "lookup map dock: want translation (3, -1.5, 0), quaternion (0.707107, 0, 0, 0.707107) from the ConfigMap"
"$cli" lookup --domain "$pod_domain" --timeout 10 base_link laser >"$work/laser.txt" 2>&1 || {
  cat "$work/laser.txt"
  podman pod logs "$pod" 2>&1 | tail -20
  fail "framegraph lookup base_link laser (the pod's demo) failed"
}
sed 's/^/    lookup base_link laser: /' "$work/laser.txt"
grep -Eq 'translation \[m\] +x 0\.200000  y 0\.000000  z 0\.150000' "$work/laser.txt" &&
  grep -Eq 'quaternion \(w x y z\) 1\.000000 0\.000000 0\.000000 0\.000000' "$work/laser.txt" ||
  fail "lookup base_link laser: want translation (0.2, 0, 0.15), identity rotation (the demo's laser mount)"
"$cli" lookup --domain "$pod_domain" --timeout 10 map laser >/dev/null 2>&1 || fail "lookup map laser failed"
log "5. pod: host lookups right in $((SECONDS - t)) s"
# The pod's reader container looks up map->dock with --via shm once a second: through the pod's
# emptyDir at /dev/shm it must be answered from framegraphd's segment.
deadline=$((SECONDS + 30))
until podman logs "$pod-reader" 2>&1 | grep -Eq 'translation \[m\] +x 3\.000000  y -1\.500000  z 0\.000000'; do
  ((SECONDS < deadline)) || {
    podman logs "$pod-reader" 2>&1 | tail -10
    podman logs "$pod-framegraphd" 2>&1 | grep -i 'shared\|shm\|segment' | tail -5
    fail "the pod's reader container was not answered map->dock from the shared-memory segment"
  }
  sleep 1
done
log "5. pod: the reader container is answered from framegraphd's segment (the pod's shared /dev/shm)"
podman pod stop -t 10 "$pod" >/dev/null
server_exit=$(podman inspect --format '{{.State.ExitCode}}' "$pod-framegraphd")
[[ $server_exit == 0 ]] || fail "framegraphd in the pod exited $server_exit on stop"
podman play kube --down "$work/pod.yaml" >/dev/null 2>&1 || fail "podman play kube --down failed"
log "5. pod stopped (framegraphd exit 0) and removed"

# 5b. The Kubernetes Deployment itself (deploy/k8s/configmap.yaml + deployment.yaml) with podman play
# kube: the same manifests with test-only changes (the two for Podman are explained below), so nothing leaves loopback: the ConfigMap's
# Cyclone XML is pod-test.yaml's loopback one, the domain is the test's own and the image is the
# test's. Its probes' command (framegraph health) is run by hand, since Podman 4.3 cannot schedule
# healthchecks without systemd.
t=$SECONDS
deployment_port=$(free_port)
/usr/bin/python3 - "$work/deployment.yaml" "$tag" "$deployment_domain" "$deployment_port" "$work/probes" <<'PY' || fail "cannot derive the test Deployment"
import sys, yaml
out, image, domain, port, probes = sys.argv[1:]
cm = yaml.safe_load(open("deploy/k8s/configmap.yaml"))
loopback = next(yaml.safe_load_all(open("deploy/k8s/pod-test.yaml")))["data"]["cyclonedds.xml"]
cm["data"]["cyclonedds.xml"] = loopback
dep = yaml.safe_load(open("deploy/k8s/deployment.yaml"))
(container,) = dep["spec"]["template"]["spec"]["containers"]
container["image"] = image
env = {e["name"]: e for e in container["env"]}
env["FRAMEGRAPH_DOMAIN"]["value"] = domain
# The manifest agrees with itself: the probes and the scrape annotation name the port the server
# listens on.
listen_port = env["FRAMEGRAPH_HTTP"]["value"].rsplit(":", 1)[1]
notes = dep["spec"]["template"]["metadata"]["annotations"]
assert notes["prometheus.io/scrape"] == "true" and notes["prometheus.io/port"] == listen_port, notes
assert notes["prometheus.io/path"] == "/metrics", notes
paths = []
for kind in ("readinessProbe", "livenessProbe"):
    get = container[kind]["httpGet"]
    assert str(get["port"]) == listen_port, (kind, get, listen_port)
    paths.append(get["path"])
    get["port"] = int(port)  # the test's own port, on loopback only
env["FRAMEGRAPH_HTTP"]["value"] = "127.0.0.1:" + port
# Two changes for Podman, which is one node with no scheduler: one replica (on one node the
# required anti-affinity would keep a second pending, as a single-node cluster does; Podman would
# start both, on one host network), and no `ports` (Podman 4.3 refuses port mappings with host
# networking: "PortMappings can only be used with Bridge or slirp4netns networking"). What they
# drop is checked here instead.
assert dep["spec"]["replicas"] == 2, dep["spec"]["replicas"]
anti = dep["spec"]["template"]["spec"]["affinity"]["podAntiAffinity"]["requiredDuringSchedulingIgnoredDuringExecution"]
assert anti[0]["topologyKey"] == "kubernetes.io/hostname", anti
pdb = yaml.safe_load(open("deploy/k8s/pdb.yaml"))
assert pdb["kind"] == "PodDisruptionBudget" and pdb["spec"]["minAvailable"] == 1, pdb
assert pdb["spec"]["selector"]["matchLabels"] == dep["spec"]["selector"]["matchLabels"], pdb
assert [p["containerPort"] for p in container["ports"]] == [int(listen_port)], container["ports"]
dep["spec"]["replicas"] = 1
del container["ports"]
open(probes, "w").write("\n".join(paths) + "\n")
yaml.safe_dump_all([cm, dep], open(out, "w"))
PY
podman play kube "$work/deployment.yaml" >"$work/play-deployment.log" 2>&1 || {
  cat "$work/play-deployment.log"
  fail "podman play kube deployment.yaml failed"
}
deadline=$((SECONDS + 60))
until "$cli" health --domain "$deployment_domain" --timeout 2 >/dev/null 2>&1; do
  ((SECONDS < deadline)) || {
    podman logs framegraphd-pod-0-framegraphd 2>&1 | tail -20
    fail "the Deployment's framegraphd did not answer on domain $deployment_domain"
  }
  sleep 1
done
"$cli" lookup --domain "$deployment_domain" --timeout 10 map dock >"$work/dep-dock.txt" 2>&1 &&
  grep -Eq 'translation \[m\] +x 3\.000000  y -1\.500000  z 0\.000000' "$work/dep-dock.txt" ||
  fail "the Deployment's framegraphd does not serve its ConfigMap's static map->dock"
# Its shared-memory segment (configmap.yaml's sharedMemory), read from inside its pod, as a sidecar
# would: `--via shm` is answered from the segment or fails.
podman exec framegraphd-pod-0-framegraphd framegraph lookup --via shm --domain "$deployment_domain" --timeout 10 map dock \
  >"$work/dep-shm.txt" 2>&1 && grep -Eq 'translation \[m\] +x 3\.000000  y -1\.500000  z 0\.000000' "$work/dep-shm.txt" || {
  cat "$work/dep-shm.txt"
  podman logs framegraphd-pod-0-framegraphd 2>&1 | grep -i 'shared memory' | tail -3
  fail "the Deployment's pod does not serve map->dock from its shared-memory segment"
}
# The probes as the kubelet would run them (Podman 4.3 cannot schedule them without systemd): an HTTP
# GET of each probe's path and port, from the node, that must answer 200.
while read -r path; do
  code=$(http_get "http://127.0.0.1:$deployment_port$path" "$work/probe")
  [[ $code == 200 ]] || { cat "$work/probe"; fail "the Deployment's probe GET $path answered $code"; }
  log "5b. probe GET $path: 200 $(head -1 "$work/probe")"
done <"$work/probes"
podman pod stop -t 10 framegraphd-pod-0 >/dev/null
server_exit=$(podman inspect --format '{{.State.ExitCode}}' framegraphd-pod-0-framegraphd)
[[ $server_exit == 0 ]] || fail "the Deployment's framegraphd exited $server_exit on stop"
podman play kube --down "$work/deployment.yaml" >/dev/null 2>&1 || fail "podman play kube --down deployment failed"
log "5b. Deployment (read-only root, non-root, ConfigMap): httpGet probes 200, lookup right, stop exit 0 in $((SECONDS - t)) s"
log "PASS"
