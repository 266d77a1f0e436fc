# hexaslide behind a load balancer: 3 replicas of the service and HAProxy, on a private
# network; the balancer publishes gRPC and HTTP/JSON on 127.0.0.1 only, in cleartext and over
# TLS. The replicas serve TLS only and need an access token (docker/service.toml); the
# balancer re-encrypts to them, verifying their certificate against the CA.
#
#   docker/build-images.sh                                        # build the images (no registry)
#   docker/make-secrets.sh                                        # test CA, certificate, token
#   docker-compose -p hexaslide -f docker/compose.yaml up -d      # or: docker compose ...
#   docker-compose -p hexaslide -f docker/compose.yaml --profile test run --rm itest   # smoke test
#
# Works with docker-compose 1.29 (v1) and the compose v2 plugin. No top-level `name:` (v1
# refuses it): give the project with -p. Ports: HEXASLIDE_GRPC_PORT, HEXASLIDE_HTTP_PORT
# (cleartext, defaults 50051 and 8080), HEXASLIDE_GRPCS_PORT, HEXASLIDE_HTTPS_PORT (TLS,
# defaults 50443 and 8443); replicas: HEXASLIDE_REPLICAS (default 3) or --scale planner=N
# (the balancer has 9 slots). Secrets: HEXASLIDE_SECRETS (default ./secrets, i.e.
# docker/secrets/ as docker/make-secrets.sh writes it): server/ is mounted into the replicas
# and the balancer at /run/secrets/hexaslide, client/ into the curl test container. The secret
# files are mode 0600, owned by the containers' user (HEXASLIDE_UID:HEXASLIDE_GID, default
# 65532:65532; docker/make-secrets.sh chowns them when run as root, else set both to your own
# ids). Limits per replica: HEXASLIDE_PLANNER_CPUS (default 1.0), HEXASLIDE_PLANNER_MEMORY
# (default 2g). The replicas publish no port: only the balancer is reachable from the host,
# and its stats page only from inside its container (docker/haproxy.cfg).

x-hardening: &hardening
  read_only: true
  cap_drop: [ALL]
  security_opt: ["no-new-privileges:true"]

services:
  planner:
    image: hexaslide/planner:dev
    pull_policy: never
    command: ["serve", "--config", "/etc/hexaslide/service.toml"]
    <<: *hardening
    user: "${HEXASLIDE_UID:-65532}:${HEXASLIDE_GID:-65532}"
    init: true
    deploy:
      replicas: ${HEXASLIDE_REPLICAS:-3}
    # A runaway request cannot take the host: CPU and memory per replica (a 100,000-sample
    # evaluate answer, limits.max_samples, is about 570 MB of JSON).
    cpus: ${HEXASLIDE_PLANNER_CPUS:-1.0}
    mem_limit: ${HEXASLIDE_PLANNER_MEMORY:-2g}
    memswap_limit: ${HEXASLIDE_PLANNER_MEMORY:-2g}
    pids_limit: 256
    environment:
      RUST_LOG: ${HEXASLIDE_RUST_LOG:-info}
    volumes:
      - ./service.toml:/etc/hexaslide/service.toml:ro
      - ./robots:/etc/hexaslide/robots:ro
      # A directory, not single files, so that renewed certificates and tokens are seen.
      - ${HEXASLIDE_SECRETS:-./secrets}/server:/run/secrets/hexaslide:ro
    # No `ports:` and no `expose:`: the replicas are reached only through the balancer.
    healthcheck:
      # Readiness: GET /readyz over TLS (open: no token; 503 while draining); the certificate
      # names 127.0.0.1. The balancer checks the same endpoint every second.
      test: ["CMD", "/hexaslide", "healthcheck", "--http", "https://127.0.0.1:8080", "--ca", "/run/secrets/hexaslide/ca.pem"]
      interval: 2s
      timeout: 4s
      retries: 3
      start_period: 5s
    # More than shutdown.drain_delay_ms + the drain (service.toml).
    stop_grace_period: 15s
    networks: [backplane]

  lb:
    image: hexaslide/lb:dev
    pull_policy: never
    command: ["haproxy", "-db", "-f", "/etc/haproxy/haproxy.cfg"]
    <<: *hardening
    # The owner of the secret files (lb.pem, mode 0600), like the replicas.
    user: "${HEXASLIDE_UID:-65532}:${HEXASLIDE_GID:-65532}"
    cpus: 1.0
    mem_limit: 256m
    pids_limit: 128
    volumes:
      - ./haproxy.cfg:/etc/haproxy/haproxy.cfg:ro
      - ${HEXASLIDE_SECRETS:-./secrets}/server:/run/secrets/hexaslide:ro
    ports:
      - "127.0.0.1:${HEXASLIDE_GRPC_PORT:-50051}:50051"
      - "127.0.0.1:${HEXASLIDE_HTTP_PORT:-8080}:8080"
      - "127.0.0.1:${HEXASLIDE_GRPCS_PORT:-50443}:50443"
      - "127.0.0.1:${HEXASLIDE_HTTPS_PORT:-8443}:8443"
    depends_on:
      planner:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "curl", "-fsS", "-o", "/dev/null", "http://127.0.0.1:8404/healthz"]
      interval: 2s
      timeout: 3s
      retries: 3
      start_period: 3s
    stop_grace_period: 5s
    networks: [backplane, edge]

  # Test clients (profile "test": only with --profile test, or when named in `run`).
  itest:
    image: hexaslide/itest:dev
    pull_policy: never
    profiles: ["test"]
    <<: *hardening
    user: "${HEXASLIDE_UID:-65532}:${HEXASLIDE_GID:-65532}"
    command: ["--grpc", "http://lb:50051", "--http", "lb:8080", "--robot", "demo-hexaglide", "--smoke"]
    # The token the replicas check, read from the client secrets (HEXASLIDE_TOKEN overrides it).
    environment:
      HEXASLIDE_TOKEN_FILE: /run/secrets/hexaslide-client/itest.token
    volumes:
      - ${HEXASLIDE_SECRETS:-./secrets}/client:/run/secrets/hexaslide-client:ro
    networks: [backplane]

  curl:
    image: hexaslide/lb:dev
    pull_policy: never
    profiles: ["test"]
    <<: *hardening
    user: nobody
    entrypoint: ["curl", "-sS", "--max-time", "10"]
    command: ["http://lb:8080/healthz"]
    volumes:
      - ${HEXASLIDE_SECRETS:-./secrets}/client:/run/secrets/hexaslide-client:ro
    networks: [backplane]

networks:
  # The replicas' network: no route out, reachable only through the balancer.
  backplane:
    internal: true
  # The balancer's published side.
  edge: {}
