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
``invdyn replay`` on logs of robots other than the Puma, and on what real bags contain.

The truth: the arms are simulated with pinocchio (``robot_logs.simulate``), so the logged
effort is the exact inverse dynamics of the URDF; the learned model is checked against it and
against the prior's and the zero prior's errors. Damaged files are cut copies of good ones.
"""

import json
import logging
from pathlib import Path
import sys

import numpy as np
import pytest
from sim_node.cli import load_run_config, main
from sim_node.replay import error_report, nmse, replay

sys.path.insert(0, str(Path(__file__).resolve().parent))
import robot_logs  # noqa: E402, I100

ARM_TOPIC = '/arm/joint_states'
ARM_NAMES = ['shoulder', 'elbow', 'wrist']
LEFT = '/robot/left_arm/joint_states'
RIGHT = '/robot/right_arm/joint_states'
REAL_BAGS = Path(__file__).resolve().parents[1] / '..' / 'shared' / 'testdata' / 'rosbag2'


@pytest.fixture(scope='module')
def arm3_log(tmp_path_factory):
    """12 s of the 3-link arm on /arm/joint_states, with a gripper joint the URDF lacks."""
    sim = robot_logs.simulate(robot_logs.ARM3, 12.0, seed=0)
    with_gripper = dict(sim)
    for key in ('q', 'qd', 'effort'):
        with_gripper[key] = np.hstack([np.full((len(sim[key]), 1), 0.01), sim[key]])
    path = tmp_path_factory.mktemp('arm3') / 'arm3.mcap'
    robot_logs.write_joint_states(path, {ARM_TOPIC: (['gripper'] + ARM_NAMES, with_gripper)})
    return path, sim


def _arm3_config():
    return load_run_config(None, ['learner.sample_window=0.01'])


@pytest.fixture(scope='module')
def arm3_replays(arm3_log):
    """Replays of the arm log: no prior, the wrong-mass URDF, the exact URDF."""
    path, _sim = arm3_log
    # This arm moves at up to ~4 rad/s with exact sensing: a 10 ms sample window (the default
    # 80 ms suits the Puma's slow asterisk under encoder quantisation; over 80 ms this arm's
    # M(q) changes enough to bias the label by ~1 N·m, see docs/replay.md).
    cfg = _arm3_config()
    return {'none': replay(path, cfg, topic=ARM_TOPIC, prior='none', joints=ARM_NAMES),
            'apriori': replay(path, cfg, topic=ARM_TOPIC, urdf=robot_logs.ARM3_APRIORI),
            'exact': replay(path, cfg, topic=ARM_TOPIC, urdf=robot_logs.ARM3,
                            holdout_fraction=0)}


@pytest.fixture(scope='module')
def two_arm_bag(tmp_path_factory):
    """Write the two-arm robot's bag (four JointState topics, trailing bytes on one)."""
    path = tmp_path_factory.mktemp('bag') / 'robot.mcap'
    streams = robot_logs.seven_joint_bag(path, duration_s=6.0)
    return path, streams


def test_the_exact_urdf_prior_matches_the_logged_effort(arm3_replays):
    """Pipeline check: RNEA of the true URDF at the estimated samples is the logged torque."""
    rep = error_report(arm3_replays['exact'])
    assert rep['joint_names'] == ARM_NAMES  # URDF order; the log's gripper joint is dropped
    assert rep['log_joint_names'] == ['gripper'] + ARM_NAMES
    assert max(rep['nmse_prior']) < 1e-3
    result = arm3_replays['exact']
    truth = robot_logs.true_torque(robot_logs.ARM3, *np.split(result.inputs, 3, axis=1))
    rms = np.sqrt(np.mean((truth - result.efforts)**2, axis=0))
    assert np.all(rms < 0.03 * np.sqrt(np.mean(result.efforts**2, axis=0)))  # estimator error


