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


"""Tests of the SogpLearner facade: prior, learning the residual, adaptation, validation."""

from __future__ import annotations

from inverse_dynamics_learner.learner import SogpLearner
from inverse_dynamics_learner.nlml import negative_log_marginal_likelihood
from inverse_dynamics_learner.priors import RigidBodyPrior, ZeroPrior
import numpy as np
import pinocchio as pin
import pytest

N_J = 2


def _prior(X):
    return np.column_stack([3.0 * np.sin(X[:, 0]), 2.0 * np.cos(X[:, 0] + X[:, 1])])


def _truth(Q, QD, QDD):
    X = np.hstack([Q, QD, QDD])
    g = np.column_stack(
        [0.5 * QD[:, 0] + 0.3 * QDD[:, 0] * np.cos(Q[:, 1]), 0.4 * np.tanh(3.0 * QD[:, 1])]
    )
    return _prior(X) + g


def _traj(t):
    Q = np.column_stack([np.sin(0.7 * t) + 0.3 * np.sin(2.1 * t), np.cos(0.5 * t)])
    QD = np.column_stack([0.7 * np.cos(0.7 * t) + 0.63 * np.cos(2.1 * t), -0.5 * np.sin(0.5 * t)])
    QDD = np.column_stack(
        [-0.49 * np.sin(0.7 * t) - 1.323 * np.sin(2.1 * t), -0.25 * np.cos(0.5 * t)]
    )
    return Q, QD, QDD


def _data(n, seed=0, dt=0.01):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    Q, QD, QDD = _traj(t)
    T = _truth(Q, QD, QDD) + 0.05 * rng.normal(size=(n, N_J))
    tt = rng.uniform(0, n * dt, 200)
    Qt, QDt, QDDt = _traj(tt)
    return (Q, QD, QDD, T), (Qt, QDt, QDDt, _truth(Qt, QDt, QDDt))


def _rmse(learner, test):
    Qt, QDt, QDDt, Tt = test
    m, _ = learner.predict(Qt, QDt, QDDt)
    return float(np.sqrt(np.mean((m - Tt) ** 2)))


def test_prediction_without_data_is_the_prior():
    model = pin.buildSampleModelManipulator()
    prior = RigidBodyPrior(model, 'full')
    learner = SogpLearner(6, prior, amplitude=4.0)
    rng = np.random.default_rng(0)
    Q, QD, QDD = (rng.normal(size=(7, 6)) for _ in range(3))
    tau, std = learner.predict(Q, QD, QDD)
    np.testing.assert_array_equal(tau, prior(np.hstack([Q, QD, QDD])))
    np.testing.assert_allclose(std, 2.0)  # sqrt of the amplitude: no data, full uncertainty
    tau1, std1 = learner.predict(Q[0], QD[0], QDD[0])
    np.testing.assert_array_equal(tau1, tau[0])
    np.testing.assert_array_equal(learner.predict_mean(Q[0], QD[0], QDD[0]), tau[0])


def test_learns_the_residual_of_the_prior():
    (Q, QD, QDD, T), test = _data(3000)
    learner = SogpLearner(N_J, _prior, adapt_hyperparameters=False, length_scale=1.0,
                          amplitude=0.5, noise=0.0025)
    prior_err = float(np.sqrt(np.mean((_prior(np.hstack(test[:3])) - test[3]) ** 2)))
    for i in range(len(T)):
        learner.observe(Q[i], QD[i], QDD[i], T[i])
    err = _rmse(learner, test)
    assert err < 0.35 * prior_err, (err, prior_err)
    assert np.all(learner.gp.basis_size <= learner.max_basis)
    tau, std = learner.predict(*test[:3])
    tau_m = learner.predict_mean(*test[:3])
    np.testing.assert_allclose(tau_m, tau, rtol=1e-12, atol=1e-12)
    assert np.all(std >= 0) and np.all(std < np.sqrt(0.5))
    one, one_std = learner.predict(test[0][3], test[1][3], test[2][3])
    np.testing.assert_allclose(one, tau[3], rtol=1e-9)
    np.testing.assert_allclose(one_std, std[3], rtol=1e-6)


