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
The controller flies two real stacks as shipped, with only their parameter file and remaps.

Each test plays one stack's role with that stack's conventions, written with explicit
matrices (here and in ``explicit_frames.py``), independently of :mod:`uuv_smc.core.geometry.frames`
(as ``test_integration_dropin.py`` does for REP-103):

* **uuv_simulator / Plankton RexROV** (Gazebo): ``/rexrov/pose_gt`` (nav_msgs/Odometry
  from PoseGTROSPlugin: ``header.frame_id`` ``world`` (ENU), ``child_frame_id``
  ``rexrov/base_link`` (FLU), the twist in the *world* frame, reliable QoS), commands on
  ``/rexrov/thruster_manager/input_stamped`` (geometry_msgs/WrenchStamped, FLU).
  The vehicle is ``rexrov_gazebo`` (the model checked against uuv_simulator's equations
  in ``test_rexrov_uuv_simulator.py``) with its thrusters; the controller's nominal model
  is the shipped ``rexrov`` (uuv_simulator's controller model).
* **BlueROV2 with robot_localization**: ``/odometry/filtered`` (``odom`` -> ``base_link``,
  REP-103, twist in the child frame) with the sensor-data QoS (best effort), commands as a
  plain geometry_msgs/Wrench (FLU) to a thruster allocator.

Both stacks run on simulated time (``/clock``, as Gazebo does) and step their vehicle when
the command answering their last odometry has arrived (a lockstep on the messages), so the
outcome does not depend on how loaded the machine is; a message lost on the best-effort
link is replaced by the previous command after a second of wall time. A mission planner
(also this test) sends a waypoint plan; the vehicle must pass every waypoint and end on
the last one.
"""

import math

from conftest import spin_until
from explicit_frames import A_B
from explicit_frames import A_W
from explicit_frames import enu_quat_xyzw
from explicit_frames import enu_trajectory_msg
from geometry_msgs.msg import Wrench
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import MultiDOFJointTrajectory

from uuv_smc.core.config import resolve_config
from uuv_smc.core.geometry.rotations import quat_from_euler
from uuv_smc.core.geometry.rotations import quat_to_rotmat
from uuv_smc.core.geometry.state import DesiredState
from uuv_smc.core.model.plant import Plant
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.core.trajectory import plan_trajectory
from uuv_smc.nodes.common import LATCHED_QOS
from uuv_smc.nodes.smc_controller import SmcController

DT = 0.02
T0 = 1000.0  # the stacks' simulated clock starts here (s)
RESEND_AFTER_S = 1.0
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def _stamp(msg_stamp, t):
    msg_stamp.sec = int(math.floor(t))
    msg_stamp.nanosec = int(round((t - math.floor(t)) * 1e9))
    if msg_stamp.nanosec >= 1_000_000_000:
        msg_stamp.sec += 1
        msg_stamp.nanosec -= 1_000_000_000


def _t(msg_stamp):
    return msg_stamp.sec + msg_stamp.nanosec * 1e-9


class SimulatedStack(Node):
    """
    Play the simulator and driver side of a stack.

    /clock, odometry as the stack writes it, the command as the stack takes it; the
    vehicle steps once per answered odometry.
    """

    def __init__(self, stack, vehicle, x0, **kwargs):
        super().__init__('simulated_stack', **kwargs)
        self.stack = stack
        self.plant = Plant(load_vehicle(vehicle), x0=x0)
        self.t = T0
        self.tau_frd = np.zeros(6)
        self.positions = []
        self.wrench_frames = set()
        self.answers = 0
        self.resends = 0
        self.running = False
        self._waiting_since = None
        self.clock_pub = self.create_publisher(Clock, '/clock', 10)
        if stack == 'uuv_simulator':
            self.odom_pub = self.create_publisher(Odometry, '/rexrov/pose_gt', RELIABLE)
            self.create_subscription(WrenchStamped, '/rexrov/thruster_manager/input_stamped',
                                     self._on_wrench_stamped, RELIABLE)
        else:
            self.odom_pub = self.create_publisher(Odometry, '/odometry/filtered',
                                                  qos_profile_sensor_data)
            self.create_subscription(Wrench, '/thrust/wrench_input', self._on_wrench, RELIABLE)
        self.create_timer(0.1, self._watch)  # wall clock: recovery from a lost message

    def publish_clock(self):
        msg = Clock()
        _stamp(msg.clock, self.t)
        self.clock_pub.publish(msg)

    def start(self):
        self.running = True
        self._publish_odometry()

    # the stack's conventions, written out -------------------------------------------
    def _publish_odometry(self):
        self.publish_clock()
        msg = Odometry()
        _stamp(msg.header.stamp, self.t)
        p, q, nu = self.plant.p, self.plant.q, self.plant.nu
        R = quat_to_rotmat(q)
        pos = msg.pose.pose.position
        pos.x, pos.y, pos.z = A_W @ p
        o = msg.pose.pose.orientation
        o.x, o.y, o.z, o.w = enu_quat_xyzw(q)
        tw = msg.twist.twist
        if self.stack == 'uuv_simulator':
            # PoseGTROSPlugin: WorldLinearVel / WorldAngularVel of the link, ENU world
            msg.header.frame_id = 'world'
            msg.child_frame_id = 'rexrov/base_link'
            v, w = A_W @ R @ nu[:3], A_W @ R @ nu[3:]
        else:
            # robot_localization: REP-103, twist in child_frame_id (FLU)
            msg.header.frame_id = 'odom'
            msg.child_frame_id = 'base_link'
            v, w = A_B @ nu[:3], A_B @ nu[3:]
            msg.pose.covariance[0] = msg.twist.covariance[0] = 1e-4
        tw.linear.x, tw.linear.y, tw.linear.z = v
        tw.angular.x, tw.angular.y, tw.angular.z = w
        self._waiting_since = self.get_clock().now()
        self.odom_pub.publish(msg)

    def _apply(self, force, torque):
        self.tau_frd = np.concatenate([A_B @ np.array([force.x, force.y, force.z]),
                                       A_B @ np.array([torque.x, torque.y, torque.z])])
        self.answers += 1
        self._step()

    def _on_wrench_stamped(self, msg):
        # uuv_simulator's thruster manager: a body (FLU) wrench; answers the odometry of
        # the same stamp (a zero wrench sent before the first odometry is not an answer)
        self.wrench_frames.add(msg.header.frame_id)
        if self.running and abs(_t(msg.header.stamp) - self.t) < 1e-6:
            self._apply(msg.wrench.force, msg.wrench.torque)

    def _on_wrench(self, msg):
        if self.running:  # a plain Wrench carries no stamp: one message, one answer
            self._apply(msg.force, msg.torque)

    def _step(self):
        self.plant.step(DT, tau=self.tau_frd)
        self.t += DT
        self.positions.append(self.plant.p)
        self._publish_odometry()

    def _watch(self):
        if self.running and self._waiting_since is not None and (
                self.get_clock().now() - self._waiting_since).nanoseconds * 1e-9 \
                > RESEND_AFTER_S:
            self.resends += 1
            self._step()


# stack -> (vehicle, controller files, remaps, world/body frame, start NED, start yaw,
#           waypoints NED offsets, yaws, limits)
STACKS = {
    'uuv_simulator': (
        'rexrov_gazebo', ['smc_rexrov', 'stack_uuv_simulator_rexrov'],
        ['odom:=/rexrov/pose_gt', 'cmd_wrench:=/rexrov/thruster_manager/input_stamped'],
        ('world', 'rexrov/base_link'), [0.0, 0.0, 20.0], 1.0,
        [[2.0, 1.0, 0.5], [3.0, -1.0, 1.0]], [0.2, -0.6],
        {'max_speed': 0.3, 'max_accel': 0.1, 'max_yaw_rate': 0.2, 'max_yaw_accel': 0.1}),
    'robot_localization': (
        'bluerov2_heavy', ['smc_bluerov2_heavy', 'stack_bluerov2_robot_localization'],
        ['odom:=/odometry/filtered', 'cmd_wrench:=/thrust/wrench_input'],
        ('odom', 'base_link'), [0.0, 0.0, 2.0], 0.5,
        [[1.0, 0.8, 0.3], [1.5, -0.5, 0.5]], [1.5, -0.5],
        {'max_speed': 0.4, 'max_accel': 0.2, 'max_yaw_rate': 0.4, 'max_yaw_accel': 0.4}),
}


@pytest.mark.parametrize('stack', sorted(STACKS))
def test_controller_flies_the_stack_as_shipped(ros_context, executor, stack):
    (vehicle, files, remaps, (world_frame, body_frame), start_ned, start_yaw,
     offsets, yaws, limits) = STACKS[stack]
    x0 = np.zeros(13)
    x0[:3] = start_ned
    x0[3:7] = quat_from_euler(0.0, 0.0, start_yaw)
    sim = SimulatedStack(stack, vehicle, x0, context=ros_context)
    args = ['--ros-args']
    for name in files:
        args += ['--params-file', str(resolve_config(name))]
    for remap in remaps:
        args += ['-r', remap]
    controller = SmcController(context=ros_context, cli_args=args)
    planner = Node('mission_planner', context=ros_context)
    for node in (sim, controller, planner):
        executor.add_node(node)
    pub = planner.create_publisher(MultiDOFJointTrajectory, 'trajectory', LATCHED_QOS)

    # The simulator's clock starts; the controller, on sim time, sees no odometry yet.
    assert spin_until(executor, lambda: (sim.publish_clock(), controller.timed_out)[1],
                      timeout_sec=20.0)
    sim.start()
    # Station keeping on the first pose for 1 s of simulated time, then the mission.
    assert spin_until(executor, lambda: sim.t >= T0 + 1.0, timeout_sec=60.0)
    waypoints = [np.array(start_ned) + np.array(o) for o in offsets]
    start = DesiredState(p=np.array(start_ned), q=quat_from_euler(0.0, 0.0, start_yaw))
    plan = plan_trajectory('waypoints', {'positions': [w.tolist() for w in waypoints],
                                         'yaws': yaws, 'yaw_mode': 'waypoint'},
                           start, limits)
    assert math.isfinite(plan.duration) and plan.duration < 60.0
    t_plan = sim.t + 0.5
    stamp = Clock().clock
    _stamp(stamp, t_plan)
    pub.publish(enu_trajectory_msg(plan, stamp, np.arange(0.0, plan.duration + 0.05, 0.05),
                                   world_frame, body_frame))
    t_end = t_plan + plan.duration + 8.0
    assert spin_until(executor, lambda: sim.t >= t_end, timeout_sec=300.0), sim.t

    path = np.array(sim.positions)
    assert sum(controller.dropped.values()) == 0, controller.dropped
    assert controller.trajectories_accepted == 1 and controller.trajectories_rejected == 0
    if stack == 'uuv_simulator':
        assert sim.wrench_frames == {'rexrov/base_link'}, sim.wrench_frames
    # every waypoint passed within 5 cm, the last one reached within 3 cm and 2 deg (read
    # as a child-frame twist, the RexROV misses the first waypoint by 15 cm)
    for w in waypoints:
        closest = float(np.min(np.linalg.norm(path - w, axis=1)))
        assert closest < 0.05, f'waypoint {w}: closest approach {closest:.3f} m'
    error = float(np.linalg.norm(sim.plant.p - waypoints[-1]))
    assert error < 0.03, f'final position error {error:.3f} m'
    R = quat_to_rotmat(sim.plant.q)
    yaw = math.atan2(R[1, 0], R[0, 0])
    assert abs(math.remainder(yaw - yaws[-1], 2 * math.pi)) < math.radians(2.0), yaw
