# Headless: every pod gets a DNS name, isocorr-N.isocorr.NAMESPACE.svc.cluster.local, and the
# name isocorr.NAMESPACE.svc.cluster.local resolves to all ready pods. Clients use
#   isocorr --server dns:///isocorr.NAMESPACE.svc.cluster.local:50051 ...
# (round_robin over the pods; a job's calls go to ISOCORR_SERVER_ID.isocorr..., its pod).
apiVersion: v1
kind: Service
metadata:
  name: isocorr
  labels:
    app.kubernetes.io/name: isocorr
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: isocorr
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
    - name: metrics
      port: 9100
      targetPort: metrics
