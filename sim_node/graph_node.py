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
The ``graph`` executable: ``puma_sim``, ``controller`` and ``learner`` in one process.

The three nodes keep their names, parameters (the same params file sections), topics,
services and parameters, so ``ros2 node list``, ``ros2 bag record`` and any subscriber see the
same graph as with three processes; what changes is how the components talk. On the plant's
deadline thread, each 1 ms step runs the plant, hands its ``/joint_states`` directly to the
controller component, runs the controller for the same time and hands its command directly
back to the plant, in the runner's order (plant → controller → learner); every message is also
published (as CDR bytes). The learner runs on a thread of its own: every 1/``update_rate_hz``
of simulation time the plant thread gives it the joint states and ``/reference`` of the past
tick in one batch, and its ``/feedforward`` goes straight back to the controller (used from
the next control step on, as in the runner). The executor thread serves only the services and
parameters. No 1 kHz message passes through a Python executor callback: those callbacks were
what kept the three-process graph far below its nominal rates (issue 10).

Inputs from other processes are not subscribed: in this mode the components take their
messages only from each other (a rogue publisher on ``/joint_states`` does not reach them). Use
the three executables (``single_process:=false`` in the launch file) to put a component of
your own in the loop. rclpy is imported only in ``main``.
"""

from __future__ import annotations

from collections import deque
import sys
import threading
from typing import Any

from inverse_dynamics_learner import learner_node
from inverse_dynamics_learner import ros_adapters as ra
from sim_node import controller_node, puma_sim_node

JOINT_STATES = '/joint_states'
COMMANDS = '/effort_controller/commands'
REFERENCE = '/reference'
FEEDFORWARD = '/feedforward'
#: command-line flag: run puma_sim and controller only (the learner as its own process)
NO_LEARNER = '--no-learner'
#: GIL switch interval (s) of the graph process: the plant thread waits at most about this
#: long for the learner thread to hand over the interpreter (CPython's default is 5 ms).
SWITCH_INTERVAL_S = 2e-4


class LearnerThread:
    """
    Run the learner node's ticks on a thread of their own, fed by the plant thread.

    ``submit(now_ns, messages)`` (plant thread) queues a tick; the thread runs the newest
    queued tick (a tick that could not start before the next one was due is merged into it:
    its messages are kept, its time is dropped) and passes each ``/feedforward`` to
    ``deliver``.
    """

    def __init__(self, node: Any, deliver: Any) -> None:
        """Wrap the learner ``node`` (with ``tick(now_ns, messages)``); start the thread."""
        self.node = node
        self.deliver = deliver
        self.ticks_merged = 0
        self.done = 0  # ticks finished (their feedforward handed to ``deliver``)
        self._cond = threading.Condition()
        self._messages: list[tuple[str, Any]] = []
        self._due: int | None = None
        self._stop = False
        self.thread = threading.Thread(target=self._run, name='learner_tick', daemon=True)
        self.thread.start()

    def submit(self, now_ns: int, messages: list[tuple[str, Any]]) -> None:
        """Queue a tick at ``now_ns`` (ns) with the messages received since the last one."""
        with self._cond:
            if self._due is not None:
                self.ticks_merged += 1
            self._messages.extend(messages)
            self._due = now_ns
            self._cond.notify()

    def _run(self) -> None:
        while True:
            with self._cond:
                while self._due is None and not self._stop:
                    self._cond.wait()
                if self._stop:
                    return
                now, messages = self._due, self._messages
                self._due, self._messages = None, []
            for topic, msg in self.node.tick(now, messages):
                if topic == FEEDFORWARD:
                    self.deliver(msg)
            self.done += 1

    def stop(self) -> None:
        """End the thread (after the tick it may be running)."""
        with self._cond:
            self._stop = True
            self._cond.notify()
        self.thread.join(timeout=5.0)


def build_graph(rclpy_node: Any, qos_sensor: Any, srv: Any, set_result: Any,
                parameter_type: Any, with_learner: bool = True) -> list[Any]:
    """
    Return the nodes wired in one process: [puma_sim, learner, controller].

    ``with_learner=False``: [puma_sim, controller] only; the controller then subscribes to
    ``/feedforward`` of a ``learner`` process.
    """
    feedforward: deque[Any] = deque()  # learner thread / executor thread -> plant thread
    controller = controller_node.make_node(rclpy_node, qos_sensor, parameter_type,
                                           subscribe=False,
                                           feedforward=None if with_learner else feedforward)
    ctrl = controller.component
    batch: list[tuple[str, Any]] = []  # plant thread: messages for the next learner tick
    if with_learner:
        learner = learner_node.make_node(rclpy_node, qos_sensor, srv, set_result,
                                         parameter_type, subscribe=False)
        ticker = learner.ticker = LearnerThread(learner, feedforward.append)
        learner_period = learner.period_ns

    def on_step(sim: Any, now_ns: int, produced: list[tuple[str, Any]]) -> None:
        # On the plant thread, right after the plant's step at now_ns (its messages are out);
        # sim is the puma_sim node (this may run before make_node below has returned).
        while feedforward:
            controller.receive_feedforward(feedforward.popleft())
        for topic, msg in produced:
            if topic == JOINT_STATES:
                ctrl.receive(JOINT_STATES, msg)
                batch.append((JOINT_STATES, msg))
        for topic, msg in controller.control_until(now_ns):
            if topic == COMMANDS:
                sim.plant.receive(COMMANDS, msg)
            elif topic == REFERENCE:
                batch.append((REFERENCE, msg))
        if with_learner and now_ns % learner_period == 0:
            ticker.submit(now_ns, batch.copy())
            batch.clear()

    sim = puma_sim_node.make_node(rclpy_node, qos_sensor, parameter_type, on_step=on_step)
    destroy = sim.destroy_node

    if not with_learner:
        return [sim, controller]

    def destroy_sim() -> None:  # stop the plant thread first, then the learner's
        destroy()
        ticker.stop()
        if ticker.ticks_merged:
            learner.get_logger().info(f'{ticker.ticks_merged} learner ticks merged (late)')

    sim.destroy_node = destroy_sim
    return [sim, learner, controller]


def main(args: list[str] | None = None) -> int:
    """Run the one-process graph until shutdown; return 1 on invalid parameters."""
    import rcl_interfaces.msg
    import rclpy.node
    import rclpy.parameter
    import rclpy.qos
    import std_srvs.srv

    argv = list(sys.argv if args is None else args)
    with_learner = NO_LEARNER not in argv
    argv = [a for a in argv if a != NO_LEARNER]
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    return ra.run_node('graph', lambda: build_graph(
        rclpy.node.Node, rclpy.qos.qos_profile_sensor_data, std_srvs.srv,
        rcl_interfaces.msg.SetParametersResult, rclpy.parameter.Parameter.Type,
        with_learner=with_learner), argv, startup_errors=(ValueError, FileNotFoundError))
