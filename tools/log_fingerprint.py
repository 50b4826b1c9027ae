#!/usr/bin/env python3
"""Fingerprints of the shipped scenarios' logs, without the timing columns.

Flies every scenario under `scenarios/` with the given `subt` binary (seed of the scenario
file), drops the columns that measure time on this machine (`solve_us`, `solve_cpu_us`) and
prints one SHA-256 per scenario. Two builds that fly bitwise the same print the same lines:

    python3 tools/log_fingerprint.py target/release/subt > /tmp/before.txt
    # ... change the code, rebuild ...
    python3 tools/log_fingerprint.py target/release/subt | diff /tmp/before.txt -

`docs/log_fingerprints.txt` holds the fingerprints of main (regenerate it with
`python3 tools/log_fingerprint.py target/release/subt > docs/log_fingerprints.txt` when a
change is meant to change the flights, and say so in the commit).
"""
import csv
import hashlib
import io
import pathlib
import subprocess
import sys
import tempfile

TIMING_COLUMNS = {"solve_us", "solve_cpu_us"}


def fingerprint(log_path: pathlib.Path) -> str:
    with open(log_path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    keep = [i for i, name in enumerate(header) if name not in TIMING_COLUMNS]
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    for row in rows:
        w.writerow([row[i] for i in keep])
    return hashlib.sha256(out.getvalue().encode()).hexdigest()


def main() -> int:
    subt = sys.argv[1] if len(sys.argv) > 1 else "target/release/subt"
    root = pathlib.Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as tmp:
        for scenario in sorted((root / "scenarios").glob("*.toml")):
            out = pathlib.Path(tmp) / scenario.stem
            subprocess.run(
                [subt, "sim", "--scenario", str(scenario), "--out", str(out), "--quiet"],
                check=True,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            print(f"{scenario.stem} {fingerprint(out / 'log.csv')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
