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


"""
Training samples from joint-state messages: delayed, zero-phase local-polynomial fits.

A learner that only sees ``/joint_states`` (position rad, velocity rad/s, effort N·m) has no
acceleration measurement.  Learning does not need the newest sample, so the estimators here fit,
by least squares on the actual message stamps, a local polynomial over a window of past
messages and evaluate it at the window *centre*: no phase error, at the price of a delay of half
a window.  The torque target is paired with the differentiator's own weights.

:class:`SampleEstimator` (the default) uses a window in SECONDS (``window``, 80 ms by default),
whatever the message rate, spacing, gaps and drops.  With a linear differentiator
q̈̂ = Σ_i c_i y_i of the window's samples y_i at stamps t_0 < … < t_{W−1} and a torque τ_k held
over step k = (t_{k−1}, t_k] (``effort`` of message k, see CONVENTIONS.md), the plant's
acceleration a(s) enters q̈̂ through a kernel, q̈̂ = ∫ K(s) a(s) ds, and the target with the
same kernel is τ̂ = Σ_k w_k τ_k, w_k = ∫_{step k} K:

* positions (``source='position'``, the default): q_i = q_0 + q̇_0(t_i − t_0) +
  ∫ (t_i − s)_+ a(s) ds and Σ c_i = Σ c_i t_i = 0, so K(s) = Σ_i c_i (t_i − s)_+ and
  w_k = Δt_k · Σ_{i≥k} c_i (t_i − m_k), m_k the midpoint of step k;
* velocities (``source='velocity'``): q̇_i − q̇_{i−1} = Δt_i·a_i (a_i the mean acceleration of
  step i), so w_k = Δt_k · Σ_{i≥k} c_i.

Either way Σ_k w_k = 1 exactly when the fit reproduces quadratics (positions) or lines
(velocities).  For a piecewise-constant acceleration a_k the estimate is exactly q̈̂ = Σ w_k a_k,
so (q̈̂, τ̂) is a consistent inverse-dynamics pair up to the variation of M(q) and h(q, q̇)
over the window, and white torque noise is averaged down to std σ·‖w‖₂ instead of σ/√2.
Positions are the default source: encoder positions are quantised but not lagged, while a
drive's velocity is a low-passed difference of them and lags the true velocity (measured in
``bench/bench_label_noise.py``; see docs/learner.md).  q and q̇ of the sample come from the same
position fit at the centre (not the raw quantised or lagged message values).

A window with fewer than ``min_messages`` messages, a span shorter than half the window, or a gap
between consecutive messages longer than ``max_gap`` (default a quarter of the window) yields no
sample; :attr:`SampleEstimator.skipped` counts why.

:class:`AccelerationEstimator` is the earlier estimator, kept for the deprecated
``acceleration_half_window`` parameter: 2h + 1 messages, a quadratic fit to the velocities and
the mean of the two centre efforts as the target (its torque pairing is exact only without
torque noise and at a constant rate).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
import math

import numpy as np

SOURCES = ('position', 'velocity')


@dataclass(frozen=True)
class TrainingSample:
    """
    One training sample for the learner.

    Attributes
    ----------
    stamp_ns
        Time of the sample (the window centre), ns.
    q
        Joint positions (n,), rad.
    qd
        Joint velocities (n,), rad/s.
    qdd
        Estimated joint accelerations (n,), rad/s².
    tau
        Joint torques (n,), N·m, paired with ``qdd`` as described in the module docstring.

    """

    stamp_ns: int
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray


_NEW_SAMPLE = object.__new__


def _sample(stamp_ns: int, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
            tau: np.ndarray) -> TrainingSample:
    """``TrainingSample(stamp_ns, q, qd, qdd, tau)`` without the frozen ``__init__`` (hot path)."""
    sample = _NEW_SAMPLE(TrainingSample)
    sample.__dict__.update(stamp_ns=stamp_ns, q=q, qd=qd, qdd=qdd, tau=tau)
    return sample


class _StateRing:
    """
    Ring buffer of the newest joint states (stamps, q, q̇, effort), shared by the estimators.

    Subclasses call :meth:`_init_ring` in their constructor; ``_count`` states are held, the
    newest at ``_head - 1``.
    """

    def _init_ring(self, n_joints: int, size: int) -> None:
        self._ring_size = size
        self._stamps = np.zeros(size, dtype=np.int64)
        self._q = np.zeros((size, n_joints))
        self._qd = np.zeros((size, n_joints))
        self._effort = np.zeros((size, n_joints))
        self._count = 0
        self._head = 0  # index where the next state is written
        self._last_stamp = 0
        self._scratch = np.zeros((3, n_joints))

    def reset(self) -> None:
        """Forget all buffered joint states (a subclass's skip counters are kept)."""
        self._count = 0
        self._head = 0

    def push(self, stamp_ns: int, q: np.ndarray, qd: np.ndarray, effort: np.ndarray) -> None:
        """
        Buffer one joint state.

        Parameters
        ----------
        stamp_ns
            Measurement stamp, ns; must be strictly greater than the previous one.
        q
            Joint positions (n,), rad.
        qd
            Joint velocities (n,), rad/s.
        effort
            Torque held over the step since the previous measurement (n,), N·m.

        Raises
        ------
        ValueError
            on a stamp that does not increase, wrong lengths or non-finite values;
            the buffer is unchanged then.

        """
        if self._count and stamp_ns <= self._last_stamp:
            raise ValueError(
                f'stamp_ns must increase strictly: got {stamp_ns} after {self._last_stamp}')
        # Validate in a scratch buffer first, so that a rejected state leaves the ring unchanged.
        _check_state(self._q.shape[1], self._scratch, q, qd, effort)
        i = self._head
        self._q[i], self._qd[i], self._effort[i] = self._scratch
        self._stamps[i] = stamp_ns
        self._last_stamp = int(stamp_ns)
        self._head = (i + 1) % self._ring_size
        self._count = min(self._count + 1, self._ring_size)

    def push_many(self, stamps_ns: np.ndarray, q: np.ndarray, qd: np.ndarray,
                  effort: np.ndarray) -> None:
        """
        Buffer k joint states at once: the same result as k calls of :meth:`push`.

        Parameters
        ----------
        stamps_ns
            Measurement stamps (k,) int64 ns, strictly increasing and after the previous one.
        q, qd, effort
            Joint positions rad, velocities rad/s, efforts N·m, each (k, n) float64.

        Raises
        ------
        ValueError
            on any bad state (stamps not increasing, wrong shapes, non-finite values); the
            buffer is unchanged then (the caller may push the states one by one to find it).

        """
        k = len(stamps_ns)
        n = self._q.shape[1]
        if not k:
            return
        for name, arr in (('q', q), ('qd', qd), ('effort', effort)):
            if getattr(arr, 'shape', None) != (k, n):
                raise ValueError(f'{name} must have shape ({k}, {n}), '
                                 f'got {getattr(arr, "shape", None)}')
        stamps = stamps_ns.tolist() if isinstance(stamps_ns, np.ndarray) else list(stamps_ns)
        if (self._count and stamps[0] <= self._last_stamp) or any(
                a >= b for a, b in zip(stamps, stamps[1:], strict=False)):
            raise ValueError('stamps_ns must increase strictly (also after the buffered ones)')
        if not (math.isfinite(float(q.sum())) and math.isfinite(float(qd.sum()))
                and math.isfinite(float(effort.sum()))):
            if not (np.isfinite(q).all() and np.isfinite(qd).all()
                    and np.isfinite(effort).all()):
                raise ValueError('q, qd and effort must be finite')
        self._push_checked(stamps, q, qd, effort)

    def _push_checked(self, stamps: list[int], q: np.ndarray, qd: np.ndarray,
                      effort: np.ndarray) -> None:
        """
        :meth:`push_many` of states whose shapes, values and order the caller has checked.

        ``stamps`` (k,) int ns (a list), strictly increasing; q, qd, effort (k, n) finite
        float64 (rad, rad/s, N·m).  Only the first stamp is checked here, against the buffered
        ones (ValueError, nothing changed): the one fact the caller cannot see.
        """
        k = len(stamps)
        if not k:
            return
        if self._count and stamps[0] <= self._last_stamp:
            raise ValueError('stamps_ns must increase strictly (also after the buffered ones)')
        size = self._ring_size
        if k > size:  # only the newest states fit
            stamps, q, qd, effort = stamps[-size:], q[-size:], qd[-size:], effort[-size:]
            k = size
        i = self._head
        first = size - i  # states written before the ring wraps
        if k <= first:  # the common case: one slice per array
            j = i + k
            self._q[i:j] = q
            self._qd[i:j] = qd
            self._effort[i:j] = effort
            self._stamps[i:j] = stamps
        else:
            for dst, src in ((self._q, q), (self._qd, qd), (self._effort, effort)):
                dst[i:] = src[:first]
                dst[:k - first] = src[first:]
            self._stamps[i:] = stamps[:first]
            self._stamps[:k - first] = stamps[first:]
        self._last_stamp = int(stamps[-1])
        self._head = (i + k) % size
        self._count = min(self._count + k, size)


class AccelerationEstimator(_StateRing):
    """
    Legacy estimator: 2h + 1 messages, velocity fit, mean of the two centre efforts.

    Parameters
    ----------
    n_joints
        Number of joints n.
    half_window
        h; the window holds 2h + 1 joint states and estimates are h steps old.
    order
        Polynomial order fitted to the velocity (1 or 2; 2 is exact for constant jerk).

    """

    def __init__(self, n_joints: int, half_window: int = 5, order: int = 2) -> None:
        if int(n_joints) != n_joints or n_joints < 1:
            raise ValueError(f'n_joints must be a positive integer, got {n_joints!r}')
        if int(half_window) != half_window or half_window < 1:
            raise ValueError(f'half_window must be an integer >= 1, got {half_window!r}')
        if order not in (1, 2):
            raise ValueError(f'order must be 1 or 2, got {order!r}')
        if 2 * half_window + 1 < order + 1:
            raise ValueError('half_window too small for the polynomial order')
        self.n_joints = int(n_joints)
        self.half_window = int(half_window)
        self.order = int(order)
        self._init_ring(self.n_joints, 2 * self.half_window + 1)

    @property
    def window_size(self) -> int:
        """Return the number of joint states a full window holds (2h + 1)."""
        return 2 * self.half_window + 1

    def ready(self) -> bool:
        """Whether a full window is buffered, so that :meth:`estimate` gives a sample."""
        return self._count == self.window_size

    def estimate(self) -> TrainingSample | None:
        """Sample at the centre of the newest full window, or None before the window is full."""
        if not self.ready():
            return None
        order = np.arange(self._head, self._head + self.window_size) % self.window_size
        stamps = self._stamps[order]
        c = self.half_window
        t = (stamps - stamps[c]).astype(float) * 1e-9
        scale = max(abs(t[0]), abs(t[-1]))
        s = t / scale
        vander = np.vander(s, self.order + 1, increasing=True)  # (W, order+1)
        # Least-squares polynomial coefficients for every joint at once; the derivative at the
        # centre (s = 0) is the linear coefficient divided by the time scale.
        coef, *_ = np.linalg.lstsq(vander, self._qd[order], rcond=None)
        qdd = coef[1] / scale
        ci, cn = order[c], order[c + 1]
        tau = 0.5 * (self._effort[ci] + self._effort[cn])
        return TrainingSample(
            stamp_ns=int(stamps[c]),
            q=self._q[ci].copy(),
            qd=self._qd[ci].copy(),
            qdd=qdd,
            tau=tau,
        )


def _check_state(
    n: int, scratch: np.ndarray, q: np.ndarray, qd: np.ndarray, effort: np.ndarray
) -> None:
    """Copy q, qd, effort into scratch (3, n) or raise ValueError naming the bad field."""
    # One finite check for all three vectors: the sum is finite only if every entry is (an
    # overflowing sum of finite entries merely takes the exact per-field path).
    for k, (name, value) in enumerate((('q', q), ('qd', qd), ('effort', effort))):
        arr = np.asarray(value, dtype=float)
        if arr.shape != (n,):
            raise ValueError(f'{name} must have shape ({n},), got {arr.shape}')
        scratch[k] = arr
    if not math.isfinite(scratch.sum()):
        for k, name in enumerate(('q', 'qd', 'effort')):
            if not np.all(np.isfinite(scratch[k])):
                raise ValueError(f'{name} must be finite, got {scratch[k]}')


class SampleEstimator(_StateRing):
    """
    Time-windowed, zero-phase training samples from irregularly stamped joint states.

    Parameters
    ----------
    n_joints
        Number of joints n.
    window
        Window length T, s (> 0; default 0.08): each sample is fitted to the messages of the last
        T seconds and is T/2 old.
    order
        Polynomial order of the fit (2 or 3; default 3, exact for constant jerk also with
        irregular stamps).  Velocities use the same order when ``source='velocity'``.
    source
        ``'position'`` (default) or ``'velocity'``: the signal differentiated for q̈.
    min_messages
        A window with fewer messages gives no sample (>= order + 2; default 8).
    max_gap
        Longest allowed gap between consecutive messages in the window, s (default T/4).
    capacity
        Messages kept (default 1024: an 80 ms window up to 12 kHz).

    """

    def __init__(
        self,
        n_joints: int,
        window: float = 0.08,
        order: int = 3,
        source: str = 'position',
        min_messages: int = 8,
        max_gap: float | None = None,
        capacity: int = 1024,
    ) -> None:
        if isinstance(n_joints, bool) or int(n_joints) != n_joints or n_joints < 1:
            raise ValueError(f'n_joints must be a positive integer, got {n_joints!r}')
        w = float(window) if np.isscalar(window) else float('nan')
        if not (math.isfinite(w) and w > 0):
            raise ValueError(f'window must be a duration > 0 s, got {window!r}')
        if order not in (2, 3):
            raise ValueError(f'order must be 2 or 3, got {order!r}')
        if source not in SOURCES:
            raise ValueError(f'source must be one of {SOURCES}, got {source!r}')
        if isinstance(min_messages, bool) or int(min_messages) != min_messages or (
            min_messages < order + 2
        ):
            raise ValueError(
                f'min_messages must be an integer >= order + 2 = {order + 2}, got '
                f'{min_messages!r}')
        gap = 0.25 * w if max_gap is None else float(max_gap)
        if not (math.isfinite(gap) and gap > 0):
            raise ValueError(f'max_gap must be a duration > 0 s, got {max_gap!r}')
        if isinstance(capacity, bool) or int(capacity) != capacity or capacity < min_messages:
            raise ValueError(f'capacity must be an integer >= min_messages, got {capacity!r}')
        self.n_joints = int(n_joints)
        self.window = w
        self.order = int(order)
        self.source = source
        self.min_messages = int(min_messages)
        self.max_gap = gap
        self.capacity = int(capacity)
        self._window_ns = int(round(w * 1e9))
        self._max_gap_ns = int(round(gap * 1e9))
        self._init_ring(self.n_joints, self.capacity)
        #: why windows gave no sample: 'too_few_messages', 'too_short', 'gap' -> count
        self.skipped: Counter[str] = Counter()
        #: torque weights w (W − 1,) of the last sample (efforts of messages 1..W−1)
        self.last_weights = np.zeros(0)
        #: differentiator coefficients c (W,) of the last sample, 1/s² (position) or 1/s
        self.last_coefficients = np.zeros(0)
        # (relative stamps as bytes, centre offset ns, half span s, P, c, w) of the last fit
        self._fit_cache: tuple | None = None
        self._span_len = 0  # messages in the last window found by the search

    def _window_span(self) -> tuple[int, int] | None:
        """
        Ring slice [a, b) holding the messages of the newest window, or None if it wraps.

        The buffered states, oldest first, are the ring slice [start, capacity) (when wrapped)
        followed by [0, head); the window is a suffix of them (stamps increase), so only the
        slice holding its first state is searched: the same states as a search of all.
        """
        c, head = self._count, self._head
        stamps = self._stamps
        lo = self._last_stamp - self._window_ns
        start = head - c
        if start < 0:  # wrapped
            if not (head and stamps[0] < lo):
                return None  # the window starts in the older slice [start, capacity)
            start = 0  # the window starts in the newer slice [0, head)
        # First a guess: as many messages as the last window (a steady rate), which the search
        # would return exactly when the first one is in the window and the one before it not
        # (stamps increase strictly); else the search.
        a = head - self._span_len
        if start <= a < head and stamps[a] >= lo and (a == start or stamps[a - 1] < lo):
            return a, head
        a = start + int(np.searchsorted(stamps[start:head], lo, side='left'))
        self._span_len = head - a
        return a, head

    def _window_indices(self) -> np.ndarray:
        """Ring indices of the messages of the newest window, oldest first."""
        span = self._window_span()
        if span is not None:
            return np.arange(*span)
        c, head, cap = self._count, self._head, self.capacity
        lo = self._last_stamp - self._window_ns
        start = head - c + cap
        first = start + int(np.searchsorted(self._stamps[start:cap], lo, side='left'))
        return np.concatenate((np.arange(first, cap), np.arange(0, head)))

    def estimate(self) -> TrainingSample | None:
        """
        Sample at the centre of the newest window, or None (counted in ``skipped``).

        Returns q, q̇ (position fit), q̈ (fit of ``source``) at the centre of the span of the
        window's messages and τ = Σ w_k effort_k (see the module docstring).
        """
        if self._count == 0:
            return None
        span = self._window_span()
        if span is not None:  # the window is one ring slice (all but ~W/capacity of the ticks)
            a, b = span
            if b - a < self.min_messages:
                self.skipped['too_few_messages'] += 1
                return None
            # views: the same values as the gathers below, in the same C-contiguous layout
            stamps, Q, V, E = self._stamps[a:b], self._q[a:b], self._qd[a:b], \
                self._effort[a + 1:b]
        else:
            idx = self._window_indices()
            if idx.size < self.min_messages:
                self.skipped['too_few_messages'] += 1
                return None
            stamps, Q, V, E = self._stamps[idx], self._q[idx], self._qd[idx], \
                self._effort[idx[1:]]
        start_ns = int(stamps[0])
        rel = stamps - start_ns
        key = rel.tobytes()
        fit = self._fit_cache
        if fit is not None and fit[0] == key:
            # the same relative stamps as the last fit (a steady rate): the same checks pass and
            # the same functionals result, so they are reused (bit for bit what they would be)
            _key, offset, half, P, c, w = fit
            beta = P @ Q
            qdd = c @ Q if self.source == 'position' else c @ V
            self.last_coefficients = c
            self.last_weights = w
            return _sample(start_ns + offset, beta[0], beta[1] / half, qdd, w @ E)
        if 2 * (stamps[-1] - stamps[0]) < self._window_ns:
            self.skipped['too_short'] += 1
            return None
        if np.max(np.diff(stamps)) > self._max_gap_ns:
            self.skipped['gap'] += 1
            return None
        centre_ns = int(stamps[0] + (stamps[-1] - stamps[0]) // 2)
        t = (stamps - centre_ns).astype(float) * 1e-9
        half = 0.5 * (t[-1] - t[0])
        vander = np.vander(t / half, self.order + 1, increasing=True)  # (W, order + 1)
        # rows of P: the least-squares coefficient functionals, (VᵀV)⁻¹Vᵀ (s in [−1, 1] keeps
        # VᵀV well conditioned)
        P = np.linalg.solve(vander.T @ vander, vander.T)
        beta = P @ Q
        q = beta[0]
        qd = beta[1] / half
        dt = np.diff(t)
        if self.source == 'position':
            c = P[2] * (2.0 / half**2)
            qdd = c @ Q
            mid = 0.5 * (t[1:] + t[:-1])
            s0 = np.cumsum(c[::-1])[::-1][1:]
            s1 = np.cumsum((c * t)[::-1])[::-1][1:]
            w = dt * (s1 - mid * s0)
        else:
            c = P[1] / half
            qdd = c @ V
            w = dt * np.cumsum(c[::-1])[::-1][1:]
        for arr in (P, c, w):
            arr.flags.writeable = False  # shared with the next samples of the same stamps
        self._fit_cache = (key, centre_ns - start_ns, half, P, c, w)
        self.last_coefficients = c
        self.last_weights = w
        return _sample(centre_ns, q, qd, qdd, w @ E)
