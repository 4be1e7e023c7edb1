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
The ``controller`` ROS 2 node: a thin rclpy shell around :class:`ControllerComponent`.

A timer at ``rate_hz`` (1 kHz, node clock: simulation time with ``use_sim_time``) calls
``ControllerComponent.update`` on the control grid and publishes ``/reference`` (every
1/``reference_rate_hz``) and ``/effort_controller/commands``; ``/joint_states`` (sensor-data
QoS) and ``/feedforward`` go to the component, which applies PD + feedforward and falls back to
the feedback part alone, with a warning, when no feedforward is available for the step. If the
timer misses grid points (a late executor), the missed points are run in order, so no
``/reference`` is skipped. Parameters: the ``controller`` section (``CONTROLLER_SCHEMA``),
declared with descriptors and validated (exit code 1 on a bad value). rclpy is imported only in
``main``.
"""

from __future__ import annotations

from typing import Any

from inverse_dynamics_learner import ros_adapters as ra
from inverse_dynamics_learner.ros_logging import forward_logging
from sim_node.node_setup import build_controller_component
from sim_node.scenario import CONTROLLER_SCHEMA

#: At most this many missed control steps are caught up at once (older ones are dropped).
MAX_CATCH_UP = 100


def make_node(rclpy_node: Any, qos_sensor: Any, parameter_type: Any) -> Any:
    """Build the controller node from the rclpy pieces passed in (keeps this module lazy)."""

    class ControllerNode(rclpy_node):
        """Move messages between ROS and the controller component on the control grid."""

        def __init__(self) -> None:
            super().__init__('controller')
            forward_logging(self.get_logger())
            self.types = ra.import_message_types(ra.ADAPTER_TYPES)
            ra.declare_parameters(self, CONTROLLER_SCHEMA, self.types,
                                  parameter_type=parameter_type)
            self.params = ra.read_parameters(self, CONTROLLER_SCHEMA)
            self.component = build_controller_component(self.params)
            self.period_ns = self.component.period_ns
            self.last_ns: int | None = None
            t = self.types
            self.create_subscription(t['sensor_msgs/msg/JointState'], '/joint_states',
                                     self._on_joint_state, qos_sensor)
            self.create_subscription(t['trajectory_msgs/msg/JointTrajectory'], '/feedforward',
                                     self._on_feedforward, 10)
            self.pubs = {
                '/reference': self.create_publisher(
                    t['trajectory_msgs/msg/JointTrajectory'], '/reference', 10),
                '/effort_controller/commands': self.create_publisher(
                    t['std_msgs/msg/Float64MultiArray'], '/effort_controller/commands', 10),
            }
            self.create_timer(1.0 / self.params['rate_hz'], self._on_tick)
            self.get_logger().info(
                f"control '{self.params['control']}' on trajectory "
                f"'{self.params['trajectory']}' at {self.params['rate_hz']:g} Hz")

        def _on_joint_state(self, msg: Any) -> None:
            self.component.receive('/joint_states',
                                   ra.to_rosbags(msg, 'sensor_msgs/msg/JointState'))

        def _on_feedforward(self, msg: Any) -> None:
            self.component.receive('/feedforward',
                                   ra.to_rosbags(msg, 'trajectory_msgs/msg/JointTrajectory'))

        def _on_tick(self) -> None:
            now = self.get_clock().now().nanoseconds
            grid = now - now % self.period_ns
            first = grid if self.last_ns is None else self.last_ns + self.period_ns
            first = max(first, grid - (MAX_CATCH_UP - 1) * self.period_ns)
            for t_ns in range(first, grid + 1, self.period_ns):
                try:
                    produced = self.component.update(t_ns)
                except ValueError as err:
                    # A torque that is not finite is never sent; without commands puma_sim
                    # applies zero torque after its timeout. The node keeps running.
                    self.get_logger().error(f'no command at t = {t_ns * 1e-9:.3f} s: {err}',
                                            throttle_duration_sec=1.0)
                    continue
                for topic, msg in produced:
                    if not ra.publish_while_ok(self, self.pubs[topic],
                                               ra.to_rclpy(msg, self.types)):
                        return  # shutting down (Ctrl-C)
            if first <= grid:
                self.last_ns = grid

    return ControllerNode()


def main(args: list[str] | None = None) -> int:
    """Run the ``controller`` node until shutdown; return 1 on invalid parameters."""
    import rclpy.node
    import rclpy.parameter
    import rclpy.qos

    return ra.run_node('controller', lambda: make_node(
        rclpy.node.Node, rclpy.qos.qos_profile_sensor_data, rclpy.parameter.Parameter.Type),
        args)
