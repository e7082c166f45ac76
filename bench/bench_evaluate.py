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
Throughput of evaluate_bag on a synthetic 10-minute 100 Hz run.

The bag (written with rosbags) holds odometry, cmd_wrench, the two controller debug
topics at the control rate (4 x 60 000 messages for 10 min at 100 Hz) and one helix
trajectory with points every 0.1 s. Printed: evaluation time and messages per second of
``read_bag + evaluate`` and of the full CLI (with plots), and the ratio against a
baseline measured in the same run: the plain rosbags loop that reads and deserializes
the same messages and does nothing else. Goal: under 10 s for the whole evaluation.

Usage: ``python bench/bench_evaluate.py [--minutes 10] [--rate 100] [--storage mcap]``
"""

import argparse
import contextlib
import io
from pathlib import Path
import shutil
import sys
import tempfile
import time

import numpy as np

from uuv_smc.bag.messages import float_array_bag_msg
from uuv_smc.bag.messages import odometry_bag_msg
from uuv_smc.bag.messages import trajectory_bag_msg
from uuv_smc.bag.messages import wrench_bag_msg
from uuv_smc.bag.reader import read_bag
from uuv_smc.bag.topics import FLOAT_ARRAY
from uuv_smc.bag.topics import ODOMETRY
from uuv_smc.bag.topics import TRAJECTORY
from uuv_smc.bag.topics import typestore
from uuv_smc.bag.topics import WRENCH
from uuv_smc.bag.writer import BagWriter
from uuv_smc.bag.writer import STORAGES
from uuv_smc.core.geometry.rotations import quat_from_axis_angle
from uuv_smc.tools import evaluate_bag


def write_bag(path, minutes, rate, storage):
    """Write the synthetic run; return the number of messages."""
    rng = np.random.default_rng(1)
    n = int(minutes * 60 * rate)
    t = np.arange(n) / rate
    radius, omega, climb = 5.0, 0.1, 0.02
    tp = np.arange(0.0, t[-1] + 1.0, 0.1)

    def helix(tt):
        p = np.column_stack([radius * np.cos(omega * tt), radius * np.sin(omega * tt),
                             -climb * tt])
        v = np.column_stack([-radius * omega * np.sin(omega * tt),
                             radius * omega * np.cos(omega * tt), np.full(tt.size, -climb)])
        a = np.column_stack([-radius * omega ** 2 * np.cos(omega * tt),
                             -radius * omega ** 2 * np.sin(omega * tt), np.zeros(tt.size)])
        q = np.array([quat_from_axis_angle([0, 0, 1], omega * x + np.pi / 2) for x in tt])
        return p, q, v, a

    count = 0
    with BagWriter(path, storage=storage) as bag:
        for topic, kind in (('/odom', ODOMETRY), ('/trajectory', TRAJECTORY),
                            ('/cmd_wrench', WRENCH),
                            ('/smc_controller/sliding_surface', FLOAT_ARRAY),
                            ('/smc_controller/tracking_error', FLOAT_ARRAY)):
            bag.add_topic(topic, kind, latched=topic == '/trajectory')
        pp, qq, vv, aa = helix(tp)
        bag.write('/trajectory', 0, trajectory_bag_msg(
            0.0, tp, pp, qq, v=vv, a=aa, w=np.tile([0, 0, omega], (tp.size, 1))))
        count += 1
        p, q, v, _ = helix(t)
        p += 0.05 * rng.normal(size=p.shape)
        tau = 20.0 * rng.normal(size=(n, 6))
        s = rng.normal(size=(n, 6))
        for k in range(n):
            t_ns = int(round(t[k] * 1e9))
            bag.write('/odom', t_ns, odometry_bag_msg(t[k], p[k], q[k], np.r_[v[k], 0, 0, 0]))
            bag.write('/cmd_wrench', t_ns, wrench_bag_msg(t[k], tau[k]))
            bag.write('/smc_controller/sliding_surface', t_ns, float_array_bag_msg(s[k]))
            bag.write('/smc_controller/tracking_error', t_ns, float_array_bag_msg(s[k]))
            count += 4
    return count


def raw_read(path):
    """Iterate over every serialized message with rosbags; return seconds."""
    from rosbags.rosbag2 import Reader
    start = time.perf_counter()
    with Reader(path) as reader:
        for _ in reader.messages():
            pass
    return time.perf_counter() - start


def baseline(path):
    """Read and deserialize every message with rosbags, nothing else; return seconds."""
    from rosbags.rosbag2 import Reader
    ts = typestore()
    start = time.perf_counter()
    with Reader(path) as reader:
        for conn, _, raw in reader.messages():
            ts.deserialize_cdr(raw, conn.msgtype)
    return time.perf_counter() - start


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--minutes', type=float, default=10.0)
    parser.add_argument('--rate', type=float, default=100.0)
    parser.add_argument('--storage', choices=STORAGES, default='mcap')
    args = parser.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix='bench_evaluate_'))
    try:
        bag = tmp / 'run'
        start = time.perf_counter()
        count = write_bag(bag, args.minutes, args.rate, args.storage)
        print(f'bag: {count} messages ({args.minutes:g} min at {args.rate:g} Hz, '
              f'{args.storage}) written in {time.perf_counter() - start:.1f} s')

        t_raw = raw_read(bag)
        t_base = baseline(bag)
        start = time.perf_counter()
        data = read_bag(bag)
        t_read = time.perf_counter() - start
        start = time.perf_counter()
        ev = evaluate_bag.evaluate(data)
        t_eval = time.perf_counter() - start
        t_core = t_read + t_eval
        start = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):
            code = evaluate_bag.main([str(bag), '--json', str(tmp / 'm.json'),
                                      '--plot', str(tmp / 'plots'), '--no-progress'])
        t_cli = time.perf_counter() - start
        if code != 0:
            print('evaluate_bag failed', file=sys.stderr)
            return 1
        params = tmp / 'smc.yaml'
        params.write_text('smc_controller:\n  ros__parameters:\n    controller_type: smc\n'
                          '    vehicle_config: bluerov2_heavy\n', encoding='utf-8')
        start = time.perf_counter()
        ev_replay = evaluate_bag.evaluate(data, replay=evaluate_bag.load_replay(params))
        t_replay = time.perf_counter() - start
        print(f'rosbags raw read only (no deserialize):    {t_raw:7.2f} s  '
              f'{count / t_raw:10.0f} msg/s')
        print(f'baseline (rosbags read + deserialize all): {t_base:7.2f} s  '
              f'{count / t_base:10.0f} msg/s')
        print(f'read_bag (selected topics, typed arrays):  {t_read:7.2f} s  '
              f'{count / t_read:10.0f} msg/s')
        print(f'evaluate (sampling + metrics):             {t_eval:7.2f} s')
        print(f'read_bag + evaluate:                       {t_core:7.2f} s  '
              f'{count / t_core:10.0f} msg/s   ratio vs baseline {t_base / t_core:5.2f}x')
        print(f'CLI with JSON and plots:                   {t_cli:7.2f} s  '
              f'{count / t_cli:10.0f} msg/s   ratio vs baseline {t_base / t_cli:5.2f}x')
        print(f'evaluate with --replay (smc core):         {t_replay:7.2f} s  '
              f'{1e6 * t_replay / ev_replay.metrics["samples"]:6.1f} us per odometry sample')
        print(f'goal: < 10 s for the CLI -> {"met" if t_cli < 10.0 else "NOT met"}; '
              f'position RMSE {ev.metrics["position_rmse_m"]:.4f} m '
              f'(expected ~{0.05 * np.sqrt(3):.4f} m from the 5 cm noise per axis)')
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
