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
PNG plots of evaluated bags (matplotlib, Agg backend; no display needed).

Every figure overlays all the bags given (one colour per bag), so that runs of several
controllers on the same scenario compare at a glance. Positions are plotted in the
evaluator's world NED frame: the top view shows east to the right and north up (a map),
the 3D view has depth increasing downwards.
"""

from pathlib import Path

import numpy as np

_AXES = ('X [N]', 'Y [N]', 'Z [N]', 'K [N m]', 'M [N m]', 'N [N m]')

#: Longest series drawn per line; longer ones are decimated by an integer stride (a
#: 100 Hz hour is 360 000 points, far more than a figure's pixels).
MAX_POINTS = 20000


def _every(n):
    return slice(None, None, max(1, -(-n // MAX_POINTS)))


def _pyplot():
    import matplotlib
    matplotlib.use('Agg', force=True)
    import matplotlib.pyplot as plt
    return plt


def _colors(n):
    plt = _pyplot()
    cycle = plt.rcParams['axes.prop_cycle'].by_key().get('color', ['C0'])
    return [cycle[i % len(cycle)] for i in range(n)]


def plot_path(evaluations, path):
    """Write the path against the reference: 3D (NED, depth down) and top view."""
    plt = _pyplot()
    fig = plt.figure(figsize=(13, 6))
    ax3 = fig.add_subplot(1, 2, 1, projection='3d')
    ax2 = fig.add_subplot(1, 2, 2)
    for ev, c in zip(evaluations, _colors(len(evaluations))):
        k = _every(ev.p.shape[0])
        p, p_d = ev.p[k], ev.p_d[k]
        ax3.plot(p[:, 1], p[:, 0], p[:, 2], color=c, label=ev.label)
        ax3.plot(p_d[:, 1], p_d[:, 0], p_d[:, 2], color=c, ls='--', lw=0.8,
                 label=f'{ev.label} reference')
        ax2.plot(p[:, 1], p[:, 0], color=c, label=ev.label)
        ax2.plot(p_d[:, 1], p_d[:, 0], color=c, ls='--', lw=0.8,
                 label=f'{ev.label} reference')
        ax2.plot(ev.p[:1, 1], ev.p[:1, 0], 'o', color=c, ms=4)
    ax3.set_xlabel('east [m]')
    ax3.set_ylabel('north [m]')
    ax3.set_zlabel('down [m]')
    ax3.invert_zaxis()
    ax3.set_title('path (solid) vs reference (dashed)')
    ax2.set_xlabel('east [m]')
    ax2.set_ylabel('north [m]')
    ax2.set_aspect('equal', adjustable='datalim')
    ax2.grid(True, alpha=0.3)
    ax2.set_title('top view')
    ax2.legend(fontsize='small')
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_errors(evaluations, path):
    """Write position error (norm and per NED axis) and attitude error over time."""
    plt = _pyplot()
    fig, axes = plt.subplots(5, 1, figsize=(11, 11), sharex=True)
    names = ('|e_p| [m]', 'north error [m]', 'east error [m]', 'down error [m]',
             'attitude error [deg]')
    for ev, c in zip(evaluations, _colors(len(evaluations))):
        k = _every(ev.t.size)
        t, e_p = ev.t[k], ev.e_p[k]
        axes[0].plot(t, np.linalg.norm(e_p, axis=1), color=c, label=ev.label)
        for i in range(3):
            axes[i + 1].plot(t, e_p[:, i], color=c)
        axes[4].plot(t, np.rad2deg(ev.e_att[k]), color=c)
    _finish_time_plot(plt, fig, axes, names, 'tracking errors', path)


def _finish_time_plot(plt, fig, axes, ylabels, title, path):
    """Label, grid and title a stack of time plots, then save and close the figure."""
    for ax, name in zip(axes, ylabels):
        ax.set_ylabel(name)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize='small')
    axes[0].set_title(title)
    axes[-1].set_xlabel('time [s]')
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_wrench(evaluations, path):
    """Write the recorded body wrench (FRD), with the replayed one dashed when present."""
    plt = _pyplot()
    fig, axes = plt.subplots(6, 1, figsize=(11, 13), sharex=True)
    for ev, c in zip(evaluations, _colors(len(evaluations))):
        kr = _every(ev.t.size)
        kt = _every(0 if ev.tau_t is None else ev.tau_t.size)
        for i in range(6):
            if ev.tau is not None:
                axes[i].plot(ev.tau_t[kt], ev.tau[kt, i], color=c, lw=0.8,
                             label=ev.label if i == 0 else None)
            if ev.tau_replay is not None:
                axes[i].plot(ev.t[kr], ev.tau_replay[kr, i], color=c, ls='--', lw=0.8,
                             label=f'{ev.label} replay' if i == 0 else None)
    replayed = any(ev.tau_replay is not None for ev in evaluations)
    _finish_time_plot(plt, fig, axes, _AXES,
                      'body wrench (FRD): recorded (solid), replayed (dashed)' if replayed
                      else 'commanded body wrench (FRD)', path)


def plot_sliding(evaluations, path):
    """Write the recorded sliding variable ``s`` (6 components)."""
    plt = _pyplot()
    fig, axes = plt.subplots(6, 1, figsize=(11, 13), sharex=True)
    for ev, c in zip(evaluations, _colors(len(evaluations))):
        if ev.s is None:
            continue
        k = _every(ev.s_t.size)
        for i in range(min(6, ev.s.shape[1])):
            axes[i].plot(ev.s_t[k], ev.s[k, i], color=c, lw=0.8,
                         label=ev.label if i == 0 else None)
    _finish_time_plot(plt, fig, axes, [f's[{i}]' for i in range(6)], 'sliding variable s',
                      path)


def write_plots(evaluations, out_dir):
    """
    Write every applicable figure for ``evaluations`` into ``out_dir``.

    Parameters
    ----------
    evaluations : list of uuv_smc.core.evaluation.recorded.BagEvaluation
        The evaluated bags (overlaid in each figure).
    out_dir : str or os.PathLike
        Folder, created if needed.

    Returns
    -------
    list of pathlib.Path
        ``path.png`` and ``errors.png`` always, ``wrench.png`` when a bag has a
        recorded or replayed wrench, ``sliding.png`` when one recorded ``s``.

    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    jobs = [('path.png', plot_path), ('errors.png', plot_errors)]
    if any(ev.tau is not None or ev.tau_replay is not None for ev in evaluations):
        jobs.append(('wrench.png', plot_wrench))
    if any(ev.s is not None for ev in evaluations):
        jobs.append(('sliding.png', plot_sliding))
    for name, fn in jobs:
        fn(evaluations, out / name)
        written.append(out / name)
    return written


