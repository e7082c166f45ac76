#!/usr/bin/env bash
# Copyright 2026 The uuv_smc Authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.
#
# Create (or refresh) .venv/ in the repository root: the ROS 2 Jazzy PyPI wheels, the test
# tools, and uuv_smc installed editable so its console scripts land in .venv/bin/.
# Idempotent: re-running it only reinstalls when a requirements file or setup.py changed.
# On a machine with a system ROS 2 Jazzy, set UUV_SMC_SYSTEM_ROS=1 after sourcing
# /opt/ros/jazzy/setup.bash: the venv then sees the system rclpy and skips the wheels.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
python="${PYTHON:-python3}"
venv="$root/.venv"
if [ ! -x "$venv/bin/python" ]; then
  echo "[setup] creating $venv" >&2
  if [ "${UUV_SMC_SYSTEM_ROS:-0}" = 1 ]; then
    "$python" -m venv --system-site-packages "$venv"
  else
    "$python" -m venv "$venv"
  fi
fi
stamp="$venv/.uuv_smc_stamp"
want="$(cat requirements-ros.txt requirements-dev.txt setup.py package.xml | sha256sum | cut -c1-16)"
if [ "$(cat "$stamp" 2>/dev/null || true)" != "$want" ]; then
  echo "[setup] installing dependencies into $venv (first run: about a minute)" >&2
  reqs=(-r requirements-dev.txt)
  [ "${UUV_SMC_SYSTEM_ROS:-0}" = 1 ] || reqs+=(-r requirements-ros.txt)
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "${reqs[@]}" 2>&1 \
    | grep -v 'is ignored: it is neither a file nor a directory' >&2 || true
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps -e . 2>&1 \
    | grep -v 'is ignored: it is neither a file nor a directory' >&2 || true
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -e . 2>&1 \
    | grep -v 'is ignored: it is neither a file nor a directory' >&2 || true
  "$venv/bin/python" -c 'import rclpy, rosbags, numpy, uuv_smc' \
    || { echo '[setup] the environment is incomplete: see the pip output above' >&2; exit 1; }
  echo "$want" > "$stamp"
fi
