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
Navigation benchmark: white-noise odometry, sensors + our estimator, sensors + kinematic EKF.

The controllers fly the core closed loop (no ROS) on today's white-noise odometry, on the
sensor suite with our estimator, and on the sensor suite with robot_localization's
kinematic EKF. Configurations (same plant, reference, current and seed in each):

* ``a``: today's white-noise odometry (:func:`closed_loop.simulate`, ROBUSTNESS_NOISE);
* ``b``: the sensor suite (config/sensors_bluerov2.yaml defaults) + ModelAidedEstimator
  on the controller's nominal vehicle with the commanded wrench
  (:func:`sensed_loop.simulate_sensed`);
* ``b_model``: the same estimator on the plant's own model (an identified model);
* ``b_wt`` (with ``--water-track``): configuration ``b`` with the DVL's water track on as
  well (``sensors.water_track``: the velocity through the water at 2 Hz, Teledyne
  Pathfinder class, interleaved with the bottom track), which makes the current
  observable while holding still;
* ``c``: the same sensors + :class:`kinematic_ekf.KinematicEkf` (constant velocity) with
  robot_localization's default process noise (what a user gets out of the box);
* ``c_tuned``: the same EKF with the position and attitude process noise 1000x lower
  (:data:`TUNED_PROCESS_NOISE`): it then rides on the DVL and the IMU between the fixes
  instead of jumping to each fix.

