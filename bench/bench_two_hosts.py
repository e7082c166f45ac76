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
Plant and controller on two hosts (network namespaces), the link cut and restored.

Runs ``test/two_hosts.py``'s :func:`link_cut` ``--runs`` times (realtime plant at 50 Hz
and a probe on host a, ``smc_controller`` on host b, a veth link between them, the link
down for ``--cut`` seconds) and prints per run and as medians: the controller's
zero-wrench warning after the cut (goal: ``odom_timeout`` + one watchdog period), the
plant's zero-input warning (``cmd_timeout``), the controller's recovery and the first
fresh answer at the plant after the restore, and the stale commands the link delivered
after the restore (the backlog of the reliable command topic: queued zero wrenches).
Needs root (``ip netns``).

Usage: ``.venv/bin/python bench/bench_two_hosts.py [--runs 3] [--cut 2.0]``.
"""

import argparse
import os
import sys
import tempfile

from benchlib import bench_env
from benchlib import run_on_domain
import numpy as np
import two_hosts  # noqa: I100  (test/, put on sys.path by benchlib)

KEYS = (('controller_zero_after_cut', 'controller zero wrench after the cut'),
        ('plant_zero_after_cut', 'plant zero input after the cut'),
        ('controller_back_after_restore', 'controller resumes after the restore'),
        ('first_answer_after', 'first fresh answer at the plant after the restore'),
        ('plant_input_back_after_restore', 'plant input nonzero again after the restore'))


def main():
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--runs', type=int, default=3)
    parser.add_argument('--cut', type=float, default=2.0, help='link down (s)')
    parser.add_argument('--cmd-timeout', type=float, default=0.5,
                        help='plant cmd_timeout (s)')
    parser.add_argument('--domain', type=int, default=None)
    args, _ = parser.parse_known_args()
    ok, reason = two_hosts.available()
    if not ok:
        print(f'ip netns does not work here: {reason}', file=sys.stderr)
        return 2
    return run_on_domain(run, args)


def run(args):
    """Run the benchmark on ``args.domain``."""
    env = bench_env(args.domain)
    rows = []
    for k in range(args.runs):
        with tempfile.TemporaryDirectory(prefix='uuv_smc_two_hosts_') as tmp:
            res = two_hosts.link_cut(env, tmp, cut_seconds=args.cut, plant_args=[
                '-p', f'cmd_timeout:={args.cmd_timeout}'])
        rows.append(res)
        print(f'run {k + 1}: ' + ', '.join(
            f'{key} {res[key]:.3f} s' if res[key] is not None else f'{key} none'
            for key, _ in KEYS) + f', stale after restore {res["stale_after"]} '
            f'(oldest {res["stale_max_age"]:.3f} s)')
    print(f'link cut {args.cut:g} s, odom_timeout 0.5 s, plant cmd_timeout '
          f'{args.cmd_timeout:g} s; medians of {len(rows)} runs (load average '
          f'{os.getloadavg()[0]:.1f}):')
    for key, label in KEYS:
        values = [r[key] for r in rows if r[key] is not None]
        print(f'  {label}: {np.median(values):.3f} s' if values else f'  {label}: never')
    print(f'  stale commands delivered after the restore: median '
          f'{np.median([r["stale_after"] for r in rows]):g}, oldest '
          f'{max(r["stale_max_age"] for r in rows):.3f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
