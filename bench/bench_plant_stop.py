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
Plant stopped under simulated time: how long until the controller sends a zero wrench.

``plant_simulator`` in lockstep (it owns ``/clock``) and ``smc_controller`` with
``use_sim_time`` run as processes; this process watches ``cmd_wrench``. After
``--run`` seconds the plant is SIGKILLed: ``/clock`` stops with it, so the controller's
node clock stands still and only its steady-clock watchdog can notice. Printed per run:
the wall time from the kill to the first zero wrench (goal: ``odom_timeout`` plus one
watchdog period, ``min(1 / zero_wrench_rate, odom_timeout / 2)``), and the zero
wrenches' stamp (the last odometry answered). Fast DDS over UDPv4 only, so the killed
plant leaves no shared-memory files.

Usage: ``.venv/bin/python bench/bench_plant_stop.py [--runs 3] [--odom-timeout 0.5]``.
"""

import argparse
import os
import signal
import subprocess
import sys
import time

from bench_node_latency import _spin_until
from benchlib import bench_env
from benchlib import run_on_domain
from benchlib import stop_processes
import numpy as np

BIN = os.path.dirname(sys.executable)


def main():
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--runs', type=int, default=3)
    parser.add_argument('--run', type=float, default=3.0, help='seconds before the kill')
    parser.add_argument('--odom-timeout', type=float, default=0.5)
    parser.add_argument('--domain', type=int, default=None)
    args, _ = parser.parse_known_args()
    return run_on_domain(run, args)


def run(args):
    """Run the benchmark on ``args.domain``."""
    env = bench_env(args.domain)
    env['FASTDDS_BUILTIN_TRANSPORTS'] = 'UDPv4'
    os.environ.update(env)
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from rclpy.node import Node
    from rclpy.qos import QoSProfile
    from rclpy.qos import ReliabilityPolicy

    from uuv_smc.nodes.common import make_executor
    from uuv_smc.nodes.common import use_default_dds_profile

    use_default_dds_profile()
    rclpy.init()
    node = Node('bench_plant_stop_probe')
    executor = make_executor('single_threaded')
    executor.add_node(node)
    wrenches = []

    def on_wrench(msg):
        w = msg.wrench
        zero = not any((w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z))
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        wrenches.append((time.monotonic(), zero, stamp))

    node.create_subscription(WrenchStamped, 'cmd_wrench', on_wrench,
                             QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    delays = []
    try:
        for k in range(args.runs):
            wrenches.clear()
            ctrl = subprocess.Popen(
                [os.path.join(BIN, 'smc_controller'), '--ros-args', '-p', 'use_sim_time:=true',
                 '-p', 'odom_reliability:=reliable', '-p',
                 f'odom_timeout:={args.odom_timeout}', '--log-level', 'warn'], env=env)
            plant = subprocess.Popen(
                [os.path.join(BIN, 'plant_simulator'), '--ros-args', '-p', 'mode:=lockstep',
                 '--log-level', 'warn'], env=env)
            try:
                if not _spin_until(executor, lambda: sum(1 for w in wrenches if not w[1]) > 50,
                                   60.0):
                    print('the closed loop did not start', file=sys.stderr)
                    return 1
                _spin_until(executor, lambda: False, args.run)
                plant.send_signal(signal.SIGKILL)
                plant.wait()
                t_kill = time.monotonic()
                last = max(w[2] for w in wrenches if not w[1])
                _spin_until(executor, lambda: any(w[1] and w[0] > t_kill for w in wrenches),
                            10.0 + 2 * args.odom_timeout)
                zeros = [w for w in wrenches if w[1] and w[0] > t_kill]
                if not zeros:
                    print(f'run {k + 1}: no zero wrench within the deadline')
                    continue
                delays.append(zeros[0][0] - t_kill)
                print(f'run {k + 1}: first zero wrench {delays[-1]:.3f} s after the kill, '
                      f'stamped {zeros[0][2]:.3f} s (last non-zero answer seen {last:.3f} s)')
            finally:
                stop_processes([ctrl])
                if plant.poll() is None:
                    plant.kill()
                    plant.wait()
        period = min(0.1, args.odom_timeout / 2.0)
        if delays:
            print(f'plant killed under sim time: zero wrench after median '
                  f'{np.median(delays):.3f} s, max {max(delays):.3f} s (goal <= odom_timeout '
                  f'{args.odom_timeout:g} s + period {period:g} s = '
                  f'{args.odom_timeout + period:g} s); load average {os.getloadavg()[0]:.1f}')
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
