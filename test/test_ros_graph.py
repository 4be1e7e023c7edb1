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
The real-ROS tier: the package built with colcon, its nodes as processes on a real ROS 2 Jazzy.

Runs wherever ROS 2 Jazzy is installed (an already sourced environment, or
``/opt/ros/jazzy/setup.bash``, which is then sourced for the child processes) and skips the
whole file with one line elsewhere. Everything runs in separate processes on loopback only
(``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, a ``ROS_DOMAIN_ID`` of its own):

1. ``colcon build`` of this package into a temporary directory, with the colcon of the Python
   that runs the tests (so the executables' shebang is this Python, which has the pip
   dependencies; see docs/ros.md);
2. ``ros2 launch inverse_dynamics_learner asterisk.launch.py`` (recording on): all three nodes
   come up; a subscriber process (``test/ros_probe.py``) measures the rates of
   ``/joint_states``, ``/effort_controller/commands`` and ``/feedforward`` and checks the
   messages (finite, six joints, the joint names) and that the graph has the topics and types
   the components declare (what the in-process runner also uses);
3. ``ros2 service call`` of ``~/save_model``, ``~/set_learning``, ``~/reset``; ``ros2 param set``
   of a writable learner parameter, and refused values (a blank ``save_path``, a read-only
   ``update_rate_hz``); ``~/set_learning`` changes the ``learning_enabled`` parameter;
4. a rogue publisher sends NaN, wrong-length, wrong-name and out-of-order messages on every
   input topic: the learner counts them as rejected, nothing non-finite reaches
   ``/effort_controller/commands``;
5. Ctrl-C (SIGINT to the launch's process group): every process exits cleanly (exit code 0,
   no traceback); the bag's log times are simulation time (equal to the stamps) and the plant
   did not run without commands before the controller was up;
6. ``ros2 run`` of each node on its own, the learner from the model saved in 3
   (``model_path``); killing the learner makes the controller fall back (commands stay finite
   and bounded) and it recovers when the learner is restarted; Ctrl-C of each exits cleanly.

Rates are asserted only loosely (the graph is alive); bench/bench_ros_graph.py measures them.
"""

import os
from pathlib import Path
import re
import signal
import subprocess

import pytest
import ros_graph

ROS_SKIP = ros_graph.missing()
if ROS_SKIP:
    pytest.skip(f'real-ROS tier: {ROS_SKIP}', allow_module_level=True)
Graph = ros_graph.Graph
PACKAGE, NODES, NAMES = ros_graph.PACKAGE, ros_graph.NODES, ros_graph.NAMES


@pytest.fixture(scope='module')
def graph(tmp_path_factory):
    """Build the package once for the module; stop everything at the end."""
    g = Graph(tmp_path_factory.mktemp('ros_graph'))
    yield g
    g.close()


@pytest.fixture(scope='module')
def launched(graph):
    """``ros2 launch`` of the package's launch file, recording into <base>/bag if it can."""
    record = all(ros_graph.has_package(graph.env, p) for p in ('ros2bag', 'rosbag2_storage_mcap'))
    proc = graph.start(['ros2', 'launch', PACKAGE, 'asterisk.launch.py',
                        f'record:={str(record).lower()}', f'bag_dir:={graph.base / "bag"}'],
                       'launch')
    state = {'proc': proc, 'record': record, 'probe': graph.probe(5.0)}
    return state


def _assert_alive_graph(seen: dict) -> None:
    for node in NODES:
        assert node in seen['nodes'], seen['nodes']
    stats = seen['stats']
    # alive, not fast: the rates on a loaded 2-core machine are the bench's business
    for topic, min_hz in (('/joint_states', 10.0), ('/effort_controller/commands', 10.0),
                          ('/feedforward', 2.0)):
        assert topic in stats, f'no {topic} in 5 s: {sorted(stats)}'
        assert stats[topic]['rate_hz'] > min_hz, (topic, stats[topic])
        assert stats[topic]['finite'], topic
        assert stats[topic]['lengths'] == [6], (topic, stats[topic]['lengths'])
    assert stats['/joint_states']['names'] == NAMES
    assert stats['/feedforward']['names'] == NAMES


def test_launch_brings_up_the_three_nodes_with_the_runners_topics(launched):
    from inverse_dynamics_learner.learner_component import LearnerComponent
    from sim_node.controller_component import ControllerComponent
    from sim_node.plant_component import PlantComponent

    seen = launched['probe']
    _assert_alive_graph(seen)
    rates = {t: round(s['rate_hz'], 1) for t, s in seen['stats'].items()}
    print(f'\nlaunch graph rates (Hz): {rates}')
    # The components' declared interfaces are what the in-process runner wires; the real
    # graph must carry the same topics with the same types.
    for component in (PlantComponent, ControllerComponent, LearnerComponent):
        for topic, typename in {**component.inputs, **component.outputs}.items():
            assert seen['topics'].get(topic) == [typename], (component.__name__, topic)
    assert int(seen['diagnostics']['rejected_total']) == 0


