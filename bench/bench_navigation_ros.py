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

The real nodes on one executor per run (:func:`uuv_smc.tools.scenario.run_scenario`: its
own rclpy context and domain id, discovery on localhost): plant_simulator in lockstep with
the shipped plant file, trajectory_generator (the shipped helix, or a hold at the start
pose for station keeping), smc_controller with the shipped gains, bag_recorder, and in
configurations ``b`` and ``c`` state_estimator in lockstep in front of the controller
(``Scenario.estimator``). Configurations, as in ``bench_navigation.py``:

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
import json
import math
import multiprocessing
import os
import shutil
import tempfile
import time

from uuv_smc.tools.scenario import GROUND_TRUTH

VEHICLES = {'bluerov2_heavy': ('plant_bluerov2_heavy', 'smc_bluerov2_heavy'),
            'rexrov': ('plant_rexrov', 'smc_rexrov')}
SCENARIOS = {'helix': 'trajectory_helix', 'station': 'trajectory_hold'}
CONTROLLERS = ('smc', 'pid')
RATE = 50.0
#: The robustness scenario's odometry noise and current (closed_loop.ROBUSTNESS_*), in the
#: shipped files' ENU convention (the current's mean is north-east, symmetric in x and y).
NOISE = {'noise.position_sigma': 0.005, 'noise.orientation_sigma': math.radians(0.5),
         'noise.linear_velocity_sigma': 0.01,
         'noise.angular_velocity_sigma': math.radians(1.0)}
CURRENT = {'current.mean': [0.3 / math.sqrt(2.0), 0.3 / math.sqrt(2.0), 0.0],
           'current.sigma': [0.03, 0.03, 0.01], 'current.time_constant': 20.0}


def _fly(job, bag):
    """Fly one closed loop into ``bag``; return the simulated time and the lockstep timeouts."""
    from uuv_smc.tools.scenario import plant_start
    from uuv_smc.tools.scenario import run_scenario
    from uuv_smc.tools.scenario import Scenario

    plant_cfg, ctrl_cfg = VEHICLES[job['vehicle']]
    plant = dict({'seed': job['seed'], 'odom_rate': RATE},
                 **(CURRENT if job['current'] else {}))
    trajectory = {}
    if job['scenario'] == 'station':
        start = plant_start(plant_cfg)
        trajectory = {'hold.position': start['start.position'],
                      'hold.yaw': [start['start.yaw']]}
    estimator = {'a': None, 'b': 'model_aided', 'c': 'kinematic'}[job['config']]
    if estimator is None:
        plant.update(NOISE)
        plant['publish_ground_truth'] = True
        recorder = {'topics': [GROUND_TRUTH, 'odom', 'cmd_wrench', 'trajectory']}
    else:
        recorder = {}
        if job['dropout']:
            plant['sensors.dvl.dropouts'] = list(job['dropout'])
    scenario = Scenario(duration=job['duration'], plant_config=plant_cfg,
                        controller_config=ctrl_cfg,
                        trajectory_config=SCENARIOS[job['scenario']],
                        controller_type=job['controller'], plant_overrides=plant,
                        trajectory_overrides=trajectory, recorder_overrides=recorder,
                        estimator=estimator)
    run = run_scenario(scenario, bag, domain_id=job['domain_id'], progress=False)
    return run['sim_time'], run['lockstep_timeouts']


def _evaluate(bag, odom_topic, trajectory_topic, settle):
    """Return ``evaluate_bag``'s record of ``bag`` (its JSON entry) for the two topics."""
    from uuv_smc.bag.reader import read_bag
    from uuv_smc.tools import evaluate_bag

    data = read_bag(bag, odom_topic=odom_topic, trajectory_topic=trajectory_topic)
    return evaluate_bag.result_dict(evaluate_bag.evaluate(data, settle_time=settle))


def run_one(job):
    """Fly, record and evaluate one run; return its record."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    if 'domain_id' not in job:
        job = dict(job, domain_id=_DOMAIN['id'])
    work = tempfile.mkdtemp(prefix='nav_ros_')
    try:
        bag = os.path.join(work, 'bag')
        reached, timeouts = _fly(job, bag)
        rec = dict(job, reached=reached, timeouts=timeouts)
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
#: two lockstep stacks on one domain would answer each other's steps. Taken from 201-232,
#: above the test suite's 1-200, and locked in the suite's lock folder, so that neither
#: the tests nor another run of this benchmark can share it.
_DOMAIN = {'id': None, 'lock': None}
DOMAINS = range(201, 233)


def _worker_init():
    import fcntl

    folder = os.path.join(tempfile.gettempdir(), 'uuv_smc_ros_domains')
    os.makedirs(folder, exist_ok=True)
    for domain in DOMAINS:
        handle = open(os.path.join(folder, f'{domain}.lock'), 'w')
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        _DOMAIN.update(id=domain, lock=handle)   # held until the worker exits
        return
    raise RuntimeError('no free ROS domain id in 201-232')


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
    p.add_argument('--jobs', type=int, default=2,
                   help='runs at once (each worker on its own domain id, 201-232)')
    p.add_argument('--vehicles', default=','.join(VEHICLES), help='comma-separated')
    p.add_argument('--json', help='also write the records here')
    args = p.parse_args()
    args.vehicles = [v for v in args.vehicles.split(',') if v]
    todo = jobs(args)
    start = time.monotonic()
    ctx = multiprocessing.get_context('spawn')
    with ProcessPoolExecutor(max_workers=args.jobs, mp_context=ctx,
                             initializer=_worker_init) as pool:
        records = list(pool.map(run_one, todo))
    print(f'navigation through the ROS stack: {args.duration:g} s per run at {RATE:g} Hz, '
          f'metrics after {args.settle:g} s, seed {args.seed}; {len(records)} runs in '
          f'{time.monotonic() - start:.0f} s wall\n')
    print('| vehicle | scenario | current | ctrl | config | true RMSE (m) | chattering '
          '| pos. est. RMSE (m) | simulated s | lockstep timeouts |')
    print('|---|---|---|---|---|---|---|---|---|---|')
    for r in records:
        scenario = r['scenario'] + (' +DVL out' if r['dropout'] else '')
        print(f'| {r["vehicle"]} | {scenario} | {"0.3 m/s" if r["current"] else "calm"} '
              f'| {r["controller"]} | {r["config"]} | {_f(r["position_rmse_m"], ".4f")} '
              f'| {_f(r["chattering_mean"], ".2f")} '
              f'| {_f(r.get("position_est_rmse_m"), ".4f")} | {r["reached"]:.1f} '
              f'| {r["timeouts"]} |')
    if args.json:
        with open(args.json, 'w') as fh:
            json.dump(records, fh, indent=1)


if __name__ == '__main__':
    main()
