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
Fair tuning of every controller on the robustness scenario (docs/theory.md, sec. 8).

**To tune gains for a vehicle, use ``uuv_smc_tune``** (docs/tuning.md): the one tuner,
CMA-ES over the study's spread of plants and seas, validated on held-out cases, writing a
params file. This script is kept only to reproduce the hand-tuning record of
docs/theory.md sec. 8 (one plant, one current, coordinate descent) from which the shipped
gains started.

Scenario: nominal model ``bluerov2_heavy_wu`` on the ``bluerov2_heavy`` plant, 0.3 m/s
current (``closed_loop.ROBUSTNESS_CURRENT``), odometry noise
(``closed_loop.ROBUSTNESS_NOISE``), 50 Hz, seed 0; a helix and station keeping.
Objective (the same for every controller): ``J = RMSE_helix + RMSE_station +
0.01 m/deg * attitude_RMSE_helix``, after a 10 s settling time, subject to the
chattering budget ``max(chattering_mean) <= BUDGET`` (penalised otherwise).
Search: coordinate descent on log-scaled gain groups (factors 0.5 ... 2), up to
``SWEEPS`` sweeps (stops when a sweep improves nothing), from every start in
``STARTS`` (the best start wins); the same budget of evaluations for every controller.

Run: ``python bench/tune_controllers.py [candidate ...] > tuned.jsonl`` prints the best
gains (JSON lines); ``python bench/tune_controllers.py --table tuned.jsonl ...`` evaluates
them on seeds 0, 1, 2 and prints the Markdown table of docs/theory.md.

