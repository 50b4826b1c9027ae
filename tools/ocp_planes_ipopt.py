"""IPOPT reference optimum of every K-plane instance (docs/ocp_planes.md) with CasADi.

    tools/setup_casadi.sh                                   # venv under target/casadi-venv
    target/casadi-venv/bin/python tools/ocp_planes_ipopt.py [--only ID_SUBSTRING]

Writes data/anchors_planes/reference.json. The CasADi SX statement below uses the fixed-size
parameter vector of tools/ocp_planes_eval.py (`param_vector`, 100 numbers) and all K_MAX + 1
rows per stage; a row whose slot is off gets the upper bound +inf (no constraint). The
numbers (weights, model, bounds) come from ocp_planes_eval.py, the single place they live;
J and the violation of every answer are recomputed there.
Per instance, as the anchors' ipopt_ref.py: status "optimal" (hard rows g <= 0 met) or
"infeasible" (no start reached a feasible point: the soft problem min J + (rho/2) sum s^2,
g <= s, s >= 0, rho = 1e6 was solved), J, max_viol, max_bound_viol, n_active, u, J_casadi,
gmax_casadi, ipopt_status, iters, ipopt_wall_s, start, starts.
Starts: hover and u_prev held; the lower-cost one is kept (disagreement is reported).
"""
import argparse
import json
import os
import platform
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import casadi as cs  # noqa: E402

import ocp_planes_eval as E  # noqa: E402
from make_planes_instances import write_json  # noqa: E402

SOFT_RHO = 1e6
ROWS = E.K_MAX + 1  # plane slots, then the floor
IPOPT_OPTS = {
    "ipopt.tol": 1e-10,
    "ipopt.constr_viol_tol": 1e-10,
    "ipopt.compl_inf_tol": 1e-10,
    "ipopt.acceptable_tol": 1e-8,
    "ipopt.acceptable_iter": 50,
    "ipopt.bound_relax_factor": 0.0,
    "ipopt.max_iter": 3000,
    "ipopt.linear_solver": "mumps",
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
}


def dynamics(x, u):
    vx, vy, vz, phi, theta = x[1], x[2], x[3], x[4], x[5]
    phi_d, theta_d, T = u[0], u[1], u[2]
    return cs.vertcat(
        vz,
        T * cs.cos(phi) * cs.sin(theta) - E.AX * vx,
        -T * cs.sin(phi) - E.AY * vy,
        T * cs.cos(phi) * cs.cos(theta) - E.G - E.AZ * vz,
        (E.K_PHI * phi_d - phi) / E.TAU_PHI,
        (E.K_THETA * theta_d - theta) / E.TAU_THETA)


def build(u, p):
    """(J, g): g has ROWS rows per stage (slots 0..K_MAX-1, then the floor), stage-major:
    g = d_s,k - d_{k,j} - ddot_{k,j+1} Ts with d_{k,j+1} = d_{k,j} - Ts n_k . v_j."""
    N, NU, Ts = E.N, E.NU, E.TS
    x = p[0:6]
    z_r, vx_r, vy_r = p[6], p[7], p[8]
    u_prev = p[9:12]
    d_s, d_s_floor, d_floor = p[12], p[13], p[15]
    normals = [p[16 + 7 * k + 1:16 + 7 * k + 4] for k in range(E.K_MAX)]
    normals.append(cs.DM(E.FLOOR_NORMAL))
    d = [p[16 + 7 * k + 4] for k in range(E.K_MAX)] + [d_floor]
    # stage j's safety distance min(s, a + w t_{j+1}) (a = 1e9, w = 0 without a ramp)
    ramps = [(p[16 + 7 * k + 5], p[16 + 7 * k + 6]) for k in range(E.K_MAX)] + [(1e9, 0.0)]
    safety_of = [d_s] * E.K_MAX + [d_s_floor]
    J = 0
    g = []
    u_last = u_prev
    for j in range(N):
        uj = u[NU * j:NU * j + NU]
        xn = x + Ts * dynamics(x, uj)
        J += E.QZ * (xn[0] - z_r) ** 2
        J += E.QV[0] * (xn[1] - vx_r) ** 2 + E.QV[1] * (xn[2] - vy_r) ** 2 + E.QV[2] * xn[3] ** 2
        for i in range(NU):
            J += E.QU[i] * (uj[i] - E.U_REF[i]) ** 2
            J += E.QDU[i] * (uj[i] - u_last[i]) ** 2
        v, vn = x[1:4], xn[1:4]
        for k in range(ROWS):
            safety = cs.fmin(safety_of[k], ramps[k][0] + ramps[k][1] * (j + 1) * Ts)
            g.append(safety - d[k] + cs.dot(normals[k], vn) * Ts)
            d[k] = d[k] - Ts * cs.dot(normals[k], v)
        x = xn
        u_last = uj
    return J, cs.vertcat(*g)


