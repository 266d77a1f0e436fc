#!/usr/bin/env bash
# Builds the images of docker/compose.yaml without any registry (nothing is pulled):
#
#   hexaslide/planner:dev  FROM scratch + the statically linked release `hexaslide` (docker/Dockerfile)
#   hexaslide/itest:dev    FROM scratch + the static client examples itest, evaluate, load
#   hexaslide/lb:dev       Debian bookworm with haproxy and curl: an mmdebstrap root filesystem
#                          made on this machine from Debian's archive, `docker import`ed
#
# and the test secrets of the stack (docker/make-secrets.sh: a CA, the replicas' certificate,
# a token), unless they exist.
#
# Usage: docker/build-images.sh            (from anywhere; needs cargo, docker, root for apt)
#
# The static binaries are built once into target/static (a target dir of their own, so they do
# not fight the debug builds): glibc with +crt-static, which needs an explicit --target. The
# root filesystem is cached as target/docker/lb-rootfs-<recipe>.tar, and the lb image is not
# rebuilt while one with the same recipe label exists.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
# shellcheck source=docker/common.sh
source docker/common.sh
export DOCKER_BUILDKIT=0

triple=x86_64-unknown-linux-gnu
static_dir=${HEXASLIDE_STATIC_TARGET_DIR:-target/static}
out=target/docker
bin=$static_dir/$triple/release
mkdir -p "$out/planner" "$out/itest"
t0=$(date +%s)

echo "== static release build ($static_dir)"
RUSTFLAGS="-C target-feature=+crt-static" cargo build --release --locked --target "$triple" \
    --target-dir "$static_dir" -p hexaslide --bin hexaslide \
    -p hexaslide-client --example itest --example evaluate --example load
t1=$(date +%s)

stage() { # stage SRC DEST: copy, stripped when strip is there, and check it is static
    cp "$1" "$2"
    if command -v strip >/dev/null 2>&1; then strip "$2"; fi
    if ldd "$2" 2>&1 | grep -qv -e 'not a dynamic executable' -e 'statically linked'; then
        echo "error: $1 is not statically linked:" >&2
        ldd "$2" >&2
        exit 1
    fi
}
stage "$bin/hexaslide" "$out/planner/hexaslide"
for e in itest evaluate load; do stage "$bin/examples/$e" "$out/itest/$e"; done

version=$(sed -n 's/^version = "\(.*\)"/\1/p' Cargo.toml | head -1)
revision=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
labels=(--label "org.opencontainers.image.version=$version" --label "org.opencontainers.image.revision=$revision")

echo "== image hexaslide/planner:dev"
timeout 300 docker build -q -f docker/Dockerfile "${labels[@]}" -t hexaslide/planner:dev "$out/planner"
echo "== image hexaslide/itest:dev"
timeout 300 docker build -q -f docker/Dockerfile.itest "${labels[@]}" -t hexaslide/itest:dev "$out/itest"
t2=$(date +%s)

# The balancer's image. The recipe (suite, packages, options) names the cached tarball and
# labels the image, so a change of recipe rebuilds both.
suite=bookworm
packages=haproxy,curl,ca-certificates
mm_opts=(--variant=apt "--include=$packages"
    --aptopt='Acquire::Languages "none"'
    --dpkgopt='path-exclude=/usr/share/man/*' --dpkgopt='path-exclude=/usr/share/locale/*'
    --dpkgopt='path-exclude=/usr/share/doc/*' --dpkgopt='path-include=/usr/share/doc/*/copyright'
    --customize-hook='rm -rf "$1"/var/lib/apt/lists/* "$1"/var/cache/apt/*.bin')
recipe=$(printf '%s\n' "$suite" "${mm_opts[@]}" | sha256sum | cut -c1-12)
tarball=$out/lb-rootfs-$recipe.tar
have=$(docker image inspect -f '{{ index .Config.Labels "org.hexaslide.recipe" }}' hexaslide/lb:dev 2>/dev/null || true)
if [[ "$have" == "$recipe" ]]; then
    echo "== image hexaslide/lb:dev: up to date (recipe $recipe)"
else
    if [[ ! -s "$tarball" ]]; then
        echo "== root filesystem: mmdebstrap $suite with $packages (cached as $tarball)"
        ensure_tools mmdebstrap:mmdebstrap
        rm -f "$out"/lb-rootfs-*.tar "$tarball.partial.tar"
        timeout 900 mmdebstrap --quiet "${mm_opts[@]}" "$suite" "$tarball.partial.tar"
        mv "$tarball.partial.tar" "$tarball"
    fi
    echo "== image hexaslide/lb:dev (docker import)"
    timeout 300 docker import \
        -c 'CMD ["haproxy", "-db", "-f", "/etc/haproxy/haproxy.cfg"]' \
        -c 'USER haproxy' -c 'EXPOSE 8080 50051 8404' \
        -c "LABEL org.hexaslide.recipe=$recipe" \
        "$tarball" hexaslide/lb:dev >/dev/null
fi
# The test secrets (CA, certificate, token; kept when they exist), then the balancer's
# configuration must parse with the HAProxy that will run it, with the files it names.
docker/make-secrets.sh "$out/planner/hexaslide"
secrets=${HEXASLIDE_SECRETS_DIR:-$root/docker/secrets}
timeout 60 docker run --rm --network none --user "${HEXASLIDE_UID:-65532}:${HEXASLIDE_GID:-65532}" \
    -v "$root/docker/haproxy.cfg:/etc/haproxy/haproxy.cfg:ro" \
    -v "$secrets/server:/run/secrets/hexaslide:ro" \
    hexaslide/lb:dev haproxy -c -q -f /etc/haproxy/haproxy.cfg
t3=$(date +%s)

docker image ls --format '{{.Repository}}:{{.Tag}} {{.Size}}' | grep '^hexaslide/' | sed 's/^/   /'
echo "== images built in $((t3 - t0)) s (static build $((t1 - t0)) s, scratch images $((t2 - t1)) s, balancer $((t3 - t2)) s)"
