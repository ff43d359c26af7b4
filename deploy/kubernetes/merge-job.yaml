# Joins the shards of sweep-job.yaml once every index has completed
# (`kubectl wait --for=condition=complete job/whatif-bits`, then `kubectl apply -f` this):
# `imubench merge` refuses a missing or doubled (setting, trial), so an incomplete sweep
# fails here rather than giving a short result.
apiVersion: batch/v1
kind: Job
metadata:
  name: whatif-bits-merge
spec:
  completions: 1
  backoffLimit: 1
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: registry.example.org/imubench:0.1.0
          command: ["/bin/sh", "-c"]
          args:
            - >-
              imubench merge /results/whatif-bits-* --out /results/sweep-whatif-bits --force
          volumeMounts:
            - { name: results, mountPath: /results }
      volumes:
        - name: results
          persistentVolumeClaim: { claimName: sweep-results }
