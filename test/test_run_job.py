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


"""End-to-end tests of the ROS-free main job (``invdyn run``): determinism, MCAP, learning."""

from __future__ import annotations

import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from inverse_dynamics_learner.params import ConfigError, load_config
from mcap.reader import make_reader
import numpy as np
import pytest
from sim_node.cli import load_run_config, main
from sim_node.run_job import run_closed_loop
from sim_node.scenario import build_closed_loop, SCHEMAS
from sim_node.worlds import override_strings

REPO = Path(__file__).resolve().parents[1]
# A short asterisk (2 rays, 1.6 s period) keeps the end-to-end runs quick.
SHORT = ['controller.asterisk.n_rays=2', 'invdyn.plots=false', 'invdyn.progress=false']


def _raw_messages(path: Path) -> list[tuple[str, int, bytes]]:
    with open(path, 'rb') as f:
        reader = make_reader(f)
        return [(ch.topic, m.log_time, bytes(m.data))
                for _, ch, m in reader.iter_messages(log_time_order=True)]


def test_same_seed_and_config_give_identical_report_and_payloads(tmp_path):
    overrides = SHORT + ['invdyn.duration=1.7', 'learner.model_seed=3', 'controller.model_seed=3']
    reports = []
    for name in ('a', 'b'):
        config = load_run_config(None, overrides)
        reports.append(run_closed_loop(config, tmp_path / name, stream=open(os.devnull, 'w')))
    assert reports[0]['rms_error_deg'] == reports[1]['rms_error_deg']
    assert reports[0]['learner_diagnostics'] == reports[1]['learner_diagnostics']
    a = _raw_messages(tmp_path / 'a' / 'run.mcap')
    b = _raw_messages(tmp_path / 'b' / 'run.mcap')
    assert len(a) > 5000
    assert a == b
    # A different seed changes the a-priori model and hence the torques.
    config = load_run_config(None, SHORT + ['invdyn.duration=1.7', 'learner.model_seed=4',
                                            'controller.model_seed=4'])
    run_closed_loop(config, tmp_path / 'c', stream=open(os.devnull, 'w'))
    assert _raw_messages(tmp_path / 'c' / 'run.mcap') != a


@pytest.fixture(scope='module')
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp('run')
    config = load_run_config(None, SHORT + ['invdyn.duration=2.0', 'invdyn.plots=true'])
    report = run_closed_loop(config, out, stream=open(os.devnull, 'w'))
    return out, report


