# One shard of the what-if sweep per index of an Indexed Job: index i (from 0) runs
# `--shard i+1/16` into /results/whatif-bits-i on a shared volume. `$$` is Kubernetes'
# escape for `$`, so the shell sees `$((JOB_COMPLETION_INDEX + 1))`; completions and the
# shard count after `/` must agree (deploy/kubernetes/check_manifests.py checks that).
# backoffLimitPerIndex needs Kubernetes 1.29 or newer; drop it on older clusters. A
# retried pod resumes its shard from the partial file on the volume.
apiVersion: batch/v1
kind: Job
metadata:
  name: whatif-bits
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sweep
          image: registry.example.org/imubench:0.1.0
          resources: { requests: { cpu: "4" } }
          env:
            - { name: RAYON_NUM_THREADS, value: "4" }
          command: ["/bin/sh", "-c"]
          args:
            - >-
              imubench sweep /scenarios/whatif-bits.toml --trials 1000 --quiet
              --shard $$((JOB_COMPLETION_INDEX + 1))/16
              --out /results/whatif-bits-$JOB_COMPLETION_INDEX
          volumeMounts:
            - { name: results, mountPath: /results }
      volumes:
        - name: results
          persistentVolumeClaim: { claimName: sweep-results }
