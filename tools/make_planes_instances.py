"""Deterministically generates data/anchors_planes/instances.json: the fixed set of instances of
the K-plane OCP (docs/ocp_planes.md), scored by tools/ocp_planes_eval.py.

    python3 tools/make_planes_instances.py      (writes data/anchors_planes/instances.json)

Python's own `random` (Mersenne Twister) with a fixed seed only: the same file everywhere.
Instance fields as tools/ocp_planes_eval.py reads them: id, category, sub, x0 (6: z, vx, vy,
vz, phi, theta), z_r, vx_r, vy_r, u_prev (3), d_s, d_s_floor, planes (<= 12 of
{"normal", "distance_m"}, unit normals in the yaw-free levelled body frame), floor_m (or null).

Categories (n)
  a_free      (20) 6-12 planes all 5-15 m away, half with a floor 3-5 m below
  b_diag      (30) a tunnel's side walls plus a diagonal wall 1.2-2.5 m away at azimuth
                   +-(30..60) deg, vx_r 0.8-1.5 m/s pushing into it
  c_corner    (25) two close planes at once: ahead (+-20 deg) and to a side (70-110 deg apart)
  d_junction  (25) a T junction: the wall ahead 2-4 m, the branch's two corner planes at
                   +-(30..60) deg, 1.3-2.2 m, vy_r toward the branch
  e_floor     (25) the floor 0.6-1.2 m below (d_s_floor 0.5 m), z_r below what it allows; half
                   with a rock pile ahead (normal 20-60 deg below the horizon)
  f_slope     (15) a sloped ceiling (20-60 deg above) or rock pile ahead, z_r pushing into it
  g_kmax      (15) K_MAX rows: 11 planes (azimuths all round, elevations +-30 deg), 1.3-3 m,
                   and the floor
  h_infeas    (15) one plane (diagonal, corner or floor) already 0.6-0.95 of its safety distance
  i_axes      (12) instances of data/anchors/ as K = 5 axis planes (the paper's problem; their
                   optimum is data/anchors/reference.json's)
  j_recovery  (20) the gentle recovery (docs/ocp_planes.md "Recovery"): a wall or the roof inside
                   d_s (0.5-0.95 of it, at rest, toward or away from it), or a wall still outside
                   but approached too fast to brake, or a corner of two such walls, each with the
                   navigator's safety ramp (crates/subt-core/src/navigator/recovery.rs)
The speed toward each close plane (v . n) is capped by the anchors' braking rule so that the
hard problem stays feasible outside h_infeas; tools/ocp_planes_ipopt.py reports what it found.
"""
import json
import math
import os
import random

import ocp_planes_eval as E

SEED = 20261216
G = 9.8
D_S = 1.0
D_S_FLOOR = 0.5
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
OUT = os.path.join(ROOT, "data", "anchors_planes", "instances.json")
AXES_IDS = ["000_a_free", "017_a_free", "041_b_w3p5_v0p5", "075_b_w6p0_v0p5", "101_c_side",
            "112_c_side", "123_c_front", "140_c_front", "150_c_ceiling", "170_c_corner",
            "188_d_infeas", "193_d_infeas"]


def r6(v):
    return round(v, 6)


def unit(az_deg, el_deg=0.0):
    a, e = math.radians(az_deg), math.radians(el_deg)
    n = [math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)]
    s = math.sqrt(sum(c * c for c in n))
    return [c / s for c in n]


def plane(az_deg, dist, el_deg=0.0):
    return {"normal": unit(az_deg, el_deg), "distance_m": r6(dist)}


def approach_cap(margin):
    """The anchors' braking rule: the largest speed toward a plane whose margin d - d_s is
    `margin` that is still brakeable (v^2 / (2 a) + v t_lag = margin, a = 2.2 m/s^2,
    t_lag = 0.4 s), capped at 1.5 m/s."""
    m = max(0.0, margin)
    a, t = 2.2, 0.4
    return min(1.5, a * (-t + math.sqrt(t * t + 2.0 * m / a)))