def test_hyperparameter_adaptation_from_a_poor_guess_and_swaps_do_not_spike():
    # three laps over the same 10 s of trajectory; the test set covers those 10 s
    rng = np.random.default_rng(1)
    t = np.tile(np.arange(1000) * 0.01, 3)
    Q, QD, QDD = _traj(t)
    T = _truth(Q, QD, QDD) + 0.05 * rng.normal(size=(len(t), N_J))
    Qt, QDt, QDDt = _traj(rng.uniform(0, 10, 200))
    test = (Qt, QDt, QDDt, _truth(Qt, QDt, QDDt))
    poor = {'length_scale': 0.05, 'amplitude': 0.01, 'noise': 1.0}
    learner = SogpLearner(N_J, _prior, tick_mode='all', **poor)
    fixed = SogpLearner(N_J, _prior, adapt_hyperparameters=False, **poor)
    jumps = []
    for i in range(len(T)):
        learner.observe(Q[i], QD[i], QDD[i], T[i])
        fixed.observe(Q[i], QD[i], QDD[i], T[i])
        before = _rmse(learner, test)
        swaps = learner.n_swaps.sum()
        learner.tick()
        if learner.n_swaps.sum() > swaps and i >= 1000:  # test region visited once
            jumps.append(_rmse(learner, test) - (1.1 * before + 0.01))
    # stated tolerance: right after a swap the RMSE is at most 10 % + 0.01 N·m above the RMSE
    # just before it (the prior's RMSE here is 0.35 N·m)
    assert len(jumps) >= 20
    assert max(jumps) <= 0.0, max(jumps)
    err, err_fixed = _rmse(learner, test), _rmse(fixed, test)
    assert err < 0.5 * err_fixed, (err, err_fixed)
    # the NLML on a fixed data set is lower at the adapted hyperparameters than at the guess
    X = np.hstack([Q, QD, QDD])[:1000:5]
    R = (T - _prior(np.hstack([Q, QD, QDD])))[:1000:5]
    Z = learner.gp_inputs(X)
    for j in range(N_J):
        guess = np.r_[fixed.kernels[j].log_params, np.log(fixed.noise[j])]
        adapted = np.r_[learner.kernels[j].log_params, np.log(learner.noise[j])]
        f0, _ = negative_log_marginal_likelihood(guess, Z, R[:, j], 'ard')
        f1, _ = negative_log_marginal_likelihood(adapted, Z, R[:, j], 'ard')
        assert f1 < f0 - 10.0, (j, f0, f1)
    diag = learner.diagnostics()
    assert diag['joint1_swaps'] >= 1 and diag['samples'] == len(T)


def test_round_robin_tick_advances_one_joint_per_tick():
    (Q, QD, QDD, T), _ = _data(100)
    learner = SogpLearner(N_J, _prior, adapter_options={'min_buffer': 5})
    for i in range(50):
        learner.observe(Q[i], QD[i], QDD[i], T[i])
    learner.tick()
    steps = [a.n_steps for a in learner._adapters]
    assert steps == [1, 0]
    learner.tick()
    assert [a.n_steps for a in learner._adapters] == [1, 1]


def test_split_evaluations_bound_a_tick_to_one_nlml_phase_and_still_adapt(nlml_phases):
    # learning at 1 kHz: a tick per sample, each tick at most one phase of one NLML evaluation
    count = nlml_phases
    (Q, QD, QDD, T), test = _data(1500, seed=5)
    options = {'length_scale': 5.0, 'amplitude': 0.01, 'noise': 1.0, 'replay_size': 0}
    split = SogpLearner(N_J, _prior, adapter_options={'split_evaluations': True}, **options)
    fixed = SogpLearner(N_J, _prior, adapt_hyperparameters=False, **options)
    per_tick = []
    for i in range(len(T)):
        split.observe(Q[i], QD[i], QDD[i], T[i])
        fixed.observe(Q[i], QD[i], QDD[i], T[i])
        before = count['phases']
        split.tick()
        per_tick.append(count['phases'] - before)
    assert max(per_tick) == 1
    assert sum(per_tick) >= 4 * sum(a.n_evaluations for a in split._adapters)
    assert all(a.n_accepted >= 1 for a in split._adapters)
    assert all(a._objective is None or a._objective.n_ahead_missed == 0
               for a in split._adapters)
    assert _rmse(split, test) < 0.5 * _rmse(fixed, test)


def test_split_evaluations_from_the_config():
    from inverse_dynamics_learner.learner_config import build_learner, LEARNER_SCHEMA

    prior = ZeroPrior(6)
    for flag in (False, True):
        params = dict(LEARNER_SCHEMA.defaults(), **{'sogp.split_evaluations': flag})
        learner = build_learner(params, prior)
        assert [a.split_evaluations for a in learner._adapters] == [flag] * 6


