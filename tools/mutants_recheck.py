#!/usr/bin/env python3
"""Re-checks survivors of a cargo-mutants run against the current tests, without re-running
the whole group: each listed mutant's diff (from `cargo mutants --list --json --diff`) is
applied to the tree, the given tests run, the diff reverted. Prints KILLED or MISSED per
mutant. Use it after writing tests for the survivors of `tools/mutants.sh`:

    tools/mutants_recheck.py target/mutants-out/navigator/mutants.out/missed.txt --lib latency

The tests run are subt-core's, unless the arguments name another package, e.g. the OpEn
backends' accuracy check: `tools/mutants_recheck.py MISSED -p subt-cli --test anchors_open`.
The tree must be clean (the diffs are applied in place and reverted after each test run).
"""
import json
import subprocess
import sys


def main() -> int:
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    missed_file, test_args = sys.argv[1], sys.argv[2:]
    if "--release" in test_args:
        # the tests always run with --release; cargo rejects it twice, and that failure
        # would read as every mutant killed
        print("--release is implied; leave it out of TEST_ARGS", file=sys.stderr)
        return 2
    # the tests are subt-core's unless the arguments name a package (`-p subt-cli --test X`)
    package = [] if {"-p", "--package"} & set(test_args) else ["-p", "subt-core"]
    names = [line.strip() for line in open(missed_file) if line.strip()]
    mutants = {}
    for path in sorted({n.split(":")[0] for n in names}):
        listing = subprocess.run(
            ["cargo", "mutants", "--package", "subt-core", "--file", path, "--list", "--json", "--diff"],
            capture_output=True, text=True, check=True,
        ).stdout
        mutants.update({m["name"]: m for m in json.loads(listing)})
    test_cmd = ["cargo", "test", "--release", "-q"] + package + test_args
    # the unmutated tree must pass first: a wrong test name or a failing test would make
    # every mutant read as killed
    base = subprocess.run(test_cmd, capture_output=True, text=True)
    if base.returncode != 0:
        print(f"the unmutated tree fails {' '.join(test_cmd)}:\n{base.stderr}", file=sys.stderr)
        return 2
    missed = 0
    for name in names:
        m = mutants.get(name)
        if m is None:
            print("NOT FOUND (the file changed since the run?)", name)
            continue
        lines = m["diff"].split("\n")
        lines[1] = "+++ " + m["file"]
        diff = "\n".join(lines) + "\n"
        subprocess.run(["patch", "-p0", "-s"], input=diff, text=True, check=True)
        try:
            r = subprocess.run(test_cmd, capture_output=True, text=True)
        finally:
            subprocess.run(["patch", "-p0", "-R", "-s"], input=diff, text=True, check=True)
        if r.returncode not in (0, 101):
            # 101: a test failed (or the mutant does not build); anything else is cargo
            # refusing the command, which says nothing about the mutant
            print(f"cargo failed ({r.returncode}), not a verdict:\n{r.stderr}", file=sys.stderr)
            return 2
        killed = r.returncode != 0
        missed += not killed
        print("KILLED" if killed else "MISSED", name, flush=True)
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
