#!/usr/bin/env bash
# Makes the TLS files and an access token for the compose stack (docker/compose.yaml) and its
# test (docker/test.sh), with openssl and `hexaslide token`; nothing is fetched.
#
#   docker/make-secrets.sh [HEXASLIDE_BINARY]      (default: target/docker/planner/hexaslide,
#                                                   else `hexaslide` on PATH)
#
# Writes, under docker/secrets/ (ignored by git; override with HEXASLIDE_SECRETS_DIR):
#   server/ca.pem          the test CA (also what the balancer trusts for the replicas)
#   server/server.pem,.key the replicas' certificate (names planner, lb, localhost, 127.0.0.1)
#   server/lb.pem          the same certificate and key in one file, for HAProxy's TLS ports
#   server/tokens.toml     the token file: one token "itest" (robots, compute, metrics)
#   client/ca.pem          the CA, for clients
#   client/itest.token     the token's secret (only here; the token file holds its SHA-256)
# server/ is mounted read-only into the replicas and the balancer at /run/secrets/hexaslide.
# The files are readable by all (the containers run as other users): these are test secrets.
# In production, make them with your own CA, owned by the service's user, mode 0400.
# An existing set is kept (delete the directory to make a new one).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
dir=${HEXASLIDE_SECRETS_DIR:-$root/docker/secrets}
bin=${1:-$root/target/docker/planner/hexaslide}
[[ -x "$bin" ]] || bin=$(command -v hexaslide || true)
[[ -n "$bin" ]] || { echo "error: no hexaslide binary (build it first: docker/build-images.sh)" >&2; exit 1; }
if [[ -s "$dir/server/tokens.toml" && -s "$dir/client/itest.token" && -s "$dir/server/lb.pem" ]]; then
    echo "== secrets: kept $dir"
    exit 0
fi
command -v openssl >/dev/null || {
    DEBIAN_FRONTEND=noninteractive timeout 300 apt-get update -qq
    DEBIAN_FRONTEND=noninteractive timeout 300 apt-get install -y -qq --no-install-recommends openssl >/dev/null
}
rm -rf "$dir"
mkdir -p "$dir/server" "$dir/client"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -days 30 \
    -subj "/CN=hexaslide test CA" -keyout "$tmp/ca.key" -out "$dir/server/ca.pem" 2>/dev/null
openssl req -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes \
    -subj "/CN=planner" -keyout "$dir/server/server.key" -out "$tmp/server.csr" 2>/dev/null
printf '%s\n' "subjectAltName = DNS:planner, DNS:lb, DNS:localhost, IP:127.0.0.1" \
    "extendedKeyUsage = serverAuth" "basicConstraints = CA:FALSE" >"$tmp/ext.cnf"
openssl x509 -req -in "$tmp/server.csr" -CA "$dir/server/ca.pem" -CAkey "$tmp/ca.key" -CAcreateserial \
    -days 30 -extfile "$tmp/ext.cnf" -out "$dir/server/server.pem" 2>/dev/null
cat "$dir/server/server.pem" "$dir/server/server.key" >"$dir/server/lb.pem"
cp "$dir/server/ca.pem" "$dir/client/ca.pem"
"$bin" token --name itest --scope robots,compute,metrics >"$dir/server/tokens.toml" 2>"$tmp/secret"
sed -n 's/^secret: //p' "$tmp/secret" >"$dir/client/itest.token"
[[ -s "$dir/client/itest.token" ]] || { echo "error: hexaslide token printed no secret" >&2; exit 1; }
chmod 0755 "$dir" "$dir/server" "$dir/client"
chmod 0644 "$dir"/server/* "$dir"/client/*
echo "== secrets: made $dir (CA, server certificate, token \"itest\")"
