#!/usr/bin/env python3
"""A flight controller played by pymavlink (an independent MAVLink implementation) for the
tests of `subt fly` (crates/subt-mavlink/tests/fly_pymavlink.rs).

It speaks as PX4 or ArduCopter (HEARTBEAT with the autopilot's custom_mode for OFFBOARD /
GUIDED_NOGPS and the armed flag), streams ATTITUDE, HIGHRES_IMU, DISTANCE_SENSOR (down 25, up
24), LOCAL_POSITION_NED, OPTICAL_FLOW_RAD and OBSTACLE_DISTANCE (72 bins of 5 deg, clockwise, BODY_FRD, cm,
max + 1 = clear) of a 2D corridor, and flies a point mass from the SET_ATTITUDE_TARGET it
receives: attitude from q (first-order), thrust = thrust / hover_throttle * g along the body's
up axis, linear drag. Like PX4 it grants OFFBOARD only after > 2 Hz of setpoints for > 1 s.

World: NED, corridor along north between walls at east = -half_width and +half_width, an
optional wall across it at north = wall_north_m. Everything ends after --duration seconds;
the result is one JSON object on stdout or in --out.
"""

import argparse
import json
import math
import os
import sys
import time

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402

G = 9.81
PX4_OFFBOARD = 6 << 16
PX4_POSCTL = 3 << 16
ACOPTER_GUIDED_NOGPS = 20
ACOPTER_STABILIZE = 0
SENSOR_OFFSET_M = 0.08  # the range finder sits this far above the skids


