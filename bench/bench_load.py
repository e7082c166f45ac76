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
Sustained and burst load on smc_controller through DDS, beside a bare echo node.

The ``smc_controller`` console script and the bare echo node (``bench/echo_node.py``)
run as processes on a private domain (loopback only); this process drives each in turn
with odometry (reliable, depth 1, as ``plant_simulator`` publishes it) and records every
``cmd_wrench`` answer by stamp:

1. Sustained: ``--rate`` Hz (default 1 kHz) for ``--seconds`` (default 600 s, the
   issue's 10 minutes; the echo baseline runs ``--baseline-seconds``). Printed: answered
   and unanswered count and fraction (goal <= 0.1 %), latency percentiles (publish to
   receipt of the answer, wall clock), unanswered per minute, and the resident memory
   (VmRSS) of the node process sampled every ``--rss-period`` seconds: first sample
   after warm-up, last, largest, and the slope of a straight-line fit (flat = no leak).
2. Burst: ``--burst-factor`` times the rate (default 10x) for ``--burst-seconds``
   (1 s), then the normal rate for 2 s. Printed: the achieved burst rate, how many burst
   messages were answered, how many answers to burst messages arrived after the first
   post-burst message was sent (the stale backlog; bounded by the odometry queue depth
   of the controller, ``ODOM_QUEUE_DEPTH``, keep-last, oldest dropped first), and the
   post-burst latency beside the sustained one.

Ratios are against the echo node of the same run (the machine's own DDS and scheduling
cost). Usage: ``.venv/bin/python bench/bench_load.py [--rate 1000] [--seconds 600]``.
"""

import argparse
import os
import sys
import time

from bench_node_latency import _spin_until
from bench_node_latency import connect
from bench_node_latency import start_nodes
from benchlib import bench_env
from benchlib import run_on_domain
from benchlib import stop_processes
import numpy as np

PERCENTILES = (50, 90, 99, 99.9)


def rss_kb(pid):
    """Return the resident set size of process ``pid`` (kB), or None if it is gone."""
    try:
        with open(f'/proc/{pid}/status') as f:
            for line in f:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def pace(executor, driver, rate, seconds, t0_ns, rss=None):
    """
    Send odometry at ``rate`` for ``seconds``; return the stamps sent.

    ``rss`` = ``(pid, period, samples)``: append ``(t, kB)`` to ``samples`` every
    ``period`` seconds.
    """
    period = 1.0 / rate
    period_ns = int(round(period * 1e9))
    n = int(round(rate * seconds))
    start = time.perf_counter()
    next_rss = start
    stamps = []
    for i in range(n):
        due = start + i * period
        while True:
            now = time.perf_counter()
            left = due - now
            if left <= 0:
                break
            executor.spin_once(timeout_sec=min(left, 0.0005))
        if rss is not None and now >= next_rss:
            rss[2].append((now - start, rss_kb(rss[0])))
            next_rss += rss[1]
        t_ns = t0_ns + i * period_ns
        stamps.append(t_ns)
        driver.send(t_ns)
        executor.spin_once(timeout_sec=0.0)
    return stamps, time.perf_counter() - start


def latency_line(lat_ms):
    """Return the latency percentiles of ``lat_ms`` as one line."""
    if lat_ms.size == 0:
        return 'no answer'
    parts = [f'p{p:g} {np.percentile(lat_ms, p):.2f}' for p in PERCENTILES]
    return ', '.join(parts) + f', max {lat_ms.max():.2f} ms'


def sustained(executor, driver, pid, args, seconds, t0_ns):
    """Run the sustained phase; print and return ``(sent, answered)``."""
    samples = []
    stamps, wall = pace(executor, driver, args.rate, seconds, t0_ns,
                        rss=(pid, args.rss_period, samples))
    _spin_until(executor, lambda: all(s in driver.latency for s in stamps[-100:]), 2.0)
    got = np.array([s in driver.latency for s in stamps])
    lat = np.array([driver.latency[s] for s in stamps if s in driver.latency]) * 1e3
    n = len(stamps)
    missed = n - int(got.sum())
    print(f'    sent {n} at {n / wall:.0f} Hz, unanswered {missed} '
          f'({100.0 * missed / n:.3f} %); latency {latency_line(lat)}')
    per_min = max(1, int(round(args.rate * 60)))
    if n > per_min:
        chunks = [int((~got[k:k + per_min]).sum()) for k in range(0, n, per_min)]
        print(f'    unanswered per minute: {chunks}')
    rss = [(t, kb) for t, kb in samples if kb is not None and t >= args.warmup]
    if len(rss) >= 2:
        t, kb = np.array(rss, dtype=float).T
        slope = np.polyfit(t / 60.0, kb, 1)[0]
        print(f'    RSS {kb[0] / 1024:.1f} MB after {args.warmup:g} s, last '
              f'{kb[-1] / 1024:.1f} MB, max {kb.max() / 1024:.1f} MB, slope '
              f'{slope:+.1f} kB/min ({len(kb)} samples)')
    return n, n - missed, lat


def burst(executor, driver, args, t0_ns):
    """Run the burst phase; print the backlog figures."""
    fast = args.rate * args.burst_factor
    stamps, wall = pace(executor, driver, fast, args.burst_seconds, t0_ns)
    burst_end = time.perf_counter()
    after_t0 = t0_ns + len(stamps) * int(round(1e9 / fast)) + 1_000_000_000
    after, _ = pace(executor, driver, args.rate, 2.0, after_t0)
    _spin_until(executor, lambda: all(s in driver.latency for s in after[-10:]), 2.0)
    first_after = driver.sent[after[0]]
    late = [s for s in stamps
            if s in driver.latency and driver.sent[s] + driver.latency[s] > first_after]
    answered = sum(1 for s in stamps if s in driver.latency)
    lat = np.array([driver.latency[s] for s in after if s in driver.latency]) * 1e3
    print(f'    burst {len(stamps)} at {len(stamps) / wall:.0f} Hz for '
          f'{args.burst_seconds:g} s: answered {answered}; answers to burst messages '
          f'arriving after the next message was sent: {len(late)}')
    first = min((driver.sent[s] + driver.latency[s] for s in after if s in driver.latency),
                default=float('nan'))
    print(f'    the 2 s after the burst: answered '
          f'{sum(1 for s in after if s in driver.latency)} of {len(after)}; latency '
          f'{latency_line(lat)}; first answer {(first - burst_end) * 1e3:.2f} ms after the '
          f'burst ended')


def main():
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--rate', type=float, default=1000.0, help='odometry rate (Hz)')
    parser.add_argument('--seconds', type=float, default=600.0,
                        help='sustained phase of the controller (s)')
    parser.add_argument('--baseline-seconds', type=float, default=60.0,
                        help='sustained phase of the echo baseline (s)')
    parser.add_argument('--burst-factor', type=float, default=10.0)
    parser.add_argument('--burst-seconds', type=float, default=1.0)
    parser.add_argument('--rss-period', type=float, default=5.0)
    parser.add_argument('--warmup', type=float, default=10.0,
                        help='RSS samples before this time (s) are not fitted')
    parser.add_argument('--domain', type=int, default=None,
                        help='ROS domain id (default: a free one, reserved like the tests)')
    args, _ = parser.parse_known_args()
    args.warmup = min(args.warmup, args.seconds / 4.0)
    return run_on_domain(run, args)


def run(args):
    """Run the benchmark on ``args.domain``."""
    env = bench_env(args.domain)
    os.environ.update(env)
    procs = start_nodes(env)
    import rclpy
    from rclpy.node import Node

    from uuv_smc.nodes.common import make_executor

    rclpy.init()
    node = Node('bench_load_driver')
    executor = make_executor('events')
    executor.add_node(node)
    try:
        drivers = connect(executor, node)
        if drivers is None:
            return 1
        print(f'sustained odometry at {args.rate:g} Hz (controller {args.seconds:g} s, echo '
              f'{args.baseline_seconds:g} s), then a burst at {args.burst_factor:g}x for '
              f'{args.burst_seconds:g} s')
        results = {}
        for k, (name, driver) in enumerate(drivers.items()):
            seconds = args.seconds if name == 'smc_controller' else args.baseline_seconds
            print(f'  {name}')
            results[name] = sustained(executor, driver, procs[name].pid, args, seconds,
                                      (10 + k) * 1_000_000_000_000)
            burst(executor, driver, args, (20 + k) * 1_000_000_000_000)
        (n_e, a_e, lat_e), (n_c, a_c, lat_c) = results['echo'], results['smc_controller']
        print(f'  unanswered: controller {100.0 * (n_c - a_c) / n_c:.3f} %, echo '
              f'{100.0 * (n_e - a_e) / n_e:.3f} %; latency ratio controller / echo: median '
              f'{np.median(lat_c) / np.median(lat_e):.2f}x, p99 '
              f'{np.percentile(lat_c, 99) / np.percentile(lat_e, 99):.2f}x')
        print(f'  load average during the run: {os.getloadavg()[0]:.1f} '
              f'({os.cpu_count()} cores)')
    finally:
        stop_processes(procs.values())
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
