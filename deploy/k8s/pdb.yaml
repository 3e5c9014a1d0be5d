# Keeps at least one framegraphd replica (deployment.yaml) running through voluntary disruptions
# (node drains, cluster upgrades): the clients' failover needs a survivor to move to.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: framegraphd
  labels: {app.kubernetes.io/name: framegraph, app.kubernetes.io/component: server}
spec:
  minAvailable: 1
  selector:
    matchLabels: {app.kubernetes.io/name: framegraph, app.kubernetes.io/component: server}
