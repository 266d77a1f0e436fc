#!/usr/bin/env bash
# Containerised integration tests of the compose deployment (docker/compose.yaml), no registry:
#
#   1. builds the images (docker/build-images.sh: static release binaries once, FROM scratch
#      images, the HAProxy image from an mmdebstrap root filesystem) and checks the Kubernetes
#      manifests offline (docker/k8s/check.sh);
#   2. starts the stack under its own project name (hexaslide-itest), so on its own networks,
#      with the balancer on 127.0.0.1 ports of its own (18080 HTTP, 15051 gRPC);
#   3. talks to it from the host (curl, the static `evaluate` client), in cleartext and over
#      TLS, with and without the access token, and from client containers on the private
#      network (itest --smoke: every gRPC and HTTP call; curl); the replicas serve TLS only
#      and check tokens (docker/service.toml, secrets from docker/make-secrets.sh);
#   4. failover: a stream of requests over gRPC and HTTP while one replica is killed
#      (SIGKILL) and restarted, then while another is stopped (SIGTERM, graceful drain) and
#      restarted; counts what the client saw;
#   5. checks through each replica's own /metrics that every replica served traffic;
#   6. tears everything down, also when a step fails or the script is interrupted.
#
# Every wait has a timeout and every stream a request count. The last line is
# `containers: N passed, M failed`; the exit status is 0 only when nothing failed.
# Without a reachable Docker engine it says so and exits 0, unless HEXASLIDE_DOCKER_TESTS=1.
# Logs: target/docker-itest/.
set -uo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
# shellcheck source=docker/common.sh
source docker/common.sh
export DOCKER_BUILDKIT=0
export COMPOSE_PROJECT_NAME=${HEXASLIDE_TEST_PROJECT:-hexaslide-itest}
export HEXASLIDE_HTTP_PORT=${HEXASLIDE_TEST_HTTP_PORT:-18080}
export HEXASLIDE_GRPC_PORT=${HEXASLIDE_TEST_GRPC_PORT:-15051}
export HEXASLIDE_HTTPS_PORT=${HEXASLIDE_TEST_HTTPS_PORT:-18443}
export HEXASLIDE_GRPCS_PORT=${HEXASLIDE_TEST_GRPCS_PORT:-15443}
export HEXASLIDE_REPLICAS=3
export HEXASLIDE_RUST_LOG=${HEXASLIDE_RUST_LOG:-info}
project=$COMPOSE_PROJECT_NAME
replicas=$HEXASLIDE_REPLICAS
robot=demo-hexaglide
secrets=${HEXASLIDE_SECRETS_DIR:-docker/secrets}
token=
logs=target/docker-itest
mkdir -p "$logs"
started=$SECONDS
passed=0
failed=0

if ! timeout 20 docker info >/dev/null 2>&1; then
    if [[ "${HEXASLIDE_DOCKER_TESTS:-}" == 1 ]]; then
        echo "containers: 0 passed, 1 failed (no Docker engine reachable)"
        exit 1
    fi
    echo "containers: skipped (no Docker engine reachable; HEXASLIDE_DOCKER_TESTS=1 makes this a failure)"
    exit 0
fi
compose_cmd || ensure_tools docker-compose:docker-compose
compose_cmd || exit 1
ensure_tools curl:curl
C=("${COMPOSE[@]}" -p "$project" -f docker/compose.yaml)
CT=("${COMPOSE[@]}" --profile test -p "$project" -f docker/compose.yaml)
echo "== compose: ${COMPOSE[*]} ($("${COMPOSE[@]}" version --short 2>/dev/null || true)); project $project"

# --- helpers ----------------------------------------------------------------------------------

d() { timeout 30 docker "$@"; } # every docker query bounded in time

step() { # step NAME COMMAND...: run, count, time
    local name=$1 t=$SECONDS
    shift
    echo "== $name"
    if "$@"; then
        passed=$((passed + 1))
        echo "-- ok: $name ($((SECONDS - t)) s)"
    else
        failed=$((failed + 1))
        echo "-- FAILED: $name ($((SECONDS - t)) s)"
        return 1
    fi
}

