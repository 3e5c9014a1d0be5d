# Strategic-merge patch of deploy/k8s/deployment.yaml (kustomization.yaml beside it): framegraphd
# runs as the `server` identity of Secret framegraph-pki-server, mounted at /etc/framegraph/pki,
# whose cyclonedds.xml replaces the ConfigMap's; FRAMEGRAPH_PKI_DIR tells that XML where its files
# are. The probes' `framegraph health` needs an identity that may send requests, which `server`
# may not: they use the `client` identity of Secret framegraph-pki-client at /etc/framegraph/probe.
# fsGroup and mode 0440 let the non-root user read the keys.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: framegraphd
spec:
  template:
    spec:
      securityContext:
        fsGroup: 10001
      containers:
        - name: framegraphd
          env:
            - {name: CYCLONEDDS_URI, value: file:///etc/framegraph/pki/cyclonedds.xml}
            - {name: FRAMEGRAPH_PKI_DIR, value: /etc/framegraph/pki}
          readinessProbe:
            exec:
              command:
                - sh
                - -c
                - >-
                  CYCLONEDDS_URI=file:///etc/framegraph/probe/cyclonedds.xml FRAMEGRAPH_PKI_DIR=/etc/framegraph/probe
                  framegraph health --domain "$FRAMEGRAPH_DOMAIN" --timeout 2
          livenessProbe:
            exec:
              command:
                - sh
                - -c
                - >-
                  CYCLONEDDS_URI=file:///etc/framegraph/probe/cyclonedds.xml FRAMEGRAPH_PKI_DIR=/etc/framegraph/probe
                  framegraph health --domain "$FRAMEGRAPH_DOMAIN" --timeout 3
          volumeMounts:
            - {name: pki, mountPath: /etc/framegraph/pki, readOnly: true}
            - {name: probe-pki, mountPath: /etc/framegraph/probe, readOnly: true}
      volumes:
        - name: pki
          secret: {secretName: framegraph-pki-server, defaultMode: 0440}
        - name: probe-pki
          secret: {secretName: framegraph-pki-client, defaultMode: 0440}
