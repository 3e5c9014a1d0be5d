# A Pod that `podman play kube` runs on this machine, as the container test does
# (tests/container/run.sh): framegraphd with its config from a ConfigMap and the demo publisher
# beside it, on the host network with the loopback Cyclone config, DDS domain 161 (the test's own),
# and a reader that looks up from framegraphd's shared-memory segment (docs/shared-memory.md): the
# containers of a pod share its IPC namespace and its /dev/shm, where the segment lives.
#   export CONTAINERS_CONF=$PWD/deploy/podman/containers.conf
#   podman play kube deploy/k8s/pod-test.yaml
#   build/bin/framegraph lookup --domain 161 map dock
#   podman play kube --down deploy/k8s/pod-test.yaml
# The image must exist locally (imagePullPolicy: Never; no registry is reachable here).
apiVersion: v1
kind: ConfigMap
metadata:
  name: framegraph-test-config
data:
  config.json: |
    {
      "logLevel": "INFO",
      "sharedMemory": {"enabled": true, "maxFrames": 64, "history": 256},
      "staticTransforms": [
        {"parent": "map", "child": "dock",
         "translation": {"x": 3.0, "y": -1.5, "z": 0.0},
         "rotation": {"w": 0.7071067811865476, "x": 0.0, "y": 0.0, "z": 0.7071067811865476}}
      ]
    }
  cyclonedds.xml: |
    <CycloneDDS xmlns="https://cdds.io/config">
      <Domain id="any">
        <General>
          <Interfaces><NetworkInterface name="lo"/></Interfaces>
          <AllowMulticast>false</AllowMulticast>
        </General>
        <Discovery>
          <ParticipantIndex>auto</ParticipantIndex>
          <MaxAutoParticipantIndex>160</MaxAutoParticipantIndex>
          <Peers><Peer address="127.0.0.1"/></Peers>
        </Discovery>
      </Domain>
    </CycloneDDS>
---
apiVersion: v1
kind: Pod
metadata:
  name: framegraph-test
  labels: {app.kubernetes.io/name: framegraph}
spec:
  hostNetwork: true
  restartPolicy: Never
  terminationGracePeriodSeconds: 10
  securityContext: {runAsNonRoot: true, runAsUser: 10001, runAsGroup: 10001}
  containers:
    - name: framegraphd
      image: localhost/framegraph:latest
      imagePullPolicy: Never
      env:
        - {name: FRAMEGRAPH_DOMAIN, value: "161"}
        - {name: CYCLONEDDS_URI, value: file:///etc/framegraph/dds/cyclonedds.xml}
        - {name: FRAMEGRAPH_CONFIG, value: /etc/framegraph/dds/config.json}
      resources:
        requests: {cpu: 100m, memory: 32Mi}
        limits: {cpu: "1", memory: 256Mi}
      volumeMounts:
        - {name: config, mountPath: /etc/framegraph/dds, readOnly: true}
    - name: demo
      image: localhost/framegraph:latest
      imagePullPolicy: Never
      args: [framegraph, demo, --domain, "161", --cyclone-config, /etc/framegraph/dds/cyclonedds.xml]
      resources:
        requests: {cpu: 50m, memory: 16Mi}
        limits: {cpu: 500m, memory: 128Mi}
      volumeMounts:
        - {name: config, mountPath: /etc/framegraph/dds, readOnly: true}
    # A client container of the pod: `--via shm` answers from the segment or fails (never DDS).
    # Its first answer is polled from the segment for up to 60 s while framegraphd starts; the
    # test reads its log.
    - name: reader
      image: localhost/framegraph:latest
      imagePullPolicy: Never
      env:
        - {name: CYCLONEDDS_URI, value: file:///etc/framegraph/dds/cyclonedds.xml}
      args: [framegraph, lookup, --via, shm, --domain, "161", --timeout, "60", --watch, --rate, "1", --duration, "120", map, dock]
      resources:
        requests: {cpu: 10m, memory: 16Mi}
        limits: {cpu: 200m, memory: 64Mi}
      volumeMounts:
        - {name: config, mountPath: /etc/framegraph/dds, readOnly: true}
  volumes:
    - name: config
      configMap: {name: framegraph-test-config}