def cap_velocity(v, planes, floor_m, d_s, d_s_floor, factor=0.8):
    """Scales v = [vx, vy, vz] down until its speed toward every plane is at most `factor` of
    the braking cap."""
    rows = [(p["normal"], p["distance_m"], d_s) for p in planes]
    if floor_m is not None:
        rows.append((E.FLOOR_NORMAL, floor_m, d_s_floor))
    scale = 1.0
    for n, d, ds in rows:
        toward = n[0] * v[0] + n[1] * v[1] + n[2] * v[2]
        cap = factor * approach_cap(d - ds)
        if toward > cap:
            scale = min(scale, cap / toward)
    return [c * scale for c in v]


def attitude(rng):
    return rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)


def u_prev(rng, phi, theta):
    return [r6(max(-0.4, min(0.4, phi + rng.uniform(-0.1, 0.1)))),
            r6(max(-0.4, min(0.4, theta + rng.uniform(-0.1, 0.1)))),
            r6(G + rng.uniform(-2.0, 2.0))]


def tunnel_sides(rng, width, off_max):
    off = rng.uniform(-off_max, off_max)
    return [plane(90.0, width / 2 + off), plane(-90.0, width / 2 - off)]


def surround(rng, k, dmin, dmax, el_max=0.0):
    """k planes at evenly spaced azimuths (jittered), distances in [dmin, dmax]."""
    out = []
    a0 = rng.uniform(0.0, 360.0)
    for i in range(k):
        az = a0 + 360.0 * i / k + rng.uniform(-8.0, 8.0)
        out.append(plane(((az + 180.0) % 360.0) - 180.0, rng.uniform(dmin, dmax), rng.uniform(-el_max, el_max)))
    return out