def quat_to_euler(q):
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def body_to_ned(roll, pitch, yaw, v):
    """FRD body vector -> NED (ZYX Euler)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    r = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    return [sum(r[i][j] * v[j] for j in range(3)) for i in range(3)]


def ray_to_walls(n, e, bearing, half_width, wall_north, max_m):
    """Distance from (n, e) along a NED bearing (clockwise from north) to the corridor."""
    dn, de = math.cos(bearing), math.sin(bearing)
    best = max_m + 1.0
    if de > 1e-9:
        best = min(best, (half_width - e) / de)
    elif de < -1e-9:
        best = min(best, (-half_width - e) / de)
    if wall_north is not None and dn > 1e-9:
        best = min(best, (wall_north - n) / dn)
    return best


class Vehicle:
    def __init__(self, args):
        self.n, self.e, self.z = 0.0, args.start_east_m, 0.0  # z up
        self.vn = self.ve = self.vz = 0.0
        self.roll = self.pitch = 0.0
        self.yaw = math.radians(args.start_yaw_deg)
        self.p = self.q = self.r = 0.0
        self.sp = None  # (roll, pitch, yaw, thrust)
        self.hover = args.hover_throttle

    def step(self, dt, engaged):
        if engaged and self.sp is not None:
            roll_sp, pitch_sp, yaw_sp, thrust = self.sp
        else:
            roll_sp, pitch_sp, yaw_sp, thrust = 0.0, 0.0, self.yaw, 0.0
        tau = 0.12
        k = min(1.0, dt / tau)
        old = (self.roll, self.pitch, self.yaw)
        self.roll += k * (roll_sp - self.roll)
        self.pitch += k * (pitch_sp - self.pitch)
        self.yaw = wrap(self.yaw + min(1.0, dt / 0.25) * wrap(yaw_sp - self.yaw))
        self.p = (self.roll - old[0]) / dt
        self.q = (self.pitch - old[1]) / dt
        self.r = wrap(self.yaw - old[2]) / dt
        acc_t = thrust / self.hover * G if engaged else 0.0
        a = body_to_ned(self.roll, self.pitch, self.yaw, [0.0, 0.0, -acc_t])
        an, ae, ad = a[0] - 0.1 * self.vn, a[1] - 0.1 * self.ve, a[2] + G - 0.2 * (-self.vz)
        self.vn += an * dt
        self.ve += ae * dt
        self.vz += -ad * dt
        if self.z <= 0.0 and self.vz < 0.0:
            self.vz = 0.0
        on_ground = self.z <= 0.0
        if on_ground:
            self.vn = self.ve = 0.0
        self.n += self.vn * dt
        self.e += self.ve * dt
        self.z = max(0.0, self.z + self.vz * dt)
        self.accel_frd = [0.0, 0.0, -acc_t if not on_ground else -G]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--autopilot", choices=["px4", "ardupilot"], default="px4")
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--hover-throttle", type=float, default=0.5)
    ap.add_argument("--half-width-m", type=float, default=1.5)
    ap.add_argument("--wall-north-m", type=float, default=None)
    ap.add_argument("--start-east-m", type=float, default=0.0)
    ap.add_argument("--start-yaw-deg", type=float, default=0.0)
    ap.add_argument("--pilot-offboard-at", type=float, default=2.0, help="pilot asks for the offboard mode")
    ap.add_argument("--pilot-arm-at", type=float, default=2.5)
    ap.add_argument("--scan-gap", type=float, nargs=2, default=None, help="no scans in [t0, t1)")
    ap.add_argument("--key", default=None, help="64 hex chars: sign, and accept only signed")
    ap.add_argument("--spoof-from", type=float, default=None, help="send unsigned walls at 0.5 m from t")
    ap.add_argument("--pilot", choices=["yes", "no"], default="yes", help="no: only commands arm / switch")
    ap.add_argument("--rtl-at", type=float, default=None, help="send RETURN_TO_LAUNCH to the companion")
    ap.add_argument("--out", default=None, help="write the JSON record here (default: stdout)")
    ap.add_argument("--companion-timeout", type=float, default=20.0, help="give up without setpoints")
    args = ap.parse_args()

    m = mavutil.mavlink_connection(
        f"udpout:127.0.0.1:{args.port}", source_system=1, source_component=1, dialect="common"
    )
    mav = m.mav
    if args.key:
        m.setup_signing(bytes.fromhex(args.key), sign_outgoing=True, allow_unsigned_callback=None, link_id=0)
    veh = Vehicle(args)
    px4 = args.autopilot == "px4"
    offboard_mode = PX4_OFFBOARD if px4 else ACOPTER_GUIDED_NOGPS
    manual_mode = PX4_POSCTL if px4 else ACOPTER_STABILIZE
    mode, armed, offboard_wanted = manual_mode, False, False
    t0 = time.monotonic()
    now = lambda: time.monotonic() - t0  # noqa: E731
    last = {"flow": -1, "hb": -1, "att": -1, "imu": -1, "pos": -1, "rng": -1, "up": -1, "scan": -1, "state": -1, "spoof": -1}
    rates = {"flow": 20.0, "hb": 1.0, "att": 50.0, "imu": 50.0, "pos": 30.0, "rng": 20.0, "up": 10.0, "scan": 10.0, "state": 10.0,
             "spoof": 20.0}
    out = {"setpoints": [], "states": [], "statustexts": [], "heartbeats": [], "t_offboard": None, "t_armed": None,
           "acks": [], "commands_in": []}
    first_sp = None
    t_prev = 0.0
    hb_type = mavutil.mavlink.MAV_TYPE_QUADROTOR
    hb_ap = mavutil.mavlink.MAV_AUTOPILOT_PX4 if px4 else mavutil.mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA

    def due(k, t):
        if t - last[k] >= 1.0 / rates[k]:
            last[k] = t
            return True
        return False

    while True:
        t = now()
        if t >= args.duration:
            break
        if first_sp is None and t > args.companion_timeout:
            out["error"] = "no setpoint from the companion"
            break
        # receive everything pending
        while True:
            msg = m.recv_match(blocking=False)
            if msg is None:
                break
            typ = msg.get_type()
            if typ == "SET_ATTITUDE_TARGET":
                if first_sp is None:
                    first_sp = t
                q = list(msg.q)
                roll, pitch, yaw = quat_to_euler(q)
                out["setpoints"].append([t, msg.time_boot_ms, msg.type_mask, *q, msg.body_roll_rate, msg.body_pitch_rate,
                                         msg.body_yaw_rate, msg.thrust, msg.target_system, msg.target_component])
                veh.sp = (roll, pitch, yaw, max(0.0, min(1.0, msg.thrust)))
            elif typ == "STATUSTEXT":
                out["statustexts"].append([t, msg.text])
            elif typ == "HEARTBEAT":
                out["heartbeats"].append([t, msg.type, msg.get_srcComponent()])
            elif typ == "COMMAND_LONG":
                out["commands_in"].append([t, msg.command, msg.param1, msg.param2])
                if msg.command == mavutil.mavlink.MAV_CMD_DO_SET_MODE:
                    want = int(msg.param2) << 16 if px4 else int(msg.param2)
                    if want == offboard_mode:
                        offboard_wanted = True
                elif msg.command == mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM and msg.param1 == 1.0:
                    if not armed:
                        armed = True
                        out["t_armed"] = t
            elif typ == "COMMAND_ACK":
                out["acks"].append([t, msg.command, msg.result])
        # the pilot, and PX4's offboard rule: > 2 Hz for the last second
        if args.pilot == "yes" and t >= args.pilot_offboard_at:
            offboard_wanted = True
        if offboard_wanted and mode != offboard_mode:
            recent = [s[0] for s in out["setpoints"] if s[0] > t - 1.0]
            if (not px4) or (len(recent) > 2 and first_sp is not None and t - first_sp > 1.0):
                mode = offboard_mode
                out["t_offboard"] = t
        if args.pilot == "yes" and t >= args.pilot_arm_at and not armed:
            armed = True
            out["t_armed"] = t
        engaged = armed and mode == offboard_mode
        dt = max(1e-4, t - t_prev)
        t_prev = t
        veh.step(dt, engaged)

        if due("hb", t):
            base = mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            if armed:
                base |= mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED
            mav.heartbeat_send(hb_type, hb_ap, base, mode, mavutil.mavlink.MAV_STATE_ACTIVE)
        tb = int(t * 1000)
        if due("att", t):
            mav.attitude_send(tb, veh.roll, veh.pitch, veh.yaw, veh.p, veh.q, veh.r)
        if due("imu", t):
            a = veh.accel_frd
            mav.highres_imu_send(int(t * 1e6), a[0], a[1], a[2], veh.p, veh.q, veh.r, 0, 0, 0, 0, 0, 0, 20, 0x3F)
        if due("pos", t):
            mav.local_position_ned_send(tb, veh.n, veh.e, -veh.z, veh.vn, veh.ve, -veh.vz)
        if due("rng", t):
            d = int(round((veh.z + SENSOR_OFFSET_M) * 100))
            mav.distance_sensor_send(tb, 5, 1200, d, 0, 0, 25, 0)
        if due("flow", t):
            # PX4's OPTICAL_FLOW_RAD: motion along +x (FRD) = positive flow about y, along +y =
            # negative flow about x; gyro-compensated terms zero (no rotation in this model)
            dt_i = 1.0 / rates["flow"]
            c, s_ = math.cos(veh.yaw), math.sin(veh.yaw)
            vx_b = c * veh.vn + s_ * veh.ve
            vy_b = -s_ * veh.vn + c * veh.ve
            d = veh.z + SENSOR_OFFSET_M
            mav.optical_flow_rad_send(int(t * 1e6), 0, int(dt_i * 1e6), -vy_b * dt_i / d, vx_b * dt_i / d,
                                      0.0, 0.0, 0.0, 20, 255, int(dt_i * 1e6), d)
        if due("up", t):
            mav.distance_sensor_send(tb, 5, 800, 801, 0, 1, 24, 0)
        gap = args.scan_gap is not None and args.scan_gap[0] <= t < args.scan_gap[1]
        if due("scan", t) and not gap:
            dist = []
            for i in range(72):
                bearing = veh.yaw + math.radians(5.0 * i)  # clockwise from forward
                r = ray_to_walls(veh.n, veh.e, bearing, args.half_width_m, args.wall_north_m, 12.0)
                dist.append(1201 if r > 12.0 else max(1, int(round(r * 100))))
            src = m.mav.srcComponent
            m.mav.srcComponent = 158  # the lidar is its own component on the link
            mav.obstacle_distance_send(int(t * 1e6), 0, dist, 5, 10, 1200, 5.0, 0.0, mavutil.mavlink.MAV_FRAME_BODY_FRD)
            m.mav.srcComponent = src
        if args.spoof_from is not None and t >= args.spoof_from and due("spoof", t):
            # an intruder: unsigned, a wall 0.5 m away all round
            signing = m.mav.signing.sign_outgoing
            m.mav.signing.sign_outgoing = False
            src = m.mav.srcComponent
            m.mav.srcComponent = 197
            mav.obstacle_distance_send(int(t * 1e6), 0, [50] * 72, 5, 10, 1200, 5.0, 0.0,
                                       mavutil.mavlink.MAV_FRAME_BODY_FRD)
            m.mav.srcComponent = src
            m.mav.signing.sign_outgoing = signing
        if args.rtl_at is not None and t >= args.rtl_at:
            args.rtl_at = None
            mav.command_long_send(1, 191, mavutil.mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0, 0, 0, 0, 0, 0)
        if due("state", t):
            out["states"].append([t, veh.n, veh.e, veh.z, veh.vn, veh.ve, veh.vz, veh.yaw, int(engaged)])
        time.sleep(0.004)
    if args.out:
        with open(args.out, "w") as f:
            json.dump(out, f)
    else:
        json.dump(out, sys.stdout)
        sys.stdout.write("\n")


if __name__ == "__main__":
    main()
