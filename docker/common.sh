# Shared by docker/build-images.sh and docker/test.sh (sourced, not run).

# The compose command: the v2 plugin (`docker compose`) if there is one, else docker-compose
# (v1, as Debian packages it). HEXASLIDE_COMPOSE overrides, e.g. HEXASLIDE_COMPOSE=docker-compose.
compose_cmd() {
    if [[ -n "${HEXASLIDE_COMPOSE:-}" ]]; then
        # shellcheck disable=SC2206
        COMPOSE=(${HEXASLIDE_COMPOSE})
    elif docker compose version >/dev/null 2>&1; then
        COMPOSE=(docker compose)
    elif command -v docker-compose >/dev/null 2>&1; then
        COMPOSE=(docker-compose)
    else
        echo "error: neither 'docker compose' nor 'docker-compose' is installed" >&2
        return 1
    fi
}

# apt-get install the packages that are missing (each "command:package"), once.
ensure_tools() {
    local missing=() pair
    for pair in "$@"; do
        command -v "${pair%%:*}" >/dev/null 2>&1 || missing+=("${pair#*:}")
    done
    ((${#missing[@]})) || return 0
    echo "== installing ${missing[*]} (apt)"
    export DEBIAN_FRONTEND=noninteractive
    timeout 300 apt-get update -qq
    timeout 600 apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}
