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
Benchmark building and taking in long trajectory messages (issue 11: 2.9 s and 3.9 s).

For N points (default 20000, the generator's ``max_points``, and 100000):

* publish side: :func:`uuv_smc.nodes.conversions.make_trajectory_cdr` (numpy CDR) against
  the baseline :func:`~uuv_smc.nodes.conversions.make_trajectory_msg` (rclpy objects)
  plus ``serialize_message``;
* receive side: :func:`~uuv_smc.nodes.conversions.trajectory_cdr_to_arrays` on the raw
  bytes plus the ``SampledTrajectory`` the controller builds, against the baseline
  ``deserialize_message`` + :func:`~uuv_smc.nodes.conversions.trajectory_to_arrays`
  plus the same ``SampledTrajectory``; and the refusal of a trajectory above
  ``max_trajectory_points`` (point count read from the header only).

Prints seconds (best of ``--repeat``) and the ratio baseline / new, measured in the same
run. Usage: ``python bench/bench_trajectory_io.py [--points 20000 100000] [--repeat 3]``.
"""

import argparse
import time

import numpy as np
from rclpy.serialization import deserialize_message
from rclpy.serialization import serialize_message
from trajectory_msgs.msg import MultiDOFJointTrajectory

from uuv_smc.core.trajectory.sampled import SampledTrajectory
from uuv_smc.nodes import conversions
from uuv_smc.nodes.common import FrameConfig

FRAMES = FrameConfig('enu_flu', 'odom', 'base_link')


def _best(fn, repeat):
    best = float('inf')
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _arrays(n):
    rng = np.random.default_rng(0)
    p = np.cumsum(rng.normal(scale=0.01, size=(n, 3)), axis=0)
    yaw = np.cumsum(rng.normal(scale=0.001, size=n))
    q = np.stack([np.cos(yaw / 2), np.zeros(n), np.zeros(n), np.sin(yaw / 2)], axis=1)
    v, w, a, alpha = (rng.normal(size=(n, 3)) for _ in range(4))
    return np.arange(n) * 0.1, p, q, v, w, a, alpha


def _sampled(arr):
    return SampledTrajectory(arr['t'], arr['p'], arr['q'], arr['v'], arr['w'], arr['a'],
                             arr['alpha'])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--points', type=int, nargs='+', default=[20000, 100000])
    parser.add_argument('--repeat', type=int, default=3)
    args = parser.parse_args()
    print(f'{"points":>8} {"side":>8} {"baseline s":>11} {"new s":>9} {"ratio":>7}')
    for n in args.points:
        times = _arrays(n)
        base_pub = _best(lambda: serialize_message(
            conversions.make_trajectory_msg(0, *times, FRAMES)), args.repeat)
        new_pub = _best(lambda: conversions.make_trajectory_cdr(0, *times, FRAMES),
                        args.repeat)
        print(f'{n:>8} {"publish":>8} {base_pub:>11.4f} {new_pub:>9.4f} '
              f'{base_pub / new_pub:>6.0f}x')
        data = conversions.make_trajectory_cdr(0, *times, FRAMES)
        base_rx = _best(lambda: _sampled(conversions.trajectory_to_arrays(
            deserialize_message(data, MultiDOFJointTrajectory), FRAMES)), args.repeat)
        new_rx = _best(lambda: _sampled(conversions.trajectory_cdr_to_arrays(data, FRAMES)),
                       args.repeat)
        print(f'{n:>8} {"receive":>8} {base_rx:>11.4f} {new_rx:>9.4f} '
              f'{base_rx / new_rx:>6.0f}x')
        refuse = _best(lambda: _refuse(data), args.repeat)
        print(f'{n:>8} {"refuse":>8} {base_rx:>11.4f} {refuse:>9.6f} '
              f'{base_rx / refuse:>6.0f}x')


def _refuse(data):
    try:
        conversions.trajectory_cdr_to_arrays(data, FRAMES, max_points=1000)
    except conversions.MessageRejected:
        return
    raise AssertionError('not refused')


if __name__ == '__main__':
    main()
