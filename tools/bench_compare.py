#!/usr/bin/env python3
"""Merges solver benchmarks into one markdown table, every answer re-checked with ocp_eval.

    python3 tools/bench_compare.py [INPUT ...] [--output table.md] [--modes cold,warm]

INPUT is a file or a folder (its *.json); with no INPUT: target/bench/subt.json (when present)
and target/open-ref/out/*.json. The kind of each file is detected from its content; one loader
function per kind (adapt those when a schema changes):

  subt bench   `subt bench --output F`:  {"cpu", "backends": [{"name", "solver", "modes":
               {"cold": [RECORD...], "warm": [RECORD...]}}]}             -> load_subt_bench
  subt solve   `subt solve --output F`:  {"solver", "results": [RECORD...]}  -> load_subt_solve
               (mode "cold", or "warm" when the ids end in "+1"; name from solver.name/backend
               or the file name)
  OpEn bench   the anchors' open/bench part, out/<variant>.json (tools/open_ref/run.sh):
               {"variant", "cpu", "loadavg_before", "loadavg_after", "records": [{"id", "rec":
               {"cold": {...}, "warm": {...}, ...}}]}                    -> load_open_bench

RECORD = {"id", "status", "u", "cost", "max_violation", "iterations", "solve_time_us"} (the
`subt solve` result format). OpEn records are mapped onto it: status = OpEn's exit status,
cost = OpEn's own reported cost, max_violation = the bench's rollout, iterations = inner
(PANOC) iterations, time = median of the bench's repeats.

Modes: `cold` = instances.json from hover; `warm` = instances_next.json from the shifted
previous solution (OpEn: its own cold solution shifted; ALM multipliers shifted too). Which
instance set a record belongs to is decided by its id (successor ids end in "+1").

"ok" uses the criteria of tools/check_solutions.py (recomputed with data/anchors/ocp_eval.py):
feasible instances gap <= 1e-4, violation <= 1e-4 m, box; infeasible ones status
"infeasible" (OpEn never reports that, so its infeasible answers are never ok); reported cost
and violation equal to the recomputed ones (1e-9). Standard library only.
"""
import argparse
import glob
import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import check_solutions as CS  # noqa: E402

ANCHORS = CS.ANCHORS
DEFAULT_INPUTS = [os.path.join(REPO, "target", "bench", "subt.json"),
                  os.path.join(REPO, "target", "open-ref", "out")]


class Series:
    """One solver in one mode: normalised records plus where they came from."""

    def __init__(self, solver, mode, records, source, meta=None):
        self.solver, self.mode, self.records, self.source = solver, mode, records, source
        self.meta = meta or {}


# ---- one loader per input kind --------------------------------------------------------------
def load_subt_bench(doc, path):
    """`subt bench --output` file."""
    out = []
    cpu = doc.get("cpu")
    for b in doc.get("backends", []):
        name = b.get("name") or b.get("backend") or "?"
        modes = b.get("modes", {})
        if isinstance(modes, list):  # tolerate [{"mode": "cold", "results": [...]}, ...]
            modes = {m.get("mode", m.get("name", "?")): m.get("results", m.get("records", []))
                     for m in modes}
        for mode, recs in modes.items():
            if isinstance(recs, dict):  # tolerate {"results": [...], ...}
                recs = recs.get("results", recs.get("records", []))
            meta = {"cpu": cpu, "solver": b.get("solver"), "loadavg": doc.get("loadavg",
                    b.get("loadavg"))}
            out.append(Series("subt/" + name, mode, [normalise_subt(r) for r in recs], path, meta))
    return out


def load_subt_solve(doc, path):
    """`subt solve --output` file (one backend, one mode)."""
    recs = [normalise_subt(r) for r in doc.get("results", [])]
    solver = doc.get("solver") or {}
    name = None
    if isinstance(solver, dict):
        name = solver.get("name") or solver.get("backend") or solver.get("kind")
    name = name or os.path.splitext(os.path.basename(path))[0]
    ids = [r["id"] for r in recs if isinstance(r.get("id"), str)]
    mode = doc.get("mode") or ("warm" if ids and all(i.endswith("+1") for i in ids) else "cold")
    return [Series("subt/" + str(name), mode, recs, path, {"solver": solver, "cpu": doc.get("cpu")})]