def make(rng):
    out = []

    def add(cat, sub, z, v, att, planes, floor_m, z_r, vx_r, vy_r, up, d_s=D_S, d_s_floor=D_S_FLOOR,
            cap=True):
        if cap:
            v = cap_velocity(v, planes, floor_m, d_s, d_s_floor)
        out.append({
            "id": "%03d_%s" % (len(out), sub), "category": cat, "sub": sub,
            "x0": [r6(z), r6(v[0]), r6(v[1]), r6(v[2]), r6(att[0]), r6(att[1])],
            "z_r": r6(z_r), "vx_r": r6(vx_r), "vy_r": r6(vy_r), "u_prev": up,
            "d_s": d_s, "d_s_floor": d_s_floor,
            "planes": planes, "floor_m": None if floor_m is None else r6(floor_m),
        })

    for _ in range(20):  # (a) free
        att = attitude(rng)
        planes = surround(rng, rng.randint(6, E.K_MAX - 1), 5.0, 15.0, el_max=20.0)
        floor_m = rng.uniform(3.0, 5.0) if rng.random() < 0.5 else None
        add("a_free", "a_free", rng.uniform(0.5, 2.5),
            [rng.uniform(-0.5, 2.0), rng.uniform(-0.8, 0.8), rng.uniform(-0.5, 0.5)], att, planes, floor_m,
            rng.uniform(0.8, 2.2), rng.uniform(0.0, 1.5), rng.uniform(-0.3, 0.3), u_prev(rng, *att))
    for _ in range(30):  # (b) diagonal wall ahead-left or ahead-right
        att = attitude(rng)
        side = rng.choice([1.0, -1.0])
        planes = tunnel_sides(rng, rng.uniform(3.5, 6.0), 0.4)
        planes.insert(0, plane(side * rng.uniform(30.0, 60.0), rng.uniform(1.2, 2.5)))
        planes += [plane(180.0, rng.uniform(5.0, 12.0)),
                   {"normal": [0.0, 0.0, 1.0], "distance_m": r6(rng.uniform(1.8, 3.0))}]
        add("b_diag", "b_diag", rng.uniform(0.5, 2.5),
            [rng.uniform(0.3, 1.2), side * rng.uniform(0.0, 0.4), rng.uniform(-0.3, 0.3)], att, planes,
            rng.choice([None, rng.uniform(1.5, 3.0)]), rng.uniform(1.0, 2.0), rng.uniform(0.8, 1.5),
            side * rng.uniform(0.0, 0.4), u_prev(rng, *att))
    for _ in range(25):  # (c) corner: ahead and side at once
        att = attitude(rng)
        side = rng.choice([1.0, -1.0])
        a1 = rng.uniform(-20.0, 20.0)
        planes = [plane(a1, rng.uniform(1.5, 3.0)), plane(a1 + side * rng.uniform(70.0, 110.0), rng.uniform(1.2, 2.0))]
        planes += surround(rng, rng.randint(2, 5), 4.0, 10.0)
        add("c_corner", "c_corner", rng.uniform(0.5, 2.5),
            [rng.uniform(0.3, 1.2), side * rng.uniform(0.0, 0.6), rng.uniform(-0.3, 0.3)], att, planes,
            rng.choice([None, rng.uniform(1.5, 3.0)]), rng.uniform(1.0, 2.0), rng.uniform(0.8, 1.5),
            side * rng.uniform(0.2, 0.6), u_prev(rng, *att))
    for _ in range(25):  # (d) T junction: wall ahead, branch opening to one side
        att = attitude(rng)
        side = rng.choice([1.0, -1.0])
        half = rng.uniform(1.6, 2.2)
        planes = [plane(0.0, rng.uniform(2.0, 4.0)),
                  plane(side * rng.uniform(30.0, 60.0), rng.uniform(1.3, 2.2)),
                  plane(side * rng.uniform(110.0, 150.0), rng.uniform(1.3, 2.2)),
                  plane(-side * 90.0, half + rng.uniform(-0.3, 0.3)),
                  plane(180.0, rng.uniform(5.0, 12.0)),
                  {"normal": [0.0, 0.0, 1.0], "distance_m": r6(rng.uniform(1.8, 3.0))}]
        add("d_junction", "d_junction", rng.uniform(0.5, 2.5),
            [rng.uniform(0.3, 1.0), side * rng.uniform(0.0, 0.5), rng.uniform(-0.3, 0.3)], att, planes,
            rng.choice([None, rng.uniform(1.5, 3.0)]), rng.uniform(1.0, 2.0), rng.uniform(0.5, 1.0),
            side * rng.uniform(0.4, 1.0), u_prev(rng, *att))
    for k in range(25):  # (e) floor active
        att = attitude(rng)
        z = rng.uniform(0.5, 2.5)
        floor_m = rng.uniform(0.6, 1.2)
        planes = tunnel_sides(rng, rng.uniform(3.5, 6.0), 0.5)
        planes.append({"normal": [0.0, 0.0, 1.0], "distance_m": r6(rng.uniform(2.0, 4.0))})
        sub = "e_floor"
        if k % 2 == 1:
            planes.insert(0, plane(rng.uniform(-15.0, 15.0), rng.uniform(1.2, 2.5), -rng.uniform(20.0, 60.0)))
            sub = "e_floor_pile"
        add("e_floor", sub, z, [rng.uniform(0.0, 1.2), rng.uniform(-0.3, 0.3), rng.uniform(-0.5, 0.1)], att,
            planes, floor_m, z - (floor_m - D_S_FLOOR) - rng.uniform(0.3, 1.0), rng.uniform(0.3, 1.2),
            0.0, u_prev(rng, *att))
    for k in range(15):  # (f) sloped ceiling / rock pile ahead
        att = attitude(rng)
        z = rng.uniform(0.5, 2.5)
        up = k % 2 == 0
        el = rng.uniform(20.0, 60.0) * (1.0 if up else -1.0)
        planes = [plane(rng.uniform(-20.0, 20.0), rng.uniform(1.3, 2.5), el)]
        planes += tunnel_sides(rng, rng.uniform(3.5, 6.0), 0.5)
        planes.append(plane(180.0, rng.uniform(5.0, 12.0)))
        z_r = z + rng.uniform(0.5, 1.5) if up else z - rng.uniform(0.3, 1.0)
        add("f_slope", "f_slope_up" if up else "f_slope_down", z,
            [rng.uniform(0.3, 1.2), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)], att, planes,
            None if up else rng.uniform(1.5, 3.0), z_r, rng.uniform(0.8, 1.5), 0.0, u_prev(rng, *att))
    for _ in range(15):  # (g) all K_MAX rows: K_MAX - 1 planes close round, and the floor
        att = attitude(rng)
        planes = surround(rng, E.K_MAX - 1, 1.3, 3.0, el_max=30.0)
        az = math.radians(rng.uniform(-180.0, 180.0))
        spd = rng.uniform(0.5, 1.2)
        add("g_kmax", "g_kmax", rng.uniform(0.5, 2.5),
            [rng.uniform(-0.5, 1.0), rng.uniform(-0.5, 0.5), rng.uniform(-0.3, 0.3)], att, planes,
            rng.uniform(1.0, 2.0), rng.uniform(1.0, 2.0), spd * math.cos(az), spd * math.sin(az),
            u_prev(rng, *att))
    for k in range(15):  # (h) already inside a safety distance
        att = attitude(rng)
        planes = tunnel_sides(rng, rng.uniform(4.0, 6.0), 0.3)
        planes.append({"normal": [0.0, 0.0, 1.0], "distance_m": r6(rng.uniform(2.0, 3.0))})
        floor_m = rng.uniform(1.5, 3.0)
        which = k % 3
        bad = rng.uniform(0.6, 0.95)
        if which == 0:
            planes.insert(0, plane(rng.choice([1.0, -1.0]) * rng.uniform(30.0, 60.0), bad * D_S))
            sub = "h_diag"
        elif which == 1:
            planes.insert(0, plane(rng.uniform(-20.0, 20.0), bad * D_S))
            planes.insert(1, plane(rng.choice([1.0, -1.0]) * rng.uniform(70.0, 110.0), rng.uniform(1.2, 2.0)))
            sub = "h_corner"
        else:
            floor_m = bad * D_S_FLOOR
            sub = "h_floor"
        add("h_infeas", sub, rng.uniform(0.5, 2.0),
            [rng.uniform(0.0, 1.0), rng.uniform(-0.3, 0.3), rng.uniform(-0.5, 0.5)], att, planes, floor_m,
            rng.uniform(1.0, 2.0), rng.uniform(0.3, 1.0), 0.0, u_prev(rng, *att), cap=False)
    with open(os.path.join(ROOT, "data", "anchors", "instances.json")) as fh:
        axes = {i["id"]: i for i in json.load(fh)["instances"]}
    for aid in AXES_IDS:  # (i) the paper's problem, as K = 5 planes
        inst = E.from_axes_instance(axes[aid])
        inst.update({"id": "%03d_i_axes_%s" % (len(out), aid), "category": "i_axes", "sub": "i_axes",
                     "anchor_id": aid})
        out.append(inst)
    recovery(random.Random(SEED + 1), add)
    return out


