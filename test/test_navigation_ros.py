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
The estimator in front of the controller, once through the ROS stack (issue 20).

The real nodes on one executor: plant_simulator in lockstep with its sensors on and its
true odometry remapped to ``ground_truth``, state_estimator (lockstep: one ``odom`` per
step, stamped like the step's ``imu``) and smc_controller flying on that ``odom``, all
with the shipped RexROV files, recorded by the project's bag_recorder (the rosbags
writer). The controller holds a one-point trajectory at the start pose. The bag is then
evaluated with ``evaluate_bag``: the true state (``ground_truth``) against the trajectory
and the estimate (``odom``) against ``ground_truth`` (an Odometry reference).
"""

import json

from conftest import spin_until
import numpy as np

from uuv_smc.bag.reader import read_bag
from uuv_smc.tools import evaluate_bag
from uuv_smc.tools.scenario import node_arguments
from uuv_smc.tools.scenario import subscriber_counts

#: Start 5 m deep (ENU, z up) heading east; x = y = 0, so that the estimate, whose
#: horizontal position is unknown until the first (late) USBL fix, starts right.
START = (0.0, 0.0, -5.0)
DURATION = 8.0
RATE = 50.0


def _hold_message():
    from geometry_msgs.msg import Transform
    from geometry_msgs.msg import Twist
    from trajectory_msgs.msg import MultiDOFJointTrajectory
    from trajectory_msgs.msg import MultiDOFJointTrajectoryPoint

    msg = MultiDOFJointTrajectory()
    msg.header.frame_id = 'odom'
    msg.joint_names = ['base_link']
    tf = Transform()
    tf.translation.x, tf.translation.y, tf.translation.z = START
    tf.rotation.w = 1.0
    point = MultiDOFJointTrajectoryPoint()
    point.transforms = [tf]
    point.velocities = [Twist()]
    point.accelerations = [Twist()]
    msg.points = [point]
    return msg


def _fly(context, executor, bag, plant_overrides=None):
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.qos import QoSProfile
    from rclpy.qos import ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from trajectory_msgs.msg import MultiDOFJointTrajectory

    from uuv_smc.nodes.bag_recorder import BagRecorder
    from uuv_smc.nodes.common import LATCHED_QOS
    from uuv_smc.nodes.plant_simulator import PlantSimulator
    from uuv_smc.nodes.smc_controller import SmcController
    from uuv_smc.nodes.state_estimator import StateEstimator

    sim = {'use_sim_time': True}
    common = {'context': context, 'start_parameter_services': False}
    recorder = BagRecorder(cli_args=node_arguments(None, dict(
        sim, output=str(bag), topics=['ground_truth', 'odom', 'cmd_wrench', 'trajectory'])),
        **common)
    estimator = StateEstimator(cli_args=node_arguments(None, dict(
        sim, mode='lockstep', vehicle_config='rexrov')), **common)
    controller = SmcController(cli_args=node_arguments(
        'smc_rexrov', dict(sim, odom_reliability='reliable')), **common)
    user = rclpy.create_node('navigation_user', context=context)
    clock = {'t': 0.0}
    user.create_subscription(
        Clock, '/clock', lambda msg: clock.__setitem__(
            't', msg.clock.sec + 1e-9 * msg.clock.nanosec),
        QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    nodes = [recorder, estimator, controller, user]
    for node in nodes:
        executor.add_node(node)
    user.create_publisher(MultiDOFJointTrajectory, 'trajectory', LATCHED_QOS).publish(
        _hold_message())
    assert spin_until(executor, lambda: controller.trajectories_accepted == 1, 30.0)
    # ground_truth is not a contract topic: the recorder learns its type from a publisher
    # in the graph; a stand-in one until the recorder has subscribed (the simulator
    # waits for that subscription before its first step). Its graph poll runs on the
    # simulated clock, which stands still until the simulator starts: poll here.
    stand_in = user.create_publisher(Odometry, 'ground_truth', 10)
    assert spin_until(executor, lambda: recorder.poll_graph() or any(
        s.topic_name == '/ground_truth' for s in recorder.subscriptions), 30.0)
    user.destroy_publisher(stand_in)
    # The simulator's odom is remapped to ground_truth, and so are its wait entries: the
    # /odom subscribers (controller, recorder) listen to the estimator, not to it.
    wait = [e for e in subscriber_counts(nodes) if not e.startswith('/odom:')]
    plant_args = node_arguments('plant_rexrov', {
        'mode': 'lockstep', 'seed': 5, 'initial.position': list(START),
        'odom_rate': RATE, 'sensors.enabled': True,
        'lockstep.wait_for_subscribers': wait + ['/odom:1'], **(plant_overrides or {})})
    plant = PlantSimulator(cli_args=plant_args + ['-r', 'odom:=ground_truth'], **common)
    executor.add_node(plant)
    spin_until(executor, lambda: clock['t'] >= DURATION, 120.0, 0.05)
    controller.on_shutdown()
    recorder.on_shutdown()
    return clock['t'], plant, estimator


def _evaluate(capsys, tmp_path, bag, *argv):
    out = tmp_path / 'eval.json'
    code = evaluate_bag.main([str(bag), *argv, '--json', str(out), '--no-progress'])
    err = capsys.readouterr().err
    assert code == 0, err
    return json.loads(out.read_text())[0]


def test_controller_flies_on_the_estimator_and_the_bag_shows_both_errors(
        ros_context, executor, tmp_path, capsys):
    bag = tmp_path / 'bag'
    reached, plant, estimator = _fly(ros_context, executor, bag)
    assert reached >= DURATION, f'simulated clock reached only {reached:.1f} s'
    assert plant.timeouts == 0
    truth = read_bag(bag, odom_topic='ground_truth').odom
    est = read_bag(bag, odom_topic='odom').odom
    # one estimate per simulation step, stamped like it (the lockstep contract)
    n = len(truth.t)
    assert n >= 0.95 * RATE * DURATION
    common = min(n, len(est.t))
    assert abs(len(est.t) - n) <= 1
    np.testing.assert_array_equal(est.t[:common], truth.t[:common])
    for arr in (est.p, est.q, est.nu):
        assert np.all(np.isfinite(arr))
    np.testing.assert_allclose(truth.p[0], START, rtol=0.0, atol=1e-3)
    # Measured (seed 5): the true pose holds the start within 0.39 m RMS (0.57 m max), the
    # estimate is 0.38 m RMS (0.51 m max) from the truth: the first USBL fixes (0.5 m) put
    # it there and the controller follows its estimate, so both errors are the navigation
    # error (the controller's own share is the difference).
    tracking = _evaluate(capsys, tmp_path, bag, '--odom-topic', 'ground_truth',
                         '--trajectory-topic', 'trajectory')
    assert tracking['position_rmse_m'] < 0.8, tracking['position_rmse_m']
    assert tracking['position_max_m'] < 1.5, tracking['position_max_m']
    assert tracking['attitude_max_deg'] < 3.0, tracking['attitude_max_deg']
    # the estimator's error against the ground truth (an Odometry reference)
    nav = _evaluate(capsys, tmp_path, bag, '--odom-topic', 'odom',
                    '--trajectory-topic', 'ground_truth')
    assert 1e-3 < nav['position_rmse_m'] < 0.8, nav['position_rmse_m']
    assert nav['attitude_rmse_deg'] < 2.0, nav['attitude_rmse_deg']
    assert abs(tracking['position_rmse_m'] - nav['position_rmse_m']) < 0.1
    assert estimator.published >= n - 1 and estimator.output_refused == 0


def test_the_water_track_through_the_nodes_gives_the_current(ros_context, executor, tmp_path):
    # The same stack in a steady 0.22 m/s current (ENU 0.2 east, 0.1 north) with the DVL's
    # water track on: the estimator's current, world NED, within 20 % of the simulated one
    # after 8 s of station keeping (issue 20's goal; the core loop's 40 s runs hold it on
    # both vehicles, docs/estimation.md "The water track").
    reached, plant, estimator = _fly(ros_context, executor, tmp_path / 'bag', {
        'current.mean': [0.2, 0.1, 0.0], 'sensors.water_track.enabled': True})
    assert reached >= DURATION and plant.timeouts == 0
    # 2 Hz; the samples of t = 0 come before the step's AHRS sample (imu last) and wait
    # for an attitude (attitude_unknown), none is gated
    counts = estimator.estimator.counters['water_track']
    assert counts['accepted'] >= 2 * (DURATION - 1.0), counts
    assert set(estimator.estimator.rejections['water_track']) <= {'attitude_unknown'}
    current = estimator.estimator.estimate(estimator.estimator.t).disturbance
    truth = np.array([0.1, 0.2, 0.0])                  # NED: north, east, down
    assert np.linalg.norm(current - truth) < 0.2 * np.linalg.norm(truth), current
