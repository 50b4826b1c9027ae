#!/usr/bin/env python3
"""Checks a `subt solve --planes` results file against the K-plane IPOPT reference,
independently (tools/ocp_planes_eval.py recomputes every answer from its `u`).

    python3 tools/ocp_planes_check.py RESULTS.json [--dir data/anchors_planes] [--quiet]

Criteria, as tools/check_solutions.py's for the paper's anchors:
  feasible instance (reference "optimal"): gap = (J - J*) / max(1, |J*|) <= 1e-4, violation
      <= 1e-4 m, box respected (<= 1e-9), u finite with 3N entries, status not "infeasible"
  infeasible instance (reference "infeasible"): u finite, box respected, status "infeasible";
      its soft objective J + (rho/2) sum max(0, g)^2 against the reference's (reported)
  every answer: reported cost and max_violation = recomputed to 1e-9 (relative to max(1, |b|))
  every instance answered exactly once
Prints per category: n, ok, worst gap and violation (feasible), and the solve times (median,
p99 over the instances: nearest rank), also for the instances with all K_MAX rows; exits 1
listing the failures.
"""
import argparse
import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import ocp_planes_eval as E  # noqa: E402

GAP_TOL, VIOL_TOL, BOX_TOL, REPORT_TOL = 1e-4, 1e-4, 1e-9, 1e-9


def nearest_rank(v, q):
    v = sorted(v)
    if not v:
        return float("nan")
    return v[max(0, min(len(v) - 1, math.ceil(q * len(v)) - 1))]


def check_record(inst, ref, rec):
    """(ok, reasons, gap or None, violation)."""
    reasons = []
    u = rec.get("u")
    if not (isinstance(u, list) and len(u) == E.NU * E.N and all(isinstance(x, (int, float)) and math.isfinite(x)
                                                                 for x in u)):
        return False, ["u missing, wrong length or not finite"], None, float("nan")
    ev = E.evaluate(inst, u)
    if ev["max_bound_viol"] > BOX_TOL:
        reasons.append("box violated by %.1e" % ev["max_bound_viol"])
    for key, mine in (("cost", ev["J"]), ("max_violation", ev["max_viol"])):
        theirs = rec.get(key)
        if not (isinstance(theirs, (int, float)) and abs(theirs - mine) <= REPORT_TOL * max(1.0, abs(mine))):
            reasons.append("reported %s %r, recomputed %r" % (key, theirs, mine))
    gap = None
    if ref["status"] == "optimal":
        gap = (ev["J"] - ref["J"]) / max(1.0, abs(ref["J"]))
        if gap > GAP_TOL:
            reasons.append("gap %.1e" % gap)
        if ev["max_viol"] > VIOL_TOL:
            reasons.append("violation %.1e m" % ev["max_viol"])
        if rec.get("status") == "infeasible":
            reasons.append("status infeasible on a feasible instance")
    else:
        if rec.get("status") != "infeasible":
            reasons.append("status %r on an infeasible instance" % rec.get("status"))
        soft = ev["J"] + ref.get("soft_rho", 1e6) / 2 * ev["sum_sq_viol"]
        rec["_soft_ratio"] = soft / ref["soft_obj"]
    return not reasons, reasons, gap, ev["max_viol"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("results")
    ap.add_argument("--dir", default=os.path.join(HERE, "..", "data", "anchors_planes"))
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args()
    with open(os.path.join(args.dir, "instances.json")) as fh:
        insts = {i["id"]: i for i in json.load(fh)["instances"]}
    with open(os.path.join(args.dir, "reference.json")) as fh:
        refs = {r["id"]: r for r in json.load(fh)["results"]}
    with open(args.results) as fh:
        res = json.load(fh)
    backend = res.get("solver", {}).get("backend", "?")
    failures = []
    seen = {}
    for rec in res["results"]:
        seen[rec["id"]] = seen.get(rec["id"], 0) + 1
    for iid in insts:
        if seen.get(iid, 0) != 1:
            failures.append("%s: answered %d times" % (iid, seen.get(iid, 0)))
    for iid in seen:
        if iid not in insts:
            failures.append("%s: unknown id" % iid)
    groups = {}
    for rec in res["results"]:
        if rec["id"] not in insts:
            continue
        inst, ref = insts[rec["id"]], refs[rec["id"]]
        ok, reasons, gap, viol = check_record(inst, ref, rec)
        if not ok:
            failures.append("%s: %s" % (rec["id"], "; ".join(reasons)))
        n_rows = len(inst["planes"]) + (inst.get("floor_m") is not None)
        for key in (inst["category"], "ALL") + (("K_MAX rows",) if n_rows == E.K_MAX else ()):
            g = groups.setdefault(key, {"n": 0, "ok": 0, "feas": 0, "ok_feas": 0, "infs": 0, "ok_infs": 0,
                                        "gap": 0.0, "viol": 0.0, "t": [], "it": [], "soft": []})
            g["n"] += 1
            g["ok"] += ok
            g["t"].append(rec.get("solve_time_us", float("nan")))
            g["it"].append(rec.get("iterations", 0))
            if gap is None:
                g["infs"] += 1
                g["ok_infs"] += ok
                g["soft"].append(rec.get("_soft_ratio", float("nan")))
            else:
                g["feas"] += 1
                g["ok_feas"] += ok
                g["gap"] = max(g["gap"], gap)
                g["viol"] = max(g["viol"], viol)
    print("backend %s: %d answers" % (backend, len(res["results"])))
    print("| group | n | ok | ok feasible | ok infeasible | worst gap (feas.) | worst viol (feas., m) | "
          "soft obj ratio (infeas.) | t median | t p99 | t max | iterations median |")
    print("|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|")
    order = sorted(k for k in groups if k not in ("ALL", "K_MAX rows")) + ["K_MAX rows", "ALL"]
    for k in order:
        if k not in groups:
            continue
        g = groups[k]
        soft = ("%.4f" % max(g["soft"])) if g["soft"] else "-"
        print("| %s | %d | %d | %d/%d | %d/%d | %.1e | %.1e | %s | %.1f us | %.1f us | %.1f us | %g |" % (
            k, g["n"], g["ok"], g["ok_feas"], g["feas"], g["ok_infs"], g["infs"], g["gap"], g["viol"], soft,
            nearest_rank(g["t"], 0.5), nearest_rank(g["t"], 0.99), max(g["t"]), nearest_rank(g["it"], 0.5)))
    if failures:
        print("FAILED (%d):" % len(failures))
        for f in failures if not args.quiet else failures[:20]:
            print("  " + f)
        return 1
    print("all %d answers pass" % len(res["results"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
