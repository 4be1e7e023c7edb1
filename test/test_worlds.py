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


"""Worlds (realistic, ideal), ``invdyn run --world``, the held-out motion and its report."""

from __future__ import annotations

import json
import os
from pathlib import Path

from inverse_dynamics_learner.params import load_config
import numpy as np
import pytest
from sim_node.cli import load_run_config, main
from sim_node.puma560 import build_model, default_puma560, RigidBodyDynamics
from sim_node.run_job import run_closed_loop
from sim_node.scenario import build_closed_loop, SCHEMAS
from sim_node.trajectories import heldout_joint_trajectory
from sim_node.worlds import (
    override_strings,
    world_config,
    world_name,
    world_overrides,
    WORLDS,
    write_world_file,
)

REPO = Path(__file__).resolve().parents[1]
SHORT = ['controller.asterisk.n_rays=2', 'invdyn.plots=false', 'invdyn.progress=false',
         'invdyn.record=false']


def test_worlds_are_realistic_defaults_and_ideal_overrides():
    assert WORLDS == ('realistic', 'ideal')
    assert world_overrides('realistic') == {}
    assert world_config('realistic') == load_config(None, SCHEMAS)
    ideal = world_config('ideal')
    defaults = load_config(None, SCHEMAS)
    same = set()
    for key, value in world_overrides('ideal').items():
        node, name = key.split('.', 1)
        assert ideal[node][name] == value
        if defaults[node][name] == value:
            same.add(key)
    # the optional imperfections are off by default, and the ideal world pins them off
    assert same == {'puma_sim.payload_mass', 'puma_sim.stamp_jitter',
                    'puma_sim.drop_probability'}
    with pytest.raises(ValueError, match='world must be one of'):
        world_overrides('perfect')


def test_ideal_params_file_equals_the_world_overrides(tmp_path: Path):
    assert load_config(REPO / 'config' / 'ideal.yaml', SCHEMAS) == world_config('ideal'), \
        'regenerate with: python -m sim_node.worlds ideal config/ideal.yaml'
    # the file lists every parameter, as generated (a missing line loads as its default, so
    # the comparison above cannot see it)
    expected = write_world_file('ideal', str(tmp_path / 'ideal.yaml'))
    assert (REPO / 'config' / 'ideal.yaml').read_text(encoding='utf-8') == expected, \
        'regenerate with: python -m sim_node.worlds ideal config/ideal.yaml'


def test_world_name_recognises_the_worlds_and_custom_mixes():
    assert world_name(world_config('realistic')) == 'realistic'
    assert world_name(world_config('ideal')) == 'ideal'
    assert world_name(load_run_config(None, ['learner.learner=none'])) == 'realistic'
    mixed = load_run_config(None, override_strings('ideal') + ['puma_sim.encoder_counts=500'])
    assert world_name(mixed) == 'custom'


def test_cli_world_then_set_wins_and_report_names_the_world(tmp_path, capsys):
    base = ['run', '--learner', 'none', '--duration', '1.7', '--quiet']
    for s in SHORT:
        base += ['--set', s]
    assert main(base + ['--world', 'ideal', '--out', str(tmp_path / 'i')]) == 0
    report = json.loads((tmp_path / 'i' / 'report.json').read_text())
    assert report['world'] == 'ideal'
    assert report['config']['puma_sim']['encoder_counts'] == 0.0
    assert 'RMS error (deg), ideal' in capsys.readouterr().err
    assert main(base + ['--world', 'ideal', '--set', 'puma_sim.encoder_counts=500',
                        '--out', str(tmp_path / 'c')]) == 0
    report = json.loads((tmp_path / 'c' / 'report.json').read_text())
    assert report['world'] == 'custom'
    assert report['config']['puma_sim']['encoder_counts'] == 500.0
    assert report['config']['puma_sim']['velocity_source'] == 'true'   # still the ideal's
    assert main(base + ['--out', str(tmp_path / 'r')]) == 0
    assert json.loads((tmp_path / 'r' / 'report.json').read_text())['world'] == 'realistic'


