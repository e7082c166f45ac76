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
Run a closed-loop scenario in one process: simulator, controller, generator, recorder.

This is the launch-free equivalent of a launch file. All nodes share one rclpy
:class:`~rclpy.context.Context` (on its own domain id, discovery on localhost) and one
:class:`~rclpy.executors.SingleThreadedExecutor`; each node gets the same command-line
arguments a user would give ``ros2 run`` (``--ros-args --params-file F.yaml -p k:=v``), so
the shipped ``config/`` files are exercised exactly as on a robot. The simulator runs in
lockstep and publishes ``/clock``; the other nodes use simulated time. The run stops when
the simulated clock reaches the requested duration, then the bag is closed cleanly.

Used by the demo (``uuv_smc_demo``) and by the integration tests.
"""

from dataclasses import dataclass
from dataclasses import field
import math
import os
import signal
import time

from uuv_smc.core.config import read_ros_params
from uuv_smc.core.config import resolve_config
from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.geometry.rotations import quat_yaw
from uuv_smc.progress import ProgressBar


class ScenarioError(UuvSmcError):
    """A scenario could not run to its end (wall-clock timeout, a node failed to start)."""


@dataclass
class Scenario:
    """
    What to run: configuration files, overrides and the simulated duration.

    Attributes
    ----------
    duration : float
        Simulated seconds to run.
    plant_config, controller_config, trajectory_config : str
        Names in ``config/`` or paths of the ROS parameter files of the three nodes.
    controller_type : str or None
        Override of the controller's ``controller_type`` (``smc``, ``inverse_dynamics``,
        ``pid``); None keeps the file's choice.
    namespace : str
        ROS namespace for every node (topics are relative, so they move with it).
    plant_overrides, controller_overrides, trajectory_overrides, recorder_overrides : dict
        Extra ``name: value`` parameters (applied after the files, like ``-p``).
    storage : str
        Bag storage plugin, ``mcap`` or ``sqlite3``.
    estimator : str or None
        None: the controller flies on the simulator's ``odom``. ``'model_aided'`` or
        ``'kinematic'``: the simulator publishes its sensor topics (``sensors.enabled``) and
        its true state on ``plant_simulator/ground_truth`` (recorded), its ``odom`` is
        moved out of the way (to ``plant_odom``), and a ``state_estimator`` in lockstep
        with that ``propagation`` (on the controller file's ``vehicle_config``) publishes
        the ``odom`` the controller flies on (README, "Navigation").
    estimator_overrides : dict
        Extra ``state_estimator`` parameters.

    """

    duration: float = 60.0
    plant_config: str = 'plant_bluerov2_heavy'
    controller_config: str = 'smc_bluerov2_heavy'
    trajectory_config: str = 'trajectory_helix'
    controller_type: str = None
    namespace: str = ''
    plant_overrides: dict = field(default_factory=dict)
    controller_overrides: dict = field(default_factory=dict)
    trajectory_overrides: dict = field(default_factory=dict)
    recorder_overrides: dict = field(default_factory=dict)
    storage: str = 'mcap'
    estimator: str = None
    estimator_overrides: dict = field(default_factory=dict)


#: ``Scenario.estimator`` choices (None: no estimator).
ESTIMATORS = ('model_aided', 'kinematic')
#: Where a run with an estimator records the simulator's true state.
GROUND_TRUTH = 'plant_simulator/ground_truth'


def _param_text(value):
    """Format a Python value as the YAML of a ``-p name:=value`` argument."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_param_text(v) for v in value) + ']'
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return "'" + value.replace("'", "''") + "'"
    return str(value)


def node_arguments(config=None, overrides=None):
    """
    Return the ROS arguments of one node: ``--ros-args [--params-file F] [-p k:=v ...]``.

    Parameters
    ----------
    config : str, optional
        A name in ``config/`` or a path; resolved with :func:`uuv_smc.core.config.resolve_config`.
    overrides : dict, optional
        Parameters set after the file.

    Returns
    -------
    list of str
        The arguments, for ``cli_args=`` of a node or a process command line.

    """
    args = ['--ros-args']
    if config:
        args += ['--params-file', str(resolve_config(config))]
    for name, value in (overrides or {}).items():
        args += ['-p', f'{name}:={_param_text(value)}']
    return args


def subscriber_counts(nodes):
    """
    Return the plant's ``lockstep.wait_for_subscribers`` entries for the given nodes.

    Parameters
    ----------
    nodes : iterable of rclpy.node.Node
        The nodes whose subscriptions the simulator must see before its first step.

    Returns
    -------
    list of str
        ``topic:count`` per subscribed topic (absolute names, sorted).

    """
    counts = {}
    for node in nodes:
        for sub in node.subscriptions:
            counts[sub.topic_name] = counts.get(sub.topic_name, 0) + 1
    return [f'{topic}:{n}' for topic, n in sorted(counts.items())]


def plant_start(plant_config, plant_overrides=None):
    """
    Return trajectory_generator overrides that start its plan at the simulator's pose.

    Parameters
    ----------
    plant_config : str
        The simulator's parameter file (name in ``config/`` or path).
    plant_overrides : dict, optional
        Simulator parameters given after the file.

    Returns
    -------
    dict
        ``start.position`` and ``start.yaw`` from the simulator's ``initial.position``
        and ``initial.orientation`` (roll, pitch, yaw or quaternion x, y, z, w), in the
        same frame convention.

    """
    params = read_ros_params(resolve_config(plant_config), 'plant_simulator')
    params.update(plant_overrides or {})
    position = [float(v) for v in params.get('initial.position', (0.0, 0.0, 0.0))]
    ori = [float(v) for v in params.get('initial.orientation', (0.0, 0.0, 0.0))]
    if len(ori) == 4:
        x, y, z, w = ori
        yaw = quat_yaw((w, x, y, z))
    else:
        yaw = ori[2]
    return {'start.position': position, 'start.yaw': yaw}


def _subscribe_ground_truth(recorder, node, executor, timeout=30.0):
    """
    Have ``recorder`` subscribe to the simulator's ground truth before the simulator exists.

    The topic is not a contract topic: the recorder learns its type from a publisher in the
    graph. A stand-in publisher on ``node`` holds it there until the recorder has polled
    the graph and subscribed (its poll timer runs on the simulated clock, which stands
    still until the simulator starts: polled here), so the simulator's lockstep waits for
    that subscription and the bag holds the truth from the first step.
    """
    from nav_msgs.msg import Odometry

    stand_in = node.create_publisher(Odometry, GROUND_TRUTH, 10)
    name = stand_in.topic_name
    try:
        deadline = time.monotonic() + timeout
        while not any(s.topic_name == name for s in recorder.subscriptions):
            if time.monotonic() > deadline:
                raise ScenarioError(f'the recorder did not subscribe to {name} within '
                                    f'{timeout:.0f} s')
            recorder.poll_graph()
            executor.spin_once(timeout_sec=0.05)
    finally:
        node.destroy_publisher(stand_in)


def _simulated(done, total, elapsed):
    """Progress detail of a scenario: simulated seconds and the real-time factor."""
    rtf = done / elapsed if elapsed > 0 else 0.0
    return f'{done:6.1f}/{total:.0f} s simulated, {rtf:5.1f}x real time'


EXECUTORS = ('single_threaded', 'events')


def run_scenario(scenario, bag_dir, *, domain_id=None, label='run', progress=True,
                 wall_timeout=None, executor='single_threaded'):
    """
    Run ``scenario`` in lockstep and record it to ``bag_dir``.

    Parameters
    ----------
    scenario : Scenario
        What to run.
    bag_dir : str or os.PathLike
        Bag directory to create (must not exist).
    domain_id : int, optional
        ROS domain id of the run; default ``ROS_DOMAIN_ID`` or 0.
    label : str
        Name shown in the progress line.
    progress : bool
        Print a progress line on stderr.
    wall_timeout : float, optional
        Give up (:class:`ScenarioError`) after this many wall seconds; default
        ``60 + 10 * duration``.
    executor : str
        ``'single_threaded'`` (rclpy's :class:`SingleThreadedExecutor`) or ``'events'``
        (rclpy's experimental C++ ``EventsExecutor``: about twice the speed here, same
        results -- the closed loop is deterministic either way).

    Returns
    -------
    dict
        ``bag`` (path), ``sim_time`` (s reached), ``wall_time`` (s), ``real_time_factor``,
        ``interrupted`` (True if SIGINT/SIGTERM stopped the run early), ``lockstep_timeouts``
        (steps the simulator took without their answer, after ``lockstep_timeout``: a run
        with none is the deterministic one).

    """
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile
    from rclpy.qos import ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    from rosgraph_msgs.msg import Clock

    from uuv_smc.nodes.bag_recorder import BagRecorder
    from uuv_smc.nodes.bag_recorder import DEFAULT_TOPICS
    from uuv_smc.nodes.plant_simulator import PlantSimulator
    from uuv_smc.nodes.smc_controller import SmcController
    from uuv_smc.nodes.state_estimator import StateEstimator
    from uuv_smc.nodes.trajectory_generator import TrajectoryGenerator

    if executor not in EXECUTORS:
        raise ScenarioError(f'executor must be one of {EXECUTORS}, got {executor!r}')
    if scenario.estimator is not None and scenario.estimator not in ESTIMATORS:
        raise ScenarioError(f'estimator must be None or one of {ESTIMATORS}, got '
                            f'{scenario.estimator!r}')
    if domain_id is None:
        domain_id = int(os.environ.get('ROS_DOMAIN_ID', '0'))
    if wall_timeout is None:
        wall_timeout = 60.0 + 10.0 * scenario.duration
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

    # Lockstep needs every odometry message answered: a reliable odometry link (the
    # controller's default, best effort, suits a real vehicle's sensor-data publisher).
    controller_overrides = dict({'odom_reliability': 'reliable'},
                                **scenario.controller_overrides)
    if scenario.controller_type:
        controller_overrides['controller_type'] = scenario.controller_type
    sim = {'use_sim_time': True}
    recorder_overrides = dict(sim, output=os.fspath(bag_dir), storage=scenario.storage)
    plant_overrides = dict({'mode': 'lockstep'}, **scenario.plant_overrides)
    plant_remap = []
    if scenario.estimator:
        recorder_overrides['topics'] = list(DEFAULT_TOPICS) + [GROUND_TRUTH]
        plant_overrides = dict({'sensors.enabled': True, 'publish_ground_truth': True},
                               **plant_overrides)
        plant_remap = ['-r', 'odom:=plant_odom']
    recorder_overrides.update(scenario.recorder_overrides)

    context = Context()
    rclpy.init(context=context, domain_id=domain_id,
               signal_handler_options=SignalHandlerOptions.NO)
    stop = {'signal': None}

    def on_signal(signum, frame):
        stop['signal'] = signum

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    if executor == 'events':
        from rclpy.experimental import EventsExecutor
        executor = EventsExecutor(context=context)
    else:
        executor = SingleThreadedExecutor(context=context)
    nodes = []
    clock = {'t': 0.0}
    try:
        common = {'context': context, 'namespace': scenario.namespace,
                  'start_parameter_services': False}
        # The recorder and the controller come up before the simulator starts stepping.
        recorder = BagRecorder(cli_args=node_arguments(None, recorder_overrides), **common)
        nodes.append(recorder)
        # A plan starting at t = 0 (latched: the run does not depend on when /clock
        # arrives) from the pose the simulator starts in.
        trajectory_overrides = dict(sim, start_time=0.0)
        trajectory_overrides.update(plant_start(scenario.plant_config, plant_overrides))
        trajectory_overrides.update(scenario.trajectory_overrides)
        nodes.append(TrajectoryGenerator(cli_args=node_arguments(
            scenario.trajectory_config, trajectory_overrides), **common))
        if scenario.estimator:
            nominal = read_ros_params(resolve_config(scenario.controller_config),
                                      'smc_controller').get('vehicle_config')
            estimator_overrides = dict(sim, mode='lockstep', propagation=scenario.estimator)
            if nominal:
                estimator_overrides['vehicle_config'] = nominal
            estimator_overrides.update(scenario.estimator_overrides)
            nodes.append(StateEstimator(cli_args=node_arguments(None, estimator_overrides),
                                        **common))
        controller = SmcController(cli_args=node_arguments(
            scenario.controller_config, dict(sim, **controller_overrides)), **common)
        nodes.append(controller)
        monitor = rclpy.create_node('scenario_monitor', context=context,
                                    namespace=scenario.namespace)
        nodes.append(monitor)
        monitor.create_subscription(
            Clock, '/clock', lambda msg: clock.__setitem__(
                't', msg.clock.sec + 1e-9 * msg.clock.nanosec),
            QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        for node in nodes:
            executor.add_node(node)
        # The simulator starts stepping once the controller holds the plan (determinism).
        start = time.monotonic()
        while controller.trajectories_accepted == 0 and stop['signal'] is None:
            if time.monotonic() - start > 30.0:
                raise ScenarioError('the controller received no trajectory within 30 s')
            executor.spin_once(timeout_sec=0.05)
        if GROUND_TRUTH in recorder_overrides.get('topics', ()):
            _subscribe_ground_truth(recorder, monitor, executor)
        wait = subscriber_counts(nodes)
        if scenario.estimator:
            # the simulator's odometry is remapped, and so are its wait entries: the odom
            # subscribers listen to the estimator
            wait = [e for e in wait if not e.split(':')[0].endswith('/odom')]
        # Lockstep starts only once every subscription of the other nodes is matched (the
        # recorder's included), so the bag holds the run from its first step.
        plant_overrides.setdefault('lockstep.wait_for_subscribers', wait)
        plant = PlantSimulator(cli_args=node_arguments(scenario.plant_config, plant_overrides)
                               + plant_remap, **common)
        nodes.append(plant)
        executor.add_node(plant)
        bar = ProgressBar(label, scenario.duration, detail=_simulated, period=1.0,
                          enabled=progress)
        start = time.monotonic()
        while clock['t'] < scenario.duration and stop['signal'] is None:
            if time.monotonic() - start > wall_timeout:
                raise ScenarioError(
                    f'scenario {label!r} reached only {clock["t"]:.1f} of '
                    f'{scenario.duration:.1f} simulated s in {wall_timeout:.0f} wall s')
            executor.spin_once(timeout_sec=0.05)
            bar.update(clock['t'])
        wall = time.monotonic() - start
        bar.update(clock['t'], force=True)
        controller.on_shutdown()
        recorder.on_shutdown()
        return {'bag': os.fspath(bag_dir), 'sim_time': clock['t'], 'wall_time': wall,
                'real_time_factor': clock['t'] / wall if wall > 0 else math.inf,
                'interrupted': stop['signal'] is not None,
                'lockstep_timeouts': plant.timeouts}
    finally:
        added = set(executor.get_nodes())
        for node in nodes:
            if node in added:
                executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        context.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