planners() { # running planner containers (ids), by compose's labels (the same in v1 and v2)
    d ps -q --filter "label=com.docker.compose.project=$project" \
        --filter "label=com.docker.compose.service=planner" | sort
}

all_containers() {
    d ps -aq --filter "label=com.docker.compose.project=$project"
}

wait_healthy() { # wait_healthy SECONDS: $replicas planners and the balancer running and healthy
    local deadline=$((SECONDS + $1)) ids states
    while :; do
        ids="$(planners) $(d ps -q --filter "label=com.docker.compose.project=$project" \
            --filter "label=com.docker.compose.service=lb")"
        # shellcheck disable=SC2086
        states=$(d inspect -f '{{.Name}} {{.State.Status}} {{if .State.Health}}{{.State.Health.Status}}{{end}}' $ids 2>/dev/null)
        if [[ $(grep -c ' running healthy$' <<<"$states") -eq $((replicas + 1)) ]]; then
            return 0
        fi
        if ((SECONDS >= deadline)); then
            echo "not healthy after $1 s:"
            echo "$states"
            return 1
        fi
        sleep 1
    done
}

wait_container_healthy() { # wait_container_healthy ID SECONDS
    local deadline=$((SECONDS + $2)) s
    while :; do
        s=$(d inspect -f '{{.State.Status}} {{.State.Health.Status}}' "$1" 2>/dev/null)
        [[ "$s" == "running healthy" ]] && return 0
        if ((SECONDS >= deadline)); then
            echo "container $1: '$s' after $2 s"
            return 1
        fi
        sleep 0.5
    done
}

itest() { # itest ARGS...: the test driver in its container on the private network
    timeout 180 "${CT[@]}" run --rm -T --no-deps -e "HEXASLIDE_TOKEN=$token" itest \
        --grpc http://lb:50051 --http lb:8080 --robot "$robot" "$@"
}

incurl() { # incurl ARGS...: curl in a container on the private network
    timeout 60 "${CT[@]}" run --rm -T --no-deps curl "$@" 2>/dev/null
}

teardown_done=0
teardown() {
    ((teardown_done)) && return 0
    teardown_done=1
    echo "== teardown (logs in $logs/)"
    timeout 60 "${C[@]}" logs --no-color >"$logs/compose.log" 2>&1 || true
    d ps -a --filter "label=com.docker.compose.project=$project" \
        --format '{{.ID}} {{.Names}} {{.Status}}' >"$logs/containers.txt" 2>&1 || true
    timeout 120 "${CT[@]}" down -v --remove-orphans -t 5 >"$logs/down.log" 2>&1 || true
    # Containers left by an interrupted `run`, then the project's networks.
    local left
    left=$(all_containers)
    # shellcheck disable=SC2086
    [[ -z "$left" ]] || timeout 60 docker rm -f $left >/dev/null 2>&1 || true
    d network ls -q --filter "label=com.docker.compose.project=$project" |
        xargs -r timeout 60 docker network rm >/dev/null 2>&1 || true
}
trap 'teardown' EXIT
trap 'echo "interrupted"; exit 130' INT TERM

finish() {
    step "teardown leaves no container and no network" check_clean
    echo "== container tests took $((SECONDS - started)) s"
    echo "containers: $passed passed, $failed failed"
    ((failed == 0))
    exit $?
}

check_clean() {
    teardown
    local c n
    c=$(all_containers)
    n=$(d network ls -q --filter "label=com.docker.compose.project=$project")
    [[ -z "$c$n" ]] || {
        echo "left behind: containers [$c] networks [$n]"
        return 1
    }
}

# --- the steps --------------------------------------------------------------------------------

build() {
    timeout 1800 docker/build-images.sh || return 1
    token=$(cat "$secrets/client/itest.token") && [[ -n "$token" ]]
}

# The secret files: 0600 (keys, token file, the token), the certificates public.
secret_modes() {
    local f m bad=0
    for f in server/server.key server/lb.pem server/tokens.toml client/itest.token; do
        m=$(stat -c %a "$secrets/$f") || return 1
        echo "$f: $m"
        [[ "$m" == 600 ]] || bad=1
    done
    return $bad
}

