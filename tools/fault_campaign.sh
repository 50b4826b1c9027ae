#!/usr/bin/env bash
# Issue 11's fault campaign in one command: 2000 flights over random tunnels (widths 2.5-6 m,
# bends, S-curves, junctions, rough walls, blockages) and the SubT meshes, with random fault
# mixes and seeds, the issue's fixed mix, and a no-fault baseline; then one merged table
# (OUT/campaign.md, section "Fault campaign") and the clearance histogram
# (OUT/campaign_clearance.png). Every run writes its scenario.toml: a failure replays with
# `subt sim --scenario OUT/<part>/runs/.../scenario.toml --out DIR`.
#
#   tools/fault_campaign.sh OUT                 # about 30 min on 2 cores
#   THREADS=8 SUBT=target/release/subt tools/fault_campaign.sh OUT
#   SCALE=10 tools/fault_campaign.sh OUT        # a tenth of the random part (200 flights)
#
# On a cluster, each part takes `--shard K/N` like any campaign (deploy/slurm, deploy/k8s).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
out="${1:?usage: tools/fault_campaign.sh OUT}"
subt="${SUBT:-target/release/subt}"
threads="${THREADS:-$(nproc)}"
scale="${SCALE:-1}"
[ -x "$subt" ] || cargo build --release --bin subt
run() { nice -n 10 "$subt" campaign --quiet --threads "$threads" "$@"; }
t=(--tunnel-widths 2.5,6 --floor-start --blockage-probability 0.3 --full-blockage-fraction 0.2)
# 1800 random tunnels x random fault mixes (tunnels 1-600, seeds 1-3)
run --random-tunnels $((600 / scale)) --seeds 3 "${t[@]}" --faults random --out "$out/random"
# 100 random tunnels with the issue's fixed mix (no blockage: the target is about the mix)
run --random-tunnels $((100 / scale)) --seeds 1 --tunnel-widths 2.5,6 --floor-start --faults issue-mix --out "$out/issue"
# the SubT meshes with random mixes (the 3D lidar is slow: few seeds)
run --scenarios subt_simple_tunnel_loop,subt_tile_network --seeds $((20 / scale > 0 ? 20 / scale : 1)) --faults random --out "$out/subt"
run --scenarios subt_cave_straight_3d,subt_indian_tunnel_3d --seeds $((5 / scale > 0 ? 5 / scale : 1)) --faults random --out "$out/subt3d"
# the same kind of random tunnels without faults (the table's baseline)
run --random-tunnels $((50 / scale)) --seeds 1 "${t[@]}" --faults none --out "$out/none"
"$subt" campaign merge "$out/random" "$out/issue" "$out/subt" "$out/subt3d" "$out/none" --out "$out"
