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


"""Tests of the sparse online GP against closed-form GP regression and a dense reference."""

from __future__ import annotations

import logging

from inverse_dynamics_learner.kernels import make_kernel
from inverse_dynamics_learner.sogp import SparseOnlineGP, SparseOnlineGPBank
import numpy as np
import pytest


def _k(A: np.ndarray, B: np.ndarray, amp: float, w: np.ndarray) -> np.ndarray:
    """Independent SE/ARD kernel: amp·exp(−Σ w_i (a_i − b_i)²)."""
    return amp * np.exp(-(((A[:, None, :] - B[None, :, :]) ** 2) * w).sum(-1))


def _exact_gp(X, y, Xs, amp, w, noise):
    """Closed-form GP regression posterior mean and latent variance at Xs."""
    K = _k(X, X, amp, w) + noise * np.eye(len(X))
    Ks = _k(Xs, X, amp, w)
    mean = Ks @ np.linalg.solve(K, y)
    var = amp - np.einsum('ij,ji->i', Ks, np.linalg.solve(K, Ks.T))
    return mean, var


class _RefSOGP:
    """Dense textbook Csató–Opper SOGP (grow arrays, add then delete), for comparison only."""

    def __init__(self, amp, w, noise, max_basis, tol, dup_tol):
        self.amp, self.w, self.noise = amp, w, noise
        self.max_basis, self.tol, self.dup_tol = max_basis, tol, dup_tol
        self.bv = np.zeros((0, len(w)))
        self.y = np.zeros(0)
        self.alpha = np.zeros(0)
        self.C = np.zeros((0, 0))
        self.Q = np.zeros((0, 0))
        self.n_sparse = 0
        self.n_deleted = 0

    def observe(self, x, y):
        k = _k(self.bv, x[None, :], self.amp, self.w)[:, 0]
        kstar = self.amp
        s2 = max(kstar + k @ self.C @ k, 1e-12 * kstar)
        q = (y - k @ self.alpha) / (self.noise + s2)
        r = -1.0 / (self.noise + s2)
        ehat = self.Q @ k
        gamma = kstar - k @ ehat
        if gamma >= self.tol * kstar and gamma > 1e-12 * kstar:
            s = np.append(self.C @ k, 1.0)
            self.alpha = np.append(self.alpha, 0.0) + q * s
            self.C = np.pad(self.C, ((0, 1), (0, 1))) + r * np.outer(s, s)
            e = np.append(ehat, -1.0)
            self.Q = np.pad(self.Q, ((0, 1), (0, 1))) + np.outer(e, e) / gamma
            self.bv = np.vstack([self.bv, x])
            self.y = np.append(self.y, y)
            if len(self.alpha) > self.max_basis:
                score = self.alpha**2 / (np.diag(self.Q) + np.diag(self.C))
                self.delete(int(np.argmin(score)))
            while len(self.alpha) > 1 and np.min(1 / np.diag(self.Q)) < self.dup_tol * kstar:
                self.delete(int(np.argmax(np.diag(self.Q))))
        else:
            self.n_sparse += 1
            s = self.C @ k + ehat
            self.alpha = self.alpha + q * s
            self.C = self.C + r * np.outer(s, s)

    def delete(self, i):
        self.n_deleted += 1
        keep = np.arange(len(self.alpha)) != i
        qs, cs = self.Q[keep, i], self.C[keep, i]
        qstar, cstar, astar = self.Q[i, i], self.C[i, i], self.alpha[i]
        self.alpha = self.alpha[keep] - astar * qs / qstar
        self.C = (
            self.C[np.ix_(keep, keep)]
            + cstar * np.outer(qs, qs) / qstar**2
            - (np.outer(qs, cs) + np.outer(cs, qs)) / qstar
        )
        self.Q = self.Q[np.ix_(keep, keep)] - np.outer(qs, qs) / qstar
        self.bv, self.y = self.bv[keep], self.y[keep]


def _ard(d, rng, lo=0.02, hi=0.3, amp=1.7):
    ls2 = rng.uniform(lo, hi, d)  # θ2
    kern = make_kernel('ard', d, amplitude=amp, length_scale=1.0 / np.sqrt(2.0 * ls2))
    return kern, amp, ls2


