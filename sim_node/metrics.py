# Copyright 2026 Inverse dynamics learner maintainers
#
# Redistribution and use in source and binary forms, with or without
# modification, are permitted provided that the following conditions are met:
#
#    * Redistributions of source code must retain the above copyright
#      notice, this list of conditions and the following disclaimer.
#
#    * Redistributions in binary form must reproduce the above copyright
#      notice, this list of conditions and the following disclaimer in the
#      documentation and/or other materials provided with the distribution.
#
#    * Neither the name of the Inverse dynamics learner maintainers nor the names of its
#      contributors may be used to endorse or promote products derived from
#      this software without specific prior written permission.
#
# THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS IS"
# AND ANY EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE
# IMPLIED WARRANTIES OF MERCHANTABILITY AND FITNESS FOR A PARTICULAR PURPOSE
# ARE DISCLAIMED. IN NO EVENT SHALL THE COPYRIGHT HOLDER OR CONTRIBUTORS BE
# LIABLE FOR ANY DIRECT, INDIRECT, INCIDENTAL, SPECIAL, EXEMPLARY, OR
# CONSEQUENTIAL DAMAGES (INCLUDING, BUT NOT LIMITED TO, PROCUREMENT OF
# SUBSTITUTE GOODS OR SERVICES; LOSS OF USE, DATA, OR PROFITS; OR BUSINESS
# INTERRUPTION) HOWEVER CAUSED AND ON ANY THEORY OF LIABILITY, WHETHER IN
# CONTRACT, STRICT LIABILITY, OR TORT (INCLUDING NEGLIGENCE OR OTHERWISE)
# ARISING IN ANY WAY OUT OF THE USE OF THIS SOFTWARE, EVEN IF ADVISED OF THE
# POSSIBILITY OF SUCH DAMAGE.


"""Tracking-error bookkeeping for closed-loop runs: per-cycle RMS per joint, in degrees."""

from __future__ import annotations

from typing import Any

import numpy as np


