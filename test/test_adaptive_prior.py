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
Tests of ``AdaptiveRigidBodyPrior`` and its use by the learners, against independent truth.

The truth is ``RigidBodyPrior`` (Pinocchio RNEA plus the friction law) of the *true* Puma 560,
the prior starts from the 10 %-wrong a-priori model; identifiability is checked on predictions
at held-out states (base parameters are not unique, so theta itself is not compared).
"""

from __future__ import annotations

from inverse_dynamics_learner import sogp_kernels
from inverse_dynamics_learner.adaptive_prior import AdaptiveRigidBodyPrior
from inverse_dynamics_learner.learner import SogpLearner
from inverse_dynamics_learner.model_io import load_learner, save_learner
from inverse_dynamics_learner.prior_only import PriorOnlyLearner
from inverse_dynamics_learner.priors import ModelJointFriction, RigidBodyPrior
import numpy as np
import pinocchio as pin
import pytest
from sim_node.friction import FrictionModel
from sim_node.puma560 import build_model, default_puma560, perturbed_parameters

N = 6


def _priors(mode: str = 'full') -> tuple[RigidBodyPrior, RigidBodyPrior]:
    """(truth, a-priori model): the true Puma 560 and the 10 %-wrong one (seed 1)."""
    true_p = default_puma560()
    apriori = perturbed_parameters(true_p, seed=1, rel_error=0.1, scope='full')
    truth = RigidBodyPrior(build_model(true_p), 'full',
                           friction=FrictionModel.from_parameters(true_p, 0.05))
    if mode == 'gravity':
        return truth, RigidBodyPrior(build_model(apriori), 'gravity')
    return truth, RigidBodyPrior(build_model(apriori), 'full',
                                 friction=FrictionModel.from_parameters(apriori, 0.05))


def _states(rng: np.random.Generator, count: int) -> np.ndarray:
    """Random rows [q, qd, qdd] (count, 18): rad, rad/s, rad/s²."""
    return np.hstack([rng.uniform(-2.5, 2.5, (count, N)), rng.uniform(-1.5, 1.5, (count, N)),
                      rng.uniform(-4, 4, (count, N))])


def test_zero_data_equals_the_rigid_body_prior() -> None:
    _, base = _priors()
    prior = AdaptiveRigidBodyPrior.from_prior(base)
    X = _states(np.random.default_rng(0), 40)
    ref = base(X)
    assert np.allclose(prior(X), ref, rtol=1e-12, atol=1e-11 * np.abs(ref).max())
    assert prior.n_params == 10 * N + 4 * N


def test_zero_data_urdf_friction_prior_and_gravity_at_rest() -> None:
    _, full = _priors()
    urdf_like = RigidBodyPrior(full.model, 'full',
                               friction=ModelJointFriction(full.model, velocity_scale=0.05))
    X = _states(np.random.default_rng(1), 20)
    assert np.allclose(AdaptiveRigidBodyPrior.from_prior(urdf_like)(X), urdf_like(X),
                       rtol=1e-12, atol=1e-10)
    _, grav = _priors('gravity')
    g = AdaptiveRigidBodyPrior.from_prior(grav)
    X[:, N:] = 0.0  # at rest the gravity-mode prior is G(q) of the model
    assert np.allclose(g(X), grav(X), rtol=1e-12, atol=1e-10)
    assert not np.allclose(g(_states(np.random.default_rng(2), 5)),
                           grav(_states(np.random.default_rng(2), 5)))  # moving: not G(q)


def test_custom_friction_is_refused() -> None:
    model = build_model(default_puma560())
    prior = RigidBodyPrior(model, 'full', friction=lambda QD: 3.0 * QD ** 3)
    with pytest.raises(ValueError, match='friction'):
        AdaptiveRigidBodyPrior.from_prior(prior)


@pytest.mark.parametrize('mode', ['full', 'gravity'])
def test_exact_data_identifies_the_true_dynamics(mode: str) -> None:
    truth, base = _priors(mode)
    prior = AdaptiveRigidBodyPrior.from_prior(base, noise_std=1e-7, stiction_velocity=0.0)
    rng = np.random.default_rng(3)
    X = _states(rng, 1500)
    prior.update(X, truth(X))
    prior.adopt()
    Xh = _states(rng, 200)  # held-out states
    ref = truth(Xh)
    before = np.abs(base(Xh) - ref).max()
    err = np.abs(prior(Xh) - ref).max()
    assert before > 1.0  # the a-priori model is really wrong (N·m)
    assert err < 1e-8 * np.abs(ref).max()


def test_covariance_stays_symmetric_positive_definite() -> None:
    truth, base = _priors()
    prior = AdaptiveRigidBodyPrior.from_prior(base, noise_std=1e-3)
    rng = np.random.default_rng(4)
    for _ in range(20):
        X = _states(rng, 200)
        prior.update(X, truth(X) + rng.normal(0, 1e-3, (200, N)))
    cov = prior.covariance()
    assert np.allclose(cov, cov.T, rtol=0, atol=1e-12 * np.abs(cov).max())
    assert np.linalg.eigvalsh(0.5 * (cov + cov.T)).min() > 0
    # the information only grows: Λ − I is positive semi-definite (to rounding of Λ's scale)
    ev = np.linalg.eigvalsh(prior.info - np.eye(prior.n_params))
    assert ev.min() > -1e-14 * ev.max()
    assert np.all(np.abs(np.diag(prior.sqrt_info[:, :-1])) >= 1.0)


def test_rows_of_joints_at_rest_are_not_learned() -> None:
    truth, base = _priors()
    rng = np.random.default_rng(5)
    X = _states(rng, 30)
    X[:, N:2 * N] = np.sign(X[:, N:2 * N]) * (0.1 + np.abs(X[:, N:2 * N]))  # all moving
    X[:10, N + 2] = 0.005  # joint 3 below the stiction velocity in the first 10 rows
    tau = truth(X)
    a = AdaptiveRigidBodyPrior.from_prior(base, stiction_velocity=0.02)
    b = AdaptiveRigidBodyPrior.from_prior(base, stiction_velocity=0.02)
    wild = tau.copy()
    wild[:10, 2] += 1e3  # set-valued labels at rest: anything goes, nothing may change
    assert a.update(X, tau) == b.update(X, wild) == 30 * N - 10
    assert np.array_equal(a.get_state_arrays()['sqrt_info'], b.get_state_arrays()['sqrt_info'])
    assert a.n_rejected.tolist() == [0, 0, 10, 0, 0, 0]
    c = AdaptiveRigidBodyPrior.from_prior(base, stiction_velocity=0.02)
    c.update(X, tau + np.where(np.arange(30)[:, None] < 10, 0.0, 1.0))  # moving rows count
    assert not np.array_equal(a.estimate(), c.estimate())


def test_bad_input_raises_and_leaves_the_state_unchanged() -> None:
    truth, base = _priors()
    prior = AdaptiveRigidBodyPrior.from_prior(base)
    X = _states(np.random.default_rng(6), 5)
    prior.update(X, truth(X))
    before = {k: v.copy() for k, v in prior.get_state_arrays().items()}
    bad_x = X.copy()
    bad_x[2, 7] = np.nan
    with pytest.raises(ValueError, match='X'):
        prior.update(bad_x, truth(X))
    bad_t = truth(X)
    bad_t[1, 0] = np.inf
    with pytest.raises(ValueError, match='tau'):
        prior.update(X, bad_t)
    with pytest.raises(ValueError, match='tau'):
        prior.update(X, truth(X)[:, :3])
    for k, v in prior.get_state_arrays().items():
        assert np.array_equal(v, before[k])
    with pytest.raises(ValueError, match='sqrt_info'):
        zero = np.zeros((prior.n_params, prior.n_params + 1))
        prior.set_state_arrays({**before, 'sqrt_info': zero})
    for k, v in prior.get_state_arrays().items():
        assert np.array_equal(v, before[k])


def test_prior_only_learner_with_adaptive_prior_learns_the_truth() -> None:
    truth, base = _priors()
    learner = PriorOnlyLearner(N, AdaptiveRigidBodyPrior.from_prior(
        base, noise_std=1e-7, stiction_velocity=0.0))
    rng = np.random.default_rng(7)
    X = _states(rng, 600)
    T = truth(X)
    for x, t in zip(X, T, strict=True):
        learner.observe(x[:N], x[N:2 * N], x[2 * N:], t)
    learner.tick()
    Xh = _states(rng, 50)
    tau, _ = learner.predict(Xh[:, :N], Xh[:, N:2 * N], Xh[:, 2 * N:])
    assert np.abs(tau - truth(Xh)).max() < 1e-6


def _trained_learner(refresh: int = 100, count: int = 700) -> tuple[SogpLearner, np.ndarray]:
    truth, base = _priors()
    prior = AdaptiveRigidBodyPrior.from_prior(base, noise_std=0.05, stiction_velocity=0.0)
    learner = SogpLearner(N, prior, max_basis=20, replay_size=300,
                          rebuild_updates_per_tick=50, prior_refresh_samples=refresh,
                          compiled=False)
    rng = np.random.default_rng(8)
    X = _states(rng, count)
    T = truth(X) + rng.normal(0, 0.05, (count, N))
    for x, t in zip(X, T, strict=True):
        learner.observe(x[:N], x[N:2 * N], x[2 * N:], t)
        learner.tick()
    return learner, _states(rng, 60)


def test_learner_refreshes_the_prior_and_keeps_residuals_consistent() -> None:
    truth, base = _priors()
    learner, Xh = _trained_learner()
    assert learner.n_prior_refreshes >= 2
    assert not np.array_equal(learner.prior.theta, learner.prior.theta0)
    # every stored residual is against the prior that is served: recompute from raw samples
    ids = learner._replay_ids()
    rows = ids % learner.replay_size
    X = learner._rb_x[rows]
    R = learner._replay_residuals(rows, ids, None)
    assert np.allclose(R, learner._rb_t[rows] - learner.prior(X), atol=1e-9)
    Z, Rw, wid, _ = learner._window_arrays()
    in_buffer = wid >= ids[0]
    Xw = learner.scaling.inverse(Z[in_buffer, :3 * N])
    raw = learner._rb_t[wid[in_buffer] % learner.replay_size]
    assert np.allclose(Rw[in_buffer], raw - learner.prior(Xw), atol=1e-9)
    # and the identified prior generalises: far better than the a-priori model at new states
    tau, _ = learner.predict(Xh[:, :N], Xh[:, N:2 * N], Xh[:, 2 * N:])
    ref = truth(Xh)
    assert np.sqrt(np.mean((tau - ref) ** 2)) < 0.1 * np.sqrt(np.mean((base(Xh) - ref) ** 2))


def test_save_load_round_trip_with_adaptive_prior(tmp_path) -> None:
    learner, Xh = _trained_learner(refresh=150, count=400)
    path = save_learner(learner, tmp_path / 'm.npz')
    loaded = load_learner(path)  # the prior is rebuilt from the file, with its state
    assert isinstance(loaded.prior, AdaptiveRigidBodyPrior)
    assert np.array_equal(loaded.prior.theta, learner.prior.theta)
    assert np.array_equal(loaded.prior.sqrt_info, learner.prior.get_state_arrays()['sqrt_info'])
    a = learner.predict(Xh[:, :N], Xh[:, N:2 * N], Xh[:, 2 * N:])
    b = loaded.predict(Xh[:, :N], Xh[:, N:2 * N], Xh[:, 2 * N:])
    assert np.allclose(a[0], b[0], rtol=0, atol=1e-10)
    assert np.allclose(a[1], b[1], rtol=0, atol=1e-10)
    assert loaded.n_prior_refreshes == learner.n_prior_refreshes
    # the raw replay samples come back from the inputs and the served prior
    ids = learner._replay_ids()
    rows = ids % learner.replay_size
    assert np.allclose(loaded._rb_t[rows], learner._rb_t[rows], atol=1e-9)
    other = AdaptiveRigidBodyPrior.from_prior(_priors('gravity')[1])
    with pytest.raises(ValueError, match='prior'):
        load_learner(path, prior=other)


def test_regressor_matches_pinocchio_rnea_with_armature() -> None:
    model = build_model(default_puma560())  # independent: rnea includes the armature
    prior = AdaptiveRigidBodyPrior.from_prior(RigidBodyPrior(model, 'full'))
    data = model.createData()
    X = _states(np.random.default_rng(9), 5)
    Y = prior.regressor(X)
    for i in range(5):
        ref = pin.rnea(model, data, X[i, :N], X[i, N:2 * N], X[i, 2 * N:])
        assert np.allclose(Y[i] @ prior.theta0, ref, rtol=1e-12, atol=1e-10)


needs_numba = pytest.mark.skipif(not sogp_kernels.AVAILABLE, reason='numba not importable')


def _pair(base: RigidBodyPrior, **kw) -> tuple[AdaptiveRigidBodyPrior, AdaptiveRigidBodyPrior]:
    """(compiled Givens fold, scipy QR reference) priors from the same a-priori model."""
    a = AdaptiveRigidBodyPrior.from_prior(base, **kw)
    b = AdaptiveRigidBodyPrior.from_prior(base, **kw)
    a.compiled, b.compiled = True, False
    return a, b


@needs_numba
def test_compiled_fold_agrees_with_the_scipy_reference() -> None:
    truth, base = _priors()
    fast, ref = _pair(base, noise_std=0.5)
    rng = np.random.default_rng(11)
    for size in (1, 1, 3, 37, 1, 200, 5):  # single samples and batches, folds at any point
        X = _states(rng, size)
        X[:, N] *= rng.uniform(0, 1) > 0.5  # now and then joint 1 at rest (rows skipped)
        T = truth(X) + rng.normal(0, 0.5, (size, N))
        assert fast.update(X, T) == ref.update(X, T)
    np.testing.assert_array_equal(fast.n_rows, ref.n_rows)
    np.testing.assert_array_equal(fast.n_rejected, ref.n_rejected)
    e_ref = ref.estimate()
    np.testing.assert_allclose(fast.estimate(), e_ref, rtol=0, atol=1e-10 * np.abs(e_ref).max())
    np.testing.assert_allclose(fast.info, ref.info, rtol=0, atol=1e-10 * np.abs(ref.info).max())
    # [R | z] is unique up to the sign of each row
    Rf, Rr = fast.sqrt_info, ref.sqrt_info
    sign = np.sign(np.diag(Rf[:, :-1])) * np.sign(np.diag(Rr[:, :-1]))
    np.testing.assert_allclose(Rf, sign[:, None] * Rr, rtol=0, atol=1e-10 * np.abs(Rr).max())
    cov = ref.covariance()
    np.testing.assert_allclose(fast.covariance(), cov, rtol=0, atol=1e-10 * np.abs(cov).max())


@needs_numba
@pytest.mark.parametrize('compiled', [True, False])
def test_estimate_equals_the_normal_equations(compiled: bool) -> None:
    """Well-conditioned data: θ̂ = θ0 + S(I + AᵀA)⁻¹Aᵀb from the Gram matrix (closed form)."""
    truth, base = _priors()
    prior = AdaptiveRigidBodyPrior.from_prior(base, noise_std=2.0, stiction_velocity=0.1)
    prior.compiled = compiled
    rng = np.random.default_rng(12)
    X = _states(rng, 300)
    T = truth(X) + rng.normal(0, 2.0, (300, N))
    for k in range(0, 300, 7):
        prior.update(X[k:k + 7], T[k:k + 7])
    Y = prior.regressor(X)  # (300, N, p)
    keep = np.abs(X[:, N:2 * N]) >= 0.1
    A = (Y * prior.theta_std)[keep] / 2.0
    b = (T - Y @ prior.theta0)[keep] / 2.0
    phi = np.linalg.solve(np.eye(prior.n_params) + A.T @ A, A.T @ b)
    expected = prior.theta0 + prior.theta_std * phi
    np.testing.assert_allclose(prior.estimate(), expected, rtol=0,
                               atol=1e-10 * np.abs(expected).max())


@needs_numba
@pytest.mark.parametrize('robot', ['puma', 'sample'])
def test_compiled_dynamics_equal_pinocchio_for_any_theta(robot: str) -> None:
    """Compiled regressor = Pinocchio's; compiled τ(θ) = Pinocchio regressor · θ for any θ."""
    if robot == 'puma':
        _, base = _priors()
    else:  # RX / RY / RZ joints and a branching-free chain of another robot
        base = RigidBodyPrior(pin.buildSampleModelManipulator(), 'full')
    fast, ref = _pair(base)
    assert fast._chain is not None
    rng = np.random.default_rng(13)
    X = _states(rng, 25)
    Y = ref.regressor(X)  # Pinocchio's computeJointTorqueRegressor + the joint columns
    np.testing.assert_allclose(fast.regressor(X), Y, rtol=0, atol=1e-12 * np.abs(Y).max())
    p = fast.n_params
    th = fast.theta0 * rng.uniform(0.5, 1.5, p) + rng.normal(0, 0.05, p)
    th[0] = -0.7  # an unphysical (negative) mass is still linear algebra
    massless = th.copy()
    massless[10:14] = 0.0  # body 2 without mass and first moment
    odd = th.copy()
    odd[10] = 0.0  # a first moment without mass
    for theta in (fast.theta0, th, massless, odd):
        expected = Y @ theta
        got = fast.torques(X, theta)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12 * np.abs(expected).max())
        np.testing.assert_array_equal(ref.torques(X, theta), expected)  # reference path
    fast.adopt(th)
    np.testing.assert_allclose(fast(X[3]), Y[3:4] @ th, rtol=0, atol=1e-10)
    rnea = base(X)  # the a-priori model: Pinocchio's RNEA (with armature) + its friction
    got = fast.torques(X, fast.theta0)
    np.testing.assert_allclose(got, rnea, rtol=0, atol=1e-10 * np.abs(rnea).max())


def test_evaluate_and_update_is_the_serving_torques_then_update() -> None:
    truth, base = _priors()
    a = AdaptiveRigidBodyPrior.from_prior(base)
    b = AdaptiveRigidBodyPrior.from_prior(base)
    rng = np.random.default_rng(14)
    X0 = _states(rng, 50)
    for p in (a, b):
        p.update(X0, truth(X0))
        p.adopt()
    X = _states(rng, 3)
    T = truth(X)
    np.testing.assert_array_equal(a.evaluate_and_update(X, T), b.regressor(X) @ b.theta)
    b.update(X, T)
    np.testing.assert_array_equal(a.sqrt_info, b.sqrt_info)
    np.testing.assert_array_equal(a.n_rows, b.n_rows)
    with pytest.raises(ValueError, match='tau'):
        a.evaluate_and_update(X, T[:, :2])
