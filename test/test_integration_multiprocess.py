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
Multi-process closed loop: every node its own process, started from its console script.

The same scenario a user starts with ``ros2 run`` (here the console scripts in the venv),
``--ros-args --params-file`` with the shipped files, everything pushed under the namespace
``/bluerov2`` with ``-r __ns:=/bluerov2``. Checks that remapping and namespaces work, that
the processes stop cleanly on SIGINT (the controller's zero wrench is recorded), and that
the recorded bag evaluates to a sane tracking result.
"""

import json
from pathlib import Path
import signal
import subprocess
import sys

from conftest import spin_until
import numpy as np
import pytest
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from rosbags.rosbag2 import Reader
from rosgraph_msgs.msg import Clock

from uuv_smc.bag.topics import typestore
from uuv_smc.core.config import resolve_config
from uuv_smc.tools import evaluate_bag

BIN = Path(sys.executable).parent
NS = '/bluerov2'
SIM_SECONDS = 20.0


def _start(exe, *args, env, log_dir):
    log = open(log_dir / f'{exe}.log', 'w')
    return subprocess.Popen([str(BIN / exe), '--ros-args', '-r', f'__ns:={NS}', *args],
                            env=env, stdout=log, stderr=subprocess.STDOUT)


def _params(name):
    return ['--params-file', str(resolve_config(name))]


@pytest.mark.slow
def test_namespaced_multiprocess_closed_loop(ros_env, ros_context, executor, tmp_path):
    bag = tmp_path / 'bag'
    logs = tmp_path / 'logs'
    logs.mkdir()
    sim = ['-p', 'use_sim_time:=true']
    procs = {}
    try:
        procs['bag_recorder'] = _start(
            'bag_recorder', '-p', f'output:={bag}', *sim, env=ros_env, log_dir=logs)
        procs['trajectory_generator'] = _start(
            'trajectory_generator', *_params('trajectory_helix'), *sim, env=ros_env,
            log_dir=logs)
        procs['smc_controller'] = _start(
            'smc_controller', *_params('smc_bluerov2_heavy'), *sim, env=ros_env, log_dir=logs)
        # The lockstep start waits for every subscription of the recorded topics (the
        # recorder's included) so that the bag holds the run from its first step.
        waits = ['odom:2', 'cmd_wrench:1', 'smc_controller/sliding_surface:1',
                 'smc_controller/tracking_error:1', 'smc_controller/control_terms:1',
                 '/clock:3']
        procs['plant_simulator'] = _start(
            'plant_simulator', *_params('plant_bluerov2_heavy'), '-p', 'mode:=lockstep',
            '-p', f'lockstep.wait_for_subscribers:={waits}',
            env=ros_env, log_dir=logs)

        import rclpy
        node = rclpy.create_node('multiprocess_probe', context=ros_context)
        executor.add_node(node)
        clock = {'t': 0.0}

        def on_clock(msg):
            clock['t'] = msg.clock.sec + 1e-9 * msg.clock.nanosec

        node.create_subscription(Clock, '/clock', on_clock, QoSProfile(
            depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
        reached = spin_until(executor, lambda: clock['t'] >= SIM_SECONDS, timeout_sec=150.0)
        topics = dict(node.get_topic_names_and_types())
        dead = {n: p.returncode for n, p in procs.items() if p.poll() is not None}
        assert not dead, f'processes died: {dead}; logs in {logs}'
        assert reached, f'simulated clock reached only {clock["t"]:.1f} s'
    finally:
        # Stop the loop first, then the controller (its zero wrench goes into the bag),
        # then the rest; every node must exit 0 on SIGINT.
        codes = {}
        for name in ('plant_simulator', 'smc_controller', 'trajectory_generator',
                     'bag_recorder'):
            proc = procs.get(name)
            if proc is None:
                continue
            proc.send_signal(signal.SIGINT)
            try:
                codes[name] = proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                codes[name] = 'killed'
    assert all(code == 0 for code in codes.values()), (codes, logs)

    for topic, msgtype in (('odom', 'nav_msgs/msg/Odometry'),
                           ('cmd_wrench', 'geometry_msgs/msg/WrenchStamped'),
                           ('trajectory', 'trajectory_msgs/msg/MultiDOFJointTrajectory'),
                           ('smc_controller/sliding_surface', 'std_msgs/msg/Float64MultiArray')):
        assert msgtype in topics.get(f'{NS}/{topic}', []), (topic, sorted(topics))
        assert f'/{topic}' not in topics, f'/{topic} escaped the namespace'

    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        wrench_conn = [c for c in reader.connections if c.topic == f'{NS}/cmd_wrench']
        last = None
        for _, _, raw in reader.messages(connections=wrench_conn):
            last = raw
    assert counts.get(f'{NS}/odom', 0) >= 0.9 * 50 * SIM_SECONDS, counts
    # One answer per odometry message, plus the zero wrench published at shutdown.
    assert counts[f'{NS}/cmd_wrench'] >= counts[f'{NS}/odom'], counts
    final = typestore().deserialize_cdr(bytes(last), 'geometry_msgs/msg/WrenchStamped')
    forces = [final.wrench.force.x, final.wrench.force.y, final.wrench.force.z,
              final.wrench.torque.x, final.wrench.torque.y, final.wrench.torque.z]
    assert forces == [0.0] * 6, f'last recorded wrench is not the shutdown zero: {forces}'

    report = tmp_path / 'metrics.json'
    assert evaluate_bag.main([str(bag), '--json', str(report), '--no-progress']) == 0
    result = json.loads(report.read_text())[0]
    # Calm water, exact-enough start: a 20 s helix start-up is tracked to centimetres. The
    # bound is loose on purpose: this test is about wiring, the accuracy tests are elsewhere.
    assert np.isfinite(result['position_rmse_m'])
    assert result['position_rmse_m'] < 0.10, result
    assert result['attitude_rmse_deg'] < 3.0, result
