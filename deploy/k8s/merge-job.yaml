# Merges the shards of deploy/k8s/sweep-job.yaml into /data/sweep/merged
# (sweep.csv, sweep.json, aggregate.csv). Apply it once that Job is complete:
#
#   kubectl wait --for=condition=complete --timeout=24h job/swarmfind-sweep
#   kubectl apply -f deploy/k8s/merge-job.yaml
#
# The merge refuses (exit code 2, the reason in its log) if a shard is missing
# or unfinished, or belongs to another sweep.
apiVersion: batch/v1
kind: Job
metadata:
  name: swarmfind-sweep-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: swarmfind:0.1.0
          env:
            - name: SHARDS
              value: "8"              # = completions of the sweep Job
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -e
              dirs=""
              k=1
              while [ "$k" -le "$SHARDS" ]; do
                dirs="$dirs /data/sweep/shard-$k"
                k=$((k + 1))
              done
              exec swarmfind merge /data/sweep/merged $dirs
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: swarmfind-sweep-data
