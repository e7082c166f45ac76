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
``uuv_smc_study``: a Monte Carlo robustness study of the controllers (no ROS needed).

::

    uuv_smc_study --params config/smc_bluerov2_heavy.yaml [--plant-vehicle FILE]
                  [--cases N] [--seed S] [--scenarios helix,lawnmower,station]
                  [--controllers smc,inverse_dynamics,pid] [--spread spread.yaml]
                  [--workers N [--force-workers] | --scheduler ADDRESS] --out DIR
                  [--resume | --overwrite] [--no-progress]

Cases are drawn and flown by :mod:`uuv_smc.core.study`; this module runs them on a
``concurrent.futures`` executor (a process pool, or the executor of a Dask distributed
client: the same code), and writes in ``DIR``: ``cases.jsonl`` (one line per run),
``summary.json``, ``report.md`` and ``plots/``.

Exit status: 0 when the study ran (failed runs are recorded in the output, not an
error), 2 for invalid input (one line on stderr), 1 when the executor cannot be reached
or a worker is lost, 130 when interrupted (Ctrl-C); after 1 or 130 the same command with
``--resume`` flies only what is missing.
"""

import argparse
import concurrent.futures as cf
import json
import math
from pathlib import Path
import shlex
import signal
import sys
import time

import numpy as np

from uuv_smc.core.control.builder import build_controller
from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.simulation import study as st
from uuv_smc.core.simulation.study_limits import check_timing
from uuv_smc.core.simulation.study_limits import study_substep
from uuv_smc.progress import ProgressBar
from uuv_smc.tools.study_guards import make_executor
from uuv_smc.tools.study_guards import PARTIAL
from uuv_smc.tools.study_guards import prepare_out
from uuv_smc.tools.study_guards import stop
from uuv_smc.tools.study_guards import STUDY_FILE

DEFAULT_SPREAD = 'study_spread'
SWEEP_GAINS = ('boundary_layer', 'rho', 'k', 'lambda', 'sta_k1', 'sta_k2')


def _cases_detail(done, total, elapsed):
    return f'{done:.0f}/{total:.0f} cases {elapsed:.0f} s'


def _parser():
    p = argparse.ArgumentParser(
        prog='uuv_smc_study',
        description='Monte Carlo robustness study of the controllers on the core closed '
                    'loop: every controller flies the same sampled plants and seas.',
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument('--params', required=True,
                   help='smc_controller parameters file (gains, nominal vehicle_config)')
    p.add_argument('--plant-vehicle', default=None,
                   help='vehicle file the plants are drawn from (default: the nominal)')
    p.add_argument('--cases', type=int, default=100, help='number of cases')
    p.add_argument('--first-case', type=int, default=0,
                   help='index of the first case (cases are seeded by (seed, index))')
    p.add_argument('--seed', type=int, default=0, help='study seed')
    p.add_argument('--scenarios', default='helix,lawnmower,station',
                   help=f'comma-separated, of {", ".join(st.SCENARIOS)}')
    p.add_argument('--controllers', default='smc,inverse_dynamics,pid',
                   help=f'comma-separated, of {", ".join(st.VARIANTS)}')
    p.add_argument('--sweep', action='append', default=[], metavar='GAIN=F1,F2,...',
                   help='also fly every controller with smc.GAIN scaled by each factor '
                        f'(GAIN of {", ".join(SWEEP_GAINS)}); repeatable')
    p.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                   help='override a parameter of --params (YAML value, e.g. '
                        'smc.start_estimate=0); repeatable')
    p.add_argument('--spread', default=DEFAULT_SPREAD,
                   help='spread YAML (a path or a name in the package config/)')
    p.add_argument('--duration', type=float, default=60.0, help='simulated s per run')
    p.add_argument('--settle', type=float, default=10.0,
                   help='end of the start-up transient (s); steady metrics after it')
    p.add_argument('--substep', type=float, default=None,
                   help=f'RK4 substep of the plants (s), at most a third of the shortest '
                        f'thruster lag of the spread (default: {st.STUDY_SUBSTEP}, or that '
                        'third if less; the plant node integrates at 0.0025 s)')
    group = p.add_mutually_exclusive_group()
    group.add_argument('--workers', type=int, default=None,
                       help='process pool size (default: all cores; at most the cores '
                            'available unless --force-workers)')
    p.add_argument('--force-workers', action='store_true',
                   help='keep a --workers above the cores available')
    group.add_argument('--scheduler', default=None, metavar='ADDRESS',
                       help='Dask distributed scheduler (tcp://host:8786); needs the '
                            "'study' extra: pip install 'uuv_smc[study]'")
    p.add_argument('--out', required=True, help='output directory')
    p.add_argument('--resume', action='store_true',
                   help='keep the runs already in DIR (cases.jsonl, or cases.partial.jsonl '
                        'of an interrupted study) of the same study and controller '
                        'parameters; fly only the missing cases and controllers')
    p.add_argument('--overwrite', action='store_true',
                   help='replace the study already in DIR (refused without this or --resume)')
    p.add_argument('--no-plots', action='store_true', help='skip the plots')
    p.add_argument('--no-progress', action='store_true', help='no progress line')
    return p


def _split(text, known, what):
    names = [n.strip() for n in text.split(',') if n.strip()]
    if not names:
        raise st.StudyError(f'--{what}: empty list')
    bad = [n for n in names if n not in known]
    if bad:
        raise st.StudyError(f'--{what}: unknown {", ".join(bad)} (known: {", ".join(known)})')
    if len(set(names)) != len(names):
        raise st.StudyError(f'--{what}: a name is repeated in {text!r}')
    return names


def _sweeps(items):
    out = []
    for item in items:
        gain, _, factors = item.partition('=')
        if gain not in SWEEP_GAINS or not factors:
            raise st.StudyError(f'--sweep {item!r}: expected GAIN=F1,F2 with GAIN of '
                                f'{", ".join(SWEEP_GAINS)}')
        try:
            fs = [float(f) for f in factors.split(',')]
        except ValueError:
            raise st.StudyError(f'--sweep {item!r}: factors must be numbers') from None
        if not all(f > 0.0 and math.isfinite(f) for f in fs):
            raise st.StudyError(f'--sweep {item!r}: factors must be positive')
        out.append((gain, fs))
    return out


def _overrides(items, flat):
    import yaml
    out = {}
    for item in items:
        name, sep, text = item.partition('=')
        if not sep or name not in flat and not name.startswith(('smc.', 'pid.', 'vehicle.')):
            raise st.StudyError(f'--set {item!r}: expected NAME=VALUE with NAME a parameter '
                                'of --params (or smc.*, pid.*, vehicle.*)')
        try:
            out[name] = yaml.safe_load(text)
        except yaml.YAMLError:
            raise st.StudyError(f'--set {item!r}: VALUE is not YAML') from None
    return out


def _scaled(flat, gain, factor):
    from uuv_smc.core.control.laws import default_gains
    key = 'smc.' + gain
    base = flat.get(key, default_gains('smc')[gain])
    return dict(flat, **{key: [float(v) * factor for v in base]})


def _read_spread(name):
    from uuv_smc.core.config import resolve_config
    import yaml
    path = resolve_config(name)
    try:
        doc = yaml.safe_load(Path(path).read_text(encoding='utf-8'))
    except (OSError, yaml.YAMLError) as exc:
        raise st.StudyError(f'--spread {name}: cannot read: {exc}'.splitlines()[0]) from None
    if not isinstance(doc, dict) or not isinstance(doc.get('spread'), dict) \
            or set(doc) != {'spread'}:
        raise st.StudyError(f'--spread {path}: expected one top-level mapping "spread:"')
    return doc['spread'], str(path)


def build_spec(args):
    """
    Return ``(StudySpec, description dict)`` from parsed arguments.

    Raises
    ------
    UuvSmcError
        Invalid input (files, names, counts, spread), with a one-line reason.

    """
    from uuv_smc.core.config import read_ros_params
    from uuv_smc.core.config import resolve_config
    from uuv_smc.core.model.vehicle_file import load_vehicle
    if args.cases < 1:
        raise st.StudyError(f'--cases: must be a positive integer, got {args.cases}')
    if args.first_case < 0:
        raise st.StudyError(f'--first-case: must be >= 0, got {args.first_case}')
    if args.workers is not None and args.workers < 1:
        raise st.StudyError(f'--workers: must be a positive integer, got {args.workers}')
    if not (args.duration > 0.0 and 0.0 <= args.settle < args.duration):
        raise st.StudyError('--duration must be positive and --settle in [0, duration)')
    params_path = resolve_config(args.params)
    flat = read_ros_params(params_path)
    flat.update(_overrides(args.set, flat))
    scenarios = _split(args.scenarios, st.SCENARIOS, 'scenarios')
    names = _split(args.controllers, st.VARIANTS, 'controllers')
    controllers = [(n, st.variant_params(flat, n)) for n in names]
    for gain, factors in _sweeps(args.sweep):
        for n in names:
            for f in factors:
                controllers.append((f'{n}:{gain}x{f:g}',
                                    _scaled(st.variant_params(flat, n), gain, f)))
    nominal = None
    for name, cflat in controllers:     # validate every controller before any case runs
        try:
            nominal = build_controller(cflat).vehicle
        except UuvSmcError as exc:
            raise st.StudyError(f'controller {name} from {params_path}: {exc}') from None
    base = load_vehicle(args.plant_vehicle) if args.plant_vehicle else nominal
    raw, spread_path = _read_spread(args.spread)
    spread = st.parse_spread(raw, base)
    check_timing(spread, args.duration, args.settle)
    substep = study_substep(spread, args.substep, st.STUDY_SUBSTEP)
    spec = st.StudySpec(plant_base=base, controllers=tuple(controllers),
                        scenarios=tuple(scenarios), spread=spread, seed=args.seed,
                        duration=args.duration, settle=args.settle,
                        uncertainty=bool(args.sweep), substep=substep)
    info = {'params': str(params_path), 'set': list(args.set), 'nominal': nominal.name,
            'plant_vehicle': base.name, 'spread_file': spread_path, 'spread': spread,
            'controller_params': dict(controllers),
            'cases': args.cases, 'first_case': args.first_case, 'seed': args.seed,
            'scenarios': scenarios, 'controllers': [c for c, _ in controllers],
            'duration_s': args.duration, 'settle_s': args.settle, 'substep_s': substep}
    return spec, info


def _order(spec):
    scen = {n: i for i, n in enumerate(spec.scenarios)}
    ctrl = {n: i for i, (n, _) in enumerate(spec.controllers)}
    return lambda r: (r['case'], scen[r['scenario']], ctrl[r['controller']])


def run_study(spec, cases, executor, progress=None, sink=None):
    """
    Run ``cases`` of ``spec`` on ``executor`` and return the records in order.

    ``cases`` holds case indices, or ``(index, controller names)`` to fly only some of
    the controllers on that case. ``executor`` is any ``concurrent.futures.Executor`` (a
    process pool, a Dask ``Client.get_executor()``); the records are sorted by case,
    scenario and controller, so the result does not depend on the executor or on the
    order of completion. ``sink``, if given, is called with the records of every case as
    soon as it completes (the partial output that ``--resume`` continues from).
    """
    from dataclasses import replace
    futures = []
    done = 0
    records = []
    try:
        for item in cases:
            case, names = (item, None) if isinstance(item, int) else item
            task = spec if names is None else replace(
                spec, controllers=tuple(c for c in spec.controllers if c[0] in names))
            futures.append(executor.submit(st.run_case, task, case))
        for fut in cf.as_completed(futures):
            recs = fut.result()
            records += recs
            if sink is not None:
                sink(recs)
            done += 1
            if progress is not None:
                progress.update(done)
    except BaseException as exc:
        stop(executor, futures, exc)
        raise
    if progress is not None:
        progress.update(done, force=True)
    return sorted(records, key=_order(spec))


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return x if math.isfinite(x) else ('inf' if x > 0 else '-inf' if x < 0 else None)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def _json_line(record):
    return json.dumps(_jsonable(record), sort_keys=True) + '\n'


# -- report ------------------------------------------------------------------------------
def _fmt(x, scale=1.0, digits=3):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return 'n/a'
    if isinstance(x, str) or math.isinf(x):
        return 'failed'
    return f'{x * scale:.{digits}g}'


TABLE_COLUMNS = ('cases (saturated)', 'RMSE mm: median / p95 / worst',
                 'max error mm: median / p95 / worst', 'attitude RMSE deg median',
                 'force RMS N median', 'chattering N/step median',
                 'time at saturation % median / p95', 'within 0.1 m max',
                 'transient max mm median / p95')


def _table_row(name, e, stats, followable):
    def cell(key, scale, parts=('median', 'p95', 'worst'), digits=3):
        return ' / '.join(_fmt(stats[key][p], scale, digits) for p in parts)
    runs = e['runs'] - (e['saturated'] if followable else 0)
    sat = 0 if followable else e['saturated']
    within = e['within_fraction_followable' if followable else 'within_fraction']
    failed = f', {e["failed"]} failed' if e['failed'] else ''
    cells = [f'{runs} ({sat}{failed})', cell('position_rmse_m', 1e3),
             cell('position_max_m', 1e3),
             cell('attitude_rmse_deg', 1.0, ('median',), 2),
             cell('effort_force_rms_n', 1.0, ('median',)),
             cell('chattering_mean', 1.0, ('median',)),
             cell('saturation_fraction', 100.0, ('median', 'p95'), 2),
             f'{100 * within:.0f} %',
             cell('transient_position_max_m', 1e3, ('median', 'p95'))]
    return f'| {name} | ' + ' | '.join(cells) + ' |'


def scenario_table(by_ctrl):
    """
    Return the Markdown table of one scenario's summary (report and docs/benchmarks.md).

    One row per controller over all cases, and one over the followable cases where some
    were thrust-saturated.
    """
    lines = ['| controller | ' + ' | '.join(TABLE_COLUMNS) + ' |',
             '|---' * (len(TABLE_COLUMNS) + 1) + '|']
    for ctrl, e in by_ctrl.items():
        lines.append(_table_row(ctrl, e, e['all'], False))
        if e['saturated']:
            lines.append(_table_row(f'{ctrl} (followable)', e, e['followable'], True))
    return '\n'.join(lines)


def sensitivity_text(by_ctrl, top=3):
    """Return the first controller's ``top`` rank correlations: ```key` +0.92, ...``."""
    sens = next(iter(by_ctrl.values()))['sensitivity']
    best = sorted(sens.items(), key=lambda kv: -abs(kv[1]))[:top]
    return ', '.join(f'`{k}` {v:+.2f}' for k, v in best)


