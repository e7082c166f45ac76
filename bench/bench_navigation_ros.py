#!/usr/bin/env python3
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
Navigation benchmark through the ROS stack: the nodes in lockstep, recorded and evaluated.

The real nodes on one executor per run (its own rclpy context and domain id, discovery on
localhost): plant_simulator in lockstep with the shipped plant file, trajectory_generator
(the shipped helix, or a hold at the start pose for station keeping), smc_controller with
the shipped gains, bag_recorder, and in configurations ``b`` and ``c`` state_estimator in
lockstep in front of the controller. Configurations, as in ``bench_navigation.py``:

* ``a``: the simulator's odometry with the robustness scenario's white noise (5 mm,
  0.5 deg, 0.01 m/s, 1 deg/s);
* ``b``: the simulator's sensor suite (``sensors.enabled``, the datasheet defaults) and
  state_estimator, model-aided, on the controller's nominal vehicle;
* ``c``: the same sensors and state_estimator with ``propagation: kinematic`` (constant
  velocity, no model, no command: the model of robot_localization's EKF, here our node).

Helix and station keeping, both vehicles, calm water and the robustness current (0.3 m/s
mean plus Gauss-Markov), plus the helix with the DVL lost from 20 to 25 s (b, c). Each bag
is evaluated with ``evaluate_bag``: the true tracking error (``plant_simulator/
ground_truth`` against ``trajectory``) and the estimate's error (``odom`` against the
ground truth), both after ``--settle`` s, and the chattering.

