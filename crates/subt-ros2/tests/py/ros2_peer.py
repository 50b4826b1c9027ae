"""An independent ROS 2 system (Python cyclonedds with the ROS 2 type names) around `subt
node`: publishes LaserScan (reliable, as lidar drivers do), Range up/down, Imu and
TwistStamped (best effort, as MAVROS does), mavros State (armed, OFFBOARD) and commands;
receives the node's AttitudeTarget and DiagnosticArray. Prints one JSON object.

Phase "wall" (0 .. 0.4 T): a corridor 3 m wide with a wall 0.6 m ahead, flying at 0.3 m/s.
Phase "hover" (0.4 T .. 0.8 T): the command `hover`, no wall ahead, at rest at z_r.
Phase "stale" (0.8 T .. T): as "hover", but the lidar falls silent.
"""
import argparse
import json
import math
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
ap.add_argument("--duration", type=float, default=15.0)
ap.add_argument("--yaw", type=float, default=0.7)
args = ap.parse_args()

dp = DomainParticipant(args.domain)
reliable = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(10))
best_effort = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5))


def writer(name, typ, qos):
    return DataWriter(dp, Topic(dp, "rt" + name, typ), qos=qos)


def reader(name, typ):
    return DataReader(dp, Topic(dp, "rt" + name, typ), qos=best_effort)


Range = m.RangeHumble if args.distro == "humble" else m.RangeJazzy
w_scan = writer("/scan", m.LaserScan, reliable)
w_up = writer("/range/up", Range, best_effort)
w_down = writer("/range/down", Range, best_effort)
w_imu = writer("/mavros/imu/data", m.Imu, best_effort)
w_vel = writer("/mavros/local_position/velocity_body", m.TwistStamped, best_effort)
w_state = writer("/mavros/state", m.State, best_effort)
w_cmd = writer("/subt/command", m.StringMsg, reliable)
r_att = reader("/mavros/setpoint_raw/attitude", m.AttitudeTarget)
r_diag = reader("/subt/diagnostics", m.DiagnosticArray)


def stamp(t):
    return m.Header(stamp=m.Time(sec=int(t), nanosec=int((t % 1.0) * 1e9)), frame_id="base_link")


def scan(t, wall_ahead_m):
    n = 360
    inc = 2.0 * math.pi / n
    ranges = []
    for i in range(n):
        a = -math.pi + i * inc
        r = math.inf
        if abs(math.sin(a)) > 1e-6:
            r = min(r, 1.5 / abs(math.sin(a)))  # corridor walls at y = +-1.5 m
        if wall_ahead_m is not None and math.cos(a) > 1e-6:
            r = min(r, wall_ahead_m / math.cos(a))
        ranges.append(r if r <= 12.0 else math.inf)
    return m.LaserScan(header=stamp(t), angle_min=-math.pi, angle_max=math.pi - inc,
                       angle_increment=inc, scan_time=0.1, range_min=0.1, range_max=12.0,
                       ranges=ranges)


def rng(t, r):
    return Range(header=stamp(t), radiation_type=1, field_of_view=0.05, min_range=0.05,
                 max_range=8.0, range=r)


yaw = args.yaw
q = m.Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))
att, diags = [], []
t0 = time.monotonic()
next_scan = next_fast = next_state = 0.0
hover_sent = 0
while True:
    t = time.monotonic() - t0
    if t >= args.duration:
        break
    phase = "wall" if t < 0.4 * args.duration else "hover" if t < 0.8 * args.duration else "stale"
    if t >= next_fast:
        next_fast += 0.02
        w_imu.write(m.Imu(header=stamp(t), orientation=q,
                          linear_acceleration=m.Vector3(z=9.81)))
        v = 0.3 if phase == "wall" else 0.0
        w_vel.write(m.TwistStamped(header=stamp(t), twist=m.Twist(linear=m.Vector3(x=v))))
        w_down.write(rng(t, 1.0))
        w_up.write(rng(t, math.inf))  # REP-117: nothing within max_range
    if t >= next_scan:
        next_scan += 0.1
        if phase != "stale":
            w_scan.write(scan(t, 0.6 if phase == "wall" else None))
    if t >= next_state:
        next_state += 0.2
        w_state.write(m.State(header=stamp(t), connected=True, armed=True, guided=True,
                              mode="OFFBOARD"))
        if phase != "wall" and hover_sent < 5:
            w_cmd.write(m.StringMsg(data="hover"))
            hover_sent += 1
    for s in r_att.take(N=100):
        if not isinstance(s, m.AttitudeTarget):
            continue
        o = s.orientation
        roll = math.atan2(2 * (o.w * o.x + o.y * o.z), 1 - 2 * (o.x * o.x + o.y * o.y))
        pitch = math.asin(max(-1.0, min(1.0, 2 * (o.w * o.y - o.z * o.x))))
        yaw_sp = math.atan2(2 * (o.w * o.z + o.x * o.y), 1 - 2 * (o.y * o.y + o.z * o.z))
        att.append({"t": t, "phase": phase, "roll": roll, "pitch": pitch, "yaw": yaw_sp,
                    "yaw_rate": s.body_rate.z, "thrust": s.thrust, "type_mask": s.type_mask,
                    "frame": s.header.frame_id,
                    "stamp_minus_wall": s.header.stamp.sec + s.header.stamp.nanosec * 1e-9 - time.time()})
    for s in r_diag.take(N=10):
        if not isinstance(s, m.DiagnosticArray):
            continue
        diags.append({"t": t, "phase": phase, "status": [
            {"name": st.name, "level": st.level, "message": st.message,
             "values": {kv.key: kv.value for kv in st.values}} for st in s.status]})
    time.sleep(0.005)

json.dump({"attitude": att, "diagnostics": diags}, sys.stdout)
print()
