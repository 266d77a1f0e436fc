# Planning and inverse dynamics are CPU-bound, so CPU is the scaling signal (relative to the
# container's request, deployment.yaml). Scale up fast, down slowly.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: hexaslide
  labels:
    app.kubernetes.io/name: hexaslide
    app.kubernetes.io/component: planner
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: hexaslide
  minReplicas: 3
  maxReplicas: 12
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleUp:
      stabilizationWindowSeconds: 0
      policies:
        - type: Pods
          value: 4
          periodSeconds: 30
    scaleDown:
      stabilizationWindowSeconds: 300
      policies:
        - type: Pods
          value: 1
          periodSeconds: 60
