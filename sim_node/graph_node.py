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
same graph as with three processes; what changes is how the components talk. Everything runs
on the plant's deadline thread, in the in-process runner's order: each 1 ms step runs the
plant, hands its ``/joint_states`` directly to the controller and the learner components, runs
the controller for the same time and hands its command back to the plant and its
``/reference`` to the learner; every 1/``update_rate_hz`` of simulation time the same step then
runs the learner's tick, whose ``/feedforward`` goes straight to the controller (used from the
next control step on, as in the runner). Every message is also published (CDR bytes); the
learner's, one step later, so that the tick's step carries no publishes of its own. The
executor thread serves only the services and parameters.

No second Python thread computes: a learner on a thread of its own (the design before) took
the interpreter lock from the plant thread at every point where the plant released it (numba
kernels, sleeps, publishes), so a ~0.4 ms step became ~1 ms, the learner tick twice as long,
and a third of the feedforward came late (docs/ros.md, "GIL"). No 1 kHz message passes through
a Python executor callback either: those callbacks were what kept the three-process graph far
below its nominal rates (issue 10).

Inputs from other processes are not subscribed: in this mode the components take their
messages only from each other (a rogue publisher on ``/joint_states`` does not reach them). Use
the three executables (``single_process:=false`` in the launch file) to put a component of
your own in the loop, or ``graph --no-learner`` for plant and controller in one process with
``/feedforward`` from a separate ``learner``. rclpy is imported only in ``main``.
"""

from __future__ import annotations

from collections import deque
import logging
import sys
from typing import Any

from inverse_dynamics_learner import learner_node
from inverse_dynamics_learner import ros_adapters as ra
from inverse_dynamics_learner.ros_logging import RosLogHandler
from sim_node import controller_node, puma_sim_node

JOINT_STATES = '/joint_states'
COMMANDS = '/effort_controller/commands'
REFERENCE = '/reference'
FEEDFORWARD = '/feedforward'
#: command-line flag: run puma_sim and controller only (the learner as its own process)
NO_LEARNER = '--no-learner'
#: GIL switch interval (s) of the graph process: the plant thread waits at most about this
#: long for the executor thread (services, parameters) to hand over the interpreter (CPython's
#: default is 5 ms).
SWITCH_INTERVAL_S = 2e-4
#: Python loggers of the components, forwarded to ROS (by every node: once in the graph)
COMPONENT_LOGGERS = ('inverse_dynamics_learner', 'sim_node')


def forward_component_logging_once(ros_logger: Any = None) -> None:
    """
    Keep one :class:`RosLogHandler` on each component logger (each node added its own).

    Three nodes in one process would otherwise print every component warning three times. The
    handler kept forwards to ``ros_logger`` if given (the ``graph`` logger), else it is the
    first one added. The record's text names the Python logger it came from.
    """
    for name in COMPONENT_LOGGERS:
        logger = logging.getLogger(name)
        ros = [h for h in logger.handlers if isinstance(h, RosLogHandler)]
        for extra in ros[1:]:
            logger.removeHandler(extra)
        if ros and ros_logger is not None:
            ros[0].ros_logger = ros_logger


def build_graph(rclpy_node: Any, qos_sensor: Any, srv: Any, set_result: Any,
                parameter_type: Any, with_learner: bool = True,
                ros_logger: Any = None) -> list[Any]:
    """
    Return the nodes wired in one process: [puma_sim, learner, controller].

    ``with_learner=False``: [puma_sim, controller] only; the controller then subscribes to
    ``/feedforward`` of a ``learner`` process. ``ros_logger``: where the components' Python
    warnings go (:func:`forward_component_logging_once`).
    """
    feedforward: deque[Any] = deque()  # without the learner: executor thread -> plant thread
    controller = controller_node.make_node(rclpy_node, qos_sensor, parameter_type,
                                           subscribe=False,
                                           feedforward=None if with_learner else feedforward)
    ctrl = controller.component
    learner: Any = None
    if with_learner:
        learner = learner_node.make_node(rclpy_node, qos_sensor, srv, set_result,
                                         parameter_type, subscribe=False)
        learner_period = learner.period_ns
    outbox: list[tuple[str, Any]] = []  # the learner's last tick, published in the next step

    def on_step(sim: Any, now_ns: int, produced: list[tuple[str, Any]]) -> None:
        # On the plant thread, right after the plant's step at now_ns (its messages are out);
        # sim is the puma_sim node (this may run before make_node below has returned).
        while feedforward:
            controller.receive_feedforward(feedforward.popleft())
        if outbox:
            if not learner.publish(outbox):
                sim.stop.set()  # the context is gone (Ctrl-C)
            outbox.clear()
        for topic, msg in produced:
            if topic == JOINT_STATES:
                ctrl.receive(JOINT_STATES, msg)
                if learner is not None:
                    learner.receive(JOINT_STATES, msg)
        for topic, msg in controller.control_until(now_ns):
            if topic == COMMANDS:
                sim.plant.receive(COMMANDS, msg)
            elif topic == REFERENCE and learner is not None:
                learner.receive(REFERENCE, msg)
        if learner is not None and now_ns % learner_period == 0:
            for topic, msg in learner.update(now_ns):
                if topic == FEEDFORWARD:
                    controller.receive_feedforward(msg)
                outbox.append((topic, msg))

    sim = puma_sim_node.make_node(rclpy_node, qos_sensor, parameter_type, on_step=on_step)
    forward_component_logging_once(ros_logger)
    return [sim, controller] if learner is None else [sim, learner, controller]


def main(args: list[str] | None = None) -> int:
    """Run the one-process graph until shutdown; return 1 on invalid parameters."""
    import rcl_interfaces.msg
    import rclpy.logging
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
        with_learner=with_learner, ros_logger=rclpy.logging.get_logger('graph')), argv,
        startup_errors=(ValueError, FileNotFoundError))
