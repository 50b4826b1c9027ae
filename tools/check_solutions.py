#!/usr/bin/env python3
"""Checks a `subt solve` results file against the anchors' IPOPT reference, independently.

    python3 tools/check_solutions.py RESULTS.json [--instances data/anchors/instances.json]
                                     [--reference data/anchors/reference.json] [--next]

RESULTS.json is what `subt solve --output` writes:
    {"solver": {...settings...},
     "results": [{"id", "status", "u" (3N numbers, stage-major), "cost", "max_violation",
                  "iterations", "solve_time_us"}, ...]}

Every answer's cost J and violation are recomputed from its `u` with data/anchors/ocp_eval.py
(pure Python, the same yardstick the anchors use), never taken from the file. Criteria:

  feasible instance (reference status "optimal"):
      gap = (J - J*) / max(1, |J*|) <= 1e-4, violation <= 1e-4 m, box respected (<= 1e-9),
      u finite with 3N entries, status not "infeasible"
  infeasible instance (reference status "infeasible", J* of the soft problem):
      u finite with 3N entries, box respected, status "infeasible"; its violation is reported
      against the soft reference's max violation, and its soft objective
      J + (rho/2) sum max(0, g)^2 (rho = 1e6) against the reference's soft_obj (reported only)
  every answer: the reported `cost` and `max_violation` agree with the recomputed J and
      violation to 1e-9 (relative, |a - b| / max(1, |b|))
  every instance of the instance file answered exactly once; no unknown ids

Prints a table per category (n, ok, worst gap, worst violation) and exits 1, listing every
failing instance id with its reasons, when anything fails. `--next` checks against
instances_next.json and reference.json's `results_next` (the warm-start successors).

Standard library only (CI has a plain python3). The functions `check_record`, `load_instances`,
`load_reference` are reused by tools/bench_compare.py.
"""
import argparse
import json
import math
import os
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ANCHORS = os.path.join(REPO, "data", "anchors")

GAP_TOL = 1e-4       # (J - J*) / max(1, |J*|)
VIOL_TOL = 1e-4      # m
BOX_TOL = 1e-9       # box-bound excess
REPORT_TOL = 1e-9    # reported vs recomputed cost / violation, relative to max(1, |value|)
DEFAULT_SOFT_RHO = 1e6


def _import_ocp_eval(anchors_dir=ANCHORS):
    if anchors_dir not in sys.path:
        sys.path.insert(0, anchors_dir)
    import ocp_eval  # noqa: E402  (data/anchors/ocp_eval.py)
    return ocp_eval


E = _import_ocp_eval()


def _load(path):
    with open(path) as fh:
        return json.load(fh)


def load_instances(path):
    """List of instance dicts, in file order."""
    doc = _load(path)
    return doc["instances"] if isinstance(doc, dict) else doc


def load_reference(path, next_set=False):
    """(dict id -> reference record, soft rho)."""
    doc = _load(path)
    key = "results_next" if next_set else "results"
    if key not in doc:
        raise SystemExit("%s has no %r" % (path, key))
    return {r["id"]: r for r in doc[key]}, float(doc.get("soft_rho", DEFAULT_SOFT_RHO))


def _num(x):
    """float(x) when x is a finite-able number (bool excluded), else None."""
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return None
    return float(x)


def _finite(x):
    return x is not None and math.isfinite(x)


