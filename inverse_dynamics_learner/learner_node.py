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
The ``learner`` ROS 2 node: a thin rclpy shell around :class:`LearnerComponent`.

Subscribes ``/joint_states`` (sensor-data QoS) and ``/reference`` as CDR bytes (rclpy's raw
subscriptions): a 1 kHz joint state costs one append to a queue, and the queue is decoded and
given to the component in one go at the next tick. The ticks follow the joint-state stamps
(simulation time): when a stamp reaches the next multiple of 1/``update_rate_hz``, the node
calls ``LearnerComponent.update`` at that time and publishes ``/feedforward`` and
``/learner/diagnostics`` (as CDR bytes). No timer and no ``/clock`` subscription are needed
(each was one more 1 kHz Python callback, issue 10). Services: ``~/reset`` and
``~/save_model`` (std_srvs/Trigger; writes ``save_path``), ``~/set_learning``
(std_srvs/SetBool; sets the ``learning_enabled`` parameter, so both always agree).
Parameters: the ``learner`` section of the params file (``LEARNER_SCHEMA``, declared with
descriptors, validated; a bad value ends the node with exit code 1); the prior is built from
``urdf_path`` (default: the package's Puma 560 URDF), ``model_path`` starts from a saved model.
All learning happens in the component; rclpy is imported only inside ``main``.
"""

from __future__ import annotations

from collections import deque
from pathlib import Path
import struct
import threading
from typing import Any

from inverse_dynamics_learner import learner_setup
from inverse_dynamics_learner import ros_adapters as ra
from inverse_dynamics_learner.learner_config import LEARNER_SCHEMA
from inverse_dynamics_learner.ros_logging import forward_logging

PACKAGE = 'inverse_dynamics_learner'
WRITABLE = ('learning_enabled', 'save_path')
JOINT_STATE = 'sensor_msgs/msg/JointState'
TRAJECTORY = 'trajectory_msgs/msg/JointTrajectory'
#: header.stamp of a CDR JointState: int32 sec, uint32 nanosec after the 4-byte encapsulation
_STAMP = struct.Struct('<iI')
#: at most this many joint states wait for the next tick (older ones are dropped)
MAX_QUEUE = 2000


def peek_stamp_ns(data: bytes) -> int | None:
    """Return header.stamp (ns) of a little-endian CDR message with a header, None if odd."""
    if len(data) < 12 or data[1] != 1:  # CDR_LE encapsulation
        return None
    sec, nanosec = _STAMP.unpack_from(data, 4)
    if sec < 0 or nanosec >= 1_000_000_000:
        return None
    return sec * 1_000_000_000 + nanosec


def default_urdf() -> Path:
    """Return the installed ``share/<pkg>/config/puma560_apriori.urdf``, else the source one."""
    try:
        from ament_index_python.packages import get_package_share_directory

        path = Path(get_package_share_directory(PACKAGE)) / 'config' / 'puma560_apriori.urdf'
        if path.is_file():
            return path
    except Exception:  # not installed with colcon / ament_index absent
        pass
    return learner_setup.SOURCE_APRIORI_URDF


def make_node(rclpy_node: Any, qos_sensor: Any, srv: Any, set_result: Any,
              parameter_type: Any, subscribe: bool = True) -> Any:
    """
    Build the learner node; the rclpy pieces are passed in so that this module stays lazy.

    ``subscribe=False`` (the one-process ``graph``) creates no subscriptions: the caller gives
    the messages to :meth:`tick` itself (services and parameters work the same).
    """

    class LearnerNode(rclpy_node):
        """Move messages between ROS and the learner component; serve reset/save/learning."""

        def __init__(self) -> None:
            super().__init__('learner')
            forward_logging(self.get_logger())
            self.types = ra.import_message_types(ra.ADAPTER_TYPES)
            ra.declare_parameters(self, LEARNER_SCHEMA, self.types, writable=WRITABLE,
                                  parameter_type=parameter_type)
            self.params = ra.read_parameters(self, LEARNER_SCHEMA)
            prior = learner_setup.urdf_prior(self.params, default_urdf())
            self.component = learner_setup.build_learner_component(self.params, prior)
            # the executor thread (services, parameters) and the graph's learner thread
            self.lock = threading.Lock()
            self.queue: deque[bytes] = deque(maxlen=MAX_QUEUE)
            self.period_ns = self.component.period_ns
            self.next_tick_ns: int | None = None
            self.undecodable = 0
            t = self.types
            if subscribe:
                self.create_subscription(t[JOINT_STATE], '/joint_states',
                                         self._on_joint_state, ra.deeper(qos_sensor, 100),
                                         raw=True)
                self.create_subscription(t[TRAJECTORY], '/reference', self._on_reference, 10,
                                         raw=True)
            self.pubs = {
                '/feedforward': self.create_publisher(
                    t['trajectory_msgs/msg/JointTrajectory'], '/feedforward', 10),
                '/learner/diagnostics': self.create_publisher(
                    t['diagnostic_msgs/msg/DiagnosticArray'], '/learner/diagnostics', 10),
            }
            self.create_service(srv.Trigger, '~/reset', self._reset)
            self.create_service(srv.Trigger, '~/save_model', self._save_model)
            self.create_service(srv.SetBool, '~/set_learning', self._set_learning)
            self.add_on_set_parameters_callback(self._on_set_parameters)
            self.get_logger().info(
                f"learner '{self.params['learner']}' with prior '{self.params['prior']}' "
                f"at {self.params['update_rate_hz']:g} Hz"
                + (f", from {self.params['model_path']}" if self.params['model_path'] else ''))

        def _decode(self, data: bytes, typename: str) -> Any:
            return ra.decode_or_count(self, data, typename)

        def _on_joint_state(self, data: bytes) -> None:
            # Queue the bytes; decode them at the tick. A stamp that reaches the next tick
            # time runs the tick (the stamps are the plant's simulation time).
            self.queue.append(data)
            stamp = peek_stamp_ns(data)
            if stamp is None:
                return  # decoded (and rejected with its reason) at the next tick
            if self.next_tick_ns is None:
                self.next_tick_ns = stamp - stamp % self.period_ns + self.period_ns
            elif stamp >= self.next_tick_ns:
                now = stamp - stamp % self.period_ns
                self.next_tick_ns = now + self.period_ns
                self.tick(now, self._drain())

        def _drain(self) -> list[tuple[str, Any]]:
            queue, msgs = self.queue, []
            while queue:
                msg = self._decode(queue.popleft(), JOINT_STATE)
                if msg is not None:
                    msgs.append(('/joint_states', msg))
            return msgs

        def _on_reference(self, data: bytes) -> None:
            msg = self._decode(data, TRAJECTORY)
            if msg is not None:
                with self.lock:
                    self.component.receive('/reference', msg)

        def tick(self, now_ns: int, messages: list[tuple[str, Any]]) -> list[tuple[str, Any]]:
            """
            Give ``messages`` (topic, rosbags message) to the component, run its update.

            Publishes /feedforward and /learner/diagnostics (CDR) and returns them.
            """
            with self.lock:
                receive = self.component.receive
                for topic, msg in messages:
                    receive(topic, msg)
                produced = self.component.update(now_ns)
            self.publish(produced)
            return produced

        def receive(self, topic: str, msg: Any) -> None:
            """Give one message (rosbags) to the component (the one-process ``graph``)."""
            with self.lock:
                self.component.receive(topic, msg)

        def update(self, now_ns: int) -> list[tuple[str, Any]]:
            """Run the component's tick at ``now_ns`` (ns); return its messages, unpublished."""
            with self.lock:
                return self.component.update(now_ns)

        def publish(self, produced: list[tuple[str, Any]]) -> bool:
            """Publish (topic, rosbags message) pairs as CDR; False once the context is gone."""
            for topic, msg in produced:
                if not ra.publish_while_ok(self, self.pubs[topic], ra.serialized(msg)):
                    return False  # shutting down (Ctrl-C)
            return True

        def _reset(self, request: Any, response: Any) -> Any:
            with self.lock:
                self.component.reset()
            response.success, response.message = True, 'learned model cleared'
            return response

        def _save_model(self, request: Any, response: Any) -> Any:
            from inverse_dynamics_learner.model_io import model_snapshot, write_model

            try:
                with self.lock:  # copies only: the plant thread of `graph` waits for this lock
                    arrays = model_snapshot(self.component.learner)
                path = write_model(arrays, self.params['save_path'])  # the disk, unlocked
                response.success, response.message = True, str(Path(path).resolve())
            except (OSError, ValueError) as err:
                response.success, response.message = False, f'not saved: {err}'
            return response

        def _set_learning(self, request: Any, response: Any) -> Any:
            # Through the parameter, so that `ros2 param get` shows the state; the on-set
            # callback switches the component.
            flag = bool(request.data)
            parameter = type(self.get_parameter('learning_enabled'))
            (result,) = self.set_parameters([parameter('learning_enabled', value=flag)])
            response.success = bool(result.successful)
            response.message = ('learning ' + ('on' if flag else 'off')) if result.successful \
                else f'not changed: {result.reason}'
            return response

        def _on_set_parameters(self, parameters: list[Any]) -> Any:
            # Validate the whole (possibly atomic) change before applying any of it.
            changes = {}
            for p in parameters:
                if p.name not in WRITABLE:
                    continue  # read-only ones are refused by rclpy itself
                value, err = LEARNER_SCHEMA[p.name].coerce(p.value, f'learner.{p.name}')
                if err is None and p.name == 'save_path' and not value.strip():
                    err = "learner.save_path: expected the model's file name (.npz), got ''"
                if err:
                    return set_result(successful=False, reason=err)
                changes[p.name] = value
            self.params.update(changes)
            if 'learning_enabled' in changes:
                with self.lock:
                    self.component.set_learning(changes['learning_enabled'])
            return set_result(successful=True)

    return LearnerNode()


def main(args: list[str] | None = None) -> int:
    """Run the ``learner`` node until shutdown; return 1 on invalid parameters."""
    import rcl_interfaces.msg
    import rclpy.node
    import rclpy.parameter
    import rclpy.qos
    import std_srvs.srv

    return ra.run_node('learner', lambda: make_node(
        rclpy.node.Node, rclpy.qos.qos_profile_sensor_data, std_srvs.srv,
        rcl_interfaces.msg.SetParametersResult, rclpy.parameter.Parameter.Type),
        args, startup_errors=(ValueError, FileNotFoundError))
