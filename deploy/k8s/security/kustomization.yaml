# framegraphd on Kubernetes with DDS Security (docs/security.md): deploy/k8s/ plus the patch below.
# The PKI comes from two Secrets made from deploy/security/make-pki.sh's output, never from this
# repository:
#   deploy/security/make-pki.sh pki --interface '${FRAMEGRAPH_DDS_INTERFACE}'   # the node's LAN, as configmap.yaml
#   deploy/security/k8s-secret.sh pki server | kubectl apply -f -   # Secret framegraph-pki-server
#   deploy/security/k8s-secret.sh pki client | kubectl apply -f -   # Secret framegraph-pki-client (the probes)
#   kubectl apply -k deploy/k8s/security
# Rotation: re-run make-pki.sh (it keeps what is still valid), re-apply the Secrets, then
# `kubectl rollout restart deployment/framegraphd`: Cyclone reads the files when framegraphd starts.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - ../configmap.yaml
  - ../deployment.yaml
patches:
  - path: deployment-pki.yaml
