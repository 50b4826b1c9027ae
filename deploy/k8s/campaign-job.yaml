# A subt campaign as a Kubernetes Indexed Job: one pod per shard. The Job controller sets
# JOB_COMPLETION_INDEX (0-based, 0..completions-1) in each pod; Kubernetes does not tell the
# pod the number of shards, so SUBT_CAMPAIGN_SHARDS must equal `completions` (change both
# together). `subt campaign` without --shard then runs shard INDEX+1 of SUBT_CAMPAIGN_SHARDS.
# A pod that fails is replaced with the same index and skips the runs already finished.
#
#   kubectl apply -f deploy/k8s/campaign-job.yaml
#   kubectl wait --for=condition=complete job/subt-campaign --timeout=24h
#   kubectl apply -f deploy/k8s/campaign-merge-job.yaml
#
# The image is any image with `subt` on PATH (e.g. built from `cargo install --path
# crates/subt-cli`); the claim `subt-campaign` is a ReadWriteMany volume shared by the pods.
apiVersion: batch/v1
kind: Job
metadata:
  name: subt-campaign
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 16 # retries over all indices
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: subt-nmpc:latest
          env:
            - name: SUBT_CAMPAIGN_SHARDS
              value: "8" # = spec.completions
          command: ["sh", "-c"]
          args:
            - >-
              subt campaign --seeds 100
              --scenarios paper_tunnel_6x4,paper_s_tunnel_3p5x3,paper_blockage_return
              --threads 4 --quiet
              --out /campaign/shard-$JOB_COMPLETION_INDEX
          resources:
            requests: { cpu: "4", memory: 4Gi }
            limits: { memory: 4Gi }
          volumeMounts:
            - { name: campaign, mountPath: /campaign }
      volumes:
        - name: campaign
          persistentVolumeClaim: { claimName: subt-campaign }
