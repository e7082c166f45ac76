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
Fault behaviour of the nodes: command timeout, thruster failures, steady-clock watchdog.

In-process, each test on its own Context and domain (``conftest.py``); every wait is on
a condition with a deadline, never a fixed sleep.
"""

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
from std_msgs.msg import Float64MultiArray

from uuv_smc.core.errors import ThrusterFailureError
from uuv_smc.core.model.thrusters import allocator_without
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.nodes.plant_simulator import PlantSimulator
from uuv_smc.nodes.plant_simulator import PlantSimulatorError
from uuv_smc.nodes.smc_controller import SmcController

RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
NS = 1_000_000_000


def _params(**values):
    return [Parameter(k.replace('__', '.'), value=v) for k, v in values.items()]


def _wrench(stamp_ns, force_x, frame='base_link'):
    msg = WrenchStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), NS)
    msg.header.frame_id = frame
    msg.wrench.force.x = float(force_x)
    return msg


def _odom(stamp_ns, x=0.0):
    msg = Odometry()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), NS)
    msg.header.frame_id = 'odom'
    msg.child_frame_id = 'base_link'
    msg.pose.pose.position.x = float(x)
    msg.pose.pose.orientation.w = 1.0
    return msg


def _stamp_ns(msg):
    return msg.header.stamp.sec * NS + msg.header.stamp.nanosec


# ---------------------------------------------------------------- plant: cmd_timeout
def test_realtime_plant_zeroes_an_old_command_and_ignores_a_stale_one(ros_context, executor):
    plant = PlantSimulator(context=ros_context, parameter_overrides=_params(
        odom_rate=100.0, ideal_actuators=True, cmd_timeout=0.3))
    sender = Node('sender', context=ros_context)
    pub = sender.create_publisher(WrenchStamped, 'cmd_wrench', RELIABLE)
    executor.add_node(plant)
    executor.add_node(sender)
    assert spin_until(executor, lambda: pub.get_subscription_count() > 0, 10.0)
    now = sender.get_clock().now().nanoseconds
    pub.publish(_wrench(now, 10.0))
    assert spin_until(executor, lambda: plant.applied_wrench[0] == 10.0, 5.0)
    # No newer command: after cmd_timeout of node clock the plant's input is zero.
    assert spin_until(executor, lambda: plant.command_timed_out, 5.0)
    assert spin_until(executor, lambda: not np.any(plant.plant.wrench), 5.0)
    # A wrench stamped 1 s ago (a backlog after an outage) is not applied.
    pub.publish(_wrench(sender.get_clock().now().nanoseconds - NS, 20.0))
    assert spin_until(executor, lambda: plant.stale_count == 1, 5.0)
    assert plant.applied_wrench[0] == 10.0 and plant.command_timed_out
    # A fresh one is applied again.
    pub.publish(_wrench(sender.get_clock().now().nanoseconds, 5.0))
    assert spin_until(executor, lambda: not plant.command_timed_out
                      and plant.plant.wrench[0] == 5.0, 5.0)


class Answerer(Node):
    """Answer the first ``n`` odometry messages with a constant command, then go silent."""

    def __init__(self, context, n, thrusters=None):
        super().__init__('answerer', context=context)
        self.n = n
        self.stamps = []
        if thrusters is None:
            self.pub = self.create_publisher(WrenchStamped, 'cmd_wrench', RELIABLE)
        else:
            self.pub = self.create_publisher(Float64MultiArray, 'thruster_cmd', RELIABLE)
        self.thrusters = thrusters
        self.create_subscription(Odometry, 'odom', self.on_odom, RELIABLE)

    def on_odom(self, msg):
        if len(self.stamps) >= self.n:
            return
        self.stamps.append(_stamp_ns(msg))
        if self.thrusters is None:
            self.pub.publish(_wrench(_stamp_ns(msg), 5.0))
        else:
            self.pub.publish(Float64MultiArray(data=[10.0] * self.thrusters))


def test_lockstep_plant_zeroes_the_input_after_cmd_timeout_of_simulated_time(
        ros_context, executor):
    plant = PlantSimulator(context=ros_context, parameter_overrides=_params(
        mode='lockstep', ideal_actuators=True, lockstep_timeout=0.005, cmd_timeout=0.1))
    answerer = Answerer(ros_context, n=3)
    executor.add_node(plant)
    executor.add_node(answerer)
    assert spin_until(executor, lambda: len(answerer.stamps) == 3 and plant.timeouts > 0,
                      10.0)
    assert plant.plant.wrench[0] == 5.0      # the last answer holds while it is young
    assert spin_until(executor, lambda: plant.command_timed_out, 10.0)
    last = answerer.stamps[-1] * 1e-9
    # decided on simulated time: the step from last + 0.12 s (age > 0.1 s) is the first
    # with zero input; one more step may have run before the condition was seen
    assert last + 0.14 - 1e-9 <= plant.sim_time <= last + 0.16 + 1e-9
    assert spin_until(executor, lambda: plant.sim_time > last + 0.2, 10.0)
    np.testing.assert_array_equal(plant.plant.wrench, 0.0)


# ---------------------------------------------------------------- plant: failures
def test_plant_injects_a_thruster_failure_at_the_given_time(ros_context, executor):
    plant = PlantSimulator(context=ros_context, parameter_overrides=_params(
        mode='lockstep', input='thrusters', thruster_failure__indices=[4],
        thruster_failure__time=0.1))
    answerer = Answerer(ros_context, n=20, thrusters=8)
    executor.add_node(plant)
    executor.add_node(answerer)
    assert spin_until(executor, lambda: plant.sim_time >= 0.06, 10.0)
    assert plant.plant.failed_thrusters == () and plant.plant.thrust[4] > 0.0
    assert spin_until(executor, lambda: plant.sim_time >= 0.2, 10.0)
    assert plant.plant.failed_thrusters == (4,)
    assert plant.plant.thrust[4] == 0.0 and plant.plant.thrust[5] > 5.0


@pytest.mark.parametrize('overrides, match', [
    ({'thruster_failure__indices': [8], 'thruster_failure__time': 1.0}, 'out of range'),
    ({'thruster_failure__indices': [1], 'thruster_failure__time': 1.0,
      'ideal_actuators': True}, 'ideal_actuators'),
])
def test_invalid_thruster_failure_is_refused_at_start(ros_context, overrides, match):
    with pytest.raises(PlantSimulatorError, match=match):
        PlantSimulator(context=ros_context, parameter_overrides=_params(**overrides))


# ---------------------------------------------------------------- controller
class Probe(Node):
    """Publish odometry (and /clock) to the controller; record its outputs."""

    def __init__(self, context):
        super().__init__('probe', context=context)
        self.odom_pub = self.create_publisher(Odometry, 'odom', RELIABLE)
        self.clock_pub = self.create_publisher(ClockMsg, '/clock', RELIABLE)
        self.wrenches = []
        self.thrusts = []
        self.create_subscription(WrenchStamped, 'cmd_wrench', self.wrenches.append, RELIABLE)
        self.create_subscription(Float64MultiArray, 'thruster_cmd',
                                 lambda m: self.thrusts.append(list(m.data)), RELIABLE)


def _controller(ros_context, executor, **overrides):
    node = SmcController(context=ros_context, parameter_overrides=_params(**overrides))
    probe = Probe(ros_context)
    executor.add_node(node)
    executor.add_node(probe)
    assert spin_until(executor, lambda: probe.odom_pub.get_subscription_count() > 0 and
                      probe.count_publishers('cmd_wrench') > 0 and
                      node.count_subscribers('cmd_wrench') > 0, 10.0)
    return node, probe


def test_thrusters_disabled_at_run_time_reallocates_or_is_refused(ros_context, executor):
    node, probe = _controller(ros_context, executor, odom_timeout=30.0,
                              thruster_allocation=True)
    heavy = load_vehicle('bluerov2_heavy')
    intact = np.array(node.wrench_limits)
    result = node.set_parameters([Parameter('thrusters.disabled', value=[4])])[0]
    assert result.successful, result.reason
    np.testing.assert_allclose(node.wrench_limits, allocator_without(heavy, [4]).wrench_limits,
                               rtol=1e-12)
    assert node.disabled_thrusters == (4,)
    np.testing.assert_array_equal(node.controller.wrench_limits, node.wrench_limits)
    # a pose error asks for thrust: the failed thruster gets exactly none
    for k in range(2):
        probe.odom_pub.publish(_odom((5 + k) * NS // 100, x=-0.5))
    assert spin_until(executor, lambda: len(probe.thrusts) >= 2, 5.0)
    assert probe.thrusts[-1][4] == 0.0 and np.any(np.abs(probe.thrusts[-1]) > 0.1)
    # two verticals on one side: Z, K, M are lost; refused, nothing changes
    result = node.set_parameters([Parameter('thrusters.disabled', value=[4, 5])])[0]
    assert not result.successful and 'cannot produce' in result.reason
    assert node.disabled_thrusters == (4,)
    result = node.set_parameters([Parameter('thrusters.disabled', value=[0, 1, 2])])[0]
    assert not result.successful and 'thrusters.disabled [0, 1, 2]' in result.reason
    result = node.set_parameters([Parameter('thrusters.disabled', value=[-1])])[0]
    assert not result.successful and 'out of range' in result.reason
    # repaired: the intact limits again
    assert node.set_parameters([Parameter(
        'thrusters.disabled', Parameter.Type.INTEGER_ARRAY, [])])[0].successful
    assert node.disabled_thrusters == ()
    np.testing.assert_array_equal(node.wrench_limits, intact)


def test_thrusters_disabled_at_start(ros_context):
    node = SmcController(context=ros_context, parameter_overrides=_params(
        thrusters__disabled=[7]))
    heavy = load_vehicle('bluerov2_heavy')
    np.testing.assert_allclose(node.wrench_limits, allocator_without(heavy, [7]).wrench_limits,
                               rtol=1e-12)
    node.destroy_node()
    with pytest.raises(ThrusterFailureError, match='out of range'):
        SmcController(context=ros_context, parameter_overrides=_params(
            thrusters__disabled=[8]))


def test_steady_watchdog_zero_wrench_when_sim_time_stops(ros_context, executor):
    node, probe = _controller(ros_context, executor, use_sim_time=True, odom_timeout=0.3,
                              zero_wrench_rate=20.0)
    clock = ClockMsg()
    clock.clock.sec = 1
    probe.clock_pub.publish(clock)
    assert spin_until(executor, lambda: node.get_clock().now().nanoseconds == NS, 5.0)
    probe.odom_pub.publish(_odom(NS, x=0.5))
    assert spin_until(executor, lambda: any(_stamp_ns(w) == NS for w in probe.wrenches), 5.0)
    assert not node.timed_out
    n = len(probe.wrenches)
    # The simulator is gone: no /clock, no odometry. The node clock stands still, the
    # steady clock does not: zero wrenches follow.
    assert spin_until(executor, lambda: node.timed_out and len(probe.wrenches) >= n + 3, 5.0)
    assert node.get_clock().now().nanoseconds == NS
    tail = probe.wrenches[n + 1:]
    assert all(w.wrench.force.x == 0.0 and w.wrench.torque.z == 0.0 for w in tail)
    assert all(_stamp_ns(w) == NS for w in tail)   # the last odometry answered
    # Odometry continues on its own time base: control resumes.
    # (held pose: the first one received; 0.5 m off it now, so the answer is not zero)
    probe.odom_pub.publish(_odom(NS + 20_000_000, x=1.0))
    assert spin_until(executor, lambda: _stamp_ns(probe.wrenches[-1]) == NS + 20_000_000,
                      5.0)
    assert not node.timed_out and probe.wrenches[-1].wrench.force.x != 0.0


# ---------------------------------------------------------------- start-up helpers
def test_default_dds_profile_only_where_the_user_set_none():
    from uuv_smc.nodes.common import use_default_dds_profile

    env = {}
    path = use_default_dds_profile(env)
    assert path is not None and env['FASTRTPS_DEFAULT_PROFILES_FILE'] == path
    with open(path) as f:
        assert '<leaseAnnouncement>' in f.read()
    for user in ({'FASTRTPS_DEFAULT_PROFILES_FILE': ''},
                 {'FASTDDS_DEFAULT_PROFILES_FILE': '/elsewhere.xml'},
                 {'RMW_IMPLEMENTATION': 'rmw_cyclonedds_cpp'}):
        env = dict(user)
        assert use_default_dds_profile(env) is None and env == user


@pytest.mark.parametrize('kind', ['single_threaded', 'events'])
def test_make_executor_kinds(ros_context, kind):
    from uuv_smc.nodes.common import make_executor

    executor = make_executor(kind, context=ros_context)
    try:
        assert type(executor).__name__ == {'single_threaded': 'SingleThreadedExecutor',
                                           'events': 'EventsExecutor'}[kind]
    finally:
        executor.shutdown()


def test_make_executor_refuses_an_unknown_kind():
    from uuv_smc.core.errors import UuvSmcError
    from uuv_smc.nodes.common import make_executor

    with pytest.raises(UuvSmcError, match='executor must be one of'):
        make_executor('multi_threaded')


def test_a_burst_leaves_at_most_the_queue_depth_of_late_answers(ros_context, executor):
    from rclpy.executors import SingleThreadedExecutor

    from uuv_smc.nodes.smc_controller import ODOM_QUEUE_DEPTH

    node = SmcController(context=ros_context, parameter_overrides=_params(odom_timeout=30.0))
    probe = Probe(ros_context)
    witness = []   # a second reader of the burst, spun while the controller is not
    probe.create_subscription(Odometry, 'odom', lambda m: witness.append(_stamp_ns(m)),
                              QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    controller_executor = SingleThreadedExecutor(context=ros_context)
    controller_executor.add_node(node)
    executor.add_node(probe)
    try:
        assert spin_until(controller_executor, lambda: spin_until(
            executor, lambda: probe.odom_pub.get_subscription_count() >= 2 and
            node.count_subscribers('cmd_wrench') > 0, 0.05), 10.0)
        burst = [NS + k * 100_000 for k in range(200)]   # 10 kHz worth of stamps
        for t_ns in burst:
            probe.odom_pub.publish(_odom(t_ns))
        # the controller does not spin: its queue keeps the newest ODOM_QUEUE_DEPTH
        assert spin_until(executor, lambda: len(witness) == len(burst), 10.0)
        fresh = burst[-1] + 1_000_000
        probe.odom_pub.publish(_odom(fresh))
        assert spin_until(controller_executor, lambda: spin_until(
            executor, lambda: any(_stamp_ns(w) == fresh for w in probe.wrenches), 0.01),
            10.0)
        answered = [_stamp_ns(w) for w in probe.wrenches if _stamp_ns(w) in set(burst)]
        # at most the queue depth of burst messages is answered late, the newest ones,
        # in order, and the fresh message right after them
        assert len(answered) <= ODOM_QUEUE_DEPTH
        assert answered == sorted(answered)
        assert set(answered) <= set(burst[-ODOM_QUEUE_DEPTH - 1:])
    finally:
        controller_executor.remove_node(node)
        controller_executor.shutdown()
        node.destroy_node()


def _helix_through_the_nodes(ros_context, executor, reallocate, t_fail=8.0, t_end=16.0):
    """
    Fly the shipped helix in lockstep with the plant allocating nothing (thrusters in).

    Thruster t5 (index 4, vertical) fails in the plant at ``t_fail``; one step later a
    "fault detector" sets ``thrusters.disabled`` on the controller if ``reallocate``.
    Returns the position error norms (m) of ``~/tracking_error`` before and after.
    """
    from uuv_smc.nodes.trajectory_generator import TrajectoryGenerator
    from uuv_smc.tools.scenario import node_arguments

    sim = {'use_sim_time': True}
    common = {'context': ros_context, 'start_parameter_services': False}
    plant = PlantSimulator(cli_args=node_arguments('plant_bluerov2_heavy', {
        'mode': 'lockstep', 'input': 'thrusters', 'thruster_failure.indices': [4],
        'thruster_failure.time': t_fail}), **common)
    controller = SmcController(cli_args=node_arguments('smc_bluerov2_heavy', dict(
        sim, odom_reliability='reliable', thruster_allocation=True)), **common)
    generator = TrajectoryGenerator(cli_args=node_arguments('trajectory_helix', dict(
        sim, start_time=0.0)), **common)
    monitor = Node('monitor', context=ros_context)
    errors = {'before': [], 'after': []}

    def on_error(msg):
        t = plant.sim_time
        if t >= 3.0:
            errors['before' if t <= t_fail else 'after'].append(np.linalg.norm(msg.data[:3]))
        if reallocate and t > t_fail and not controller.disabled_thrusters:
            result = controller.set_parameters([Parameter('thrusters.disabled', value=[4])])
            assert result[0].successful, result[0].reason

    monitor.create_subscription(Float64MultiArray, 'smc_controller/tracking_error', on_error,
                                RELIABLE)
    nodes = (plant, controller, generator, monitor)
    for node in nodes:
        executor.add_node(node)
    try:
        assert spin_until(executor, lambda: plant.sim_time >= t_end, 120.0)
        assert plant.plant.failed_thrusters == (4,)
        assert controller.disabled_thrusters == ((4,) if reallocate else ())
    finally:
        for node in nodes:
            executor.remove_node(node)
            node.destroy_node()
    return np.array(errors['before']), np.array(errors['after'])


def test_heavy_loses_a_vertical_thruster_mid_helix_through_the_nodes(ros_context, executor):
    before, after = _helix_through_the_nodes(ros_context, executor, reallocate=True)
    _, unaware = _helix_through_the_nodes(ros_context, executor, reallocate=False)
    rms = [float(np.sqrt(np.mean(e ** 2))) for e in (before, after, unaware)]
    print(f'helix through the nodes, t5 fails at 8 s: position error RMS before '
          f'{rms[0] * 1e3:.2f} mm, after {rms[1] * 1e3:.2f} mm (max {after.max() * 1e3:.2f} '
          f'mm); controller unaware: {rms[2] * 1e3:.2f} mm (max {unaware.max() * 1e3:.2f} mm)')
    assert before.size > 100 and after.size > 300
    # measured 6.9 mm before (the start of the helix), 1.8 mm after, 3.3 mm at most;
    # unaware 42 mm (84 mm at most): the reallocation is what keeps it tracking
    assert rms[1] < rms[0] + 1e-3 and after.max() < 0.01
    assert rms[2] > 5.0 * rms[1]