Usage: ``.venv/bin/python bench/bench_navigation_ros.py [--duration 40] [--jobs 2]``.
"""

import argparse
from concurrent.futures import ProcessPoolExecutor
import contextlib
import io
import json
import math
import multiprocessing
import os
import shutil
import tempfile
import time

VEHICLES = {'bluerov2_heavy': ('plant_bluerov2_heavy', 'smc_bluerov2_heavy'),
            'rexrov': ('plant_rexrov', 'smc_rexrov')}
SCENARIOS = {'helix': 'trajectory_helix', 'station': 'trajectory_hold'}
CONTROLLERS = ('smc', 'pid')
RATE = 50.0
GROUND_TRUTH = 'plant_simulator/ground_truth'
#: The robustness scenario's odometry noise and current (closed_loop.ROBUSTNESS_*), in the
#: shipped files' ENU convention (the current's mean is north-east, symmetric in x and y).
NOISE = {'noise.position_sigma': 0.005, 'noise.orientation_sigma': math.radians(0.5),
         'noise.linear_velocity_sigma': 0.01,
         'noise.angular_velocity_sigma': math.radians(1.0)}
CURRENT = {'current.mean': [0.3 / math.sqrt(2.0), 0.3 / math.sqrt(2.0), 0.0],
           'current.sigma': [0.03, 0.03, 0.01], 'current.time_constant': 20.0}


def _fly(job, bag):
    """Run one closed loop through the nodes into ``bag``; return the simulated time."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile
    from rclpy.qos import ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock

    from uuv_smc.core.config import read_ros_params
    from uuv_smc.core.config import resolve_config
    from uuv_smc.nodes.bag_recorder import BagRecorder
    from uuv_smc.nodes.plant_simulator import PlantSimulator
    from uuv_smc.nodes.smc_controller import SmcController
    from uuv_smc.nodes.state_estimator import StateEstimator
    from uuv_smc.nodes.trajectory_generator import TrajectoryGenerator
    from uuv_smc.tools.scenario import node_arguments
    from uuv_smc.tools.scenario import plant_start
    from uuv_smc.tools.scenario import subscriber_counts

    plant_cfg, ctrl_cfg = VEHICLES[job['vehicle']]
    sensed = job['config'] in ('b', 'c')
    context = Context()
    rclpy.init(context=context, domain_id=job['domain_id'],
               signal_handler_options=SignalHandlerOptions.NO)
    executor = SingleThreadedExecutor(context=context)
    sim = {'use_sim_time': True}
    common = {'context': context, 'start_parameter_services': False}
    nodes = []
    clock = {'t': 0.0}
    try:
        nodes.append(BagRecorder(cli_args=node_arguments(None, dict(
            sim, output=str(bag),
            topics=[GROUND_TRUTH, 'odom', 'cmd_wrench', 'trajectory'])), **common))
        start = plant_start(plant_cfg)
        trajectory = dict(sim, start_time=0.0, **start)
        if job['scenario'] == 'station':
            trajectory['hold.position'] = start['start.position']
            trajectory['hold.yaw'] = [start['start.yaw']]
        nodes.append(TrajectoryGenerator(cli_args=node_arguments(
            SCENARIOS[job['scenario']], trajectory), **common))
        if sensed:
            nominal = read_ros_params(resolve_config(ctrl_cfg), 'smc_controller')
            nodes.append(StateEstimator(cli_args=node_arguments(None, dict(
                sim, mode='lockstep', vehicle_config=nominal['vehicle_config'],
                propagation='model_aided' if job['config'] == 'b' else 'kinematic')),
                **common))
        controller = SmcController(cli_args=node_arguments(ctrl_cfg, dict(
            sim, odom_reliability='reliable', controller_type=job['controller'])), **common)
        nodes.append(controller)
        user = rclpy.create_node('navigation_bench', context=context)
        nodes.append(user)
        user.create_subscription(
            Clock, '/clock', lambda msg: clock.__setitem__(
                't', msg.clock.sec + 1e-9 * msg.clock.nanosec),
            QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        for node in nodes:
            executor.add_node(node)
        deadline = time.monotonic() + 30.0
        while controller.trajectories_accepted == 0 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        # the recorder learns the ground truth's type from a publisher in the graph: a
        # stand-in until it has subscribed (the simulator is created after it)
        recorder = nodes[0]
        stand_in = user.create_publisher(Odometry, GROUND_TRUTH, 10)
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline and not any(
                s.topic_name == '/' + GROUND_TRUTH for s in recorder.subscriptions):
            recorder._poll_graph()
            executor.spin_once(timeout_sec=0.05)
        user.destroy_publisher(stand_in)
        wait = subscriber_counts(nodes)
        plant = dict({'mode': 'lockstep', 'seed': job['seed'], 'odom_rate': RATE,
                      'publish_ground_truth': True}, **(CURRENT if job['current'] else {}))
        remap = []
        if sensed:
            # the simulator's odometry is moved out of the way: odom is the estimator's
            plant['sensors.enabled'] = True
            if job['dropout']:
                plant['sensors.dvl.dropouts'] = list(job['dropout'])
            wait = [e for e in wait if not e.startswith('/odom:')]
            remap = ['-r', 'odom:=plant_odom']
        else:
            plant.update(NOISE)
        plant['lockstep.wait_for_subscribers'] = wait
        sim_node = PlantSimulator(cli_args=node_arguments(plant_cfg, plant) + remap, **common)
        nodes.append(sim_node)
        executor.add_node(sim_node)
        deadline = time.monotonic() + 60.0 + 20.0 * job['duration']
        while clock['t'] < job['duration'] and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        controller.on_shutdown()
        recorder.on_shutdown()
        return clock['t']
    finally:
        for node in nodes:
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        context.try_shutdown()


def _evaluate(bag, odom_topic, trajectory_topic, settle):
    from uuv_smc.tools import evaluate_bag

    fd, out = tempfile.mkstemp(suffix='.json')
    os.close(fd)
    try:
        said = io.StringIO()
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
            code = evaluate_bag.main([str(bag), '--odom-topic', odom_topic, '--trajectory-topic',
                                      trajectory_topic, '--settle-time', str(settle),
                                      '--json', out, '--no-progress'])
        if code != 0:
            raise RuntimeError(f'evaluate_bag exited {code} on {bag}: '
                               f'{said.getvalue().strip()[-500:]}')
        with open(out) as fh:
            return json.load(fh)[0]
    finally:
        os.unlink(out)


def run_one(job):
    """Fly, record and evaluate one run; return its record."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    if 'domain_id' not in job:
        job = dict(job, domain_id=_DOMAIN['id'])
    work = tempfile.mkdtemp(prefix='nav_ros_')
    try:
        bag = os.path.join(work, 'bag')
        reached = _fly(job, bag)
        rec = dict(job, reached=reached)
        truth = _evaluate(bag, GROUND_TRUTH, 'trajectory', job['settle'])
        rec['position_rmse_m'] = truth['position_rmse_m']
        rec['chattering_mean'] = truth.get('chattering_mean', math.nan)
        if job['config'] != 'a':
            est = _evaluate(bag, 'odom', GROUND_TRUTH, job['settle'])
            rec['position_est_rmse_m'] = est['position_rmse_m']
        return rec
    finally:
        shutil.rmtree(work, ignore_errors=True)


def jobs(args):
    """Return the runs: vehicles x scenarios x water x controllers x configs, and dropouts."""
    out = []
    for vehicle in args.vehicles:
        for scenario in SCENARIOS:
            for current in (False, True):
                for ctrl in CONTROLLERS:
                    for config in ('a', 'b', 'c'):
                        out.append({'vehicle': vehicle, 'scenario': scenario,
                                    'current': current, 'controller': ctrl,
                                    'config': config, 'dropout': None})
        for ctrl in CONTROLLERS:
            for config in ('b', 'c'):
                out.append({'vehicle': vehicle, 'scenario': 'helix', 'current': False,
                            'controller': ctrl, 'config': config,
                            'dropout': (args.dropout_start,
                                        args.dropout_start + args.dropout)})
    for job in out:
        job.update(duration=args.duration, settle=args.settle, seed=args.seed)
    return out


#: The worker's own ROS domain id (set once per worker process by :func:`_worker_init`):
#: two lockstep stacks on one domain would answer each other's steps.
_DOMAIN = {'id': None}


def _worker_init(ids):
    _DOMAIN['id'] = ids.get()


def _f(x, fmt):
    return '-' if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, fmt)


def main():
    """Run the benchmark and print the table."""
    p = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    p.add_argument('--duration', type=float, default=40.0, help='simulated s per run')
    p.add_argument('--settle', type=float, default=10.0, help='metrics after this (s)')
    p.add_argument('--dropout-start', type=float, default=20.0, help='DVL dropout start (s)')
    p.add_argument('--dropout', type=float, default=5.0, help='DVL dropout length (s)')
    p.add_argument('--seed', type=int, default=1, help="the simulator's seed")
    p.add_argument('--jobs', type=int, default=2, help='runs at once (own domain ids)')
    p.add_argument('--vehicles', default=','.join(VEHICLES), help='comma-separated')
    p.add_argument('--json', help='also write the records here')
    args = p.parse_args()
    args.vehicles = [v for v in args.vehicles.split(',') if v]
    todo = jobs(args)
    start = time.monotonic()
    ctx = multiprocessing.get_context('spawn')
    ids = ctx.Queue()
    base = int(os.environ.get('ROS_DOMAIN_ID', '0'))
    for k in range(args.jobs):
        ids.put((base + 1 + k) % 101)
    with ProcessPoolExecutor(max_workers=args.jobs, mp_context=ctx,
                             initializer=_worker_init, initargs=(ids,)) as pool:
        records = list(pool.map(run_one, todo))
    print(f'navigation through the ROS stack: {args.duration:g} s per run at {RATE:g} Hz, '
          f'metrics after {args.settle:g} s, seed {args.seed}; {len(records)} runs in '
          f'{time.monotonic() - start:.0f} s wall\n')
    print('| vehicle | scenario | current | ctrl | config | true RMSE (m) | chattering '
          '| pos. est. RMSE (m) | simulated s |')
    print('|---|---|---|---|---|---|---|---|---|')
    for r in records:
        scenario = r['scenario'] + (' +DVL out' if r['dropout'] else '')
        print(f'| {r["vehicle"]} | {scenario} | {"0.3 m/s" if r["current"] else "calm"} '
              f'| {r["controller"]} | {r["config"]} | {_f(r["position_rmse_m"], ".4f")} '
              f'| {_f(r["chattering_mean"], ".2f")} '
              f'| {_f(r.get("position_est_rmse_m"), ".4f")} | {r["reached"]:.1f} |')
    if args.json:
        with open(args.json, 'w') as fh:
            json.dump(records, fh, indent=1)


if __name__ == '__main__':
    main()
