"""Write a CARMEN log's FLASER scans as a rosbag2 MCAP with `rosbags` (an independent
rosbag2 writer): sensor_msgs/LaserScan on /scan (beam i at -pi/2 + i*pi/n, CARMEN's 180 deg
convention; readings >= range_max are no-returns) and nav_msgs/Odometry on /odom (the
logged pose; twist.angular.z = yaw change / 0.1 s). Time stamps: 0.1 s per scan (CARMEN's
own are unreliable). Usage: carmen_to_mcap.py LOG OUT_DIR RANGE_MAX_M [humble|jazzy]"""
import math
import sys

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

log, out, range_max = sys.argv[1], sys.argv[2], float(sys.argv[3])
distro = sys.argv[4] if len(sys.argv) > 4 else "jazzy"
ts = get_typestore(Stores.ROS2_HUMBLE if distro == "humble" else Stores.ROS2_JAZZY)
T = ts.types
LaserScan = T["sensor_msgs/msg/LaserScan"]
Odometry = T["nav_msgs/msg/Odometry"]
Header, Time = T["std_msgs/msg/Header"], T["builtin_interfaces/msg/Time"]
Pose, PoseCov = T["geometry_msgs/msg/Pose"], T["geometry_msgs/msg/PoseWithCovariance"]
Twist, TwistCov = T["geometry_msgs/msg/Twist"], T["geometry_msgs/msg/TwistWithCovariance"]
Point, Quat, Vec3 = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"], T["geometry_msgs/msg/Vector3"]

scans = []
with open(log) as f:
    for line in f:
        tok = line.split()
        if not tok or tok[0] != "FLASER":
            continue
        n = int(tok[1])
        ranges = [float(x) for x in tok[2:2 + n]]
        x, y, th = (float(v) for v in tok[2 + n:5 + n])
        scans.append((ranges, x, y, th))

dt = 0.1
with Writer(out, version=9, storage_plugin=StoragePlugin.MCAP) as w:
    c_scan = w.add_connection("/scan", LaserScan.__msgtype__, typestore=ts)
    c_odom = w.add_connection("/odom", Odometry.__msgtype__, typestore=ts)
    prev_th = None
    for k, (ranges, x, y, th) in enumerate(scans):
        t = 1.0 + k * dt
        ns = int(round(t * 1e9))
        stamp = Time(sec=int(t), nanosec=ns % 1_000_000_000)
        n = len(ranges)
        inc = math.pi / (n - 1) if (n % 2 == 1 and n > 1) else math.pi / n
        rate = 0.0 if prev_th is None else math.remainder(th - prev_th, 2 * math.pi) / dt
        prev_th = th
        odom = Odometry(
            header=Header(stamp=stamp, frame_id="odom"), child_frame_id="base_link",
            pose=PoseCov(pose=Pose(position=Point(x=x, y=y, z=0.0),
                                   orientation=Quat(x=0.0, y=0.0, z=math.sin(th / 2), w=math.cos(th / 2))),
                         covariance=np.zeros(36)),
            twist=TwistCov(twist=Twist(linear=Vec3(x=0.0, y=0.0, z=0.0), angular=Vec3(x=0.0, y=0.0, z=rate)),
                           covariance=np.zeros(36)))
        # the pose first, so that it is the latest one at the scan's stamp
        w.write(c_odom, ns, ts.serialize_cdr(odom, Odometry.__msgtype__))
        scan = LaserScan(
            header=Header(stamp=stamp, frame_id="laser"),
            angle_min=-math.pi / 2, angle_max=-math.pi / 2 + (n - 1) * inc, angle_increment=inc,
            time_increment=0.0, scan_time=dt, range_min=0.0, range_max=range_max,
            ranges=np.array(ranges, dtype=np.float32), intensities=np.array([], dtype=np.float32))
        w.write(c_scan, ns, ts.serialize_cdr(scan, LaserScan.__msgtype__))
print(len(scans))