``--vehicle rexrov`` (first argument) tunes the RexROV instead: uuv_simulator's Gazebo
vehicle (``rexrov_gazebo``) as the plant, its controller model (``rexrov``) as the
nominal, the chattering budget scaled to the vehicle (``VEHICLES``), one start: the
shipped ``config/smc_rexrov.yaml`` gains.
"""

import json
import sys

import numpy as np

from uuv_smc.core.simulation import closed_loop as cl

BUDGET = 3.0
DURATION = 40.0
SETTLE = 10.0

# gain groups: name -> list of (gain, slice) scaled together
LIN = slice(0, 3)
ROT = slice(3, 6)

CANDIDATES = {
    'smc_sta': ('smc', {'surface': 'integral', 'robust_term': 'super_twisting',
                        'rho': [0.0] * 6},
                [('lambda', LIN), ('k', LIN), ('sta_k1', LIN), ('sta_k2', LIN),
                 ('boundary_layer', LIN), ('lambda', ROT), ('k', ROT), ('sta_k1', ROT),
                 ('sta_k2', ROT)]),
    'smc_unit': ('smc', {'surface': 'integral', 'robust_term': 'unit_vector'},
                 [('lambda', LIN), ('k', LIN), ('rho', LIN), ('boundary_layer', LIN),
                  ('lambda', ROT), ('k', ROT), ('rho', ROT)]),
    'smc_plain': ('smc', {'surface': 'plain', 'robust_term': 'unit_vector'},
                  [('lambda', LIN), ('k', LIN), ('rho', LIN), ('boundary_layer', LIN),
                   ('lambda', ROT), ('k', ROT)]),
    'smc_adaptive': ('smc', {'surface': 'integral', 'robust_term': 'unit_vector',
                             'adaptive': True},
                     [('lambda', LIN), ('k', LIN), ('rho', LIN), ('adapt_rate', None),
                      ('boundary_layer', LIN), ('lambda', ROT), ('k', ROT)]),
    'inverse_dynamics': ('inverse_dynamics', {'surface': 'integral'},
                         [('lambda', LIN), ('k', LIN), ('lambda', ROT), ('k', ROT)]),
    'pid': ('pid', {},
            [('kp', LIN), ('ki', LIN), ('kd', LIN), ('kp', ROT), ('ki', ROT), ('kd', ROT)]),
}


# vehicle -> (plant file, controller params file (its nominal model), chattering budget
# (N/step), start from the file's gains)
VEHICLES = {
    'bluerov2_heavy': ('bluerov2_heavy', 'smc_bluerov2_heavy', 3.0, False),
    'rexrov': ('rexrov_gazebo', 'smc_rexrov', 300.0, True),
}


def load_scenario(vehicle='bluerov2_heavy'):
    """
    Return ``(plant_params, nominal_params)`` of the robustness scenario.

    The nominal vehicle is the one the shipped controller file of ``vehicle`` gives the
    node (``vehicle_config`` with its ``vehicle.*`` overrides).
    """
    from uuv_smc.core.config import read_ros_params
    from uuv_smc.core.config import resolve_config
    from uuv_smc.core.control.builder import nominal_vehicle
    from uuv_smc.core.model.vehicle_file import load_vehicle
    plant, params_file = VEHICLES[vehicle][:2]
    nominal = nominal_vehicle(read_ros_params(resolve_config(params_file)))
    return load_vehicle(plant), nominal


def use_vehicle(vehicle):
    """Tune ``vehicle``: set the chattering budget and the starts of its scenario."""
    global BUDGET, STARTS
    _, params_file, BUDGET, from_file = VEHICLES[vehicle]
    if from_file:
        from uuv_smc.core.control.builder import load_controller_config
        cfg = load_controller_config(params_file)
        STARTS = [{'smc': cfg['smc'], 'pid': cfg['pid']}]


def evaluate(ctype, gains, plant, nominal, duration=DURATION, seed=0):
    """Return ``(J, details)`` of one gain set on the helix and station keeping."""
    res = {}
    for name, ref in (('helix', cl.AnalyticHelix()), ('station', cl.StationKeeping())):
        try:
            out = cl.simulate(plant, nominal, ctype, gains, ref, duration,
                              current=cl.ROBUSTNESS_CURRENT, noise=cl.ROBUSTNESS_NOISE,
                              seed=seed)
            m = cl.metrics(out, SETTLE)
        except (ValueError, FloatingPointError):
            return np.inf, {}
        res[name] = m
    chat = max(res['helix']['chattering_mean'], res['station']['chattering_mean'])
    j = res['helix']['position_rmse_m'] + res['station']['position_rmse_m'] + \
        0.01 * res['helix']['attitude_rmse_deg']
    if not np.isfinite(j) or res['helix']['position_max_m'] > 5.0:
        j = np.inf
    j_pen = j + max(0.0, chat - BUDGET) * 1.0
    return j_pen, {'J': j, 'chattering': chat,
                   'helix': res['helix']['position_rmse_m'],
                   'station': res['station']['position_rmse_m'],
                   'att': res['helix']['attitude_rmse_deg']}


def scale(gains, gain, sl, factor):
    """Return a copy of ``gains`` with ``gain[sl]`` multiplied by ``factor``."""
    g = dict(gains)
    if sl is None:
        g[gain] = float(g[gain]) * factor
    else:
        v = list(g[gain])
        for i in range(6)[sl]:
            v[i] *= factor
        g[gain] = v
    return g


FACTORS = (0.5, 0.7, 1.4, 2.0)
SWEEPS = 3
STARTS = [
    {},   # the schema defaults with the candidate's options
    {'lambda': [1.0, 1.0, 1.0, 4.0, 4.0, 3.0], 'k': [2.0, 2.0, 2.0, 3.0, 3.0, 2.0],
     'kp': [150.0, 150.0, 150.0, 50.0, 50.0, 40.0], 'ki': [50.0, 50.0, 50.0, 20.0, 20.0, 15.0],
     'kd': [80.0, 80.0, 80.0, 15.0, 15.0, 12.0]},
]


def tune(name, plant, nominal, start=None, sweeps=SWEEPS, log=print):
    """Coordinate-descent tuning of candidate ``name``; return ``(gains, details)``."""
    from uuv_smc.core.control.laws import validate_gains
    ctype, overrides, groups = CANDIDATES[name]
    gains = validate_gains(ctype, dict(overrides, **(start or {})))
    best, info = evaluate(ctype, gains, plant, nominal)
    log(f'{name} start J={best:.4f} {info}')
    for _ in range(sweeps):
        improved = False
        for gain, sl in groups:
            for f in FACTORS:
                try:
                    g = validate_gains(ctype, scale(gains, gain, sl, f))
                except ValueError:
                    continue
                j, inf = evaluate(ctype, g, plant, nominal)
                if j < best:
                    best, info, gains, improved = j, inf, g, True
                    log(f'  {gain}[{sl}] x{f}: J={j:.4f} {inf}')
        if not improved:
            break
    return gains, info


def tune_from_starts(name, plant, nominal, log=print):
    """Tune from every start in ``STARTS`` and return the best ``(gains, details)``."""
    ctype = CANDIDATES[name][0]
    from uuv_smc.core.control.gains import schema_prefix
    from uuv_smc.core.control.laws import GAIN_SCHEMAS
    schema = schema_prefix(ctype)
    best = None
    for start in STARTS:
        start = start.get(schema, start)  # a start may give each schema its own gains
        start = {k: v for k, v in start.items() if k in GAIN_SCHEMAS[schema]}
        gains, info = tune(name, plant, nominal, start=start, log=log)
        if best is None or info.get('J', np.inf) + max(0.0, info.get(
                'chattering', 0.0) - BUDGET) < best[1].get('J', np.inf) + max(
                0.0, best[1].get('chattering', 0.0) - BUDGET):
            best = (gains, info)
    return best


def table(paths, seeds=(0, 1, 2), vehicle='bluerov2_heavy'):
    """
    Print a Markdown table of tuned gain sets (JSON lines written by this script).

    Each entry is evaluated on the helix and in station keeping for every seed of
    ``seeds`` (seed 0 is the tuning seed); the shipped ``inverse_dynamics`` (the
    ``smc_sta`` gains with ``delta_a = 0``) is added as a row.
    """
    plant, nominal = load_scenario(vehicle)
    entries = {}
    for path in paths:
        with open(path, encoding='utf-8') as stream:
            for line in stream:
                if line.startswith('{'):
                    for name, res in json.loads(line).items():
                        if name not in entries or res['J'] < entries[name]['J']:
                            entries[name] = res
    if 'smc_sta' in entries:
        entries['inverse_dynamics (smc gains)'] = dict(entries['smc_sta'],
                                                       ctype='inverse_dynamics')
    print('| candidate | helix RMSE (m) | station RMSE (m) | helix att. RMSE (deg) '
          '| chattering (N/step) |')
    print('|---|---|---|---|---|')
    for name, res in entries.items():
        ctype = res.get('ctype', CANDIDATES.get(name, (name,))[0])
        rows = [evaluate(ctype, res['gains'], plant, nominal, seed=seed)[1]
                for seed in seeds]
        rows = [r for r in rows if r]
        if not rows:
            print(f'| {name} | unstable | | | |')
            continue

        def cell(key, fmt):
            vals = [r[key] for r in rows]
            return f'{vals[0]:{fmt}} ({np.mean(vals):{fmt}})'
        print(f'| {name} | {cell("helix", ".3f")} | {cell("station", ".4f")} | '
              f'{cell("att", ".2f")} | {cell("chattering", ".2f")} |', flush=True)
    return 0


def main(argv):
    """Tune the candidates named in ``argv`` (all by default) and print JSON."""
    vehicle = 'bluerov2_heavy'
    if argv[:1] == ['--vehicle']:
        vehicle, argv = argv[1], argv[2:]
        use_vehicle(vehicle)
    if argv and argv[0] == '--table':
        return table(argv[1:], vehicle=vehicle)
    plant, nominal = load_scenario(vehicle)
    names = argv or list(CANDIDATES)
    results = {}
    for name in names:
        gains, info = tune_from_starts(name, plant, nominal)
        results[name] = dict(gains=gains, **info)
        print(json.dumps({name: results[name]}), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
