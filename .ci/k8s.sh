#!/usr/bin/env bash
# deploy/k8s/*.yaml against the Kubernetes API schemas, offline, with PyPI's
# kubernetes-validate (it ships the schemas of each Kubernetes release). Installs it
# with pip if missing. --strict also refuses fields the schema does not know.
# (The shard arithmetic of the manifests is tests/deploy.rs.) Fails loudly if the
# validator cannot be had: it never passes without having validated.
set -euo pipefail
cd "$(dirname "$0")/.."
# The oldest release the manifests target: backoffLimitPerIndex needs 1.29.
K8S_VERSION=${K8S_VERSION:-1.29.0}

loud() {
    echo "################################################################" >&2
    echo "# k8s.sh: FAILED: $*" >&2
    echo "# deploy/k8s/*.yaml were NOT validated against the schemas." >&2
    echo "################################################################" >&2
    exit 1
}

if ! command -v kubernetes-validate >/dev/null; then
    echo "k8s.sh: installing kubernetes-validate with pip"
    python3 -m pip install --quiet kubernetes-validate >/dev/null 2>&1 \
        || loud "cannot install kubernetes-validate with pip (is PyPI reachable?)"
fi
command -v kubernetes-validate >/dev/null || loud "kubernetes-validate is still missing after pip install"
kubernetes-validate --version >/dev/null || loud "kubernetes-validate does not run"
out=$(kubernetes-validate --kubernetes-version "$K8S_VERSION" --strict deploy/k8s/*.yaml 2>&1) || {
    echo "$out" >&2
    loud "deploy/k8s/*.yaml do not validate against Kubernetes $K8S_VERSION"
}
echo "$out"
n=$(grep -c "passed for resource" <<<"$out" || true)
[ "$n" -ge 4 ] || loud "only $n resources validated (expected the PVC, the ConfigMap and the two Jobs)"
echo "k8s.sh: ok: $n resources valid for Kubernetes $K8S_VERSION"
