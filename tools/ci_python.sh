#!/usr/bin/env bash
# Python packages the tests use, pinned: pymavlink (an independent MAVLink implementation that
# plays the flight controller in crates/subt-mavlink/tests), cyclonedds (an independent DDS
# that plays the ROS 2 system in crates/subt-ros2/tests), rosbags (an independent rosbag2 MCAP
# writer), mcap + mcap-ros2-support (the Python MCAP reader and its ROS 2 decoder).
# Idempotent and quiet.
set -euo pipefail
PY="${PYTHON:-python3}"
need() { # need MODULE PACKAGE==VERSION
    local mod="$1" spec="$2" ver="${2#*==}"
    if ! "$PY" -c "import importlib.metadata as m, sys; import $mod; sys.exit(0 if m.version('${spec%%==*}') == '$ver' else 1)" 2>/dev/null; then
        "$PY" -m pip install --quiet --disable-pip-version-check --root-user-action=ignore "$spec" \
            || "$PY" -m pip install --quiet --disable-pip-version-check --break-system-packages "$spec"
    fi
}
need pymavlink pymavlink==2.4.50
need cyclonedds cyclonedds==11.0.1
need rosbags rosbags==0.11.9
need mcap mcap==1.6.0
need mcap_ros2 mcap-ros2-support==0.6.0
