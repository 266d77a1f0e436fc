# Two Services over the same pods:
# - hexaslide: a ClusterIP for gRPC and HTTP. kube-proxy balances TCP connections (L4), and a
#   gRPC channel keeps one HTTP/2 connection, so through this Service alone one client talks
#   to one pod. Put an L7 proxy in front (Gateway API GRPCRoute, see grpcroute.yaml; an ingress
#   controller with backend protocol GRPC; a mesh) for per-call balancing. appProtocol tells
#   those proxies that both ports are TLS (HTTP/2 by ALPN h2 on the gRPC port); the proxy
#   needs the CA of the pods' certificate (with Gateway API, a BackendTLSPolicy).
# - hexaslide-headless: no cluster IP; DNS answers with every ready pod's address, for clients
#   that balance per call themselves (e.g. tonic's balance_channel fed by re-resolving this
#   name).
apiVersion: v1
kind: Service
metadata:
  name: hexaslide
  labels:
    app.kubernetes.io/name: hexaslide
    app.kubernetes.io/component: planner
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: hexaslide
    app.kubernetes.io/component: planner
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: https
    - name: http
      port: 8080
      targetPort: http
      protocol: TCP
      appProtocol: https
---
apiVersion: v1
kind: Service
metadata:
  name: hexaslide-headless
  labels:
    app.kubernetes.io/name: hexaslide
    app.kubernetes.io/component: planner
spec:
  clusterIP: None
  publishNotReadyAddresses: false
  selector:
    app.kubernetes.io/name: hexaslide
    app.kubernetes.io/component: planner
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: https
    - name: http
      port: 8080
      targetPort: http
      protocol: TCP
      appProtocol: https
