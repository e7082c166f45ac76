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
Large steps of the reference (issue 16): how upright, how close, how fast.

Random steps of 0.5-50 m in any direction with any heading change, from rest, with the
shipped files of both vehicles, every controller type, calm water or a 0.3 m/s current
(along the new heading), flown in the core closed loop
(:func:`uuv_smc.core.simulation.step_response.step_case`). Prints, per vehicle and controller, the
largest roll and pitch, and the share of steps that keep both within 10 deg, end within
0.1 m, and arrive by 1.5 x the thrust-limited time plus the law's own linear-range time
(docs/theory.md sec. 7.3).

Run: ``python bench/bench_large_step.py [--cases N] [--seed S] [--workers W] [--late]
[--vehicles V,...] [--nominal VEHICLE_FILE] [--set NAME=VALUE ...]``; ``--nominal`` flies
the controller on another nominal model than the shipped file's (``--vehicles
bluerov2_heavy --nominal bluerov2_heavy``: the BlueROV2 on its own model, as
identification gives it, instead of the [WU] set); ``--late`` also lists every late step
and the share on time by 1.5 x the thrust-limited time alone (the issue's literal
requirement), both over all steps and over the steps where it can be met at all: where
1.5 x that time (distance over the top speed) is at least the thrusters' own minimum time from rest
(``step_response.minimum_time``, full thrust then full reverse thrust); ``--set`` overrides
a controller parameter (``--set smc.approach_gain=1`` flies without the approach's tail).
"""

import argparse
from concurrent.futures import ProcessPoolExecutor
import math

import numpy as np

from uuv_smc.core.simulation.step_response import step_case

TYPES = ('smc', 'inverse_dynamics', 'pid')


def _draws(n, seed):
    rng = np.random.default_rng(seed)
    for i in range(n):
        d = rng.normal(size=3)
        cur = bool(rng.integers(2))
        dyaw = float(rng.uniform(-math.pi, math.pi))
        yield (TYPES[i % 3], d / np.linalg.norm(d), float(rng.uniform(0.5, 50.0)), dyaw,
               0.3 * np.array((math.cos(dyaw), math.sin(dyaw), 0.0)) if cur else None)


def _one(args):
    vehicle, ctype, d, dist, dyaw, cur, overrides = args
    m = step_case(vehicle, ctype, d, dist, dyaw, cur, overrides=overrides)
    m.update(direction=d, distance=dist, dyaw=dyaw, current=cur is not None)
    return vehicle, ctype, m


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--cases', type=int, default=60, help='steps per vehicle')
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--workers', type=int, default=2)
    ap.add_argument('--late', action='store_true', help='list the late steps')
    ap.add_argument('--vehicles', default='bluerov2_heavy,rexrov',
                    help='comma-separated suffixes of the shipped files')
    ap.add_argument('--nominal', metavar='VEHICLE_FILE',
                    help="the controller's vehicle_config instead of the shipped file's "
                         "(e.g. bluerov2_heavy: the simulated vehicle's own model, as "
                         'identification gives it)')
    ap.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                    help='controller parameter override, e.g. smc.approach_gain=1')
    a = ap.parse_args()
    overrides = {}
    for item in a.set:
        name, sep, value = item.partition('=')
        if not sep:
            ap.error(f'--set {item!r}: expected NAME=VALUE')
        try:
            overrides[name] = float(value)
        except ValueError:
            ap.error(f'--set {item!r}: the value must be a number')
    if a.nominal:
        overrides['vehicle_config'] = a.nominal
    jobs = [(v,) + draw + (overrides,) for v in a.vehicles.split(',')
            for draw in _draws(a.cases, a.seed)]
    rows = {}
    with ProcessPoolExecutor(a.workers) as pool:
        for vehicle, ctype, m in pool.map(_one, jobs):
            rows.setdefault((vehicle, ctype), []).append(m)
    print('| vehicle | controller | steps | max roll / pitch (deg) | upright <= 10 deg '
          '| within 0.1 m | on time | median arrival / allowed | heading overshoot, max / '
          'median (deg) |')
    print('|---|---|---|---|---|---|---|---|---|')
    for (vehicle, ctype), ms in sorted(rows.items()):
        roll = max(m['max_roll_deg'] for m in ms)
        pitch = max(m['max_pitch_deg'] for m in ms)
        up = np.mean([max(m['max_roll_deg'], m['max_pitch_deg']) <= 10.0 for m in ms])
        near = np.mean([m['final_error_m'] <= 0.1 for m in ms])
        ontime = np.mean([m['arrival_s'] <= m['allowed_s'] for m in ms])
        ratio = np.median([m['arrival_s'] / m['allowed_s'] for m in ms])
        over = [m['yaw_overshoot_deg'] for m in ms]
        print(f'| {vehicle} | {ctype} | {len(ms)} | {roll:.1f} / {pitch:.1f} | {up:.0%} '
              f'| {near:.0%} | {ontime:.0%} | {ratio:.2f} | {max(over):.1f} / '
              f'{np.median(over):.1f} |')
    if not a.late:
        return
    print('\n| vehicle | controller | within 1.5 x t_thrust alone | median arrival / '
          '1.5 t_thrust | steps where the thrusters allow it | within it there |')
    print('|---|---|---|---|---|---|')
    for (vehicle, ctype), ms in sorted(rows.items()):
        lit = np.mean([m['arrival_s'] <= 1.5 * m['t_thrust'] for m in ms])
        rl = np.median([m['arrival_s'] / (1.5 * m['t_thrust']) for m in ms])
        can = [m for m in ms if m['t_min'] <= 1.5 * m['t_thrust']]
        met = sum(m['arrival_s'] <= 1.5 * m['t_thrust'] for m in can)
        print(f'| {vehicle} | {ctype} | {lit:.0%} | {rl:.2f} | {len(can)}/{len(ms)} '
              f'| {met}/{len(can)} |')
    print('\n| vehicle | controller | step (m) | direction (NED) | yaw change (deg) '
          '| current | arrival (s) | allowed (s) | t_thrust (s) | t_linear (s) | t_min (s) |')
    print('|---|---|---|---|---|---|---|---|---|---|---|')
    for (vehicle, ctype), ms in sorted(rows.items()):
        for m in ms:
            if m['arrival_s'] <= m['allowed_s']:
                continue
            d = ', '.join(f'{c:+.2f}' for c in m['direction'])
            print(f"| {vehicle} | {ctype} | {m['distance']:.1f} | {d} "
                  f"| {math.degrees(m['dyaw']):+.0f} | {'0.3 m/s' if m['current'] else '-'} "
                  f"| {m['arrival_s']:.2f} | {m['allowed_s']:.2f} | {m['t_thrust']:.2f} "
                  f"| {m['t_linear']:.2f} | {m['t_min']:.2f} |")


if __name__ == '__main__':
    main()
