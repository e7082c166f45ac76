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
Odometry-in to wrench-out latency of smc_controller through DDS, beside a bare echo node.

Two node processes run at the same time on one ROS domain (loopback only), each in its
own namespace: the ``smc_controller`` console script and a bare rclpy echo node
(``bench/echo_node.py``) that answers every odometry with a wrench carrying its stamp and
does nothing else. This process drives both with the same odometry QoS as
``plant_simulator`` (reliable, depth 1):

1. Ping-pong: one odometry at a time, wait for the answer; the wall time from publish to
   receipt is the round-trip latency (median and p99). The controller's added cost is its
   median minus the echo's median (goal: < 0.5 ms).
2. Stream: odometry at 500 Hz for a few seconds; every message must be answered
   (counted by stamp).

Usage: ``.venv/bin/python bench/bench_node_latency.py [--samples N] [--domain D]``.
"""

import argparse
import os
import subprocess
import sys
import time

from benchlib import bench_env
from benchlib import run_on_domain
from benchlib import stop_processes
import numpy as np

HERE = os.path.abspath(__file__)
ECHO = os.path.join(os.path.dirname(HERE), 'echo_node.py')
BIN = os.path.dirname(sys.executable)


class Driver:
    """Publish odometry to one namespace and time the wrench answers."""

    def __init__(self, node, namespace):
        from geometry_msgs.msg import WrenchStamped
        from nav_msgs.msg import Odometry
        from rclpy.qos import QoSProfile
        from rclpy.qos import ReliabilityPolicy

        self.node = node
        self.pub = node.create_publisher(
            Odometry, f'/{namespace}/odom',
            QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
        self.sent = {}
        self.latency = {}
        node.create_subscription(
            WrenchStamped, f'/{namespace}/cmd_wrench', self.on_wrench,
            QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
        self.msg = Odometry()
        self.msg.header.frame_id = 'odom'
        self.msg.child_frame_id = 'base_link'
        self.msg.pose.pose.orientation.w = 1.0

    def matched(self):
        return self.pub.get_subscription_count() > 0 and \
            self.node.count_publishers(self.pub.topic_name.replace('odom', 'cmd_wrench')) > 0

    def send(self, t_ns, x=0.2):
        msg = self.msg
        msg.header.stamp.sec = t_ns // 1_000_000_000
        msg.header.stamp.nanosec = t_ns % 1_000_000_000
        msg.pose.pose.position.x = x
        self.sent[t_ns] = time.perf_counter()
        self.pub.publish(msg)

    def on_wrench(self, msg):
        now = time.perf_counter()
        key = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if key in self.sent and key not in self.latency:
            self.latency[key] = now - self.sent[key]


def _spin_until(executor, cond, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not cond():
        executor.spin_once(timeout_sec=0.001)
    return cond()


def start_nodes(env):
    """Start the echo node in ``/echo`` and smc_controller in ``/ctrl``; return the Popens."""
    return {
        'echo': subprocess.Popen([sys.executable, ECHO, '--depth', '10', '--ros-args',
                                  '-r', '__ns:=/echo'], env=env),
        'smc_controller': subprocess.Popen(
            [os.path.join(BIN, 'smc_controller'), '--ros-args', '-r', '__ns:=/ctrl',
             '-p', 'odom_timeout:=60.0', '--log-level', 'warn'], env=env),
    }


def connect(executor, node):
    """Return a :class:`Driver` per node of :func:`start_nodes` once matched, else None."""
    drivers = {'echo': Driver(node, 'echo'), 'smc_controller': Driver(node, 'ctrl')}
    if not _spin_until(executor, lambda: all(d.matched() for d in drivers.values()), 30.0):
        print('nodes did not connect', file=sys.stderr)
        return None
    _spin_until(executor, lambda: False, 0.5)  # let the first samples settle
    return drivers


def ping_pong(executor, driver, samples, t0_ns):
    for i in range(samples):
        t_ns = t0_ns + i * 2_000_000
        driver.send(t_ns, x=0.0 if i == 0 else 0.2)
        if not _spin_until(executor, lambda: t_ns in driver.latency, 2.0):
            print(f'  no answer to stamp {t_ns}', file=sys.stderr)
    lat = np.array([driver.latency[k] for k in sorted(driver.latency)
                    if k >= t0_ns]) * 1e3
    return lat[min(20, len(lat) // 10):]  # drop the warm-up


def stream(executor, driver, rate, seconds, t0_ns):
    period = 1.0 / rate
    n = int(rate * seconds)
    start = time.perf_counter()
    stamps = []
    for i in range(n):
        due = start + i * period
        while True:
            left = due - time.perf_counter()
            if left <= 0:
                break
            executor.spin_once(timeout_sec=min(left, 0.001))
        t_ns = t0_ns + i * int(period * 1e9)
        stamps.append(t_ns)
        driver.send(t_ns)
    sent_wall = time.perf_counter() - start
    _spin_until(executor, lambda: all(s in driver.latency for s in stamps), 2.0)
    answered = sum(1 for s in stamps if s in driver.latency)
    lat = np.array([driver.latency[s] for s in stamps if s in driver.latency]) * 1e3
    return n, answered, n / sent_wall, lat


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--samples', type=int, default=2000)
    parser.add_argument('--rate', type=float, default=500.0)
    parser.add_argument('--seconds', type=float, default=4.0)
    parser.add_argument('--domain', type=int, default=None,
                        help='ROS domain id (default: a free one, reserved like the tests)')
    args, _ = parser.parse_known_args()
    return run_on_domain(run, args)


def run(args):
    """Run the benchmark on ``args.domain``."""
    env = bench_env(args.domain)
    os.environ.update(env)
    procs = start_nodes(env)
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    rclpy.init()
    node = Node('bench_driver')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        drivers = connect(executor, node)
        if drivers is None:
            return 1
        print(f'odom -> cmd_wrench round trip through DDS, {args.samples} ping-pong '
              f'samples each (ms)')
        results = {}
        for rnd in range(2):  # interleave to share any machine-load drift fairly
            for k, (name, driver) in enumerate(drivers.items()):
                t0 = (10 + rnd * 2 + k) * 100_000_000_000
                lat = ping_pong(executor, driver, args.samples // 2, t0)
                results.setdefault(name, []).append(lat)
        med = {}
        for name, chunks in results.items():
            lat = np.concatenate(chunks)
            med[name] = np.median(lat)
            print(f'  {name:15s} median {np.median(lat):.3f}  p99 '
                  f'{np.percentile(lat, 99):.3f}  max {lat.max():.3f}  (n = {lat.size})')
        print(f'  controller adds {med["smc_controller"] - med["echo"]:.3f} ms median over '
              f'the bare echo (goal < 0.5 ms); ratio '
              f'{med["smc_controller"] / med["echo"]:.2f}x')
        print(f'stream: {args.rate:g} Hz odometry for {args.seconds:g} s')
        for k, (name, driver) in enumerate(drivers.items()):
            t0 = (30 + k) * 100_000_000_000
            n, answered, achieved, lat = stream(executor, driver, args.rate, args.seconds,
                                                t0)
            print(f'  {name:15s} sent {n} at {achieved:.0f} Hz, answered {answered} '
                  f'(missed {n - answered}); latency median {np.median(lat):.3f} ms, '
                  f'p99 {np.percentile(lat, 99):.3f} ms')
    finally:
        stop_processes(procs.values())
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
