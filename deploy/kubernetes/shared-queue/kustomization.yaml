# The shared-queue mode: daemons on one PostgreSQL database, one address for clients.
#
#   kubectl create secret generic isocorr-database \
#     --from-literal=uri='postgresql://isocorr:PASSWORD@isocorr-postgres:5432/isocorr'
#   kubectl apply -k deploy/kubernetes/shared-queue
#
# (PostgreSQL itself: an external server, or the example in ../postgres.) Set the image with
# `kustomize edit set image isocorr=REGISTRY/isocorr:TAG`. docs/deploy.md says when to use this
# mode and when the StatefulSet of independent queues in .. instead.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs:
      app.kubernetes.io/part-of: isocorr
resources:
  - service.yaml
  - deployment.yaml
images:
  - name: isocorr
    newTag: latest
