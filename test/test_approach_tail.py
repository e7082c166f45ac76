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
The tail of a bounded approach (theory eq. 7.4) in the closed loop.

It latches only once the translation has been bounded, so ordinary tracking is flown to
the bit as without it; after a large step it shortens the linear law's slow tail; and it
is every law's default. The 200 hypothesis steps of
test_approach.py fly it too (tilt and arrival).
"""

import math

import numpy as np
from numpy.testing import assert_array_equal
import pytest

from uuv_smc.core.config import read_ros_params
from uuv_smc.core.config import resolve_config
from uuv_smc.core.control import builder
from uuv_smc.core.control.gains import default_gains
from uuv_smc.core.control.gains import schema_prefix
from uuv_smc.core.geometry.rotations import quat_from_euler
from uuv_smc.core.geometry.state import DesiredState
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.core.simulation import closed_loop as cl
from uuv_smc.core.simulation.batch import ControllerBatch
from uuv_smc.core.simulation.step_response import step_case

OFF = 1.0


def _fly(vehicle, ctype, reference, duration, gain, current=None):
    params = read_ros_params(resolve_config(f'smc_{vehicle}'))
    params['controller_type'] = ctype
    block = schema_prefix(ctype)
    params[f'{block}.approach_gain'] = gain
    b = builder.build_controller(params)
    name = read_ros_params(resolve_config(f'plant_{vehicle}'), 'plant_simulator')
    return cl.simulate(load_vehicle(name['vehicle_config']), b.vehicle, ctype, None,
                       reference, duration, controller=b.controller, current=current,
                       noise=cl.ROBUSTNESS_NOISE, seed=3)


@pytest.mark.parametrize('vehicle', ['bluerov2_heavy', 'rexrov'])
@pytest.mark.parametrize('ctype', ['smc', 'inverse_dynamics', 'pid'])
def test_tracking_a_helix_is_the_same_to_the_bit_with_a_steep_tail(vehicle, ctype):
    # the robustness scenario's helix, current and noise: the bound never binds, so the
    # tail never latches, however steep
    ref = cl.AnalyticHelix()
    runs = [_fly(vehicle, ctype, ref, 15.0, g, cl.ROBUSTNESS_CURRENT) for g in (OFF, 5.0)]
    for key in ('p', 'q', 'nu', 'tau'):
        assert np.array_equal(runs[0][key], runs[1][key]), key


@pytest.mark.parametrize('vehicle,distance', [('rexrov', 4.5), ('bluerov2_heavy', 6.7)])
def test_the_tail_shortens_the_arrival_after_a_large_step(vehicle, distance):
    # a step along surge and heave from rest, calm water: with the default tail the
    # arrival within 0.1 m comes at least 20 % earlier than with the tail off
    d = np.array((1.0, 0.0, 0.5)) / math.sqrt(1.25)
    on = step_case(vehicle, 'smc', d, distance, 0.0)
    off = step_case(vehicle, 'smc', d, distance, 0.0, overrides={'smc.approach_gain': OFF})
    assert on['final_error_m'] <= 0.1 and off['final_error_m'] <= 0.1
    assert on['arrival_s'] <= 0.8 * off['arrival_s'], (on['arrival_s'], off['arrival_s'])
    assert max(on['max_roll_deg'], on['max_pitch_deg']) <= 10.0


@pytest.mark.parametrize('ctype', ['smc', 'pid'])
def test_the_tail_is_on_for_every_law(ctype):
    # the PID too, now that it feeds its braking reference's change of speed forward
    # (theory eq. 7.5)
    assert default_gains(ctype)['approach_gain'] > OFF


@pytest.mark.parametrize('ctype', ['smc', 'pid'])
def test_a_batch_with_the_tail_on_and_off_gives_each_controller_its_bits(ctype):
    # four RexROV controllers whose approach_gain differs (1 = off), alternately far from
    # the reference (the bound binds: the tail latches where on) and near it (the tail
    # acts): every output bit-identical to the controller's own
    rng = np.random.default_rng(5)
    flats = []
    for gain in (1.0, 2.0, 3.0, 1.0):
        params = read_ros_params(resolve_config('smc_rexrov'))
        params['controller_type'] = ctype
        params[f'{schema_prefix(ctype)}.approach_gain'] = gain
        flats.append(params)
    alone = [builder.build_controller(f).controller for f in flats]
    batch = ControllerBatch([builder.build_controller(f).controller for f in flats])
    desired = DesiredState.hold((1.0, -2.0, 3.0), quat_from_euler(0.0, 0.0, 2.0))
    latched = set()
    for k in range(60):
        far = 0.3 if k % 3 else 20.0
        p = np.array((1.0, -2.0, 3.0)) + rng.normal(0.0, far, (4, 3))
        q = np.array([quat_from_euler(*rng.normal(0.0, 0.1, 3)) for _ in range(4)])
        nu = rng.normal(0.0, 0.3, (4, 6))
        tau, sat, _, _, _ = batch.update(p, q, nu, desired, 0.02)
        for b, c in enumerate(alone):
            out = c.update(0.0, p[b], q[b], nu[b], desired, 0.02)
            assert_array_equal(tau[b], out.tau)
            assert sat[b] == out.saturated
            if c._state.tail_on:
                latched.add(b)
        assert_array_equal(batch._state.tail_on, [c._state.tail_on for c in alone])
    # the tail latched where it is on, and never where it is off
    assert latched == {1, 2}


@pytest.mark.parametrize('speed,latches', [(0.0, True), (0.005, True), (0.4, False)])
def test_the_tail_latches_only_toward_a_reference_at_rest(speed, latches):
    # 20 m from the reference, the bound binds; the tail latches toward a point (or a
    # reference creeping below TAIL_STILL), not toward a moving one, which the vehicle
    # catches up at its tuned gains (a helix in a 0.45 m/s current flew 25 % worse so)
    params = read_ros_params(resolve_config('smc_rexrov'))
    c = builder.build_controller(params).controller
    desired = DesiredState(p=np.array((20.0, 0.0, 0.0)), q=np.array((1.0, 0.0, 0.0, 0.0)),
                           v=np.array((0.0, speed, 0.0)))
    seen = False
    for _ in range(10):
        out = c.update(0.0, np.zeros(3), np.array((1.0, 0.0, 0.0, 0.0)), np.zeros(6),
                       desired, 0.02)
        assert out.saturated or np.all(np.isfinite(out.tau))
        seen |= bool(c._state.tail_on)
    assert seen == latches
