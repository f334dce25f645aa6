# The Sprout coordinator on Kubernetes: a StatefulSet of exactly one pod (one process owns the SQLite database),
# its database on a PersistentVolumeClaim, and a Service that the workers connect to (tcp://sprout-coordinator:5555).
# CURVE keys come from the Secret "sprout-curve" (docker/README.md shows how to make it from `sprout keygen` files).
# The --curve-secret and --authorized-keys options: README.md, "Across machines: CURVE".
#
#   kubectl apply -f docker/k8s/coordinator.yaml -f docker/k8s/workers.yaml
---
apiVersion: v1
kind: Service
metadata:
  name: sprout-coordinator
  labels:
    app.kubernetes.io/name: sprout-coordinator
    app.kubernetes.io/part-of: sprout
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: sprout-coordinator
  ports:
    - name: zmq
      port: 5555
      targetPort: zmq
      protocol: TCP
---
# The StatefulSet's governing Service (pod DNS); the workers use the ClusterIP Service above, whose address does
# not change when the pod is rescheduled.
apiVersion: v1
kind: Service
metadata:
  name: sprout-coordinator-headless
  labels:
    app.kubernetes.io/name: sprout-coordinator
    app.kubernetes.io/part-of: sprout
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: sprout-coordinator
  ports:
    - name: zmq
      port: 5555
      targetPort: zmq
      protocol: TCP
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: sprout-coordinator
  labels:
    app.kubernetes.io/name: sprout-coordinator
    app.kubernetes.io/part-of: sprout
spec:
  serviceName: sprout-coordinator-headless
  # Never more than 1: a StatefulSet stops the old pod before it starts the new one, so two coordinators never
  # write to the same database.
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: sprout-coordinator
  template:
    metadata:
      labels:
        app.kubernetes.io/name: sprout-coordinator
        app.kubernetes.io/part-of: sprout
    spec:
      automountServiceAccountToken: false
      # SIGTERM: the coordinator stops cleanly; workers keep their jobs through its restart (lease grace).
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        # The volume and the key files belong to the image's group (10001), so the non-root user can use them.
        fsGroup: 10001
        fsGroupChangePolicy: OnRootMismatch
        seccompProfile:
          type: RuntimeDefault
      nodeSelector:
        kubernetes.io/arch: amd64
      containers:
        - name: coordinator
          # Push docker/coordinator.Dockerfile's image to your registry and name it here.
          image: sprout-coordinator:0.1.0
          imagePullPolicy: IfNotPresent
          args:
            - serve
            - --db
            - /data/sprout.db
            - --bind
            - tcp://0.0.0.0:5555
            - --curve-secret
            - /keys/coordinator.key
            - --authorized-keys
            - /keys/authorized
          ports:
            - name: zmq
              containerPort: 5555
              protocol: TCP
          # Cheap: the port accepts TCP connections (a bare connection is dropped before any CURVE step).
          readinessProbe:
            tcpSocket:
              port: zmq
            periodSeconds: 10
          livenessProbe:
            tcpSocket:
              port: zmq
            initialDelaySeconds: 10
            periodSeconds: 30
            failureThreshold: 3
          resources:
            # One event loop and SQLite; `sprout figure` or a big `query` run in this pod take more memory.
            requests:
              cpu: 500m
              memory: 256Mi
            limits:
              memory: 1Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: data
              mountPath: /data
            - name: keys
              mountPath: /keys
              readOnly: true
            # SQLite's temporary files.
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: keys
          secret:
            secretName: sprout-curve
            # 0440: readable by the owner (root) and the fsGroup (10001) only.
            defaultMode: 288
            items:
              - key: coordinator.key
                path: coordinator.key
              # Every public key the coordinator admits, as authorized/*.pub (one item per key).
              - key: worker.pub
                path: authorized/worker.pub
              - key: client.pub
                path: authorized/client.pub
              # For `kubectl exec sprout-coordinator-0 -- sprout status --curve-server-key /keys/coordinator.pub
              # --curve-secret /keys/client.key` (and submit, cancel, retry, drain).
              - key: coordinator.pub
                path: coordinator.pub
              - key: client.key
                path: client.key
        - name: tmp
          emptyDir: {}
  volumeClaimTemplates:
    - metadata:
        name: data
        labels:
          app.kubernetes.io/name: sprout-coordinator
          app.kubernetes.io/part-of: sprout
      spec:
        # Local or block storage (SQLite's WAL needs it): not NFS, not a ReadWriteMany file system.
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 10Gi
