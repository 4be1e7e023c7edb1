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


"""Compiled (numba) SOGP kernels against the numpy reference path, thread pinning, tick timing."""

from __future__ import annotations

from inverse_dynamics_learner import learner_component as lc
from inverse_dynamics_learner import sogp_kernels, threads
from inverse_dynamics_learner.kernels import make_kernel
from inverse_dynamics_learner.learner import SogpLearner
from inverse_dynamics_learner.sogp import SparseOnlineGPBank
import numpy as np
import pytest

needs_numba = pytest.mark.skipif(not sogp_kernels.AVAILABLE, reason='numba not importable')
RTOL = 1e-10


def _banks(d=4, n=3, max_basis=12, dup=1e-6, seed=0):
    rng = np.random.default_rng(seed)
    kernels = [make_kernel('ard', d, amplitude=1.0 + j, length_scale=0.5 + 0.3 * j)
               for j in range(n)]
    noise = rng.uniform(0.005, 0.05, n)
    return [SparseOnlineGPBank(kernels, noise, d, max_basis=max_basis, duplicate_tolerance=dup,
                               compiled=c) for c in (False, True)]


def _stream(n_samples, d=4, n=3, seed=1):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, (n_samples, d))
    X[::7] = X[::7][::-1]  # revisits
    X[5::11] = X[4::11][:len(X[5::11])] + 1e-5  # near duplicates: duplicate pruning
    A = rng.normal(size=(d, n))
    Y = np.sin(X @ A) + 0.01 * rng.normal(size=(n_samples, n))
    return X, Y


def _assert_same(a: SparseOnlineGPBank, b: SparseOnlineGPBank, T: np.ndarray) -> None:
    for name in ('_active', '_stamp', '_size', '_bv', '_target'):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    for name in ('_alpha', '_C', '_Q'):
        A, B = getattr(a, name), getattr(b, name)
        np.testing.assert_allclose(B, A, rtol=0, atol=RTOL * max(np.abs(A).max(), 1.0),
                                   err_msg=name)
    ma, va = a.predict(T)
    mb, vb = b.predict(T)
    np.testing.assert_allclose(mb, ma, rtol=0, atol=RTOL * np.abs(ma).max())
    np.testing.assert_allclose(vb, va, rtol=0, atol=RTOL * va.max())
    for x in T[:5]:  # the single-input paths (compiled kernels) against the numpy ones
        m1, v1 = a.predict(x)
        m2, v2 = b.predict(x)
        np.testing.assert_allclose(m2, m1, rtol=RTOL, atol=1e-14)
        np.testing.assert_allclose(v2, v1, rtol=RTOL, atol=1e-14)
        np.testing.assert_allclose(b.predict_mean_unchecked(x), a.predict_mean_unchecked(x),
                                   rtol=RTOL, atol=1e-14)


@needs_numba
def test_compiled_update_matches_numpy_with_deletions_and_duplicates():
    a, b = _banks()
    X, Y = _stream(1500)
    for x, y in zip(X, Y, strict=True):
        a.observe(x, y)
        b.observe(x, y)
    assert b.compiled and not a.compiled
    assert np.all(a.basis_size == a.max_basis)  # the cap and deletion were exercised
    _assert_same(a, b, np.random.default_rng(2).uniform(-2, 2, (40, 4)))


@needs_numba
def test_compiled_batch_and_single_output_updates_match_numpy():
    a, b = _banks(seed=3)
    X, Y = _stream(600, seed=4)
    ids = np.arange(600)
    for bank in (a, b):
        bank.update_batch(X[:200], Y[:200], ids[:200])  # all outputs
        for t in range(200, 260):  # one output alone, as a rebuild's prefix
            bank.update_output(1, X[t], float(Y[t, 1]), int(ids[t]))
        bank.update_batch(X[260:400], Y[260:400], ids[260:400], outputs=[2])
    _assert_same(a, b, X[400:440])
    # a subset of outputs: the compiled path leaves the others alone, the listed ones agree
    before = b.state_arrays()
    a.update_batch(X[400:], Y[400:], ids[400:], outputs=[0, 2])
    b.update_batch(X[400:], Y[400:], ids[400:], outputs=[0, 2])
    after = b.state_arrays()
    np.testing.assert_array_equal(after['C'][1], before['C'][1])
    for j in (0, 2):
        pa, pb = a.posterior(j), b.posterior(j)
        for key in ('alpha', 'C', 'Q'):
            np.testing.assert_allclose(pb[key], pa[key], rtol=0,
                                       atol=RTOL * max(np.abs(pa[key]).max(), 1.0))