def test_mcap_read_back_by_two_independent_readers(short_run):
    out, report = short_run
    path = out / 'run.mcap'
    expected = {
        '/joint_states': ('sensor_msgs/msg/JointState', 1000),
        '/clock': ('rosgraph_msgs/msg/Clock', 1000),
        '/effort_controller/commands': ('std_msgs/msg/Float64MultiArray', 1000),
        '/reference': ('trajectory_msgs/msg/JointTrajectory', 100),
        '/feedforward': ('trajectory_msgs/msg/JointTrajectory', 100),
        '/learner/diagnostics': ('diagnostic_msgs/msg/DiagnosticArray', 1),
    }
    duration = 2.0
    # Reader 1: mcap_ros2 decodes from the schema text stored in the file.
    from mcap_ros2.reader import read_ros2_messages

    counts: dict[str, int] = {}
    stamps: dict[str, list[int]] = {}
    for m in read_ros2_messages(str(path)):
        topic = m.channel.topic
        assert m.schema.name == expected[topic][0]
        counts[topic] = counts.get(topic, 0) + 1
        if hasattr(m.ros_msg, 'header'):
            st = m.ros_msg.header.stamp
            stamps.setdefault(topic, []).append(st.sec * 10**9 + st.nanosec)
    for topic, (_, rate) in expected.items():
        assert abs(counts[topic] - rate * duration) <= 1, (topic, counts[topic])
    for topic, values in stamps.items():
        assert np.all(np.diff(values) >= 0), topic
    js = np.array(stamps['/joint_states'])
    assert np.all(np.diff(js) == 1_000_000)  # 1 kHz, monotonic
    # Reader 2: rosbags' AnyReader with its own type system.
    from rosbags.highlevel import AnyReader

    with AnyReader([path]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types == {t: e[0] for t, e in expected.items()}
        n_js = 0
        last = -1
        for conn, t, raw in reader.messages():
            if conn.topic == '/joint_states':
                msg = reader.deserialize(raw, conn.msgtype)
                assert list(msg.name) == [f'joint_{i}' for i in range(1, 7)]
                assert t > last
                last = t
                n_js += 1
        assert n_js == counts['/joint_states']
    assert report['message_counts']['/joint_states'] == counts['/joint_states']
    for png in ('tracking_error.png', 'torque.png', 'learner.png'):
        assert (out / png).stat().st_size > 10_000


def test_report_json_is_complete(short_run):
    out, report = short_run
    data = json.loads((out / 'report.json').read_text())
    assert data['interrupted'] is False
    assert len(data['rms_error_deg']['first_cycle']) == 6
    assert data['config']['learner']['learner'] == 'sogp'
    assert 'pinocchio' in data['versions']
    assert data['simulated_seconds'] == pytest.approx(2.0)


def test_sogp_learning_beats_rigid_body_model_and_improves(tmp_path):
    # In the ideal world, where these thresholds were set; the realistic world's targets
    # (issue 9: >= 2x better than the model alone over 96 s) belong to the learner's tests.
    base = override_strings('ideal') + [
        'controller.asterisk.n_rays=4', 'invdyn.plots=false', 'invdyn.progress=false',
        'invdyn.record=false', 'invdyn.duration=16.0']  # 5 cycles of 3.2 s
    devnull = open(os.devnull, 'w')
    sogp = run_closed_loop(load_run_config(None, base), tmp_path / 'sogp', stream=devnull)
    none = run_closed_loop(load_run_config(None, base + ['learner.learner=none']),
                           tmp_path / 'none', stream=devnull)
    s_first = sogp['rms_error_deg']['first_cycle_mean']
    s_last = sogp['rms_error_deg']['last_cycle_mean']
    n_last = none['rms_error_deg']['last_cycle_mean']
    assert s_last < 0.7 * s_first, (s_first, s_last)
    assert s_last < 0.7 * n_last, (s_last, n_last)


def test_sigint_midway_leaves_readable_mcap_and_partial_report(tmp_path):
    out = tmp_path / 'interrupted'
    proc = subprocess.Popen(
        [sys.executable, '-m', 'sim_node.cli', 'run', '--duration', '60', '--out', str(out),
         '--quiet', '--set', 'invdyn.plots=false'],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=REPO)
    # Interrupt once the run is under way: the first chunk of messages has reached the file.
    deadline = time.time() + 120
    while time.time() < deadline and not (out / 'run.mcap').exists():
        time.sleep(0.1)
    initial = (out / 'run.mcap').stat().st_size
    while time.time() < deadline and (out / 'run.mcap').stat().st_size == initial:
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err.decode()
    report = json.loads((out / 'report.json').read_text())
    assert report['interrupted'] is True
    assert 0 < report['simulated_seconds'] < 60
    msgs = _raw_messages(out / 'run.mcap')
    n_js = sum(1 for topic, _, _ in msgs if topic == '/joint_states')
    assert n_js == report['message_counts']['/joint_states']


@pytest.mark.parametrize(
    ('text', 'key'),
    [
        ('learner:\n  ros__parameters:\n    update_rate: 10.0\n', 'learner.update_rate'),
        ('learner:\n  ros__parameters:\n    update_rate_hz: fast\n', 'learner.update_rate_hz'),
        ('learner:\n  ros__parameters:\n    update_rate_hz: -5.0\n', 'learner.update_rate_hz'),
        ('puma_sim:\n  ros__parameters:\n    substeps: 1.5\n', 'puma_sim.substeps'),
        ('nobody:\n  ros__parameters:\n    x: 1\n', 'nobody'),
    ],
)
def test_bad_config_fails_before_the_run_naming_the_key(tmp_path, text, key, capsys):
    path = tmp_path / 'bad.yaml'
    path.write_text(text)
    with pytest.raises(ConfigError, match=key.replace('.', r'\.')):
        load_config(path, SCHEMAS)
    out = tmp_path / 'never'
    assert main(['run', '--config', str(path), '--out', str(out)]) == 2
    assert key in capsys.readouterr().err
    assert not out.exists()


def test_shipped_config_equals_the_built_in_defaults():
    assert load_config(REPO / 'config' / 'asterisk.yaml', SCHEMAS) == load_config(None, SCHEMAS)


def test_initial_position_parameter_is_used_and_checked(tmp_path, capsys):
    qn = [0.0, 0.7853981633974483, -3.141592653589793, 0.0, 0.7853981633974483, 0.0]
    start = [0.1] + qn[1:]
    config = load_run_config(None, SHORT + ['invdyn.duration=0.05', 'invdyn.record=false',
                                            'puma_sim.start_on_trajectory=false',
                                            f'puma_sim.initial_position={start}'])
    loop = build_closed_loop(config)
    np.testing.assert_array_equal(loop.plant.simulator.state.q, start)
    default = build_closed_loop(load_run_config(None, SHORT))
    np.testing.assert_array_equal(default.plant.simulator.state.q,
                                  default.trajectory.sample_index(0)[0])
    bad = tmp_path / 'bad'
    code = main(['run', '--out', str(bad), '--quiet',
                 '--set', 'puma_sim.start_on_trajectory=false',
                 '--set', 'puma_sim.initial_position=[0.0, 0.0, 0.0, 3.1, 0.0, 0.0]'])
    assert code == 2
    assert 'puma_sim.initial_position' in capsys.readouterr().err
    assert not bad.exists()


@pytest.mark.parametrize(
    ('override', 'key'),
    [
        ('learner.update_rate_hz=300', 'learner.update_rate_hz'),
        ('controller.reference_rate_hz=7', 'controller.reference_rate_hz'),
        ('controller.rate_hz=500', 'controller.rate_hz'),
        ('learner.model_seed=-3', 'learner.model_seed'),
        ('controller.asterisk.ray_length=0.5', 'controller.asterisk'),
        ('learner.sogp.window=0', 'learner.sogp.window'),
    ],
)
def test_cross_field_config_errors_name_the_key_and_leave_no_output(tmp_path, capsys,
                                                                    override, key):
    out = tmp_path / 'never'
    assert main(['run', '--quiet', '--out', str(out), '--set', override]) == 2
    assert key in capsys.readouterr().err
    assert not out.exists()


def test_shipped_config_has_no_empty_lists_or_ints_for_floats():
    # rcl's YAML parser cannot type an empty list, and rclpy does not accept an int for a
    # double parameter: the shipped file must load in ROS as it loads here.
    from ruamel.yaml import YAML

    doc = YAML(typ='safe').load((REPO / 'config' / 'asterisk.yaml').read_text())
    schemas = {s.node: s for s in SCHEMAS}

    def walk(node, prefix, section):
        for key, value in node.items():
            name = f'{prefix}{key}'
            if isinstance(value, dict):
                walk(value, f'{name}.', section)
                continue
            assert value != [], f'{section}.{name} is an empty list'
            if schemas[section][name].type_name == 'float':
                assert isinstance(value, float), f'{section}.{name} must be written as a float'
            if schemas[section][name].type_name == 'list[float]':
                assert all(isinstance(v, float) for v in value), f'{section}.{name}'

    for section, body in doc.items():
        walk(body['ros__parameters'], '', section)
