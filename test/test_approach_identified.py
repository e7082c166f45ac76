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
Large steps flown on an identified model: the damping of the bounded approach (eq. 7.7).

The shipped BlueROV2 controller's nominal is the [WU] set, whose damping is 5-10x below
the simulated vehicle's. A user who identifies the vehicle (``identify_vehicle``) flies its
own damping instead, and there, in a 0.3 m/s current, the damping fed forward at the
velocity flown, ``D(nu) nu``, held a runaway: the current carried the vehicle past the
target at 1.08 m/s, ``D(nu) nu`` at that ground speed asked for more than the thrusters
give, the wrench saturated forward and the vehicle left at full thrust (100 m off after
two minutes). Fed forward as ``D(nu) nu_r'`` on the bounded reference, the damping turns
with the reference (docs/theory.md sec. 7.2, eq. 7.7).
"""

from concurrent.futures import ProcessPoolExecutor
import math

from hypothesis import given
from hypothesis import HealthCheck
from hypothesis import Phase
from hypothesis import settings
from hypothesis import strategies as st
import numpy as np
import pytest

from uuv_smc.core.simulation.step_response import step_case

#: The controller's nominal: the simulated vehicle's own file (what identification gives).
IDENTIFIED = {'vehicle_config': 'bluerov2_heavy'}


def _current(dyaw):
    return 0.3 * np.array((math.cos(dyaw), math.sin(dyaw), 0.0))


@pytest.mark.slow
@pytest.mark.parametrize('ctype, direction, distance, yaw_deg', [
    # never arrived before: ran away with the current at full thrust
    ('inverse_dynamics', (-0.616, 0.667, 0.418), 37.8, -170.1),
    ('inverse_dynamics', (0.077, -0.871, -0.485), 42.1, -86.4),
    ('smc', (-0.616, 0.667, 0.418), 37.8, -170.1),
])
def test_a_step_in_a_current_on_the_identified_model_arrives_upright_and_on_time(
        ctype, direction, distance, yaw_deg):
    dyaw = math.radians(yaw_deg)
    direction = np.asarray(direction) / np.linalg.norm(direction)
    m = step_case('bluerov2_heavy', ctype, direction, distance, dyaw, _current(dyaw),
                  overrides=IDENTIFIED)
    assert max(m['max_roll_deg'], m['max_pitch_deg']) <= 10.0, m
    assert m['final_error_m'] <= 0.1, m
    assert m['arrival_s'] <= m['allowed_s'], m


def _case(args):
    ctype, direction, distance, dyaw, with_current = args
    m = step_case('bluerov2_heavy', ctype, np.asarray(direction), distance, dyaw,
                  _current(dyaw) if with_current else None, horizon=2.0,
                  overrides=IDENTIFIED)
    return args, m


_unit = st.tuples(*[st.floats(-1.0, 1.0)] * 3).map(np.array).filter(
    lambda v: np.linalg.norm(v) > 0.2).map(lambda v: tuple(v / np.linalg.norm(v)))
_steps = st.tuples(st.sampled_from(('smc', 'inverse_dynamics', 'pid')), _unit,
                   st.floats(0.5, 50.0), st.floats(-math.pi, math.pi), st.booleans())


@pytest.mark.slow
@settings(max_examples=1, deadline=None, derandomize=True, database=None,
          phases=[Phase.generate],
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                 HealthCheck.data_too_large])
@given(steps=st.lists(_steps, min_size=40, max_size=40))
def test_any_step_on_the_identified_model_arrives_upright(steps):
    # 40 hypothesis-drawn steps, every law, calm water or the current, flown on two
    # processes: within 10 deg, and within 0.1 m by 2 x the thrust-limited time + the
    # linear law's time + 3 s (half of the inverse_dynamics steps never arrived before)
    with ProcessPoolExecutor(2) as pool:
        results = list(pool.map(_case, steps))
    bad = [f'{a[0]} {a[2]:.1f} m along {np.round(a[1], 2)}, yaw {math.degrees(a[3]):.0f} '
           f'deg, current {a[4]}: roll {m["max_roll_deg"]:.1f}, pitch {m["max_pitch_deg"]:.1f}'
           f' deg, final {m["final_error_m"]:.3f} m'
           for a, m in results
           if max(m['max_roll_deg'], m['max_pitch_deg']) > 10.0 or m['final_error_m'] > 0.1]
    assert not bad, '\n'.join(bad)
