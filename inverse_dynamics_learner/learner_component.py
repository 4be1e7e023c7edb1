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
The ROS-free learner component: /joint_states + /reference in, /feedforward + diagnostics out.

This class holds everything the ``learner`` ROS node does; the node (``learner_node.py``) and the
in-process runner only move messages in and out of it and call :meth:`LearnerComponent.update`
at the learner rate.  Messages are real ROS 2 message objects (the rosbags Jazzy classes here,
rclpy's classes in the node, converted field by field by the node).

Per learner tick (default every 10 ms):
1. the newest training sample is taken from the joint states buffered so far
   (:class:`~inverse_dynamics_learner.acceleration.SampleEstimator`: q, q̇, q̈ from a zero-phase
   local-polynomial fit over the last ``sample_window`` seconds of measured positions, target =
   the efforts weighted by the same differentiator's weights; the sample is half a window old)
   and, if learning is on, given to ``learner.observe``.  A window with too few messages or a
   gap gives no sample (counted in the diagnostics as ``samples_skipped/<reason>``);
2. ``learner.tick()`` advances the hyperparameter optimiser by one segment;
3. the feedforward torque for every point of the newest unanswered ``/reference`` is predicted and
   published on ``/feedforward`` (same header and points, ``effort`` = predicted torque N·m).
Diagnostics are published at ``diagnostics_rate_hz``.

A malformed message (wrong names or array lengths, NaN/Inf, a stamp that goes backwards) is
rejected and counted under its reason; it never reaches the learner.
"""

from __future__ import annotations

from collections import Counter
import logging
from math import inf, isfinite
import time
from typing import Any

from inverse_dynamics_learner import ros_messages as rm
from inverse_dynamics_learner.acceleration import AccelerationEstimator, SampleEstimator
import numpy as np

LOGGER = logging.getLogger(__name__)
_add_reduce = np.add.reduce  # (ndarray.sum without its Python wrapper)
_is_sealed = rm._is_sealed

JOINT_STATES = '/joint_states'
REFERENCE = '/reference'
FEEDFORWARD = '/feedforward'
DIAGNOSTICS = '/learner/diagnostics'
#: number of recent ticks over which the diagnostics' p50/p99 update times are taken
TIMING_WINDOW = 1000
#: /joint_states messages queued at most before they are decoded without waiting for a tick
#: (bounded memory when nothing ticks; decoding early gives the same estimator contents)
JS_QUEUE_LIMIT = 256

_NS = 1_000_000_000
_F64 = np.dtype(np.float64)
_add_reduce = np.add.reduce


class LearnerComponent:
    """
    Drive a :class:`~inverse_dynamics_learner.learner.Learner` from ROS 2 messages.

    Parameters
    ----------
        learner: Any object with the Learner protocol (observe, tick, predict, diagnostics).
        joint_names: Names of the n joints in learner order; incoming messages are mapped by name.
        update_rate_hz: Learner tick rate, Hz (> 0).
        sample_window: Window of the sample estimator, s (> 0): samples are half of it old.
        sample_source: Signal differentiated for q̈: ``'position'`` (default) or ``'velocity'``.
        sample_min_messages: A window with fewer messages gives no sample.
        acceleration_half_window: Deprecated; 0 (default) uses the time window above, h > 0
            selects the legacy estimator (2h + 1 messages, velocity fit, centre-mean target).
        diagnostics_rate_hz: Rate of ``/learner/diagnostics``, Hz (> 0).
        learning_enabled: Whether samples are learned (``set_learning`` switches it).
        report_timing: Include the wall-clock update time in the diagnostics (the ROS node
            does; the deterministic runner does not, so that its logs are reproducible).

    """

    inputs = {
        JOINT_STATES: 'sensor_msgs/msg/JointState',
        REFERENCE: 'trajectory_msgs/msg/JointTrajectory',
    }
    outputs = {
        FEEDFORWARD: 'trajectory_msgs/msg/JointTrajectory',
        DIAGNOSTICS: 'diagnostic_msgs/msg/DiagnosticArray',
    }

    def __init__(
        self,
        learner: Any,
        joint_names: list[str],
        update_rate_hz: float = 100.0,
        acceleration_half_window: int = 0,
        diagnostics_rate_hz: float = 1.0,
        learning_enabled: bool = True,
        report_timing: bool = True,
        sample_window: float = 0.08,
        sample_source: str = 'position',
        sample_min_messages: int = 8,
    ) -> None:
        if not update_rate_hz > 0:
            raise ValueError(f'update_rate_hz must be > 0 Hz, got {update_rate_hz!r}')
        if not diagnostics_rate_hz > 0:
            raise ValueError(f'diagnostics_rate_hz must be > 0 Hz, got {diagnostics_rate_hz!r}')
        if len(joint_names) != learner.n_joints:
            raise ValueError(
                f'joint_names must list {learner.n_joints} joints, got {len(joint_names)}'
            )
        self.learner = learner
        self.joint_names = list(joint_names)
        self.n_joints = len(joint_names)
        self.period_ns = int(round(1e9 / update_rate_hz))
        self.diagnostics_period_ns = int(round(1e9 / diagnostics_rate_hz))
        h = acceleration_half_window
        if isinstance(h, bool) or int(h) != h or h < 0:
            raise ValueError(f'acceleration_half_window must be an integer >= 0, got {h!r}')
        self._estimator: SampleEstimator | AccelerationEstimator
        if h > 0:
            LOGGER.warning('acceleration_half_window=%d selects the deprecated message-count '
                           'estimator; set it to 0 to use sample_window=%g s', h, sample_window)
            self._estimator = AccelerationEstimator(self.n_joints, int(h))
        else:
            self._estimator = SampleEstimator(self.n_joints, sample_window, source=sample_source,
                                              min_messages=sample_min_messages)
        self.learning_enabled = bool(learning_enabled)
        self.report_timing = bool(report_timing)
        self._rejected: Counter[str] = Counter()
        # /joint_states messages received but not yet decoded: decoded as one batch at the
        # next tick (or whenever the estimator or the counters are looked at)
        self._js_queue: list[Any] = []
        self._names_list = list(self.joint_names)
        self.samples_learned = 0
        self.ticks = 0
        self.feedforward_published = 0
        self._last_js_stamp: int | None = None
        self._last_ref_stamp: int | None = None
        self._last_sample_stamp: int | None = None
        self._pending_reference: rm.ParsedTrajectory | None = None
        self._next_diagnostics_ns = 0
        self._last_std = np.full(self.n_joints, np.nan)
        # predictive std (K, n) of the last answered reference; its mean over the points is
        # taken when the diagnostics are read (1 Hz), not at every tick
        self._last_std_rows: np.ndarray | None = None
        self._update_seconds = 0.0
        self._tick_us = np.zeros(TIMING_WINDOW)  # wall time of the last ticks (ring), µs
        self._max_tick_us = 0.0

    # ------------------------------------------------------------------ inputs
    @property
    def estimator(self) -> SampleEstimator | AccelerationEstimator:
        """Return the sample estimator, holding every joint state received so far."""
        self._drain_joint_states()
        return self._estimator

    @property
    def rejected(self) -> Counter[str]:
        """Return the rejected messages so far per ``topic:reason`` (queued ones included)."""
        self._drain_joint_states()
        return self._rejected

    def receive(self, topic: str, msg: Any) -> None:
        """
        Take one message of a subscribed topic (the runner's and the node's entry).

        A ``/joint_states`` message is queued and decoded with the others at the next tick
        (:meth:`update`), or earlier when the estimator or the counters are read or
        ``JS_QUEUE_LIMIT`` messages wait: the same checks, counts and estimator contents as
        :meth:`on_joint_state` per message.
        """
        if topic == JOINT_STATES:
            self._js_queue.append(msg)
            if len(self._js_queue) >= JS_QUEUE_LIMIT:
                self._drain_joint_states()
        elif topic == REFERENCE:
            self.on_reference(msg)
        else:
            raise ValueError(f'topic must be one of {sorted(self.inputs)}, got {topic!r}')

    def _drain_joint_states(self) -> None:
        """Decode and buffer the queued /joint_states messages (one batch when well formed)."""
        queue = self._js_queue
        if not queue:
            return
        self._js_queue = []
        if not self._push_batch(queue):
            for msg in queue:  # the exact per-message path: checks, reasons, counts
                self._on_joint_state(msg)

    def _push_batch(self, msgs: list[Any]) -> bool:
        """
        Buffer well-formed joint states in one vectorised step; False (nothing done) otherwise.

        Well formed: JointState objects whose names are the expected ones in the expected
        order, n float64 values each of position, velocity and effort, finite, stamps increasing
        strictly from the last one.  Anything else goes through the per-message path.
        """
        names, typename = self._names_list, rm.JOINT_STATE
        stamps: list[int] = []
        pos, vel, eff = [], [], []
        prev = self._last_js_stamp
        if prev is None:
            prev = -inf
        try:
            for m in msgs:
                if m.__msgtype__ != typename or m.name != names:
                    return False
                st = m.header.stamp
                nsec = st.nanosec
                if not 0 <= nsec < _NS:
                    return False
                stamp = st.sec * _NS + nsec
                if stamp <= prev:
                    return False
                prev = stamp
                stamps.append(stamp)
                pos.append(m.position)
                vel.append(m.velocity)
                eff.append(m.effort)
            # One array of all 3k vectors.  Only a float64 (3k, n) block is taken: that holds
            # exactly when every message's field converts to n float64 values, as the
            # per-message parser requires (and the values are the same); the rest takes that
            # path.
            k = len(stamps)
            block = np.array(pos + vel + eff)
            if block.dtype != _F64 or block.shape != (3 * k, self.n_joints):
                return False
            if not isfinite(_add_reduce(block, None)) and not np.isfinite(block).all():
                return False  # (a finite sum proves every entry finite; else the exact test)
            self._estimator._push_checked(stamps, block[:k], block[k:2 * k], block[2 * k:])
        except (AttributeError, TypeError, ValueError):
            return False
        self._last_js_stamp = stamps[-1]
        return True

    def on_joint_state(self, msg: Any) -> bool:
        """Buffer one /joint_states message; returns False (and counts why) if rejected."""
        self._drain_joint_states()  # keep the order of the messages
        return self._on_joint_state(msg)

    def _on_joint_state(self, msg: Any) -> bool:
        try:
            stamp, q, qd, effort = rm.parse_joint_state(msg, self.joint_names)
        except rm.MessageError as err:
            self._reject(JOINT_STATES, err.reason, str(err))
            return False
        if self._last_js_stamp is not None and stamp <= self._last_js_stamp:
            self._reject(JOINT_STATES, 'stamp_not_increasing',
                         f'stamp {stamp} ns after {self._last_js_stamp} ns')
            return False
        try:
            self._estimator.push(stamp, q, qd, effort)
        except ValueError as err:  # parse_joint_state's checks make this unreachable
            self._reject(JOINT_STATES, 'value', str(err))
            return False
        self._last_js_stamp = stamp
        return True

    def on_reference(self, msg: Any) -> bool:
        """Store one /reference message to answer at the next tick; False if rejected."""
        try:
            # (the controller's sealed /reference: its own immutable blocks, unchecked; any
            # other message: `parse_joint_trajectory`'s checked copies)
            ref = rm._parse_joint_trajectory_sealed(
                msg, self.joint_names, require=('positions', 'velocities', 'accelerations'))
        except rm.MessageError as err:
            self._reject(REFERENCE, err.reason, str(err))
            return False
        if self._last_ref_stamp is not None and ref.stamp_ns < self._last_ref_stamp:
            self._reject(REFERENCE, 'stamp_not_increasing',
                         f'stamp {ref.stamp_ns} ns after {self._last_ref_stamp} ns')
            return False
        self._last_ref_stamp = ref.stamp_ns
        self._pending_reference = ref
        return True

    def _reject(self, topic: str, reason: str, detail: str) -> None:
        key = f'{topic}:{reason}'
        if self._rejected[key] == 0:
            LOGGER.warning('rejected %s message (%s): %s', topic, reason, detail)
        self._rejected[key] += 1

    # ------------------------------------------------------------------ control
    def set_learning(self, enabled: bool) -> None:
        """Switch learning on or off; prediction continues either way."""
        self.learning_enabled = bool(enabled)

    def reset(self) -> None:
        """Forget the learned model (via the learner's reset) and the buffered joint states."""
        self.learner.reset()
        self._drain_joint_states()  # as if received one by one: checked, then forgotten
        self._estimator.reset()
        self._last_sample_stamp = None
        self.samples_learned = 0

    # ------------------------------------------------------------------ update
    def _feedforward_message(self, ref: rm.ParsedTrajectory, tau: Any) -> Any:
        """
        /feedforward: the reference's stamp, times, q, q̇, q̈ (K, n) and ``tau`` (K, n) N·m.

        When the reference came from the sealed parse (its times and blocks immutable) and
        ``tau`` is a finite (one sum) float64 (K, n) array, the sealed builder: the reference's
        immutable arrays shared, ``tau`` an immutable copy; otherwise `joint_trajectory`
        (its checks and errors, e.g. for a prediction that is not finite).
        """
        times, p, v, a = ref.times_from_start_ns, ref.positions, ref.velocities, \
            ref.accelerations
        if (type(tau) is np.ndarray and tau.dtype == np.float64 and tau.shape == p.shape
                and _is_sealed(times) and _is_sealed(p) and _is_sealed(v) and _is_sealed(a)
                and type(ref.stamp_ns) is int and 0 <= ref.stamp_ns <= rm._MAX_STAMP_NS
                and isfinite(_add_reduce(tau, None))):
            names = list(rm._checked_names(tuple(self.joint_names), 'names'))
            return rm._joint_trajectory_sealed(ref.stamp_ns, names, times,
                                               (p, v, a, rm._sealed_copy(tau)))
        return rm.joint_trajectory(ref.stamp_ns, self.joint_names, times, p, v, a,
                                   efforts=tau)

    def update(self, now_ns: int) -> list[tuple[str, Any]]:
        """Run one learner tick at time ``now_ns``; returns the (topic, message) pairs to send."""
        started = time.perf_counter()
        out: list[tuple[str, Any]] = []
        self._drain_joint_states()
        sample = self._estimator.estimate()
        if (
            self.learning_enabled
            and sample is not None
            and (self._last_sample_stamp is None or sample.stamp_ns > self._last_sample_stamp)
        ):
            self.learner.observe(sample.q, sample.qd, sample.qdd, sample.tau)
            self._last_sample_stamp = sample.stamp_ns
            self.samples_learned += 1
        self.learner.tick()
        self.ticks += 1
        ref = self._pending_reference
        if ref is not None:
            tau, std = self.learner.predict(ref.positions, ref.velocities, ref.accelerations)
            self._last_std_rows = np.array(std)  # (a copy: the learner may reuse its array)
            out.append((FEEDFORWARD, self._feedforward_message(ref, tau)))
            self.feedforward_published += 1
            self._pending_reference = None
        elapsed = time.perf_counter() - started
        self._update_seconds += elapsed
        self._tick_us[(self.ticks - 1) % TIMING_WINDOW] = 1e6 * elapsed
        self._max_tick_us = max(self._max_tick_us, 1e6 * elapsed)
        if now_ns >= self._next_diagnostics_ns:
            out.append((DIAGNOSTICS, self.diagnostics_message(now_ns)))
            self._next_diagnostics_ns = now_ns + self.diagnostics_period_ns
        return out

    def diagnostics(self) -> dict[str, float | int | str]:
        """Learner diagnostics plus the component's own counters (flat key -> value)."""
        values: dict[str, float | int | str] = dict(self.learner.diagnostics())
        values['learning_enabled'] = int(self.learning_enabled)
        values['samples_learned'] = self.samples_learned
        values['ticks'] = self.ticks
        if self.report_timing:
            values['mean_update_time_us'] = 1e6 * self._update_seconds / max(self.ticks, 1)
            recent = self._tick_us[:min(self.ticks, TIMING_WINDOW)]
            if recent.size:
                p50, p99 = np.percentile(recent, [50, 99])
                values['update_time_p50_us'] = float(p50)
                values['update_time_p99_us'] = float(p99)
            values['update_time_max_us'] = float(self._max_tick_us)
        if self._last_std_rows is not None:
            self._last_std = np.mean(self._last_std_rows, axis=0)
            self._last_std_rows = None
        for j, name in enumerate(self.joint_names):
            values[f'predictive_std/{name}'] = float(self._last_std[j])
        self._drain_joint_states()
        for key, count in sorted(getattr(self._estimator, 'skipped', {}).items()):
            values[f'samples_skipped/{key}'] = int(count)
        values['rejected_total'] = int(sum(self._rejected.values()))
        for key, count in sorted(self._rejected.items()):
            values[f'rejected/{key}'] = int(count)
        return values

    def diagnostics_message(self, now_ns: int) -> Any:
        """Build the /learner/diagnostics message for time ``now_ns``."""
        values = self.diagnostics()
        level = 1 if values['rejected_total'] else 0
        text = 'rejected messages (see rejected/*)' if level else 'ok'
        return rm.diagnostic_array(now_ns, 'learner', 'inverse_dynamics_learner', values,
                                   level=level, message=text)
