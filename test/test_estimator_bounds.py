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
The estimator's damping scale stays in its physical range (a study case that lost it).

``uuv_smc_study --sensors`` (12 BlueROV2 cases, [WU] nominal) lost two station-keeping
runs: in case 3 under the PID, a run of large innovations after the first late USBL fix
drove the log damping scale to 4590, the model's damping became so stiff that the 20 ms
RK4 prediction diverged, and the estimate left with a current of 1161 m/s; the vehicle,
flying on it, pitched 50 deg and ended 10 m away.
"""

import math

import numpy as np
import pytest

from uuv_smc.core.config import read_ros_params
from uuv_smc.core.config import resolve_config
from uuv_smc.core.control.builder import build_controller
from uuv_smc.core.estimation import EstimatorConfig
from uuv_smc.core.estimation.config import MAX_DAMPING_SCALE
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.core.simulation import sensed_loop
from uuv_smc.core.simulation import study
from uuv_smc.core.simulation.spread import case_sea
from uuv_smc.core.simulation.spread import draw_case
from uuv_smc.core.simulation.spread import parse_spread
from uuv_smc.core.simulation.spread import perturb_vehicle


def _fly_study_case(case, ctype, duration):
    import yaml

    base = load_vehicle('bluerov2_heavy')
    with open(resolve_config('study_spread')) as fh:
        spread = parse_spread(yaml.safe_load(fh)['spread'], base)
    values = draw_case(spread, 0, case)
    plant = perturb_vehicle(base, values)
    current, _ = case_sea(values)
    built = build_controller(study.variant_params(
        read_ros_params(resolve_config('smc_bluerov2_heavy')), ctype))
    rate = values['control_rate']
    est = sensed_loop.make_estimator('model', built.vehicle,
                                     sensed_loop.LOOP_ESTIMATOR_CONFIG)
    lag = min(t.time_constant for t in plant.thrusters if t.time_constant > 0.0)
    out = sensed_loop.simulate_sensed(
        plant, built.vehicle, None, None, study.make_reference('station', duration, rate),
        duration, control_rate=rate, current=current, seed=values['sim_seed'],
        controller=built.controller, substep=min(study.STUDY_SUBSTEP, lag / 3.0),
        estimator=est)
    return out, est


@pytest.mark.parametrize('case, ctype', [(3, 'pid'), (4, 'smc')])
def test_the_study_cases_that_diverged_hold_their_estimate(case, ctype):
    # Before the bound: case 3 pid 170 m of position-estimate error at 1.3 s; case 4 smc
    # an overflow. Measured with it (40 s): 0.13-0.22 m, the USBL's.
    out, est = _fly_study_case(case, ctype, 12.0)
    error = np.linalg.norm(out['p_hat'] - out['p'], axis=1)
    assert np.max(error) < 1.0, np.max(error)
    assert np.max(np.abs(out['disturbance'])) < 1.0          # a current, m/s
    eta = est.estimate(est.t).model_error[:6]
    assert np.all(np.abs(eta) <= math.log(MAX_DAMPING_SCALE) + 1e-12), eta


def test_the_bound_is_only_on_the_damping_scale():
    assert EstimatorConfig().scales_damping
    assert EstimatorConfig(model_error='bias').scales_damping is False
    assert EstimatorConfig(disturbance='force').scales_damping      # auto: damping