def check_record(inst, ref, rec, soft_rho=DEFAULT_SOFT_RHO, check_reported=True):
    """Checks one answer `rec` (a `subt solve` result record) of instance `inst` against its
    reference record `ref`. Returns a dict: ok (bool), reasons (list of str), feasible (bool,
    the reference's), J, viol, box, gap (feasible: (J - J*)/max(1,|J*|)), soft_obj, ref_viol,
    ref_soft_obj (infeasible ones)."""
    feasible = ref["status"] == "optimal"
    out = {"id": inst["id"], "feasible": feasible, "ok": False, "reasons": [], "J": None,
           "viol": None, "box": None, "gap": None, "soft_obj": None,
           "ref_viol": None, "ref_soft_obj": None}
    why = out["reasons"]
    status = rec.get("status")
    u = rec.get("u")
    n_u = E.NU * E.N
    if not isinstance(u, list) or len(u) != n_u:
        why.append("u is not a list of %d numbers (%s)" % (
            n_u, "length %d" % len(u) if isinstance(u, list) else type(u).__name__))
        return out
    uf = [_num(v) for v in u]
    if not all(_finite(v) for v in uf):
        why.append("u has non-finite or non-numeric entries")
        return out
    ev = E.evaluate(inst, uf)
    J, viol, box = ev["J"], ev["max_viol"], ev["max_bound_viol"]
    soft = J + 0.5 * soft_rho * ev["sum_sq_viol"]
    out.update(J=J, viol=viol, box=box, soft_obj=soft)
    if not (math.isfinite(J) and math.isfinite(viol)):
        why.append("rollout of u is not finite (J = %r, violation = %r)" % (J, viol))
        return out
    if box > BOX_TOL:
        why.append("box bound exceeded by %.3g" % box)
    if feasible:
        jstar = float(ref["J"])
        gap = (J - jstar) / max(1.0, abs(jstar))
        out["gap"] = gap
        if gap > GAP_TOL:
            why.append("gap %.3g > %g (J = %.10g, J* = %.10g)" % (gap, GAP_TOL, J, jstar))
        if viol > VIOL_TOL:
            why.append("violation %.3g m > %g m" % (viol, VIOL_TOL))
        if status == "infeasible":
            why.append("status 'infeasible' on a feasible instance")
    else:
        out["ref_viol"] = float(ref.get("max_viol", float("nan")))
        if "soft_obj" in ref:
            out["ref_soft_obj"] = float(ref["soft_obj"])
        if status != "infeasible":
            why.append("status %r, expected 'infeasible'" % (status,))
    if check_reported:
        cost, mv = _num(rec.get("cost")), _num(rec.get("max_violation"))
        if not _finite(cost):
            why.append("reported cost %r is not a finite number" % (rec.get("cost"),))
        elif abs(cost - J) / max(1.0, abs(J)) > REPORT_TOL:
            extra = ""
            if abs(cost - soft) / max(1.0, abs(soft)) <= REPORT_TOL:
                extra = " (it is the soft objective)"
            why.append("reported cost %.12g != recomputed J %.12g (rel %.2g)%s" % (
                cost, J, abs(cost - J) / max(1.0, abs(J)), extra))
        if not _finite(mv):
            why.append("reported max_violation %r is not a finite number" % (rec.get("max_violation"),))
        elif abs(mv - viol) / max(1.0, abs(viol)) > REPORT_TOL:
            why.append("reported max_violation %.6g != recomputed %.6g" % (mv, viol))
    out["ok"] = not why
    return out


def check_all(instances, refs, records, soft_rho=DEFAULT_SOFT_RHO, check_reported=True):
    """Checks a list of answer records against all instances. Returns (per-instance check
    dicts in instance order, list of (id, reasons) failures, including missing / duplicate /
    unknown ids)."""
    by_id = {}
    failures = []
    for rec in records:
        rid = rec.get("id") if isinstance(rec, dict) else None
        if not isinstance(rid, str):
            failures.append(("<record without id>", ["record has no string 'id'"]))
            continue
        if rid in by_id:
            failures.append((rid, ["answered more than once"]))
            continue
        by_id[rid] = rec
    known = set()
    checks = []
    for inst in instances:
        iid = inst["id"]
        known.add(iid)
        ref = refs.get(iid)
        if ref is None:
            failures.append((iid, ["no reference record for this id"]))
            continue
        rec = by_id.get(iid)
        if rec is None:
            c = {"id": iid, "feasible": ref["status"] == "optimal", "ok": False,
                 "reasons": ["no answer in the results file"], "J": None, "viol": None,
                 "box": None, "gap": None, "soft_obj": None, "ref_viol": None,
                 "ref_soft_obj": None}
        else:
            c = check_record(inst, ref, rec, soft_rho, check_reported)
        c["category"] = inst.get("category", "?")
        c["status"] = rec.get("status") if rec else None
        checks.append(c)
        if not c["ok"]:
            failures.append((iid, c["reasons"]))
    for rid in by_id:
        if rid not in known:
            failures.append((rid, ["id not in the instance file"]))
    return checks, failures


def _fmt(x, spec="%.2e"):
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else spec % x


def _worst(vals):
    vals = [v for v in vals if v is not None]
    return max(vals) if vals else None


