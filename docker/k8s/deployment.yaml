# The planner replicas. The pod is the container of docker/compose.yaml: the same image (FROM
# scratch, user 65532), the same configuration (configmap.yaml), the same health endpoints:
#   startup    gRPC grpc.health.v1 Check on 50051 (native gRPC probe, stable since 1.27)
#   readiness  GET /readyz on 8080: 503 as soon as SIGTERM arrives, so the endpoint is removed
#              while shutdown.drain_delay_ms (3 s) keeps the listeners open
#   liveness   GET /healthz on 8080: 200 while the process runs
apiVersion: apps/v1
kind: Deployment
metadata:
  name: hexaslide
  labels:
    app.kubernetes.io/name: hexaslide
    app.kubernetes.io/component: planner
spec:
  # The HorizontalPodAutoscaler (hpa.yaml) owns the count from here on.
  replicas: 3
  revisionHistoryLimit: 5
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: hexaslide
      app.kubernetes.io/component: planner
  template:
    metadata:
      labels:
        app.kubernetes.io/name: hexaslide
        app.kubernetes.io/component: planner
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "8080"
        prometheus.io/path: /metrics
    spec:
      automountServiceAccountToken: false
      enableServiceLinks: false
      # More than shutdown.drain_delay_ms + shutdown.timeout_ms (configmap.yaml).
      terminationGracePeriodSeconds: 20
      securityContext:
        runAsNonRoot: true
        runAsUser: 65532
        runAsGroup: 65532
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: hexaslide
              app.kubernetes.io/component: planner
      containers:
        - name: hexaslide
          image: hexaslide/planner:dev
          imagePullPolicy: IfNotPresent
          args: ["serve", "--config", "/etc/hexaslide/service.toml"]
          env:
            - name: RUST_LOG
              value: info
            # One computation per CPU of the limit (the default, one per core, would count
            # the node's cores).
            - name: HEXASLIDE_WORKERS
              valueFrom:
                resourceFieldRef:
                  resource: limits.cpu
                  divisor: "1"
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
            - name: grpc
              containerPort: 50051
              protocol: TCP
          # Both listeners serve TLS only (service.toml), and kubelet's native gRPC probe speaks
          # no TLS: every probe is an HTTPS GET (kubelet does not verify the certificate) on
          # the open health endpoints.
          startupProbe:
            httpGet:
              path: /healthz
              port: http
              scheme: HTTPS
            periodSeconds: 1
            failureThreshold: 30
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
              scheme: HTTPS
            periodSeconds: 2
            timeoutSeconds: 2
            failureThreshold: 1
            successThreshold: 1
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
              scheme: HTTPS
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          resources:
            # The HPA's CPU utilisation is relative to this request.
            requests:
              cpu: 500m
              memory: 256Mi
            # A 100,000-sample evaluate answer (limits.max_samples) is about 570 MB of JSON:
            # lower max_samples in service.toml before lowering this.
            limits:
              cpu: "2"
              memory: 2Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            runAsNonRoot: true
            runAsUser: 65532
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: config
              mountPath: /etc/hexaslide
              readOnly: true
            # The TLS pair and the token file ([tls], [auth] of service.toml), from the Secret
            # hexaslide-secrets (README, Security). A whole-directory mount (no subPath), so a
            # renewed Secret reaches the pod and the server reloads it.
            - name: secrets
              mountPath: /run/secrets/hexaslide
              readOnly: true
      volumes:
        - name: secrets
          secret:
            secretName: hexaslide-secrets
            defaultMode: 0440
        - name: config
          configMap:
            name: hexaslide-config
            items:
              - key: service.toml
                path: service.toml
              # service.toml's robot_dir = "robots": every robot file goes under robots/.
              - key: demo-hexaglide.toml
                path: robots/demo-hexaglide.toml