@pytest.mark.parametrize('d,N', [(1, 15), (18, 60)])
def test_equals_exact_gp_when_basis_holds_all_points(d, N):
    rng = np.random.default_rng(d)
    if d == 1:
        X = np.linspace(-6, 6, N)[:, None] + rng.normal(0, 0.1, (N, 1))
        kern, amp, w = _ard(1, rng, 0.3, 0.3)
    else:
        X = rng.uniform(-2, 2, (N, d))
        kern, amp, w = _ard(d, rng, 0.01, 0.05)
    y = np.sin(X).sum(1) + 0.1 * rng.normal(size=N)
    noise = 0.05
    gp = SparseOnlineGP(kern, noise, d, max_basis=N, tolerance=0.0, duplicate_tolerance=0.0)
    for i in range(N):
        gp.observe(X[i], y[i])
    assert gp.basis_size[0] == N
    Xs = np.vstack([rng.uniform(X.min(), X.max(), (40, d)), X[:5]])
    mean, var = gp.predict(Xs)
    me, ve = _exact_gp(X, y, Xs, amp, w, noise)
    assert np.max(np.abs(mean - me)) <= 1e-6 * np.max(np.abs(me))
    assert np.max(np.abs(var - ve)) <= 1e-6 * np.max(ve)
    assert np.min(ve) < 0.5 * amp  # the variance test is informative (data reduce it)
    _, var_y = gp.predict(Xs, include_noise=True)
    np.testing.assert_allclose(var_y, var + noise, rtol=1e-12)
    m1, v1 = gp.predict(Xs[3])  # single-point fast path agrees with the batch path
    np.testing.assert_allclose([m1, v1], [mean[3], var[3]], rtol=1e-9, atol=1e-12)