def test_heldout_motion_starts_at_rest_and_stays_within_limits_and_torques():
    params = default_puma560()
    model = build_model(params)
    q0 = np.array([0.0, 0.8, -3.0, 0.1, 0.7, 0.0])
    traj = heldout_joint_trajectory(q0, model.lowerPositionLimit, model.upperPositionLimit,
                                    12.8, seed=3)
    np.testing.assert_array_equal(traj.q[0], q0)
    np.testing.assert_allclose(traj.qd[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(traj.qdd[0], 0.0, atol=1e-12)
    assert traj.period >= 12.8
    assert np.all(traj.q >= model.lowerPositionLimit)
    assert np.all(traj.q <= model.upperPositionLimit)
    # consistent derivatives (finite differences of the tabulated samples)
    dt = traj.dt
    np.testing.assert_allclose(np.gradient(traj.q, dt, axis=0)[1:-1], traj.qd[1:-1], atol=2e-3)
    np.testing.assert_allclose(np.gradient(traj.qd, dt, axis=0)[1:-1], traj.qdd[1:-1],
                               atol=2e-2)
    # it moves every joint, not an asterisk, and stays below the effort limits
    assert np.all(np.ptp(traj.q, axis=0) > 0.1)
    rbd = RigidBodyDynamics(model)
    tau = np.array([rbd.rnea(q, qd, qdd) for q, qd, qdd in
                    zip(traj.q[::20], traj.qd[::20], traj.qdd[::20], strict=True)])
    assert np.all(np.abs(tau) < 0.8 * params.effort_limits)
    other = heldout_joint_trajectory(q0, model.lowerPositionLimit, model.upperPositionLimit,
                                     12.8, seed=4)
    assert not np.allclose(other.q, traj.q)


def test_begin_heldout_switches_at_the_next_cycle_boundary_with_learning_off():
    loop = build_closed_loop(load_run_config(None, SHORT))
    period_ns = int(round(loop.trajectory.period * 1e9))
    for _ in range(700):
        loop.runner.step()
    assert loop.learner.learning_enabled
    start = loop.begin_heldout(loop.runner.now_ns, 0.5, seed=2)
    assert start == period_ns and not loop.learner.learning_enabled
    for k in range(700, 1300):
        loop.runner.step()
        t_ns = k * 1_000_000
        want = loop.heldout.q[(t_ns - start) // 1_000_000] if t_ns >= start \
            else loop.trajectory.q[k % loop.trajectory.n_samples]
        np.testing.assert_array_equal(loop.controller.last_desired, want)
    with pytest.raises(ValueError, match='already'):
        loop.begin_heldout(loop.runner.now_ns, 0.5)


def test_run_reports_the_heldout_part_separately(tmp_path):
    config = load_run_config(None, SHORT + ['invdyn.duration=1.7', 'learner.learner=none',
                                            'invdyn.heldout_duration=0.8',
                                            'invdyn.heldout_seed=5'])
    report = run_closed_loop(config, tmp_path, stream=open(os.devnull, 'w'))
    held = report['heldout']
    assert held['trajectory_seed'] == 5 and held['duration_s'] == 0.8
    assert held['start_s'] == pytest.approx(3.2)          # next 1.6 s cycle boundary
    assert held['seconds_played'] == pytest.approx(0.8)
    assert len(held['rms_error_deg']) == 6
    assert held['rms_error_deg_mean'] == pytest.approx(np.mean(held['rms_error_deg']))
    assert report['simulated_seconds'] == pytest.approx(4.0)
    # the training cycles are only the 1.7 s before the held-out part: one 1.6 s cycle
    assert len(report['rms_error_deg']['per_cycle']) == 1
    assert 'held-out, learning off' in report['table']
    assert run_closed_loop(load_run_config(None, SHORT + ['invdyn.duration=1.7',
                                                          'learner.learner=none']),
                           tmp_path / 'n', stream=open(os.devnull, 'w'))['heldout'] is None