def plot_identification(result, path):
    """
    Write the identified model's velocity prediction on the held-out segments.

    Parameters
    ----------
    result : uuv_smc.core.identification.IdentificationResult
        The identification (``result.holdout``: measured, smoothed and simulated
        velocity of the held-out segments, concatenated in time order).
    path : str or os.PathLike
        PNG file.

    """
    plt = _pyplot()
    hold = result.holdout
    fig, axes = plt.subplots(6, 1, figsize=(11, 13), sharex=True)
    n = len(hold['t'])
    dt = float(hold['t'][1] - hold['t'][0]) if n > 1 else 1.0
    x = np.arange(n) * dt          # the held-out segments one after the other
    k = _every(n)
    names = ('u [m/s]', 'v [m/s]', 'w [m/s]', 'p [rad/s]', 'q [rad/s]', 'r [rad/s]')
    for i, ax in enumerate(axes):
        if not n:
            continue
        ax.plot(x[k], hold['measured'][k, i], color='0.75', lw=0.6,
                label='measured' if i == 0 else None)
        ax.plot(x[k], hold['smoothed'][k, i], color='C0', lw=1.0,
                label='measured, smoothed' if i == 0 else None)
        ax.plot(x[k], hold['simulated'][k, i], color='C3', lw=1.0, ls='--',
                label='simulated by the identified model' if i == 0 else None)
        nrmse = result.nrmse[_DOFS[i]]
        status = '' if result.dof_status[_DOFS[i]]['identified'] else ' (not identified)'
        ax.text(0.01, 0.85, f'{_DOFS[i]}: NRMSE {nrmse:.3f}{status}' if nrmse == nrmse
                else f'{_DOFS[i]}: not moved in the held-out data{status}',
                transform=ax.transAxes, fontsize='small')
    _finish_time_plot(plt, fig, axes, names,
                      f'held-out segments ({hold["segments"]}, concatenated): body velocity',
                      path)


_DOFS = ('surge', 'sway', 'heave', 'roll', 'pitch', 'yaw')
