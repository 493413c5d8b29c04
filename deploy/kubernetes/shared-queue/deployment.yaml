# Daemons that are workers of one service: every job, result, event log and mesh is in the
# PostgreSQL database named by the Secret isocorr-database (key uri), so pods keep nothing of
# their own (the data directory is an emptyDir holding only uploads being received) and may be
# scaled, drained or killed: a dead pod's running jobs run again elsewhere when their lease
# (--lease-seconds) lapses, with the same seed and so the same result. Scale on the metrics
# isocorr_queue_depth and isocorr_oldest_queued_seconds (every pod reports the whole queue).
# Sizing (docs/deploy.md): memory limit >= workers x --max-job-memory-mb + --cache-mb + 0.5 GiB.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: isocorr-shared
  labels:
    app.kubernetes.io/name: isocorr-shared
spec:
  replicas: 3
  selector:
    matchLabels:
      app.kubernetes.io/name: isocorr-shared
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: isocorr-shared
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9100"
        prometheus.io/path: /metrics
    spec:
      # The daemon's drain (--grace-seconds 30: running jobs finish or go back to the queue)
      # plus its 0.5 s call shutdown, with room to spare.
      terminationGracePeriodSeconds: 40
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      containers:
        - name: isocorrd
          image: isocorr:latest
          imagePullPolicy: IfNotPresent
          env:
            # From a Secret, never on the command line; the daemon logs it with the password blanked.
            - name: ISOCORR_DATABASE
              valueFrom:
                secretKeyRef:
                  name: isocorr-database
                  key: uri
          args:
            - --listen=0.0.0.0:50051
            - --data-dir=/var/lib/isocorr
            - --metrics-listen=0.0.0.0:9100
            - --workers=2
            - --cache-mb=1024
            - --max-job-memory-mb=2048
            - --queue-size=256
            - --max-jobs-per-client=64
            - --grace-seconds=30
            - --lease-seconds=15
          ports:
            - name: grpc
              containerPort: 50051
            - name: metrics
              containerPort: 9100
          resources:
            requests:
              cpu: "2"
              memory: 2Gi
            limits:
              cpu: "2"
              memory: 6Gi
          startupProbe:
            grpc:
              port: 50051
            periodSeconds: 2
            failureThreshold: 60
          readinessProbe:
            grpc:
              port: 50051
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            grpc:
              port: 50051
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 3
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: scratch
              mountPath: /var/lib/isocorr
      volumes:
        # Uploads are spooled here while they arrive (bounded by --max-uploads-mb); nothing
        # that must survive the pod.
        - name: scratch
          emptyDir:
            sizeLimit: 2Gi