stack_up() {
    timeout 60 "${CT[@]}" down -v --remove-orphans -t 5 >/dev/null 2>&1 || true
    timeout 180 "${C[@]}" up -d || return 1
    wait_healthy 120 || return 1
    echo "$(planners | wc -l) replicas and the balancer are healthy"
}

from_host() {
    local base=http://127.0.0.1:$HEXASLIDE_HTTP_PORT body out
    body="{\"robot\":\"$robot\",\"samples\":[{\"t\":0,\"pose\":[0,0,0.930172230640337,0,0,0]}]}"
    curl -fsS --max-time 10 "$base/healthz" | grep -q '"ok"' || return 1
    curl -fsS --max-time 10 "$base/readyz" | grep -q '"ready"' || return 1
    curl -fsS --max-time 10 -H "Authorization: Bearer $token" "$base/v1/robots" | grep -q "\"$robot\"" || return 1
    out=$(curl -fsS --max-time 10 -D "$logs/headers.txt" -H "Authorization: Bearer $token" \
        "$base/v1/evaluate" -d "$body") || return 1
    grep -q '"force"' <<<"$out" || return 1
    grep -i '^x-hexaslide-instance:' "$logs/headers.txt" || return 1
    echo "HTTP on 127.0.0.1:$HEXASLIDE_HTTP_PORT answers; gRPC on 127.0.0.1:$HEXASLIDE_GRPC_PORT:"
    HEXASLIDE_TOKEN=$token timeout 30 target/docker/itest/evaluate "http://127.0.0.1:$HEXASLIDE_GRPC_PORT"
}

# TLS from the host to the balancer (and from the balancer to the replicas), with the token;
# without it, 401 with the Bearer challenge from whichever replica answered.
tls_and_tokens() {
    local base=https://localhost:$HEXASLIDE_HTTPS_PORT ca=$secrets/client/ca.pem body out code
    body="{\"robot\":\"$robot\",\"samples\":[{\"t\":0,\"pose\":[0,0,0.930172230640337,0,0,0]}]}"
    out=$(curl -fsS --max-time 10 --cacert "$ca" -H "Authorization: Bearer $token" "$base/v1/evaluate" -d "$body") || return 1
    grep -q '"force"' <<<"$out" || return 1
    echo "HTTPS POST /v1/evaluate with the token: ${out:0:80}..."
    code=$(curl -sS --max-time 10 --cacert "$ca" -o "$logs/401.json" -D "$logs/401.txt" -w '%{http_code}' \
        "$base/v1/evaluate" -d "$body") || return 1
    echo "HTTPS POST /v1/evaluate without a token: $code $(head -c 160 "$logs/401.json")"
    [[ "$code" == 401 ]] && grep -qi '^www-authenticate: Bearer realm="hexaslide"' "$logs/401.txt" || return 1
    code=$(curl -sS --max-time 10 --cacert "$ca" -o /dev/null -w '%{http_code}' \
        -H "Authorization: Bearer hxs_not-a-token" "$base/v1/robots") || return 1
    echo "HTTPS GET /v1/robots with a wrong token: $code"
    [[ "$code" == 401 ]] || return 1
    code=$(curl -sS --max-time 10 --cacert "$ca" -o /dev/null -w '%{http_code}' "$base/readyz") || return 1
    echo "HTTPS GET /readyz without a token (open): $code"
    [[ "$code" == 200 ]] || return 1
    # A client that does not trust the CA is refused.
    if curl -sS --max-time 10 -o /dev/null "$base/healthz" 2>/dev/null; then
        echo "curl without the CA was answered"
        return 1
    fi
    echo "gRPC over TLS on 127.0.0.1:$HEXASLIDE_GRPCS_PORT with the token:"
    HEXASLIDE_CA=$ca HEXASLIDE_TOKEN=$token timeout 30 target/docker/itest/evaluate \
        "https://127.0.0.1:$HEXASLIDE_GRPCS_PORT" || return 1
    echo "gRPC over TLS without the token (must fail with Unauthenticated):"
    out=$(HEXASLIDE_CA=$ca timeout 30 target/docker/itest/evaluate "https://127.0.0.1:$HEXASLIDE_GRPCS_PORT" 2>&1) && return 1
    echo "${out:0:200}"
    grep -q 'Unauthenticated' <<<"$out"
}

