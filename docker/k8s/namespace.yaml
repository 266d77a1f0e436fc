apiVersion: v1
kind: Namespace
metadata:
  name: hexaslide
  labels:
    app.kubernetes.io/part-of: hexaslide
