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
Benchmark of ``Controller.update`` (core law, no ROS): median and p99 microseconds.

The baseline, measured in the same run, is a naive textbook implementation of the same
default law (full 6x6 Coriolis matrix from ``skew`` blocks, ``quat_to_rotmat`` and
``quat_multiply`` from ``rotations.py``, ``np.block``, no caching). The goal is a
median under 50 us on this machine.

Run: ``python bench/bench_controller.py [--n N] [--braking ROUNDS] [--tail ROUNDS]``.
"""

import argparse
import time

import numpy as np

from uuv_smc.core.control.laws import make_controller
from uuv_smc.core.geometry.rotations import quat_conjugate
from uuv_smc.core.geometry.rotations import quat_from_euler
from uuv_smc.core.geometry.rotations import quat_multiply
from uuv_smc.core.geometry.rotations import quat_to_rotmat
from uuv_smc.core.geometry.rotations import skew
from uuv_smc.core.geometry.state import DesiredState
from uuv_smc.core.model.vehicle_file import load_vehicle


class NaiveSmc:
    """Same law as the default ``smc`` (integral surface, super-twisting), written plainly."""

    def __init__(self, params, gains):
        self.p = params
        self.g = gains
        self.z = np.zeros(6)
        self.v = np.zeros(6)

    def _coriolis_matrix(self, M, nu):
        a1 = M[:3, :3] @ nu[:3] + M[:3, 3:] @ nu[3:]
        a2 = M[3:, :3] @ nu[:3] + M[3:, 3:] @ nu[3:]
        return np.block([[np.zeros((3, 3)), -skew(a1)], [-skew(a1), -skew(a2)]])

    def update(self, t, p, q, nu, d, dt):
        g = self.g
        lam = np.diag(g['lambda'])
        k = np.diag(g['k'])
        R = quat_to_rotmat(q)
        J = np.block([[R.T, np.zeros((3, 3))], [np.zeros((3, 3)), R.T]])
        qe = quat_multiply(quat_conjugate(q), d.q)
        sg = 1.0 if qe[0] >= 0 else -1.0
        e = np.concatenate([R.T @ (d.p - p), 2 * sg * qe[1:]])
        nu_d = J @ np.concatenate([d.v, d.w])
        nt = nu_d - nu
        S_w = skew(nu[3:])
        e_dot = np.concatenate([nt[:3] - S_w @ e[:3],
                                sg * (qe[0] * np.eye(3) - skew(qe[1:])) @ nt[3:]])
        nu_d_dot = J @ np.concatenate([d.a, d.alpha]) - np.concatenate(
            [S_w @ nu_d[:3], S_w @ nu_d[3:]])
        s = nt + 2 * lam @ e + lam @ lam @ self.z
        eps = np.array(g['boundary_layer'])
        sat = np.clip(s / eps, -1, 1)
        da = np.array(g['sta_k1']) * np.sqrt(np.abs(s)) * sat + self.v + \
            np.array(g['rho']) * sat
        a = nu_d_dot + 2 * lam @ e_dot + lam @ lam @ e + k @ s + da
        M = self.p.M
        D = self.p.linear_damping + np.diag(self.p.quadratic_damping * np.abs(nu))
        kz = R.T @ np.array([0.0, 0.0, 1.0])
        W, B = self.p.weight, self.p.buoyancy
        gv = -np.concatenate([(W - B) * kz, np.cross(W * self.p.r_g - B * self.p.r_b, kz)])
        tau = M @ a + self._coriolis_matrix(M, nu) @ nu + D @ nu + gv
        self.z = self.z + e * dt
        self.v = self.v + np.array(g['sta_k2']) * sat * dt
        return tau


def _inputs(n, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        p = rng.normal(size=3)
        q = quat_from_euler(*rng.uniform(-0.3, 0.3, 2), rng.uniform(-3, 3))
        nu = rng.normal(scale=0.2, size=6)
        d = DesiredState(p=p + rng.normal(scale=0.1, size=3),
                         q=quat_from_euler(0.0, 0.0, rng.uniform(-3, 3)),
                         v=rng.normal(size=3) * 0.2, w=rng.normal(size=3) * 0.1,
                         a=rng.normal(size=3) * 0.05, alpha=np.zeros(3))
        out.append((p, q, nu, d))
    return out


def _time(fn, inputs):
    ts = np.empty(len(inputs))
    for i, (p, q, nu, d) in enumerate(inputs):
        t0 = time.perf_counter_ns()
        fn(0.02 * i, p, q, nu, d, 0.02)
        ts[i] = (time.perf_counter_ns() - t0) * 1e-3
    return ts


def main():
    """Print the timing table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--n', type=int, default=20000)
    ap.add_argument('--braking', type=int, default=0, metavar='ROUNDS',
                    help='also time the braking profile on against off, ROUNDS alternations')
    ap.add_argument('--tail', type=int, default=0, metavar='ROUNDS',
                    help='also time the approach tail on (approach_gain 2) against off (1)')
    args = ap.parse_args()
    params = load_vehicle('bluerov2_heavy_wu')
    inputs = _inputs(args.n)
    rows = []
    for name in ('smc', 'inverse_dynamics', 'pid'):
        ctrl = make_controller(name, params, {}, wrench_limits=np.full(6, 1e3))
        _time(ctrl.update, inputs[:500])
        rows.append((name, _time(ctrl.update, inputs)))
    base = NaiveSmc(params, make_controller('smc', params, {}).gains)
    _time(base.update, inputs[:500])
    naive = _time(base.update, inputs)
    med_base = np.median(naive)
    print(f'Controller.update, {args.n} calls (microseconds)')
    print(f'{"variant":<22}{"median":>10}{"p99":>10}{"naive/this":>12}')
    for name, ts in rows + [('naive smc (baseline)', naive)]:
        print(f'{name:<22}{np.median(ts):10.1f}{np.percentile(ts, 99):10.1f}'
              f'{med_base / np.median(ts):12.2f}')
    print(f'goal: smc median < 50 us -> {"met" if np.median(rows[0][1]) < 50 else "NOT met"}')
    if args.braking:
        _option_cost(params, inputs[:2000], args.braking, 'braking profile (theory eq. 7.2)',
                     'braking_fraction', 0.0, 0.5)
    if args.tail:
        _option_cost(params, inputs[:2000], args.tail, 'approach tail (theory eq. 7.4)',
                     'approach_gain', 1.0, 2.0)


def _option_cost(params, inputs, rounds, label, gain, off, on):
    """Print what a gain's ``on`` value costs against ``off``, alternated in-process."""
    print(f'{label}, median of {rounds} alternations of {len(inputs)} calls:')
    for name in ('smc', 'pid'):
        med = {off: [], on: []}
        for _ in range(rounds):
            for value in med:
                ctrl = make_controller(name, params, {gain: value},
                                       wrench_limits=np.full(6, 1e3))
                _time(ctrl.update, inputs[:200])
                med[value].append(np.median(_time(ctrl.update, inputs)))
        ratio = np.median(np.array(med[on]) / np.array(med[off]))
        print(f'  {name:<6} off {np.median(med[off]):6.1f} us, on {np.median(med[on]):6.1f} us:'
              f' on/off {ratio:.3f}')


if __name__ == '__main__':
    main()
