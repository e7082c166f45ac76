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

"""The braking profile of the bounded approach and its tail (theory eqs. 7.2, 7.4, ``bounds``)."""

import math

import numpy as np
from numpy.testing import assert_allclose
import pytest

from uuv_smc.core.control import ops
from uuv_smc.core.control.approach import braking_decelerations
from uuv_smc.core.control.bounds import brake_velocity
from uuv_smc.core.control.builder import wrench_limits
from uuv_smc.core.model.dynamics import VehicleModel
from uuv_smc.core.model.vehicle_file import load_vehicle

#: Decelerations (m/s^2) per translation DOF, of the size of the shipped vehicles'.
A = np.array((2.9, 2.0, 2.6))
INV_A2 = list(1.0 / A ** 2)


def _bound(e):
    """Return sqrt(2 a(u) |e|), a(u) = 1 / |A^-1 u| (the profile's speed at e)."""
    e = np.asarray(e, dtype=float)
    return math.sqrt(2.0 * np.linalg.norm(e) ** 2 / np.linalg.norm(e / A))


def _scalar(k, e, e_dot):
    """Return (binds, f, f_dot) of the scalar backend, f = k e unbounded where it does not."""
    lim, out, out_d = brake_velocity(ops.SCALAR, list(k), list(e),
                                     None if e_dot is None else list(e_dot), INV_A2)
    if out is None:
        out = np.asarray(k) * np.asarray(e)
        out_d = None if e_dot is None else np.asarray(k) * np.asarray(e_dot)
    return lim, np.array(out), None if out_d is None else np.array(out_d)


def _cases(seed, n):
    """Yield (e, e_dot, k): errors of 10-40 m, gains 1-4 /s per DOF (f = k e binds)."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        u = rng.standard_normal(3)
        yield (rng.uniform(10.0, 40.0) * u / np.linalg.norm(u), rng.standard_normal(3),
               rng.uniform(1.0, 4.0, 3))


@pytest.mark.parametrize('seed', [1, 2, 3])
def test_over_the_profile_the_speed_is_cut_to_it_along_its_own_direction(seed):
    for e, e_dot, k in _cases(seed, 20):
        lim, out, _ = _scalar(k, e, e_dot)
        assert lim
        # on the profile, to rounding (rtol 1e-12), and parallel to f = k e
        f = k * e
        assert_allclose(np.linalg.norm(out), _bound(e), rtol=1e-12)
        assert_allclose(out / np.linalg.norm(out), f / np.linalg.norm(f), rtol=0, atol=1e-12)


@pytest.mark.parametrize('seed', [4, 5])
def test_inside_the_profile_it_binds_nowhere(seed):
    for e, e_dot, k in _cases(seed, 20):
        # the gain that puts f = k e just inside the profile, along e
        k = np.full(3, 0.999 * _bound(e) / np.linalg.norm(e))
        assert brake_velocity(ops.SCALAR, list(k), list(e), list(e_dot), INV_A2) == \
            (False, None, None)


def test_small_tracking_errors_never_reach_the_profile():
    # Lambda e_p binds only for |e_p| > 2 a(u) / Lambda^2: for the 2 Lambda = 2/s of a
    # shipped surface and a = 2 m/s^2, beyond 1 m; tracking errors of centimetres never do
    for scale in (1e-6, 1e-3, 1e-2, 0.1, 0.5):
        for e, e_dot, _ in _cases(6, 10):
            e = scale * e / np.linalg.norm(e)
            assert not _scalar((2.0, 2.0, 2.0), e, e_dot)[0]
    zero = [0.0, 0.0, 0.0]
    assert not _scalar((2.0, 2.0, 2.0), zero, zero)[0]     # e = 0: no division, no bound


@pytest.mark.parametrize('seed', [7, 8])
def test_the_derivative_is_the_bounded_speeds_time_derivative(seed):
    # central differences of the bounded f(e(t)) along straight lines; step 1e-6 s, the
    # difference quotient's error is O(h^2) plus rounding: rtol 1e-6 of its scale
    h = 1e-6
    for e, e_dot, k in _cases(seed, 20):
        lim, _, out_d = _scalar(k, e, e_dot)
        assert lim
        numeric = (_scalar(k, e + h * e_dot, None)[1]
                   - _scalar(k, e - h * e_dot, None)[1]) / (2.0 * h)
        assert_allclose(out_d, numeric, rtol=1e-6, atol=1e-6 * np.linalg.norm(numeric))


def test_a_batch_gets_each_case_the_scalar_bits():
    rows = list(_cases(9, 16))
    # half of the cases inside the profile (a small gain), half beyond it
    ks = [k if i % 2 else np.full(3, 0.5 * _bound(e) / np.linalg.norm(e))
          for i, (e, _, k) in enumerate(rows)]
    k_cols = [np.array([k[i] for k in ks]) for i in range(3)]
    e_cols = [np.array([r[0][i] for r in rows]) for i in range(3)]
    ed_cols = [np.array([r[1][i] for r in rows]) for i in range(3)]
    lim, out, out_d = brake_velocity(ops.ARRAY, k_cols, e_cols, ed_cols,
                                     [np.full(len(rows), x) for x in INV_A2])
    for j, (row, k) in enumerate(zip(rows, ks)):
        s_lim, s_out, s_d = _scalar(k, row[0], row[1])
        assert bool(lim[j]) == bool(s_lim)
        assert np.array_equal([out[i][j] for i in range(3)], s_out)
        assert np.array_equal([out_d[i][j] for i in range(3)], s_d)


@pytest.mark.parametrize('vehicle', ['bluerov2_heavy', 'rexrov'])
@pytest.mark.parametrize('fraction', [0.25, 0.5, 1.0])
def test_braking_at_a_over_the_fraction_takes_the_thrust_left_after_g(vehicle, fraction):
    params = load_vehicle(vehicle)
    model = VehicleModel(params)
    _, limits = wrench_limits(params)
    a = braking_decelerations(model, limits, fraction)
    assert np.all(a > 0.0)
    # M_ii a_i / fraction + |g_i| (level, at rest) is each translation DOF's whole thrust
    g0 = np.abs(model.g(np.array((1.0, 0.0, 0.0, 0.0))))[:3]
    assert_allclose(np.diag(model.M)[:3] * a / fraction + g0, np.asarray(limits)[:3],
                    rtol=1e-12)
    assert braking_decelerations(model, limits, 0.0) is None


# -- the approach's tail (theory eq. 7.4) --------------------------------------------------
R_H = 0.05


def _tail(k, k_x, e, e_dot, on=True):
    """Return (binds, f, f_dot) with the tail ``(k_x, R_H, on)``, f = the law's where off."""
    lim, out, out_d = brake_velocity(ops.SCALAR, list(k), list(e),
                                     None if e_dot is None else list(e_dot), INV_A2,
                                     (list(k_x), R_H, on))
    if out is None:
        out = np.asarray(k) * np.asarray(e)
        out_d = None if e_dot is None else np.asarray(k) * np.asarray(e_dot)
    return lim, np.array(out), None if out_d is None else np.array(out_d)


