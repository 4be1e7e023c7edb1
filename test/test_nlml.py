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


"""Tests for inverse_dynamics_learner.nlml against a dense formula and finite differences."""

from __future__ import annotations

from inverse_dynamics_learner import sogp_kernels
from inverse_dynamics_learner.kernels import pairwise_sq_dists
from inverse_dynamics_learner.nlml import (
    LogNormalPrior,
    n_log_params,
    negative_log_marginal_likelihood,
    NLMLObjective,
    NotPositiveDefiniteError,
)
import numpy as np
import pytest


def _dense_nlml(lp: np.ndarray, X: np.ndarray, y: np.ndarray, kernel_type: str) -> float:
    """½ yᵀK⁻¹y + ½ log|K| + N/2 log 2π with K built by broadcasting (independent truth)."""
    theta = np.exp(lp)
    w = theta[1] if kernel_type == 'se' else theta[1:-1]
    D = (X[:, None, :] - X[None, :, :]) ** 2
    K = theta[0] * np.exp(-(D * w).sum(-1)) + theta[-1] * np.eye(len(y))
    sign, logdet = np.linalg.slogdet(K)
    assert sign > 0
    return 0.5 * y @ np.linalg.solve(K, y) + 0.5 * logdet + 0.5 * len(y) * np.log(2 * np.pi)


def _problem(kernel_type: str, d: int, n: int, seed: int):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, d)) * rng.uniform(0.3, 3.0, d) + 2.0
    y = np.sin(X @ rng.normal(size=d) / d) + 0.1 * rng.normal(size=n)
    lp = 0.3 * rng.normal(size=n_log_params(kernel_type, d))
    lp[1:-1] -= 1.5
    lp[-1] = -3.0
    return X, y, lp


CASES = [('se', 1), ('se', 18), ('ard', 1), ('ard', 18)]


@pytest.mark.parametrize(('kernel_type', 'd'), CASES)
def test_value_matches_dense_formula(kernel_type: str, d: int) -> None:
    X, y, lp = _problem(kernel_type, d, 30, seed=d)
    f, _ = negative_log_marginal_likelihood(lp, X, y, kernel_type)
    assert f == pytest.approx(_dense_nlml(lp, X, y, kernel_type), rel=1e-10, abs=1e-10)


@pytest.mark.parametrize(('kernel_type', 'd'), CASES)
def test_gradient_matches_finite_differences(kernel_type: str, d: int) -> None:
    X, y, lp = _problem(kernel_type, d, 25, seed=100 + d)
    obj = NLMLObjective(X, y, kernel_type)
    _, g = obj(lp)
    h = 1e-5
    fd = np.empty_like(lp)
    for p in range(lp.size):
        e = np.zeros_like(lp)
        e[p] = h
        fd[p] = (_dense_nlml(lp + e, X, y, kernel_type) - _dense_nlml(lp - e, X, y, kernel_type))
        fd[p] /= 2 * h
    np.testing.assert_allclose(g, fd, rtol=1e-6, atol=1e-7 * np.abs(fd).max())


def test_prior_adds_value_and_gradient() -> None:
    X, y, lp = _problem('ard', 3, 20, seed=7)
    mean = np.linspace(-1, 1, lp.size)
    std = np.array([2.0, np.inf, 3.0, 1.0, 0.5])
    prior = LogNormalPrior(mean, std)
    f0, g0 = negative_log_marginal_likelihood(lp, X, y, 'ard')
    f1, g1 = negative_log_marginal_likelihood(lp, X, y, 'ard', prior=prior)
    z = (lp - mean) / std
    assert f1 - f0 == pytest.approx(0.5 * np.sum(z**2), rel=1e-12)
    np.testing.assert_allclose(g1 - g0, (lp - mean) / std**2, rtol=1e-9, atol=1e-12)
    assert g1[1] == pytest.approx(g0[1])  # std = inf: no prior on that entry


def test_precomputed_sq_dists_and_translation_invariance() -> None:
    X, y, lp = _problem('se', 6, 20, seed=3)
    f, g = negative_log_marginal_likelihood(lp, X, y, 'se')
    f2, g2 = negative_log_marginal_likelihood(lp, X, y, 'se', sq_dists=pairwise_sq_dists(X))
    assert f2 == pytest.approx(f, rel=1e-12)
    np.testing.assert_allclose(g2, g, rtol=1e-10)
    Xa, ya, lpa = _problem('ard', 6, 20, seed=3)
    fa, ga = negative_log_marginal_likelihood(lpa, Xa, ya, 'ard')
    fb, gb = negative_log_marginal_likelihood(lpa, Xa + 1e3, ya, 'ard')  # stationary kernel
    assert fb == pytest.approx(fa, rel=1e-9)
    np.testing.assert_allclose(gb, ga, rtol=1e-6, atol=1e-8 * np.abs(ga).max())


