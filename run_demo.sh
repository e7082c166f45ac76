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
# Set up .venv/ if needed, then run the main demo: the closed loop in the lockstep
# simulator (BlueROV2 Heavy plant with current and noise, SMC with the WU nominal model,
# helix reference), recorded to a rosbag2 and evaluated (metrics table, JSON, plots).
# Extra arguments go to uuv_smc_demo, e.g. ./run_demo.sh --compare --duration 60
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$root"
bash scripts/setup_env.sh
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export ROS_LOG_DIR="${ROS_LOG_DIR:-$root/output/ros_log}"
exec "$root/.venv/bin/uuv_smc_demo" "$@"
