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
Benchmark and accuracy study of the core plant (uuv_smc.core.model.plant.Plant).

Prints
  1. microseconds per RK4 substep and per plant step (one 20 ms control period) at the
     default substep, and the real-time factor, for each vehicle;
  2. the same for a naive numpy baseline measured in this run (numpy arrays, the
     VehicleModel terms and ``np.linalg.solve`` per evaluation, same RK4), and the
     speed-up ratio;
  3. the accuracy study that chose DEFAULT_SUBSTEP: position error after 10 s of an
     aggressive manoeuvre (50 Hz zero-order-hold wrench commands up to 1.2x the
     thruster wrench limits, through allocation, saturation and thrust lag, in a 0.2 m/s
     current) against a 0.1 ms reference run.

Run: ``.venv/bin/python bench/bench_plant.py [--quick]``. Numbers, not assertions.
"""

import argparse
import math
import time

import numpy as np
from uuv_smc.core.geometry.rotations import quat_from_euler
from uuv_smc.core.model.dynamics import VehicleModel
from uuv_smc.core.model.plant import DEFAULT_SUBSTEP, Plant
from uuv_smc.core.model.thrusters import ThrusterAllocator
from uuv_smc.core.model.vehicle_file import load_vehicle

VEHICLES = ('bluerov2_heavy', 'bluerov2_heavy_wu', 'rexrov')
CONTROL_DT = 0.02
CURRENT = (0.2, -0.1, 0.05)
X0 = np.r_[0.0, 0.0, 0.0, quat_from_euler(0.1, -0.05, 0.3), np.zeros(6)]


class NaivePlant:
    """Straightforward numpy plant: arrays everywhere, np.linalg.solve per evaluation."""

    def __init__(self, params, substep, current):
        self.m = VehicleModel(params)
        self.alloc = ThrusterAllocator(params)
        self.tc = np.array([t.time_constant for t in params.thrusters])
        self.substep = substep
        self.vc = np.asarray(current, dtype=float)
        self.x = np.r_[X0, np.zeros(len(params.thrusters))]

    def f(self, x, cmd):
        m = self.m
        q, nu, thrust = x[3:7], x[7:13], x[13:]
        R = np.array([
            [1 - 2 * (q[2] ** 2 + q[3] ** 2), 2 * (q[1] * q[2] - q[0] * q[3]),
             2 * (q[1] * q[3] + q[0] * q[2])],
            [2 * (q[1] * q[2] + q[0] * q[3]), 1 - 2 * (q[1] ** 2 + q[3] ** 2),
             2 * (q[2] * q[3] - q[0] * q[1])],
            [2 * (q[1] * q[3] - q[0] * q[2]), 2 * (q[2] * q[3] + q[0] * q[1]),
             1 - 2 * (q[1] ** 2 + q[2] ** 2)]])
        T = 0.5 * np.array([[-q[1], -q[2], -q[3]], [q[0], -q[3], q[2]],
                            [q[3], q[0], -q[1]], [-q[2], q[1], q[0]]])
        v_c = R.T @ self.vc
        nu_r = nu - np.concatenate([v_c, np.zeros(3)])
        nu_c_dot = np.concatenate([-np.cross(nu[3:], v_c), np.zeros(3)])
        tau = self.alloc.T @ thrust
        rhs = (tau - m.C_RB(nu) @ nu - m.C_A(nu_r) @ nu_r - m.D(nu_r) @ nu_r - m.g(q)
               + m.M_A @ nu_c_dot)
        nu_dot = np.linalg.solve(m.M, rhs)
        return np.concatenate([R @ nu[:3], T @ nu[3:], nu_dot, (cmd - thrust) / self.tc])

    def step(self, dt, tau):
        cmd = np.clip(self.alloc.allocate(tau), self.alloc.f_min, self.alloc.f_max)
        n = max(1, math.ceil(dt / self.substep - 1e-9))
        h = dt / n
        x = self.x
        for _ in range(n):
            k1 = self.f(x, cmd)
            k2 = self.f(x + 0.5 * h * k1, cmd)
            k3 = self.f(x + 0.5 * h * k2, cmd)
            k4 = self.f(x + h * k3, cmd)
            x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            x[3:7] /= np.linalg.norm(x[3:7])
        self.x = x

    @property
    def p(self):
        return self.x[:3]


def manoeuvre(limits, k):
    """Return the aggressive wrench command of control step k (50 Hz, ZOH)."""
    t = k * CONTROL_DT
    s = np.array([math.sin(2 * math.pi * 0.5 * t), math.cos(2 * math.pi * 0.3 * t),
                  math.sin(2 * math.pi * 0.7 * t + 1), math.sin(2 * math.pi * 0.9 * t + 2),
                  math.cos(2 * math.pi * 0.4 * t + 0.5), math.sin(2 * math.pi * 0.6 * t)])
    return 1.2 * limits * np.sign(s) * np.sqrt(np.abs(s))


def run(plant, limits, duration):
    for k in range(int(round(duration / CONTROL_DT))):
        plant.step(CONTROL_DT, tau=manoeuvre(limits, k))
    return plant


def time_steps(plant, limits, n_steps):
    taus = [manoeuvre(limits, k) for k in range(n_steps)]
    t0 = time.perf_counter()
    for tau in taus:
        plant.step(CONTROL_DT, tau=tau)
    return (time.perf_counter() - t0) / n_steps


def time_substeps(plant, n_sub):
    t0 = time.perf_counter()
    plant.step(n_sub * plant.substep, tau=np.zeros(6))
    return (time.perf_counter() - t0) / n_sub


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--quick', action='store_true', help='fewer repetitions')
    args = parser.parse_args()
    n_steps = 200 if args.quick else 1000
    candidates = (0.02, 0.01, 0.005, 0.004, 0.0025, 0.002, 0.001)

    print(f'DEFAULT_SUBSTEP = {DEFAULT_SUBSTEP * 1e3:g} ms, control period '
          f'{CONTROL_DT * 1e3:g} ms, thrusters + allocation + lag, current {CURRENT} m/s')
    print()
    print('1) speed (best of 5; naive: best of 3)')
    header = (f'{"vehicle":<18} {"substep":>8} {"us/substep":>11} {"us/step":>9} '
              f'{"RTF":>7} {"naive us/step":>14} {"naive RTF":>10} {"speed-up":>9}')
    print(header)
    print('-' * len(header))
    for name in VEHICLES:
        v = load_vehicle(name)
        limits = ThrusterAllocator(v).wrench_limits
        for h in (DEFAULT_SUBSTEP, 0.001):
            fast = Plant(v, substep=h, current=CURRENT, x0=X0)
            sub = min(time_substeps(fast, 2000) for _ in range(5))
            step = min(time_steps(fast, limits, n_steps) for _ in range(5))
            naive = NaivePlant(v, h, CURRENT)
            n_naive = max(20, n_steps // 20)
            step_naive = min(time_steps(naive, limits, n_naive) for _ in range(3))
            print(f'{name:<18} {h * 1e3:>6.2f}ms {sub * 1e6:>11.2f} {step * 1e6:>9.1f} '
                  f'{CONTROL_DT / step:>7.0f} {step_naive * 1e6:>14.0f} '
                  f'{CONTROL_DT / step_naive:>10.1f} {step_naive / step:>8.1f}x')
    # the two implementations integrate the same equations
    v = load_vehicle('bluerov2_heavy')
    limits = ThrusterAllocator(v).wrench_limits
    a = run(Plant(v, substep=DEFAULT_SUBSTEP, current=CURRENT, x0=X0), limits, 2.0)
    b = run(NaivePlant(v, DEFAULT_SUBSTEP, CURRENT), limits, 2.0)
    print(f'fast vs naive position difference after 2 s: {np.linalg.norm(a.p - b.p):.2e} m')
    print()
    print('2) accuracy study: |p - p_ref| after 10 s, reference substep 0.1 ms')
    header = f'{"substep":>8} ' + ' '.join(f'{n:>18}' for n in VEHICLES)
    print(header)
    print('-' * len(header))
    refs = {}
    for name in VEHICLES:
        v = load_vehicle(name)
        limits = ThrusterAllocator(v).wrench_limits
        refs[name] = (v, limits, run(Plant(v, substep=1e-4, current=CURRENT, x0=X0),
                                     limits, 10.0).p)
    chosen = None
    for h in candidates:
        errs = []
        for name in VEHICLES:
            v, limits, p_ref = refs[name]
            p = run(Plant(v, substep=h, current=CURRENT, x0=X0), limits, 10.0).p
            errs.append(float(np.linalg.norm(p - p_ref)))
        divides = abs(0.01 / h - round(0.01 / h)) < 1e-9
        ok = max(errs) < 2e-7 and divides  # 5x margin below 1e-6 m
        if ok and chosen is None:
            chosen = h
        print(f'{h * 1e3:>6.2f}ms ' + ' '.join(f'{e:>18.2e}' for e in errs)
              + ('   <- largest with 5x margin dividing 10 ms' if ok and chosen == h
                 else ''))
    print(f'criterion: < 1e-6 m (chosen with a 5x margin and dividing both 10 and 20 ms '
          f'control periods): {chosen * 1e3 if chosen else float("nan"):g} ms; '
          f'DEFAULT_SUBSTEP = {DEFAULT_SUBSTEP * 1e3:g} ms')


if __name__ == '__main__':
    main()