def row_upper(inst):
    """Upper bound per row: 0 for an active row, +inf for an unused slot."""
    on = [k < len(inst["planes"]) for k in range(E.K_MAX)] + [inst.get("floor_m") is not None]
    return [0.0 if on[k] else cs.inf for _ in range(E.N) for k in range(ROWS)]


def make_solvers():
    u = cs.SX.sym("u", E.NU * E.N)
    p = cs.SX.sym("p", E.NP)
    J, g = build(u, p)
    hard = cs.nlpsol("hard", "ipopt", {"x": u, "p": p, "f": J, "g": g}, IPOPT_OPTS)
    s = cs.SX.sym("s", g.size1())
    soft = cs.nlpsol("soft", "ipopt", {"x": cs.vertcat(u, s), "p": p,
                                       "f": J + SOFT_RHO / 2 * cs.dot(s, s), "g": g - s}, IPOPT_OPTS)
    return hard, soft, cs.Function("jg", [u, p], [J, g]), g.size1()


def bounds():
    return list(E.U_MIN) * E.N, list(E.U_MAX) * E.N


def clip_u(v):
    return [min(E.U_MAX[i % 3], max(E.U_MIN[i % 3], x)) for i, x in enumerate(v)]


def _stats(solver, sol, wall_py, n_u):
    st = solver.stats()
    x = [float(v) for v in sol["x"].full().ravel()]
    return {"u": x[:n_u], "ipopt_status": st["return_status"], "success": bool(st["success"]),
            "iters": int(st["iter_count"]), "ipopt_wall_s": float(st.get("t_wall_total", wall_py))}


def solve_hard(solver, inst, u_init):
    lb, ub = bounds()
    t0 = time.perf_counter()
    sol = solver(x0=u_init, p=E.param_vector(inst), lbx=lb, ubx=ub, lbg=-cs.inf, ubg=row_upper(inst))
    return _stats(solver, sol, time.perf_counter() - t0, E.NU * E.N)


def solve_soft(solver, ng, inst, u_init, jg):
    lb, ub = bounds()
    ubg = row_upper(inst)
    _, g0 = jg(u_init, E.param_vector(inst))
    g0 = [float(v) for v in g0.full().ravel()]
    # slacks only on active rows (s = 0 on an unused slot)
    s0 = [max(0.0, g0[r]) if ubg[r] == 0.0 else 0.0 for r in range(ng)]
    s_ub = [cs.inf if ubg[r] == 0.0 else 0.0 for r in range(ng)]
    t0 = time.perf_counter()
    sol = solver(x0=list(u_init) + s0, p=E.param_vector(inst), lbx=lb + [0.0] * ng, ubx=ub + s_ub,
                 lbg=-cs.inf, ubg=ubg)
    return _stats(solver, sol, time.perf_counter() - t0, E.NU * E.N)


def starts_for(inst):
    return [("hover", E.hover_guess()), ("u_prev", clip_u(list(inst["u_prev"]) * E.N))]


def casadi_values(jg, inst, u):
    """CasADi's J and max g over the active rows of the same u (cross-check of the evaluator)."""
    J, g = jg(u, E.param_vector(inst))
    ubg = row_upper(inst)
    g = [float(v) for v in g.full().ravel()]
    act = [g[r] for r in range(len(g)) if ubg[r] == 0.0]
    return float(J), max(act) if act else 0.0


