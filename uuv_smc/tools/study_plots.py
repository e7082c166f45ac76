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
The plots of ``uuv_smc_study`` (``plots/`` of its output folder), drawn with matplotlib.

Box plots of the steady errors, sensitivity to each perturbation, the worst run re-flown
from its case seed and the trade-off curves of the gain sweeps.
"""

import math

import numpy as np

from uuv_smc.core.simulation import study as st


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