def test_matches_dense_reference_with_deletions_and_sparse_updates():
    rng = np.random.default_rng(3)
    d = 4
    kern, amp, w = _ard(d, rng, 0.1, 0.3)
    gp = SparseOnlineGP(kern, 0.02, d, max_basis=8, tolerance=0.3, duplicate_tolerance=1e-6)
    ref = _RefSOGP(amp, w, 0.02, 8, 0.3, 1e-6)
    for _ in range(300):
        x = rng.uniform(-1.5, 1.5, d)
        y = np.sin(x).sum()
        gp.observe(x, y)
        ref.observe(x, y)
    assert ref.n_sparse > 20 and ref.n_deleted > 20  # both code paths were exercised
    post = gp.posterior(0)
    bv, tg = gp.basis(0)
    np.testing.assert_allclose(bv, ref.bv, rtol=0, atol=0)
    np.testing.assert_allclose(tg, ref.y, rtol=0, atol=0)
    np.testing.assert_allclose(post['alpha'], ref.alpha, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(post['C'], ref.C, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(post['Q'], ref.Q, rtol=1e-8, atol=1e-8)
    # Q stays the inverse Gram matrix of the BVs through growth and deletions
    np.testing.assert_allclose(post['Q'] @ _k(bv, bv, amp, w), np.eye(len(bv)), atol=1e-8)


def test_bank_outputs_are_independent_sogps():
    rng = np.random.default_rng(5)
    d, n = 6, 3
    kerns = [_ard(d, rng, 0.1, 0.5, amp=1.0 + j)[0] for j in range(n)]
    noises = [0.01, 0.05, 0.1]
    bank = SparseOnlineGPBank(kerns, noises, d, max_basis=10)
    singles = [SparseOnlineGP(kerns[j], noises[j], d, max_basis=10) for j in range(n)]
    for _ in range(200):
        x = rng.uniform(-1, 1, d)
        y = np.array([np.sin(x.sum()), np.cos(x[0]), x[1] ** 2])
        bank.observe(x, y)
        for j in range(n):
            singles[j].observe(x, y[j])
    Xs = rng.uniform(-1, 1, (20, d))
    mb, vb = bank.predict(Xs)
    for j in range(n):
        ms, vs = singles[j].predict(Xs)
        np.testing.assert_allclose(mb[:, j], ms, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(vb[:, j], vs, rtol=1e-10, atol=1e-12)


def test_streaming_18d_stays_bounded_symmetric_and_does_not_diverge():
    rng = np.random.default_rng(7)
    d, M = 18, 35
    u = rng.normal(size=d) / np.sqrt(d)
    v = rng.normal(size=d) / np.sqrt(d)

    def f(X):
        return np.sin(1.5 * X @ u) + 0.5 * np.cos(X @ v)

    kern = make_kernel('se', d, amplitude=1.0, length_scale=2.5)
    gp = SparseOnlineGP(kern, 0.01, d, max_basis=M, tolerance=1e-3)
    Xt = rng.uniform(-1, 1, (500, d))
    yt = f(Xt)
    rmse = []
    n_total = 100_000
    X = rng.uniform(-1, 1, (n_total, d))
    Y = f(X) + 0.05 * rng.normal(size=n_total)
    checkpoints = {1_000, 10_000, 100_000}
    for i in range(n_total):
        gp.observe_unchecked(X[i], Y[i:i + 1])
        if i % 97 == 0:
            assert gp.basis_size[0] <= M
        if i + 1 in checkpoints:
            m, var = gp.predict(Xt)
            rmse.append(float(np.sqrt(np.mean((m - yt) ** 2))))
            assert np.all(var >= 0.0) and np.all(var <= 1.0 + 1e-9)
    assert gp.basis_size[0] == M
    assert np.all(np.isfinite(rmse))
    assert rmse[1] <= rmse[0] * 1.05 and rmse[2] <= rmse[1] * 1.05, rmse
    assert rmse[2] < 0.5 * np.std(yt), rmse  # it actually learned something
    st = gp.state_arrays()
    for name in ('C', 'Q'):
        A = st[name][0]
        assert np.max(np.abs(A - A.T)) <= 1e-12 * np.max(np.abs(A))
    assert gp.check_health()
    post = gp.posterior(0)
    bv, _ = gp.basis(0)
    K = _k(bv, bv, 1.0, np.exp(kern.log_params[1]) * np.ones(d))
    np.testing.assert_allclose(post['Q'] @ K, np.eye(M), atol=1e-6)


def test_near_duplicate_bv_is_removed_by_geometric_score():
    kern = make_kernel('se', 2, amplitude=1.0, length_scale=1.0)
    x = np.array([0.3, -0.2])
    for dup_tol, expect in ((1e-6, 1), (0.0, 2)):
        gp = SparseOnlineGP(kern, 0.1, 2, max_basis=5, tolerance=0.0, duplicate_tolerance=dup_tol)
        gp.observe(x, 1.0)
        gp.observe(x + 1e-4, 1.0)
        assert gp.basis_size[0] == expect
        # the absorbed duplicate still counts as data: mean ≈ GP posterior with both points
        me, _ = _exact_gp(np.array([x, x + 1e-4]), np.ones(2), x[None, :], 1.0,
                          np.full(2, 0.5), 0.1)
        assert gp.predict(x)[0] == pytest.approx(me[0], rel=1e-4)


def test_rebuild_with_new_hyperparameters_equals_exact_gp_on_the_basis():
    rng = np.random.default_rng(11)
    d, N = 3, 12
    kern, amp, w = _ard(d, rng, 0.2, 0.5)
    gp = SparseOnlineGP(kern, 0.05, d, max_basis=N, tolerance=0.0, duplicate_tolerance=0.0)
    X = rng.uniform(-2, 2, (N, d))
    y = np.cos(X).sum(1)
    for i in range(N):
        gp.observe(X[i], y[i])
    new_kern, amp2, w2 = _ard(d, rng, 0.05, 0.1, amp=2.5)
    gp.rebuild(new_kern, 0.02)
    assert gp.kernel is new_kern and gp.noise[0] == 0.02
    Xs = rng.uniform(-2, 2, (30, d))
    m, v = gp.predict(Xs)
    me, ve = _exact_gp(X, y, Xs, amp2, w2, 0.02)
    np.testing.assert_allclose(m, me, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(v, ve, rtol=1e-7, atol=1e-9)


def _eight_bv_gp(seed: int) -> tuple[SparseOnlineGP, np.ndarray]:
    """Return a 3-input ARD SOGP with 8 samples of sum(sin x) as BVs, and their inputs (8, 3)."""
    rng = np.random.default_rng(seed)
    d = 3
    kern, _, _ = _ard(d, rng, 0.2, 0.5)
    gp = SparseOnlineGP(kern, 0.05, d, max_basis=10, tolerance=0.0, duplicate_tolerance=0.0)
    X = rng.uniform(-2, 2, (8, d))
    for i in range(8):
        gp.observe(X[i], float(np.sin(X[i]).sum()))
    return gp, X


def test_loss_of_definiteness_is_logged_and_repaired(caplog):
    gp, X = _eight_bv_gp(2)
    good_mean = gp.predict(X)[0]
    gp._Q[0] *= -1.0  # simulate numerical breakdown of the inverse Gram matrix
    with caplog.at_level(logging.WARNING, logger='inverse_dynamics_learner.sogp'):
        assert not gp.check_health()
    assert 'repaired' in caplog.text and 'Q not positive definite' in caplog.text
    assert gp.n_repairs == 1 and gp.n_rebuilds == 0  # the mean is kept, not rebuilt
    np.testing.assert_allclose(gp.predict(X)[0], good_mean, rtol=1e-8, atol=1e-10)
    # a broken C is caught inside observe() through a negative predictive variance
    gp._C[0] *= 50.0  # far too confident: kᵀCk < −k(x, x)
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger='inverse_dynamics_learner.sogp'):
        gp.observe(X[0] + 0.01, float(np.sin(X[0] + 0.01).sum()))
    assert 'negative predictive variance' in caplog.text
    assert gp.check_health()


@pytest.mark.parametrize('delta,flagged', [(10.0, True), (0.1, False)])
def test_definiteness_check_flags_an_eigenvalue_beyond_its_tolerance(caplog, delta, flagged):
    # C built in Q's eigenbasis with one eigenvalue +delta·tol (−C has −delta·tol): the check
    # (Cholesky factorisations) must agree with the eigenvalues, on both sides of the tolerance
    gp, _ = _eight_bv_gp(5)
    idx = np.flatnonzero(gp._active[0])
    Qa = 0.5 * (gp._Q[0][np.ix_(idx, idx)] + gp._Q[0][np.ix_(idx, idx)].T)
    q, V = np.linalg.eigh(Qa)
    tol = 1e-7 * np.linalg.norm(Qa)
    c = -0.5 * q
    c[0] = delta * tol
    C = (V * c) @ V.T
    gp._C[0][np.ix_(idx, idx)] = 0.5 * (C + C.T)
    assert np.linalg.eigvalsh(-gp._C[0][np.ix_(idx, idx)])[0] == pytest.approx(-delta * tol,
                                                                               rel=1e-3)
    with caplog.at_level(logging.WARNING, logger='inverse_dynamics_learner.sogp'):
        assert gp.check_health() is not flagged
    assert ('C not negative semi-definite' in caplog.text) is flagged


def _state(gp):
    return {k: v.copy() for k, v in gp.state_arrays().items()}


@pytest.mark.parametrize(
    'x,y,word',
    [
        (np.zeros(2), 1.0, 'x must have shape'),
        (np.array([0.0, np.nan, 0.0]), 1.0, 'finite'),
        (np.zeros(3), np.inf, 'finite'),
        (np.zeros(3), [1.0, 2.0], 'y must be a scalar'),
    ],
)
def test_bad_observation_raises_and_leaves_state_unchanged(x, y, word):
    kern = make_kernel('se', 3)
    gp = SparseOnlineGP(kern, 0.1, 3, max_basis=4)
    gp.observe(np.ones(3), 0.5)
    before = _state(gp)
    with pytest.raises(ValueError, match=word):
        gp.observe(x, y)
    after = _state(gp)
    for k in before:
        np.testing.assert_array_equal(before[k], after[k])


def test_bad_construction_arguments():
    kern = make_kernel('ard', 3)
    with pytest.raises(ValueError, match='noise'):
        SparseOnlineGP(kern, -0.1, 3)
    with pytest.raises(ValueError, match='max_basis'):
        SparseOnlineGP(kern, 0.1, 3, max_basis=0)
    with pytest.raises(ValueError, match='tolerance'):
        SparseOnlineGP(kern, 0.1, 3, tolerance=-1.0)
    with pytest.raises(ValueError, match='log-hyperparameters'):
        SparseOnlineGP(kern, 0.1, 5)  # ARD over 3 inputs used with 5
    gp = SparseOnlineGP(kern, 0.1, 3)
    before = _state(gp)
    with pytest.raises(ValueError, match='noise'):
        gp.rebuild(make_kernel('ard', 3, length_scale=2.0), noise=0.0)
    for k, v in _state(gp).items():
        np.testing.assert_array_equal(before[k], v)
