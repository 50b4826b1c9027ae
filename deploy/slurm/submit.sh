#!/bin/bash
# Submits the campaign array and its merge, which starts when every task succeeded.
# Usage: deploy/slurm/submit.sh   (SUBT_CAMPAIGN_DIR, SUBT_SEEDS, SUBT_SCENARIOS,
# SUBT_RANDOM_TUNNELS, SUBT_CAMPAIGN_ARGS and SUBT are passed on to the jobs)
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
array=$(sbatch --parsable --export=ALL "$here/campaign.sbatch")
array=${array%%;*} # `JOBID;CLUSTER` on multi-cluster sites
merge=$(sbatch --parsable --export=ALL --dependency="afterok:$array" "$here/merge.sbatch")
echo "campaign array $array, merge $merge"