def test_duplicate_inputs_without_noise_use_jitter() -> None:
    rng = np.random.default_rng(2)
    X = np.repeat(rng.normal(size=(5, 2)), 3, axis=0)  # each input three times
    y = rng.normal(size=15)
    obj = NLMLObjective(X, y, 'ard')
    f, g = obj(np.array([0.0, 0.0, 0.0, -60.0]))  # σ_n² ≈ 1e-26: singular without jitter
    assert np.isfinite(f) and np.isfinite(g).all()
    assert obj.last_jitter > 0.0
    obj(np.array([0.0, 0.0, 0.0, -2.0]))
    assert obj.last_jitter == 0.0


def test_not_positive_definite_is_a_clear_error() -> None:
    X, y, _ = _problem('se', 2, 10, seed=1)
    bad = np.array([800.0, 0.0, 0.0])  # exp overflows: K not representable
    with pytest.raises(NotPositiveDefiniteError, match='log_params'):
        negative_log_marginal_likelihood(bad, X, y, 'se')
    assert issubclass(NotPositiveDefiniteError, ValueError)
    f, g = NLMLObjective(X, y, 'se', raise_on_failure=False)(bad)
    assert f == np.inf and np.isnan(g).all()


@pytest.mark.parametrize(
    'args',
    [
        (np.zeros(4), np.zeros((5, 2)), np.zeros(5), 'se'),  # log_params length
        (np.zeros(3), np.zeros((5, 2)), np.zeros(4), 'se'),  # y length
        (np.zeros(3), np.zeros(5), np.zeros(5), 'se'),  # X not 2-D
        (np.zeros(3), np.full((5, 2), np.nan), np.zeros(5), 'se'),
        (np.zeros(3), np.zeros((5, 2)), np.full(5, np.inf), 'se'),
        (np.array([0.0, np.nan, 0.0]), np.zeros((5, 2)), np.zeros(5), 'se'),
        (np.zeros(3), np.zeros((5, 2)), np.zeros(5), 'matern'),
        (np.zeros(3), np.zeros((5, 2)), np.zeros(5), 'ard'),  # ARD with d=2 needs 4 params
    ],
)
def test_bad_input_raises_value_error(args) -> None:
    with pytest.raises(ValueError):
        negative_log_marginal_likelihood(*args)


def test_bad_prior_and_sq_dists_raise_value_error() -> None:
    X, y, _ = _problem('se', 2, 6, seed=0)
    with pytest.raises(ValueError, match='std'):
        LogNormalPrior(np.zeros(3), [1.0, 0.0, 1.0])
    with pytest.raises(ValueError, match='prior'):
        NLMLObjective(X, y, 'se', prior=LogNormalPrior(np.zeros(5), 1.0))
    with pytest.raises(ValueError, match='sq_dists'):
        NLMLObjective(X, y, 'se', sq_dists=np.zeros((5, 5)))
    with pytest.raises(ValueError, match='sq_dists'):
        NLMLObjective(X, y, 'ard', sq_dists=np.zeros((6, 6)))


@pytest.mark.skipif(not sogp_kernels.AVAILABLE, reason='numba not importable')
@pytest.mark.parametrize(('d', 'n', 'seed'), [(1, 7, 0), (18, 60, 1), (24, 85, 2)])
def test_compiled_ard_matches_numpy_reference_and_dense_formula(
    d: int, n: int, seed: int
) -> None:
    X, y, lp = _problem('ard', d, n, seed)
    prior = LogNormalPrior(np.zeros(d + 2), 3.0)
    fast = NLMLObjective(X, y, 'ard', prior=prior, compiled=True)
    ref = NLMLObjective(X, y, 'ard', prior=prior, compiled=False)
    assert fast.compiled and not ref.compiled
    for k in range(5):  # the objective is re-evaluated on the same cached buffers
        p = lp + 0.2 * k
        (f1, g1), (f0, g0) = fast(p), ref(p)
        assert f1 == pytest.approx(f0, rel=1e-10, abs=1e-12)
        np.testing.assert_allclose(g1, g0, rtol=1e-9, atol=1e-10 * np.abs(g0).max())
        f_dense = _dense_nlml(p, X, y, 'ard') + prior(p)[0]
        assert f1 == pytest.approx(f_dense, rel=1e-10, abs=1e-10)
    eps = 1e-6
    g_fd = np.array([(fast(lp + eps * e)[0] - fast(lp - eps * e)[0]) / (2 * eps)
                     for e in np.eye(d + 2)])
    np.testing.assert_allclose(fast(lp)[1], g_fd, rtol=1e-5, atol=1e-6)


def test_compiled_flag_is_validated() -> None:
    X, y, _ = _problem('ard', 2, 5, 0)
    with pytest.raises(ValueError, match='compiled'):
        NLMLObjective(X, y, 'ard', compiled='yes')
    assert not NLMLObjective(X, y, 'se', compiled=None).compiled  # SE: numpy only
