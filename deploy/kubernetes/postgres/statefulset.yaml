# PostgreSQL 15 (Debian 12's version, which the daemon is built and tested against), one
# instance on a persistent volume, user and database isocorr, the password from the Secret
# isocorr-postgres. The daemon creates and migrates its own schema.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: isocorr-postgres
  labels:
    app.kubernetes.io/name: isocorr-postgres
spec:
  serviceName: isocorr-postgres
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: isocorr-postgres
  template:
    metadata:
      labels:
        app.kubernetes.io/name: isocorr-postgres
    spec:
      terminationGracePeriodSeconds: 60
      securityContext:
        runAsNonRoot: true
        runAsUser: 999
        runAsGroup: 999
        fsGroup: 999
      containers:
        - name: postgres
          image: postgres:15-bookworm
          env:
            - name: POSTGRES_USER
              value: isocorr
            - name: POSTGRES_DB
              value: isocorr
            - name: POSTGRES_PASSWORD
              valueFrom:
                secretKeyRef:
                  name: isocorr-postgres
                  key: password
            - name: PGDATA
              value: /var/lib/postgresql/data/pgdata
          # Each daemon holds --workers + 5 connections (its pool, and one that LISTENs): 200 is
          # room for about 28 daemons of 2 workers.
          args: ["-c", "max_connections=200"]
          ports:
            - name: postgres
              containerPort: 5432
          readinessProbe:
            exec:
              command: ["pg_isready", "-U", "isocorr", "-d", "isocorr", "-h", "127.0.0.1"]
            periodSeconds: 5
          livenessProbe:
            exec:
              command: ["pg_isready", "-U", "isocorr", "-d", "isocorr", "-h", "127.0.0.1"]
            periodSeconds: 10
            failureThreshold: 6
          resources:
            requests:
              cpu: "1"
              memory: 1Gi
            limits:
              memory: 2Gi
          volumeMounts:
            - name: pgdata
              mountPath: /var/lib/postgresql/data
  volumeClaimTemplates:
    - metadata:
        name: pgdata
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 20Gi
