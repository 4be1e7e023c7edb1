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
Test ``invdyn replay`` against the runner itself (the independent truth: the online learner).

One short closed-loop run (3 s, recorded to MCAP) is shared by the module. Replaying its MCAP
must rebuild the runner's learner bit for bit and produce the recorded /feedforward payloads;
a copy of the log with the joints of every message permuted must give the same learner.
"""

import io
import json

from inverse_dynamics_learner import ros_messages as rm
from inverse_dynamics_learner.model_io import load_learner
from inverse_dynamics_learner.recording import McapRecorder, read_messages
import numpy as np
import pytest
from sim_node import run_job
from sim_node.cli import load_run_config, main
from sim_node.replay import embedded_config, replay, replay_config, windowed_rms

DURATION = 3.0
TOPICS = {'/joint_states': (rm.JOINT_STATE, 'sensor_data'),
          '/reference': (rm.JOINT_TRAJECTORY, 'reliable')}


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    """Run the closed loop for 3 s; return (out dir, the runner's LearnerComponent)."""
    out = tmp_path_factory.mktemp('run')
    captured = {}
    original = run_job.build_closed_loop

    def capture(config, recorder=None):
        captured['loop'] = original(config, recorder=recorder)
        return captured['loop']

    # std guard off: the random probes lie far from 3 s of data, where the guard leaves the
    # prior alone, and the learned model would not show in them
    config = load_run_config(None, [f'invdyn.duration={DURATION}', 'invdyn.plots=false',
                                    'invdyn.progress=false', 'learner.sogp.std_guard=0'])
    mp = pytest.MonkeyPatch()
    mp.setattr(run_job, 'build_closed_loop', capture)
    try:
        run_job.run_closed_loop(config, out, stream=io.StringIO())
    finally:
        mp.undo()
    return out, captured['loop'].learner


def _probe():
    rng = np.random.default_rng(7)
    return rng.uniform(-1.5, 1.5, (40, 6)), rng.normal(0, 1, (40, 6)), rng.normal(0, 3, (40, 6))


def _efforts(msg, names):
    return rm.parse_joint_trajectory(msg, names, require=('efforts',)).efforts


def test_replay_reproduces_the_runners_learner_bit_for_bit(run):
    out, online = run
    result = replay(out / 'run.mcap')
    assert result.config_source == 'mcap' and result.prior_source == 'simulation'
    lc = result.component
    assert lc.samples_learned == online.samples_learned > 250
    assert lc.ticks == online.ticks == int(DURATION * 100)
    q, qd, qdd = _probe()
    a, b = online.learner.predict(q, qd, qdd), lc.learner.predict(q, qd, qdd)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert online.learner.diagnostics() == lc.learner.diagnostics()
    recorded = [(t, m) for _, _, t, m in read_messages(out / 'run.mcap', ['/feedforward'])]
    assert len(recorded) == len(result.feedforward) == online.feedforward_published
    names = lc.joint_names
    for (t_rec, m_rec), (t_rep, m_rep) in zip(recorded, result.feedforward, strict=True):
        assert t_rec == t_rep
        assert rm.time_to_ns(m_rec.header.stamp) == rm.time_to_ns(m_rep.header.stamp)
        assert np.array_equal(_efforts(m_rec, names), _efforts(m_rep, names))


def test_a_different_learner_config_changes_the_model(run):
    """The bit-identity above is not vacuous: another max_basis gives another model."""
    out, online = run
    config, source = replay_config(out / 'run.mcap', overrides=['learner.sogp.max_basis=5'])
    assert config['learner']['sogp.max_basis'] == 5
    lc = replay(out / 'run.mcap', config, source).component
    q, qd, qdd = _probe()
    assert not np.array_equal(online.learner.predict(q, qd, qdd)[0],
                              lc.learner.predict(q, qd, qdd)[0])


def _shuffled_copy(src, dst, perm):
    """Rewrite /joint_states and /reference of ``src`` with the joints in order ``perm``."""
    with McapRecorder(dst, TOPICS) as rec:
        for topic, _type, t, msg in read_messages(src, list(TOPICS)):
            if topic == '/joint_states':
                new = rm.joint_state(rm.time_to_ns(msg.header.stamp),
                                     [msg.name[i] for i in perm], msg.position[perm],
                                     msg.velocity[perm], msg.effort[perm])
            else:
                ref = rm.parse_joint_trajectory(msg, msg.joint_names,
                                                require=('positions', 'velocities',
                                                         'accelerations'))
                new = rm.joint_trajectory(
                    ref.stamp_ns, [msg.joint_names[i] for i in perm],
                    ref.times_from_start_ns, ref.positions[:, perm], ref.velocities[:, perm],
                    ref.accelerations[:, perm])
            rec.write(topic, new, t)


def test_shuffled_joint_order_gives_the_same_result(run, tmp_path):
    out, online = run
    perm = np.array([3, 0, 5, 1, 4, 2])
    _shuffled_copy(out / 'run.mcap', tmp_path / 'shuffled.mcap', perm)
    first = next(read_messages(tmp_path / 'shuffled.mcap', ['/joint_states'])).msg
    assert list(first.name) == [f'joint_{i + 1}' for i in perm]
    config, source = replay_config(out / 'run.mcap')  # the copy has no embedded config
    assert embedded_config(tmp_path / 'shuffled.mcap') is None
    ordered = replay(out / 'run.mcap', config, source)
    shuffled = replay(tmp_path / 'shuffled.mcap', config, source)
    q, qd, qdd = _probe()
    a = ordered.component.learner.predict(q, qd, qdd)
    b = shuffled.component.learner.predict(q, qd, qdd)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert np.array_equal(ordered.online_prediction, shuffled.online_prediction)
    assert np.array_equal(ordered.efforts, shuffled.efforts)
    assert len(shuffled.feedforward) == len(ordered.feedforward)


def test_cli_writes_report_plot_and_a_loadable_model(run, tmp_path, capsys):
    out, online = run
    code = main(['replay', str(out / 'run.mcap'), '--out', str(tmp_path / 'rp'),
                 '--model-out', str(tmp_path / 'm.npz')])
    assert code == 0
    report = json.loads((tmp_path / 'rp' / 'replay.json').read_text())
    assert (tmp_path / 'rp' / 'replay.png').stat().st_size > 10_000
    assert report['samples_learned'] == online.samples_learned
    # learning helps: the final model beats the a-priori model on the big joints
    assert np.all(np.array(report['rms_final_model_error_Nm'][:3])
                  < np.array(report['rms_prior_error_Nm'][:3]))
    model = load_learner(tmp_path / 'm.npz', prior=online.learner.prior)
    q, qd, qdd = _probe()
    assert np.allclose(model.predict(q, qd, qdd)[0], online.learner.predict(q, qd, qdd)[0],
                       rtol=0, atol=1e-9)
    assert 'final model' in capsys.readouterr().out


def test_cli_reports_a_missing_log(tmp_path, capsys):
    assert main(['replay', str(tmp_path / 'none.mcap'), '--out', str(tmp_path)]) == 2
    assert 'none.mcap' in capsys.readouterr().err


def test_windowed_rms_against_a_direct_computation():
    t = np.array([0.1, 0.5, 0.9, 1.2, 2.5, 2.7])
    err = np.arange(12.0).reshape(6, 2)
    starts, rms = windowed_rms(t, err)
    assert np.array_equal(starts, [0.0, 1.0, 2.0])
    assert np.allclose(rms[0], np.sqrt(np.mean(err[:3]**2, axis=0)))
    assert np.allclose(rms[1], np.abs(err[3]))
    assert np.allclose(rms[2], np.sqrt(np.mean(err[4:]**2, axis=0)))
    with pytest.raises(ValueError, match='window_s'):
        windowed_rms(t, err, 0.0)