@needs_numba
def test_compiled_path_repairs_lost_definiteness_like_numpy(caplog):
    a, b = _banks(seed=5)
    X, Y = _stream(300, seed=6)
    for x, y in zip(X[:200], Y[:200], strict=True):
        a.observe(x, y)
        b.observe(x, y)
    for bank in (a, b):  # C far below −K⁻¹: negative predictive variance near the BVs
        bank._C[1] -= 50.0 * np.diag(bank._active[1].astype(float))
    for x, y in zip(X[200:], Y[200:], strict=True):
        a.observe(x, y)
        b.observe(x, y)
    assert a.n_repairs == b.n_repairs >= 1
    _assert_same(a, b, X[:30])


@needs_numba
def _swap_learners(**variants) -> tuple[list[SogpLearner], tuple[np.ndarray, ...]]:
    rng = np.random.default_rng(7)
    n = 2
    q = rng.uniform(-1, 1, (1200, n))
    qd = rng.uniform(-1, 1, (1200, n))
    qdd = rng.uniform(-1, 1, (1200, n))
    tau = np.sin(2 * q) + 0.3 * qd + 0.05 * rng.normal(size=(1200, n))
    ls = [SogpLearner(n, max_basis=15, replay_size=300, rebuild_updates_per_tick=7, **kw)
          for kw in variants.values()]
    for i in range(1200):
        for learner in ls:
            learner.observe(q[i], qd[i], qdd[i], tau[i])
            learner.tick()
    return ls, (q, qd, qdd)


def test_learner_with_compiled_nlml_matches_numpy_nlml():
    # the same compiled bank, the NLML + gradient of every optimiser step compiled or numpy
    ls, (q, qd, qdd) = _swap_learners(ref={'adapter_options': {'compiled': False}},
                                      fast={'adapter_options': {'compiled': True}})
    assert ls[0].n_swaps.sum() >= 1
    np.testing.assert_array_equal(ls[1].n_swaps, ls[0].n_swaps)
    for k0, k1 in zip(ls[0].kernels, ls[1].kernels, strict=True):
        # the ARD weights of irrelevant inputs (θ2 ≈ e⁻¹³) sit where the NLML is flat: there
        # rounding moves them most, yet they change no prediction
        np.testing.assert_allclose(k1.log_params, k0.log_params, rtol=0, atol=1e-3)
    t0, _ = ls[0].predict(q[:50], qd[:50], qdd[:50])
    t1, _ = ls[1].predict(q[:50], qd[:50], qdd[:50])
    # rounding (≈ 1e-15 per evaluation) passes through 1200 NCG steps and line searches
    np.testing.assert_allclose(t1, t0, rtol=0, atol=1e-6 * np.abs(t0).max())


def test_learner_with_swaps_compiled_matches_numpy():
    # bank kernels compiled vs numpy, the NLML on its numpy path in both (tested separately)
    rng = np.random.default_rng(7)
    n = 2
    q = rng.uniform(-1, 1, (1200, n))
    qd = rng.uniform(-1, 1, (1200, n))
    qdd = rng.uniform(-1, 1, (1200, n))
    tau = np.sin(2 * q) + 0.3 * qd + 0.05 * rng.normal(size=(1200, n))
    ls = [SogpLearner(n, max_basis=15, replay_size=300, rebuild_updates_per_tick=7,
                      compiled=c, adapter_options={'compiled': False}) for c in (False, True)]
    for i in range(1200):
        for learner in ls:
            learner.observe(q[i], qd[i], qdd[i], tau[i])
            learner.tick()
    assert ls[0].n_swaps.sum() >= 1  # rebuilds on the replay buffer were exercised
    np.testing.assert_array_equal(ls[1].n_swaps, ls[0].n_swaps)
    t0, s0 = ls[0].predict(q[:50], qd[:50], qdd[:50])
    t1, s1 = ls[1].predict(q[:50], qd[:50], qdd[:50])
    # 1200 updates, NCG runs and rebuilds amplify rounding; the latent variance σ² = θ1 + kᵀCk
    # is a difference of O(θ1) terms, so it is compared on the scale of θ1
    np.testing.assert_allclose(t1, t0, rtol=0, atol=1e-8 * np.abs(t0).max())
    amp = max(np.exp(k.log_params[0]) for k in ls[0].kernels)
    np.testing.assert_allclose(s1**2, s0**2, rtol=0, atol=1e-9 * amp)


