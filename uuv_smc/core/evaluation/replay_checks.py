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
Checks of an ``evaluate_bag --replay`` against the recording it replays.

A params file of another vehicle (BlueROV2 gains and thrusters over a RexROV bag) gives
thruster limits the recorded command was never subject to: the recorded command's time at
saturation, counted against them when no ``--wrench-limits`` is given, goes from 0 to the
whole run (14.96 s of 14.96 s on a 15 s RexROV demo bag), and a replayed controller may sit
at them where the recorded one did not. :func:`replay_saturation_warnings` says both.
"""

import numpy as np

from uuv_smc.core.evaluation.metrics import saturation
from uuv_smc.core.evaluation.metrics import thrusters_at_limit
from uuv_smc.core.evaluation.replay import matched_commands

AXES = ('X', 'Y', 'Z', 'K', 'M', 'N')
#: A component is at its limit from ``(1 - REL_TOL) * limit`` (as
#: :func:`uuv_smc.core.evaluation.metrics.saturation`).
REL_TOL = 1e-3
#: Replay-only saturation below this fraction of the matched samples (or 3) is not warned
#: about: a replay of the recorded controller may cross a limit a sample earlier or later.
MIN_FRACTION = 0.01


def _limits(values):
    lim = np.asarray([np.inf if v is None else float(v) for v in values], dtype=float)
    return np.where(lim > 0.0, lim, np.inf)


def _matched(ev):
    """Return ``(rows of ev.t, recorded wrench)`` of the samples with a recorded command."""
    if ev.tau is None or ev.tau.shape[0] == 0:
        return None, None
    idx, match = matched_commands(ev.tau_t, ev.t)
    return np.flatnonzero(match), ev.tau[idx[match]]


def _hold(t, mask):
    """Seconds of the samples in ``mask`` (each held until the next sample)."""
    dt = np.zeros_like(t)
    dt[:-1] = np.diff(t)
    return float(np.sum(dt[mask]))


def _enough(mask):
    return np.count_nonzero(mask) >= max(3, MIN_FRACTION * mask.size)


def replay_saturation_warnings(ev, replay):
    """
    Warn when the replayed vehicle's limits do not fit the recorded command.

    Two warnings: the recorded command exceeds the thruster limits of the replayed vehicle
    (so they are not the recorded vehicle's, and the time at saturation counted against
    them is meaningless), and the replayed controller saturates at them where the recorded
    command did not (its own saturation detected from its plateaus,
    :func:`uuv_smc.core.evaluation.metrics.saturation` without limits). Adds
    ``replay_saturation_time_s`` to ``ev.metrics``.

    Parameters
    ----------
    ev : uuv_smc.core.evaluation.recorded.BagEvaluation
        With ``tau_replay`` set (aligned with ``ev.t``).
    replay : uuv_smc.core.evaluation.replay.Replay
        The replay (``wrench_limits``, ``vehicle``, ``source``).

    Returns
    -------
    list of str
        Notes starting with ``'warning: '`` (printed on stderr by ``evaluate_bag``).

    """
    limits = getattr(replay, 'wrench_limits', None)
    if limits is None or ev.tau_replay is None or ev.t.size < 2:
        return []
    lim = _limits(limits)
    alloc = getattr(replay, 'allocator', None)
    tau_r = ev.tau_replay
    ev.metrics['replay_saturation_time_s'] = saturation(
        ev.t, tau_r, lim, allocator=alloc)['saturation_time_s']
    rows, tau_rec = _matched(ev)
    if rows is None or rows.size < 2:
        return []
    t = ev.t[rows]
    span = f'{float(t[-1] - t[0]):.2f} s'
    what = (f'the thruster limits of {getattr(replay.vehicle, "name", "?")!r} '
            f'({getattr(replay, "source", "--replay")})')
    out = []
    over = np.abs(tau_rec) > (1.0 + REL_TOL) * lim
    if _enough(np.any(over, axis=1)):
        ratio = np.max(np.abs(tau_rec) / lim, axis=0)
        worst = int(np.argmax(ratio))
        text = (f'warning: replay: the recorded command exceeds {what} during '
                f'{_hold(t, np.any(over, axis=1)):.2f} s of {span} (up to '
                f'{ratio[worst]:.1f} times on {AXES[worst]}): the params file is not for '
                'the recorded vehicle')
        used = ev.metrics.get('saturation_limits')
        if used == [None if not np.isfinite(x) else float(x) for x in lim]:
            text += (f'; the time at saturation ({ev.metrics["saturation_time_s"]:.2f} s) '
                     "is counted against those limits: give the recorded vehicle's with "
                     '--wrench-limits')
        out.append(text)
    sat_r = np.abs(tau_r[rows]) >= (1.0 - REL_TOL) * lim
    own = _limits(saturation(t, tau_rec)['saturation_limits'])
    sat_rec = np.any(np.abs(tau_rec) >= (1.0 - REL_TOL) * own, axis=1)
    cut_r = np.zeros(rows.size, dtype=bool)
    if alloc is not None:
        # the roll/pitch-first cut leaves a thrust at its limit, not an axis
        cut_r = thrusters_at_limit(tau_r[rows], alloc, REL_TOL)
        sat_rec |= thrusters_at_limit(tau_rec, alloc, REL_TOL)
    only = (np.any(sat_r, axis=1) | cut_r) & ~sat_rec
    if _enough(only):
        axes = ', '.join([AXES[i] for i in range(6) if np.any(sat_r[only, i])]
                         + (['thrusters'] if np.any(cut_r[only]) else []))
        out.append(f'warning: replay: the replayed controller saturates at {what} on '
                   f'{axes} during {_hold(t, only):.2f} s of {span} where the recorded '
                   'command did not: are these the recorded vehicle and gains?')
    return out
