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

"""Stuck joints: a sample's label of a joint that does not move is not learned (stick-slip)."""

from __future__ import annotations

from inverse_dynamics_learner.kernels import make_kernel
from inverse_dynamics_learner.learner import SogpLearner
from inverse_dynamics_learner.model_io import load_learner, save_learner
from inverse_dynamics_learner.priors import ZeroPrior
from inverse_dynamics_learner.sogp import SparseOnlineGP
import numpy as np

V_S, H = 0.01, 0.04


def _data(n=600, seed=0):
    """Joint 1 dwells at rest (stuck, set-valued labels), joint 2 always moves."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.01
    Q = np.column_stack([np.sin(0.8 * t), 0.5 * np.cos(0.6 * t)])
    QD = np.column_stack([0.8 * np.cos(0.8 * t), -0.3 * np.sin(0.6 * t) + 0.5])
    QDD = np.column_stack([-0.64 * np.sin(0.8 * t), -0.18 * np.cos(0.6 * t)])
    stuck = (np.arange(n) // 50) % 3 == 0  # a third of the time at rest
    QD[stuck, 0] = rng.uniform(-0.3, 0.3, stuck.sum()) * V_S
    QDD[stuck, 0] = 0.0
    T = np.column_stack([np.sin(Q[:, 0]) + 0.5 * QD[:, 0], 0.3 * Q[:, 1] + 0.2 * QD[:, 1]])
    T[stuck, 0] += rng.uniform(-2.0, 2.0, stuck.sum())  # anything inside the breakaway band
    return Q, QD, QDD, T, stuck


def _learner(**kw):
    return SogpLearner(2, ZeroPrior(2), adapt_hyperparameters=False, noise=0.01,
                       stuck_velocity=V_S, stuck_horizon=H, **kw)


def _reference(learner, Z, y):
    """Independent single-output SOGP with joint's kernel and noise, fed the rows given."""
    gp = SparseOnlineGP(make_kernel('ard', Z.shape[1]), 0.01, Z.shape[1], learner.max_basis,
                        learner.gp.tolerance, learner.gp.duplicate_tolerance)
    for z, v in zip(Z, y, strict=True):
        gp.observe(z, v)
    return gp


def test_stuck_rule_is_the_velocity_bound_over_the_horizon():
    learner = _learner()
    qd = np.array([0.005, 0.005, 0.02, -0.004])
    qdd = np.array([0.0, 0.2, 0.0, -0.1])
    # |qd| + |qdd|·h: 0.005, 0.013, 0.02, 0.008 against 0.01
    got = np.r_[learner.learned_joints(qd[:2], qdd[:2]), learner.learned_joints(qd[2:], qdd[2:])]
    np.testing.assert_array_equal(got, [False, True, True, False])
    off = SogpLearner(2, stuck_velocity=0.0)
    assert off.learned_joints(np.zeros(2), np.zeros(2)).all()


def test_stuck_labels_are_skipped_per_joint_only():
    Q, QD, QDD, T, stuck = _data()
    learner = _learner()
    for i in range(len(T)):
        learner.observe(Q[i], QD[i], QDD[i], T[i])
    Z = learner.gp_inputs(np.hstack([Q, QD, QDD]))
    ref1 = _reference(learner, Z[~stuck], T[~stuck, 0])  # joint 1 without its stuck labels
    ref2 = _reference(learner, Z, T[:, 1])  # joint 2 learns every sample
    m, _ = learner.predict(Q, QD, QDD)
    np.testing.assert_allclose(m[:, 0], ref1.predict(Z)[0], atol=1e-8)
    np.testing.assert_allclose(m[:, 1], ref2.predict(Z)[0], atol=1e-8)
    assert learner.diagnostics()['joint1_stuck_labels'] == stuck.sum()
    assert learner.diagnostics()['joint2_stuck_labels'] == 0
    # the garbage labels would have hurt: learning them moves joint 1 away from the truth
    plain = SogpLearner(2, ZeroPrior(2), adapt_hyperparameters=False, noise=0.01,
                        stuck_velocity=0.0)
    for i in range(len(T)):
        plain.observe(Q[i], QD[i], QDD[i], T[i])
    truth = np.sin(Q[:, 0]) + 0.5 * QD[:, 0]
    err_skip = np.sqrt(np.mean((m[~stuck, 0] - truth[~stuck]) ** 2))
    err_plain = np.sqrt(np.mean((plain.predict(Q, QD, QDD)[0][~stuck, 0] - truth[~stuck]) ** 2))
    assert err_skip < 0.5 * err_plain


def test_rebuild_and_hyperparameter_buffer_leave_stuck_labels_out(tmp_path):
    Q, QD, QDD, T, stuck = _data()
    learner = _learner(replay_size=5000)
    for i in range(len(T)):
        learner.observe(Q[i], QD[i], QDD[i], T[i])
    before = learner.predict(Q, QD, QDD)[0]
    learner.rebuild()
    while learner.builds_pending:
        learner.tick()
    np.testing.assert_allclose(learner.predict(Q, QD, QDD)[0], before, atol=1e-8)
    # the optimiser's data for joint 1 holds no stuck label: every target is a clean one
    Z = learner.gp_inputs(np.hstack([Q, QD, QDD]))
    clean = {tuple(np.round(z, 12)) for z in Z[~stuck]}
    Xb, _ = learner._buffer(0)
    assert all(tuple(np.round(x, 12)) in clean for x in Xb)
    # and the mask survives saving and loading: a rebuild after loading gives the same model
    path = tmp_path / 'm.npz'
    save_learner(learner, path)
    loaded = load_learner(path, ZeroPrior(2))
    assert loaded.stuck_velocity == V_S
    loaded.rebuild()
    while loaded.builds_pending:
        loaded.tick()
    np.testing.assert_allclose(loaded.predict(Q, QD, QDD)[0], before, atol=1e-8)