def test_numpy_path_without_numba(monkeypatch):
    monkeypatch.setattr(sogp_kernels, 'AVAILABLE', False)
    kernels = [make_kernel('ard', 2)]
    bank = SparseOnlineGPBank(kernels, [0.1], 2)
    assert not bank.compiled
    bank.observe(np.zeros(2), np.ones(1))
    assert bank.basis_size[0] == 1
    with pytest.raises(ValueError, match='numba'):
        SparseOnlineGPBank(kernels, [0.1], 2, compiled=True)
    with pytest.raises(ValueError, match='compiled'):
        SparseOnlineGPBank(kernels, [0.1], 2, compiled='yes')


threadpoolctl = pytest.importorskip('threadpoolctl')


def _blas_threads() -> list[int]:
    return [i['num_threads'] for i in threadpoolctl.threadpool_info() if i['user_api'] == 'blas']


def test_learner_pins_the_blas_threads():
    if not _blas_threads():
        pytest.skip('no BLAS thread pool visible to threadpoolctl')
    with threadpoolctl.threadpool_limits(limits=2):
        if set(_blas_threads()) != {2}:
            pytest.skip('the BLAS pools here cannot run 2 threads')
        SogpLearner(2, blas_threads=1)
        assert set(_blas_threads()) == {1}
        SogpLearner(2, blas_threads=2)
        assert set(_blas_threads()) == {2}
        SogpLearner(2, blas_threads=0)  # 0: leave them
        assert set(_blas_threads()) == {2}
        assert threads.blas_thread_counts()
    with pytest.raises(ValueError, match='blas_threads'):
        SogpLearner(2, blas_threads=-1)


class _Clock:
    """Fake perf_counter: the stub learner's tick advances it by a known duration."""

    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


class _TimedLearner:
    n_joints = 2

    def __init__(self, clock, durations):
        self.clock, self.durations, self.i = clock, list(durations), 0

    def observe(self, q, qd, qdd, tau):
        pass

    def tick(self):
        self.clock.t += self.durations[self.i]
        self.i += 1

    def predict(self, q, qd, qdd):
        return np.zeros_like(q), np.zeros_like(q)

    def diagnostics(self):
        return {'learner': 'stub'}

    def reset(self):
        pass


def test_tick_time_percentiles_in_the_diagnostics(monkeypatch):
    clock = _Clock()
    monkeypatch.setattr(lc.time, 'perf_counter', clock)
    rng = np.random.default_rng(0)
    n = lc.TIMING_WINDOW + 300
    durations = rng.exponential(200e-6, n)
    durations[10] = 0.05  # one slow tick early on, outside the percentile window at the end
    comp = lc.LearnerComponent(_TimedLearner(clock, durations), ['a', 'b'])
    for i in range(n):
        comp.update(i * 10_000_000)
    d = comp.diagnostics()
    recent = durations[-lc.TIMING_WINDOW:] * 1e6
    assert d['update_time_p50_us'] == pytest.approx(np.percentile(recent, 50), rel=1e-9)
    assert d['update_time_p99_us'] == pytest.approx(np.percentile(recent, 99), rel=1e-9)
    assert d['update_time_max_us'] == pytest.approx(50_000.0, rel=1e-9)
    quiet = lc.LearnerComponent(_TimedLearner(clock, durations), ['a', 'b'], report_timing=False)
    quiet.update(0)
    assert not any(k.startswith('update_time') for k in quiet.diagnostics())


@needs_numba
def test_no_compilation_after_construction():
    """Warm-up at construction compiled every signature the bank uses (no JIT in a loop)."""
    a, b = _banks(seed=8)
    kernels = (sogp_kernels.update_one, sogp_kernels.update_many, sogp_kernels.predict_one)
    before = [len(k.signatures) for k in kernels]
    assert all(before)
    X, Y = _stream(400, seed=9)
    wide = np.hstack([X, X])  # strided views as a caller might pass them
    for t in range(200):
        b.observe(wide[t, ::2], Y[t])
        b.predict(wide[t:t + 1, ::2])
        b.predict_mean_unchecked(wide[t, ::2])
    b.update_batch(X[200:300], Y[200:300], np.arange(200, 300), outputs=[1])
    b.update_output(0, X[300], float(Y[300, 0]), 300)
    b.rebuild(2, extra_X=X[301:340], extra_y=Y[301:340, 2])
    assert [len(k.signatures) for k in kernels] == before


