# framegraphd on Kubernetes. A Deployment of two replicas (docs/reliability.md):
# - the service's state is in memory and rebuilt from its publishers (static transforms are
#   TRANSIENT_LOCAL and republished by their writers, config statics are loaded at start, service
#   sets and pose streams are replicated between the replicas), so it needs no stable storage or
#   identity, which is what a StatefulSet would add;
# - each request is addressed to one replica (partition framegraph.server.<GUID prefix>), so two
#   replicas on one domain never answer twice; a client moves to the other within ~100 ms when
#   one dies;
# - hostNetwork: two replicas on one node would both listen on port 9464, so the anti-affinity
#   below puts them on different nodes, and a rolling update replaces one pod at a time without
#   a surge (maxSurge 0). pdb.yaml keeps one running through voluntary disruptions (drains).
# DDS discovery: hostNetwork, so Cyclone uses the node's interface and multicast on the node's LAN
# (robots, other hosts). Multicast across pod networks is usually unavailable; docs/deploy.md
# explains the unicast peer-list alternative for pod networking.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: framegraphd
  labels: {app.kubernetes.io/name: framegraph, app.kubernetes.io/component: server}
spec:
  replicas: 2
  strategy:
    type: RollingUpdate
    rollingUpdate: {maxSurge: 0, maxUnavailable: 1}
  selector:
    matchLabels: {app.kubernetes.io/name: framegraph, app.kubernetes.io/component: server}
  template:
    metadata:
      labels: {app.kubernetes.io/name: framegraph, app.kubernetes.io/component: server}
      # Prometheus' kubernetes_sd pod role keeps pods annotated like this (the usual relabelling
      # rules of the community charts); /metrics is framegraphd's HTTP endpoint (docs/operations.md).
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
        prometheus.io/path: /metrics
    spec:
      affinity:
        podAntiAffinity:
          requiredDuringSchedulingIgnoredDuringExecution:
            - labelSelector:
                matchLabels: {app.kubernetes.io/name: framegraph, app.kubernetes.io/component: server}
              topologyKey: kubernetes.io/hostname
      hostNetwork: true
      dnsPolicy: ClusterFirstWithHostNet
      # framegraphd stops cleanly on SIGTERM within a second; leave room for a slow node.
      terminationGracePeriodSeconds: 15
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
      containers:
        - name: framegraphd
          image: localhost/framegraph:latest   # push to your registry and name it here
          imagePullPolicy: IfNotPresent
          env:
            - {name: FRAMEGRAPH_DOMAIN, value: "0"}
            - {name: FRAMEGRAPH_CONFIG, value: /etc/framegraph/conf/config.json}
            - {name: CYCLONEDDS_URI, value: file:///etc/framegraph/conf/cyclonedds.xml}
            - {name: FRAMEGRAPH_DDS_INTERFACE, value: eth0}   # the node's LAN interface
            # The HTTP endpoint (metrics, probes, status page) on every interface of the node
            # (hostNetwork): the kubelet probes and Prometheus scrapes the pod's IP, the node's.
            # Restrict who may reach port 9464 with the node's firewall or a NetworkPolicy.
            - {name: FRAMEGRAPH_HTTP, value: "0.0.0.0:9464"}
          ports:
            - {name: http, containerPort: 9464, protocol: TCP}
          resources:
            # One request-handling thread, a listener thread and Cyclone's threads; the graph
            # itself is small (frames x cache_time x rate samples of 64 bytes).
            requests: {cpu: 250m, memory: 64Mi}
            limits: {cpu: "2", memory: 512Mi}
          # /readyz: 200 once the config's statics are in and the DDS reply channel and ingest
          # run; /healthz: 200 while framegraphd's own threads (scheduler, reply channel) run.
          # Both answer from framegraphd itself: no second DDS participant per probe, as the
          # former `framegraph health` exec probe needed (`framegraph health` still checks the
          # DDS request path end to end, by hand or from a client host).
          readinessProbe:
            httpGet: {path: /readyz, port: 9464}
            initialDelaySeconds: 1
            periodSeconds: 10
            timeoutSeconds: 2
            failureThreshold: 3
          livenessProbe:
            httpGet: {path: /healthz, port: 9464}
            initialDelaySeconds: 10
            periodSeconds: 20
            timeoutSeconds: 3
            failureThreshold: 3
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          # The whole ConfigMap as a directory (no subPath: podman play kube mounts subPath
          # ConfigMap files empty, and subPath mounts never see ConfigMap updates).
          volumeMounts:
            - {name: config, mountPath: /etc/framegraph/conf, readOnly: true}
            - {name: tmp, mountPath: /tmp}
        # Client containers added to this pod (sidecars) read the graph from framegraphd's
        # shared-memory segment (docs/shared-memory.md, configmap.yaml's sharedMemory): the
        # containers of a pod share its IPC namespace and its /dev/shm, where the segment lives
        # (512 frames x 1024 samples x 80 B, about 42 MB, reserved when framegraphd starts; the
        # runtime's /dev/shm is 64 MB by default). For a bigger segment, mount an emptyDir of
        # medium Memory with a sizeLimit at /dev/shm in every container of the pod. Clients in
        # other pods, or on other nodes, find no segment and use DDS by themselves.
      volumes:
        - name: config
          configMap: {name: framegraph-config}
        - name: tmp
          emptyDir: {medium: Memory, sizeLimit: 16Mi}
