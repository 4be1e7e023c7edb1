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
Deterministic multi-rate in-process runner: components exchange ROS 2 messages only.

The runner plays the part of the ROS graph.  Every component declares the topics it consumes
(``inputs``), the topics it produces (``outputs``) and its update period (``period_ns``); at each
base step the runner calls ``update(now_ns)`` of every component whose period divides ``now_ns``,
in the order the components were given, and delivers each produced message at once to every
component subscribed to its topic (``receive(topic, msg)``).  Nothing else passes between
components, so a run behaves like the ROS graph with zero transport delay and a fixed execution
order, and is bit-for-bit repeatable.

The recorder gets every message with its log time, in production order, in batches of
``record_batch`` messages (the recorder's work then runs in one tight loop per batch instead of
between the components' work: measurably cheaper per message) and whenever
:meth:`Runner.flush_recording` is called; :meth:`Runner.run` flushes at its end, and whoever
steps the runner with :meth:`Runner.step` flushes before closing the recorder (``run_job`` does,
also on Ctrl-C and errors).  Components must not modify the messages they receive (the
learner component's queue relies on that too).

Default order per 1 ms step: plant (integrates the last command over the past step, publishes
``/joint_states`` and ``/clock``) → controller (publishes the command for the coming step, and
every 10 ms ``/reference`` for the *next* learner interval) → learner (every 10 ms: learns,
advances its optimiser one segment, answers the reference with ``/feedforward``).  The
feedforward used during an interval was therefore computed one learner tick earlier, as it would
be in the ROS graph where the learner needs up to one tick to answer.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Sequence
import time
from typing import Any, Protocol


class Component(Protocol):
    """What the runner needs of a component (plant, controller, learner)."""

    inputs: dict[str, str]
    outputs: dict[str, str]
    period_ns: int

    def receive(self, topic: str, msg: Any) -> None:
        """Take one message of a subscribed topic."""

    def update(self, now_ns: int) -> list[tuple[str, Any]]:
        """Advance to ``now_ns``; return the (topic, message) pairs produced."""


class Recorder(Protocol):
    """What the runner needs of a recorder (``McapRecorder``)."""

    def write(self, topic: str, msg: Any, log_time_ns: int) -> None:
        """Record one message."""


class Runner:
    """
    Compose components and step them on a common base period.

    Parameters
    ----------
        components: Components in execution order within a step.
        step_ns: Base step, ns (every component period must be a multiple of it).
        recorder: Optional recorder receiving every message produced.
        record_batch: Messages handed to the recorder together (>= 1; 1 = each at once).

    """

    def __init__(
        self,
        components: Sequence[Component],
        step_ns: int = 1_000_000,
        recorder: Recorder | None = None,
        record_batch: int = 64,
    ) -> None:
        if step_ns <= 0:
            raise ValueError(f'step_ns must be > 0, got {step_ns}')
        if isinstance(record_batch, bool) or not isinstance(record_batch, int) \
                or record_batch < 1:
            raise ValueError(f'record_batch must be an int >= 1 (messages), got {record_batch!r}')
        producers: dict[str, str] = {}
        for comp in components:
            if comp.period_ns <= 0 or comp.period_ns % step_ns:
                raise ValueError(
                    f'{type(comp).__name__}.period_ns = {comp.period_ns} must be a positive '
                    f'multiple of the base step {step_ns} ns'
                )
            for topic, typename in comp.outputs.items():
                if topic in producers and producers[topic] != typename:
                    raise ValueError(f'topic {topic} produced with two types')
                producers[topic] = typename
        # (topic -> subscribers, for inspection: `step` uses the table built from it below)
        self.subscribers: dict[str, list[Component]] = defaultdict(list)
        for comp in components:
            for topic, typename in comp.inputs.items():
                if topic in producers and producers[topic] != typename:
                    raise ValueError(
                        f'{type(comp).__name__} expects {topic} as {typename}, '
                        f'produced as {producers[topic]}'
                    )
                self.subscribers[topic].append(comp)
        self.components = list(components)
        # what step() reads, resolved once: per component its period and the slot of its
        # type's time accumulator; per topic the subscribers with their slots
        names = list(dict.fromkeys(type(comp).__name__ for comp in self.components))
        self._timer_names = names
        self._seconds = [0.0] * len(names)
        slot = {id(comp): names.index(type(comp).__name__) for comp in self.components}
        self._schedule = tuple((comp, comp.period_ns, slot[id(comp)])
                               for comp in self.components)
        self._deliver = {topic: tuple((sub, slot[id(sub)]) for sub in subs)
                         for topic, subs in self.subscribers.items()}
        self.step_ns = int(step_ns)
        self._recorder = recorder
        self.record_batch = record_batch
        self._pending: list[tuple[str, Any, int]] = []  # (topic, msg, log time) to record
        self.now_ns = 0
        self.steps_done = 0
        self.message_counts: dict[str, int] = defaultdict(int)
        self.seconds_recording = 0.0
        self.topics = dict(producers)

    @property
    def seconds_by_component(self) -> dict[str, float]:
        """Seconds (wall clock) spent in ``update`` + ``receive`` per component type name."""
        return dict(zip(self._timer_names, self._seconds, strict=True))

    @property
    def recorder(self) -> Recorder | None:
        """Return the recorder; assigning another one first hands it what is pending."""
        return self._recorder

    @recorder.setter
    def recorder(self, recorder: Recorder | None) -> None:
        self.flush_recording()
        self._recorder = recorder

    def flush_recording(self) -> None:
        """Hand the messages not yet recorded to the recorder (in production order)."""
        pending = self._pending
        if not pending:
            return
        self._pending = []
        t0 = time.perf_counter()
        write = self._recorder.write  # (messages are only queued while there is a recorder)
        write_many = getattr(self._recorder, 'write_many', None)  # (McapRecorder's batch path)
        rest = iter(pending)
        try:
            if write_many is not None:
                write_many(rest)  # (consumes `rest` as the loop below does)
            for topic, msg, log_time in rest:
                write(topic, msg, log_time)
        finally:  # a message the recorder refused is dropped; the ones after it stay queued
            left = list(rest)  # (the iterator is past the refused one)
            if left:
                self._pending[:0] = left
            self.seconds_recording += time.perf_counter() - t0

    def step(self) -> None:
        """Run one base step at the current time, then advance the clock by ``step_ns``."""
        now = self.now_ns
        # delivery: count, queue for the recorder, hand to the subscribers, timing each call
        # with one clock reading between two timed calls
        perf = time.perf_counter
        seconds = self._seconds
        counts = self.message_counts
        deliver = self._deliver
        record = self._pending.append if self._recorder is not None else None
        for comp, period, slot in self._schedule:
            if now % period:
                continue
            t0 = perf()
            produced = comp.update(now)
            t1 = perf()
            seconds[slot] += t1 - t0
            for topic, msg in produced:
                counts[topic] += 1
                if record is not None:
                    record((topic, msg, now))
                for sub, sub_slot in deliver.get(topic, ()):
                    sub.receive(topic, msg)
                    t0, t1 = t1, perf()
                    seconds[sub_slot] += t1 - t0
        if len(self._pending) >= self.record_batch:
            self.flush_recording()
        self.now_ns = now + self.step_ns
        self.steps_done += 1

    def run(
        self,
        n_steps: int,
        on_step: Callable[[Runner], None] | None = None,
        callback_every: int = 1000,
    ) -> None:
        """
        Run ``n_steps`` base steps, calling ``on_step(self)`` every ``callback_every`` steps.

        Everything produced is with the recorder when this returns (or raises).
        """
        try:
            for k in range(n_steps):
                self.step()
                if on_step is not None and (k + 1) % callback_every == 0:
                    on_step(self)
        finally:
            self.flush_recording()
