# The merge step after k8s-sweep-job.yaml: /results/paper/merged/runs.csv and
# summary.json, byte for byte what one unsharded sweep writes (it fails if a
# shard is missing).
apiVersion: batch/v1
kind: Job
metadata:
  name: vskye-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: REGISTRY/vskye-viz:latest
          command:
            - sh
            - -c
            - vskye-viz sweep merge /results/paper/shard-* --out /results/paper/merged
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: vskye-results