def normalise_subt(r):
    """A subt RECORD; field aliases accepted so small schema changes do not break the merge."""
    g = r.get
    t = g("solve_time_us")
    if t is None and g("solve_time_s") is not None:
        t = 1e6 * g("solve_time_s")
    if t is None and g("solve_time_ms") is not None:
        t = 1e3 * g("solve_time_ms")
    return {"id": g("id"), "status": g("status"), "u": g("u"),
            "cost": g("cost", g("J")), "max_violation": g("max_violation", g("max_viol")),
            "iterations": g("iterations", g("iters")), "solve_time_us": t}


def load_open_bench(doc, path):
    """One part of the anchors' OpEn bench (out/<variant>.json)."""
    variant = doc.get("variant") or os.path.splitext(os.path.basename(path))[0]
    meta = {"cpu": doc.get("cpu"), "loadavg_before": doc.get("loadavg_before"),
            "loadavg_after": doc.get("loadavg_after"), "wall_s": doc.get("wall_s"),
            "max_reps": doc.get("max_reps")}
    by_mode = {}
    for entry in doc.get("records", []):
        base = entry["id"]
        for mode, s in entry.get("rec", {}).items():
            rid = base if mode == "cold" else base + "+1"
            by_mode.setdefault(mode, []).append(normalise_open(rid, s))
    return [Series("opengen/" + variant, mode, recs, path, meta) for mode, recs in by_mode.items()]


def normalise_open(rid, s):
    t = s.get("t_med_s")
    return {"id": rid, "status": s.get("exit"), "u": s.get("u"),
            # OpEn's own cost where it reports one (errors do not): checked against ocp_eval
            "cost": s.get("J_solver", s.get("J")), "max_violation": s.get("max_viol"),
            "iterations": s.get("inner"), "outer": s.get("outer"),
            "solve_time_us": None if t is None else 1e6 * t}


def detect_and_load(path):
    with open(path) as fh:
        doc = json.load(fh)
    if isinstance(doc, dict) and "backends" in doc:
        return load_subt_bench(doc, path)
    if isinstance(doc, dict) and "records" in doc and "variant" in doc:
        return load_open_bench(doc, path)
    if isinstance(doc, dict) and isinstance(doc.get("results"), list) and \
            (not doc["results"] or "variants" not in doc["results"][0]):
        return load_subt_solve(doc, path)
    raise ValueError("%s: unknown format (keys: %s)" % (path, ", ".join(sorted(doc)[:8])
                                                         if isinstance(doc, dict) else type(doc)))


def expand(inputs, explicit):
    files = []
    for p in inputs:
        if os.path.isdir(p):
            files += sorted(f for f in glob.glob(os.path.join(p, "*.json")))
        elif os.path.exists(p):
            files.append(p)
        elif explicit:
            raise SystemExit("no such input: %s" % p)
    return files


# ---- statistics and formatting ----------------------------------------------------------------
# Quantiles by nearest rank, the rule of `subt bench` and the run metrics (check_solutions.quantile).
pct = CS.quantile


def fmt_time(us):
    if us is None:
        return "-"
    if us < 1e3:
        return "%.0f µs" % us if us >= 100 else "%.1f µs" % us
    if us < 1e6:
        return "%.2f ms" % (us / 1e3) if us < 1e4 else "%.1f ms" % (us / 1e3)
    return "%.2f s" % (us / 1e6)


def fmt_e(x):
    return "-" if x is None else "%.1e" % x


def cpu_model():
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"


def n_cpus():
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count()


def loadavg():
    try:
        with open("/proc/loadavg") as fh:
            return " ".join(fh.read().split()[:3])
    except OSError:
        return "unknown"


class Sets:
    """The two instance sets and their references, by id."""

    def __init__(self, instances, instances_next, reference):
        self.inst, self.refs, self.rho = {}, {}, CS.DEFAULT_SOFT_RHO
        for path, nxt in ((instances, False), (instances_next, True)):
            for i in CS.load_instances(path):
                self.inst[i["id"]] = i
            refs, self.rho = CS.load_reference(reference, nxt)
            self.refs.update(refs)


