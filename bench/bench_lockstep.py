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
Real-time factor of the lockstep closed loop through DDS.

``plant_simulator`` (console script, ``mode:=lockstep``) runs in one process and the
controller in another: first a trivial echo controller (``bench/echo_node.py``: it
answers every odometry with a zero wrench carrying its stamp), then ``smc_controller``.
This process only listens to ``/clock`` and reports simulated seconds per wall second
over a measurement window, at 50 Hz and 100 Hz control. The echo run is the baseline:
its factor is what the plant and DDS allow; the ratio shows the controller's share.

Usage: ``.venv/bin/python bench/bench_lockstep.py [--seconds S] [--domain D]``.
"""

import argparse
import os
import subprocess
import sys
import time

from benchlib import bench_env
from benchlib import run_on_domain
from benchlib import stop_processes

HERE = os.path.abspath(__file__)
ECHO = os.path.join(os.path.dirname(HERE), 'echo_node.py')
BIN = os.path.dirname(sys.executable)


def measure(env, controller_cmd, rate, seconds, warmup=1.0):
    """Start plant + controller, return (simulated s, wall s) over the window."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile
    from rclpy.qos import ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    plant = subprocess.Popen(
        [os.path.join(BIN, 'plant_simulator'), '--ros-args', '-p', 'mode:=lockstep',
         '-p', f'odom_rate:={rate:.1f}', '-p', 'lockstep_timeout:=1.0',
         '--log-level', 'warn'], env=env)
    ctrl = subprocess.Popen(controller_cmd, env=env)
    context = Context()
    rclpy.init(context=context, domain_id=int(env['ROS_DOMAIN_ID']))
    node = Node('bench_clock', context=context)
    last = [None]
    node.create_subscription(
        Clock, '/clock', lambda m: last.__setitem__(0, m.clock.sec + m.clock.nanosec * 1e-9),
        QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)

    def spin_for(t):
        end = time.monotonic() + t
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)

    try:
        deadline = time.monotonic() + 30.0
        while last[0] is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        if last[0] is None:
            raise RuntimeError('the lockstep loop did not start')
        spin_for(warmup)
        sim0, wall0 = last[0], time.monotonic()
        spin_for(seconds)
        sim1, wall1 = last[0], time.monotonic()
    finally:
        stop_processes((ctrl, plant))
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
    return sim1 - sim0, wall1 - wall0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--seconds', type=float, default=5.0)
    parser.add_argument('--domain', type=int, default=None,
                        help='ROS domain id (default: a free one, reserved like the tests)')
    args, _ = parser.parse_known_args()
    return run_on_domain(run, args)


def run(args):
    """Run the benchmark on ``args.domain``."""
    env = bench_env(args.domain)
    os.environ.update(env)
    controllers = {
        'echo': [sys.executable, ECHO, '--depth', '1'],
        'smc_controller': [os.path.join(BIN, 'smc_controller'), '--ros-args',
                           '-p', 'odom_timeout:=60.0', '--log-level', 'warn'],
    }
    print(f'lockstep closed loop through DDS, {args.seconds:g} s wall window per run')
    print(f'{"rate":>6s} {"controller":>15s} {"sim s":>8s} {"wall s":>7s} {"RTF":>7s} '
          f'{"steps/s":>8s} {"vs echo":>8s}')
    for rate in (50.0, 100.0):
        base = None
        for name, cmd in controllers.items():
            sim, wall = measure(env, cmd, rate, args.seconds)
            rtf = sim / wall
            base = rtf if base is None else base
            print(f'{rate:6.0f} {name:>15s} {sim:8.2f} {wall:7.2f} {rtf:7.1f} '
                  f'{sim * rate / wall:8.0f} {rtf / base:8.2f}', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
