# hexaslide on Kubernetes: `kubectl apply -k docker/k8s` (after pushing the image to a registry
# the cluster can pull from and setting it here, e.g.
#   kustomize edit set image hexaslide/planner=registry.example/hexaslide/planner:0.1.0).
# docker/k8s/check.sh checks these files offline (docker/test.sh runs it).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: hexaslide
resources:
  - namespace.yaml
  - configmap.yaml
  - deployment.yaml
  - service.yaml
  - hpa.yaml
  - pdb.yaml
  - networkpolicy.yaml
images:
  - name: hexaslide/planner
    newTag: dev
