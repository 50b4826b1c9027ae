#!/usr/bin/env bash
# Creates the Python venv with CasADi (IPOPT inside its wheel) that tools/ocp_planes_ipopt.py
# needs, under target/casadi-venv/ (never committed, never needed by CI). Idempotent.
#   tools/setup_casadi.sh            # then: target/casadi-venv/bin/python tools/ocp_planes_ipopt.py
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${CASADI_VENV:-$ROOT/target/casadi-venv}"
PY="${PYTHON:-python3}"
if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install --quiet --upgrade pip
"$VENV/bin/python" -m pip install --quiet "casadi==3.8.2"
"$VENV/bin/python" -c "import casadi; print('casadi', casadi.__version__, 'in', '$VENV')"
