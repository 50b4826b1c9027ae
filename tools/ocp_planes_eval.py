"""Independent, pure-Python evaluator of the K-plane OCP of docs/ocp_planes.md.

The executable statement of that OCP: the paper's model, cost and input box (docs/ocp.md),
with the five axis distances replaced by up to K_MAX = 12 constraint half-planes in the
yaw-free, levelled body frame and an optional floor plane. Standard library only (no numpy,
no CasADi): this file is the yardstick every answer on data/anchors_planes/ is checked with.

    from ocp_planes_eval import evaluate
    r = evaluate(instance, u)      # instance: dict as in data/anchors_planes/instances.json
    r["J"], r["max_viol"], r["max_bound_viol"]

Instance fields: x0 (6: z, vx, vy, vz, phi, theta), z_r, vx_r, vy_r, u_prev (3), d_s,
d_s_floor, planes (list of at most K_MAX {"normal": [nx, ny, nz], "distance_m": d}, unit
normals, not the floor's (0, 0, -1)), floor_m (distance to the floor [m], or null when there
is none); at most K_MAX = 12 rows, planes and floor together (the PlaneSet of
crates/subt-core/src/perception/planes.rs holds the floor as one of its K_MAX planes).

Run as a script to re-check the answers stored in data/anchors_planes/reference.json (exit
status 1 when a stored J or violation disagrees with this file's):
    python3 tools/ocp_planes_eval.py [--dir data/anchors_planes]
"""
import argparse
import json
import math
import os
import sys

# ---- the paper's numbers (Tables 1 and 2), as docs/ocp.md states them --------------------
N = 40
TS = 0.05
G = 9.8
QZ = 10.0
QV = (5.0, 5.0, 5.0)
QU = (20.0, 20.0, 20.0)
QDU = (20.0, 20.0, 20.0)
AX, AY, AZ = 0.1, 0.1, 0.2
K_PHI, K_THETA = 1.0, 1.0
TAU_PHI, TAU_THETA = 0.5, 0.5
U_REF = (0.0, 0.0, G)
ANGLE_MAX = 0.4
T_MAX = 2.0 * G
U_MIN = (-ANGLE_MAX, -ANGLE_MAX, 0.0)
U_MAX = (ANGLE_MAX, ANGLE_MAX, T_MAX)
NU = 3
N_CORE = 6  # z, vx, vy, vz, phi, theta
K_MAX = 12  # rows, planes and floor together (crates/subt-core/src/perception/planes.rs: K_MAX)
FLOOR_NORMAL = (0.0, 0.0, -1.0)
NORMAL_TOL = 1e-9
# fixed-size parameter vector (docs/ocp_planes.md "Parameter vector")
NP = N_CORE + 3 + NU + 4 + 7 * K_MAX  # 100
# the ramp start of a plane without one in the parameter vector: min(d_s, 1e9 + 0 t) = d_s
RAMP_NONE_M = 1e9

# the paper's five axes as planes (docs/ocp_planes.md "The paper's five axes")
AXES_NORMALS = ((1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, 1.0))


def f(x, u):
    """Continuous dynamics of the core state [z, vx, vy, vz, phi, theta] (docs/ocp.md)."""
    vx, vy, vz, phi, theta = x[1], x[2], x[3], x[4], x[5]
    phi_d, theta_d, T = u
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    return [
        vz,
        T * cphi * sth - AX * vx,
        -T * sphi - AY * vy,
        T * cphi * cth - G - AZ * vz,
        (K_PHI * phi_d - phi) / TAU_PHI,
        (K_THETA * theta_d - theta) / TAU_THETA,
    ]


def rows_of(inst):
    """The active constraint rows of an instance, in row order: (normal, d_0, safety distance),
    planes first (in the order given), then the floor if there is one."""
    planes = inst["planes"]
    n_rows = len(planes) + (inst.get("floor_m") is not None)
    if n_rows > K_MAX:
        raise ValueError("%s: planes: at most %d rows with the floor, got %d" % (inst.get("id"), K_MAX, n_rows))
    rows = []
    for k, pl in enumerate(planes):
        n = [float(v) for v in pl["normal"]]
        norm = math.sqrt(sum(v * v for v in n))
        if len(n) != 3 or abs(norm - 1.0) > NORMAL_TOL:
            raise ValueError("%s: planes[%d].normal: must be a unit 3-vector, |n| = %r" % (inst.get("id"), k, norm))
        if n == list(FLOOR_NORMAL):
            raise ValueError("%s: planes[%d].normal: (0, 0, -1) is the floor's: give it as floor_m" % (inst.get("id"), k))
        rows.append((n, float(pl["distance_m"]), float(inst["d_s"]), ramp_of(inst, k, pl)))
    if inst.get("floor_m") is not None:
        rows.append((list(FLOOR_NORMAL), float(inst["floor_m"]), float(inst["d_s_floor"]), None))
    return rows


