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
      # --shutdown-grace (10 s) for the requests in flight + 5 s margin for the exit.
      terminationGracePeriodSeconds: 15
      containers:
        - name: chaindyn
          image: chaindyn:latest
          args: ["--host", "0.0.0.0", "--port", "8080", "--threads", "64", "--shutdown-grace", "10"]
          ports:
            - {name: http, containerPort: 8080}
          env:
            - {name: LP_NUM_THREADS, value: "1"}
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
