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

The controller is driven by ``/joint_states`` (sensor-data QoS): each accepted joint state
runs ``ControllerComponent.update`` at the control-grid time of its stamp (simulation time,
the plant's measurement time) and publishes ``/effort_controller/commands`` (and every
1/``reference_rate_hz`` ``/reference``). There is no timer and no ``/clock`` subscription: at
1 kHz each of those was one more Python executor callback per step, and the controller could
not keep up (issue 10). If joint states were lost (best-effort QoS), the missed grid points are
run in order, so no ``/reference`` is skipped. ``/feedforward`` goes to the component, which
applies PD + feedforward and falls back to the feedback part alone, with a warning, when no
feedforward is available for the step. Messages are sent and received as CDR bytes (rclpy's
raw publish/subscribe, decoded and encoded by ``ros_messages``), not converted field by field.
Parameters: the ``controller`` section (``CONTROLLER_SCHEMA``), declared with descriptors and
validated (exit code 1 on a bad value). rclpy is imported only in ``main``.
"""

from __future__ import annotations

import time
from typing import Any

from inverse_dynamics_learner import ros_adapters as ra
from inverse_dynamics_learner.ros_logging import forward_logging
from inverse_dynamics_learner.ros_messages import time_to_ns
from sim_node.feedforward_fallback import FeedforwardFallback
from sim_node.node_setup import build_controller_component, PeriodStats
from sim_node.scenario import controller_a_priori_model, CONTROLLER_SCHEMA

#: At most this many missed control steps are caught up at once (older ones are dropped).
MAX_CATCH_UP = 100
JOINT_STATE = 'sensor_msgs/msg/JointState'
TRAJECTORY = 'trajectory_msgs/msg/JointTrajectory'
COMMAND = 'std_msgs/msg/Float64MultiArray'


def make_node(rclpy_node: Any, qos_sensor: Any, parameter_type: Any,
              subscribe: bool = True, feedforward: Any = None) -> Any:
    """
    Build the controller node from the rclpy pieces passed in (keeps this module lazy).

    ``subscribe=False`` (the one-process ``graph``) creates no ``/joint_states``
    subscription: the caller feeds the component and calls :meth:`control_until` itself.
    ``feedforward`` (with ``subscribe=False``): a deque that received ``/feedforward``
    messages are appended to (for the caller's thread), instead of no subscription at all.
    """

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
            # Without learned feedforward (learner late, killed, not started): the a-priori
            # model, ramped (the 'pd' law ignores feedforward anyway).
            self.fallback = None if self.params['control'] == 'pd' else FeedforwardFallback(
                self.component, controller_a_priori_model(self.params))
            self.last_feedforward_s: float | None = None
            self.period_ns = self.component.period_ns
            self.last_ns: int | None = None
            self.command_period = PeriodStats()
            # wall time from publishing a /reference to receiving its /feedforward (the
            # learner's answer; in the graph the reference and the joint state of the same
            # step are published together, so it is also the joint state's age)
            self.feedforward_latency = PeriodStats()
            self._reference_sent: dict[int, float] = {}
            self.steps = 0
            self.undecodable = 0
            t = self.types
            if subscribe:
                self.create_subscription(t[JOINT_STATE], '/joint_states',
                                         self._on_joint_state, ra.deeper(qos_sensor, 20),
                                         raw=True)
            if subscribe or feedforward is not None:
                self.create_subscription(t[TRAJECTORY], '/feedforward',
                                         self._on_feedforward, 10, raw=True)
            self.pubs = {
                '/reference': self.create_publisher(t[TRAJECTORY], '/reference', 10),
                '/effort_controller/commands': self.create_publisher(
                    t[COMMAND], '/effort_controller/commands', 10),
            }
            self.get_logger().info(
                f"control '{self.params['control']}' on trajectory "
                f"'{self.params['trajectory']}' at {self.params['rate_hz']:g} Hz, "
                'driven by /joint_states')

        def _decode(self, data: bytes, typename: str) -> Any:
            return ra.decode_or_count(self, data, typename)

        def _on_joint_state(self, data: bytes) -> None:
            msg = self._decode(data, JOINT_STATE)
            if msg is None:
                return
            comp = self.component
            rejected = sum(comp.rejected.values())
            comp.receive('/joint_states', msg)
            if sum(comp.rejected.values()) != rejected:
                return  # a rejected joint state does not advance the control time
            stamp = time_to_ns(msg.header.stamp)
            self.control_until(stamp - stamp % self.period_ns)

        def _on_feedforward(self, data: bytes) -> None:
            msg = self._decode(data, TRAJECTORY)
            if msg is None:
                return
            if feedforward is not None:
                feedforward.append(msg)  # the graph's plant thread gives it to the component
            else:
                self.receive_feedforward(msg)

        def receive_feedforward(self, msg: Any) -> None:
            """Give a ``/feedforward`` message (rosbags) to the component and the fallback."""
            self.last_feedforward_s = now = time.monotonic()
            sent = self._reference_sent.pop(time_to_ns(msg.header.stamp), None)
            if sent is not None:
                self.feedforward_latency.record(now - sent)
            self.component.receive('/feedforward', msg)
            if self.fallback is not None:
                self.fallback.observe(msg)

        def control_until(self, grid: int) -> list[tuple[str, Any]]:
            """
            Run the control steps up to grid time ``grid`` (ns) and publish what they produce.

            Missed grid points since the last step are run in order (at most MAX_CATCH_UP);
            a grid time not after the last one does nothing. Returns the messages produced.
            """
            if self.last_ns is not None and grid <= self.last_ns:
                return []
            first = grid if self.last_ns is None else self.last_ns + self.period_ns
            first = max(first, grid - (MAX_CATCH_UP - 1) * self.period_ns)
            self.last_ns = grid
            produced: list[tuple[str, Any]] = []
            fallback = self.fallback
            for t_ns in range(first, grid + 1, self.period_ns):
                self.steps += 1
                if fallback is not None:
                    switches = fallback.switches_to_model
                    fallback.before_update(t_ns)
                    if fallback.switches_to_model != switches and self.last_feedforward_s:
                        self.get_logger().warning(
                            'feedforward fallback to the a-priori model '
                            f'{1e3 * (time.monotonic() - self.last_feedforward_s):.1f} ms '
                            'after the last /feedforward')
                try:
                    out = self.component.update(t_ns)
                except ValueError as err:
                    # A torque that is not finite is never sent; without commands puma_sim
                    # applies zero torque after its timeout. The node keeps running.
                    self.get_logger().error(f'no command at t = {t_ns * 1e-9:.3f} s: {err}',
                                            throttle_duration_sec=1.0)
                    continue
                if not self.publish(out):
                    break  # shutting down (Ctrl-C)
                produced.extend(out)
            return produced

        def publish(self, produced: list[tuple[str, Any]]) -> bool:
            """Publish (topic, rosbags message) pairs as CDR; False once the context is gone."""
            for topic, msg in produced:
                if topic == '/effort_controller/commands':
                    self.command_period.tick()
                elif topic == '/reference':
                    sent = self._reference_sent
                    if len(sent) > 100:  # unanswered ones (no learner)
                        sent.pop(min(sent))
                    sent[time_to_ns(msg.header.stamp)] = time.monotonic()
                if not ra.publish_while_ok(self, self.pubs[topic], ra.serialized(msg)):
                    return False
            return True

        def destroy_node(self) -> None:
            log = self.get_logger()
            log.info(self.command_period.summary('command period'))
            log.info(self.feedforward_latency.summary('feedforward latency (reference to '
                                                      'feedforward, wall)'))
            if self.fallback is not None:
                log.info(f'feedforward fallback: {self.fallback.model_steps} of {self.steps} '
                         f'control steps on the a-priori model, '
                         f'{self.fallback.switches_to_model} switches to it')
            super().destroy_node()

    return ControllerNode()


def main(args: list[str] | None = None) -> int:
    """Run the ``controller`` node until shutdown; return 1 on invalid parameters."""
    import rclpy.node
    import rclpy.parameter
    import rclpy.qos

    return ra.run_node('controller', lambda: make_node(
        rclpy.node.Node, rclpy.qos.qos_profile_sensor_data, rclpy.parameter.Parameter.Type),
        args)
