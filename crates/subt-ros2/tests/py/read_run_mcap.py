"""Read a run.mcap with the Python MCAP reader and its ROS 2 decoder (mcap, mcap-ros2-support:
independent of subt's writer) and print a JSON summary: the profile, per topic the schema
and the message count, the /tf poses, the setpoints' thrust and the scans' sizes. And the CDR
layout against rosbags' own ROS 2 Jazzy definitions (mavros_msgs/AttitudeTarget from MAVROS's
.msg): the first message of each type must deserialize and serialize back to the same bytes."""
import json
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

ts = get_typestore(Stores.ROS2_JAZZY)
ts.register(get_types_from_msg("""std_msgs/Header header
uint8 type_mask
uint8 IGNORE_ROLL_RATE = 1
uint8 IGNORE_PITCH_RATE = 2
uint8 IGNORE_YAW_RATE = 4
uint8 IGNORE_THRUST = 64
uint8 IGNORE_ATTITUDE = 128
geometry_msgs/Quaternion orientation
geometry_msgs/Vector3 body_rate
float32 thrust
""", "mavros_msgs/msg/AttitudeTarget"))
roundtrip = {}

topics, tf, thrust, scans, markers, path_len = {}, [], [], [], [], 0
with open(sys.argv[1], "rb") as f:
    r = make_reader(f, decoder_factories=[DecoderFactory()])
    profile = r.get_header().profile
    for schema, channel, message, m in r.iter_decoded_messages():
        t = topics.setdefault(channel.topic, {"schema": schema.name, "encoding": channel.message_encoding, "count": 0})
        t["count"] += 1
        if schema.name not in roundtrip:
            back = ts.serialize_cdr(ts.deserialize_cdr(message.data, schema.name), schema.name)
            roundtrip[schema.name] = bytes(back) == bytes(message.data)
        stamp = lambda h: h.stamp.sec + h.stamp.nanosec * 1e-9
        if channel.topic == "/tf":
            for tr in m.transforms:
                p = tr.transform.translation
                tf.append({"t": stamp(tr.header), "frame": tr.header.frame_id, "child": tr.child_frame_id,
                           "x": p.x, "y": p.y, "z": p.z})
        elif channel.topic == "/mavros/setpoint_raw/attitude":
            thrust.append(m.thrust)
        elif channel.topic == "/scan":
            scans.append({"n": len(m.ranges), "inc": m.angle_increment, "max": m.range_max})
        elif channel.topic == "/subt/obstacles":
            markers.append(len(m.markers))
        elif channel.topic == "/subt/path":
            path_len = len(m.poses)
json.dump({"profile": profile, "topics": topics, "tf": tf, "thrust": thrust, "scans": scans,
           "markers": markers, "path_len": path_len, "rosbags_roundtrip": roundtrip}, sys.stdout)
print()
