# Node drains and upgrades take down at most one planner at a time.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: hexaslide
  labels:
    app.kubernetes.io/name: hexaslide
    app.kubernetes.io/component: planner
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: hexaslide
      app.kubernetes.io/component: planner