class TrackingLog:
    """
    Preallocated log of the closed loop at the control rate.

    Parameters
    ----------
    n_steps
        Number of control steps to reserve (grows if exceeded).
    n_joints
        Number of joints n.

    Attributes filled by :meth:`append` / :meth:`append_refs` (first ``size`` rows valid):
        time: (N,) s; error: (N, n) rad, q_des − q; tau: (N, n) applied torque, N·m;
        tau_ff: (N, n) feedforward torque (NaN where none was available), N·m.

    """

    #: rows kept by reference (`append_refs`) before they are written into the arrays
    BLOCK = 256

    def __init__(self, n_steps: int, n_joints: int) -> None:
        self.n_joints = n_joints
        self._size = 0  # rows written into the arrays
        self._time = np.zeros(n_steps)
        self._error = np.zeros((n_steps, n_joints))
        self._tau = np.zeros((n_steps, n_joints))
        self._tau_ff = np.zeros((n_steps, n_joints))
        # rows not yet written (`append_refs`): times, desired q, true q, tau, tau_ff / None
        self._refs: tuple[list[Any], ...] = ([], [], [], [], [])
        self._nan_row = np.full(n_joints, np.nan)

    @property
    def size(self) -> int:
        """Return the number of control steps logged (rows, also those not yet written)."""
        return self._size + len(self._refs[0])

    # the arrays, with every row appended so far written into them
    @property
    def time(self) -> np.ndarray:
        """Return the times (N,) s (full length; the first ``size`` rows are valid)."""
        self._materialise()
        return self._time

    @property
    def error(self) -> np.ndarray:
        """Return the tracking errors (N, n) rad, q_des − q."""
        self._materialise()
        return self._error

    @property
    def tau(self) -> np.ndarray:
        """Return the applied torques (N, n) N·m."""
        self._materialise()
        return self._tau

    @property
    def tau_ff(self) -> np.ndarray:
        """Return the feedforward torques (N, n) N·m, NaN where none was available."""
        self._materialise()
        return self._tau_ff

    def _grow(self, need: int) -> None:
        new = max(16, 2 * self._time.shape[0], need)
        for name in ('_time', '_error', '_tau', '_tau_ff'):
            old = getattr(self, name)
            arr = np.zeros((new,) + old.shape[1:])
            arr[: self._size] = old[: self._size]
            setattr(self, name, arr)

    def append(
        self, t: float, error: np.ndarray, tau: np.ndarray, tau_ff: np.ndarray | None
    ) -> None:
        """Record one control step (time s, error (n,) rad, torques (n,) N·m)."""
        if self._refs[0]:
            self._materialise()
        i = self._size
        if i == self._time.shape[0]:
            self._grow(i + 1)
        self._time[i] = t
        self._error[i] = error
        self._tau[i] = tau
        self._tau_ff[i] = np.nan if tau_ff is None else tau_ff
        self._size = i + 1

    def append_refs(self, t: float, desired: np.ndarray, q: np.ndarray, tau: np.ndarray,
                    tau_ff: np.ndarray | None) -> None:
        """
        Record one control step by reference: error = desired − q, computed later, in blocks.

        ``desired``, ``q`` (n,) rad and ``tau``, ``tau_ff`` (n,) N·m (``tau_ff`` None: no
        feedforward) are kept, not copied, until the rows are written (every `BLOCK` calls and
        whenever the arrays are read): the caller guarantees that **none of them is ever
        written again** (e.g. read-only arrays that nothing else writes: the trajectory's
        tables, the simulator's per-step states, the controller's per-step torques).  The rows
        are the same numbers as `append(t, desired - q, tau, tau_ff)` gives (the same
        subtraction, elementwise).
        """
        refs = self._refs
        refs[0].append(t)
        refs[1].append(desired)
        refs[2].append(q)
        refs[3].append(tau)
        refs[4].append(tau_ff)
        if len(refs[0]) >= self.BLOCK:
            self._materialise()

    def _materialise(self) -> None:
        """Write the rows kept by reference into the arrays (in order)."""
        times, desired, q, tau, tau_ff = self._refs
        k = len(times)
        if not k:
            return
        self._refs = ([], [], [], [], [])
        i = self._size
        if i + k > self._time.shape[0]:
            self._grow(i + k)
        self._time[i:i + k] = times
        np.subtract(np.array(desired), np.array(q), out=self._error[i:i + k])
        self._tau[i:i + k] = np.array(tau)
        nan = self._nan_row
        self._tau_ff[i:i + k] = np.array([nan if x is None else x for x in tau_ff])
        self._size = i + k

    def view(self) -> dict[str, np.ndarray]:
        """Return the valid rows: time (N,), error (N, n), tau (N, n), tau_ff (N, n)."""
        self._materialise()
        n = self._size
        return {
            'time': self._time[:n],
            'error': self._error[:n],
            'tau': self._tau[:n],
            'tau_ff': self._tau_ff[:n],
        }


def rms_per_cycle(time: np.ndarray, error: np.ndarray, period: float) -> np.ndarray:
    """
    RMS tracking error per complete trajectory cycle and joint, in degrees.

    Parameters
    ----------
    time
        (N,) s, starting at 0.
    error
        (N, n) rad.
    period
        Cycle length, s (> 0).

    Returns
    -------
    numpy.ndarray
        (C, n) degrees, one row per *complete* cycle [c·T, (c+1)·T); C may be 0.

    """
    if not period > 0:
        raise ValueError(f'period must be > 0 s, got {period!r}')
    time = np.asarray(time, dtype=float)
    error = np.asarray(error, dtype=float)
    if error.ndim != 2 or error.shape[0] != time.shape[0]:
        raise ValueError(f'error must be (N, n) with N = len(time), got {error.shape}')
    eps = 1e-9 * period
    # A cycle is complete when the samples reach to within one sample period of its end.
    step = float(np.median(np.diff(time))) if time.size > 1 else 0.0
    n_cycles = int(np.floor((time[-1] + step + eps) / period)) if time.size else 0
    rows = []
    for c in range(n_cycles):
        mask = (time >= c * period - eps) & (time < (c + 1) * period - eps)
        if not mask.any():
            continue
        rows.append(np.sqrt(np.mean(error[mask] ** 2, axis=0)))
    if not rows:
        return np.zeros((0, error.shape[1]))
    return np.degrees(np.array(rows))


def rms_window(time: np.ndarray, error: np.ndarray, start: float, stop: float) -> np.ndarray:
    """RMS error per joint over [start, stop) s, in degrees; (n,)."""
    mask = (time >= start) & (time < stop)
    if not mask.any():
        raise ValueError(f'no samples in window [{start}, {stop}) s')
    return np.degrees(np.sqrt(np.mean(error[mask] ** 2, axis=0)))
