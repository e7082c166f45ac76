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
Print the Markdown tables of docs/benchmarks.md from a study's output directory.

``.venv/bin/python scripts/study_tables.py DIR [--goals]`` reads ``DIR/cases.jsonl`` and
``DIR/summary.json`` (written by ``uuv_smc_study``) and prints, per scenario, the table of
the page (median / p95 / worst of the errors, the effort, chattering, saturation, the
fraction within 0.1 m and the transient), the perturbations that hurt the first controller
most and, with ``--goals``, the goal table with the explanation of every missed comparison
(:func:`uuv_smc.core.simulation.study.ratio_breakdown`). The statistics are recomputed from
the runs.
"""

import argparse
import json
from pathlib import Path

from uuv_smc.core.simulation import study as st
from uuv_smc.tools.study import goals_markdown
from uuv_smc.tools.study import scenario_table
from uuv_smc.tools.study import sensitivity_text


def tables(records):
    """Return the Markdown of the per-scenario tables and the sensitivity line."""
    summary = st.summarise(records)
    lines = []
    for scenario, by_ctrl in summary.items():
        lines += [f'**{scenario}**', '', scenario_table(by_ctrl), '']
    first = next(iter(next(iter(summary.values()))))
    lines += [f'Which perturbation hurts `{first}` most (Spearman rank correlation of its '
              'steady RMSE with each perturbed parameter): ' + '; '.join(
                  f'{scenario}: {sensitivity_text(by_ctrl)}'
                  for scenario, by_ctrl in summary.items()) + '.', '']
    return '\n'.join(lines), summary


def goals_table(records, summary):
    """Return the Markdown goal table and the explanation of the missed comparisons."""
    return goals_markdown(st.goal_checks(records, summary))


def main(argv=None):
    """Print the tables of one study directory."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    p.add_argument('directory')
    p.add_argument('--goals', action='store_true', help='also the goal table')
    args = p.parse_args(argv)
    d = Path(args.directory)
    records = [json.loads(line) for line in
               (d / 'cases.jsonl').read_text(encoding='utf-8').splitlines() if line.strip()]
    timing = json.loads((d / 'summary.json').read_text(encoding='utf-8'))['timing']
    text, summary = tables(records)
    print(f'({timing["runs"]} runs in {timing["wall_s"]:.0f} s on {timing["workers"]} '
          f'workers, {timing["runs_per_minute_per_core"]:.1f} runs/min/core.)\n')
    print(text)
    if args.goals:
        print(goals_table(records, summary))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
