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
In-process tests of the smc_controller node (no launch files).

Each test runs the node and a probe node (odometry publisher, wrench subscriber) on one
executor, in the test's own Context and ROS domain (see ``conftest.py``).
"""

import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from conftest import matched
from conftest import spin_until
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool
from trajectory_msgs.msg import MultiDOFJointTrajectory

from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.nodes.common import FrameConfig
from uuv_smc.nodes.common import LATCHED_QOS
from uuv_smc.nodes.conversions import make_trajectory_msg
from uuv_smc.nodes.plant_simulator import PlantSimulator
from uuv_smc.nodes.smc_controller import SmcController

VENV_BIN = Path(sys.executable).parent
RELIABLE = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)


class Probe(Node):
    """Publish odometry like a vehicle and record every wrench the controller sends."""

    def __init__(self, context, world='odom', body='base_link'):
        super().__init__('probe', context=context)
        self.world = world
        self.body = body
        self.odom_pub = self.create_publisher(Odometry, 'odom', RELIABLE)
        self.wrenches = []
        self.create_subscription(WrenchStamped, 'cmd_wrench', self.wrenches.append, RELIABLE)

    def odom(self, t_ns, p=(0.0, 0.0, 0.0), q_xyzw=(0.0, 0.0, 0.0, 1.0), twist=(0.0,) * 6,
             world=None, body=None):
        msg = Odometry()
        msg.header.stamp.sec = int(t_ns // 1_000_000_000)
        msg.header.stamp.nanosec = int(t_ns % 1_000_000_000)
        msg.header.frame_id = self.world if world is None else world
        msg.child_frame_id = self.body if body is None else body
        pose = msg.pose.pose
        pose.position.x, pose.position.y, pose.position.z = (float(v) for v in p)
        o = pose.orientation
        o.x, o.y, o.z, o.w = (float(v) for v in q_xyzw)
        tw = msg.twist.twist
        tw.linear.x, tw.linear.y, tw.linear.z = (float(v) for v in twist[:3])
        tw.angular.x, tw.angular.y, tw.angular.z = (float(v) for v in twist[3:])
        self.odom_pub.publish(msg)
        return msg


def wrench_array(msg):
    f = msg.wrench.force
    m = msg.wrench.torque
    return np.array([f.x, f.y, f.z, m.x, m.y, m.z])


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def make_pair(ros_context, executor, **overrides):
    params = {'odom_timeout': 30.0}
    params.update(overrides)
    node = SmcController(context=ros_context, parameter_overrides=[
        Parameter(k, value=v) for k, v in params.items()])
    probe = Probe(ros_context)
    executor.add_node(node)
    executor.add_node(probe)
    # Discovery both ways: the probe's and the controller's endpoints are all matched.
    assert spin_until(executor, lambda: all(
        matched(n, topic) for n in (node, probe) for topic in ('odom', 'cmd_wrench')), 10.0)
    return node, probe


def send_and_wait(executor, probe, n_expected, timeout=5.0):
    return spin_until(executor, lambda: len(probe.wrenches) >= n_expected, timeout)


def wait_for_stamp(executor, probe, t_ns, timeout=5.0):
    return spin_until(executor, lambda: any(stamp_ns(w) == t_ns for w in probe.wrenches),
                      timeout)


def test_one_wrench_per_odometry_with_matching_stamp(ros_context, executor):
    node, probe = make_pair(ros_context, executor)
    stamps = [1_000_000_000 + i * 20_000_000 for i in range(30)]
    for i, t_ns in enumerate(stamps):
        # The vehicle sits 0.5 m away from the first (held) pose after the first message.
        probe.odom(t_ns, p=(0.0 if i == 0 else 0.5, 0.0, 0.0))
        assert send_and_wait(executor, probe, i + 1)
    # Nothing extra arrives: answers come in order, so once the answer to one more
    # odometry message is in, every earlier answer is too.
    stamps.append(stamps[-1] + 20_000_000)
    probe.odom(stamps[-1], p=(0.5, 0.0, 0.0))
    assert wait_for_stamp(executor, probe, stamps[-1])
    assert [stamp_ns(w) for w in probe.wrenches] == stamps
    assert node.answered == len(stamps)
    taus = np.array([wrench_array(w) for w in probe.wrenches])
    assert np.all(np.isfinite(taus))
    # Station keeping at the first pose: displaced +0.5 m along ENU x, the controller
    # pushes back along -x (FLU surge with zero yaw).
    assert np.all(taus[1:, 0] < 0.0)
    assert all(w.header.frame_id == 'base_link' for w in probe.wrenches)


def test_malformed_odometry_is_dropped_and_counted(ros_context, executor):
    node, probe = make_pair(ros_context, executor)
    t0 = 5_000_000_000
    dt = 20_000_000
    good = []
    cases = [
        ('good', {}),
        ('non_finite', {'p': (math.nan, 0.0, 0.0)}),
        ('good', {}),
        ('non_finite', {'twist': (0.0, math.inf, 0.0, 0.0, 0.0, 0.0)}),
        ('zero_quaternion', {'q_xyzw': (0.0, 0.0, 0.0, 0.0)}),
        ('wrong_frame', {'world': 'map'}),
        ('wrong_frame', {'body': 'other_body'}),
        ('good', {}),
        ('stale', {'back': 2}),      # older than the last accepted stamp
        ('stale', {'back': 0}),      # equal to the last accepted stamp
        ('good', {}),
    ]
    t_ns = t0
    last_good = None
    for kind, kw in cases:
        back = kw.pop('back', None)
        if back is None:
            t_ns += dt
            stamp = t_ns
        else:
            stamp = last_good - back * dt
        probe.odom(stamp, **kw)
        if kind == 'good':
            good.append(stamp)
            last_good = stamp
            assert send_and_wait(executor, probe, len(good))
        else:
            n_dropped = sum(node.dropped.values()) + 1
            assert spin_until(executor, lambda: sum(node.dropped.values()) == n_dropped, 5.0)
    # The last case is good and answered: messages are taken in order, so every earlier
    # one has been handled (answered or dropped) by now.
    assert [stamp_ns(w) for w in probe.wrenches] == good
    assert np.all(np.isfinite([wrench_array(w) for w in probe.wrenches]))
    expected = {reason: sum(1 for kind, _ in cases if kind == reason)
                for reason in ('non_finite', 'zero_quaternion', 'wrong_frame', 'stale')}
    assert {k: node.dropped[k] for k in expected} == expected


def test_odometry_timeout_publishes_zero_wrench_until_odometry_returns(
        ros_context, executor):
    node, probe = make_pair(ros_context, executor, odom_timeout=0.2, zero_wrench_rate=20.0)
    # (Zero wrenches may already flow: no odometry since the start, beyond the timeout.)
    probe.odom(1_000_000_000)
    assert wait_for_stamp(executor, probe, 1_000_000_000)
    probe.odom(1_020_000_000, p=(1.0, 0.0, 0.0))
    assert wait_for_stamp(executor, probe, 1_020_000_000)
    assert np.linalg.norm(wrench_array(probe.wrenches[-1])) > 0.0
    n_before = len(probe.wrenches)
    # Odometry stops: after the timeout the node publishes zero wrenches at ~20 Hz.
    assert spin_until(executor, lambda: len(probe.wrenches) >= n_before + 5, 3.0)
    assert node.timed_out
    zeros = np.array([wrench_array(w) for w in probe.wrenches[n_before:]])
    np.testing.assert_array_equal(zeros, 0.0)
    # Odometry returns: the next answer carries its stamp and is a control wrench again.
    probe.odom(1_040_000_000, p=(1.0, 0.0, 0.0))
    assert spin_until(executor, lambda: stamp_ns(probe.wrenches[-1]) == 1_040_000_000, 3.0)
    assert not node.timed_out
    assert np.linalg.norm(wrench_array(probe.wrenches[-1])) > 0.0


def _call_enable(executor, probe, value):
    client = probe.create_client(SetBool, 'smc_controller/enable')
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(SetBool.Request(data=value))
    assert spin_until(executor, future.done, 5.0)
    probe.destroy_client(client)
    return future.result()


def test_non_finite_controller_output_is_never_published(ros_context, executor):
    node, probe = make_pair(ros_context, executor)
    good = node.controller.update

    def broken(*args):
        out = good(*args)
        out.tau = np.full(6, math.nan)
        return out

    node.controller.update = broken
    probe.odom(1_000_000_000)
    assert send_and_wait(executor, probe, 1)
    np.testing.assert_array_equal(wrench_array(probe.wrenches[-1]), 0.0)
    assert node.dropped['non_finite_output'] == 1


def test_enable_service_disarms_to_zero_wrench_and_rearms(ros_context, executor):
    node, probe = make_pair(ros_context, executor)
    t = [1_000_000_000]

    def step(x):
        t[0] += 20_000_000
        probe.odom(t[0], p=(x, 0.0, 0.0))
        n = len(probe.wrenches)
        assert send_and_wait(executor, probe, n + 1)
        return wrench_array(probe.wrenches[-1])

    step(0.0)
    assert np.linalg.norm(step(0.5)) > 0.0
    result = _call_enable(executor, probe, False)
    assert result.success and not node.enabled
    np.testing.assert_array_equal(step(0.5), 0.0)
    np.testing.assert_array_equal(step(0.7), 0.0)
    result = _call_enable(executor, probe, True)
    assert result.success and node.enabled
    step(0.7)  # re-armed without a trajectory: holds the pose where it is armed
    assert np.linalg.norm(step(1.2)) > 0.0


def test_start_disabled_answers_with_zero(ros_context, executor):
    node, probe = make_pair(ros_context, executor, start_enabled=False)
    probe.odom(1_000_000_000)
    assert send_and_wait(executor, probe, 1)
    probe.odom(1_020_000_000, p=(1.0, 0.0, 0.0))
    assert send_and_wait(executor, probe, 2)
    np.testing.assert_array_equal([wrench_array(w) for w in probe.wrenches], 0.0)


@pytest.mark.parametrize('name, value, fragment', [
    ('smc.boundary_layer', [0.0, 0.1, 0.1, 0.2, 0.2, 0.2], 'boundary_layer'),
    ('smc.k', [-1.0, 2.0, 2.0, 4.0, 4.0, 3.0], 'smc.k'),
    ('smc.lambda', [1.0, 1.0], 'smc.lambda'),
    ('smc.surface', 'cubic', 'smc.surface'),
    ('pid.kp', [-5.0, 60.0, 60.0, 20.0, 20.0, 15.0], 'pid.kp'),
    ('vehicle.mass', -1.0, 'mass'),
    ('vehicle.mass', 0.0, 'mass'),
    ('vehicle.inertia', [0.26, -0.23, 0.37], 'inertia'),
    ('vehicle.added_mass', [1.0, 2.0], 'added_mass'),
    ('odom_timeout', -1.0, 'odom_timeout'),
])
def test_invalid_parameter_updates_are_refused_with_reason(
        ros_context, executor, name, value, fragment):
    node, _ = make_pair(ros_context, executor)
    before = node.controller.gains
    result = node.set_parameters([Parameter(name, value=value)])[0]
    assert not result.successful
    assert fragment in result.reason
    assert node.controller.gains == before


def test_geometry_is_read_only(ros_context, executor):
    node, _ = make_pair(ros_context, executor)
    result = node.set_parameters([Parameter('vehicle.r_g', value=[0.0, 0.0, 0.05])])[0]
    assert not result.successful
    result = node.set_parameters([Parameter('vehicle_config', value='rexrov')])[0]
    assert not result.successful


def test_valid_parameter_updates_apply_atomically(ros_context, executor):
    node, probe = make_pair(ros_context, executor)
    new_k = [3.0, 3.0, 3.0, 5.0, 5.0, 4.0]
    # One invalid value in a batch refuses the whole batch.
    results = node.set_parameters_atomically([
        Parameter('smc.k', value=new_k),
        Parameter('smc.boundary_layer', value=[0.0] * 6)])
    assert not results.successful
    assert node.controller.gains['k'] != new_k
    result = node.set_parameters([Parameter('smc.k', value=new_k)])[0]
    assert result.successful, result.reason
    assert node.controller.gains['k'] == new_k
    result = node.set_parameters([Parameter('vehicle.mass', value=14.0)])[0]
    assert result.successful, result.reason
    assert node.controller.nominal.M[0, 0] == pytest.approx(14.0 + 6.36)  # m + X_udot
    result = node.set_parameters([Parameter('odom_timeout', value=2.0)])[0]
    assert result.successful, result.reason
    # Unknown names owned by nobody else are left to rclpy (undeclared -> refused there).
    result = node.set_parameters([Parameter('use_sim_time', value=False)])[0]
    assert result.successful
    probe.odom(1_000_000_000)
    assert send_and_wait(executor, probe, 1)


def _trajectory_msg(t0_ns, north_m, duration_s=10.0):
    # Straight line from the origin to north_m metres north (world NED), constant speed.
    p = np.array([[0.0, 0.0, 0.0], [north_m, 0.0, 0.0]])
    q = np.tile([1.0, 0.0, 0.0, 0.0], (2, 1))
    v = np.tile([north_m / duration_s, 0.0, 0.0], (2, 1))
    zero = np.zeros((2, 3))
    return make_trajectory_msg(t0_ns, [0.0, duration_s], p, q, v, zero, zero, zero,
                               FrameConfig('enu_flu', 'odom', 'base_link'))


def test_trajectory_is_sampled_at_the_odometry_stamp(ros_context, executor):
    node, probe = make_pair(ros_context, executor)
    resets = []
    original = node.controller.reset_integral
    node.controller.reset_integral = lambda: (resets.append(1), original())[1]
    traj_pub = probe.create_publisher(MultiDOFJointTrajectory, 'trajectory', LATCHED_QOS)
    traj_pub.publish(_trajectory_msg(10_000_000_000, 10.0))
    assert spin_until(executor, lambda: len(resets) == 1, 5.0)
    # Vehicle at the origin facing north (ENU yaw 90 deg), at rest. At t0 + 5 s the
    # desired pose is 5 m north = straight ahead: the wrench pushes forward (FLU +x).
    q_north = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))
    probe.odom(15_000_000_000, q_xyzw=q_north)
    assert send_and_wait(executor, probe, 1)
    tau = wrench_array(probe.wrenches[-1])
    assert tau[0] > 0.0 and abs(tau[0]) > 5.0 * abs(tau[1])
    # At t0 + 6 s the plan is 6 m north; the vehicle is 8 m north (ahead): brake. Sampled
    # at any other time (e.g. the receipt time, after the plan's end) it would push on.
    probe.odom(16_000_000_000, p=(0.0, 8.0, 0.0), q_xyzw=q_north)
    assert send_and_wait(executor, probe, 2)
    assert wrench_array(probe.wrenches[-1])[0] < 0.0
    # A new trajectory that jumps away from the reference in force (6 m north at the last
    # stamp, 16 s, against the new plan's first point at the origin) resets the integral.
    traj_pub.publish(_trajectory_msg(20_000_000_000, -10.0))
    assert spin_until(executor, lambda: len(resets) == 2, 5.0)
    # The same plan published again (a rolling-horizon republication) continues the
    # reference: accepted, but the integral (the current/buoyancy estimate) is kept.
    traj_pub.publish(_trajectory_msg(20_000_000_000, -10.0))
    assert spin_until(executor, lambda: node.trajectories_accepted == 3, 5.0)
    assert len(resets) == 2
    # After its end (t0 + 10 s): hold the last pose (10 m south) with zero velocity.
    probe.odom(40_000_000_000, q_xyzw=q_north)
    assert send_and_wait(executor, probe, 3)
    assert wrench_array(probe.wrenches[-1])[0] < 0.0  # south is behind
    assert node.trajectories_rejected == 0
    bad = _trajectory_msg(30_000_000_000, 5.0)
    bad.header.frame_id = 'map'
    traj_pub.publish(bad)
    assert spin_until(executor, lambda: node.trajectories_rejected == 1, 5.0)
    assert len(resets) == 2


def test_thruster_allocation_output(ros_context, executor):
    node, probe = make_pair(ros_context, executor, thruster_allocation=True)
    thrusts = []
    probe.create_subscription(Float64MultiArray, 'thruster_cmd', thrusts.append, RELIABLE)
    assert spin_until(executor, lambda: matched(probe, 'thruster_cmd')
                      and matched(node, 'thruster_cmd'), 5.0)
    probe.odom(1_000_000_000)
    assert send_and_wait(executor, probe, 1)
    probe.odom(1_020_000_000, p=(3.0, -2.0, 1.0))  # far away: saturating command
    assert send_and_wait(executor, probe, 2)
    assert spin_until(executor, lambda: len(thrusts) == 2, 5.0)
    vehicle = load_vehicle('bluerov2_heavy')
    u = np.array(thrusts[-1].data)
    assert u.shape == (len(vehicle.thrusters),)
    lo = np.array([th.min_thrust for th in vehicle.thrusters])
    hi = np.array([th.max_thrust for th in vehicle.thrusters])
    assert np.all(u >= lo - 1e-9) and np.all(u <= hi + 1e-9)
    assert np.any(np.abs(u) > 1.0)


def test_ned_frd_convention(ros_context, executor):
    node, probe = make_pair(ros_context, executor, frame_convention='ned_frd')
    probe.world, probe.body = 'odom_ned', 'base_link_frd'
    probe.odom(1_000_000_000)
    assert send_and_wait(executor, probe, 1)
    probe.odom(1_020_000_000, p=(0.0, 0.0, 0.5))  # 0.5 m too deep (NED z down)
    assert send_and_wait(executor, probe, 2)
    assert probe.wrenches[-1].header.frame_id == 'base_link_frd'
    tau = wrench_array(probe.wrenches[-1])
    assert tau[2] < 0.0  # FRD z is down: push up
    assert node.dropped['wrong_frame'] == 0


def test_shutdown_publishes_zero_wrench(ros_env, ros_context, executor):
    exe = VENV_BIN / 'smc_controller'
    assert exe.is_file(), exe
    proc = subprocess.Popen(
        [str(exe), '--ros-args', '-p', 'odom_timeout:=30.0'], env=ros_env,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        probe = Probe(ros_context)
        executor.add_node(probe)
        assert spin_until(executor, lambda: probe.count_publishers('cmd_wrench') > 0
                          and matched(probe, 'odom') and matched(probe, 'cmd_wrench'), 20.0)
        # The controller's side of discovery is not visible here: repeat the first (hold)
        # pose until it is answered, then wait for the answer to the last one sent.
        t_ns = 1_000_000_000
        deadline = time.monotonic() + 20.0
        while not probe.wrenches and time.monotonic() < deadline:
            t_ns += 20_000_000
            probe.odom(t_ns)
            spin_until(executor, lambda: bool(probe.wrenches), 0.2)
        assert wait_for_stamp(executor, probe, t_ns)
        n0 = len(probe.wrenches)
        for i in range(10):
            t_ns += 20_000_000
            probe.odom(t_ns, p=(0.8, 0.0, 0.0))
            assert send_and_wait(executor, probe, n0 + i + 1)
        assert np.linalg.norm(wrench_array(probe.wrenches[-1])) > 0.0
        proc.send_signal(signal.SIGINT)
        deadline = time.monotonic() + 10.0
        while proc.poll() is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
        assert proc.poll() == 0, proc.stderr.read() if proc.poll() is not None else ''
        # The zero wrench was published before the process exited; wait for its delivery.
        assert send_and_wait(executor, probe, n0 + 11)
        np.testing.assert_array_equal(wrench_array(probe.wrenches[-1]), 0.0)
        assert len(probe.wrenches) == n0 + 11
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=5)


def run_closed_loop(ros_context, executor, sim_s, plant_params=(), ctrl_params=()):
    """Run plant (lockstep, 50 Hz) + controller for ``sim_s``; return the odometry."""
    rate = 50.0
    # The start waits for both odometry subscriptions (controller and recorder), and the
    # wall timeout per step is far beyond what a loaded machine takes to answer, so a
    # busy CPU only slows the run down.
    plant = PlantSimulator(context=ros_context, parameter_overrides=[
        Parameter('mode', value='lockstep'),
        Parameter('lockstep.wait_for_subscribers', value=['odom:2']),
        Parameter('lockstep_timeout', value=10.0),
        Parameter('odom_rate', value=rate),
        Parameter('initial.position', value=[1.0, -2.0, -5.0]),
        Parameter('initial.orientation', value=[0.0, 0.0, 0.5]),
        Parameter('initial.velocity', value=[0.5, 0.0, 0.0, 0.0, 0.0, 0.3]),
        Parameter('current.mean', value=[0.1, 0.05, 0.0]),
    ] + [Parameter(k, value=v) for k, v in plant_params])
    ctrl = SmcController(context=ros_context, parameter_overrides=[
        Parameter('odom_timeout', value=30.0)] + [
        Parameter(k, value=v) for k, v in ctrl_params])
    poses = []
    sub = Node('recorder', context=ros_context)
    sub.create_subscription(Odometry, 'odom', poses.append, RELIABLE)
    nodes = (plant, ctrl, sub)
    for n in nodes:
        executor.add_node(n)
    try:
        assert spin_until(executor, lambda: plant.sim_time >= sim_s, 120.0)
        assert plant.timeouts == 0
        assert ctrl.answered >= int(sim_s * rate)
        assert sum(ctrl.dropped.values()) == 0
    finally:
        for n in nodes:
            executor.remove_node(n)
            n.destroy_node()
    n = int(sim_s * rate)
    return np.array([odom_array(m) for m in poses[:n]])


def odom_array(msg):
    p = msg.pose.pose.position
    o = msg.pose.pose.orientation
    tw = msg.twist.twist
    return [stamp_ns(msg) * 1e-9, p.x, p.y, p.z, o.x, o.y, o.z, o.w,
            tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y, tw.angular.z]


@pytest.mark.parametrize('actuation', ['wrench', 'thrusters'])
def test_lockstep_closed_loop_station_keeping(ros_context, executor, actuation):
    plant_params = [('input', actuation)]
    ctrl_params = [('thruster_allocation', actuation == 'thrusters')]
    track = run_closed_loop(ros_context, executor, 20.0, plant_params, ctrl_params)
    held = track[0, 1:4]
    np.testing.assert_allclose(held, [1.0, -2.0, -5.0], atol=1e-9)
    err = np.linalg.norm(track[:, 1:4] - held, axis=1)
    # The initial velocity carries the vehicle away; the controller brings it back
    # against the current: within 1 cm of the held pose after 20 s.
    assert np.max(err) > 0.03
    assert err[-1] < 0.01, err[-1]
    dot = abs(float(np.dot(track[0, 4:8], track[-1, 4:8])))
    assert 2.0 * math.degrees(math.acos(min(1.0, dot))) < 1.0  # heading held within 1 deg


def test_lockstep_closed_loop_is_reproducible(ros_context, executor):
    # Noise and a Gauss-Markov current, both seeded: two runs are identical bit for bit.
    noisy = [('seed', 3), ('current.sigma', [0.05, 0.05, 0.0]),
             ('noise.position_sigma', 0.01), ('noise.linear_velocity_sigma', 0.02)]
    a = run_closed_loop(ros_context, executor, 4.0, noisy)
    b = run_closed_loop(ros_context, executor, 4.0, noisy)
    assert np.ptp(a[:, 1]) > 0.01
    np.testing.assert_array_equal(a, b)


if __name__ == '__main__':  # pragma: no cover
    sys.exit(pytest.main([os.path.abspath(__file__), '-v']))
