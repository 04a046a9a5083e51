# A swarmfind sweep as a Kubernetes Indexed Job: completion index I (0-based)
# runs shard I+1 of N into /data/sweep/shard-(I+1) on a shared volume. When the
# Job is complete, deploy/k8s/merge-job.yaml merges the shards:
#
#   kubectl apply -f deploy/k8s/sweep-job.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/swarmfind-sweep
#   kubectl apply -f deploy/k8s/merge-job.yaml
#   kubectl wait --for=condition=complete --timeout=1h job/swarmfind-sweep-merge
#   # the table: /data/sweep/merged/sweep.csv on the volume
#
# N appears three times and must agree: `completions`, `parallelism` (or less,
# to run fewer shards at once) and SHARDS (here and in merge-job.yaml).
# The image must hold the `swarmfind` binary on PATH and the scenarios at
# /opt/swarmfind/scenarios (the sweep file below names its base absolutely).
# A pod that fails or is evicted is replaced and resumes: `swarmfind sweep`
# skips the runs its shard directory already holds.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: swarmfind-sweep-data
spec:
  accessModes: [ReadWriteMany]   # every shard pod mounts it at once
  resources:
    requests:
      storage: 10Gi
---
apiVersion: v1
kind: ConfigMap
metadata:
  name: swarmfind-sweep-file
data:
  sweep.toml: |
    base = "/opt/swarmfind/scenarios/paper_fig8_9.toml"
    seeds = [1, 2, 3, 4, 5, 6, 7, 8]
    backend = "rapier"
    [grid]
    "params.link.k3" = [1.2, 1.5, 1.8]
    "params.target.gain" = [1.2, 1.6, 2.0, 2.4]
    initial_jitter = [2.0]
    duration = [600.0]
---
apiVersion: batch/v1
kind: Job
metadata:
  name: swarmfind-sweep
spec:
  completionMode: Indexed
  completions: 8        # N shards
  parallelism: 8        # shards at once
  backoffLimitPerIndex: 3   # retries per shard (Kubernetes >= 1.29; else use backoffLimit)
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: swarmfind:0.1.0      # your image (see above)
          env:
            - name: SHARDS
              value: "8"              # = completions
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -e
              k=$((JOB_COMPLETION_INDEX + 1))
              exec swarmfind sweep /etc/swarmfind/sweep.toml \
                --out "/data/sweep/shard-$k" --shard "$k/$SHARDS" --jobs 2 --quiet
          resources:
            requests:
              cpu: "2"
              memory: 1Gi
            limits:
              memory: 2Gi
          volumeMounts:
            - name: data
              mountPath: /data
            - name: sweep-file
              mountPath: /etc/swarmfind
              readOnly: true
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: swarmfind-sweep-data
        - name: sweep-file
          configMap:
            name: swarmfind-sweep-file