def ramp(plane, v, rule):
    """The navigator's ramp for one plane (crates/subt-core/src/navigator/recovery.rs), or None
    when braking keeps the plane at d_s."""
    n = plane["normal"]
    v_in = max(0.0, n[0] * v[0] + n[1] * v[1] + n[2] * v[2])
    lag = 0.0 if abs(n[2]) > 0.5 else rule["lag_s"]
    a_b, a_w, w = rule["a_brake"], rule["a_back"], rule["w"]
    d_min = plane["distance_m"] - v_in * lag - v_in * v_in / (2.0 * a_b)
    if d_min >= D_S:
        return None
    return {"start_m": r6(d_min - w * (lag + v_in / a_b) - w * w / (2.0 * a_w) - rule["margin_m"]), "rate_mps": w}


def recovery(rng, add):
    """(j) rows braking cannot keep at d_s, each with its ramp (default navigator settings:
    recovery_speed_mps 0.5, recovery_tilt_rad 0.15, recovery_margin_m 0.05; the model's attitude
    time constant 0.5 s; the OCP's largest tilt 0.4 rad)."""
    rule = {"w": 0.5, "a_back": G * math.tan(0.15), "a_brake": G * math.tan(0.4), "lag_s": 0.5, "margin_m": 0.05}
    for k in range(20):
        att = attitude(rng)
        planes = tunnel_sides(rng, rng.uniform(3.0, 6.0), 0.3)
        planes.append({"normal": [0.0, 0.0, 1.0], "distance_m": r6(rng.uniform(1.6, 3.0))})
        which = k % 4
        v = [rng.uniform(0.0, 1.0), rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.2)]
        if which == 0:  # a diagonal wall inside, moving toward, away or at rest
            az = rng.choice([1.0, -1.0]) * rng.uniform(30.0, 60.0)
            planes.insert(0, plane(az, rng.uniform(0.5, 0.95) * D_S))
            s = rng.uniform(-0.5, 0.8)
            v = [s * math.cos(math.radians(az)), s * math.sin(math.radians(az)), v[2]]
            sub = "j_inside"
        elif which == 1:  # a wall ahead still outside, approached too fast
            planes.insert(0, plane(rng.uniform(-20.0, 20.0), rng.uniform(1.2, 1.8)))
            v[0] = rng.uniform(1.2, 2.0)
            sub = "j_late"
        elif which == 2:  # a corner: two walls inside
            az = rng.uniform(-20.0, 20.0)
            planes.insert(0, plane(az, rng.uniform(0.6, 0.95) * D_S))
            planes.insert(1, plane(az + rng.choice([1.0, -1.0]) * rng.uniform(70.0, 110.0),
                                   rng.uniform(0.6, 0.95) * D_S))
            sub = "j_corner"
        else:  # the roof inside, climbing
            planes[-1] = {"normal": [0.0, 0.0, 1.0], "distance_m": r6(rng.uniform(0.5, 0.95) * D_S)}
            v[2] = rng.uniform(0.0, 0.6)
            sub = "j_roof"
        v = [r6(x) for x in v]
        for pl in planes:
            rp = ramp(pl, v, rule)
            if rp is not None:
                pl["recovery"] = rp
        add("j_recovery", sub, rng.uniform(1.0, 2.0), v, att, planes, rng.uniform(1.0, 2.0),
            rng.uniform(1.0, 2.0), rng.uniform(0.3, 1.0), 0.0, u_prev(rng, *att), cap=False)