def evaluate_series(series, sets):
    """Checks every record; returns the row statistics of the series."""
    recs = [r for r in series.records if isinstance(r.get("id"), str)]
    insts = [sets.inst[r["id"]] for r in recs if r["id"] in sets.inst]
    unknown = [r["id"] for r in recs if r["id"] not in sets.inst]
    checks, failures = CS.check_all(insts, sets.refs, recs, sets.rho)
    feas = [c for c in checks if c["feasible"]]
    infeas = [c for c in checks if not c["feasible"]]
    times = [r.get("solve_time_us") for r in recs]
    its = [r.get("iterations") for r in recs]
    its = [float(i) for i in its if isinstance(i, (int, float)) and not isinstance(i, bool)]
    set_name = "next" if recs and all(r["id"].endswith("+1") for r in recs) else "base"
    t_of = {r["id"]: r.get("solve_time_us") for r in recs}
    groups = {}
    for gname, pred in GROUPS:
        sel = [c for c in checks if pred(c, sets.refs[c["id"]])]
        ts = [t_of.get(c["id"]) for c in sel]
        groups[gname] = {"n": len(sel), "ok": sum(c["ok"] for c in sel), "t_med": pct(ts, 0.5),
                         "t_p90": pct(ts, 0.9), "t_max": pct(ts, 1.0)}
    return {
        "groups": groups,
        "n": len(recs), "ok": sum(c["ok"] for c in checks),
        "n_feas": len(feas), "ok_feas": sum(c["ok"] for c in feas),
        "n_infeas": len(infeas), "ok_infeas": sum(c["ok"] for c in infeas),
        "gap_worst": CS._worst(c["gap"] for c in feas),
        "viol_worst": CS._worst(c["viol"] for c in feas),
        "t_med": pct(times, 0.5), "t_p90": pct(times, 0.9), "t_p99": pct(times, 0.99),
        "t_max": pct(times, 1.0), "it_med": pct(its, 0.5),
        "unknown": unknown, "failures": failures, "set": set_name,
    }


MODE_ORDER = ["cold", "warm", "next_cold", "warm_c"]

# the second table: times per group of instances (reference status / active constraints)
GROUPS = [
    ("feasible", lambda c, ref: c["feasible"]),
    ("active", lambda c, ref: c["feasible"] and (ref.get("n_active") or 0) > 0),
    ("free+tunnel", lambda c, ref: c.get("category") in ("a_free", "b_tunnel")),
    ("infeasible", lambda c, ref: not c["feasible"]),
]


