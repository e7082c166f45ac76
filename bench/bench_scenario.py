#!/usr/bin/env python3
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

"""
Real-time factor of the whole closed loop, in process, against the ROS-free core loop.

Runs the demo's scenario (simulator in lockstep with current and noise, smc_controller
with the [WU] nominal model, trajectory_generator helix, bag_recorder) at 50 Hz and
100 Hz control with both rclpy executors, and the same plant + controller + reference
through :func:`uuv_smc.core.simulation.closed_loop.simulate` (no ROS, no bag): the baseline, i.e.
what the mathematics costs. Prints simulated seconds per wall second and the ratios.

Usage: ``.venv/bin/python bench/bench_scenario.py [--seconds S]``.
"""

import argparse
import os
import tempfile
import time

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='uuv_smc_bench_log_'))

from benchlib import reserve_domain_id  # noqa: E402

from uuv_smc.core.control.builder import load_controller_config  # noqa: E402
from uuv_smc.core.model.vehicle_file import load_vehicle  # noqa: E402
from uuv_smc.core.simulation import closed_loop  # noqa: E402
from uuv_smc.tools.scenario import EXECUTORS  # noqa: E402
from uuv_smc.tools.scenario import run_scenario  # noqa: E402
from uuv_smc.tools.scenario import Scenario  # noqa: E402


def core_rtf(seconds, rate):
    """Return the real-time factor of the ROS-free closed loop."""
    cfg = load_controller_config('smc_bluerov2_heavy')
    start = time.perf_counter()
    closed_loop.simulate(load_vehicle('bluerov2_heavy'), load_vehicle(cfg['vehicle_config']),
                         'smc', cfg['smc'], closed_loop.AnalyticHelix(), seconds,
                         control_rate=rate, current=closed_loop.ROBUSTNESS_CURRENT,
                         noise=closed_loop.ROBUSTNESS_NOISE)
    return seconds / (time.perf_counter() - start)


def ros_rtf(seconds, rate, executor, domain):
    """Return the real-time factor of the in-process ROS closed loop."""
    scenario = Scenario(duration=seconds, plant_config='plant_bluerov2_heavy_current',
                        plant_overrides={'odom_rate': float(rate)})
    with tempfile.TemporaryDirectory() as tmp:
        result = run_scenario(scenario, os.path.join(tmp, 'bag'), domain_id=domain,
                              progress=False, executor=executor)
    return result['real_time_factor']


def main():
    """Run the benchmark and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--seconds', type=float, default=30.0, help='simulated s per run')
    args = parser.parse_args()
    print(f'closed loop, {args.seconds:.0f} simulated s per run (2 shared cores: noisy)')
    print(f'{"rate":>6} {"loop":<28} {"x real time":>12} {"vs core":>8}')
    with reserve_domain_id() as domain:
        for rate in (50, 100):
            core = core_rtf(args.seconds, rate)
            print(f'{rate:>4}Hz {"core (no ROS, baseline)":<28} {core:12.1f} {1.0:8.2f}')
            for executor in EXECUTORS:
                rtf = ros_rtf(args.seconds, rate, executor, domain)
                print(f'{rate:>4}Hz {"ROS, " + executor:<28} {rtf:12.1f} {rtf / core:8.2f}')


if __name__ == '__main__':
    main()
