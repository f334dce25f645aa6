# Sprout workers on Kubernetes: a Deployment of stateless pods, one job slot each, connected to the coordinator's
# Service (docker/k8s/coordinator.yaml). Scale with `kubectl scale deployment/sprout-worker --replicas=N`; a pod
# that is stopped gets SIGTERM and hands its job back within 5 s, and the coordinator leases it again.
# CURVE keys come from the Secret "sprout-curve" (docker/README.md; the options --curve-server-key and
# --curve-secret: README.md, "Across machines: CURVE"). All replicas share one worker key pair (worker.key, and worker.pub in the
# coordinator's authorized/).
#
# Sizing, per job: about 1 core (a job is one thread in its own runner process); memory up to ~350 MB for
# Half-Cheetah DDPG with a full replay buffer and up to ~830 MB for Humanoid. The requests below fit Half-Cheetah
# and the limit fits Humanoid; for Humanoid sweeps set requests.memory to 1Gi too, so that the scheduler does not
# put more pods on a node than its memory holds. With --slots N, multiply cpu and memory by N.
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: sprout-worker
  labels:
    app.kubernetes.io/name: sprout-worker
    app.kubernetes.io/part-of: sprout
spec:
  replicas: 4
  selector:
    matchLabels:
      app.kubernetes.io/name: sprout-worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: sprout-worker
        app.kubernetes.io/part-of: sprout
    spec:
      automountServiceAccountToken: false
      # The worker hands its jobs back within 5 s of SIGTERM ; this leaves room.
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      # The image is built for one x86-64 level (SPROUT_ISA, x86-64-v3 by default: AVX2 and FMA). Where Node
      # Feature Discovery runs, a nodeSelector on feature.node.kubernetes.io/cpu-cpuid.AVX2: "true" keeps the pods
      # off older CPUs.
      nodeSelector:
        kubernetes.io/arch: amd64
      containers:
        - name: worker
          # Push docker/worker.Dockerfile's image to your registry and name it here.
          image: sprout-worker:0.1.0
          imagePullPolicy: IfNotPresent
          args:
            - connect
            - tcp://sprout-coordinator:5555
            # Explicit: the default is the node's core count, whatever the pod's CPU limit.
            - --slots
            - "1"
            - --curve-server-key
            - /keys/coordinator.pub
            - --curve-secret
            - /keys/worker.key
          resources:
            requests:
              cpu: "1"
              memory: 512Mi
            limits:
              cpu: "1"
              memory: 1Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: keys
              mountPath: /keys
              readOnly: true
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: keys
          secret:
            secretName: sprout-curve
            # 0440: readable by the owner (root) and the fsGroup (10001) only.
            defaultMode: 288
            items:
              - key: coordinator.pub
                path: coordinator.pub
              - key: worker.key
                path: worker.key
        - name: tmp
          emptyDir: {}
