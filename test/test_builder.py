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
The one controller builder: the node and the offline replay build the same controller.

For each shipped ``config/smc_*.yaml`` (and each controller type) an in-process
``smc_controller`` node and :class:`uuv_smc.tools.evaluate_bag.Replay` are built from
the same file and fed the same odometry and trajectory messages; their wrenches must be
identical (exact equality: both run the same core code on the same decoded numbers).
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
from trajectory_msgs.msg import MultiDOFJointTrajectory

from uuv_smc.core.config import config_dir
from uuv_smc.core.config import read_ros_params
from uuv_smc.core.control.builder import build_controller
from uuv_smc.core.control.builder import nominal_vehicle
from uuv_smc.core.errors import ControllerConfigError
from uuv_smc.core.errors import VehicleConfigError
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.core.model.vehicle_overrides import VEHICLE_PARAMETERS
from uuv_smc.core.model.vehicle_overrides import vehicle_parameters
from uuv_smc.core.simulation.closed_loop import AnalyticHelix
from uuv_smc.core.trajectory.sampled import SampledTrajectory
from uuv_smc.nodes import conversions
from uuv_smc.nodes.common import FrameConfig
from uuv_smc.nodes.common import LATCHED_QOS
from uuv_smc.nodes.smc_controller import SmcController
from uuv_smc.tools.evaluate_bag import Replay
import yaml

FRAMES = FrameConfig('enu_flu', 'odom', 'base_link')
RELIABLE = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
SHIPPED = sorted(p.name for p in config_dir().glob('smc_*.yaml'))
N_ODOM = 120
ODOM_T0_NS = 1_000_000_000
ODOM_DT_NS = 20_000_000
#: (odometry index before which it is sent, plan start (s), position offset (m)):
#: the first plan; a republication of it from later (continues: integral kept); a plan
#: 0.5 m away (jumps: integral reset).
PLANS = ((0, 1.0, 0.0), (40, 1.6, 0.0), (80, 2.4, 0.5))


def _plan_msg(t0, offset):
    """Return a trajectory message of the analytic helix from ``t0`` for 4 s."""
    ref = AnalyticHelix(radius=1.5, period=30.0)
    tfs = np.arange(0.0, 4.0, 0.1)
    samples = [ref.sample(t0 + s) for s in tfs]
    arr = {k: np.array([getattr(d, k) for d in samples])
           for k in ('p', 'q', 'v', 'w', 'a', 'alpha')}
    arr['p'] = arr['p'] + np.array([offset, 0.0, 0.0])
    return conversions.make_trajectory_msg(
        int(round(t0 * 1e9)), tfs, arr['p'], arr['q'], arr['v'], arr['w'], arr['a'],
        arr['alpha'], FRAMES)


def _odometry_msgs():
    """Return odometry messages of a vehicle near the helix (seeded perturbation)."""
    ref = AnalyticHelix(radius=1.5, period=30.0)
    rng = np.random.default_rng(12)
    msgs = []
    for k in range(N_ODOM):
        t_ns = ODOM_T0_NS + k * ODOM_DT_NS
        d = ref.sample(t_ns * 1e-9)
        p = d.p + rng.normal(scale=0.05, size=3)
        q = d.q + rng.normal(scale=0.01, size=4)
        q = q / np.linalg.norm(q)
        nu = rng.normal(scale=0.1, size=6)
        msgs.append(conversions.fill_odometry(Odometry(), t_ns, p, q, nu, FRAMES))
    return msgs


class Feeder(Node):
    """Publish the recorded input and record every wrench the controller answers."""

    def __init__(self, context):
        super().__init__('feeder', context=context)
        self.odom_pub = self.create_publisher(Odometry, 'odom', RELIABLE)
        self.traj_pub = self.create_publisher(MultiDOFJointTrajectory, 'trajectory',
                                              LATCHED_QOS)
        self.wrenches = []
        self.create_subscription(WrenchStamped, 'cmd_wrench', self.wrenches.append, RELIABLE)


