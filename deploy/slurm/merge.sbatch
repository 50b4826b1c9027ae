#!/bin/bash
# Merges the shards of deploy/slurm/campaign.sbatch into one table and figure
# ($OUT/merged/campaign.csv, .md, .png, .svg). Run it after the array:
#   sbatch --dependency=afterok:ARRAY_JOB_ID deploy/slurm/merge.sbatch
#SBATCH --job-name=subt-campaign-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=00:30:00
#SBATCH --output=subt-campaign-merge-%j.log
set -euo pipefail
OUT=${SUBT_CAMPAIGN_DIR:-$PWD/campaign}
"${SUBT:-subt}" campaign merge "$OUT"/shard-* --out "$OUT/merged"
