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
# Every key, token file and secret is created mode 0600 (umask 077; the certificates and the CA
# are public, 0644), in directories of mode 0711. Run as root, the server/ files and the
# client's token are given to the containers' user, HEXASLIDE_UID:HEXASLIDE_GID (default 65532:65532, as in compose.yaml);
# otherwise they stay yours, and compose must run the containers as you
# (HEXASLIDE_UID=$(id -u) HEXASLIDE_GID=$(id -g)). In production, use your own CA.
# An existing set is kept (delete the directory to make a new one); its modes are set again.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
dir=${HEXASLIDE_SECRETS_DIR:-$root/docker/secrets}
bin=${1:-$root/target/docker/planner/hexaslide}
[[ -x "$bin" ]] || bin=$(command -v hexaslide || true)
[[ -n "$bin" ]] || { echo "error: no hexaslide binary (build it first: docker/build-images.sh)" >&2; exit 1; }
uid=${HEXASLIDE_UID:-65532}
gid=${HEXASLIDE_GID:-65532}
# protect: the modes (and, as root, the owner) of a set.
protect() {
    chmod 0711 "$dir" "$dir/server" "$dir/client"
    chmod 0600 "$dir/server/server.key" "$dir/server/lb.pem" "$dir/server/tokens.toml" "$dir/client/itest.token"
    chmod 0644 "$dir/server/ca.pem" "$dir/server/server.pem" "$dir/client/ca.pem"
    if [[ $(id -u) == 0 ]]; then
        # The client's token too: the compose itest container (the same user) reads it.
        chown "$uid:$gid" "$dir"/server/* "$dir/client/itest.token"
    elif [[ "$uid" != "$(id -u)" ]]; then
        echo "note: not root, so the files stay owned by uid $(id -u): run compose with HEXASLIDE_UID=$(id -u) HEXASLIDE_GID=$(id -g)" >&2
    fi
}
if [[ -s "$dir/server/tokens.toml" && -s "$dir/client/itest.token" && -s "$dir/server/lb.pem" ]]; then
    protect
    echo "== secrets: kept $dir"
    exit 0
fi
umask 077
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
protect
echo "== secrets: made $dir (CA, server certificate, token \"itest\")"
