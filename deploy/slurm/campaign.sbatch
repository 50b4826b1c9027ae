#!/bin/bash
# One shard of a subt campaign per task of a Slurm job array. `subt campaign` without
# --shard takes its shard from SLURM_ARRAY_TASK_ID / _MIN / _MAX / _STEP / _COUNT (the array
# may start at any index; `--array=A-B[:S]`, one range), so every task runs the same line.
# Submit with deploy/slurm/submit.sh (this array, then the merge after it), or by hand:
#   sbatch deploy/slurm/campaign.sbatch
# Change the --array size to change the number of shards; nothing else needs to change.
#SBATCH --job-name=subt-campaign
#SBATCH --array=1-8
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=04:00:00
#SBATCH --output=subt-campaign-%A_%a.log
set -euo pipefail

# Where the shards go (a file system every node sees); `subt` must be on PATH
# (`cargo install --path crates/subt-cli` or a copy of target/release/subt).
OUT=${SUBT_CAMPAIGN_DIR:-$PWD/campaign}
SUBT=${SUBT:-subt}

# More flags in SUBT_CAMPAIGN_ARGS (split at spaces), e.g. issue 11's fault campaign:
#   SUBT_SCENARIOS=subt_simple_tunnel_loop SUBT_RANDOM_TUNNELS=600 SUBT_SEEDS=3 \
#   SUBT_CAMPAIGN_ARGS="--faults random --tunnel-widths 2.5,6 --floor-start \
#     --blockage-probability 0.3 --full-blockage-fraction 0.2" deploy/slurm/submit.sh
# An interrupted or requeued task skips the runs it already finished (metrics.json).
# shellcheck disable=SC2086 # SUBT_CAMPAIGN_ARGS is a list of flags
"$SUBT" campaign \
  --seeds "${SUBT_SEEDS:-100}" \
  --scenarios "${SUBT_SCENARIOS:-paper_tunnel_6x4,paper_s_tunnel_3p5x3,paper_blockage_return}" \
  --random-tunnels "${SUBT_RANDOM_TUNNELS:-0}" \
  ${SUBT_CAMPAIGN_ARGS:-} \
  --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --quiet \
  --out "$OUT/shard-$SLURM_ARRAY_TASK_ID"
