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
Build the plant and controller components of the ROS nodes, and the plant's deadline loop.

No ROS here: ``puma_sim`` and ``controller`` call these builders with their validated
parameters, so the node modules only move messages, and the builders construct the
components exactly as :func:`sim_node.scenario.build_closed_loop` does for the runner.
:class:`DeadlineLoop` is the fixed-rate loop ``puma_sim`` steps the plant in: it sleeps until
the next absolute deadline (no drift), counts overruns, and after a long stall re-synchronises
instead of running a burst of catch-up steps.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from logging import getLogger
from time import monotonic, sleep
from typing import Any

import numpy as np
from sim_node.controller_component import ControllerComponent
from sim_node.plant_component import PlantComponent
from sim_node.puma560 import build_model, default_puma560
from sim_node.scenario import (
    build_plant,
    controller_a_priori_model,
    CONTROLLER_SCHEMA,
    desired_trajectory,
)

LOGGER = getLogger(__name__)


def build_plant_component(sim_p: Mapping[str, Any],
                          ctrl_p: Mapping[str, Any] | None = None) -> PlantComponent:
    """
    Return the simulated Puma 560 for a validated ``puma_sim`` section.

    The same plant as the runner's (`scenario.build_plant`): it starts at rest at
    ``initial_position``, or by default at the first point of the controller's desired
    trajectory (``ctrl_p``, default: the ``controller`` defaults).
    """
    dt = 1.0 / sim_p['rate_hz']
    ctrl = dict(ctrl_p) if ctrl_p is not None else CONTROLLER_SCHEMA.defaults()
    trajectory = desired_trajectory(ctrl, build_model(default_puma560()), dt)
    return build_plant(sim_p, trajectory)


def build_controller_component(ctrl_p: Mapping[str, Any]) -> ControllerComponent:
    """Return the controller (trajectory, control law, gains) for a ``controller`` section."""
    names = list(ctrl_p['joint_names'])
    dt = 1.0 / ctrl_p['rate_hz']
    trajectory = desired_trajectory(dict(ctrl_p), build_model(default_puma560()), dt)
    apriori = controller_a_priori_model(ctrl_p)
    ct = ctrl_p['control'] == 'computed_torque'
    return ControllerComponent(
        trajectory, names, ctrl_p['control'],
        kp=ctrl_p['ct_kp'] if ct else ctrl_p['kp'], kd=ctrl_p['ct_kd'] if ct else ctrl_p['kd'],
        effort_limits=ctrl_p['effort_limits'], dt=dt,
        reference_period=1.0 / ctrl_p['reference_rate_hz'], a_priori_model=apriori)


class DeadlineLoop:
    """
    Call ``step()`` every ``period`` seconds against absolute deadlines on a monotonic clock.

    After each step the loop sleeps until the next deadline ``t0 + k·period``. A step that ends
    after its next deadline is an overrun (counted in ``overruns``, logged the first time and
    every ``warn_every`` overruns); the next step then starts at once. When the loop is more
    than ``max_lag`` periods behind (a stall), it drops the missed deadlines (``skipped``) and
    restarts the schedule from now. ``clock`` and ``sleep`` are injectable for tests.
    """

    def __init__(self, period: float, step: Callable[[], None],
                 clock: Callable[[], float] = monotonic,
                 sleep: Callable[[float], None] = sleep,
                 max_lag: int = 20, warn_every: int = 1000) -> None:
        """Check the period (> 0 s) and the lag limit (>= 1 period)."""
        if not period > 0:
            raise ValueError(f'period must be > 0 s, got {period!r}')
        if max_lag < 1:
            raise ValueError(f'max_lag must be >= 1 period, got {max_lag!r}')
        self.period = float(period)
        self.step = step
        self.clock = clock
        self.sleep = sleep
        self.max_lag = int(max_lag)
        self.warn_every = int(warn_every)
        self.steps = 0
        self.overruns = 0
        #: steps that ended more than one period after their deadline (a missed step)
        self.misses = 0
        #: total and largest wall time spent inside step() (s): the loop's own work
        self.busy = 0.0
        self.max_busy = 0.0
        self.skipped = 0
        self.max_late = 0.0

    def run(self, should_stop: Callable[[], bool]) -> None:
        """Step until ``should_stop()`` is true (checked before every step)."""
        deadline = self.clock()
        while not should_stop():
            started = self.clock()
            self.step()
            self.steps += 1
            deadline += self.period
            now = self.clock()
            self.busy += now - started
            self.max_busy = max(self.max_busy, now - started)
            late = now - deadline
            if late <= 0:
                self.sleep(-late)
                continue
            self.overruns += 1
            self.misses += late > self.period
            self.max_late = max(self.max_late, late)
            if self.overruns == 1 or self.overruns % self.warn_every == 0:
                LOGGER.warning('plant step overran its deadline by %.3f ms (%d overruns in %d '
                               'steps)', 1e3 * late, self.overruns, self.steps)
            if late > self.max_lag * self.period:
                missed = int(late // self.period)
                self.skipped += missed
                deadline += missed * self.period

    def summary(self) -> str:
        """Return the one-line summary that ``puma_sim`` logs at shutdown (the bench parses it)."""
        return (f'stopped after {self.steps} steps, {self.overruns} overruns '
                f'(max {1e3 * self.max_late:.2f} ms late), {self.skipped} skipped, '
                f'{self.misses} later than one period; step work mean '
                f'{1e3 * self.busy / max(self.steps, 1):.3f} ms, max {1e3 * self.max_busy:.2f} ms')


class PeriodStats:
    """
    Wall-clock intervals between calls of :meth:`tick` (e.g. command publishes), last ``size``.

    ``summary()`` gives the count and the p50/p99/max interval in ms: the period jitter of a
    1 kHz loop (:meth:`record` adds a measured interval, e.g. a latency, instead). ``clock`` is
    injectable for tests.
    """

    def __init__(self, size: int = 10_000, clock: Callable[[], float] = monotonic) -> None:
        """Keep the last ``size`` (>= 1) intervals."""
        if size < 1:
            raise ValueError(f'size must be >= 1, got {size!r}')
        self.clock = clock
        self.count = 0
        self._last: float | None = None
        self._ring = np.zeros(int(size))

    def tick(self) -> None:
        """Record the interval since the previous call (nothing at the first call)."""
        now = self.clock()
        if self._last is not None:
            self.record(now - self._last)
        self._last = now

    def record(self, seconds: float) -> None:
        """Record one interval (s) directly (e.g. a latency measured elsewhere)."""
        self._ring[self.count % self._ring.size] = seconds
        self.count += 1

    def percentiles_ms(self) -> tuple[float, float, float]:
        """Return (p50, p99, max) of the recorded intervals in ms (zeros when none)."""
        recent = self._ring[:min(self.count, self._ring.size)]
        if not recent.size:
            return 0.0, 0.0, 0.0
        p50, p99 = np.percentile(recent, [50, 99])
        return 1e3 * float(p50), 1e3 * float(p99), 1e3 * float(recent.max())

    def summary(self, what: str) -> str:
        """Return ``'<what> over N samples: p50 ... ms, p99 ... ms, max ... ms'``."""
        p50, p99, top = self.percentiles_ms()
        return (f'{what} over {min(self.count, self._ring.size)} samples: '
                f'p50 {p50:.3f} ms, p99 {p99:.3f} ms, max {top:.3f} ms')
