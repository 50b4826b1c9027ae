"""An independent ROS 2 system (Python cyclonedds with the ROS 2 type names) around `subt
node` with a 3D lidar: publishes sensor_msgs/PointCloud2 on /ouster/points (reliable, an
Ouster-like layout: 48-byte points, x y z FLOAT32 at 0 4 8 listed after other fields, padded
rows, NaN for no return), a LaserScan of the same corridor without the wall ahead, Range,
Imu, TwistStamped and mavros State; receives the node's AttitudeTarget. Prints one JSON
object: the setpoints and the malformed clouds it sent.

Phase "wall" (0 .. 0.4 T): a corridor 3 m wide, flying at 0.3 m/s; only the cloud shows a
wall 0.6 m ahead.
Phase "open" (0.4 T .. T): the cloud shows no wall ahead; in it, once each 0.5 s apart, four
malformed clouds (no z field, z as FLOAT64, data too short, row_step below width x
point_step), each named by the field the node must name.
"""
import argparse
import json
import math
import struct
import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

import ros2_types as m

ap = argparse.ArgumentParser()
ap.add_argument("--domain", type=int, required=True)
ap.add_argument("--distro", default="jazzy")
ap.add_argument("--duration", type=float, default=12.0)
args = ap.parse_args()

dp = DomainParticipant(args.domain)
reliable = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(10))
best_effort = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5))


def writer(name, typ, qos):
    return DataWriter(dp, Topic(dp, "rt" + name, typ), qos=qos)


Range = m.RangeHumble if args.distro == "humble" else m.RangeJazzy
w_cloud = writer("/ouster/points", m.PointCloud2, reliable)
w_scan = writer("/scan", m.LaserScan, reliable)
w_up = writer("/range/up", Range, best_effort)
w_down = writer("/range/down", Range, best_effort)
w_imu = writer("/mavros/imu/data", m.Imu, best_effort)
w_vel = writer("/mavros/local_position/velocity_body", m.TwistStamped, best_effort)
w_state = writer("/mavros/state", m.State, best_effort)
r_att = DataReader(dp, Topic(dp, "rt/mavros/setpoint_raw/attitude", m.AttitudeTarget), qos=best_effort)


def stamp(t):
    return m.Header(stamp=m.Time(sec=int(t), nanosec=int((t % 1.0) * 1e9)), frame_id="os_sensor")


def corridor_range(d, wall_ahead_m):
    """Range along the unit direction d to the corridor (walls y = +-1.5, floor z = -1,
    roof z = +1.5) and, if given, a wall x = wall_ahead_m; inf beyond 12 m."""
    r = math.inf
    for axis, lo, hi in ((1, -1.5, 1.5), (2, -1.0, 1.5)):
        if d[axis] > 1e-9:
            r = min(r, hi / d[axis])
        elif d[axis] < -1e-9:
            r = min(r, lo / d[axis])
    if wall_ahead_m is not None and d[0] > 1e-9:
        r = min(r, wall_ahead_m / d[0])
    return r if r <= 12.0 else math.inf


RINGS, COLS, STEP = 16, 256, 48
ROW_STEP = COLS * STEP + 16  # padded rows
FIELDS = [  # Ouster's order of fields is not x, y, z first: the node must use the offsets
    m.PointField(name="intensity", offset=16, datatype=7, count=1),
    m.PointField(name="t", offset=20, datatype=6, count=1),
    m.PointField(name="ring", offset=26, datatype=4, count=1),
    m.PointField(name="x", offset=0, datatype=7, count=1),
    m.PointField(name="y", offset=4, datatype=7, count=1),
    m.PointField(name="z", offset=8, datatype=7, count=1),
]


def cloud_data(wall_ahead_m):
    data = bytearray(RINGS * ROW_STEP)
    for ring in range(RINGS):
        el = math.radians(-30.0 + 60.0 * ring / (RINGS - 1))
        for col in range(COLS):
            az = -math.pi + 2.0 * math.pi * col / COLS
            d = (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el))
            r = corridor_range(d, wall_ahead_m)
            p = (math.nan,) * 3 if math.isinf(r) else tuple(r * c for c in d)
            base = ring * ROW_STEP + col * STEP
            struct.pack_into("<3f", data, base, *p)
            struct.pack_into("<fIxxH", data, base + 16, 100.0, col * 1000, ring)
    return bytes(data)


def cloud(t, data, fields=FIELDS, row_step=ROW_STEP):
    return m.PointCloud2(header=stamp(t), height=RINGS, width=COLS, fields=fields,
                         is_bigendian=False, point_step=STEP, row_step=row_step, data=data,
                         is_dense=False)


WALL, OPEN = cloud_data(0.6), cloud_data(None)
BAD = [  # (what the node's error must name, the message)
    ("`z`", lambda t: cloud(t, OPEN, fields=[f for f in FIELDS if f.name != "z"])),
    ("datatype 8", lambda t: cloud(t, OPEN, fields=FIELDS[:-1] + [
        m.PointField(name="z", offset=8, datatype=8, count=1)])),
    ("PointCloud2.data", lambda t: cloud(t, OPEN[: len(OPEN) // 2])),
    ("PointCloud2.row_step", lambda t: cloud(t, OPEN, row_step=COLS * STEP - 4)),
]


def scan(t):
    n = 360
    inc = 2.0 * math.pi / n
    ranges = [corridor_range((math.cos(-math.pi + i * inc), math.sin(-math.pi + i * inc), 0.0), None)
              for i in range(n)]
    return m.LaserScan(header=stamp(t), angle_min=-math.pi, angle_max=math.pi - inc,
                       angle_increment=inc, scan_time=0.1, range_min=0.1, range_max=12.0,
                       ranges=ranges)


def rng(t, r):
    return Range(header=stamp(t), radiation_type=1, field_of_view=0.05, min_range=0.05,
                 max_range=8.0, range=r)


att, bad_sent = [], []
t0 = time.monotonic()
next_scan = next_fast = next_state = 0.0
next_bad = 0.4 * args.duration + 1.0
while True:
    t = time.monotonic() - t0
    if t >= args.duration:
        break
    phase = "wall" if t < 0.4 * args.duration else "open"
    if t >= next_fast:
        next_fast += 0.02
        w_imu.write(m.Imu(header=stamp(t), linear_acceleration=m.Vector3(z=9.81)))
        w_vel.write(m.TwistStamped(header=stamp(t), twist=m.Twist(linear=m.Vector3(x=0.3))))
        w_down.write(rng(t, 1.0))
        w_up.write(rng(t, math.inf))
    if t >= next_scan:
        next_scan += 0.1
        w_scan.write(scan(t))
        if phase == "open" and t >= next_bad and len(bad_sent) < len(BAD):
            name, make = BAD[len(bad_sent)]
            w_cloud.write(make(t))
            bad_sent.append(name)
            next_bad = t + 0.5
        else:
            w_cloud.write(cloud(t, WALL if phase == "wall" else OPEN))
    if t >= next_state:
        next_state += 0.2
        w_state.write(m.State(header=stamp(t), connected=True, armed=True, guided=True,
                              mode="OFFBOARD"))
    for s in r_att.take(N=100):
        if not isinstance(s, m.AttitudeTarget):
            continue
        o = s.orientation
        pitch = math.asin(max(-1.0, min(1.0, 2 * (o.w * o.y - o.z * o.x))))
        att.append({"t": t, "phase": phase, "pitch": pitch, "thrust": s.thrust})
    time.sleep(0.005)

json.dump({"attitude": att, "bad_sent": bad_sent}, sys.stdout)
print()