def test_learning_from_scratch_beats_the_zero_prior(arm3_replays):
    result = arm3_replays['none']
    rep = error_report(result)
    assert rep['prior_source'] == 'none' and rep['joint_names'] == ARM_NAMES
    assert np.allclose(rep['nmse_prior'], 1.0, atol=0.02)  # zero prior: nMSE = 1 + mean²/var
    effort_rms = np.array(rep['rms_effort_Nm'])
    assert np.all(np.array(rep['rms_online_error_Nm']) < 0.8 * effort_rms)
    last = np.array(rep['online_error_over_time']['rms_Nm'][-1])
    assert np.all(last < 0.4 * effort_rms)
    held = rep['heldout']
    assert held['samples'] == round(0.2 * rep['samples_learned'])
    assert np.all(np.array(held['nmse_model']) < 0.3)
    assert np.all(np.array(held['nmse_prior']) > 0.9)


def test_a_wrong_urdf_prior_is_improved_towards_the_truth(arm3_replays):
    result = arm3_replays['apriori']
    rep = error_report(result)
    assert rep['prior_source'] == 'urdf'
    assert np.all(np.array(rep['rms_online_error_Nm']) < np.array(rep['rms_prior_error_Nm']))
    held = rep['heldout']
    assert np.all(np.array(held['nmse_model']) < np.array(held['nmse_prior']))
    # the final model against the true inverse dynamics at the held-out inputs
    n = 3
    X = result.inputs[result.heldout['start_index']:]
    truth = robot_logs.true_torque(robot_logs.ARM3, X[:, :n], X[:, n:2 * n], X[:, 2 * n:])
    model = result.component.learner.predict(X[:, :n], X[:, n:2 * n], X[:, 2 * n:])[0]
    p = result.component.learner.prior  # the a-priori URDF model (theta0 if it was identified)
    prior = p.torques(X, p.theta0) if getattr(p, 'adaptive', False) else p(X)
    assert np.all(np.sqrt(np.mean((model - truth)**2, axis=0))
                  < 0.5 * np.sqrt(np.mean((prior - truth)**2, axis=0)))


def test_heldout_retraining_reproduces_the_online_state(arm3_replays):
    """The frozen copy's first prediction is the online prediction of that sample."""
    result = arm3_replays['apriori']
    cut = result.heldout['start_index']
    held, online = result.heldout['prediction'], result.online_prediction[cut:]
    assert np.allclose(held[0], online[0], rtol=1e-12, atol=1e-12)  # batch vs single predict
    assert np.max(np.abs(held[-1] - online[-1])) > 1e-4  # frozen: no later learning


def test_nmse_against_a_direct_computation():
    rng = np.random.default_rng(3)
    y = rng.normal(2.0, 3.0, (500, 2))
    p = y + rng.normal(0, 0.5, y.shape)
    got = nmse(p, y)
    want = np.mean((p - y)**2, axis=0) / np.var(y, axis=0)
    assert np.allclose(got, want)
    assert nmse(np.zeros((3, 1)), np.ones((3, 1))) == [None]  # constant target: undefined


def test_joint_subset_by_name_equals_the_columns_of_the_full_replay(arm3_log, arm3_replays):
    path, _ = arm3_log
    sub = replay(path, _arm3_config(), topic=ARM_TOPIC, prior='none',
                 joints=['wrist', 'shoulder'], holdout_fraction=0)
    full = arm3_replays['none']
    assert sub.component.joint_names == ['wrist', 'shoulder']
    assert np.allclose(sub.efforts, full.efforts[:, [2, 0]], rtol=0, atol=1e-12)
    q = sub.inputs[:, :2]
    assert np.allclose(q, full.inputs[:, [2, 0]], rtol=0, atol=1e-12)


def test_urdf_joints_missing_from_the_log_are_named(arm3_log, tmp_path):
    path, _ = arm3_log
    other = tmp_path / 'other.urdf'
    other.write_text(robot_logs.ARM3.read_text().replace('"elbow"', '"knee"'))
    with pytest.raises(ValueError, match=r"\['knee'\].*not in the log.*'elbow'"):
        replay(path, topic=ARM_TOPIC, urdf=other)
    with pytest.raises(ValueError, match=r'joint_1.*not in the log.*--prior none'):
        replay(path, topic=ARM_TOPIC)  # default Puma prior: joint_1..6