curl_container() {
    local body out csv
    body="{\"robot\":\"$robot\",\"contributions\":false,\"samples\":[{\"t\":0,\"pose\":[0,0,0.930172230640337,0,0,0]}]}"
    out=$(incurl -f -X POST -H 'content-type: application/json' -H "Authorization: Bearer $token" \
        -d "$body" http://lb:8080/v1/evaluate) || return 1
    grep -q '"force"' <<<"$out" || return 1
    echo "POST http://lb:8080/v1/evaluate: ${out:0:100}..."
    out=$(incurl -f -o /dev/null -w '%{http_code}' http://lb:8404/healthz) || return 1
    echo "balancer /healthz: $out"
    # The stats page is not on the network, only on the balancer's own loopback.
    out=$(incurl -o /dev/null -w '%{http_code}' 'http://lb:8404/stats;csv')
    echo "balancer /stats from the network: ${out:-no answer}"
    [[ "$out" != 200 ]] || return 1
    csv=$(timeout 30 "${C[@]}" exec -T lb curl -fsS 'http://127.0.0.1:8405/stats;csv') || return 1
    # Columns: pxname, svname, ..., status (18th).
    up_count() { awk -F, -v b="$1" '$1 == b && $2 != "BACKEND" && $18 == "UP"' <<<"$csv" | wc -l; }
    echo "servers UP in the balancer: gRPC $(up_count planners_grpc), HTTP $(up_count planners_http)"
    [[ $(up_count planners_grpc) -eq $replicas && $(up_count planners_http) -eq $replicas ]]
}

# failover NAME SIGNAL_ACTION VICTIM_INDEX MAX_FAILURES: a paced stream (1500 calls per wire at
# 150/s, 4 callers per wire, about 10 s); about 2 s in, one replica is stopped (`docker kill`
# or `docker stop`), 2 s later started again; the stream must end with at most MAX_FAILURES
# failed calls, and all 3 replicas must have answered.
failover() {
    local name=$1 action=$2 index=$3 max=$4 log=$logs/$1.log victim pid t0
    victim=$(planners | sed -n "${index}p")
    [[ -n "$victim" ]] || { echo "no replica $index"; return 1; }
    rm -f "$log"
    touch "$log"
    local since
    since=$(date +%s)
    itest --requests 1500 --rate 150 --concurrency 4 --deadline-s 60 --timeout-s 10 \
        --expect-instances "$replicas" --max-failures "$max" >"$log" 2>&1 &
    pid=$!
    t0=$SECONDS
    until grep -qE 'progress t=[0-9.]+s grpc=([3-9][0-9]{2}|[0-9]{4})' "$log" 2>/dev/null; do
        if ((SECONDS - t0 > 60)) || ! kill -0 "$pid" 2>/dev/null; then
            echo "the stream did not get going:"
            cat "$log"
            wait "$pid"
            return 1
        fi
        sleep 0.2
    done
    echo "$(grep progress "$log" | tail -1); $action replica ${victim:0:12}"
    case $action in
        kill) timeout 30 docker kill "$victim" >/dev/null ;;
        stop) timeout 30 docker stop -t 15 "$victim" >/dev/null ;;
    esac
    echo "$(grep progress "$log" | tail -1); replica ${victim:0:12} is $(d inspect -f '{{.State.Status}}' "$victim")"
    sleep 2
    timeout 30 docker start "$victim" >/dev/null || return 1
    echo "$(grep progress "$log" | tail -1); replica ${victim:0:12} started again"
    wait_container_healthy "$victim" 60 || return 1
    echo "$(grep progress "$log" | tail -1); replica ${victim:0:12} healthy"
    wait "$pid"
    local rc=$?
    grep -v '^progress\|^Creating\|^Starting' "$log"
    # HAProxy logs only the calls that were retried or failed (option dontlog-normal); its
    # retries field is "+N" when the call went to another replica.
    local lb lines
    lb=$(d ps -q --filter "label=com.docker.compose.project=$project" --filter "label=com.docker.compose.service=lb")
    lines=$(d logs --since "$since" "$lb" 2>&1 | grep -E '"(POST|GET) ' || true)
    awk 'NF < 12 { next } { split($(NF-4), c, "/"); if (c[5] ~ /^\+?[1-9]/) r++; if ($6 != 200) e++ }
         END { printf "balancer: %d calls retried on another replica, %d answered with an error\n", r, e }' <<<"$lines"
    return $rc
}

