# One address for every client: isocorr-shared.NAMESPACE.svc.cluster.local:50051. Any daemon
# answers for any job (get, watch, cancel, uploads), so a client needs no server list:
#   isocorr --server isocorr-shared.NAMESPACE.svc.cluster.local:50051 match a.off b.off
# A ClusterIP Service balances connections, not calls: one client's channel stays on one pod,
# which is fine here, since no pod runs the jobs it receives: free workers claim them from the
# database.
apiVersion: v1
kind: Service
metadata:
  name: isocorr-shared
  labels:
    app.kubernetes.io/name: isocorr-shared
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: isocorr-shared
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
    - name: metrics
      port: 9100
      targetPort: metrics
