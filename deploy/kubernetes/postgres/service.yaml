# The database's address for the daemons: isocorr-postgres:5432 in the same namespace.
apiVersion: v1
kind: Service
metadata:
  name: isocorr-postgres
  labels:
    app.kubernetes.io/name: isocorr-postgres
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: isocorr-postgres
  ports:
    - name: postgres
      port: 5432
      targetPort: postgres