def build_table(series, sets, modes):
    rows = []
    for s in series:
        if modes and s.mode not in modes:
            continue
        rows.append((s, evaluate_series(s, sets)))
    # subt first, then solvers in the order given, modes in MODE_ORDER
    first = {}
    for s, _ in rows:
        first.setdefault(s.solver, len(first))
    rows.sort(key=lambda r: (not r[0].solver.startswith("subt/"), first[r[0].solver],
                             MODE_ORDER.index(r[0].mode) if r[0].mode in MODE_ORDER else 99))
    out = []
    out.append("CPU: %s (%s cores visible); load average now: %s; %s UTC" % (
        cpu_model(), n_cpus(), loadavg(), __import__("time").strftime("%Y-%m-%d %H:%M",
                                                                     __import__("time").gmtime())))
    out.append("")
    out.append("| solver | mode | n | ok | ok feasible | ok infeasible | worst gap (feas.) "
               "| worst viol (feas., m) | t median | t p90 | t p99 | t max | iterations median |")
    out.append("|---|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|")
    for s, st in rows:
        out.append("| %s | %s | %d | %d | %d/%d | %d/%d | %s | %s | %s | %s | %s | %s | %s |" % (
            s.solver, s.mode, st["n"], st["ok"], st["ok_feas"], st["n_feas"], st["ok_infeas"],
            st["n_infeas"], fmt_e(st["gap_worst"]), fmt_e(st["viol_worst"]), fmt_time(st["t_med"]),
            fmt_time(st["t_p90"]), fmt_time(st["t_p99"]), fmt_time(st["t_max"]),
            "-" if st["it_med"] is None else "%g" % st["it_med"]))
    out.append("")
    out.append("By group (feasible = IPOPT optimal; active = feasible with constraints active at "
               "the IPOPT optimum, reference n_active > 0): ok / n, time median / p90 / max")
    out.append("")
    out.append("| solver | mode | " + " | ".join(g for g, _ in GROUPS) + " |")
    out.append("|---|---|" + "--:|" * len(GROUPS))
    for s, st in rows:
        cells = []
        for g, _ in GROUPS:
            x = st["groups"][g]
            cells.append("%d/%d, %s / %s / %s" % (x["ok"], x["n"], fmt_time(x["t_med"]),
                                                  fmt_time(x["t_p90"]), fmt_time(x["t_max"])))
        out.append("| %s | %s | %s |" % (s.solver, s.mode, " | ".join(cells)))
    out.append("")
    out.append("ok: feasible instances (J - J*)/max(1,|J*|) <= 1e-4, violation <= 1e-4 m, box "
               "respected; infeasible ones status `infeasible`; reported cost/violation equal to "
               "ocp_eval's to 1e-9; all recomputed from u with data/anchors/ocp_eval.py. "
               "cold = instances.json from hover, warm = instances_next.json from the shifted "
               "previous solution. Times over all answered instances (per solve: the median of "
               "the bench's repeats, for subt and OpEn alike); percentiles by nearest rank "
               "(always one of the values); iterations: subt as reported, OpEn inner (PANOC) "
               "iterations.")
    out.append("")
    out.append("Sources:")
    seen = set()
    for s, st in rows:
        key = (s.source, s.solver)
        if key in seen:
            continue
        seen.add(key)
        m = s.meta
        bits = []
        if m.get("cpu"):
            bits.append("cpu %s" % m["cpu"])
        if m.get("loadavg_before") or m.get("loadavg_after"):
            bits.append("load before %s, after %s" % (
                " ".join(str(m.get("loadavg_before", "?")).split()[:3]),
                " ".join(str(m.get("loadavg_after", "?")).split()[:3])))
        elif m.get("loadavg"):
            bits.append("load %s" % m["loadavg"])
        if m.get("solver") is not None:
            bits.append("settings %s" % json.dumps(m["solver"], sort_keys=True)[:300])
        out.append("- %s: `%s`%s" % (s.solver, os.path.relpath(s.source, REPO)
                                     if s.source.startswith(REPO) else s.source,
                                     (" (" + "; ".join(bits) + ")") if bits else ""))
    return out, rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("inputs", nargs="*", help="bench/result files or folders (default: "
                    "target/bench/subt.json, target/open-ref/out/)")
    ap.add_argument("--instances", default=os.path.join(ANCHORS, "instances.json"))
    ap.add_argument("--next", dest="instances_next", default=os.path.join(ANCHORS, "instances_next.json"))
    ap.add_argument("--reference", default=os.path.join(ANCHORS, "reference.json"))
    ap.add_argument("--modes", default="cold,warm",
                    help="comma-separated modes to show ('all' for every mode found; OpEn also "
                         "has next_cold, warm_c)")
    ap.add_argument("--output", help="also write the table to this file")
    ap.add_argument("--failures", action="store_true", help="list the failing ids per row")
    args = ap.parse_args(argv)
    files = expand(args.inputs or DEFAULT_INPUTS, explicit=bool(args.inputs))
    if not files:
        print("no inputs found (looked at %s)" % ", ".join(args.inputs or DEFAULT_INPUTS),
              file=sys.stderr)
        return 2
    series = []
    for f in files:
        try:
            series += detect_and_load(f)
        except (OSError, ValueError, KeyError, TypeError) as e:
            print("skipping %s: %s" % (f, e), file=sys.stderr)
    sets = Sets(args.instances, args.instances_next, args.reference)
    modes = None if args.modes == "all" else set(args.modes.split(","))
    lines, rows = build_table(series, sets, modes)
    if args.failures:
        lines.append("")
        lines.append("Failing instances:")
        for s, st in rows:
            if st["failures"]:
                lines.append("- %s %s (%d): %s" % (s.solver, s.mode, len(st["failures"]),
                                                    ", ".join(i for i, _ in st["failures"])))
    for s, st in rows:
        expected = "base" if s.mode == "cold" else "next"
        if st["n"] and s.mode in MODE_ORDER and st["set"] != expected:
            lines.append("- WARNING %s %s: ids are not all from the %s set (%s)" % (
                s.solver, s.mode, expected, "instances.json" if expected == "base"
                else "instances_next.json, ids ending in +1"))
        if st["unknown"]:
            lines.append("- WARNING %s %s: %d ids not in the instance files" % (
                s.solver, s.mode, len(st["unknown"])))
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    if args.output:
        os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
        with open(args.output, "w") as fh:
            fh.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
