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
The ``puma_sim`` ROS 2 node: a thin rclpy shell around :class:`PlantComponent`.

A dedicated thread steps the plant every 1/``rate_hz`` (1 kHz) in a
:class:`~sim_node.node_setup.DeadlineLoop` (absolute deadlines on the monotonic clock, overruns
counted and logged; not an executor timer) and publishes ``/joint_states`` and ``/clock``
(sensor-data QoS; the node is the simulation's time source). The loop starts only when a
controller publishes commands (and a learner ``/feedforward``, or after ``LEARNER_WAIT_S``):
until then the arm is held at its initial state and no ``/clock`` runs, so it does not fall
under gravity while the other nodes start. The executor thread delivers
``/effort_controller/commands`` to the component, which applies the newest command and zero
torque, with a warning, when commands stop for longer than ``command_timeout``. The plant is the
runner's (`scenario.build_plant`): the realistic world by default, with its I/O latency.
Messages go out and come in as CDR bytes (rclpy's raw publish/subscribe), and the plant thread
runs at nice ``loop_nice`` (−10) so that it does not wait behind other processes for a CPU.
Parameters: the ``puma_sim`` section (``PUMA_SIM_SCHEMA``), declared with descriptors and
validated (exit code 1 on a bad value). rclpy is imported only in ``main``.
"""

from __future__ import annotations

from collections.abc import Callable
import os
import threading
import time
from typing import Any

from inverse_dynamics_learner import ros_adapters as ra
from inverse_dynamics_learner.ros_logging import forward_logging
from sim_node import node_setup
from sim_node.scenario import PUMA_SIM_SCHEMA

COMMANDS = '/effort_controller/commands'
FEEDFORWARD = '/feedforward'
#: After the controller is up, wait at most this long (s, wall time) for the learner.
LEARNER_WAIT_S = 15.0


def make_node(rclpy_node: Any, qos_sensor: Any, parameter_type: Any,
              on_step: Callable[[Any, int, list[tuple[str, Any]]], None] | None = None) -> Any:
    """
    Build the simulator node from the rclpy pieces passed in (keeps this module lazy).

    ``on_step(node, now_ns, produced)``, if given (the one-process ``graph``), is called on the
    plant thread after each step with this node, the step's time and messages (it may run before
    ``make_node`` returns); the node then subscribes to no commands (the caller gives them to
    ``node.plant.receive``).
    """

    class PumaSimNode(rclpy_node):
        """Step the plant in its own deadline loop; take commands from the executor."""

        def __init__(self) -> None:
            super().__init__('puma_sim')
            forward_logging(self.get_logger())
            self.types = ra.import_message_types(ra.ADAPTER_TYPES)
            ra.declare_parameters(self, PUMA_SIM_SCHEMA, self.types,
                                  parameter_type=parameter_type)
            self.params = ra.read_parameters(self, PUMA_SIM_SCHEMA)
            self.plant = node_setup.build_plant_component(self.params)
            self.lock = threading.Lock()
            self.sim_ns = 0
            t = self.types
            self.pubs = {
                '/joint_states': self.create_publisher(
                    t['sensor_msgs/msg/JointState'], '/joint_states', qos_sensor),
                '/clock': self.create_publisher(t['rosgraph_msgs/msg/Clock'], '/clock',
                                                qos_sensor),
            }
            # raw: the CDR bytes, decoded by rosbags (no rclpy message conversion)
            if on_step is None:
                self.create_subscription(t['std_msgs/msg/Float64MultiArray'],
                                         '/effort_controller/commands', self._on_command, 10,
                                         raw=True)
            self.loop = node_setup.DeadlineLoop(self.plant.period_ns * 1e-9, self._step)
            self.stop = threading.Event()
            self.started = threading.Event()
            self.thread = threading.Thread(target=self._run, name='puma_sim_loop', daemon=True)
            self.thread.start()
            self.get_logger().info(f"simulating the Puma 560 at {self.params['rate_hz']:g} Hz")

        def _run(self) -> None:
            self._set_nice(self.params['loop_nice'])
            if self._wait_for_peers():  # in the graph, its own nodes count too
                self.started.set()
                self.loop.run(self.stop.is_set)

        def _set_nice(self, nice: int) -> None:
            # The 1 kHz loop must not wait behind other processes for a CPU: a negative nice
            # value of this thread alone (Linux: setpriority on the thread id) gives it that.
            try:
                tid = threading.get_native_id()
                if os.getpriority(os.PRIO_PROCESS, tid) != nice:
                    os.setpriority(os.PRIO_PROCESS, tid, nice)
            except (OSError, AttributeError) as err:
                self.get_logger().warning(f'plant thread keeps its priority (loop_nice={nice} '
                                          f'refused: {err})')

        def _wait_for_peers(self) -> bool:
            # Hold the arm (no integration, no /clock) until a controller publishes commands,
            # then up to LEARNER_WAIT_S for the learner's /feedforward: otherwise the arm falls
            # under gravity while the other nodes import and build their models, and the
            # controller starts saturated. Returns False if stopped meanwhile.
            count = getattr(self, 'count_publishers', None)
            if count is None:  # a node without the graph API: start at once
                return True
            logger = self.get_logger()
            if count(COMMANDS) == 0:
                logger.info(f'holding the arm until a controller publishes on {COMMANDS}')
            while count(COMMANDS) == 0:
                if self.stop.wait(0.02):
                    return False
            deadline = time.monotonic() + LEARNER_WAIT_S
            if count(FEEDFORWARD) == 0:
                logger.info(f'controller up; waiting up to {LEARNER_WAIT_S:g} s for a '
                            f'learner on {FEEDFORWARD}')
            while count(FEEDFORWARD) == 0 and time.monotonic() < deadline:
                if self.stop.wait(0.02):
                    return False
            logger.info('starting the plant' + (
                '' if count(FEEDFORWARD) else ' without a learner'))
            return not self.stop.is_set()

        def _on_command(self, data: bytes) -> None:
            try:
                cmd = ra.from_serialized(data, 'std_msgs/msg/Float64MultiArray')
            except ValueError as err:
                self.get_logger().warning(f'undecodable command: {err}',
                                          throttle_duration_sec=5.0)
                return
            with self.lock:
                self.plant.receive('/effort_controller/commands', cmd)

        def _step(self) -> None:
            with self.lock:
                now = self.sim_ns
                out = self.plant.update(now)
                self.sim_ns += self.plant.period_ns
            for topic, msg in out:
                if not ra.publish_while_ok(self, self.pubs[topic], ra.serialized(msg)):
                    self.stop.set()  # the context is gone (Ctrl-C): end the loop quietly
                    return
            if on_step is not None:
                on_step(self, now, out)

        def destroy_node(self) -> None:
            self.stop.set()
            self.thread.join(timeout=1.0)
            self.get_logger().info(self.loop.summary())
            super().destroy_node()

    return PumaSimNode()


def main(args: list[str] | None = None) -> int:
    """Run the ``puma_sim`` node until shutdown; return 1 on invalid parameters."""
    import rclpy.node
    import rclpy.parameter
    import rclpy.qos

    return ra.run_node('puma_sim', lambda: make_node(
        rclpy.node.Node, rclpy.qos.qos_profile_sensor_data, rclpy.parameter.Parameter.Type),
        args)