def write_json(path, doc, list_key):
    """JSON with one list entry per line (readable diffs, compact file)."""
    head = {k: v for k, v in doc.items() if k != list_key}
    text = json.dumps(head, indent=1)[:-2]
    text += ',\n "%s": [\n' % list_key
    text += ",\n".join("  " + json.dumps(item) for item in doc[list_key])
    text += "\n ]\n}\n"
    with open(path, "w") as fh:
        fh.write(text)
    json.loads(text)


def main():
    instances = make(random.Random(SEED))
    for inst in instances:
        E.rows_of(inst)  # validates normals and counts
    doc = {
        "about": "K-plane OCP instances (docs/ocp_planes.md), made by tools/make_planes_instances.py (seed %d)"
                 % SEED,
        "layout": {
            "x0": ["z", "vx", "vy", "vz", "phi", "theta"],
            "u_prev": ["phi_d", "theta_d", "T"],
            "planes": "{normal (unit, yaw-free levelled body frame FLU), distance_m}, free side n . p < d; "
                      "at most K_MAX = %d rows with the floor" % E.K_MAX,
            "floor_m": "distance to the floor plane (normal (0, 0, -1)) [m], or null: no floor row",
            "parameter_vector": "p = [x0 (6), z_r, vx_r, vy_r, u_prev (3), d_s, d_s_floor, floor_on, floor_m, "
                                "K_MAX x (on, nx, ny, nz, d)] (%d)" % E.NP,
            "u": "3N numbers, stage-major: [phi_d_0, theta_d_0, T_0, phi_d_1, ...]",
        },
        "seed": SEED,
        "instances": instances,
    }
    write_json(OUT, doc, "instances")
    counts = {}
    for inst in instances:
        counts[inst["sub"]] = counts.get(inst["sub"], 0) + 1
    print("wrote %d instances:" % len(instances), counts)


if __name__ == "__main__":
    main()
