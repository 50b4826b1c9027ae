#!/usr/bin/env bash
# Python packages the tests use: pymavlink (an independent MAVLink implementation that plays
# the flight controller in crates/subt-mavlink/tests). Idempotent and quiet.
set -euo pipefail
PY="${PYTHON:-python3}"
if ! "$PY" -c 'import pymavlink, sys; sys.exit(0 if pymavlink.__version__ == "2.4.50" else 1)' 2>/dev/null; then
    "$PY" -m pip install --quiet --disable-pip-version-check --root-user-action=ignore pymavlink==2.4.50 \
        || "$PY" -m pip install --quiet --disable-pip-version-check --break-system-packages pymavlink==2.4.50
fi