@needs_numba
@pytest.mark.parametrize('include_noise', [False, True])
def test_compiled_small_batch_prediction_matches_numpy(include_noise):
    a, b = _banks(seed=5)
    X, Y = _stream(400, seed=6)
    for x, y in zip(X, Y, strict=True):
        a.observe(x, y)
        b.observe(x, y)
    T = np.random.default_rng(7).uniform(-2, 2, (10, 4))  # a /reference-sized batch
    ma, va = a.predict_unchecked(T, True, include_noise)  # numpy broadcasting path
    mb, vb = b.predict_unchecked(T, True, include_noise)  # compiled loop over the rows
    np.testing.assert_allclose(mb, ma, rtol=0, atol=RTOL * np.abs(ma).max())
    np.testing.assert_allclose(vb, va, rtol=0, atol=RTOL * va.max())
    mm, none = b.predict_unchecked(T, False)
    assert none is None
    np.testing.assert_allclose(mm, ma, rtol=0, atol=RTOL * np.abs(ma).max())
    for t, m in zip(T, mb, strict=True):  # row by row = the single-input kernel
        np.testing.assert_allclose(b.predict_mean_unchecked(t), m, rtol=RTOL, atol=1e-14)


@needs_numba
def test_givens_fold_gives_the_information_and_triangular_form():
    rng = np.random.default_rng(8)
    p = 7
    R0 = np.triu(rng.normal(size=(p, p))) + 3 * np.eye(p)
    Rz = np.hstack([R0, rng.normal(size=(p, 1))])
    rows = rng.normal(size=(5, p + 1))
    rows[:, :2] = 0.0  # leading zeros, as a regressor row of a later joint has
    # RᵀR grows by AᵀA and Rᵀz by Aᵀb (rows = [A | b]); the residual of b leaves (the RSS)
    expected = (Rz.T @ Rz + rows.T @ rows)[:, :p]
    out = Rz.copy()
    sogp_kernels.givens_fold(out, rows.copy())
    assert np.all(np.tril(out[:, :-1], -1) == 0.0)
    np.testing.assert_allclose((out.T @ out)[:, :p], expected, rtol=0,
                               atol=1e-12 * np.abs(expected).max())
    assert np.all(np.sign(np.diag(out)) == np.sign(np.diag(R0)))  # signs kept, |R_ii| grows
    assert np.all(np.abs(np.diag(out)) >= np.abs(np.diag(R0)))


@needs_numba
def test_no_compilation_in_the_default_learner_after_construction():
    """The adaptive prior's and the batch kernels are compiled at construction (no JIT later)."""
    from inverse_dynamics_learner import rigid_body_kernels
    from inverse_dynamics_learner.adaptive_prior import AdaptiveRigidBodyPrior
    from inverse_dynamics_learner.priors import RigidBodyPrior
    from sim_node.puma560 import build_model, default_puma560

    base = RigidBodyPrior(build_model(default_puma560()), 'full')
    learner = SogpLearner(6, AdaptiveRigidBodyPrior.from_prior(base), prior_refresh_samples=50,
                          replay_size=200, std_guard=1.0)
    kernels = (rigid_body_kernels.torques, rigid_body_kernels.regressor,
               sogp_kernels.fold_regressor, sogp_kernels.predict_many,
               sogp_kernels.ard_neg_sq_dists, sogp_kernels.ard_fill_kernel,
               sogp_kernels.ard_nlml_gradient, sogp_kernels.gp_input_row,
               sogp_kernels.gp_input_rows, sogp_kernels.combine_prediction,
               sogp_kernels.update_one, sogp_kernels.predict_one)
    before = [len(k.signatures) for k in kernels]
    assert all(before)
    rng = np.random.default_rng(10)
    X = rng.uniform(-1, 1, (300, 18))
    T = base(X)
    for t in range(300):
        learner.observe(X[t, :6], X[t, 6:12], X[t, 12:], T[t])
        learner.tick()
        learner.predict(X[t:t + 10, :6], X[t:t + 10, 6:12], X[t:t + 10, 12:])
    assert learner.n_prior_refreshes > 0  # refresh builds ran (replay residuals, swaps)
    assert sum(a.n_evaluations for a in learner._adapters) > 0  # optimiser segments ran
    base(X[:3])
    assert [len(k.signatures) for k in kernels] == before


@pytest.mark.parametrize('bad', ['yes', 1, 0.0, [True]])
def test_compiled_flag_other_than_true_false_none_is_refused(bad):
    with pytest.raises(ValueError, match='compiled must be True, False or None'):
        sogp_kernels.check_compiled(bad)
    with pytest.raises(ValueError, match='compiled must be True, False or None'):
        SparseOnlineGPBank([make_kernel('ard', 4)], np.array([0.01]), 4, compiled=bad)
    for ok in (True, False, None, np.bool_(True)):
        sogp_kernels.check_compiled(ok, require_numba=False)
