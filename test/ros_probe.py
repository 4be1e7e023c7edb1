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
A probe for the real-ROS tier: subscribe to the graph for a while and print what it saw as JSON.

Run as a separate process in a ROS 2 environment (``python test/ros_probe.py --seconds 5``).
It waits up to ``--wait`` seconds for the first ``/feedforward`` (all three nodes up), then
counts ``/joint_states``, ``/effort_controller/commands``, ``/feedforward`` and ``/clock`` for
``--seconds`` of wall time. The JSON holds per topic: the message count and rate (Hz, from the
arrival times), whether every numeric value was finite, the vector lengths seen and the joint
names; the largest command and the largest change between two consecutive commands (N·m);
the last ``/learner/diagnostics`` key/values; the graph's topics with their types and
the node names. With ``--rogue`` it also publishes bad messages (NaN, wrong length, wrong joint
names, stamps going back) on each node input topic while it listens.
"""

import argparse
import json
import math
import sys
import time

ROGUE_FRAME = 'rogue'
ROGUE_OFFSET = 7


def _finite(values) -> bool:
    return all(math.isfinite(v) for v in values)


def _quantile(values, q: float) -> float:
    if not values:
        return 0.0
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def main(argv=None) -> int:
    """Listen (and optionally publish rogue messages); print one JSON object; return 0."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--seconds', type=float, default=5.0)
    parser.add_argument('--wait', type=float, default=60.0)
    parser.add_argument('--rogue', action='store_true')
    parser.add_argument('--kill', type=int, default=0,
                        help='SIGKILL this process group --kill-at seconds into the window')
    parser.add_argument('--kill-at', type=float, default=1.0)
    args = parser.parse_args(argv)

    from diagnostic_msgs.msg import DiagnosticArray
    import rclpy
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
    from rclpy.node import Node
    from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
    from rclpy.serialization import deserialize_message
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    rclpy.init()
    node = Node('ros_probe')
    stats = {}
    counting = {'on': False}
    diagnostics = {}

    arrival = {'ns': 0}

    def record(topic, lengths, names, finite):
        if not counting['on']:
            return
        s = stats.setdefault(topic, {'count': 0, 'times': [], 'finite': True, 'lengths': set(),
                                     'names': None})
        s['count'] += 1
        s['times'].append(arrival['ns'] * 1e-9)
        s['finite'] = s['finite'] and finite
        s['lengths'].update(lengths)
        if names is not None:
            s['names'] = list(names)

    first_ff = {'seen': False}

    rogue_seen = {'count': 0}

    def is_rogue(m) -> bool:
        # The rogue messages are marked where the nodes do not look (frame_id; a command's
        # layout, which ros2_control and the plant ignore), so the listener can tell them apart.
        marked = (m.layout.data_offset == ROGUE_OFFSET if hasattr(m, 'layout')
                  else m.header.frame_id == ROGUE_FRAME)
        rogue_seen['count'] += marked
        return marked

    def on_js(m):
        if is_rogue(m):
            return
        record('/joint_states', [len(m.position), len(m.velocity), len(m.effort)], m.name,
               _finite(m.position) and _finite(m.velocity) and _finite(m.effort))

    last_cmd = {'data': None, 'max_step': 0.0, 'max_abs': 0.0, 'steps': []}

    def on_cmd(m):
        if is_rogue(m):
            return
        record('/effort_controller/commands', [len(m.data)], None, _finite(m.data))
        if counting['on'] and _finite(m.data):
            data = list(m.data)
            if last_cmd['data'] is not None and len(data) == len(last_cmd['data']):
                step = max(abs(a - b) for a, b in zip(data, last_cmd['data'], strict=True))
                last_cmd['max_step'] = max(last_cmd['max_step'], step)
                last_cmd['steps'].append((arrival['ns'], step))
            last_cmd['max_abs'] = max([last_cmd['max_abs'], *map(abs, data)])
            last_cmd['data'] = data

    last_ff = {'ns': None}

    def on_ff(m):
        if is_rogue(m):
            return
        first_ff['seen'] = True
        last_ff['ns'] = arrival['ns']
        effort = [v for p in m.points for v in p.effort]
        record('/feedforward', [len(p.effort) for p in m.points], m.joint_names, _finite(effort))

    def on_clock(m):
        record('/clock', [], None, True)

    def on_diag(m):
        for status in m.status:
            if status.name == 'learner':
                diagnostics.update({kv.key: kv.value for kv in status.values})

    # Raw subscriptions taken in batches by the wait-set loop below (no executor): a Python
    # executor callback per message cannot keep up with 3 kHz on a loaded 2-core machine, and
    # the probe would measure itself. Arrival times are the rmw receive stamps.
    deep = QoSProfile(depth=200, reliability=ReliabilityPolicy.BEST_EFFORT)
    handlers = {
        '/joint_states': (JointState, on_js, deep),
        '/effort_controller/commands': (Float64MultiArray, on_cmd, 200),
        '/feedforward': (JointTrajectory, on_ff, 50),
        '/clock': (Clock, on_clock, deep),
        '/learner/diagnostics': (DiagnosticArray, on_diag, 10),
    }
    subs = [(node.create_subscription(cls, topic, lambda _m: None, qos, raw=True), cls, cb)
            for topic, (cls, cb, qos) in handlers.items()]
    rogue = {}
    if args.rogue:
        rogue = {
            '/joint_states': node.create_publisher(JointState, '/joint_states',
                                                   qos_profile_sensor_data),
            '/effort_controller/commands': node.create_publisher(
                Float64MultiArray, '/effort_controller/commands', 10),
            '/feedforward': node.create_publisher(JointTrajectory, '/feedforward', 10),
            '/reference': node.create_publisher(JointTrajectory, '/reference', 10),
        }
    names = [f'joint_{i + 1}' for i in range(6)]
    sent = {'count': 0}

    def bad_messages():
        nan6, short = [math.nan] * 6, [0.0] * 5
        js = []
        for pos, nm in ((nan6, names), (short, names[:5]), ([0.0] * 6, ['x'] * 6),
                        ([0.0] * 6, names)):  # the last one: stamp 0, i.e. out of order
            m = JointState(name=nm, position=pos, velocity=[0.0] * len(pos),
                           effort=[0.0] * len(pos))
            m.header.frame_id = ROGUE_FRAME
            js.append(m)
        cmds = [Float64MultiArray(data=d) for d in (nan6, short, [math.inf] * 6)]
        for m in cmds:
            m.layout.data_offset = ROGUE_OFFSET
        trajs = []
        for values, nm in ((nan6, names), (short, names), ([0.0] * 6, ['x'] * 6)):
            t = JointTrajectory(joint_names=nm)
            t.header.frame_id = ROGUE_FRAME
            t.points = [JointTrajectoryPoint(positions=values, velocities=values,
                                             accelerations=values, effort=values)]
            trajs.append(t)
        return js, cmds, trajs

    def publish_rogue():
        js, cmds, trajs = bad_messages()
        for m in js:
            rogue['/joint_states'].publish(m)
        for m in cmds:
            rogue['/effort_controller/commands'].publish(m)
        for m in trajs:
            rogue['/feedforward'].publish(m)
            rogue['/reference'].publish(m)
        sent['count'] += len(js) + len(cmds) + 2 * len(trajs)

    wait_set = _rclpy.WaitSet(len(subs), 0, 0, 0, 0, 0, node.context.handle)

    def spin(timeout_s):
        wait_set.clear_entities()
        for sub, _cls, _cb in subs:
            wait_set.add_subscription(sub.handle)
        wait_set.wait(int(timeout_s * 1e9))
        for sub, cls, cb in subs:
            while True:
                with sub.handle:
                    taken = sub.handle.take_message(cls, True)
                if taken is None:
                    break
                data, info = taken
                stamp = info.get('received_timestamp', 0) if isinstance(info, dict) else 0
                arrival['ns'] = stamp or time.time_ns()
                cb(deserialize_message(data, cls))

    deadline = time.monotonic() + args.wait
    while not first_ff['seen'] and time.monotonic() < deadline:
        spin(0.1)
    counting['on'] = True
    start = time.monotonic()
    next_rogue = start
    kill = {'ns': None, 'last_ff_ns': None}
    while time.monotonic() - start < args.seconds:
        spin(0.01)
        if rogue and time.monotonic() >= next_rogue:
            publish_rogue()
            next_rogue += 0.1
        if args.kill and kill['ns'] is None and time.monotonic() - start >= args.kill_at:
            import os
            import signal
            kill['last_ff_ns'] = last_ff['ns']
            kill['ns'] = time.time_ns()
            os.killpg(args.kill, signal.SIGKILL)
    window = time.monotonic() - start
    counting['on'] = False
    end = time.monotonic() + 1.5  # let the last diagnostics arrive
    while time.monotonic() < end:
        spin(0.05)
    out = {'window_s': window, 'feedforward_seen_before_window': first_ff['seen'],
           'rogue_sent': sent['count'], 'rogue_seen': rogue_seen['count'],
           'diagnostics': diagnostics,
           'topics': dict(node.get_topic_names_and_types()),
           'nodes': sorted(node.get_node_names()), 'stats': {},
           'command_max_step': last_cmd['max_step'], 'command_max_abs': last_cmd['max_abs']}
    if kill['ns'] is not None:
        # around the kill: the largest change between two commands before and after it
        before = [st for t, st in last_cmd['steps'] if t < kill['ns']]
        after = [st for t, st in last_cmd['steps'] if kill['ns'] <= t < kill['ns'] + 1e9]
        out['kill'] = {'command_max_step_before': max(before, default=0.0),
                       'command_max_step_after_1s': max(after, default=0.0),
                       'last_feedforward_before_kill_ms': None if kill['last_ff_ns'] is None
                       else 1e-6 * (kill['ns'] - kill['last_ff_ns'])}
    for topic, s in stats.items():
        times = s['times']
        span = times[-1] - times[0] if len(times) > 1 else 0.0
        gaps = [b - a for a, b in zip(times[:-1], times[1:], strict=True)]
        out['stats'][topic] = {
            'count': s['count'], 'rate_hz': (len(times) - 1) / span if span > 0 else 0.0,
            'finite': s['finite'], 'lengths': sorted(s['lengths']), 'names': s['names'],
            'max_gap_ms': 1e3 * max(gaps, default=0.0),
            'p50_gap_ms': 1e3 * _quantile(gaps, 0.5), 'p99_gap_ms': 1e3 * _quantile(gaps, 0.99)}
    print(json.dumps(out))
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
