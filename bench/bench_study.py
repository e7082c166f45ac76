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
Throughput of ``uuv_smc_study``: runs per minute per core and the real-time factor.

Baseline: one run of the study (cases 0 and 1, ``smc``, each scenario, 60 s simulated)
in this process, i.e. the core closed loop alone, at the study's RK4 substep and at the
plant node's 2.5 ms (the ratio is what the study substep buys); its real-time factor is
what the mathematics costs per core. Then ``--cases`` cases of the default study (3
scenarios x 3 controllers, 60 s each) through the process pool with ``--workers`` (all
cores by default): runs and cases per minute per core, the parallel efficiency (pool
throughput over workers x baseline throughput; below 1 on a machine shared with other
processes), and the wall time 1000 runs and 1000 cases would take at that rate (goal:
1000 cases of 60 s in 10 minutes on two cores).

Usage: ``.venv/bin/python bench/bench_study.py [--cases N] [--workers W] [--substep H]``.
"""

import argparse
import concurrent.futures as cf
import os
import statistics
import time

from uuv_smc.core.config import read_ros_params
from uuv_smc.core.config import resolve_config
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.core.simulation import study as st
from uuv_smc.tools.study import run_study


def make_spec(params, plant, controllers, scenarios, duration, substep=st.STUDY_SUBSTEP):
    """Return the StudySpec of the benchmark (the default spread)."""
    flat = read_ros_params(resolve_config(params))
    base = load_vehicle(plant)
    return st.StudySpec(plant_base=base,
                        controllers=tuple((c, st.variant_params(flat, c)) for c in controllers),
                        scenarios=tuple(scenarios), spread=st.parse_spread(None, base),
                        seed=0, duration=duration, settle=10.0, substep=substep)


def main():
    """Run the benchmark and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--params', default='smc_bluerov2_heavy')
    parser.add_argument('--plant', default='bluerov2_heavy')
    parser.add_argument('--cases', type=int, default=12)
    parser.add_argument('--workers', type=int, default=os.cpu_count())
    parser.add_argument('--duration', type=float, default=60.0)
    parser.add_argument('--substep', type=float, default=st.STUDY_SUBSTEP)
    args = parser.parse_args()
    scenarios = tuple(st.SCENARIOS)
    walls = {}
    for h in (args.substep, 0.0025):
        one = make_spec(args.params, args.plant, ('smc',), scenarios, args.duration, h)
        walls[h] = []
        for case in range(2):
            t0 = time.perf_counter()
            recs = st.run_case(one, case)
            walls[h].append((time.perf_counter() - t0) / len(recs))
    base_wall = statistics.median(walls[args.substep])
    node_wall = statistics.median(walls[0.0025])
    print(f'core closed loop, in process, substep {args.substep:g} s: {base_wall:.2f} s wall '
          f'per {args.duration:.0f} s run = {args.duration / base_wall:.0f}x real time, '
          f'{60.0 / base_wall:.1f} runs/min (baseline)')
    print(f'  the same at the node substep 0.0025 s: {node_wall:.2f} s per run '
          f'({node_wall / base_wall:.2f}x the wall time at the study substep)')
    spec = make_spec(args.params, args.plant, ('smc', 'inverse_dynamics', 'pid'), scenarios,
                     args.duration, args.substep)
    t0 = time.perf_counter()
    with cf.ProcessPoolExecutor(max_workers=args.workers) as pool:
        recs = run_study(spec, range(args.cases), pool)
    wall = time.perf_counter() - t0
    per_core = len(recs) / (wall / 60.0) / args.workers
    print(f'study, {args.cases} cases x {len(recs) // args.cases} runs, {args.workers} '
          f'workers: {len(recs)} runs in {wall:.1f} s = {per_core:.1f} runs/min/core, '
          f'{len(recs) * args.duration / wall / args.workers:.0f}x real time per core')
    print(f'parallel efficiency (pool / (workers x baseline)): '
          f'{per_core / (60.0 / base_wall):.2f}')
    runs_per_case = len(recs) // args.cases
    print(f'= {per_core / runs_per_case:.1f} cases/min/core ({runs_per_case} runs each)')
    print(f'1000 runs of {args.duration:.0f} s at this rate: '
          f'{1000.0 / (per_core * args.workers):.1f} min on {args.workers} workers; '
          f'1000 cases of {runs_per_case} runs: '
          f'{1000.0 * runs_per_case / (per_core * args.workers):.1f} min '
          '(goal: 1000 cases of 60 s in 10 min on 2 cores)')


if __name__ == '__main__':
    main()
