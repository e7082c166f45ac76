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
# Set up .venv/ if needed, then run the whole test suite (unit, integration, lint).
# Extra arguments go to pytest, e.g. ./run_tests.sh -k controller -x
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$root"
bash scripts/setup_env.sh
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_LOG_DIR="${ROS_LOG_DIR:-$(mktemp -d -t uuv_smc_roslog.XXXXXX)}"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-77}"
# Two pytest workers (pytest-xdist): every test has its own ROS domain and temp folder.
# UUV_SMC_TEST_WORKERS=0 runs the suite in one process.
exec "$root/.venv/bin/python" -m pytest -p no:cacheprovider -n "${UUV_SMC_TEST_WORKERS:-2}" "$@"
