# A campaign on Kubernetes: an Indexed Job of 8 shards writing to a shared
# volume, then a Job that merges them.
#
#   docker build -f deploy/Dockerfile -t REGISTRY/vskye-viz:latest . && docker push REGISTRY/vskye-viz:latest
#   kubectl apply -f deploy/k8s-sweep-job.yaml        # PVC + the sweep Job
#   kubectl wait --for=condition=complete job/vskye-sweep --timeout=1h
#   kubectl apply -f deploy/k8s-merge-job.yaml        # the merge Job
#
# Pod i (JOB_COMPLETION_INDEX = i) flies the runs with run % 8 == i
# (`--shard i+1/8`). Change `completions`/`parallelism` and the `8` passed
# to run-shard.sh together; the merged table does not depend on them.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: vskye-results
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: vskye-sweep
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sweep
          image: REGISTRY/vskye-viz:latest
          # JOB_COMPLETION_INDEX is set by Kubernetes in Indexed Jobs.
          command:
            - /opt/vskye-viz/deploy/run-shard.sh
            - "$(JOB_COMPLETION_INDEX)"
            - "8"
            - /opt/vskye-viz/campaigns/paper-dispersions.toml
            - /results/paper
          resources:
            requests:
              cpu: "2"
              memory: 256Mi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: vskye-results
