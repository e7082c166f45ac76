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
The navigation filter on the synthetic sensor runs of its tests: model-aided vs kinematic.

A 40 s BlueROV2 Heavy run ([VB] plant, ideal actuators, smooth open-loop wrench, 0.3 m/s
current to the north; ``test/estimation_synth.py``): IMU at 50 Hz (0.01 rad attitude,
0.005 rad/s rate noise, constant gyro bias), DVL at 5 Hz (0.02 m/s), depth at 10 Hz
(0.02 m), a horizontal USBL-like fix at 1 Hz, 1 s late (0.3 m), and a 5 s DVL dropout
from 20 s. The same samples go to the filter with the true nominal model, with the
mismatched [WU] model (as the shipped controller), each with the default model error
(the damping scale and a wrench bias estimated online, a horizontal current) and without
it (``model_error: none``), [WU] also with the damping scale alone (``damping``, with a
horizontal and with a 3-D current, the previous default), and in
kinematic (constant velocity) mode (and with [WU], no model error and the model's
process noise raised to 1 m/s^2/sqrt(Hz)). Printed
(a Markdown table, docs/estimation.md): position and velocity RMSE from 10 s, the
velocity RMSE outside the dropout (and its first second after), the position error
growth over the dropout, the current estimate at the end and the CPU time per
20 ms step.

Usage: ``.venv/bin/python bench/bench_estimator_synthetic.py``.
"""

import time

import benchlib  # noqa: F401  (puts test/ on sys.path)
from estimation_synth import make_run  # noqa: I100
from estimation_synth import params
from estimation_synth import run_filter
import numpy as np

from uuv_smc.core.estimation import ModelAidedEstimator

CURRENT = (0.3, 0.0, 0.0)
GAP = (20.0, 25.0)


def main():
    run = make_run(duration=40.0, current=CURRENT, dvl_gap=GAP)
    idx = np.round(np.arange(len(run.t))).astype(int)
    print('| filter | p RMSE (m) | v RMSE (m/s) | v RMSE, DVL on (m/s) | p error growth '
          'over the dropout (m) | current at 40 s (m/s, N E D) | CPU ms / step |')
    print('|---|---|---|---|---|---|---|')
    wu = params('bluerov2_heavy_wu')
    for label, vehicle, config in (
            ('model-aided (true model)', params(), None),
            ('model-aided (true model, model_error none)', params(), {'model_error': 'none'}),
            ('model-aided ([WU] model)', wu, None),
            ('model-aided ([WU], model_error damping)', wu, {'model_error': 'damping'}),
            ('model-aided ([WU], damping, 3-D current)', wu,
             {'model_error': 'damping', 'current_vertical': True}),
            ('model-aided ([WU], model_error none)', wu, {'model_error': 'none'}),
            ('model-aided ([WU], none, noise 1.0)', wu,
             {'model_error': 'none', 'sigma_linear_acceleration': 1.0}),
            ('kinematic', None, None)):
        est = ModelAidedEstimator(vehicle, config)
        start = time.process_time()
        out = run_filter(est, run)
        cpu = (time.process_time() - start) / len(run.t) * 1e3
        k = out['t'] >= 10.0
        ep = np.linalg.norm(out['p'] - run.p[idx], axis=1)
        ev = np.linalg.norm(out['nu'][:, :3] - run.nu[idx, :3], axis=1)
        i0, i1 = np.searchsorted(out['t'], GAP[0]), np.searchsorted(out['t'], GAP[1]) - 1
        growth = ep[i0:i1 + 1].max() - ep[i0]
        d = out['nav'][-1].disturbance
        on = k & ((out['t'] < GAP[0]) | (out['t'] >= GAP[1] + 1.0))
        current = 'n/a' if not np.any(d) else f'{d[0]:+.3f} {d[1]:+.3f} {d[2]:+.3f}'
        print(f'| {label} | {np.sqrt(np.mean(ep[k] ** 2)):.3f} | '
              f'{np.sqrt(np.mean(ev[k] ** 2)):.4f} | {np.sqrt(np.mean(ev[on] ** 2)):.4f} | '
              f'{growth:.3f} | {current} | {cpu:.2f} |')


if __name__ == '__main__':
    main()
