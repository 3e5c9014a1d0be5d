#!/usr/bin/env bash
# k8s-secret.sh OUT ROLE [--name NAME] [--namespace NS]: prints a Kubernetes Secret manifest holding
# one identity's directory OUT/ROLE/ of deploy/security/make-pki.sh (its certificate and key, its
# signed permissions, the CA certificates, the signed governance and its cyclonedds.xml), named
# framegraph-pki-ROLE unless --name. Pipe it to `kubectl apply -f -`; do not commit it: it holds a
# private key. The same as
#   kubectl create secret generic framegraph-pki-ROLE --from-file=OUT/ROLE/ --dry-run=client -o yaml
# for machines without kubectl. Mount it as a directory and set FRAMEGRAPH_PKI_DIR to the mount
# path (deploy/k8s/security/deployment-pki.yaml).
set -euo pipefail
die() { echo "k8s-secret.sh: $*" >&2; exit 2; }
(($# >= 2)) || die "usage: k8s-secret.sh OUT ROLE [--name NAME] [--namespace NS]"
out=$1 role=$2
shift 2
name=framegraph-pki-$role
namespace=""
while (($#)); do
  case "$1" in
    --name) name=${2:?}; shift 2 ;;
    --namespace) namespace=${2:?}; shift 2 ;;
    *) die "unknown argument '$1'" ;;
  esac
done
[[ $name =~ ^[a-z0-9]([-a-z0-9.]{0,251}[a-z0-9])?$ ]] || die "--name '$name' is not a Kubernetes object name"
dir=$out/$role
files=(cyclonedds.xml identity.pem identity_key.pem identity_ca.pem permissions_ca.pem governance.p7s permissions.p7s)
for f in "${files[@]}"; do [[ -r $dir/$f ]] || die "$dir/$f missing or unreadable (make it with make-pki.sh)"; done
echo "apiVersion: v1"
echo "kind: Secret"
echo "metadata:"
echo "  name: $name"
[[ -z $namespace ]] || echo "  namespace: $namespace"
echo "  labels: {app.kubernetes.io/name: framegraph, framegraph/identity: $role}"
echo "type: Opaque"
echo "data:"
for f in "${files[@]}"; do
  printf '  %s: %s\n' "$f" "$(base64 -w0 "$dir/$f")"
done
