# An example PostgreSQL for the shared queue (one instance, no replication or backups: use your
# operators' managed server or operator-run cluster where you have one).
#
#   kubectl create secret generic isocorr-postgres --from-literal=password=PASSWORD
#   kubectl apply -k deploy/kubernetes/postgres
#
# The daemons' URI is then postgresql://isocorr:PASSWORD@isocorr-postgres:5432/isocorr
# (the Secret isocorr-database of ../shared-queue).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs:
      app.kubernetes.io/part-of: isocorr
resources:
  - service.yaml
  - statefulset.yaml