def ramp_of(inst, k, pl):
    """A plane's gentle-recovery ramp (start_m a, rate_mps w), or None (docs/ocp_planes.md
    "Recovery": stage j's safety distance is min(s, a + w t_{j+1}))."""
    rec = pl.get("recovery")
    if rec is None:
        return None
    a, w = float(rec["start_m"]), float(rec["rate_mps"])
    if not (math.isfinite(a) and math.isfinite(w) and w >= 0.0):
        raise ValueError("%s: planes[%d].recovery: start_m finite, rate_mps finite and >= 0" % (inst.get("id"), k))
    return (a, w)


def safety_at(ds, ramp, t):
    """The row's safety distance at time t into the horizon."""
    return ds if ramp is None else min(ds, ramp[0] + ramp[1] * t)


def rollout(x0, u):
    """Core states x_0..x_N under explicit Euler."""
    xs = [list(x0)]
    for j in range(N):
        x = xs[-1]
        dx = f(x, u[NU * j:NU * j + NU])
        xs.append([x[i] + TS * dx[i] for i in range(N_CORE)])
    return xs


def evaluate(inst, u):
    """Returns dict: J, J_parts, g (active rows, stage-major: per stage the planes in order,
    then the floor), max_viol (m, >= 0), sum_sq_viol, n_active, max_bound_viol, d (the plane
    distances d_{k,j}, j = 0..N, per row)."""
    u = [float(v) for v in u]
    assert len(u) == NU * N, "u must have %d entries" % (NU * N)
    x0 = [float(v) for v in inst["x0"]]
    assert len(x0) == N_CORE, "x0 must have %d entries" % N_CORE
    z_r, vx_r, vy_r = float(inst["z_r"]), float(inst["vx_r"]), float(inst["vy_r"])
    u_prev = [float(v) for v in inst["u_prev"]]
    rows = rows_of(inst)
    xs = rollout(x0, u)
    # plane distances: d_{k,j+1} = d_{k,j} + Ts * (-n_k . v_j)   (d_k' = -n_k . v)
    d = [[d0] for (_, d0, _, _) in rows]
    for j in range(N):
        v = xs[j][1:4]
        for k, (n, _, _, _) in enumerate(rows):
            d[k].append(d[k][-1] + TS * (-(n[0] * v[0] + n[1] * v[1] + n[2] * v[2])))
    jz = jv = ju = jdu = 0.0
    g = []
    for j in range(N):
        uj = u[NU * j:NU * j + NU]
        ujm1 = u_prev if j == 0 else u[NU * (j - 1):NU * j]
        xn = xs[j + 1]
        jz += QZ * (xn[0] - z_r) ** 2
        jv += QV[0] * (xn[1] - vx_r) ** 2 + QV[1] * (xn[2] - vy_r) ** 2 + QV[2] * xn[3] ** 2
        ju += sum(QU[i] * (uj[i] - U_REF[i]) ** 2 for i in range(NU))
        jdu += sum(QDU[i] * (uj[i] - ujm1[i]) ** 2 for i in range(NU))
        vn = xn[1:4]
        for k, (n, _, ds, ramp) in enumerate(rows):
            rate = -(n[0] * vn[0] + n[1] * vn[1] + n[2] * vn[2])  # ddot_{k,j+1}
            g.append(safety_at(ds, ramp, (j + 1) * TS) - d[k][j] - rate * TS)
    bound_viol = 0.0
    for j in range(N):
        for i in range(NU):
            v = u[NU * j + i]
            bound_viol = max(bound_viol, U_MIN[i] - v, v - U_MAX[i])
    pos = [max(0.0, gi) for gi in g]
    return {
        "J": jz + jv + ju + jdu,
        "J_parts": {"z": jz, "v": jv, "u": ju, "du": jdu},
        "g": g,
        "n_rows": len(rows),
        "max_viol": max(pos) if pos else 0.0,
        "sum_sq_viol": sum(v * v for v in pos),
        "n_active": sum(1 for gi in g if gi > -1e-6),
        "max_bound_viol": max(0.0, bound_viol),
        "d": d,
    }


