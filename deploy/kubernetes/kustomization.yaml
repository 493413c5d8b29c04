# kubectl apply -k deploy/kubernetes   (set the image with `kustomize edit set image isocorr=REGISTRY/isocorr:TAG`)
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs:
      app.kubernetes.io/part-of: isocorr
resources:
  - service.yaml
  - statefulset.yaml
images:
  - name: isocorr
    newTag: latest