def test_fit_initial_hyperparameters_from_babbling():
    (Q, QD, QDD, T), test = _data(2000, seed=2)
    fitted = SogpLearner(N_J, _prior, adapt_hyperparameters=False, length_scale=0.05,
                         amplitude=0.01, noise=1.0)
    fitted.fit_initial_hyperparameters(Q[:600], QD[:600], QDD[:600], T[:600], max_points=200)
    assert fitted.n_observed == 0
    assert not np.allclose(fitted.scaling.scale, 1.0)  # scaling set from the batch
    default = SogpLearner(N_J, _prior, adapt_hyperparameters=False, length_scale=0.05,
                          amplitude=0.01, noise=1.0)
    for i in range(2000):
        fitted.observe(Q[i], QD[i], QDD[i], T[i])
        default.observe(Q[i], QD[i], QDD[i], T[i])
    err, err_default = _rmse(fitted, test), _rmse(default, test)
    assert err < 0.5 * err_default, (err, err_default)


def _coulomb_data(n, seed):
    # one joint whose residual has a Coulomb step at qd = 0 (tanh scale 0.02 rad/s, ±1 N·m)
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.01
    Q = np.column_stack([0.5 * np.sin(0.9 * t)])
    QD = np.column_stack([0.45 * np.cos(0.9 * t)])
    QDD = np.column_stack([-0.405 * np.sin(0.9 * t)])
    T = np.tanh(QD / 0.02) + 0.3 * QD + 0.01 * rng.normal(size=(n, 1))
    return Q, QD, QDD, T


def test_friction_features_learn_a_coulomb_step():
    Q, QD, QDD, T = _coulomb_data(3000, seed=3)
    zero = ZeroPrior(1)
    common = {'adapt_hyperparameters': False, 'amplitude': 1.0, 'noise': 1e-3}
    plain = SogpLearner(1, zero, friction_features=0.0, **common)
    feat = SogpLearner(1, zero, friction_features=0.1, **common)
    assert plain.n_gp_inputs == 3 and feat.n_gp_inputs == 4
    for i in range(len(T)):
        plain.observe(Q[i], QD[i], QDD[i], T[i])
        feat.observe(Q[i], QD[i], QDD[i], T[i])
    Qt, QDt, QDDt, _ = _coulomb_data(700, seed=4)
    Tt = np.tanh(QDt / 0.02) + 0.3 * QDt  # noise-free truth
    err_plain = float(np.sqrt(np.mean((plain.predict_mean(Qt, QDt, QDDt) - Tt) ** 2)))
    err_feat = float(np.sqrt(np.mean((feat.predict_mean(Qt, QDt, QDDt) - Tt) ** 2)))
    assert err_feat < 0.5 * err_plain, (err_feat, err_plain)
    # the feature is tanh(qd/v) appended to the scaled input
    X = np.hstack([Qt[:3], QDt[:3], QDDt[:3]])
    np.testing.assert_allclose(feat.gp_inputs(X)[:, 3], np.tanh(QDt[:3, 0] / 0.1))


def test_state_with_other_friction_features_loads_into_a_default_learner():
    (Q, QD, QDD, T), test = _data(200)
    old = SogpLearner(N_J, _prior, friction_features=0.0)  # as saved before the features
    for i in range(200):
        old.observe(Q[i], QD[i], QDD[i], T[i])
        old.tick()
    arrays = old.get_state_arrays()
    arrays.pop('friction_features')  # files of the earlier format do not have the entry
    new = SogpLearner(N_J, _prior)
    assert new.friction_features > 0
    new.set_state_arrays(arrays)
    assert new.friction_features == 0.0 and new.n_gp_inputs == 3 * N_J
    np.testing.assert_array_equal(new.predict(*test[:3])[0], old.predict(*test[:3])[0])
    bad = old.get_state_arrays()
    bad['friction_features'] = np.array([0.1])  # claims features, arrays have none
    before = _snapshot(new)
    with pytest.raises(ValueError, match='GP inputs'):
        new.set_state_arrays(bad)
    after = _snapshot(new)
    for k in before:
        np.testing.assert_array_equal(before[k], after[k], err_msg=k)