def category_table(checks):
    """Markdown table per category (and all): n, ok, worst gap, worst violation, worst box."""
    cats = []
    for c in checks:
        if c["category"] not in cats:
            cats.append(c["category"])
    lines = ["| category | n | ok | worst gap | worst violation (m) | worst box |",
             "|---|--:|--:|--:|--:|--:|"]
    for name, group in [(k, [c for c in checks if c["category"] == k]) for k in cats] + [("all", checks)]:
        lines.append("| %s | %d | %d | %s | %s | %s |" % (
            name, len(group), sum(c["ok"] for c in group),
            _fmt(_worst(c["gap"] for c in group)), _fmt(_worst(c["viol"] for c in group)),
            _fmt(_worst(c["box"] for c in group))))
    return lines


def infeasible_table(checks):
    rows = [c for c in checks if not c["feasible"]]
    if not rows:
        return []
    lines = ["", "infeasible instances (reference = soft problem, rho = 1e6; compared, not required):",
             "| id | status | violation (m) | ref violation | diff | soft obj | ref soft obj | ratio |",
             "|---|---|--:|--:|--:|--:|--:|--:|"]
    for c in rows:
        diff = (c["viol"] - c["ref_viol"]) if c["viol"] is not None and c["ref_viol"] is not None else None
        ratio = (c["soft_obj"] / c["ref_soft_obj"]) if c["soft_obj"] is not None and c["ref_soft_obj"] else None
        lines.append("| %s | %s | %s | %s | %s | %s | %s | %s |" % (
            c["id"], c["status"], _fmt(c["viol"], "%.4f"), _fmt(c["ref_viol"], "%.4f"),
            _fmt(diff, "%+.1e"), _fmt(c["soft_obj"], "%.6g"), _fmt(c["ref_soft_obj"], "%.6g"),
            _fmt(ratio, "%.4f")))
    return lines


def quantile(vals, q):
    """The q-quantile by nearest rank (the k-th smallest finite value, k = ceil(q n) clamped to
    1..n), the workspace's one rule (crates/subt-core/src/stats.rs); None when empty."""
    v = sorted(x for x in vals if x is not None and math.isfinite(x))
    if not v:
        return None
    k = min(max(int(math.ceil(min(max(q, 0.0), 1.0) * len(v))), 1), len(v))
    return v[k - 1]


def _median(v):
    return quantile(v, 0.5)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", help="results file written by `subt solve --output`")
    ap.add_argument("--instances", help="instance file (default data/anchors/instances.json, "
                                        "or instances_next.json with --next)")
    ap.add_argument("--reference", default=os.path.join(ANCHORS, "reference.json"))
    ap.add_argument("--next", action="store_true",
                    help="successor set: instances_next.json and reference.json's results_next")
    args = ap.parse_args(argv)
    inst_path = args.instances or os.path.join(
        ANCHORS, "instances_next.json" if args.next else "instances.json")
    try:
        doc = _load(args.results)
    except (OSError, ValueError) as e:
        print("cannot read %s: %s" % (args.results, e))
        return 1
    if not isinstance(doc, dict) or not isinstance(doc.get("results"), list):
        print("%s: expected an object with a 'results' list" % args.results)
        return 1
    instances = load_instances(inst_path)
    refs, soft_rho = load_reference(args.reference, args.next)
    checks, failures = check_all(instances, refs, doc["results"], soft_rho)

    print("results  : %s" % args.results)
    print("instances: %s (%d)%s" % (inst_path, len(instances), "  [successor set]" if args.next else ""))
    solver = doc.get("solver")
    if solver is not None:
        print("solver   : %s" % json.dumps(solver, sort_keys=True)[:400])
    times = [_num(r.get("solve_time_us")) for r in doc["results"] if isinstance(r, dict)]
    iters = [_num(r.get("iterations")) for r in doc["results"] if isinstance(r, dict)]
    times = [t for t in times if _finite(t)]
    iters = [i for i in iters if _finite(i)]
    if times:
        print("time     : median %.1f us, max %.1f us (as reported); iterations median %s" % (
            _median(times), max(times), _fmt(_median(iters), "%g")))
    print("criteria : feasible: gap = (J - J*)/max(1,|J*|) <= %g, violation <= %g m, box <= %g; "
          "infeasible: status 'infeasible'; all: finite u, reported cost/violation = recomputed "
          "(%g)" % (GAP_TOL, VIOL_TOL, BOX_TOL, REPORT_TOL))
    print()
    for line in category_table(checks) + infeasible_table(checks):
        print(line)
    print()
    if failures:
        print("FAILED: %d instance(s)" % len(failures))
        for iid, reasons in failures:
            print("  %s: %s" % (iid, "; ".join(reasons)))
        return 1
    print("OK: all %d instances pass" % len(checks))
    return 0


if __name__ == "__main__":
    sys.exit(main())