def _tail_cases(seed, n, lo, hi):
    """Yield (e, e_dot, k, k_x): errors of lo-hi m, slopes 0.5-2 /s, tail slopes 1-4 /s."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        u = rng.standard_normal(3)
        yield (rng.uniform(lo, hi) * u / np.linalg.norm(u), rng.standard_normal(3),
               rng.uniform(0.5, 2.0, 3), rng.uniform(1.0, 4.0, 3))


@pytest.mark.parametrize('seed', [11, 12])
def test_the_tail_raises_the_slope_beyond_its_radius_and_is_continuous_at_it(seed):
    for e, e_dot, k, k_x in _tail_cases(seed, 20, 0.06, 0.3):
        lim, out, _ = _tail(k, k_x, e, e_dot)
        if lim:
            continue
        n = np.linalg.norm(e)
        # f = k e + k_x (|e| - r_h) e / |e|, to rounding
        assert_allclose(out, k * e + k_x * (n - R_H) * e / n, rtol=1e-12, atol=1e-15)
        # at the radius (and inside it) the linear law's speed, whatever k_x
        at = e * R_H / n
        assert_allclose(_tail(k, k_x, at, e_dot)[1], k * at, rtol=1e-12, atol=1e-15)
        assert brake_velocity(ops.SCALAR, list(k), list(0.5 * at), list(e_dot), INV_A2,
                              (list(k_x), R_H, True)) == (False, None, None)
        # off: the law's speed
        assert brake_velocity(ops.SCALAR, list(k), list(e), list(e_dot), INV_A2,
                              (list(k_x), R_H, False)) == (False, None, None)


@pytest.mark.parametrize('seed,lo,hi', [(13, 0.06, 0.1), (14, 1.0, 30.0)])
def test_the_tail_derivative_is_its_speeds_time_derivative(seed, lo, hi):
    # the tail alone (small errors) and the tail under the braking bound (large): central
    # differences, step 1e-6 s, rtol 1e-6 of the scale (as above)
    h = 1e-6
    binds = []
    for e, e_dot, k, k_x in _tail_cases(seed, 20, lo, hi):
        lim, _, out_d = _tail(k, k_x, e, e_dot)
        binds.append(bool(lim))
        numeric = (_tail(k, k_x, e + h * e_dot, None)[1]
                   - _tail(k, k_x, e - h * e_dot, None)[1]) / (2.0 * h)
        assert_allclose(out_d, numeric, rtol=1e-6, atol=1e-6 * np.linalg.norm(numeric))
    # both regimes are exercised
    assert not any(binds) if hi < 1.0 else all(binds)


def test_a_batch_with_the_tail_on_in_some_cases_gets_each_case_the_scalar_bits():
    rows = list(_tail_cases(15, 16, 0.06, 20.0))
    on = np.array([i % 3 != 0 for i in range(len(rows))])
    cols = [[np.array([r[j][i] for r in rows]) for i in range(3)] for j in range(4)]
    lim, out, out_d = brake_velocity(ops.ARRAY, cols[2], cols[0], cols[1],
                                     [np.full(len(rows), x) for x in INV_A2],
                                     (cols[3], R_H, on))
    for j, (e, e_dot, k, k_x) in enumerate(rows):
        s_lim, s_out, s_d = _tail(k, k_x, e, e_dot, bool(on[j]))
        assert bool(lim[j]) == bool(s_lim)
        assert np.array_equal([out[i][j] for i in range(3)], s_out)
        assert np.array_equal([out_d[i][j] for i in range(3)], s_d)
