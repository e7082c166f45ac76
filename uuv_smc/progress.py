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

"""One progress bar for the whole package (``evaluate_bag`` and the scenario runner)."""

import sys
import time


def _messages(done, total, elapsed):
    return f'{done}/{total} msgs {elapsed:.1f} s'


class ProgressBar:
    """
    A plain-text progress bar on a stream (stderr by default), redrawn in place.

    The line reads ``label: [#####.....]  50.0% detail``; it ends with a newline once the
    work is done (or at a forced update), and is drawn once more at most after that.

    Parameters
    ----------
    label : str
        Name at the start of the line.
    total : float
        Amount of work (messages, simulated seconds); a call may update it.
    detail : callable, optional
        ``detail(done, total, elapsed_s) -> str`` written after the percentage; by
        default ``'done/total msgs elapsed s'``.
    min_total : float
        Stay silent while ``total`` is below this (a small job needs no bar).
    period : float
        Redraw at most every ``period`` wall seconds (s); 0 redraws at every call. The
        final update is always drawn.
    enabled : bool
        False draws nothing (``--no-progress``).
    stream : file-like, optional
        Where to draw; ``sys.stderr`` by default.
    width : int
        Characters of the bar.

    Examples
    --------
    >>> bar = ProgressBar('run', 60.0, period=1.0)                  # doctest: +SKIP
    >>> bar.update(30.0)                                            # doctest: +SKIP

    """

    def __init__(self, label, total=0, *, detail=None, min_total=0, period=0.0,
                 enabled=True, stream=None, width=30):
        self.label = label
        self.total = total
        self.detail = detail or _messages
        self.min_total = min_total
        self.period = period
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.width = width
        self.shown = False
        self.finished = False
        self.start = time.monotonic()
        self._last = -float('inf')

    def __call__(self, done, total=None):
        """Update with ``done`` of ``total`` (the ``progress(done, total)`` callback form)."""
        self.update(done, total)

    def update(self, done, total=None, force=False):
        """
        Redraw the bar for ``done`` units of work, if due.

        Parameters
        ----------
        done : float
            Work done so far.
        total : float, optional
            New total amount of work.
        force : bool
            Draw now and end the line (the last update of an interrupted job).

        """
        if total is not None:
            self.total = total
        if not self.enabled or self.finished or self.total <= 0:
            return
        if self.total < self.min_total and not self.shown:
            return
        now = time.monotonic()
        final = force or done >= self.total
        if not final and now - self._last < self.period:
            return
        self._last = now
        self.shown = True
        frac = min(max(done / self.total, 0.0), 1.0)
        filled = int(round(frac * self.width))
        bar = '#' * filled + '.' * (self.width - filled)
        text = self.detail(done, self.total, now - self.start)
        self.stream.write(f'\r{self.label}: [{bar}] {100 * frac:5.1f}% {text}')
        if final:
            self.finished = True
            self.stream.write('\n')
        self.stream.flush()
