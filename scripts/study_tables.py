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
(:func:`uuv_smc.core.study.ratio_breakdown`). The statistics are recomputed from the runs.
"""

import argparse
import json
from pathlib import Path

from uuv_smc.core import study as st
from uuv_smc.tools.study import _fmt

COLUMNS = ('cases (saturated)', 'RMSE mm: median / p95 / worst',
           'max error mm: median / p95 / worst', 'attitude RMSE deg median',
           'force RMS N median', 'chattering N/step median',
           'time at saturation % median / p95', 'within 0.1 m max',
           'transient max mm median / p95')


def _row(name, e, stats, followable):
    def three(key, scale):
        s = stats[key]
        return ' / '.join(_fmt(s[p], scale) for p in ('median', 'p95', 'worst'))
    runs = e['runs'] - (e['saturated'] if followable else 0)
    sat = 0 if followable else e['saturated']
    within = e['within_fraction_followable' if followable else 'within_fraction']
    cells = [f'{runs} ({sat})', three('position_rmse_m', 1e3), three('position_max_m', 1e3),
             _fmt(stats['attitude_rmse_deg']['median'], 1.0, 2),
             _fmt(stats['effort_force_rms_n']['median']),
             _fmt(stats['chattering_mean']['median']),
             f'{_fmt(stats["saturation_fraction"]["median"], 100.0, 2)} / '
             f'{_fmt(stats["saturation_fraction"]["p95"], 100.0, 2)}',
             f'{100 * within:.0f} %',
             f'{_fmt(stats["transient_position_max_m"]["median"], 1e3)} / '
             f'{_fmt(stats["transient_position_max_m"]["p95"], 1e3)}']
    return f'| {name} | ' + ' | '.join(cells) + ' |'


def tables(records):
    """Return the Markdown of the per-scenario tables and the sensitivity lines."""
    summary = st.summarise(records)
    lines = []
    sens_parts = []
    for scenario, by_ctrl in summary.items():
        lines += [f'**{scenario}**', '', '| controller | ' + ' | '.join(COLUMNS) + ' |',
                  '|---' * (len(COLUMNS) + 1) + '|']
        for ctrl, e in by_ctrl.items():
            lines.append(_row(ctrl, e, e['all'], False))
            if e['saturated']:
                lines.append(_row(f'{ctrl} (followable)', e, e['followable'], True))
        lines.append('')
        first = next(iter(by_ctrl))
        sens = by_ctrl[first]['sensitivity']
        top = sorted(sens.items(), key=lambda kv: -abs(kv[1]))[:3]
        sens_parts.append(f'{scenario}: ' + ', '.join(f'`{k}` {v:+.2f}' for k, v in top))
    lines += [f'Which perturbation hurts `{first}` most (Spearman rank correlation of its '
              'steady RMSE with each perturbed parameter): ' + '; '.join(sens_parts) + '.',
              '']
    return '\n'.join(lines), summary


def goals_table(records, summary):
    """Return the Markdown goal table and the explanation of the missed comparisons."""
    goals = st.goal_checks(records, summary)
    lines = ['| goal | scenario | value | target | met | what decides it |',
             '|---|---|---|---|---|---|']
    for g in goals:
        mm = 'RMSE' in g['goal'] or 'max error' in g['goal']
        fmt = (lambda x: f'{_fmt(x, 1e3)} mm') if mm else (lambda x: _fmt(x))
        lines.append(f'| {g["goal"]} | {g["scenario"]} | {fmt(g["value"])} | '
                     f'{fmt(g["target"])} | {"yes" if g["met"] else "**no**"} | '
                     f'{"" if g["met"] else g["cause"]} |')
    lines.append('')
    for g in goals:
        bd = g.get('breakdown')
        if g['met'] or not bd:
            continue
        scale = 1e3 if bd['metric'].startswith('position') else 1.0
        lines.append(f'- {g["goal"]}, {g["scenario"]}: by `{bd["cause"]}` (rank correlation '
                     f'{bd["rho"]:+.2f} with the per-case ratio): ' + '; '.join(
                         f'{b["label"]}: {_fmt(b["num"], scale)} vs {_fmt(b["den"], scale)}'
                         f' ({b["cases"]} cases)' for b in bd['groups']) + '.')
    return '\n'.join(lines) + '\n'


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
