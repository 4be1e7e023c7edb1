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


"""Tests of saving and loading a SogpLearner (.npz, no pickle, atomic, versioned)."""

from __future__ import annotations

import json
import os

from inverse_dynamics_learner import model_io
from inverse_dynamics_learner.learner import SogpLearner
from inverse_dynamics_learner.model_io import load_learner, save_learner
from inverse_dynamics_learner.priors import RigidBodyPrior
import numpy as np
import pinocchio as pin
import pytest


def _stream(n_samples, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n_samples) * 0.01
    Q = np.sin(np.outer(t, np.linspace(0.3, 0.9, 6)) + np.arange(6))
    QD = np.cos(np.outer(t, np.linspace(0.3, 0.9, 6)) + np.arange(6))
    QDD = rng.normal(0, 0.5, (n_samples, 6))
    return Q, QD, QDD


@pytest.fixture(scope='module')
def trained():
    model = pin.buildSampleModelManipulator()
    prior = RigidBodyPrior(model, 'gravity')
    truth = RigidBodyPrior(model, 'full')
    learner = SogpLearner(6, prior, max_basis=20, adapter_options={'min_buffer': 5})
    Q, QD, QDD = _stream(400)
    T = truth(np.hstack([Q, QD, QDD]))
    for i in range(400):
        learner.observe(Q[i], QD[i], QDD[i], T[i])
        learner.tick()
    return learner, (Q, QD, QDD, T)


def test_save_load_gives_bit_identical_predictions(trained, tmp_path):
    learner, (Q, QD, QDD, _) = trained
    path = save_learner(learner, tmp_path / 'model.npz')
    loaded = load_learner(path)  # prior rebuilt from the embedded Pinocchio model
    with np.load(path, allow_pickle=False) as z:  # readable without pickle
        assert 'metadata' in z.files and z['metadata'].dtype.kind == 'U'
    for a, b in ((loaded.predict(Q, QD, QDD)), (learner.predict(Q, QD, QDD))), (
        (loaded.predict(Q[5], QD[5], QDD[5]), learner.predict(Q[5], QD[5], QDD[5]))
    ):
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_array_equal(loaded.predict_mean(Q[7], QD[7], QDD[7]),
                                  learner.predict_mean(Q[7], QD[7], QDD[7]))
    assert loaded.diagnostics()['samples'] == learner.diagnostics()['samples']
    assert loaded.get_config() == learner.get_config()
    assert [f.name for f in tmp_path.iterdir()] == ['model.npz']  # no temp file left behind


def test_loaded_learner_continues_like_the_original(trained, tmp_path):
    learner, (Q, QD, QDD, T) = trained
    learner.adapt_hyperparameters = False
    try:
        save_learner(learner, tmp_path / 'm.npz')
        loaded = load_learner(tmp_path / 'm.npz')
        rng = np.random.default_rng(9)
        for _ in range(30):
            i = rng.integers(0, len(T))
            q, qd, qdd = Q[i] + 0.05, QD[i], QDD[i]
            learner.observe(q, qd, qdd, T[i])
            loaded.observe(q, qd, qdd, T[i])
        np.testing.assert_array_equal(
            loaded.predict(Q, QD, QDD)[0], learner.predict(Q, QD, QDD)[0]
        )
    finally:
        learner.adapt_hyperparameters = True


def test_truncated_and_corrupt_files_fail_clearly(trained, tmp_path):
    learner, _ = trained
    path = save_learner(learner, tmp_path / 'model.npz')
    data = path.read_bytes()
    short = tmp_path / 'short.npz'
    short.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match='truncated or corrupt'):
        load_learner(short)
    flipped = bytearray(data)
    mid = len(data) // 3
    # invert a block inside the array data (zeroing it could hit bytes that are zero already)
    flipped[mid:mid + 64] = bytes(b ^ 0xFF for b in flipped[mid:mid + 64])
    bad = tmp_path / 'bad.npz'
    bad.write_bytes(bytes(flipped))
    with pytest.raises(ValueError, match='truncated or corrupt'):
        load_learner(bad)
    other = tmp_path / 'other.npz'
    np.savez(other, x=np.zeros(3))
    with pytest.raises(ValueError, match='not a model file'):
        load_learner(other)


def _rewrite(path, out, change_meta=None, drop=None):
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays['metadata']))
    if change_meta:
        change_meta(meta)
    arrays['metadata'] = np.array(json.dumps(meta))
    if drop:
        arrays.pop(drop)
    np.savez(out, **arrays)


def test_other_format_version_and_inconsistent_state_are_rejected(trained, tmp_path):
    learner, _ = trained
    path = save_learner(learner, tmp_path / 'model.npz')
    v2 = tmp_path / 'v2.npz'
    _rewrite(path, v2, lambda m: m.update(format_version=model_io.FORMAT_VERSION + 1))
    with pytest.raises(ValueError, match='format version'):
        load_learner(v2)
    missing = tmp_path / 'missing.npz'
    _rewrite(path, missing, drop='gp_Q')
    with pytest.raises(ValueError, match="gp_Q|'Q'"):
        load_learner(missing)
    wrong_basis = tmp_path / 'basis.npz'
    _rewrite(path, wrong_basis, lambda m: m['config'].update(max_basis=10))
    with pytest.raises(ValueError, match='inconsistent model state'):
        load_learner(wrong_basis)


def test_non_serialisable_prior_must_be_passed_again(tmp_path):
    def prior(X):
        return np.zeros((len(X), 2))

    learner = SogpLearner(2, prior)
    learner.observe(np.ones(2), np.zeros(2), np.zeros(2), np.array([1.0, -1.0]))
    path = save_learner(learner, tmp_path / 'custom.npz')
    with pytest.raises(ValueError, match='pass it again'):
        load_learner(path)
    loaded = load_learner(path, prior=prior)
    x = (np.ones(2), np.zeros(2), np.zeros(2))
    np.testing.assert_array_equal(loaded.predict(*x)[0], learner.predict(*x)[0])


def test_failed_write_keeps_the_old_file(trained, tmp_path, monkeypatch):
    learner, _ = trained
    path = save_learner(learner, tmp_path / 'model.npz')
    old = path.read_bytes()

    def boom(*args, **kwargs):
        raise OSError('disk full')

    monkeypatch.setattr(model_io.np, 'savez', boom)
    with pytest.raises(OSError, match='disk full'):
        save_learner(learner, path)
    assert path.read_bytes() == old
    assert sorted(os.listdir(tmp_path)) == ['model.npz']
    with pytest.raises(ValueError, match='SogpLearner'):
        save_learner(object(), tmp_path / 'x.npz')
