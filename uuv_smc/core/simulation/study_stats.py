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
The statistics of a robustness study: percentiles, rank correlation, summaries, goals.

Pure functions of the run records :func:`~uuv_smc.core.simulation.study.run_case`
returns; the report and the tables (``uuv_smc.tools.study``, ``scripts/study_tables.py``)
recompute everything from the records.
"""

import math

import numpy as np

from uuv_smc.core.simulation.spread import SPREAD_KEYS

__all__ = ['METRICS', 'percentile', 'spearman', 'summarise', 'ratio_breakdown',
           'goal_checks']

#: Per-run metrics (steady phase ``t >= settle`` unless prefixed ``transient_``).
METRICS = ('position_rmse_m', 'position_max_m', 'attitude_rmse_deg', 'attitude_max_deg',
           'effort_force_rms_n', 'effort_moment_rms_nm', 'chattering_mean',
           'saturation_fraction', 'transient_position_rmse_m', 'transient_position_max_m',
           'transient_chattering_mean')


def percentile(values, q):
    """
    Return the nearest-rank percentile ``q`` (``inf`` counts, so failures stay in).

    ``None`` (a failed run) is taken as ``+inf``; an empty list gives ``nan``.
    """
    vals = sorted(math.inf if v is None else float(v) for v in values)
    if not vals:
        return math.nan
    k = max(0, min(len(vals) - 1, math.ceil(q / 100.0 * len(vals)) - 1))
    return vals[k]


def _ranks(x):
    order = np.argsort(x, kind='stable')
    r = np.empty(len(x))
    r[order] = np.arange(len(x))
    # average ties
    xs = np.asarray(x)[order]
    i = 0
    while i < len(xs):
        j = i
        while j + 1 < len(xs) and xs[j + 1] == xs[i]:
            j += 1
        r[order[i:j + 1]] = 0.5 * (i + j)
        i = j + 1
    return r


def spearman(x, y):
    """Return Spearman's rank correlation of ``x`` and ``y`` (``nan`` if one is constant)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if len(x) < 3 or np.ptp(x) == 0.0 or np.ptp(y) == 0.0:
        return math.nan
    rx, ry = _ranks(x), _ranks(y)
    return float(np.corrcoef(rx, ry)[0, 1])


def _stats(records, key):
    vals = [r[key] for r in records]
    return {'median': percentile(vals, 50), 'p95': percentile(vals, 95),
            'worst': percentile(vals, 100)}


def _within(records, limit):
    ok = sum(1 for r in records if r['status'] == 'ok' and r['position_max_m'] <= limit)
    return ok / max(1, len(records))


def summarise(records, within_m=0.1):
    """
    Return the statistics of a study per scenario and controller.

    For every metric: ``median``, ``p95`` and ``worst`` (nearest rank, failed runs
    count as ``inf``), over all cases and over the cases that are not thrust-saturated
    (``followable``); the counts of runs, failures and saturated runs; the fraction of
    runs within ``within_m`` max position error; and the rank correlation of the
    steady position RMSE with every perturbed parameter (``sensitivity``).
    """
    groups = {}
    for r in records:
        groups.setdefault(r['scenario'], {}).setdefault(r['controller'], []).append(r)
    out = {}
    for scenario, by_ctrl in groups.items():
        out[scenario] = {}
        for ctrl, recs in by_ctrl.items():
            follow = [r for r in recs if not r['saturated'] and r['status'] == 'ok'] + \
                [r for r in recs if r['status'] != 'ok']
            ok = [r for r in recs if r['status'] == 'ok']
            entry = {
                'runs': len(recs), 'failed': len(recs) - len(ok),
                'saturated': sum(1 for r in recs if r['saturated']),
                'within_fraction': _within(recs, within_m),
                'within_fraction_followable': _within(follow, within_m),
                'all': {k: _stats(recs, k) for k in METRICS},
                'followable': {k: _stats(follow, k) for k in METRICS},
                'sensitivity': {},
            }
            y = [r['position_rmse_m'] for r in ok]
            for key in SPREAD_KEYS:
                rho = spearman([r['params'][key] for r in ok], y)
                if math.isfinite(rho):
                    entry['sensitivity'][key] = rho
            out[scenario][ctrl] = entry
    return out


def _cases_of(records, scenario, ctrl):
    return {r['case']: r for r in records
            if r['scenario'] == scenario and r['controller'] == ctrl}


