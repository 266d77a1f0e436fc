# The pods accept connections on their two ports only, and open none (the service calls
# nothing; DNS is not needed either).
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: hexaslide
  labels:
    app.kubernetes.io/name: hexaslide
    app.kubernetes.io/component: planner
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: hexaslide
      app.kubernetes.io/component: planner
  policyTypes: [Ingress, Egress]
  ingress:
    - ports:
        - port: 8080
          protocol: TCP
        - port: 50051
          protocol: TCP
  egress: []
