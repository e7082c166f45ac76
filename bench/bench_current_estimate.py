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
Which model error spoils the estimator's current, and which model-error setting takes it.

The BlueROV2 smc flies configuration ``b`` of ``bench_navigation.py`` (the sensor suite and
the model-aided estimator, the [VB] plant in the 0.3 m/s robustness current, helix and
station keeping) with the estimator's nominal model built from the plant's own parameters
with some of the [WU] set's put in:

* ``plant``: none (the plant's own model);
* ``damping``: the [WU] linear and quadratic damping;
* ``damping+inertia``: and the [WU] rigid-body inertia and added mass;
* ``damping+statics``: and the [WU] mass, volume, centres of gravity and buoyancy, gravity
  (so the weight minus buoyancy, 2 N buoyant instead of 1 N heavy, and the restoring arm);
* ``wu``: the whole [WU] set (the shipped controller's nominal).

Each against the estimator settings ``scale_3d`` (``model_error: damping`` with a 3-D
current, the previous default), ``scale`` (the same, horizontal current), ``scale_bias_wide``
(``damping_bias``, a 20 N / 5 N m prior and 0.5 random walk on every DOF of the wrench
bias, horizontal current) and ``default`` (today's defaults: ``damping_bias`` with the
narrow surge, sway and yaw rows of ``WRENCH_BIAS_PRIOR`` and ``WRENCH_BIAS_WALK``).
Prints the current error as ``bench_navigation.py`` does (the mean estimate's distance
from the mean simulated current over the second half of the run, relative to the latter).

Usage: ``.venv/bin/python bench/bench_current_estimate.py [--duration 40] [--jobs 2]``.
"""

import argparse
from concurrent.futures import ProcessPoolExecutor
import dataclasses
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bench_navigation as bn  # noqa: E402
import numpy as np  # noqa: E402

from uuv_smc.core.config import read_ros_params  # noqa: E402
from uuv_smc.core.config import resolve_config  # noqa: E402
from uuv_smc.core.control.builder import build_controller  # noqa: E402
from uuv_smc.core.model.vehicle_file import load_vehicle  # noqa: E402
from uuv_smc.core.simulation import closed_loop as cl  # noqa: E402
from uuv_smc.core.simulation import sensed_loop as sl  # noqa: E402
from uuv_smc.core.simulation import study as st  # noqa: E402

#: The [WU] fields each nominal takes over (the rest are the plant's).
NOMINALS = {
    'plant': (),
    'damping': ('linear_damping', 'quadratic_damping'),
    'damping+inertia': ('linear_damping', 'quadratic_damping', 'inertia', 'added_mass'),
    'damping+statics': ('linear_damping', 'quadratic_damping', 'mass', 'volume', 'r_g',
                        'r_b', 'gravity'),
    'wu': None,
}
#: The estimator settings compared (on top of the loop's: chi-square gate off).
SETTINGS = {
    'scale_3d': {'model_error': 'damping', 'current_vertical': True},
    'scale': {'model_error': 'damping'},
    'scale_bias_wide': {'model_error': 'damping_bias',
                        'initial_sigma_wrench_bias': [20.0, 20.0, 20.0, 5.0, 5.0, 5.0],
                        'sigma_wrench_bias': 0.5},
    'default': {},
}
SCENARIOS = ('helix', 'station')


def run_one(job):
    """Fly one run; return ``(nominal, setting, scenario, current error)``."""
    nominal, setting, scenario, duration, seed = job
    flat = st.variant_params(read_ros_params(resolve_config(bn.VEHICLES['bluerov2_heavy'])),
                             'smc')
    built = build_controller(flat)
    plant = load_vehicle('bluerov2_heavy')
    fields = NOMINALS[nominal]
    model = built.vehicle if fields is None else dataclasses.replace(
        plant, **{k: getattr(built.vehicle, k) for k in fields})
    config = dict(sl.LOOP_ESTIMATOR_CONFIG, **SETTINGS[setting])
    est = sl.make_estimator('model', model, config)
    ref = st.make_reference(scenario, duration, bn.RATE)
    with np.errstate(over='raise', invalid='raise'):
        out = sl.simulate_sensed(plant, built.vehicle, None, None, ref, duration, bn.RATE,
                                 current=cl.ROBUSTNESS_CURRENT, seed=seed, estimator=est,
                                 controller=built.controller)
    m = sl.navigation_metrics(out, bn.SETTLE, converged_time=duration / 2.0)
    return nominal, setting, scenario, m['disturbance_relative_error']


def main():
    """Run the grid and print the current errors."""
    p = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    p.add_argument('--duration', type=float, default=40.0, help='simulated s per run')
    p.add_argument('--seed', type=int, default=1, help='sensor and current seed')
    p.add_argument('--jobs', type=int, default=2, help='worker processes')
    args = p.parse_args()
    todo = [(n, s, sc, args.duration, args.seed) for n in NOMINALS for s in SETTINGS
            for sc in SCENARIOS]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        err = {r[:3]: r[3] for r in pool.map(run_one, todo)}
    print(f'current error, BlueROV2 smc in the 0.3 m/s current, {args.duration:g} s, seed '
          f'{args.seed} (helix / station)\n')
    print('| estimator nominal | ' + ' | '.join(SETTINGS) + ' |')
    print('|---|' + '---|' * len(SETTINGS))
    for n in NOMINALS:
        cells = [' / '.join(f'{100 * err[(n, s, sc)]:.0f} %' for sc in SCENARIOS)
                 for s in SETTINGS]
        print(f'| {n} | ' + ' | '.join(cells) + ' |')


if __name__ == '__main__':
    main()
