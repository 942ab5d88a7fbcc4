# Kubernetes: Deployment + Service + HorizontalPodAutoscaler + PersistentVolumeClaim.
#   kubectl apply -f deploy/k8s/chaindyn.yaml
# The data volume must be ReadWriteMany (NFS, CephFS, EFS, Filestore...) so every replica sees
# the same uploaded robots and simulation results; the pods are otherwise stateless.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: chaindyn-data
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 20Gi
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: chaindyn
  labels: {app: chaindyn}
spec:
  replicas: 2
  selector:
    matchLabels: {app: chaindyn}
  template:
    metadata:
      labels: {app: chaindyn}
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        fsGroup: 10001
      # SIGTERM: the server stops accepting and finishes in-flight requests for up to its
      # shutdown grace (10 s by default), then exits; 15 s leaves 5 s of margin before SIGKILL.
      # Raise both together (CHAINDYN_SHUTDOWN_GRACE + this) for long renders.
      terminationGracePeriodSeconds: 15
      containers:
        - name: chaindyn
          image: chaindyn:latest
          # Configured by environment (the image has no CMD; args would be flags and win).
          # CHAINDYN_PORT must match containerPort: the image's HEALTHCHECK and the probes use it.
          env:
            - {name: CHAINDYN_PORT, value: "8080"}
            - {name: CHAINDYN_THREADS, value: "64"}
            - {name: CHAINDYN_SHUTDOWN_GRACE, value: "10"}
            - {name: LP_NUM_THREADS, value: "1"}
            # One renderer process (~100 MB each) per core of the CPU limit below.
            - {name: CHAINDYN_RENDER_PROCESSES, value: "2"}
          ports:
            - {name: http, containerPort: 8080}
          resources:
            requests: {cpu: "1", memory: 512Mi}
            limits: {cpu: "2", memory: 2Gi}
          readinessProbe:
            httpGet: {path: /healthz, port: http}
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            httpGet: {path: /healthz, port: http}
            initialDelaySeconds: 5
            periodSeconds: 10
            failureThreshold: 3
          volumeMounts:
            - {name: data, mountPath: /var/lib/chaindyn/data}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: chaindyn-data}
---
apiVersion: v1
kind: Service
metadata:
  name: chaindyn
spec:
  selector: {app: chaindyn}
  ports:
    - {name: http, port: 80, targetPort: http}
---
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: chaindyn
spec:
  scaleTargetRef: {apiVersion: apps/v1, kind: Deployment, name: chaindyn}
  minReplicas: 2
  maxReplicas: 20
  metrics:
    - type: Resource
      resource:
        name: cpu
        target: {type: Utilization, averageUtilization: 70}