def _node_wrenches(ros_context, executor, params, controller_type, odometry, plans):
    overrides = dict(params, controller_type=controller_type, odom_timeout=3600.0)
    node = SmcController(context=ros_context, parameter_overrides=[
        Parameter(k, value=v) for k, v in overrides.items()])
    feeder = Feeder(ros_context)
    executor.add_node(node)
    executor.add_node(feeder)
    assert spin_until(executor, lambda: feeder.odom_pub.get_subscription_count() > 0
                      and feeder.traj_pub.get_subscription_count() > 0
                      and feeder.count_publishers('cmd_wrench') > 0, 10.0)
    plan_at = dict(plans)
    for k, msg in enumerate(odometry):
        if k in plan_at:
            accepted = node.trajectories_accepted
            feeder.traj_pub.publish(plan_at[k])
            assert spin_until(executor, lambda: node.trajectories_accepted > accepted, 10.0)
        feeder.odom_pub.publish(msg)
        assert spin_until(executor, lambda: len(feeder.wrenches) > k, 10.0), \
            f'no wrench for odometry #{k}'
    assert node.trajectories_rejected == 0
    assert sum(node.dropped.values()) == 0
    stamps = [conversions.stamp_to_ns(w.header.stamp) for w in feeder.wrenches]
    assert stamps == [conversions.stamp_to_ns(m.header.stamp) for m in odometry]
    return np.array([conversions.wrench_to_array(w, FRAMES)[1] for w in feeder.wrenches])


def _replay_wrenches(path, controller_type, odometry, plans):
    """Run :class:`Replay` on the same messages, decoded as the node decodes them."""
    states = [conversions.odometry_to_state(m, FRAMES) for m in odometry]
    t = np.array([t_ns * 1e-9 for t_ns, _, _, _ in states])
    p, q, nu = (np.array([s[i] for s in states]) for i in (1, 2, 3))
    trajectories = []
    for _, msg in plans:
        arr = conversions.trajectory_to_arrays(msg, FRAMES)
        trajectories.append(SampledTrajectory(arr['t'], arr['p'], arr['q'], arr['v'],
                                              arr['w'], arr['a'], arr['alpha']))
    starts = [k for k, _ in plans]
    index = np.searchsorted(starts, np.arange(len(odometry)), side='right') - 1
    samples = [trajectories[i].sample(tk) for i, tk in zip(index, t)]
    desired = {key: np.array([getattr(d, key) for d in samples])
               for key in ('p', 'q', 'v', 'w', 'a', 'alpha')}
    replay = Replay(path, controller_type)
    return replay(t, p, q, nu, desired, index, trajectories)


def _params_file(tmp_path, name):
    """Return the path of a test case's parameter file and its flat parameters."""
    if name != 'vehicle_overrides':
        path = config_dir() / name
        return path, read_ros_params(path)
    # A file with vehicle.* overrides of the nominal model (a full 6x6 damping matrix).
    damping = np.diag([5.0, 6.0, 7.0, 0.5, 0.6, 0.7])
    damping[0, 4] = damping[4, 0] = 0.3
    doc = {'/**': {'ros__parameters': {
        'vehicle_config': 'bluerov2_heavy', 'controller_type': 'smc',
        'vehicle': {'mass': 12.5, 'inertia': [0.3, 0.3, 0.4],
                    'linear_damping': damping.ravel().tolist(),
                    'quadratic_damping': [20.0, 30.0, 40.0, 1.0, 1.0, 1.0]},
        'smc': {'robust_term': 'saturation', 'rho': [0.5, 0.5, 0.5, 0.2, 0.2, 0.2]}}}}
    path = tmp_path / 'smc_overrides.yaml'
    path.write_text(yaml.safe_dump(doc), encoding='utf-8')
    return path, read_ros_params(path)


