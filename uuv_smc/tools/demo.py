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
The main demo: closed loop in the lockstep simulator, recorded, evaluated and plotted.

``uuv_smc_demo`` runs the BlueROV2 Heavy simulator (with ocean current and odometry
noise) against the sliding mode controller, whose nominal model is the *other* published
parameter set (Wu 2018) so the robustness is real, on a helix reference; it records
everything to a rosbag2, then evaluates the bag (metrics table, JSON, plots). With
``--compare`` it runs the three controller types on the same seeded scenario and
evaluates them side by side; with ``--identify`` it identifies the vehicle from an
excitation run first and flies the SMC on the identified model and on the wrong one
(:mod:`uuv_smc.tools.identify_demo`).
"""

import argparse
import contextlib
import datetime
import io
import os
from pathlib import Path
import sys

from uuv_smc.bag.topics import DEFAULT_TOPICS
from uuv_smc.core.control.laws import CONTROLLER_TYPES
from uuv_smc.core.errors import UuvSmcError
from uuv_smc.tools.demo_common import VEHICLES
from uuv_smc.tools.scenario import EXECUTORS
from uuv_smc.tools.scenario import run_scenario
from uuv_smc.tools.scenario import Scenario


class _Tee(io.TextIOBase):
    """Write to several text streams at once."""

    def __init__(self, *streams):
        self.streams = streams

    def write(self, text):
        for stream in self.streams:
            stream.write(text)
        return len(text)

    def flush(self):
        for stream in self.streams:
            stream.flush()


def build_parser():
    """Return the demo's argument parser."""
    parser = argparse.ArgumentParser(
        prog='uuv_smc_demo', description=__doc__.strip().splitlines()[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--output', type=Path, default=None,
                        help='output folder (default: output/demo_<date-time>)')
    parser.add_argument('--duration', type=float, default=60.0,
                        help='simulated seconds per run')
    parser.add_argument('--compare', action='store_true',
                        help='run smc, inverse_dynamics and pid on the same scenario')
    parser.add_argument('--identify', action='store_true',
                        help='record excitation runs (PID; calm water and current), '
                        'identify the vehicle from the wrong prior, then fly the helix with '
                        'smc on the prior and on the identified models, side by side')
    parser.add_argument('--controller', choices=CONTROLLER_TYPES, default=None,
                        help='controller type of a single run (default: as in the file, smc)')
    parser.add_argument('--vehicle', choices=sorted(VEHICLES), default='bluerov2_heavy',
                        help='vehicle (plant and controller parameter files)')
    parser.add_argument('--plant', default=None,
                        help='plant_simulator parameter file (name in config/ or path); '
                        'default: the vehicle in a 0.3 m/s current with odometry noise')
    parser.add_argument('--trajectory', default='trajectory_helix',
                        help='trajectory generator parameter file (name in config/ or path)')
    parser.add_argument('--seed', type=int, default=None,
                        help='simulator random seed (default: as in the file)')
    parser.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap')
    parser.add_argument('--domain-id', type=int, default=None,
                        help='ROS domain id (default: $ROS_DOMAIN_ID or 0)')
    parser.add_argument('--executor', choices=EXECUTORS, default='events',
                        help='rclpy executor of the in-process run (same results; events '
                        'is the experimental C++ executor of rclpy, about twice as fast)')
    parser.add_argument('--no-progress', action='store_true', help='no progress lines')
    return parser


def main(argv=None):
    """Run the demo; return the process exit code."""
    args = build_parser().parse_args(argv)
    if args.duration <= 0:
        print('uuv_smc_demo: --duration must be positive', file=sys.stderr)
        return 2
    out = args.output or Path('output') / datetime.datetime.now().strftime(
        'demo_%Y%m%d-%H%M%S')
    if out.exists() and any(out.iterdir()):
        print(f'uuv_smc_demo: output folder {out} exists and is not empty', file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    if args.identify:
        from uuv_smc.tools import identify_demo
        return identify_demo.run(args, out)
    plant_config, controller_config = VEHICLES[args.vehicle]
    plant_config = args.plant or plant_config
    types = CONTROLLER_TYPES if args.compare else (args.controller,)
    # The simulator also publishes its noise-free state, recorded beside the odometry, so
    # the report gives the true tracking error as well as the one the controller saw.
    plant_overrides = {'publish_ground_truth': True}
    if args.seed is not None:
        plant_overrides['seed'] = args.seed
    recorder_overrides = {'topics': [*DEFAULT_TOPICS, 'plant_simulator/ground_truth']}
    bags = []
    try:
        for controller_type in types:
            name = controller_type or 'smc'
            scenario = Scenario(
                duration=args.duration, plant_config=plant_config,
                controller_config=controller_config, trajectory_config=args.trajectory,
                controller_type=controller_type, plant_overrides=plant_overrides,
                recorder_overrides=recorder_overrides, storage=args.storage)
            result = run_scenario(scenario, out / f'bag_{name}', domain_id=args.domain_id,
                                  label=name, progress=not args.no_progress,
                                  executor=args.executor)
            print(f'[{name}] {result["sim_time"]:.1f} s simulated in '
                  f'{result["wall_time"]:.1f} s wall ({result["real_time_factor"]:.1f}x '
                  f'real time) -> {result["bag"]}', file=sys.stderr)
            bags.append(result['bag'])
            if result['interrupted']:
                print('uuv_smc_demo: interrupted; evaluating what was recorded',
                      file=sys.stderr)
                break
    except UuvSmcError as exc:
        print(f'uuv_smc_demo: {exc}', file=sys.stderr)
        return 1

    from uuv_smc.tools import evaluate_bag
    quiet = ['--no-progress'] if args.no_progress else []
    report = io.StringIO()
    with contextlib.redirect_stdout(_Tee(sys.stdout, report)):
        print('\n== tracking error of the true motion (simulator ground truth) ==')
        code = evaluate_bag.main(
            [*bags, '--odom-topic', 'ground_truth', '--json', os.fspath(out / 'metrics.json'),
             '--plot', os.fspath(out / 'plots')] + quiet)
        print('\n== against the recorded odometry (what the controller saw: includes the '
              'odometry noise) ==')
        code = max(code, evaluate_bag.main(
            [*bags, '--json', os.fspath(out / 'metrics_odometry.json')] + quiet))
    (out / 'report.txt').write_text(report.getvalue(), encoding='utf-8')
    print(f'\nuuv_smc_demo: bags, report.txt, metrics.json (ground truth), '
          f'metrics_odometry.json and plots/ are in {out.resolve()}')
    return code


if __name__ == '__main__':  # pragma: no cover
    sys.exit(main())