final_stream() {
    wait_healthy 60 || return 1
    itest --requests 300 --rate 150 --concurrency 4 --deadline-s 30 --expect-instances "$replicas" --max-failures 0 \
        2>&1 | grep -v '^progress\|^Creating\|^Starting'
    return "${PIPESTATUS[0]}"
}

replica_metrics() {
    local id name ip m grpc http bad=0
    for id in $(planners); do
        name=$(d inspect -f '{{.Name}}' "$id")
        name=${name#/}
        ip=$(d inspect -f '{{range .NetworkSettings.Networks}}{{.IPAddress}} {{end}}' "$id" | awk '{print $1}')
        # Each replica over TLS, by its address, checked against the certificate's name; with
        # tokens, /metrics needs one with the scope metrics (the test token has it). Without
        # it: 401 (checked on the first replica).
        if ((bad == 0)) && [[ -z "${checked_401:-}" ]]; then
            checked_401=$(incurl -o /dev/null -w '%{http_code}' --cacert /run/secrets/hexaslide-client/ca.pem \
                --resolve "planner:8080:$ip" "https://planner:8080/metrics")
            echo "$name: /metrics without a token: $checked_401"
            [[ "$checked_401" == 401 ]] || bad=1
        fi
        m=$(incurl -f --cacert /run/secrets/hexaslide-client/ca.pem --resolve "planner:8080:$ip" \
            -H "Authorization: Bearer $token" "https://planner:8080/metrics") || {
            echo "$name: no /metrics"
            bad=1
            continue
        }
        grpc=$(awk '/^hexaslide_requests_total\{/ && /transport="grpc"/ && /Evaluate/ {s += $NF} END {print s + 0}' <<<"$m")
        http=$(awk '/^hexaslide_requests_total\{/ && /transport="http"/ && /\/v1\/evaluate/ {s += $NF} END {print s + 0}' <<<"$m")
        echo "$name (${id:0:12}): $grpc gRPC Evaluate, $http HTTP /v1/evaluate answered since it (re)started"
        ((grpc > 0 && http > 0)) || bad=1
    done
    ((bad == 0))
}

step "build the images" build || finish
step "Kubernetes manifests (offline)" docker/k8s/check.sh
step "compose file is valid" timeout 60 "${C[@]}" config -q
step "secret files are mode 0600" secret_modes
step "stack up: $replicas replicas and the balancer healthy" stack_up || finish
step "from the host: HTTP and gRPC through the published 127.0.0.1 ports" from_host
step "from the host: TLS and tokens through the balancer (HTTPS, gRPC over TLS, 401 without a token)" tls_and_tokens
step "client container: every gRPC and HTTP call through the balancer (itest --smoke)" itest --smoke
step "the README's client-container command as written (the token from the mounted client secrets)" \
    timeout 180 "${CT[@]}" run --rm -T --no-deps itest
step "curl container: HTTP through the balancer; balancer health and stats" curl_container
step "failover: SIGKILL a replica mid-stream, restart it (at most 4 failed calls)" failover failover-kill kill 1 4
step "failover: SIGTERM (graceful drain) a replica mid-stream, restart it (no failed call)" failover failover-stop stop 2 0
step "after recovery: all $replicas replicas answer again" final_stream
step "each replica's /metrics shows traffic" replica_metrics
finish
