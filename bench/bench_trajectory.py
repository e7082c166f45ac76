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
Benchmark the trajectory planner and samplers (plain script, prints numbers and ratios).

* Planning a 100-waypoint path (goal: < 50 ms), against a baseline measured in the same
  run: rest-to-rest minimum-jerk segments with closed-form durations (no search, stops
  at every waypoint). Also prints how much shorter in time the planned path is.
* Sampling cost per point: ``SampledTrajectory.sample`` (the controller's scalar path),
  ``sample_many`` (the evaluator's vectorised path) and the continuous plan's samplers,
  against a baseline of per-axis linear interpolation (``numpy.interp``) building the
  same ``DesiredState``.

Usage: ``python bench/bench_trajectory.py [--repeat N]``.
"""

import argparse
import math
import time

import numpy as np

from uuv_smc.core.geometry.state import DesiredState
from uuv_smc.core.trajectory import Limits
from uuv_smc.core.trajectory import plan_trajectory
from uuv_smc.core.trajectory.sampled import from_trajectory


def _best(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def _baseline_plan(start, wps, lim):
    """Rest-to-rest minimum-jerk durations per segment (closed form, python loop)."""
    pts = np.vstack([start[None, :], wps])
    total = 0.0
    for a, b in zip(pts[:-1], pts[1:]):
        d = float(np.linalg.norm(b - a))
        total += max(1.875 * d / lim.max_speed, math.sqrt(5.7735 * d / lim.max_accel))
    return total


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--repeat', type=int, default=7)
    args = parser.parse_args()
    lim = Limits(max_speed=1.0, max_accel=0.3, max_yaw_rate=0.5, max_yaw_accel=0.5)
    rng = np.random.default_rng(0)
    wps = np.cumsum(rng.uniform(-8.0, 8.0, (100, 3)), axis=0)
    start = DesiredState()

    print('== planning 100 waypoints (tangent yaw) ==')
    params = {'positions': wps, 'yaw_mode': 'tangent'}
    t_plan = _best(lambda: plan_trajectory('waypoints', params, start, lim), args.repeat)
    t_base = _best(lambda: _baseline_plan(start.p, wps, lim), args.repeat)
    plan = plan_trajectory('waypoints', params, start, lim)
    base_duration = _baseline_plan(start.p, wps, lim)
    print(f'planner            {t_plan * 1e3:8.2f} ms   (goal < 50 ms: '
          f'{"met" if t_plan < 0.05 else "MISSED"})')
    print(f'baseline rest2rest {t_base * 1e3:8.2f} ms   ratio planner/baseline '
          f'{t_plan / t_base:6.1f}')
    print(f'plan duration      {plan.duration:8.1f} s    rest-to-rest {base_duration:.1f} s '
          f'(ratio {plan.duration / base_duration:.2f})')
    for name, prm in (('lawnmower', {'rows': 6, 'row_length': 30.0, 'row_spacing': 5.0}),
                      ('circle', {'radius': 5.0}), ('figure_eight', {'length': 20.0,
                                                                     'width': 8.0})):
        t = _best(lambda: plan_trajectory(name, prm, start, lim), args.repeat)
        print(f'plan {name:13s} {t * 1e3:8.2f} ms')

    print('== sampling cost per point ==')
    sampled = from_trajectory(plan, 0.0, plan.t_start, plan.t_end, 0.1)
    n_scalar = 20000
    ts = rng.uniform(plan.t_start, plan.t_end, n_scalar)
    ts_many = rng.uniform(plan.t_start, plan.t_end, 60000)

    def scalar_sampled():
        for t in ts:
            sampled.sample(t)

    def scalar_plan():
        for t in ts[:2000]:
            plan.sample(t)

    times, px, py, pz = sampled.t, sampled.p[:, 0], sampled.p[:, 1], sampled.p[:, 2]
    q0 = sampled.q[0]

    def scalar_baseline():
        for t in ts:
            DesiredState(p=[np.interp(t, times, px), np.interp(t, times, py),
                            np.interp(t, times, pz)], q=q0)

    t_s = _best(scalar_sampled, 3) / n_scalar
    t_b = _best(scalar_baseline, 3) / n_scalar
    t_p = _best(scalar_plan, 3) / 2000
    t_m = _best(lambda: sampled.sample_many(ts_many), args.repeat) / ts_many.size
    t_pm = _best(lambda: plan.sample_many(ts_many), args.repeat) / ts_many.size
    print(f'points in the sampled plan: {len(sampled)} (0.1 s spacing)')
    print(f'SampledTrajectory.sample       {t_s * 1e6:8.2f} us/point   ratio vs baseline '
          f'{t_s / t_b:5.2f}')
    print(f'baseline np.interp x3 + state  {t_b * 1e6:8.2f} us/point')
    print(f'SampledTrajectory.sample_many  {t_m * 1e6:8.3f} us/point   (60k stamps: '
          f'{t_m * ts_many.size * 1e3:.1f} ms)   ratio vs baseline {t_m / t_b:6.3f}')
    print(f'Trajectory.sample (continuous) {t_p * 1e6:8.2f} us/point   ratio vs baseline '
          f'{t_p / t_b:5.2f}')
    print(f'Trajectory.sample_many         {t_pm * 1e6:8.3f} us/point   ratio vs baseline '
          f'{t_pm / t_b:6.3f}')
    budget = 1.0 / 500.0
    print(f'controller budget at 500 Hz: scalar sample uses {t_s / budget * 100:.2f} %')


if __name__ == '__main__':
    main()