def test_cli_lists_the_jointstate_topics_when_the_topic_is_absent(
        two_arm_bag, tmp_path, capsys):
    path, streams = two_arm_bag
    assert main(['replay', str(path), '--out', str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert '\n' not in err and 'Traceback' not in err
    for topic, (_names, sim) in streams.items():
        assert f'{topic} ({len(sim["t_ns"])} messages)' in err


def test_seven_joint_topic_with_trailing_bytes_learns_like_the_clean_copy(two_arm_bag,
                                                                          tmp_path, capsys):
    path, streams = two_arm_bag
    code = main(['replay', str(path), '--topic', RIGHT, '--prior', 'none',
                 '--out', str(tmp_path / 'rp')])
    assert code == 0
    report = json.loads((tmp_path / 'rp' / 'replay.json').read_text())
    n_msgs = len(streams[RIGHT][1]['t_ns'])
    assert report['reading']['fallback_decoded'] == {RIGHT: n_msgs}
    assert report['messages'][RIGHT] == n_msgs
    assert report['joint_names'] == [f'right_arm_joint_{i + 1}' for i in range(7)]
    clean = tmp_path / 'clean.mcap'
    robot_logs.write_joint_states(clean, {RIGHT: streams[RIGHT]})
    result = replay(clean, topic=RIGHT, prior='none', holdout_fraction=0)
    assert report['rms_online_error_Nm'] == error_report(result)['rms_online_error_Nm']
    assert np.all(np.array(report['rms_online_error_Nm']) < np.array(report['rms_effort_Nm']))
    assert 'decoded by mcap_ros2' in capsys.readouterr().out


def test_an_empty_effort_topic_is_an_error_naming_it(two_arm_bag, capsys):
    path, _ = two_arm_bag
    topic = '/robot/left_gripper/joint_states'
    with pytest.raises(ValueError, match=f'{topic}: .*no effort'):
        replay(path, topic=topic, prior='none')


@pytest.mark.parametrize('keep', [0.6, 0.1, 200])
def test_cli_on_truncated_logs(arm3_log, tmp_path, capsys, caplog, keep):
    """A cut file yields what it holds with one warning; nothing learnable: one-line error."""
    path, _ = arm3_log
    data = path.read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:keep if isinstance(keep, int) else int(keep * len(data))])
    with caplog.at_level(logging.WARNING, logger='inverse_dynamics_learner.recording'):
        code = main(['replay', str(cut), '--topic', ARM_TOPIC, '--prior', 'none',
                     '--joints', ','.join(ARM_NAMES), '--out', str(tmp_path / 'rp')])
    warnings = [r for r in caplog.records if r.name == 'inverse_dynamics_learner.recording']
    assert len(warnings) == 1 and 'truncated' in warnings[0].getMessage()
    err = capsys.readouterr().err.strip()
    if keep == 0.6:
        assert code == 0
        report = json.loads((tmp_path / 'rp' / 'replay.json').read_text())
        assert report['reading']['truncated_files'] == [str(cut)]
        assert 0.4 * 12 < report['log_seconds'] < 0.7 * 12
    else:
        assert code == 2 and '\n' not in err and 'Traceback' not in err
        assert f'no {ARM_TOPIC} messages' in err or 'no usable samples' in err


@pytest.mark.parametrize('content', [b'', b'garbage' * 100, b'%YAML 1.2\nnot: mcap\n'])
def test_cli_on_empty_garbage_and_non_mcap_files(tmp_path, capsys, content):
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(content)
    assert main(['replay', str(bad), '--out', str(tmp_path / 'rp')]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith('invdyn replay: error:') and str(bad) in err
    assert '\n' not in err and 'Traceback' not in err


def test_cli_on_a_real_rosbag2_bag_without_jointstate(tmp_path, capsys):
    if not REAL_BAGS.is_dir():
        pytest.skip(f'real rosbag2 test bags not found at {REAL_BAGS.resolve()} '
                    '(CI has shared/ beside the clone)')
    assert main(['replay', str(REAL_BAGS / 'talker'), '--out', str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert 'JointState topics in the log: none' in err
    assert '/rosout' in err and '/topic' in err and '\n' not in err