def goals_markdown(goals):
    """
    Return the Markdown goal table and the explanation of every missed comparison.

    The explanation (:func:`uuv_smc.core.study.ratio_breakdown`) gives both controllers'
    medians in groups of cases by the perturbation that decides the comparison.
    """
    lines = ['| goal | scenario | value | target | met | what decides it |',
             '|---|---|---|---|---|---|']
    for g in goals:
        mm = 'RMSE' in g['goal'] or 'max error' in g['goal']
        fmt = (lambda x: f'{_fmt(x, 1e3)} mm') if mm else _fmt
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


def report_markdown(info, summary, goals, timing, command):
    """Return the Markdown report of a study."""
    lines = [f'# Robustness study: {Path(info["params"]).name}', '',
             f'Command: `{command}`', '',
             f'Nominal model `{info["nominal"]}`, plants drawn from `{info["plant_vehicle"]}` '
             f'with the spread `{info["spread_file"]}`; {info["cases"]} cases from index '
             f'{info["first_case"]}, seed {info["seed"]}, {info["duration_s"]:g} s per run, '
             f'steady phase after {info["settle_s"]:g} s. Statistics are nearest-rank; a '
             'failed run counts as an infinite error (shown as "failed"), never dropped. '
             '"Saturated" cases are those whose reference needs more thrust than the '
             "plant's thrusters give (feedforward of the case's plant in its mean current) "
             f'more than {100 * st.SATURATED_FRACTION:g} % of the steady phase: they show '
             "the vehicle's limit, not the law's; the `followable` rows leave them out. "
             '"Time at saturation": steps with the controller\'s wrench clipped or a thruster '
             'asked for more than its limit.',
             '',
             f'{timing["runs"]} runs (this invocation) in {timing["wall_s"]:.0f} s on '
             f'{timing["workers"]} '
             f'workers: {timing["runs_per_minute_per_core"]:.1f} runs per minute per core, '
             f'{timing["real_time_factor_per_core"]:.0f}x real time per core.', '']
    for scenario, by_ctrl in summary.items():
        lines += [f'## {scenario}', '', scenario_table(by_ctrl), '']
        hurts = sensitivity_text(by_ctrl, 4)
        if hurts:
            lines += ['Which uncertainty hurts the first controller most (Spearman rank '
                      'correlation of its steady position RMSE with each perturbation): '
                      + hurts + '.', '']
    if goals:
        lines += ['## Goals', '', 'Missed comparisons are explained by the perturbation '
                  'whose rank correlation with the per-case ratio is largest, with the '
                  'medians of both controllers in groups of cases by it.', '',
                  goals_markdown(goals)]
    lines += ['## Plots', '', '- `plots/box.png`: steady RMSE and max error per controller '
              'and scenario (log scale; red crosses: thrust-saturated runs).',
              '- `plots/sensitivity_<scenario>.png`: steady RMSE against each perturbed '
              'parameter (crosses: saturated).',
              '- `plots/worst_case.png`: the worst run of the first controller, re-flown '
              'from its case seed (red: thrust-saturated steps); '
              '`plots/worst_followable_case.png`: the worst of its runs on the cases the '
              'thrusters can follow, when the worst run is not one of them.', '']
    return '\n'.join(lines)


