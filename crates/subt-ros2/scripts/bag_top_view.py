"""Top view of a rosbag2 MCAP (a `subt sim --mcap` run.mcap, or any bag with /tf and /scan)
drawn straight from the bag with the Python MCAP reader and its ROS 2 decoder: the scans'
points placed by the /tf pose at their stamp (grey), the path of base_link (blue), and the
constraint planes of /subt/obstacles at a few instants (red inside d_s, green outside).
Writes an SVG without plotting libraries.

    python3 bag_top_view.py run.mcap out.svg [--every 4]"""
import argparse
import bisect
import math

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

ap = argparse.ArgumentParser()
ap.add_argument("bag")
ap.add_argument("svg")
ap.add_argument("--every", type=int, default=4, help="draw every Nth scan")
ap.add_argument("--planes", type=int, default=6, help="instants whose planes are drawn")
args = ap.parse_args()

stamp = lambda h: h.stamp.sec + h.stamp.nanosec * 1e-9
yaw_of = lambda q: math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
tf, scans, planes = [], [], []
with open(args.bag, "rb") as f:
    for schema, channel, message, m in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
        if channel.topic == "/tf":
            for tr in m.transforms:
                p, q = tr.transform.translation, tr.transform.rotation
                tf.append((stamp(tr.header), p.x, p.y, yaw_of(q)))
        elif channel.topic == "/scan":
            scans.append((stamp(m.header), m.angle_min, m.angle_increment, m.range_max, list(m.ranges)))
        elif channel.topic == "/subt/obstacles":
            planes.append((stamp(m.markers[0].header), [
                (mk.pose.position.x, mk.pose.position.y, mk.scale.x, mk.scale.y, mk.color.r > 0.5)
                for mk in m.markers if mk.ns == "subt_planes" and mk.action == 0 and mk.scale.z > 0.5]))
tf.sort()
times = [t[0] for t in tf]


def pose_at(t):
    i = bisect.bisect_right(times, t) - 1
    return tf[max(i, 0)]


points = []
for k, (t, a0, inc, rmax, ranges) in enumerate(scans):
    if k % args.every:
        continue
    _, x, y, yaw = pose_at(t)
    for i, r in enumerate(ranges):
        if math.isfinite(r) and 0 < r < rmax:
            a = yaw + a0 + i * inc
            points.append((x + r * math.cos(a), y + r * math.sin(a)))
path = [(x, y) for _, x, y, _ in tf]
xs = [p[0] for p in points + path]
ys = [p[1] for p in points + path]
x0, x1, y0, y1 = min(xs) - 1, max(xs) + 1, min(ys) - 1, max(ys) + 1
W = 900
s = W / (x1 - x0)
H = int((y1 - y0) * s) + 1
X = lambda x: (x - x0) * s
Y = lambda y: H - (y - y0) * s
out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H + 30}" viewBox="0 0 {W} {H + 30}">',
       '<rect width="100%" height="100%" fill="white"/>']
for gx in range(math.ceil(x0), math.floor(x1) + 1):
    out.append(f'<line x1="{X(gx):.1f}" y1="0" x2="{X(gx):.1f}" y2="{H}" stroke="#eee" stroke-width="1"/>')
for gy in range(math.ceil(y0), math.floor(y1) + 1):
    out.append(f'<line x1="0" y1="{Y(gy):.1f}" x2="{W}" y2="{Y(gy):.1f}" stroke="#eee" stroke-width="1"/>')
out.append('<g fill="#888">' + "".join(f'<circle cx="{X(px):.1f}" cy="{Y(py):.1f}" r="0.9"/>' for px, py in points) + "</g>")
out.append('<polyline fill="none" stroke="#1f5fbf" stroke-width="2" points="'
           + " ".join(f"{X(px):.1f},{Y(py):.1f}" for px, py in path) + '"/>')
if planes:
    for j in range(args.planes):
        t, ms = planes[int(j * (len(planes) - 1) / max(args.planes - 1, 1))]
        _, x, y, yaw = pose_at(t)
        c, sn = math.cos(yaw), math.sin(yaw)
        for px, py, sx, sy, inside in ms:
            hx, hy = (0.0, sy / 2) if sx < sy else (sx / 2, 0.0)  # the plane's half extent in the body
            ends = [(px + e * hx, py + e * hy) for e in (-1, 1)]
            w = [(x + c * bx - sn * by, y + sn * bx + c * by) for bx, by in ends]
            col = "#d62728" if inside else "#2ca02c"
            out.append(f'<line x1="{X(w[0][0]):.1f}" y1="{Y(w[0][1]):.1f}" x2="{X(w[1][0]):.1f}" y2="{Y(w[1][1]):.1f}" stroke="{col}" stroke-width="2.5"/>')
        out.append(f'<circle cx="{X(x):.1f}" cy="{Y(y):.1f}" r="4" fill="#1f5fbf"/>')
out.append(f'<text x="8" y="{H + 20}" font-family="sans-serif" font-size="13">{args.bag.split("/")[-1]}: '
           f'{len(scans)} scans (every {args.every}th drawn), path of base_link from /tf, constraint planes '
           f'(/subt/obstacles) at {args.planes} instants; grid 1 m</text>')
out.append("</svg>")
open(args.svg, "w").write("\n".join(out))
print(f"wrote {args.svg}: {len(points)} points, {len(path)} poses")
