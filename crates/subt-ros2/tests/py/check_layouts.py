"""Check CDR bytes written by subt-ros2 against rosbags' own ROS 2 definitions (Humble and
Jazzy typestores; mavros_msgs from MAVROS's .msg files): each message must deserialize and
serialize back to the very same bytes. Input: a JSON list of {"type", "store", "hex"[, "label"]}; output:
a JSON object {"store type": true/false or the error}."""
import json
import sys

from rosbags.typesys import Stores, get_types_from_msg, get_typestore

MAVROS = {
    "mavros_msgs/msg/State": """std_msgs/Header header
bool connected
bool armed
bool guided
bool manual_input
string mode
uint8 system_status
""",
    "mavros_msgs/msg/AttitudeTarget": """std_msgs/Header header
uint8 type_mask
geometry_msgs/Quaternion orientation
geometry_msgs/Vector3 body_rate
float32 thrust
""",
}
stores = {"humble": get_typestore(Stores.ROS2_HUMBLE), "jazzy": get_typestore(Stores.ROS2_JAZZY)}
for ts in stores.values():
    for name, text in MAVROS.items():
        ts.register(get_types_from_msg(text, name))
out = {}
for case in json.load(open(sys.argv[1])):
    ts = stores[case["store"]]
    data = bytes.fromhex(case["hex"])
    key = case.get("label") or f'{case["store"]} {case["type"]}'
    try:
        msg = ts.deserialize_cdr(data, case["type"])
        out[key] = bytes(ts.serialize_cdr(msg, case["type"])) == data
    except Exception as e:  # noqa: BLE001 - reported to the Rust test
        out[key] = f"{type(e).__name__}: {e}"
json.dump(out, sys.stdout)
print()
