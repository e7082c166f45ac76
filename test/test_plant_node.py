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
In-process tests of the plant_simulator node (no launch files).

Each test runs the node and small helper nodes on one executor, in the test's own
Context and ROS domain (see ``conftest.py``).
"""

import math
from pathlib import Path
import subprocess
import sys

from conftest import spin_until
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg

from uuv_smc.core.config import resolve_config
from uuv_smc.core.errors import VehicleConfigError
from uuv_smc.nodes.plant_simulator import PlantSimulator
import yaml

VENV_BIN = Path(sys.executable).parent
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def odom_row(msg):
    """Return stamp (ns), position, quaternion (x, y, z, w) and twist of an Odometry."""
    p = msg.pose.pose.position
    o = msg.pose.pose.orientation
    tl = msg.twist.twist.linear
    ta = msg.twist.twist.angular
    stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
    return [stamp, p.x, p.y, p.z, o.x, o.y, o.z, o.w, tl.x, tl.y, tl.z, ta.x, ta.y, ta.z]


class EchoPD(Node):
    """
    A trivial controller: answers every odometry with a PD wrench stamped like it.

    The law is a fixed function of the message, so two runs get identical wrenches
    exactly when they get identical odometry.
    """

    def __init__(self, context, target=(0.0, 0.0, -2.0)):
        super().__init__('echo_pd', context=context)
        self.target = np.asarray(target)
        self.rows = []
        self.pub = self.create_publisher(WrenchStamped, 'cmd_wrench', RELIABLE)
        self.create_subscription(Odometry, 'odom', self.on_odom, RELIABLE)

    def on_odom(self, msg):
        self.rows.append(odom_row(msg))
        p = np.array(self.rows[-1][1:4])
        v = np.array(self.rows[-1][8:11])
        out = WrenchStamped()
        out.header.stamp = msg.header.stamp
        out.header.frame_id = msg.child_frame_id
        force = 20.0 * (self.target - p) - 15.0 * v  # yaw stays ~0: world ~ body axes
        out.wrench.force.x, out.wrench.force.y, out.wrench.force.z = (float(f) for f in force)
        self.pub.publish(out)


def lockstep_params(seed=7, rate=50.0):
    return [
        Parameter('mode', value='lockstep'),
        Parameter('odom_rate', value=rate),
        Parameter('seed', value=seed),
        Parameter('initial.position', value=[1.0, 0.5, -1.0]),
        Parameter('current.mean', value=[0.2, 0.0, 0.0]),
        Parameter('current.sigma', value=[0.05, 0.05, 0.02]),
        Parameter('current.time_constant', value=5.0),
        Parameter('noise.position_sigma', value=0.01),
        Parameter('noise.orientation_sigma', value=0.002),
        Parameter('noise.linear_velocity_sigma', value=0.01),
        Parameter('noise.angular_velocity_sigma', value=0.005),
    ]


def run_lockstep(ros_context, executor, seed, steps=150):
    # A wall timeout per step far beyond what a loaded machine needs: timeouts stay 0.
    plant = PlantSimulator(context=ros_context, parameter_overrides=lockstep_params(seed) + [
        Parameter('publish_ground_truth', value=True), Parameter('lockstep_timeout', value=10.0)])
    echo = EchoPD(ros_context)
    clocks = []
    truth = []
    clock_node = Node('clock_listener', context=ros_context)
    clock_node.create_subscription(ClockMsg, '/clock', clocks.append, RELIABLE)
    clock_node.create_subscription(Odometry, 'plant_simulator/ground_truth',
                                   lambda m: truth.append(odom_row(m)), RELIABLE)
    nodes = (plant, echo, clock_node)
    for node in nodes:
        executor.add_node(node)
    try:
        assert spin_until(executor, lambda: len(echo.rows) >= steps
                          and len(truth) >= steps, 60.0)
        timeouts = plant.timeouts
    finally:
        for node in nodes:
            executor.remove_node(node)
            node.destroy_node()
    return np.array(echo.rows[:steps]), timeouts, clocks, np.array(truth[:steps])


def test_lockstep_is_bit_for_bit_reproducible(ros_context, executor):
    rows_a, timeouts_a, clocks, truth = run_lockstep(ros_context, executor, seed=7)
    rows_b, timeouts_b, _, _ = run_lockstep(ros_context, executor, seed=7)
    rows_c, _, _, _ = run_lockstep(ros_context, executor, seed=8)
    assert timeouts_a == 0 and timeouts_b == 0
    # Stamps advance by exactly one period, starting at t = 0, and /clock follows.
    np.testing.assert_array_equal(np.diff(rows_a[:, 0]), 20_000_000)
    assert rows_a[0, 0] == 0
    clock_ns = [c.clock.sec * 1_000_000_000 + c.clock.nanosec for c in clocks]
    n = min(len(clock_ns), len(rows_a))
    assert n >= len(rows_a) - 5
    np.testing.assert_array_equal(clock_ns[:n], rows_a[:n, 0])
    # The vehicle really moves (PD pulls it from (1, 0.5, -1) towards (0, 0, -2)).
    assert np.linalg.norm(rows_a[-1, 1:4] - rows_a[0, 1:4]) > 0.1
    np.testing.assert_array_equal(rows_a, rows_b)  # bit for bit, noise and current on
    assert not np.array_equal(rows_a[1:], rows_c[1:])  # the seed matters
    # Ground truth: same stamps, and the odometry differs from it by the noise only
    # (position sigma 0.01 m: every error below 6 sigma, and not all zero).
    np.testing.assert_array_equal(truth[:, 0], rows_a[:, 0])
    pos_err = rows_a[:, 1:4] - truth[:, 1:4]
    assert np.max(np.abs(pos_err)) < 0.06 and np.std(pos_err) > 0.005


def test_lockstep_timeout_continues_with_the_last_wrench(ros_context, executor):
    plant = PlantSimulator(context=ros_context, parameter_overrides=[
        Parameter('mode', value='lockstep'), Parameter('lockstep_timeout', value=0.1)])
    silent = Node('silent_controller', context=ros_context)
    pub = silent.create_publisher(WrenchStamped, 'cmd_wrench', RELIABLE)
    got = []
    silent.create_subscription(Odometry, 'odom', got.append, RELIABLE)
    executor.add_node(plant)
    executor.add_node(silent)
    assert spin_until(executor, lambda: len(got) >= 1, 10.0)
    # Answers with a wrong stamp do not count: the plant waits for the timeout.
    wrong = _wrench(got[-1].header.stamp, 'base_link', (5.0, 0.0, 0.0))
    wrong.header.stamp.nanosec += 1
    pub.publish(wrong)
    assert spin_until(executor, lambda: plant.timeouts >= 3, 5.0)
    assert plant.sim_time == pytest.approx(plant.timeouts * 0.02, abs=1e-12)
    np.testing.assert_array_equal(plant.applied_wrench, 0.0)


def test_lockstep_start_waits_for_listed_subscribers(ros_context, executor):
    # odom:2 = the controller and a recorder: no step before the recorder subscribes, so
    # the recorder gets the run from t = 0 (complete by construction, not by luck).
    plant = PlantSimulator(context=ros_context, parameter_overrides=lockstep_params() + [
        Parameter('lockstep.wait_for_subscribers', value=['odom:2'])])
    echo = EchoPD(ros_context)
    executor.add_node(plant)
    executor.add_node(echo)
    assert spin_until(executor, lambda: echo.pub.get_subscription_count() > 0, 10.0)
    # Three times the start-up settle time of the plant: it would have started by now.
    assert not spin_until(executor, lambda: len(echo.rows) > 0, 1.0)
    recorded = []
    recorder = Node('recorder', context=ros_context)
    recorder.create_subscription(Odometry, 'odom', recorded.append, RELIABLE)
    executor.add_node(recorder)
    assert spin_until(executor, lambda: len(recorded) >= 20, 10.0)
    stamps = [odom_row(m)[0] for m in recorded[:20]]
    assert stamps == [20_000_000 * i for i in range(20)]


@pytest.mark.parametrize('entry', ['odom:0', 'odom:x', ':2', ''])
def test_invalid_subscriber_wait_fails_at_start(ros_context, entry):
    with pytest.raises(ValueError, match='lockstep.wait_for_subscribers'):
        PlantSimulator(context=ros_context, parameter_overrides=[
            Parameter('lockstep.wait_for_subscribers', value=['odom:1', entry])])


def test_realtime_odometry_rate(ros_context, executor):
    # Realtime mode publishes one odometry per period of the node clock. The node clock is
    # driven here by a simulated /clock in 10 ms steps, each waited for, so the check runs
    # in lockstep with the node: a busy CPU slows it down but cannot change the count.
    rate = 50.0
    plant = PlantSimulator(context=ros_context, parameter_overrides=[
        Parameter('odom_rate', value=rate), Parameter('use_sim_time', value=True)])
    msgs = []
    helper = Node('counter', context=ros_context)
    sub = helper.create_subscription(Odometry, 'odom', msgs.append, RELIABLE)
    clock_pub = helper.create_publisher(ClockMsg, '/clock', RELIABLE)
    executor.add_node(plant)
    executor.add_node(helper)
    assert spin_until(executor, lambda: sub.get_publisher_count() > 0
                      and clock_pub.get_subscription_count() > 0, 10.0)
    step_ns, period_ns = 10_000_000, 20_000_000
    n_steps = 200   # 2 s of node-clock time: 100 periods
    for k in range(1, n_steps + 1):
        clock = ClockMsg()
        clock.clock.sec, clock.clock.nanosec = divmod(k * step_ns, 1_000_000_000)
        clock_pub.publish(clock)
        assert spin_until(executor, lambda: plant.get_clock().now().nanoseconds == k * step_ns
                          and len(msgs) == k * step_ns // period_ns, 10.0), (k, len(msgs))
    stamps = [odom_row(m)[0] for m in msgs]
    assert stamps == [period_ns * (i + 1) for i in range(n_steps // 2)]
    assert plant.plant.t == pytest.approx((stamps[-1] - stamps[0]) * 1e-9, abs=1e-12)
    assert all(m.header.frame_id == 'odom' and m.child_frame_id == 'base_link'
               for m in msgs)


def _wrench(stamp, frame, force):
    msg = WrenchStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame
    msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = force
    return msg


@pytest.fixture
def realtime_plant(ros_context, executor):
    plant = PlantSimulator(context=ros_context, parameter_overrides=[
        Parameter('odom_rate', value=100.0), Parameter('ideal_actuators', value=True)])
    sender = Node('sender', context=ros_context)
    pub = sender.create_publisher(WrenchStamped, 'cmd_wrench', RELIABLE)
    msgs = []
    sender.create_subscription(Odometry, 'odom', msgs.append, RELIABLE)
    executor.add_node(plant)
    executor.add_node(sender)
    assert spin_until(executor, lambda: pub.get_subscription_count() > 0 and msgs, 10.0)
    return plant, sender, pub, msgs


def test_non_finite_wrench_is_ignored(executor, realtime_plant):
    plant, sender, pub, msgs = realtime_plant
    stamp = sender.get_clock().now().to_msg()
    pub.publish(_wrench(stamp, 'base_link', (10.0, 0.0, 0.0)))
    assert spin_until(executor, lambda: plant.applied_wrench[0] != 0.0, 5.0)
    valid = plant.applied_wrench.copy()
    for bad in ((math.nan, 0.0, 0.0), (0.0, math.inf, 0.0), (0.0, 0.0, -math.inf)):
        pub.publish(_wrench(stamp, 'base_link', bad))
    assert spin_until(executor, lambda: plant.rejected_count == 3, 5.0)
    np.testing.assert_array_equal(plant.applied_wrench, valid)  # the last valid holds
    n = len(msgs)
    assert spin_until(executor, lambda: len(msgs) > n + 20, 5.0)
    rows = np.array([odom_row(m) for m in msgs], dtype=float)
    assert np.all(np.isfinite(rows))
    # 10 N forward (FLU x) moves the vehicle forward: velocity along x grows.
    assert rows[-1, 8] > 0.0


def test_wrong_frame_wrench_is_rejected(executor, realtime_plant):
    plant, sender, pub, msgs = realtime_plant
    stamp = sender.get_clock().now().to_msg()
    pub.publish(_wrench(stamp, 'base_link_frd', (30.0, 0.0, 0.0)))
    pub.publish(_wrench(stamp, '', (30.0, 0.0, 0.0)))
    assert spin_until(executor, lambda: plant.rejected_count == 2, 5.0)
    np.testing.assert_array_equal(plant.applied_wrench, 0.0)
    n = len(msgs)
    assert spin_until(executor, lambda: len(msgs) > n + 10, 5.0)
    assert abs(msgs[-1].twist.twist.linear.x) < 1e-3


@pytest.fixture
def bad_vehicle_file(tmp_path):
    data = yaml.safe_load(resolve_config('bluerov2_heavy').read_text())
    data['mass'] = -13.5
    path = tmp_path / 'bad_vehicle.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


def test_invalid_vehicle_file_fails_at_start_naming_the_field(
        ros_context, bad_vehicle_file):
    with pytest.raises(VehicleConfigError, match='mass'):
        PlantSimulator(context=ros_context, parameter_overrides=[
            Parameter('vehicle_config', value=str(bad_vehicle_file))])


def test_invalid_vehicle_file_console_script_exits_nonzero(ros_env, bad_vehicle_file):
    exe = VENV_BIN / 'plant_simulator'
    assert exe.is_file(), exe
    proc = subprocess.run(
        [str(exe), '--ros-args', '-p', f'vehicle_config:={bad_vehicle_file}'],
        env=ros_env, capture_output=True, text=True, timeout=30)
    assert proc.returncode != 0
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert 'mass' in lines[0]


def test_invalid_parameter_fails_at_start(ros_context):
    with pytest.raises(ValueError, match='mode'):
        PlantSimulator(context=ros_context, parameter_overrides=[
            Parameter('mode', value='fast')])
    with pytest.raises(ValueError, match='initial.position'):
        PlantSimulator(context=ros_context, parameter_overrides=[
            Parameter('initial.position', value=[1.0, 2.0])])