@pytest.mark.parametrize('controller_type', ['smc', 'inverse_dynamics', 'pid'])
@pytest.mark.parametrize('name', SHIPPED + ['vehicle_overrides'])
def test_node_and_replay_give_identical_wrenches(ros_context, executor, tmp_path, name,
                                                 controller_type):
    assert len(SHIPPED) >= 2, 'no shipped controller files found'
    path, params = _params_file(tmp_path, name)
    odometry = _odometry_msgs()
    plans = [(k, _plan_msg(t0, offset)) for k, t0, offset in PLANS]
    node_tau = _node_wrenches(ros_context, executor, params, controller_type, odometry,
                              plans)
    replay_tau = _replay_wrenches(path, controller_type, odometry, plans)
    assert node_tau.shape == replay_tau.shape == (N_ODOM, 6)
    assert np.all(np.abs(replay_tau) > 0.0, axis=1).any(), 'the wrenches are trivial'
    np.testing.assert_array_equal(node_tau, replay_tau)


def test_jumping_plan_resets_the_integral_in_both():
    # The comparison above is only meaningful if the plan schedule exercises the
    # integral-reset rule: without the reset (every plan continuing) the replay differs.
    path = config_dir() / SHIPPED[0]
    odometry = _odometry_msgs()
    plans = [(k, _plan_msg(t0, offset)) for k, t0, offset in PLANS]
    reset = _replay_wrenches(path, 'pid', odometry, plans)
    kept = _replay_wrenches(path, 'pid', odometry, plans[:2] + [
        (PLANS[2][0], _plan_msg(PLANS[2][1], 0.0))])
    k = PLANS[2][0]
    np.testing.assert_array_equal(reset[:k], kept[:k])
    assert np.max(np.abs(reset[k:] - kept[k:])) > 1e-3


def test_builder_applies_vehicle_overrides_and_limits():
    built = build_controller({'vehicle_config': 'bluerov2_heavy', 'vehicle.mass': 12.5,
                              'vehicle.inertia': [0.3, 0.3, 0.4], 'smc.k': 1.0})
    base = load_vehicle('bluerov2_heavy')
    assert built.controller_type == 'smc'
    assert built.vehicle.mass == 12.5
    np.testing.assert_allclose(np.diag(built.vehicle.inertia), [0.3, 0.3, 0.4], rtol=0.0)
    np.testing.assert_allclose(built.controller.nominal.M, built.vehicle.M, rtol=0.0)
    np.testing.assert_allclose(built.wrench_limits, built.allocator.wrench_limits, rtol=0.0)
    assert built.controller.gains['k'] == [1.0] * 6
    assert nominal_vehicle({}).name == base.name


def test_vehicle_parameters_round_trip():
    vehicle = load_vehicle('rexrov')
    values = vehicle_parameters(vehicle)
    assert set(values) == set(VEHICLE_PARAMETERS)
    rebuilt = build_controller({'vehicle_config': 'rexrov', **{
        'vehicle.' + k: v for k, v in values.items()}}).vehicle
    for name in VEHICLE_PARAMETERS:
        np.testing.assert_allclose(getattr(rebuilt, name), getattr(vehicle, name),
                                   rtol=0.0, atol=0.0, err_msg=name)


@pytest.mark.parametrize('params, error, match', [
    ({'controller_type': 'lqr'}, ControllerConfigError, 'controller_type'),
    ({'smc.k': -1.0}, ControllerConfigError, 'smc.k'),
    ({'vehicle.r_g': [0.0, 0.0, 0.05]}, VehicleConfigError, 'vehicle.r_g'),
    ({'vehicle.inertia': [1.0, 2.0]}, VehicleConfigError, 'vehicle.inertia'),
    ({'vehicle_config': 'no_such_vehicle'}, Exception, 'no_such_vehicle'),
])
def test_builder_refuses_invalid_parameters(params, error, match):
    with pytest.raises(error, match=match):
        build_controller(params)
