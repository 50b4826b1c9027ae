#!/usr/bin/env python3
"""The README's table "All-around planes on the SubT worlds": flies the three shipped SubT
scenarios (the loop of simple_tunnel_02, the lava tube and the straight cave) over seeds
1..N in the shipped `planes` mode and in the paper's `paper-axes` mode (the same file with
`[controller.perception]` replaced by `mode = "paper-axes"` and no 3D lidar: the paper's
five axes from the 2D scan), and prints one markdown row per world and mode with the range
over the seeds of each metric of `metrics.json`.

    cargo build --release --bin subt
    python3 tools/planes_table.py [--seeds 8] [--jobs 2] [--out /tmp/planes_table]

Standard library only; every run's directory is kept under --out (log.csv, metrics.json,
figures) so a row can be looked at.
"""

import argparse
import concurrent.futures
import json
import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
SCENARIOS = [
    ("subt_simple_tunnel_loop", "`simple_tunnel_02`, the whole loop (route hints)", "2D"),
    ("subt_indian_tunnel_3d", "`indian_tunnel` (lava tube)", "3D (OS0-32-like)"),
    ("subt_cave_straight_3d", "`cave_straight_80m`", "3D (OS0-32-like)"),
]


def paper_axes(text: str) -> str:
    """The scenario with the paper's perception: `[controller.perception]` (to the next
    section) replaced, the 3D lidar switched off."""
    text = re.sub(r"\[controller\.perception\][^\[]*", "", text)
    text = re.sub(r"(\[sensors\.lidar3d\]\s*\n)enabled\s*=\s*true", r"\1enabled = false", text)
    return text + '\n[controller.perception]\nmode = "paper-axes"\n'


def fly(binary: pathlib.Path, scenario: pathlib.Path, seed: int, out: pathlib.Path) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    cmd = [str(binary), "sim", "--scenario", str(scenario), "--seed", str(seed), "--out", str(out), "--quiet"]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({done.returncode}):\n{done.stderr[-2000:]}")
    return json.loads((out / "metrics.json").read_text())


def span(values, fmt="{:.3f}") -> str:
    lo, hi = min(values), max(values)
    return fmt.format(lo) if fmt.format(lo) == fmt.format(hi) else f"{fmt.format(lo)}-{fmt.format(hi)}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("/tmp/planes_table"))
    ap.add_argument("--binary", type=pathlib.Path, default=ROOT / "target/release/subt")
    args = ap.parse_args()
    if not args.binary.exists():
        print(f"{args.binary} is missing: cargo build --release --bin subt", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    runs = []
    for name, _, _ in SCENARIOS:
        shipped = (ROOT / "scenarios" / f"{name}.toml").read_text()
        for mode, text in (("planes", shipped), ("paper-axes", paper_axes(shipped))):
            path = args.out / f"{name}.{mode}.toml"
            path.write_text(text)
            runs += [(name, mode, path, seed) for seed in range(1, args.seeds + 1)]
    results = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = {
            pool.submit(fly, args.binary, path, seed, args.out / f"{name}.{mode}.seed{seed}"): (name, mode, seed)
            for name, mode, path, seed in runs
        }
        for k, f in enumerate(concurrent.futures.as_completed(futures), 1):
            key = futures[f]
            results[key] = f.result()
            m = results[key]
            print(
                f"[{k}/{len(runs)}] {key[0]} {key[1]} seed {key[2]}: collided {m['collided']}, "
                f"nearest {m['min_clearance_m']:.3f} m, wall {m['min_wall_clearance_m']:.3f} m",
                file=sys.stderr,
            )
    print("| world | mode, lidar | collisions | nearest surface [m] | nearest wall or roof [m] | mean speed [m/s] | step CPU median / p99.9 [us] |")
    print("|---|---|--:|--:|--:|--:|--:|")
    for name, label, lidar in SCENARIOS:
        for mode in ("planes", "paper-axes"):
            ms = [results[(name, mode, s)] for s in range(1, args.seeds + 1)]
            cpu = [m["solver_cpu_us"] for m in ms]
            print(
                f"| {label} | {mode}, {lidar if mode == 'planes' else '2D'} "
                f"| {sum(m['collided'] for m in ms)} / {len(ms)} "
                f"| {span([m['min_clearance_m'] for m in ms])} "
                f"| {span([m['min_wall_clearance_m'] for m in ms])} "
                f"| {span([m['mean_speed_mps'] for m in ms], '{:.2f}')} "
                f"| {span([c['median'] for c in cpu], '{:.0f}')} / {span([c['p999'] for c in cpu], '{:.0f}')} |"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