def test_services_and_parameters_of_the_learner(graph, launched):
    from inverse_dynamics_learner.model_io import load_learner

    model = graph.base / 'saved_model.npz'
    assert 'Set parameter successful' in graph.cli('param', 'set', '/learner', 'save_path',
                                                   str(model))
    out = graph.cli('service', 'call', '/learner/save_model', 'std_srvs/srv/Trigger')
    assert 'success=True' in out, out
    assert model.is_file()
    saved = load_learner(model).diagnostics()
    launched['model'] = (model, saved)

    out = graph.cli('service', 'call', '/learner/set_learning', 'std_srvs/srv/SetBool',
                    '{data: false}')
    assert 'success=True' in out, out
    assert 'False' in graph.cli('param', 'get', '/learner', 'learning_enabled')
    assert 'Set parameter successful' in graph.cli('param', 'set', '/learner',
                                                   'learning_enabled', 'true')
    assert 'True' in graph.cli('param', 'get', '/learner', 'learning_enabled')

    refused = graph.cli('param', 'set', '/learner', 'save_path', "'  '")
    assert 'Setting parameter failed' in refused and 'save_path' in refused, refused
    refused = graph.cli('param', 'set', '/learner', 'update_rate_hz', '5.0')
    assert 'Setting parameter failed' in refused and 'read-only' in refused, refused

    out = graph.cli('service', 'call', '/learner/reset', 'std_srvs/srv/Trigger')
    assert 'success=True' in out, out


def test_rogue_messages_are_rejected_and_nothing_non_finite_is_commanded(graph, launched):
    seen = graph.probe(3.0, rogue=True)
    assert seen['rogue_sent'] > 0 and seen['rogue_seen'] > 0  # they were on the wire
    _assert_alive_graph(seen)  # commands stayed finite and six long throughout
    assert int(seen['diagnostics']['rejected_total']) > 0, seen['diagnostics']


def test_ctrl_c_of_the_launch_ends_every_process_cleanly(graph, launched):
    code, output = graph.interrupt(launched['proc'])
    assert 'Traceback' not in output, output[-6000:]
    for name in (*NODES, 'record') if launched['record'] else NODES:
        assert re.search(rf'\[{name}-\d+\]: process has finished cleanly', output), \
            f'{name} did not exit cleanly:\n{output[-6000:]}'
    assert code == 0, output[-3000:]
    if not launched['record']:
        pytest.skip('ros2bag or rosbag2_storage_mcap is not installed: launched with '
                    'record:=false, bag not checked')
    _check_bag(graph.base / 'bag')


def _check_bag(bag: Path) -> None:
    """Log times are simulation time; the plant did not run before the first command."""
    from rosbags.highlevel import AnyReader

    first: dict[str, int] = {}
    offsets = []
    with AnyReader([bag]) as reader:
        for conn, log_ns, raw in reader.messages():
            first.setdefault(conn.topic, log_ns)
            if conn.topic == '/joint_states' and len(offsets) < 2000:
                stamp = reader.deserialize(raw, conn.msgtype).header.stamp
                offsets.append(log_ns - (stamp.sec * 1_000_000_000 + stamp.nanosec))
    assert offsets, 'no /joint_states in the bag'
    # --use-sim-time: receive times follow /clock, within a few steps of the stamps
    assert max(abs(o) for o in offsets) < 100_000_000, (min(offsets), max(offsets))
    # the plant held until the controller was up: commands from the first 0.1 s of sim time
    assert first['/effort_controller/commands'] - first['/joint_states'] < 100_000_000


def _run(graph: Graph, executable: str, *ros_args: str) -> subprocess.Popen:
    return graph.start(['ros2', 'run', PACKAGE, executable, '--ros-args', '--params-file',
                        str(graph.config), *ros_args], executable)


def test_ros2_run_of_each_node_learner_from_saved_model_and_its_restart(graph, launched):
    model, saved = launched['model']
    sim = _run(graph, 'puma_sim')
    ctrl = _run(graph, 'controller', '-p', 'use_sim_time:=true')
    learner = _run(graph, 'learner', '-p', 'use_sim_time:=true', '-p', f'model_path:={model}')
    seen = graph.probe(3.0)
    _assert_alive_graph(seen)
    for j in range(1, 7):
        key = f'joint{j}_basis_size'
        assert int(seen['diagnostics'][key]) >= int(saved[key]) > 0, key

    # Kill the learner (SIGKILL, no goodbye): the controller falls back and commands stay
    # finite; a new learner takes over again.
    os.killpg(learner.pid, signal.SIGKILL)
    learner.wait()
    alone = graph.probe(3.0)
    assert alone['stats']['/effort_controller/commands']['finite']
    assert alone['stats']['/effort_controller/commands']['rate_hz'] > 10.0
    restarted = _run(graph, 'learner', '-p', 'use_sim_time:=true', '-p',
                     f'model_path:={model}')
    _assert_alive_graph(graph.probe(3.0))

    for proc in (restarted, ctrl, sim):
        code, output = graph.interrupt(proc)
        assert 'Traceback' not in output, output[-4000:]
        assert code == 0, output[-3000:]
    learner_log = (graph.base / 'learner.log').read_text()
    assert f'from {model}' in learner_log, learner_log[-2000:]
