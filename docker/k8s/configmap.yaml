# The service's configuration and robot files, mounted at /etc/hexaslide (deployment.yaml).
# The same text as docker/service.toml and docker/robots/demo-hexaglide.toml (check.sh compares
# them), so the containers of docker/compose.yaml and the pods run the same configuration.
apiVersion: v1
kind: ConfigMap
metadata:
  name: hexaslide-config
  labels:
    app.kubernetes.io/name: hexaslide
    app.kubernetes.io/component: planner
data:
  service.toml: |
    # hexaslide service configuration for the containers (docker/compose.yaml mounts this file at
    # /etc/hexaslide/service.toml and docker/robots/ at /etc/hexaslide/robots). Keys as in the
    # README's Configuration section; a relative robot_dir is relative to this file.
    http = "0.0.0.0:8080"
    grpc = "0.0.0.0:50051"
    robot_dir = "robots"
    reflection = true
    log_format = "json"
    # The TLS files and the token file change without a restart (checked every 5 s, or on SIGHUP).
    reload_interval_ms = 5000

    # TLS on both listeners, and access tokens: the listeners are on all interfaces, so the
    # server refuses to start without both (or `insecure = true`). docker/make-secrets.sh makes a
    # test set; compose mounts it (and Kubernetes the Secret hexaslide-secrets) at
    # /run/secrets/hexaslide.
    [tls]
    cert = "/run/secrets/hexaslide/server.pem"
    key = "/run/secrets/hexaslide/server.key"

    [auth]
    tokens_file = "/run/secrets/hexaslide/tokens.toml"
    # With tokens, GET /metrics needs a token with the scope "metrics" (the test token has it).
    # To scrape without a token, add a separate listener on the private network; it serves only
    # /metrics, in cleartext, with the per-token counts summed away:
    # metrics = "0.0.0.0:9464"

    [limits]
    body_bytes = 16777216
    max_samples = 100000
    timeout_ms = 30000
    workers = 0
    max_pending = 1024
    # Every request comes from the balancer's address here, so the per-address cap is the global
    # one (the balancer caps per client: maxconn, timeouts); on a server reached directly, keep
    # the default 64 so that one address's idle connections cannot take every slot.
    max_connections = 1024
    max_connections_per_address = 1024
    # A request body must arrive within 30 s of its headers, with a token or without (408 /
    # DEADLINE_EXCEEDED).
    body_read_timeout_ms = 30000

    [shutdown]
    # On SIGTERM (docker stop, a rolling update) /readyz answers 503 at once; the balancer's
    # health check (every 1 s, down after 2 failures) takes the replica out before the listeners
    # close 3 s later, so no new request reaches a closed port.
    drain_delay_ms = 3000
    timeout_ms = 10000
  demo-hexaglide.toml: |
    # A robot file for the containers: the paper machine (`hexaslide robot paper --format toml`)
    # renamed, with a 1.5 kg fixture added to the platform mass (10.7673 -> 12.2673 kg), so its
    # forces differ from the built-in "paper" and the tests can tell that the mounted file is used.
    name = "demo-hexaglide"
    gravity = [0.0, 0.0, 9.81]
    home = [0.0, 0.0, 0.930172230640337, 0.0, 0.0, 0.0]

    [[legs]]
    rail_start = [-0.738, -0.5531, 0.0]
    rail_end = [-0.213, -0.25, 0.35]
    platform_joint = [-0.0515, -0.1567, 0.0]

    [[legs]]
    rail_start = [-0.848, -0.3625, 0.0]
    rail_end = [-0.323, -0.0594, 0.35]
    platform_joint = [-0.1615, 0.0337, 0.0]

    [[legs]]
    rail_start = [-0.11, 0.9157, 0.0]
    rail_end = [-0.11, 0.3095, 0.35]
    platform_joint = [-0.11, 0.1229, 0.0]

    [[legs]]
    rail_start = [0.11, 0.9157, 0.0]
    rail_end = [0.11, 0.3095, 0.35]
    platform_joint = [0.11, 0.1229, 0.0]

    [[legs]]
    rail_start = [0.848, -0.3625, 0.0]
    rail_end = [0.323, -0.0594, 0.35]
    platform_joint = [0.1615, 0.0337, 0.0]

    [[legs]]
    rail_start = [0.738, -0.5531, 0.0]
    rail_end = [0.213, -0.25, 0.35]
    platform_joint = [0.0515, -0.1567, 0.0]

    [link]
    length = 0.9
    mass = 2.1729
    inertia = [0.1402837, 0.1402837, 0.0001087]

    [slider]
    mass = 0.9971

    [platform]
    mass = 12.2673
    cg = [0.0, 0.0, 0.007]
    inertia = [0.1181489, 0.1181488, 0.2258968]

    [friction]
    slider_viscous = 0.001
    slider_coulomb = 0.2
    screw_torque = 0.0
    screw_lead = 0.01
    u_viscous = 0.001
    u_coulomb = 0.006
    s_viscous = 0.001
    s_coulomb = 0.006

    [limits]
    stroke_margin = 0.0
    slider_speed = 1.5
    slider_acceleration = 20.0
    slider_jerk = 500.0
    force = 400.0
    u_angle = 0.6108652381980153
    s_angle = 0.6108652381980153
    max_condition = 1000.0
