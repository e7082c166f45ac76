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
Resident memory of each node after a long lockstep run (10 minutes simulated by default).

``plant_simulator`` (lockstep, the demo's sea), ``smc_controller`` and
``trajectory_generator`` (helix) run as separate processes from the console scripts;
this process follows ``/clock`` and reads each process's resident set size
(``VmRSS`` in ``/proc/PID/status``) once 10 s are simulated (the baseline) and again at
the end: the growth is what a long mission would add.

Usage: ``.venv/bin/python bench/bench_memory.py [--sim-seconds S] [--domain D]``.
"""

import argparse
import os
import subprocess
import sys
import time

from benchlib import bench_env
from benchlib import run_on_domain
from benchlib import stop_processes

BIN = os.path.dirname(sys.executable)
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def rss_mib(pid):
    """Return the resident set size of process ``pid`` (MiB)."""
    with open(f'/proc/{pid}/status', encoding='ascii') as stream:
        for line in stream:
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024.0
    return float('nan')


def run(args):
    """Run the nodes on ``args.domain`` and print their memory."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile
    from rclpy.qos import ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    env = bench_env(args.domain)
    cfg = os.path.join(ROOT, 'config')
    nodes = {
        'plant_simulator': [os.path.join(BIN, 'plant_simulator'), '--ros-args', '--params-file',
                            os.path.join(cfg, 'plant_bluerov2_heavy_current.yaml'),
                            '-p', 'mode:=lockstep', '--log-level', 'warn'],
        'smc_controller': [os.path.join(BIN, 'smc_controller'), '--ros-args',
                           '--params-file', os.path.join(cfg, 'smc_bluerov2_heavy.yaml'),
                           '-p', 'use_sim_time:=true', '-p', 'odom_timeout:=60.0',
                           '--log-level', 'warn'],
        'trajectory_generator': [os.path.join(BIN, 'trajectory_generator'), '--ros-args',
                                 '--params-file', os.path.join(cfg, 'trajectory_helix.yaml'),
                                 '-p', 'use_sim_time:=true', '--log-level', 'warn'],
    }
    procs = {name: subprocess.Popen(cmd, env=env) for name, cmd in nodes.items()}
    context = Context()
    rclpy.init(context=context, domain_id=int(env['ROS_DOMAIN_ID']))
    node = Node('bench_memory_clock', context=context)
    last = [0.0]
    node.create_subscription(
        Clock, '/clock', lambda m: last.__setitem__(0, m.clock.sec + m.clock.nanosec * 1e-9),
        QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    start = {}
    try:
        t0 = time.monotonic()
        deadline = t0 + args.timeout
        while time.monotonic() < deadline and last[0] < args.sim_seconds:
            executor.spin_once(timeout_sec=0.1)
            if not start and last[0] >= 10.0:
                start = {name: rss_mib(p.pid) for name, p in procs.items()}
            if any(p.poll() is not None for p in procs.values()):
                raise RuntimeError('a node exited early')
        wall = time.monotonic() - t0
        end = {name: rss_mib(p.pid) for name, p in procs.items()}
    finally:
        stop_processes(procs.values())
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
    print(f'lockstep helix, 50 Hz: {last[0]:.0f} s simulated in {wall:.0f} s wall '
          f'({last[0] / wall:.1f}x real time)')
    print(f'{"node":<22} {"RSS at 10 s (MiB)":>18} {"RSS at end (MiB)":>17} {"growth":>7}')
    for name in nodes:
        a, b = start.get(name, float('nan')), end[name]
        print(f'{name:<22} {a:18.1f} {b:17.1f} {b / a:7.3f}')
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--sim-seconds', type=float, default=600.0)
    parser.add_argument('--timeout', type=float, default=900.0, help='wall s at most')
    parser.add_argument('--domain', type=int, default=None,
                        help='ROS domain id (default: a free one, reserved like the tests)')
    args = parser.parse_args()
    return run_on_domain(run, args)


if __name__ == '__main__':
    sys.exit(main())
