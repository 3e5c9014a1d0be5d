# framegraphd on Kubernetes. A Deployment with exactly one replica and the Recreate strategy:
# - the service's state is in memory and rebuilt from its publishers (static transforms are
#   TRANSIENT_LOCAL and republished by their writers, config statics are loaded at start), so it
#   needs no stable storage or identity, which is what a StatefulSet would add;
# - two framegraphd on one DDS domain would both answer every request, so a rolling update (old
#   and new pod at once) is avoided: Recreate stops the old pod first.
# DDS discovery: hostNetwork, so Cyclone uses the node's interface and multicast on the node's LAN
# (robots, other hosts). Multicast across pod networks is usually unavailable; docs/deploy.md
# explains the unicast peer-list alternative for pod networking.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: framegraphd
  labels: {app.kubernetes.io/name: framegraph, app.kubernetes.io/component: server}
spec:
  replicas: 1
  strategy: {type: Recreate}
  selector:
    matchLabels: {app.kubernetes.io/name: framegraph, app.kubernetes.io/component: server}
  template:
    metadata:
      labels: {app.kubernetes.io/name: framegraph, app.kubernetes.io/component: server}
    spec:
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
          resources:
            # One request-handling thread, a listener thread and Cyclone's threads; the graph
            # itself is small (frames x cache_time x rate samples of 64 bytes).
            requests: {cpu: 250m, memory: 64Mi}
            limits: {cpu: "2", memory: 512Mi}
          # `framegraph health` exits 0 only when framegraphd answers a request within --timeout.
          # It joins the same domain with the same Cyclone config (the container's environment).
          readinessProbe:
            exec:
              command: [sh, -c, 'framegraph health --domain "$FRAMEGRAPH_DOMAIN" --timeout 2']
            initialDelaySeconds: 1
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 3
          livenessProbe:
            exec:
              command: [sh, -c, 'framegraph health --domain "$FRAMEGRAPH_DOMAIN" --timeout 3']
            initialDelaySeconds: 10
            periodSeconds: 20
            timeoutSeconds: 6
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
      volumes:
        - name: config
          configMap: {name: framegraph-config}
        - name: tmp
          emptyDir: {medium: Memory, sizeLimit: 16Mi}
