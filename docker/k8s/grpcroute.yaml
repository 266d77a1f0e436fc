# Optional, not in kustomization.yaml: per-call gRPC balancing through the Gateway API
# (GRPCRoute is GA since Gateway API v1.1). Needs a Gateway implementation in the cluster and
# a Gateway named `edge` with an HTTP/2-capable listener named `grpc`; adjust both names.
#   kubectl apply -n hexaslide -f docker/k8s/grpcroute.yaml
apiVersion: gateway.networking.k8s.io/v1
kind: GRPCRoute
metadata:
  name: hexaslide
  labels:
    app.kubernetes.io/name: hexaslide
    app.kubernetes.io/component: planner
spec:
  parentRefs:
    - name: edge
      sectionName: grpc
  rules:
    - matches:
        - method:
            service: hexaslide.v1.Hexaslide
        - method:
            service: grpc.health.v1.Health
      backendRefs:
        - name: hexaslide
          port: 50051