def ratio_breakdown(records, scenario, num, den, metric='position_rmse_m'):
    """
    Explain the ratio of two controllers' ``metric`` over the cases both flew.

    The perturbation whose rank correlation with the per-case ratio ``num / den`` is the
    largest in magnitude is the *cause*; the cases are then grouped by it (each value of
    a parameter with at most four distinct values, terciles otherwise) and the medians
    of both controllers are given per group: where the goal holds and where it does not.

    Returns
    -------
    dict or None
        ``metric``, ``cause``, ``rho`` (its rank correlation with the ratio) and
        ``groups``: a list
        of ``dict(label, cases, num, den)`` (medians of ``metric``); ``None`` when fewer
        than three cases were flown by both without failure.

    """
    a = _cases_of(records, scenario, num)
    b = _cases_of(records, scenario, den)
    common = [c for c in sorted(a) if c in b and a[c]['status'] == b[c]['status'] == 'ok'
              and b[c][metric] > 0.0]
    if len(common) < 3:
        return None
    ratio = [a[c][metric] / b[c][metric] for c in common]
    rhos = {}
    for key in SPREAD_KEYS:
        rho = spearman([a[c]['params'][key] for c in common], ratio)
        if math.isfinite(rho):
            rhos[key] = rho
    if not rhos:
        return None
    cause = max(rhos, key=lambda k: abs(rhos[k]))
    x = np.array([a[c]['params'][cause] for c in common])
    values = np.unique(x)
    if len(values) <= 4:
        groups = [(f'{v:g}', x == v) for v in values]
    else:
        t1, t2 = np.quantile(x, [1.0 / 3.0, 2.0 / 3.0])
        groups = [(f'<= {t1:.3g}', x <= t1), (f'{t1:.3g} - {t2:.3g}', (x > t1) & (x <= t2)),
                  (f'> {t2:.3g}', x > t2)]
    out = []
    for label, mask in groups:
        idx = np.flatnonzero(mask)
        out.append({'label': label, 'cases': int(len(idx)),
                    'num': percentile([a[common[i]][metric] for i in idx], 50),
                    'den': percentile([b[common[i]][metric] for i in idx], 50)})
    return {'metric': metric, 'cause': cause, 'rho': rhos[cause], 'groups': out}


def goal_checks(records, summary):
    """
    Evaluate the goals of the study (issue 10) where their controllers were flown.

    Returns
    -------
    list of dict
        ``goal``, ``scenario``, ``value``, ``target``, ``met`` (bool), ``cause`` (for a
        comparison with another controller, the perturbation that best explains the
        per-case ratio, :func:`ratio_breakdown`; otherwise the one whose rank
        correlation with the smc error is largest) and, for comparisons, ``breakdown``
        (the :func:`ratio_breakdown` result or ``None``).

    """
    checks = []
    for scenario, by_ctrl in summary.items():
        if 'smc' not in by_ctrl:
            continue
        smc = by_ctrl['smc']
        sens = smc['sensitivity']
        cause = max(sens, key=lambda k: abs(sens[k])) if sens else ''
        med = smc['all']['position_rmse_m']['median']
        if 'pid' in by_ctrl:
            pid = by_ctrl['pid']['all']['position_rmse_m']['median']
            bd = ratio_breakdown(records, scenario, 'smc', 'pid')
            checks.append({'goal': 'smc median RMSE <= 0.5 x pid', 'scenario': scenario,
                           'value': med, 'target': 0.5 * pid, 'met': med <= 0.5 * pid,
                           'cause': bd['cause'] if bd else cause, 'breakdown': bd})
            a = _cases_of(records, scenario, 'smc')
            b = _cases_of(records, scenario, 'pid')
            common = [c for c in a if c in b and a[c]['status'] == b[c]['status'] == 'ok']
            cs = percentile([a[c]['chattering_mean'] for c in common], 50)
            cp = percentile([b[c]['chattering_mean'] for c in common], 50)
            ratio = cs / cp if cp > 0 else math.inf
            bd = ratio_breakdown(records, scenario, 'smc', 'pid', 'chattering_mean')
            checks.append({'goal': 'smc chattering <= 1.5 x pid (medians, same cases)',
                           'scenario': scenario, 'value': ratio, 'target': 1.5,
                           'met': ratio <= 1.5, 'cause': bd['cause'] if bd else '',
                           'breakdown': bd})
        if 'inverse_dynamics' in by_ctrl:
            inv = by_ctrl['inverse_dynamics']['all']['position_rmse_m']['median']
            bd = ratio_breakdown(records, scenario, 'smc', 'inverse_dynamics')
            checks.append({'goal': 'smc median RMSE < inverse_dynamics', 'scenario': scenario,
                           'value': med, 'target': inv, 'met': med < inv,
                           'cause': bd['cause'] if bd else cause, 'breakdown': bd})
        if scenario == 'helix':
            p95 = smc['followable']['position_max_m']['p95']
            checks.append({'goal': 'smc p95 max error < 0.15 m (followable cases)',
                           'scenario': scenario, 'value': p95, 'target': 0.15,
                           'met': p95 < 0.15, 'cause': cause})
    return checks
