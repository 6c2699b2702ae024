#!/usr/bin/env bash
# Make (or reuse) the venv the ROS 2 test peers run in.
#   tests/peers/ros2/setup.sh [VENV]     default VENV: <repo>/target/test-peers
# Prints the venv's python on stdout. Idempotent: pip is run only when the
# pinned versions are not already installed.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../../.." && pwd)"
venv="${1:-${PARACORD_TEST_PEERS_VENV:-$repo/target/test-peers}}"
req="$here/requirements.txt"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv" >&2
fi
want="$(grep -E '^[A-Za-z0-9_.-]+==' "$req" | sort)"
have="$("$venv/bin/pip" freeze 2>/dev/null | grep -iE '^(cyclonedds|rosbags)==' | sort || true)"
if [ "$(echo "$want" | tr 'A-Z' 'a-z')" != "$(echo "$have" | tr 'A-Z' 'a-z')" ]; then
    "$venv/bin/pip" install --disable-pip-version-check -q -r "$req" >&2
fi
echo "$venv/bin/python"