Runs: smc and pid, helix and station keeping (the study's scenarios), BlueROV2 Heavy and
RexROV (``smc_bluerov2_heavy``, ``smc_rexrov``), calm water and the robustness current
(0.3 m/s), plus the helix with a DVL dropout of ``--dropout`` s from ``--dropout-start``:
there the position estimate's error growth over the dropout is compared. Prints the
table (true position RMSE, chattering, estimation errors) and the goal checks.

Usage: ``.venv/bin/python bench/bench_navigation.py [--duration 40] [--jobs 2]
[--water-track]``.
"""

import argparse
from concurrent.futures import ProcessPoolExecutor
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from kinematic_ekf import DEFAULT_PROCESS_NOISE  # noqa: E402
from kinematic_ekf import KinematicEkf  # noqa: E402
import numpy as np  # noqa: E402

from uuv_smc.core.config import read_ros_params  # noqa: E402
from uuv_smc.core.config import resolve_config  # noqa: E402
from uuv_smc.core.control.builder import build_controller  # noqa: E402
from uuv_smc.core.model.vehicle_file import load_vehicle  # noqa: E402
from uuv_smc.core.simulation import closed_loop as cl  # noqa: E402
from uuv_smc.core.simulation import sensed_loop as sl  # noqa: E402
from uuv_smc.core.simulation import study as st  # noqa: E402

VEHICLES = {'bluerov2_heavy': 'smc_bluerov2_heavy', 'rexrov': 'smc_rexrov'}
CONTROLLERS = ('smc', 'pid')
SCENARIOS = ('helix', 'station')
RATE = 50.0
SETTLE = 10.0
#: Settings of our estimator in the benchmark (see docs/benchmarks.md, section 7).
ESTIMATOR_CONFIG = sl.LOOP_ESTIMATOR_CONFIG
#: The tuned baseline's process noise: robot_localization's defaults with the pose rows
#: (position, roll, pitch, yaw) 1000x lower.
TUNED_PROCESS_NOISE = tuple(q * (1e-3 if i < 6 else 1.0)
                            for i, q in enumerate(DEFAULT_PROCESS_NOISE))


def run_one(job):
    """Fly one run; return its record (picklable)."""
    vehicle, ctrl, scenario, current, config, duration, dropout, seed = job
    flat = st.variant_params(read_ros_params(resolve_config(VEHICLES[vehicle])), ctrl)
    built = build_controller(flat)
    plant = load_vehicle(vehicle)
    ref = st.make_reference(scenario, duration, RATE)
    cur = cl.ROBUSTNESS_CURRENT if current else None
    rec = {'vehicle': vehicle, 'controller': ctrl, 'scenario': scenario,
           'current': bool(current), 'config': config, 'dropout': dropout}
    with np.errstate(over='raise', invalid='raise'):
        if config == 'a':
            out = cl.simulate(plant, built.vehicle, None, None, ref, duration, RATE,
                              current=cur, noise=cl.ROBUSTNESS_NOISE, seed=seed,
                              controller=built.controller)
        else:
            sensors = {'dvl': {'dropouts': [list(dropout)]}} if dropout else {}
            if config == 'b_wt':
                sensors['water_track'] = {'enabled': True}
            if config in ('c', 'c_tuned'):
                est = KinematicEkf(TUNED_PROCESS_NOISE if config == 'c_tuned' else None,
                                   gravity=plant.gravity)
            else:
                est = sl.make_estimator('model', plant if config == 'b_model'
                                        else built.vehicle, ESTIMATOR_CONFIG)
            out = sl.simulate_sensed(plant, built.vehicle, None, None, ref, duration, RATE,
                                     current=cur, sensors=sensors, seed=seed,
                                     estimator=est, controller=built.controller)
            rec.update(sl.navigation_metrics(out, SETTLE, converged_time=duration / 2.0))
            if dropout:
                rec['dropout_growth_m'] = sl.position_error_growth(out, *dropout)
    m = cl.metrics(out, SETTLE)
    rec['position_rmse_m'] = m['position_rmse_m']
    rec['chattering_mean'] = m['chattering_mean']
    return rec


def jobs(args):
    """Return the runs of the benchmark."""
    out = []
    for vehicle in args.vehicles:
        extra = ['b_model'] if vehicle == 'bluerov2_heavy' else []
        if args.water_track:
            extra.append('b_wt')
        configs = ['a', 'b', 'c', 'c_tuned'] + extra
        for scenario in SCENARIOS:
            for current in (False, True):
                for ctrl in CONTROLLERS:
                    for config in configs:
                        out.append((vehicle, ctrl, scenario, current, config,
                                    args.duration, None, args.seed))
        window = (args.dropout_start, args.dropout_start + args.dropout)
        for ctrl in CONTROLLERS:
            for config in ['b', 'c', 'c_tuned'] + extra:
                out.append((vehicle, ctrl, 'helix', False, config, args.duration, window,
                            args.seed))
    return out


def _f(x, fmt):
    return '-' if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, fmt)


def table(records):
    """Return the table's lines (markdown)."""
    lines = ['| vehicle | scenario | current | ctrl | config | true RMSE (m) | chattering '
             '| pos. est. RMSE (m) | vel. est. RMSE (m/s) | current error | dropout growth (m) |',
             '|---|---|---|---|---|---|---|---|---|---|---|']
    for r in records:
        lines.append(
            f'| {r["vehicle"]} | {r["scenario"]}{" +DVL out" if r["dropout"] else ""} '
            f'| {"0.3 m/s" if r["current"] else "calm"} | {r["controller"]} | {r["config"]} '
            f'| {_f(r["position_rmse_m"], ".4f")} | {_f(r["chattering_mean"], ".2f")} '
            f'| {_f(r.get("position_est_rmse_m"), ".4f")} '
            f'| {_f(r.get("velocity_est_rmse_mps"), ".4f")} '
            f'| {_f(r.get("disturbance_relative_error"), ".0%")} '
            f'| {_f(r.get("dropout_growth_m"), ".4f")} |')
    return lines


def _find(records, **kw):
    for r in records:
        if all(r[k] == v for k, v in kw.items()):
            return r
    return None


def goals(records, b='b', c_name='c'):
    """Return the goal checks' lines for estimator configuration ``b`` vs ``c_name``."""
    lines = []
    ratios, vel, growth, dist, station = [], [], [], [], []
    for r in records:
        if r['config'] != b:
            continue
        key = {k: r[k] for k in ('vehicle', 'controller', 'scenario', 'current', 'dropout')}
        c = _find(records, config=c_name, **key)
        if c is None:
            continue
        label = (f'{r["vehicle"]} {r["scenario"]} {"current" if r["current"] else "calm"} '
                 f'{r["controller"]}')
        if r['dropout']:
            growth.append((label, r['dropout_growth_m'] / max(c['dropout_growth_m'], 1e-12)))
            continue
        if r['controller'] == 'smc':
            ratios.append((label, r['position_rmse_m'] / c['position_rmse_m']))
            if r['current'] and not math.isnan(r['disturbance_relative_error']):
                dist.append((label, r['disturbance_relative_error']))
            if r['scenario'] == 'station' and not r['current']:
                a = _find(records, config='a', **key)
                station.append((label, r['position_rmse_m'], a['position_rmse_m']))
        vel.append((label, r['velocity_est_rmse_mps'] / c['velocity_est_rmse_mps']))

    def verdict(items, limit):
        values = [v for _, v in items]
        ok = sum(v <= limit for v in values)
        return (f'{ok}/{len(items)} met, worst {max(values):.2f}, '
                f'median {np.median(values):.2f}')

    lines.append(f'goals for estimator configuration {b!r} (against {c_name}):')
    lines.append(f'  smc true RMSE ours / kinematic EKF <= 0.5: {verdict(ratios, 0.5)}')
    lines += [f'    {n}: {v:.2f}' for n, v in ratios]
    lines.append(f'  velocity estimate RMSE ours / EKF <= 0.5: {verdict(vel, 0.5)}')
    lines += [f'    {n}: {v:.2f}' for n, v in vel]
    lines.append(f'  DVL dropout position error growth ours / EKF <= 1/3: '
                 f'{verdict(growth, 1.0 / 3.0)}')
    lines += [f'    {n}: {v:.2f}' for n, v in growth]
    if dist:
        lines.append(f'  current estimate error <= 20 %: {verdict(dist, 0.2)}')
        lines += [f'    {n}: {v:.0%}' for n, v in dist]
    for n, ours, white in station:
        lines.append(f'  station keeping calm, {n}: {ours * 1000:.1f} mm on sensors + ours vs '
                     f'{white * 1000:.1f} mm on white-noise odometry (goal: below 3 mm): '
                     f'{"met" if ours < 0.003 else "NOT met"}')
    return lines


def main():
    """Run the benchmark and print the table and the goal checks."""
    p = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    p.add_argument('--duration', type=float, default=40.0, help='simulated s per run')
    p.add_argument('--dropout-start', type=float, default=20.0, help='DVL dropout start (s)')
    p.add_argument('--dropout', type=float, default=5.0, help='DVL dropout length (s)')
    p.add_argument('--seed', type=int, default=1, help='sensor and current seed')
    p.add_argument('--jobs', type=int, default=2, help='worker processes')
    p.add_argument('--vehicles', default=','.join(VEHICLES), help='comma-separated')
    p.add_argument('--water-track', action='store_true',
                   help='also fly configuration b_wt: b with the DVL water track on')
    p.add_argument('--json', help='also write the records here')
    args = p.parse_args()
    args.vehicles = [v for v in args.vehicles.split(',') if v]
    todo = jobs(args)
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        records = list(pool.map(run_one, todo))
    print(f'navigation benchmark: {args.duration:g} s per run at {RATE:g} Hz, metrics after '
          f'{SETTLE:g} s, seed {args.seed}; DVL dropout {args.dropout_start:g}-'
          f'{args.dropout_start + args.dropout:g} s on the helix')
    print('\n'.join(table(records)))
    print()
    for c_name in ('c', 'c_tuned'):
        print('\n'.join(goals(records, 'b', c_name)))
        for extra in ('b_model', 'b_wt'):
            if any(r['config'] == extra for r in records):
                print('\n'.join(goals(records, extra, c_name)))
    if args.json:
        with open(args.json, 'w') as fh:
            json.dump(records, fh, indent=1)


if __name__ == '__main__':
    main()