def starts_inside(inst):
    """Whether some active row's start distance is already below its safety distance (the hard
    problem then has no feasible point: its stage-0 row does not depend on u_0's attitude)."""
    return any(d0 < safety_at(ds, ramp, 0.0) for (_, d0, ds, ramp) in rows_of(inst))


def param_vector(inst):
    """The fixed-size parameter vector (docs/ocp_planes.md): [x0 (6), z_r, vx_r, vy_r,
    u_prev (3), d_s, d_s_floor, floor_on, floor_m, K_MAX x (on, nx, ny, nz, d, a, w)] (100);
    a plane without a recovery ramp has a = RAMP_NONE_M, w = 0."""
    p = [float(v) for v in inst["x0"]] + [float(inst["z_r"]), float(inst["vx_r"]), float(inst["vy_r"])]
    p += [float(v) for v in inst["u_prev"]]
    floor = inst.get("floor_m")
    p += [float(inst["d_s"]), float(inst["d_s_floor"]), 0.0 if floor is None else 1.0,
          0.0 if floor is None else float(floor)]
    planes = inst["planes"]
    for k in range(K_MAX):
        if k < len(planes):
            n = planes[k]["normal"]
            ramp = ramp_of(inst, k, planes[k]) or (RAMP_NONE_M, 0.0)
            p += [1.0, float(n[0]), float(n[1]), float(n[2]), float(planes[k]["distance_m"]), ramp[0], ramp[1]]
        else:
            p += [0.0, 0.0, 0.0, 0.0, 0.0, RAMP_NONE_M, 0.0]
    assert len(p) == NP
    return p


def from_axes_instance(inst):
    """An instance of data/anchors/ (x0 with the five distances dxp, dxm, dyp, dym, dzp) as a
    K = 5 plane instance without floor: the paper's problem as a special case."""
    x0 = inst["x0"]
    return {
        "x0": list(x0[:N_CORE]),
        "z_r": inst["z_r"], "vx_r": inst["vx_r"], "vy_r": inst["vy_r"],
        "u_prev": list(inst["u_prev"]), "d_s": inst["d_s"], "d_s_floor": inst["d_s"],
        "planes": [{"normal": list(n), "distance_m": x0[N_CORE + a]} for a, n in enumerate(AXES_NORMALS)],
        "floor_m": None,
    }


def hover_guess():
    return [0.0, 0.0, G] * N


def _load(path):
    with open(path) as fh:
        return json.load(fh)


def check_reference(ref, insts):
    """Re-evaluates every u* of reference.json against CasADi's values of the same u; returns
    (n, worst rel dJ, worst d viol, worst violation of the 'optimal' ones, worst box viol,
    worst rel dJ against the stored J)."""
    n, wJ, wv, wopt, wbox, wstored = 0, 0.0, 0.0, 0.0, 0.0, 0.0
    for rec in ref["results"]:
        ev = evaluate(insts[rec["id"]], rec["u"])
        scale = max(1.0, abs(ev["J"]))
        wJ = max(wJ, abs(ev["J"] - rec["J_casadi"]) / scale)
        wstored = max(wstored, abs(ev["J"] - rec["J"]) / scale)
        wv = max(wv, abs(ev["max_viol"] - max(0.0, rec["gmax_casadi"])))
        wbox = max(wbox, ev["max_bound_viol"])
        if rec["status"] == "optimal":
            wopt = max(wopt, ev["max_viol"])
        n += 1
    return n, wJ, wv, wopt, wbox, wstored


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser()
    ap.add_argument("--dir", default=os.path.join(here, "..", "data", "anchors_planes"))
    args = ap.parse_args()
    insts = {i["id"]: i for i in _load(os.path.join(args.dir, "instances.json"))["instances"]}
    status = 0
    p_ref = os.path.join(args.dir, "reference.json")
    ref = _load(p_ref)
    n, wJ, wv, wopt, wbox, wstored = check_reference(ref, insts)
    print("reference.json: %d u* re-evaluated: max |dJ|/max(1,|J|) vs CasADi = %.1e, vs stored J = %.1e, "
          "max |d viol| = %.1e m, max viol of 'optimal' = %.1e m, max box viol = %.1e"
          % (n, wJ, wstored, wv, wopt, wbox))
    status |= int(n != len(insts) or wJ > 1e-9 or wstored > 1e-12 or wv > 1e-9 or wopt > 1e-8 or wbox > 1e-9)
    print("agreement: %s" % ("OK" if status == 0 else "MISMATCH"))
    return status


if __name__ == "__main__":
    sys.exit(main())