def test_reset_forgets_data_keeps_hyperparameters():
    (Q, QD, QDD, T), test = _data(300)
    learner = SogpLearner(N_J, _prior, adapt_hyperparameters=False)
    for i in range(300):
        learner.observe(Q[i], QD[i], QDD[i], T[i])
    lp = [k.log_params for k in learner.kernels]
    learner.reset()
    assert learner.n_observed == 0 and np.all(learner.gp.basis_size == 0)
    np.testing.assert_array_equal(learner.predict(*test[:3])[0], _prior(np.hstack(test[:3])))
    for a, b in zip(lp, learner.kernels, strict=True):
        np.testing.assert_array_equal(a, b.log_params)


def _snapshot(learner):
    return {k: v.copy() for k, v in learner.get_state_arrays().items()}


@pytest.mark.parametrize(
    'args,word',
    [
        ((np.zeros(3), np.zeros(2), np.zeros(2), np.zeros(2)), 'q must have shape'),
        ((np.zeros(2), np.array([0.0, np.nan]), np.zeros(2), np.zeros(2)), 'qd must be finite'),
        ((np.zeros(2), np.zeros(2), np.array([np.inf, 0]), np.zeros(2)), 'qdd must be finite'),
        ((np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(3)), 'tau must have shape'),
        ((np.zeros(2), np.zeros(2), np.zeros(2), np.array([1.0, np.nan])), 'tau must be finite'),
        ((np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((2, 2)), np.zeros(2)), 'for observe'),
    ],
)
def test_bad_observation_raises_and_leaves_state_unchanged(args, word):
    (Q, QD, QDD, T), _ = _data(60)
    learner = SogpLearner(N_J, _prior)
    for i in range(60):
        learner.observe(Q[i], QD[i], QDD[i], T[i])
        learner.tick()
    before = _snapshot(learner)
    with pytest.raises(ValueError, match=word):
        learner.observe(*args)
    after = _snapshot(learner)
    assert before.keys() == after.keys()
    for k in before:
        np.testing.assert_array_equal(before[k], after[k], err_msg=k)


@pytest.mark.parametrize(
    'kwargs,word',
    [
        ({'noise': -0.1}, 'noise'),
        ({'noise': [0.1, 0.1, 0.1]}, 'noise'),
        ({'amplitude': 0.0}, 'amplitude'),
        ({'kernel': 'matern'}, 'kernel'),
        ({'tick_mode': 'sometimes'}, 'tick_mode'),
        ({'prior': 'rnea'}, 'prior'),
        ({'window': -1}, 'window'),
        ({'max_basis': 0}, 'max_basis'),
        ({'length_scale': np.nan}, 'length_scale'),
        ({'friction_features': -0.1}, 'friction_features'),
        ({'min_noise_ratio': np.inf}, 'min_noise_ratio'),
    ],
)
def test_bad_construction_arguments(kwargs, word):
    args = {'n_joints': N_J, 'prior': _prior, **kwargs}
    with pytest.raises(ValueError, match=word):
        SogpLearner(**args)


