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
The ROS-free plant component: torque commands in, joint states and clock out, at 1 kHz.

Holds everything the ``puma_sim`` node does except its timing loop: at each update it integrates
the plant over the past step with the command that is due (zero torque, with a warning, when
commands have stopped arriving for longer than ``command_timeout``), then publishes
``/joint_states`` (measured position rad, velocity rad/s, effort as the drive reports it N·m;
header.stamp = the time the measurement was taken) and ``/clock``.

I/O timing of a real drive bus: a command received at t acts from t + ``command_latency``; the
``/joint_states`` published at t carries the measurement taken at t − ``measurement_latency``
(nothing is published before the first measurement is that old). Both are whole multiples of the
plant step. Optional: Gaussian stamp jitter (std ``stamp_jitter`` s, clipped to ±0.45 step so
that the stamps stay strictly increasing) and dropped ``/joint_states`` messages (probability
``drop_probability``), both seeded by ``seed``.
"""

from __future__ import annotations

from collections import Counter, deque
import logging
import math
from typing import Any

from inverse_dynamics_learner import ros_messages as rm
import numpy as np
from sim_node.simulator import PumaSimulator

LOGGER = logging.getLogger(__name__)

COMMANDS = '/effort_controller/commands'
JOINT_STATES = '/joint_states'
CLOCK = '/clock'


class PlantComponent:
    """
    Drive a :class:`~sim_node.simulator.PumaSimulator` from ROS 2 messages.

    Parameters
    ----------
        simulator: The plant, already reset to its initial state at time 0.
        joint_names: Names of the n joints, in model order.
        command_timeout: Commands older than this (s) are replaced by zero torque.
        measurement_latency: Age of the published measurement (s), a multiple of the step.
        command_latency: Delay from receiving a command to applying it (s), a multiple of the
            step.
        stamp_jitter: Std of the Gaussian error of header.stamp (s), >= 0.
        drop_probability: Probability that a ``/joint_states`` message is not sent, [0, 1).
        seed: Seed of the jitter and drop draws.

    """

    inputs = {COMMANDS: 'std_msgs/msg/Float64MultiArray'}
    outputs = {
        JOINT_STATES: 'sensor_msgs/msg/JointState',
        CLOCK: 'rosgraph_msgs/msg/Clock',
    }

    def __init__(
        self,
        simulator: PumaSimulator,
        joint_names: list[str],
        command_timeout: float = 0.05,
        measurement_latency: float = 0.0,
        command_latency: float = 0.0,
        stamp_jitter: float = 0.0,
        drop_probability: float = 0.0,
        seed: int = 0,
    ) -> None:
        if len(joint_names) != simulator.n:
            raise ValueError(
                f'joint_names must list {simulator.n} joints, got {len(joint_names)}'
            )
        if not command_timeout > 0:
            raise ValueError(f'command_timeout must be > 0 s, got {command_timeout!r}')
        self.simulator = simulator
        self.joint_names = list(joint_names)
        # the names checked once for the trusted message builder (which falls back to the
        # public, checking one if they change or fail the check: same errors at `update`)
        try:
            self._names_checked = rm._checked_names(tuple(self.joint_names), 'names')
        except (TypeError, ValueError):
            self._names_checked = ()
        self.n_joints = simulator.n
        self.period_ns = int(round(simulator.dt * 1e9))
        self.command_timeout_ns = int(round(command_timeout * 1e9))
        self._command = np.zeros(self.n_joints)
        self._command_time_ns: int | None = None
        self._now_ns = 0
        self._last_update_ns: int | None = None
        self.rejected: Counter[str] = Counter()
        self.timeouts = 0
        self._timed_out = False
        self._last_effort = np.zeros(self.n_joints)
        self.measurement_latency_steps = self._steps('measurement_latency', measurement_latency)
        self.command_latency_steps = self._steps('command_latency', command_latency)
        jitter = float(stamp_jitter)
        if not math.isfinite(jitter) or jitter < 0:
            raise ValueError(f'stamp_jitter must be >= 0 s, got {stamp_jitter!r}')
        drop = float(drop_probability)
        if not 0.0 <= drop < 1.0:
            raise ValueError(f'drop_probability must be in [0, 1), got {drop_probability!r}')
        self.stamp_jitter_ns = jitter * 1e9
        self.drop_probability = drop
        self._rng = np.random.default_rng([int(seed), 4])
        # (receive time ns, command) not yet due; (time ns, q, qd, effort) not yet published
        self._pending: deque[tuple[int, np.ndarray]] = deque()
        self._measurements: deque[tuple[int, np.ndarray, np.ndarray, np.ndarray]] = deque()
        self._last_stamp_ns = -1
        self.dropped = 0

    def _steps(self, name: str, value: float) -> int:
        """Return ``value`` s as a whole number of plant steps >= 0, or raise ValueError."""
        x = float(value)
        k = round(x * 1e9 / self.period_ns) if math.isfinite(x) else -1
        if k < 0 or abs(k * self.period_ns - x * 1e9) > 1.0:
            raise ValueError(f'{name} must be a whole multiple >= 0 of the plant step '
                             f'{self.period_ns * 1e-9} s, got {value!r}')
        return int(k)

    def receive(self, topic: str, msg: Any) -> None:
        """Take a command message; malformed commands are rejected and counted."""
        if topic != COMMANDS:
            raise ValueError(f'topic must be {COMMANDS!r}, got {topic!r}')
        try:
            # (the controller's sealed command: copied unchecked; anything else: checked)
            tau = rm._parse_float64_multiarray_sealed(msg, self.n_joints)
        except rm.MessageError as err:
            if self.rejected[err.reason] == 0:
                LOGGER.warning('rejected command (%s): %s', err.reason, err)
            self.rejected[err.reason] += 1
            return
        if self.command_latency_steps:
            self._pending.append((self._now_ns, tau))
            return
        self._command = tau
        self._command_time_ns = self._now_ns

    def _apply_due_commands(self, start_ns: int) -> None:
        """Make the newest command received at or before start_ns − latency the current one."""
        due = start_ns - self.command_latency_steps * self.period_ns
        pending = self._pending
        while pending and pending[0][0] <= due:
            received, tau = pending.popleft()
            self._command = tau
            # the timeout counts from the time the command takes effect
            self._command_time_ns = received + self.command_latency_steps * self.period_ns

    def _current_command(self, now_ns: int) -> np.ndarray:
        stale = (
            self._command_time_ns is None
            or now_ns - self._command_time_ns > self.command_timeout_ns
        )
        if stale and self._command_time_ns is not None:
            if not self._timed_out:
                LOGGER.warning('no command for %.3f s: applying zero torque',
                               (now_ns - self._command_time_ns) * 1e-9)
                self._timed_out = True
            self.timeouts += 1
            return np.zeros(self.n_joints)
        self._timed_out = False
        return self._command

    def update(self, now_ns: int) -> list[tuple[str, Any]]:
        """Integrate over the past step (if any) and publish the state due at ``now_ns``."""
        last = self._last_update_ns
        if last is not None:
            if now_ns - last != self.period_ns:
                raise ValueError(
                    f'now_ns must advance by one period ({self.period_ns} ns): got {now_ns} '
                    f'after {last}'
                )
            if self.command_latency_steps:
                self._apply_due_commands(last)
            # the current command (`_current_command`'s common case inline: a fresh command)
            received = self._command_time_ns
            if received is not None and now_ns - received <= self.command_timeout_ns:
                self._timed_out = False
                tau = self._command
            else:
                tau = self._current_command(now_ns)
            # (parsed commands and the zeros are float64 (n,) and finite: no second check)
            state = self.simulator.step_valid(tau)
            q, qd, effort = state.q_measured, state.qd_measured, state.effort_measured
        else:
            state = self.simulator.state
            q, qd, effort = state.q_measured, state.qd_measured, np.zeros(self.n_joints)
        self._last_update_ns = now_ns
        self._now_ns = now_ns
        self._last_effort = effort
        if self.measurement_latency_steps:
            self._measurements.append((now_ns, q, qd, effort))
            if len(self._measurements) <= self.measurement_latency_steps:
                return [(CLOCK, rm._clock_trusted(now_ns))]
            stamp_ns, q, qd, effort = self._measurements.popleft()
        else:
            stamp_ns = now_ns
        if self.stamp_jitter_ns > 0.0:
            half = 0.45 * self.period_ns
            dev = min(max(self._rng.standard_normal() * self.stamp_jitter_ns, -half), half)
            stamp_ns = max(stamp_ns + int(round(dev)), self._last_stamp_ns + 1)
        self._last_stamp_ns = stamp_ns
        if self.drop_probability > 0.0 and self._rng.random() < self.drop_probability:
            self.dropped += 1
            return [(CLOCK, rm._clock_trusted(now_ns))]
        # (the simulator's measured state is float64 (n,) and finite, as are the zeros before
        # the first step: the builder without the array checks, its arrays read-only so that
        # the controller's parse need not check or copy them again)
        return [(JOINT_STATES, rm._joint_state_sealed(stamp_ns, self.joint_names,
                                                      self._names_checked, q, qd, effort)),
                (CLOCK, rm._clock_trusted(now_ns))]
