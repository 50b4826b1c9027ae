# Merges the shards of deploy/k8s/campaign-job.yaml (after it completed) into
# /campaign/merged/campaign.csv, .md, .png and .svg on the same volume.
apiVersion: batch/v1
kind: Job
metadata:
  name: subt-campaign-merge
spec:
  backoffLimit: 1
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: subt-nmpc:latest
          command: ["sh", "-c", "subt campaign merge /campaign/shard-* --out /campaign/merged"]
          volumeMounts:
            - { name: campaign, mountPath: /campaign }
      volumes:
        - name: campaign
          persistentVolumeClaim: { claimName: subt-campaign }