# -- plots -------------------------------------------------------------------------------
def _pyplot():
    from uuv_smc.tools.plotting import _pyplot as pyplot
    return pyplot()


def plot_boxes(records, scenarios, controllers, path):
    """Box plots of the steady RMSE and max error, per scenario and controller."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, len(scenarios), figsize=(4.5 * len(scenarios), 7),
                             squeeze=False)
    for j, scen in enumerate(scenarios):
        for i, key in enumerate(('position_rmse_m', 'position_max_m')):
            ax = axes[i][j]
            data, labels = [], []
            for k, ctrl in enumerate(controllers):
                recs = [r for r in records if r['scenario'] == scen and r['controller'] == ctrl]
                ok = [r for r in recs if r['status'] == 'ok']
                data.append([r[key] for r in ok] or [math.nan])
                nf = len(recs) - len(ok)
                labels.append(ctrl + (f'\n({nf} failed)' if nf else ''))
                sat = [r[key] for r in ok if r['saturated']]
                ax.plot([k + 1] * len(sat), sat, 'x', color='red', ms=5,
                        label='thrust-saturated' if sat and k == 0 else None)
            ax.boxplot(data, whis=(5, 95), showfliers=True)
            ax.set_xticks(range(1, len(labels) + 1), labels, rotation=30, fontsize=7)
            ax.set_yscale('log')
            ax.set_title(f'{scen}: steady {"RMSE" if "rmse" in key else "max"} position '
                         'error', fontsize=9)
            ax.set_ylabel('m')
            ax.grid(True, which='both', alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_sensitivity(records, scenario, controllers, keys, path):
    """Steady RMSE against each perturbed parameter, saturated runs marked."""
    from uuv_smc.tools.plotting import _colors
    plt = _pyplot()
    n = len(keys)
    cols = min(4, n)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 2.8 * rows), squeeze=False)
    colors = _colors(len(controllers))
    for idx, key in enumerate(keys):
        ax = axes[idx // cols][idx % cols]
        for c, ctrl in enumerate(controllers):
            ok = [r for r in records if r['scenario'] == scenario and r['controller'] == ctrl
                  and r['status'] == 'ok']
            for sat, marker in ((False, '.'), (True, 'x')):
                pts = [(r['params'][key], r['position_rmse_m']) for r in ok
                       if r['saturated'] == sat]
                if pts:
                    x, y = zip(*pts)
                    ax.plot(x, y, marker, color=colors[c], ms=4, alpha=0.6,
                            label=(ctrl if not sat else f'{ctrl} saturated')
                            if idx == 0 else None)
        ax.set_yscale('log')
        ax.set_xlabel(key, fontsize=8)
        ax.grid(True, alpha=0.3)
    for idx in range(n, rows * cols):
        axes[idx // cols][idx % cols].axis('off')
    axes[0][0].set_ylabel(f'{scenario} RMSE (m)')
    fig.legend(loc='lower right', fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_worst(spec, record, path, title='worst run'):
    """Re-fly a run (the worst) from its case seed and plot its path and error."""
    plt = _pyplot()
    flat = dict(spec.controllers)[record['controller']]
    _, plant, out = st.simulate_run(spec, record['case'], record['scenario'], flat)
    sat = st.thrust_saturation(out, plant)
    ep = np.linalg.norm(out['p_d'] - out['p'], axis=1)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    a1.plot(out['p_d'][:, 1], out['p_d'][:, 0], 'k--', lw=1, label='reference')
    a1.plot(out['p'][:, 1], out['p'][:, 0], lw=1.2, label='vehicle')
    a1.plot(out['p'][sat, 1], out['p'][sat, 0], '.', color='red', ms=2,
            label='thrust-saturated')
    a1.set_xlabel('east (m)')
    a1.set_ylabel('north (m)')
    a1.axis('equal')
    a1.legend(fontsize=8)
    a2.plot(out['t'], ep * 1e3, lw=1)
    a2.plot(out['t'][sat], ep[sat] * 1e3, '.', color='red', ms=2)
    a2.axvline(spec.settle, color='grey', ls=':', lw=1)
    a2.set_xlabel('t (s)')
    a2.set_ylabel('position error (mm)')
    a2.grid(True, alpha=0.3)
    fig.suptitle(f'{title}: {record["controller"]} on {record["scenario"]}, case '
                 f'{record["case"]} (max {record["position_max_m"] * 1e3:.0f} mm)', fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def tradeoff_points(records):
    """
    Return the trade-off curves of swept controllers: ``{(base, gain): [point, ...]}``.

    Each point (one controller, sorted by factor) holds ``factor`` and the medians over
    its runs of the steady ``chattering``, ``position_max_m``, ``position_rmse_m`` and
    ``ultimate_bound_m`` (failed runs count as infinite); the unswept ``base`` is the
    point of factor 1 of every curve.
    """
    names = []
    for r in records:
        if r['controller'] not in names:
            names.append(r['controller'])
    curves = {}
    for name in names:
        if ':' in name:
            base, _, rest = name.partition(':')
            gain, _, factor = rest.rpartition('x')
            curves.setdefault((base, gain), {})[float(factor)] = name
    for (base, _), pts in curves.items():
        if base in names:
            pts.setdefault(1.0, base)
    out = {}
    for key, pts in curves.items():
        out[key] = []
        for factor in sorted(pts):
            recs = [r for r in records if r['controller'] == pts[factor]]
            med = {k: st.percentile([r.get(k) for r in recs], 50)
                   for k in ('chattering_mean', 'position_max_m', 'position_rmse_m',
                             'ultimate_bound_m')}
            out[key].append(dict(factor=factor, **med))
    return out


def plot_tradeoff(curves, path):
    """Tracking error against chattering along each sweep, with the theory's bound."""
    from uuv_smc.tools.plotting import _colors
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.8))
    for color, ((base, gain), pts) in zip(_colors(len(curves)), curves.items()):
        x = [p['chattering_mean'] for p in pts]
        ax.plot(x, [p['position_max_m'] for p in pts], 'o-', color=color,
                label=f'{base}: {gain} swept, median steady max error')
        for p in pts:
            ax.annotate(f'x{p["factor"]:g}', (p['chattering_mean'], p['position_max_m']),
                        fontsize=7, textcoords='offset points', xytext=(3, 3))
        bound = [p['ultimate_bound_m'] for p in pts]
        if all(math.isfinite(b) for b in bound):
            ax.plot(x, bound, '--', color=color, label=f'{base}: {gain}, ultimate bound')
    ax.set_xlabel('median chattering (N/step)')
    ax.set_ylabel('position error (m)')
    ax.set_yscale('log')
    ax.grid(True, which='both', alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_outputs(out_dir, spec, info, records, timing, command, plots=True):
    """Write ``cases.jsonl``, ``summary.json``, ``report.md`` and ``plots/``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / 'cases.jsonl', 'w', encoding='utf-8') as stream:
        stream.writelines(map(_json_line, records))
    (out / PARTIAL).unlink(missing_ok=True)
    summary = st.summarise(records)
    goals = st.goal_checks(records, summary)
    doc = {'command': command, 'study': info, 'timing': timing, 'summary': summary,
           'goals': goals}
    (out / 'summary.json').write_text(json.dumps(_jsonable(doc), indent=1) + '\n',
                                      encoding='utf-8')
    report = report_markdown(info, summary, goals, timing, command)
    curves = tradeoff_points(records) if spec.uncertainty else {}
    if curves:
        doc['tradeoff'] = {f'{b}:{g}': pts for (b, g), pts in curves.items()}
        (out / 'summary.json').write_text(json.dumps(_jsonable(doc), indent=1) + '\n',
                                          encoding='utf-8')
        report += '\n## Trade-off (medians over the cases)\n\n| sweep | factor | chattering ' \
            '(N/step) | max error (mm) | RMSE (mm) | ultimate bound (mm) |\n' \
            '|---|---|---|---|---|---|\n' + ''.join(
                f'| {b}: {g} | {p["factor"]:g} | {_fmt(p["chattering_mean"])} | '
                f'{_fmt(p["position_max_m"], 1e3)} | {_fmt(p["position_rmse_m"], 1e3)} | '
                f'{_fmt(p["ultimate_bound_m"], 1e3)} |\n'
                for (b, g), pts in curves.items() for p in pts)
    (out / 'report.md').write_text(report, encoding='utf-8')
    if plots:
        pdir = out / 'plots'
        pdir.mkdir(exist_ok=True)
        ctrls = [c for c, _ in spec.controllers]
        plot_boxes(records, list(spec.scenarios), ctrls, pdir / 'box.png')
        keys = [k for k in st.SPREAD_KEYS
                if len({r['params'][k] for r in records}) > 1]
        for scen in spec.scenarios:
            if keys:
                plot_sensitivity(records, scen, ctrls, keys, pdir / f'sensitivity_{scen}.png')
        if curves:
            plot_tradeoff(curves, pdir / 'tradeoff.png')
        ok = [r for r in records if r['status'] == 'ok' and r['controller'] == ctrls[0]]
        if ok:
            worst = max(ok, key=lambda r: r['position_max_m'])
            plot_worst(spec, worst, pdir / 'worst_case.png')
            follow = [r for r in ok if not r['saturated']]
            if worst['saturated'] and follow:
                plot_worst(spec, max(follow, key=lambda r: r['position_max_m']),
                           pdir / 'worst_followable_case.png', 'worst followable run')
    return summary, goals


_SAME_STUDY = ('nominal', 'plant_vehicle', 'spread', 'seed', 'scenarios', 'duration_s',
               'settle_s', 'substep_s')


def _read_lines(path):
    if not path.exists():
        return []
    records = []
    for line in path.read_text(encoding='utf-8').splitlines():
        try:
            records.append(json.loads(line))
        except ValueError:
            if path.name != PARTIAL:
                raise
            # the last line of an interrupted study may be cut short: drop it
    return records


def load_previous(out_dir, info, cases):
    """
    Return the runs already in ``out_dir`` that this study can keep (``--resume``).

    A run is kept when its case is in ``cases``, its controller is flown with the same
    parameters, and the rest of the study (vehicles, spread, seed, scenarios, duration)
    is the same; a controller that was retuned is flown again. The runs of an
    interrupted study (``cases.partial.jsonl``) count as well.

    Raises
    ------
    StudyError
        ``out_dir`` holds another study, or unreadable output.

    """
    out = Path(out_dir)
    if not ((out / 'cases.jsonl').exists() or (out / PARTIAL).exists()):
        return []
    try:
        if (out / STUDY_FILE).exists():
            prev = json.loads((out / STUDY_FILE).read_text(encoding='utf-8'))
        else:
            prev = json.loads((out / 'summary.json').read_text(encoding='utf-8'))['study']
        records = _read_lines(out / 'cases.jsonl') + _read_lines(out / PARTIAL)
    except (OSError, ValueError, KeyError) as exc:
        raise st.StudyError(f'--resume: cannot read the study in {out}: {exc}') from None
    now = _jsonable(info)
    diff = [k for k in _SAME_STUDY if prev.get(k) != now.get(k)]
    if diff:
        raise st.StudyError(f'--resume: {out} holds another study ({", ".join(diff)} differ)')
    wanted = set(cases)
    same = {name for name, params in now['controller_params'].items()
            if prev.get('controller_params', {}).get(name) == params}
    unique = {}
    for r in records:
        if r['case'] in wanted and r['controller'] in same:
            unique[(r['case'], r['scenario'], r['controller'])] = r
    kept = list(unique.values())
    count = {}
    for r in kept:
        count[(r['case'], r['controller'])] = count.get((r['case'], r['controller']), 0) + 1
    return [r for r in kept if count[(r['case'], r['controller'])] == len(now['scenarios'])]


def _missing(spec, cases, kept):
    names = [n for n, _ in spec.controllers]
    have = {}
    for r in kept:
        have.setdefault(r['case'], set()).add(r['controller'])
    todo = []
    for c in cases:
        miss = [n for n in names if n not in have.get(c, ())]
        if miss:
            todo.append(c if len(miss) == len(names) else (c, tuple(miss)))
    return todo


def _error(msg):
    sys.stderr.write(f'uuv_smc_study: error: {msg}\n')


def main(argv=None):
    """
    Run the ``uuv_smc_study`` command line.

    Returns
    -------
    int
        0 when the study ran (failed runs are recorded), 2 for invalid input, 1 when the
        executor failed, 130 when interrupted.

    """
    process, argv = argv is None, sys.argv[1:] if argv is None else list(argv)
    args = _parser().parse_args(argv)
    try:
        spec, info = build_spec(args)
    except (UuvSmcError, OSError) as exc:
        _error(str(exc).splitlines()[0])
        return 2
    command = 'uuv_smc_study ' + ' '.join(shlex.quote(a) for a in argv)
    cases = range(args.first_case, args.first_case + args.cases)
    t0 = time.monotonic()
    client = None
    out = Path(args.out)
    partial = None
    try:
        prepare_out(out, args.resume, args.overwrite)
        kept = load_previous(out, info, cases) if args.resume else []
        todo = _missing(spec, cases, kept)
        executor, client, workers, cores = make_executor(args, len(todo))
        (out / STUDY_FILE).write_text(json.dumps(_jsonable(info), indent=1) + '\n',
                                      encoding='utf-8')
        partial = open(out / PARTIAL, 'w', encoding='utf-8')

        def sink(recs):
            partial.writelines(map(_json_line, recs))
            partial.flush()

        sink(kept)

        with executor:
            records = run_study(spec, todo, executor,
                                ProgressBar('study', len(todo), detail=_cases_detail,
                                            period=1.0, enabled=not args.no_progress),
                                sink=sink)
        records = sorted(kept + records, key=_order(spec))
    except UuvSmcError as exc:
        _error(str(exc).splitlines()[0])
        return 2
    except (OSError, TimeoutError, cf.process.BrokenProcessPool) as exc:
        _error(f'executor failed: {str(exc).splitlines()[0] if str(exc) else type(exc)}'
               + ('; --resume continues from the cases completed' if partial else ''))
        return 1
    except KeyboardInterrupt:
        if process:     # the command exits now: a later Ctrl-C must not change its status
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        _error(f'interrupted: the cases completed so far are in {out / PARTIAL}; the same '
               'command with --resume flies the rest')
        return 130
    finally:
        if partial is not None:
            partial.close()
        if client is not None:
            client.close()
    wall = time.monotonic() - t0
    ran = len(records) - len(kept)
    timing = {'wall_s': wall, 'runs': ran, 'runs_kept': len(kept), 'cases': args.cases,
              'workers': workers, 'cores': cores,
              'runs_per_minute_per_core': ran / (wall / 60.0) / cores,
              'real_time_factor_per_core': ran * spec.duration / wall / cores}
    write_outputs(args.out, spec, info, records, timing, command, plots=not args.no_plots)
    failed = sum(1 for r in records if r['status'] != 'ok')
    print(f'{len(records)} runs ({failed} failed, {ran} run now) in {wall:.1f} s on '
          f'{workers} workers: '
          f'{timing["runs_per_minute_per_core"]:.1f} runs/min/core; report in '
          f'{Path(args.out) / "report.md"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
