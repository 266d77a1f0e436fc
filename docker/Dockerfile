# The hexaslide service image, for the legacy builder (DOCKER_BUILDKIT=0) and no registry:
# FROM scratch holding only the statically linked release binary (glibc, +crt-static), so
# nothing is pulled. Build it with docker/build-images.sh, which stages the build context
# (target/docker/planner/ with just `hexaslide` in it) and runs
#   DOCKER_BUILDKIT=0 docker build -f docker/Dockerfile -t hexaslide/planner:dev target/docker/planner
FROM scratch
COPY hexaslide /hexaslide
# No passwd file is needed for a numeric user.
USER 65532:65532
EXPOSE 8080 50051
# The binary is its own probe (grpc.health.v1 Check on 127.0.0.1:50051; there is no shell).
# Over TLS, override it: healthcheck --grpc https://127.0.0.1:50051 --ca CA.pem (compose does).
HEALTHCHECK --interval=5s --timeout=4s --start-period=5s --retries=3 CMD ["/hexaslide", "healthcheck"]
STOPSIGNAL SIGTERM
ENTRYPOINT ["/hexaslide"]
# Listening on all interfaces needs TLS and tokens (a --config file, as compose and Kubernetes
# give it) or an explicit --insecure: without either this CMD stops at once, saying so.
CMD ["serve", "--http", "0.0.0.0:8080", "--grpc", "0.0.0.0:50051"]