def run(instances):
    hard, soft, jg, ng = make_solvers()
    results = []
    for inst in instances:
        tried = []
        for name, u0 in starts_for(inst):
            r = solve_hard(hard, inst, u0)
            ev = E.evaluate(inst, r["u"])
            r.update(start=name, J=ev["J"], max_viol=ev["max_viol"], max_bound_viol=ev["max_bound_viol"])
            tried.append(r)
        ok = [r for r in tried if r["success"] and r["max_viol"] <= 1e-8]
        rec = {"id": inst["id"], "category": inst["category"], "sub": inst["sub"]}
        if ok:
            best = min(ok, key=lambda r: r["J"])
            rec["status"] = "optimal"
            rec["starts_disagree"] = (len(ok) > 1 and
                                      max(r["J"] for r in ok) - best["J"] > 1e-6 * max(1.0, abs(best["J"])))
        else:
            soft_tried = []
            for name, u0 in starts_for(inst):
                r = solve_soft(soft, ng, inst, u0, jg)
                ev = E.evaluate(inst, r["u"])
                r.update(start="soft_" + name, J=ev["J"], max_viol=ev["max_viol"],
                         max_bound_viol=ev["max_bound_viol"], soft_obj=ev["J"] + SOFT_RHO / 2 * ev["sum_sq_viol"])
                soft_tried.append(r)
            best = min(soft_tried, key=lambda r: r["soft_obj"])
            rec["status"] = "infeasible"
            rec["soft_rho"] = SOFT_RHO
            rec["soft_obj"] = best["soft_obj"]
            rec["sum_sq_viol"] = E.evaluate(inst, best["u"])["sum_sq_viol"]
            tried += soft_tried
        ev = E.evaluate(inst, best["u"])
        jc, gc = casadi_values(jg, inst, best["u"])
        rec.update(J_casadi=jc, gmax_casadi=gc, J=ev["J"], max_viol=ev["max_viol"],
                   max_bound_viol=ev["max_bound_viol"], n_active=ev["n_active"], n_rows=ev["n_rows"],
                   starts_inside=E.starts_inside(inst), ipopt_status=best["ipopt_status"], start=best["start"],
                   ipopt_wall_s=best["ipopt_wall_s"], iters=best["iters"],
                   starts=[{k: r[k] for k in ("start", "ipopt_status", "J", "max_viol", "iters", "ipopt_wall_s")}
                           for r in tried],
                   u=best["u"])
        results.append(rec)
        print("%-26s %-10s J=%14.8f viol=%.1e act=%3d it=%4d t=%.3fs %s%s" % (
            rec["id"], rec["status"], rec["J"], rec["max_viol"], rec["n_active"], rec["iters"],
            rec["ipopt_wall_s"], rec["ipopt_status"], " STARTS-DISAGREE" if rec.get("starts_disagree") else ""),
            flush=True)
    return results


def pct(v, q):
    v = sorted(v)
    k = (len(v) - 1) * q
    lo = int(k)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (k - lo)


def summary(results):
    groups = {}
    for r in results:
        groups.setdefault(r["category"], []).append(r)
    groups["ALL"] = results
    lines = ["%-10s %4s %5s %5s %6s %10s %10s %7s %8s" % (
        "category", "n", "opt", "infs", "active", "t_med[ms]", "t_max[ms]", "it_med", "viol_max")]
    for k in sorted(groups):
        rs = groups[k]
        opt = [r for r in rs if r["status"] == "optimal"]
        lines.append("%-10s %4d %5d %5d %6d %10.2f %10.2f %7.0f %8.1e" % (
            k, len(rs), len(opt), len(rs) - len(opt), sum(r["n_active"] > 0 for r in rs),
            pct([1e3 * r["ipopt_wall_s"] for r in rs], 0.5), max(1e3 * r["ipopt_wall_s"] for r in rs),
            pct([r["iters"] for r in rs], 0.5), max([r["max_viol"] for r in opt] or [float("nan")])))
    dis = [r["id"] for r in results if r.get("starts_disagree")]
    lines.append("instances whose two starts reached different local optima: %d %s" % (len(dis), dis))
    return "\n".join(lines)


def _read(path, key):
    try:
        with open(path) as fh:
            for line in fh:
                if line.startswith(key):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return ""


def _loadavg():
    try:
        with open("/proc/loadavg") as fh:
            return fh.read().strip()
    except OSError:
        return ""


def main():
    root = os.path.dirname(HERE)
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", default=None)
    ap.add_argument("--dir", default=os.path.join(root, "data", "anchors_planes"))
    args = ap.parse_args()
    with open(os.path.join(args.dir, "instances.json")) as fh:
        instances = json.load(fh)["instances"]
    if args.only:
        instances = [i for i in instances if args.only in i["id"]]
    load_before = _loadavg()
    t0 = time.perf_counter()
    results = run(instances)
    text = summary(results)
    print(text)
    if args.only:
        return
    doc = {
        "about": "CasADi+IPOPT reference optima for data/anchors_planes/instances.json (tools/ocp_planes_ipopt.py)",
        "casadi_version": cs.__version__, "python": platform.python_version(),
        "ipopt_options": IPOPT_OPTS, "soft_rho": SOFT_RHO,
        "cpu": _read("/proc/cpuinfo", "model name"),
        "date_utc": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "loadavg_before": load_before, "loadavg_after": _loadavg(),
        "wall_s": time.perf_counter() - t0, "summary": text.split("\n"), "results": results,
    }
    write_json(os.path.join(args.dir, "reference.json"), doc, "results")


if __name__ == "__main__":
    main()
