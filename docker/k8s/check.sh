#!/usr/bin/env bash
# Offline checks of the Kubernetes manifests (no cluster): they parse, hold a Deployment with
# probes, Services, an HPA, a PDB, and agree with the image, user, ports, health endpoints and
# configuration of docker/ and the README, and render with `kubectl kustomize` where kubectl
# is installed (check.py). Ends with `k8s checks: N passed, M failed`.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

# A Python 3.11+ (tomllib) with PyYAML: the one on PATH, Debian's, or Debian's after
# installing python3-yaml.
py=
for candidate in python3 /usr/bin/python3; do
    if "$candidate" -c 'import sys, yaml, tomllib' >/dev/null 2>&1; then py=$candidate; break; fi
done
if [[ -z "$py" ]]; then
    echo "== installing python3-yaml (apt)"
    DEBIAN_FRONTEND=noninteractive timeout 300 apt-get update -qq
    DEBIAN_FRONTEND=noninteractive timeout 300 apt-get install -y -qq --no-install-recommends python3-yaml >/dev/null
    py=/usr/bin/python3
fi

exec "$py" "$here/check.py"