def test_bad_predict_inputs():
    learner = SogpLearner(N_J, _prior)
    with pytest.raises(ValueError, match='same shape'):
        learner.predict(np.zeros((3, 2)), np.zeros((2, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match='q must be finite'):
        learner.predict(np.array([np.nan, 0.0]), np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match='prior returned shape'):
        SogpLearner(N_J, lambda X: np.zeros((len(X), 3))).predict(
            np.zeros(2), np.zeros(2), np.zeros(2)
        )


# ---------------------------------------------------------------- swaps on the replay buffer
def _stream_pair(n_samples, **kwargs):
    """Two identical learners fed the same stream (one is the reference that never swaps)."""
    (Q, QD, QDD, T), test = _data(n_samples, seed=5)
    opts = {'adapt_hyperparameters': False, 'length_scale': 1.0, 'amplitude': 0.5, 'noise': 0.0025}
    opts.update(kwargs)
    a, b = SogpLearner(N_J, _prior, **opts), SogpLearner(N_J, _prior, **opts)
    for i in range(n_samples):
        a.observe(Q[i], QD[i], QDD[i], T[i])
        b.observe(Q[i], QD[i], QDD[i], T[i])
    return a, b, test, _data(400, seed=6)[0]


def _relative_change(a, b, test):
    pa, pb = a.predict_mean(*test[:3]), b.predict_mean(*test[:3])
    prior = _prior(np.hstack(test[:3]))
    # relative RMS of the change of the learned correction (the part the swap rebuilds)
    return np.sqrt(np.mean((pa - pb) ** 2, axis=0) / np.mean((pb - prior) ** 2, axis=0))


def _finish_builds(a, b, more, serving_unchanged=True):
    """Tick a (and b) while feeding both new samples until a's rebuilds are swapped in."""
    Q, QD, QDD, T = more
    i = 0
    while a.builds_pending:
        pending = a.builds_pending
        before = b.predict_mean(*[x[:5] for x in (Q, QD, QDD)])[:, pending]
        now = a.predict_mean(*[x[:5] for x in (Q, QD, QDD)])[:, pending]
        if serving_unchanged:  # the old model serves (and learns like b) until swapped
            np.testing.assert_array_equal(now, before)
        a.observe(Q[i], QD[i], QDD[i], T[i])
        b.observe(Q[i], QD[i], QDD[i], T[i])
        a.tick()
        b.tick()
        i += 1
        assert i < len(T), 'rebuild never finished'
    return i


def test_accepted_runs_with_unchanged_hyperparameters_keep_the_predictions():
    # a run accepted at (nearly) the model's own hyperparameters must not re-roll the sparse
    # basis: the old rebuild (BVs + 50-sample window, no threshold) moved the predictions a lot
    results = {}
    for name, opts in {'new': {}, 'old': {'replay_size': 0, 'swap_threshold': 0.0}}.items():
        a, b, test, more = _stream_pair(2000, **opts)
        a.adapt_hyperparameters = True
        for j, ad in enumerate(a._adapters):
            current = np.r_[a.kernels[j].log_params, np.log(a.noise[j])]
            ad.step = lambda c=current: c + 0.05  # "accepted" at 0.05 log units from the model
        for _ in range(2 * N_J):
            a.tick()
        _finish_builds(a, b, more)
        results[name] = _relative_change(a, b, test)
    assert np.all(results['new'] < 0.01), results
    assert np.all(results['old'] > 0.05), results


def test_swap_to_new_hyperparameters_rebuilds_on_the_replay_buffer():
    # a model trained with H1 and swapped to H2 must predict as well as one trained with H2 from
    # the start; the rebuild is spread over ticks and the old model serves until it is ready
    h2 = {'length_scale': 1.5, 'amplitude': 0.3, 'noise': 0.004}
    scratch = _stream_pair(3000, **h2)[0]
    rmse = {}
    for name, opts in {'replay': {'replay_size': 1000, 'rebuild_updates_per_tick': 100},
                       'old': {'replay_size': 0}}.items():
        a, b, test, more = _stream_pair(3000, **opts)
        for j in range(N_J):
            a._install(j, scratch.kernels[j], float(scratch.noise[j]))
        ticks = _finish_builds(a, b, more)
        if name == 'replay':
            # both joints are built together: one vectorised update per buffered sample
            assert 1000 / 100 <= ticks <= 1000 / 100 + 3  # bounded work per tick
            assert np.all(a.n_swaps == 1)
        rmse[name] = _rmse(a, test)
    ref = _rmse(scratch, test)
    assert rmse['replay'] < 1.1 * ref, (rmse, ref)
    assert rmse['old'] > 1.15 * rmse['replay'], (rmse, ref)


def test_a_definiteness_failure_is_repaired_without_changing_the_mean():
    a, b, test, more = _stream_pair(1500)
    gp = a.gp
    idx = np.flatnonzero(gp._active[1])
    gp._C[1][np.ix_(idx, idx)] += 10.0 * np.eye(idx.size)  # C no longer negative semi-definite
    i0 = np.flatnonzero(gp._active[0])
    gp._Q[0][np.ix_(i0, i0)] -= 1e3 * np.eye(i0.size)  # Q no longer positive definite
    assert not gp.check_health()
    assert gp.check_health()  # repaired
    assert np.all(_relative_change(a, b, test) < 0.01)
    _, var = gp.predict(a.gp_inputs(np.hstack(test[:3])))
    assert np.all(var >= 0) and np.all(var <= gp._amp + 1e-12)
    # Q is the inverse Gram matrix of the BVs again
    Kq = a.kernels[0](gp.basis(0)[0], gp.basis(0)[0])
    P = gp.posterior(0)
    np.testing.assert_allclose(P['Q'] @ Kq, np.eye(len(Kq)), atol=1e-6)
    # the earlier recovery (rebuild from the <= 35 stored BVs) loses much more
    c, d, _, _ = _stream_pair(1500)
    c.gp._rebuild_one(1, None, None, 'test', log=False)
    assert _relative_change(c, d, test)[1] > 0.05
    # the check during an update (negative predictive variance) takes the same repair
    a2, b2, _, _ = _stream_pair(1500)
    a2.gp._C[0][np.ix_(i0, i0)] -= 100.0 * np.eye(i0.size)  # posterior variance < 0
    Q, QD, QDD, T = more
    for m in (a2, b2):
        m.observe(Q[0], QD[0], QDD[0], T[0])
    assert a2.gp.n_repairs >= 1
    assert np.all(_relative_change(a2, b2, test) < 0.01)


def test_an_unrepairable_output_is_rebuilt_on_the_replay_buffer(monkeypatch):
    a, b, test, more = _stream_pair(2000, replay_size=1500, rebuild_updates_per_tick=500)
    monkeypatch.setattr(a.gp, '_repair_one', lambda j, reason: False)
    idx = np.flatnonzero(a.gp._active[1])
    a.gp._C[1][np.ix_(idx, idx)] += 10.0 * np.eye(idx.size)
    assert not a.gp.check_health()
    assert a.builds_pending == [1]  # rebuilt from the BVs at once, then on the buffer
    _finish_builds(a, b, more, serving_unchanged=False)
    assert a.n_swaps[1] == 1
    assert _rmse(a, test) < 1.1 * _rmse(b, test)  # as good as the model that never failed


def test_replay_buffer_is_saved_and_loaded(tmp_path):
    from inverse_dynamics_learner import model_io

    a, _, test, _ = _stream_pair(1200, replay_size=1000)
    path = model_io.save_learner(a, tmp_path / 'm.npz')
    loaded = model_io.load_learner(path, prior=_prior, allow_prior_change=True)
    assert loaded.replay_size == 1000
    np.testing.assert_array_equal(loaded.predict_mean(*test[:3]), a.predict_mean(*test[:3]))
    # the loaded buffer rebuilds the same model as the original one
    for m in (a, loaded):
        m.rebuild_updates_per_tick = 10_000
        m.rebuild()
        m.tick()
    np.testing.assert_allclose(loaded.predict_mean(*test[:3]), a.predict_mean(*test[:3]),
                               rtol=1e-12, atol=1e-12)


# ---------------------------------------------------------------- noise
@pytest.mark.parametrize('label_std', [0.05, 0.3])
def test_adapted_noise_tracks_the_label_noise(label_std):
    # white label noise of known std on the residual; the adapted σ_n within a factor 2 of it
    rng = np.random.default_rng(7)
    t = np.tile(np.arange(1000) * 0.01, 2)
    Q, QD, QDD = _traj(t)
    T = _truth(Q, QD, QDD) + label_std * rng.normal(size=(len(t), N_J))
    learner = SogpLearner(N_J, _prior, tick_mode='all', noise=0.01)
    for i in range(len(T)):
        learner.observe(Q[i], QD[i], QDD[i], T[i])
        learner.tick()
    sigma = np.sqrt(learner.noise)
    assert np.all(sigma > label_std / 2) and np.all(sigma < 2 * label_std), (sigma, label_std)


def test_far_from_data_the_prediction_is_the_prior_and_noise_is_not_chased():
    (Q, QD, QDD, _), test = _data(1500)
    rng = np.random.default_rng(8)
    X = np.hstack([Q, QD, QDD])
    # targets = prior + pure white noise: there is nothing to learn
    T = _prior(X) + 0.5 * rng.normal(size=(len(Q), N_J))
    learner = SogpLearner(N_J, _prior, adapt_hyperparameters=False, noise=0.25, amplitude=0.5)
    for i in range(len(T)):
        learner.observe(Q[i], QD[i], QDD[i], T[i])
    correction = learner.predict_mean(*test[:3]) - _prior(np.hstack(test[:3]))
    # a GP whose σ_n matches the noise averages it away: |correction| << noise std 0.5 N·m
    assert np.sqrt(np.mean(correction**2)) < 0.1
    far = [x[:3] + 50.0 for x in test[:3]]
    tau, std = learner.predict(*far)
    np.testing.assert_allclose(tau, _prior(np.hstack(far)), atol=1e-12)
    np.testing.assert_allclose(std, np.sqrt(0.5), rtol=1e-9)  # back to the prior's uncertainty
