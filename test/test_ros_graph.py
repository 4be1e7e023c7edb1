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
2. ``ros2 launch inverse_dynamics_learner asterisk.launch.py`` (the one-process ``graph``,
   recording on): all three nodes come up; a subscriber process (``test/ros_probe.py``)
   measures the rates of ``/joint_states``, ``/effort_controller/commands`` and
   ``/feedforward`` and checks the messages (finite, six joints, the joint names) and that the
   graph has the topics and types the components declare (what the in-process runner uses);
3. ``ros2 service call`` of ``~/save_model``, ``~/set_learning``, ``~/reset``; ``ros2 param set``
   of a writable learner parameter, and refused values (a blank ``save_path``, a read-only
   ``update_rate_hz``); ``~/set_learning`` changes the ``learning_enabled`` parameter;
4. Ctrl-C (SIGINT to the launch's process group): every process exits cleanly (exit code 0,
   no traceback); the bag's log times are simulation time (equal to the stamps), the plant did
   not run without commands before the controller was up, and ``invdyn replay`` of the bag
   learns (its online error below the prior's);
5. ``ros2 run`` of each node on its own (three processes), the learner from the model saved in
   3 (``model_path``): a rogue publisher sends NaN, wrong-length, wrong-name and out-of-order
   messages on every input topic (the learner counts them as rejected, nothing non-finite
   reaches ``/effort_controller/commands``); SIGKILL of the learner mid-window: the controller
   falls back to the a-priori model within a bounded time without a torque spike, and hands
   back to a restarted learner; with the controller stopped the plant applies zero torque
   after its ``command_timeout`` and keeps publishing; Ctrl-C of each exits cleanly.

Rates are asserted only loosely (the graph is alive); bench/bench_ros_graph.py measures them.
"""

import json
from pathlib import Path
import re
import subprocess
import sys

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


def test_ctrl_c_of_the_launch_ends_every_process_cleanly(graph, launched):
    code, output = graph.interrupt(launched['proc'])
    assert 'Traceback' not in output, output[-6000:]
    for name in ('graph', 'record') if launched['record'] else ('graph',):
        assert re.search(rf'\[{name}-\d+\]: process has finished cleanly', output), \
            f'{name} did not exit cleanly:\n{output[-6000:]}'
    assert code == 0, output[-3000:]
    if not launched['record']:
        pytest.skip('ros2bag or rosbag2_storage_mcap is not installed: launched with '
                    'record:=false, bag not checked')
    _check_bag(graph.base / 'bag')
    _check_replay_learns(graph.base / 'bag', graph.base / 'replay')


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


def _check_replay_learns(bag: Path, out: Path) -> None:
    """``invdyn replay`` of the launch's bag: the online prediction beats the prior."""
    invdyn = Path(sys.executable).parent / 'invdyn'
    result = subprocess.run([str(invdyn), 'replay', str(bag), '--out', str(out)],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-3000:]
    report = json.loads((out / 'replay.json').read_text())
    online, prior = report['rms_online_error_Nm'], report['rms_prior_error_Nm']
    print(f'\nreplay of the launch bag, RMS N·m per joint: online {online}, prior {prior}')
    # the learned model corrects the a-priori model overall and on the heavy joints 1-3
    assert sum(online) < sum(prior), (online, prior)
    for j in range(3):
        assert online[j] < prior[j], (j, online, prior)


def _run(graph: Graph, executable: str, *ros_args: str) -> subprocess.Popen:
    return graph.start(['ros2', 'run', PACKAGE, executable, '--ros-args', '--params-file',
                        str(graph.config), *ros_args], executable)


def test_three_processes_rogue_messages_learner_kill_and_restart_plant_hold(graph, launched):
    model, saved = launched['model']
    sim = _run(graph, 'puma_sim')
    ctrl = _run(graph, 'controller')
    learner = _run(graph, 'learner', '-p', f'model_path:={model}')
    seen = graph.probe(3.0)
    _assert_alive_graph(seen)
    for j in range(1, 7):
        key = f'joint{j}_basis_size'
        assert int(seen['diagnostics'][key]) >= int(saved[key]) > 0, key

    rogue = graph.probe(3.0, rogue=True)
    assert rogue['rogue_sent'] > 0 and rogue['rogue_seen'] > 0  # they were on the wire
    _assert_alive_graph(rogue)  # commands stayed finite and six long throughout
    assert int(rogue['diagnostics']['rejected_total']) > 0, rogue['diagnostics']

    # SIGKILL of the learner (no goodbye) 1.5 s into the window: the controller falls back to
    # the a-priori model, ramped, and commands stay finite without a spike.
    killed = graph.probe(4.0, kill=learner.pid, kill_at=1.5)
    learner.wait()
    kill = killed['kill']
    commands = killed['stats']['/effort_controller/commands']
    assert commands['finite'] and commands['rate_hz'] > 10.0
    # no torque spike: the switch adds no change between two commands beyond what the moving
    # reference and the feedback produce anyway (without the fallback the whole learned
    # feedforward, tens of N·m on joint 2, would vanish in one step)
    assert kill['command_max_step_after_1s'] < 2.0 * kill['command_max_step_before'] + 3.0, kill
    ctrl_log = (graph.base / 'controller.log').read_text()
    found = re.findall(r'feedforward fallback to the a-priori model ([\d.]+) ms after the last '
                       r'/feedforward', ctrl_log)
    assert found, ctrl_log[-3000:]
    # within a few learner ticks of the last feedforward (nominal: <= 2 ticks = 20 ms)
    assert float(found[-1]) < 250.0, found
    print(f'\nlearner killed: fallback {found[-1]} ms after the last /feedforward; largest '
          f'command change {kill["command_max_step_after_1s"]:.2f} N·m in the second after '
          f'(before: {kill["command_max_step_before"]:.2f} N·m)')

    restarted = _run(graph, 'learner', '-p', f'model_path:={model}')
    _assert_alive_graph(graph.probe(3.0))
    assert 'learned feedforward back' in (graph.base / 'controller.log').read_text()

    # The plant without commands: zero torque after command_timeout, and it keeps publishing.
    code, output = graph.interrupt(ctrl)
    assert 'Traceback' not in output and code == 0, output[-3000:]
    held = graph.probe(1.0, wait=0.0)  # no /reference, so no /feedforward either
    assert held['stats']['/joint_states']['finite']
    assert held['stats']['/joint_states']['rate_hz'] > 10.0
    assert 'applying zero torque' in (graph.base / 'puma_sim.log').read_text()

    for proc in (restarted, sim):
        code, output = graph.interrupt(proc)
        assert 'Traceback' not in output, output[-4000:]
        assert code == 0, output[-3000:]
    learner_log = (graph.base / 'learner.log').read_text()
    assert f'from {model}' in learner_log, learner_log[-2000:]
