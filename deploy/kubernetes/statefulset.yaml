# A StatefulSet of isocorr daemons, each with its own persistent volume (job database, meshes).
# Each daemon's --server-id is its pod name, so job ids name the pod that holds them.
# Sizing (docs/deploy.md): memory limit >= workers x --max-job-memory-mb + --cache-mb + 0.5 GiB.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: isocorr
  labels:
    app.kubernetes.io/name: isocorr
spec:
  serviceName: isocorr
  replicas: 3
  podManagementPolicy: Parallel
  selector:
    matchLabels:
      app.kubernetes.io/name: isocorr
  template:
    metadata:
      labels:
        app.kubernetes.io/name: isocorr
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9100"
        prometheus.io/path: /metrics
    spec:
      # The daemon's drain (--grace-seconds 30) plus its 0.5 s call shutdown, with room to spare.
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
            - name: POD_NAME
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
          args:
            - --listen=0.0.0.0:50051
            - --data-dir=/var/lib/isocorr
            - --metrics-listen=0.0.0.0:9100
            - --server-id=$(POD_NAME)
            - --workers=2
            - --cache-mb=1024
            - --max-job-memory-mb=2048
            - --queue-size=256
            - --max-jobs-per-client=64
            - --grace-seconds=30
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
            - name: data
              mountPath: /var/lib/isocorr
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 20Gi
