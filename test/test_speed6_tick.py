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
Speed pass 6 (the learner's tick): the fast paths against their reference paths, bit for bit.

* the LAPACK kernels of ``sogp_kernels`` (dpotrf/dpotrs/dtrtri/dlauum through scipy's
  cython_lapack pointers) against scipy.linalg.lapack's f2py wrappers;
* the NLML's compiled LAPACK path (direct and phased) against the f2py path of the same
  objective, including jitter, failures and the not-positive-definite results;
* the hyperparameter objective's direct call against its phases (walls, noise floor,
  non-finite and extreme log-parameters);
"""

from inverse_dynamics_learner import sogp_kernels
from inverse_dynamics_learner.hyperopt import _Objective, default_log_bounds, HyperparameterAdapter
from inverse_dynamics_learner.kernels import make_kernel
from inverse_dynamics_learner.nlml import NLMLObjective, NotPositiveDefiniteError, run_phases
import numpy as np
import pytest
from scipy.linalg import lapack

needs_lapack = pytest.mark.skipif(not sogp_kernels.LAPACK_AVAILABLE,
                                  reason='numba or scipy cython_lapack not importable')


def _spd(n: int, seed: int, duplicate: bool = False) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 3))
    if duplicate:
        X[1] = X[0]
    D = ((X[:, None, :] - X[None, :, :]) ** 2).sum(-1)
    return np.exp(-0.5 * D), rng.normal(size=n)


def _data(n: int, d: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.5, 1.5, size=(n, d))
    return X, np.sin(2 * X[:, 0]) + X[:, 1] * X[:, -1] + 0.05 * rng.normal(size=n)


@needs_lapack
@pytest.mark.parametrize('n', [1, 2, 7, 64, 85, 131])
def test_lapack_kernels_equal_scipy_wrappers(n: int) -> None:
    sogp_kernels.warm_up()
    potrf, potrs, trtri, lauum = sogp_kernels.LAPACK_ADDRESSES
    K, y = _spd(n, seed=n)
    s = 1e-3
    A0 = K.copy()
    A0.flat[:: n + 1] += s
    L, info = lapack.dpotrf(A0, lower=1, clean=1, overwrite_a=1)
    assert info == 0
    alpha, _ = lapack.dpotrs(L, y, lower=1)
    Linv, _ = lapack.dtrtri(L, lower=1)
    Kinv, _ = lapack.dlauum(Linv, lower=1)
    A, a, B = np.full((n, n), np.nan), np.full(n, np.nan), np.full((n, n), np.nan)
    assert sogp_kernels.chol_solve(K, s, y, A, a, potrf, potrs) == 0
    np.testing.assert_array_equal(A.T, L)  # L (upper triangle cleaned) as the wrapper's
    np.testing.assert_array_equal(a, alpha)
    assert sogp_kernels.triangular_inverse(A, B, trtri) == 0
    np.testing.assert_array_equal(B.T, Linv)
    assert sogp_kernels.inverse_from_triangular_inverse(B, lauum) == 0
    np.testing.assert_array_equal(B.T, Kinv)


@needs_lapack
def test_lapack_kernel_reports_not_positive_definite_as_scipy() -> None:
    potrf, potrs = sogp_kernels.LAPACK_ADDRESSES[:2]
    K, y = _spd(6, seed=1, duplicate=True)  # rank deficient: rows 0 and 1 equal
    a = np.zeros(6)
    A = np.empty((6, 6))
    info = sogp_kernels.chol_solve(K, -1e-3, y, A, a, potrf, potrs)
    assert info == lapack.dpotrf(K - 1e-3 * np.eye(6), lower=1)[1] != 0
    np.testing.assert_array_equal(a, 0.0)  # α untouched on failure


def _objective_pair(X, y, **kw) -> tuple[NLMLObjective, NLMLObjective]:
    fast = NLMLObjective(X, y, 'ard', compiled=True, **kw)
    ref = NLMLObjective(X, y, 'ard', compiled=True, **kw)
    ref._lapack = False  # the same compiled kernels, LAPACK through scipy's f2py wrappers
    return fast, ref


def _same(a: tuple[float, np.ndarray], b: tuple[float, np.ndarray]) -> None:
    assert np.float64(a[0]).tobytes() == np.float64(b[0]).tobytes()
    assert a[1].tobytes() == b[1].tobytes()


@needs_lapack
@pytest.mark.parametrize('n,d,seed', [(1, 3, 3), (2, 2, 4), (12, 3, 0), (60, 8, 1), (85, 24, 2)])
def test_nlml_lapack_path_equals_f2py_path(n: int, d: int, seed: int) -> None:
    X, y = _data(n, d, seed)
    fast, ref = _objective_pair(X, y)
    assert fast.direct and not ref.direct
    rng = np.random.default_rng(seed)
    for _ in range(5):
        lp = np.r_[rng.normal(0, 1), rng.normal(-1, 1, d), rng.normal(-3, 1)]
        want = ref(lp)
        _same(fast(lp), want)  # direct, through __call__
        _same(run_phases(fast.phases(lp)), want)  # phased, LAPACK kernels
        _same(fast.evaluate_unchecked(lp.copy(), False), want)
        assert fast.last_jitter == ref.last_jitter
    assert fast.n_evaluations == 15 and ref.n_evaluations == 5


@needs_lapack
def test_nlml_lapack_path_jitter_and_failure_equal_f2py_path() -> None:
    X, y = _data(10, 2, seed=5)
    X[1] = X[0]
    X[2] = X[0]  # duplicate inputs: K_f singular, a tiny noise needs the jitter
    fast, ref = _objective_pair(X, y)
    lp = np.array([0.0, -1.0, -1.0, np.log(1e-17)])
    _same(fast(lp), ref(lp))
    assert fast.last_jitter == ref.last_jitter > 0
    # not positive definite at any jitter (a negative noise is impossible: a huge amplitude
    # with cancellation) -> the same error, or (inf, nan) with raise_on_failure=False
    bad = np.array([800.0, -1.0, -1.0, 0.0])  # exp overflows: not representable
    for obj in (fast, ref):
        with pytest.raises(NotPositiveDefiniteError):
            obj(bad)
    quiet_fast, quiet_ref = _objective_pair(X, y, raise_on_failure=False)
    f1, g1 = quiet_fast(bad)
    f2, g2 = quiet_ref(bad)
    assert f1 == f2 == np.inf and np.isnan(g1).all() and np.isnan(g2).all()
    with pytest.raises(ValueError, match='log_params must contain only finite'):
        fast(np.array([np.nan, 0.0, 0.0, 0.0]))
    with pytest.raises(ValueError, match='log_params must have shape'):
        fast(np.zeros(3))


@needs_lapack
def test_nlml_not_positive_definite_kernel_same_error_and_counts(monkeypatch) -> None:
    X, y = _data(8, 2, seed=6)
    fast, ref = _objective_pair(X, y)
    monkeypatch.setattr('inverse_dynamics_learner.nlml.JITTER_LEVELS', (0.0,))
    lp = np.array([0.0, -30.0, -30.0, np.log(1e-300) / 2])  # K_f = θ1·1 1ᵀ, noise 1e-150
    errors = []
    for obj in (fast, ref):
        with pytest.raises(NotPositiveDefiniteError) as exc:
            obj(lp)
        errors.append(str(exc.value))
    assert errors[0] == errors[1] and 'not positive definite' in errors[0]
    assert fast.n_evaluations == ref.n_evaluations == 1


def _hyper_pair(X, y, d: int, ratio: float = 1e-2) -> tuple[_Objective, _Objective]:
    lo, hi = default_log_bounds('ard', d)
    fast = _Objective(X, y, 'ard', None, lo, hi, 100.0, np.log(ratio), compiled=True)
    ref = _Objective(X, y, 'ard', None, lo, hi, 100.0, np.log(ratio), compiled=True)
    ref._direct = False  # through the phases
    return fast, ref


@needs_lapack
def test_objective_direct_call_equals_phases() -> None:
    d = 5
    X, y = _data(40, d, seed=7)
    fast, ref = _hyper_pair(X, y, d)
    assert fast._direct
    lo, hi = default_log_bounds('ard', d)
    rng = np.random.default_rng(7)
    points = [np.r_[0.0, np.full(d, -1.0), -3.0],  # inside, noise floor active (ratio 1e-2)
              np.r_[0.0, np.full(d, -1.0), -1.0],  # inside, floor inactive
              hi + 0.5, lo - 0.25,  # outside the box: the walls
              np.r_[20.0, np.full(d, -1.0), 700.0],  # beyond the box; exp(700) is finite
              np.r_[1.0, np.full(d, -720.0), -2.0],  # θ2 underflows to 0 (extreme branch)
              np.r_[1.0, np.full(d, -1.0), 710.0]]  # exp overflows: (inf, nan)
    points += [rng.normal(-1, 2, d + 2) for _ in range(5)]
    for lp in points:
        _same(fast(lp), ref(lp))
    assert fast.first_f == ref.first_f
    assert fast.nlml.n_evaluations == ref.nlml.n_evaluations == len(points)
    for lp in (np.r_[np.nan, np.zeros(d + 1)], np.r_[np.inf, np.zeros(d + 1)]):
        f1, g1 = fast(lp)
        f2, g2 = ref(lp)
        assert f1 == f2 == np.inf and np.isnan(g1).all() and np.isnan(g2).all()
    assert fast.nlml.n_evaluations == len(points)  # non-finite points are not evaluated
    _same(fast(list(points[0])), ref(points[0]))  # not an array: the general path


@needs_lapack
def test_log_params_flags_against_numpy() -> None:
    rng = np.random.default_rng(8)
    lo, hi = -np.ones(6), np.ones(6)
    for _ in range(300):
        lp = rng.normal(0, 1.5, 6)
        k = rng.integers(0, 10)
        if k == 0:
            lp[rng.integers(6)] = rng.choice([np.nan, np.inf, -np.inf])
        elif k == 1:
            lp[rng.integers(6)] = rng.choice([709.5, -708.5, 1.0, -1.0])
        flags = sogp_kernels.log_params_flags(lp, lo, hi)
        finite = bool(np.isfinite(lp).all())
        assert bool(flags & 1) == finite
        if finite:
            excess = np.maximum(lp - hi, 0.0) - np.maximum(lo - lp, 0.0)
            assert bool(flags & 2) == bool(excess.any())
            assert bool(flags & 4) == bool((np.abs(lp) > 708).any() or (lp > 709).any())
        assert sogp_kernels.all_finite(lp) == finite


@needs_lapack
@pytest.mark.parametrize('split', [False, True])
def test_adapter_runs_equal_with_and_without_the_fast_paths(monkeypatch, split: bool) -> None:
    d = 4
    X, y = _data(50, d, seed=9)
    kernel = make_kernel('ard', d, amplitude=0.01, length_scale=20.0)

    def run() -> tuple[list[np.ndarray], HyperparameterAdapter]:
        adapter = HyperparameterAdapter(kernel, 0.0, lambda: (X, y), compiled=True,
                                        split_evaluations=split, max_iter=5)
        out = []
        for _ in range(600 if split else 150):
            new = adapter.step()
            if new is not None:
                out.append(new)
        return out, adapter

    fast, a = run()
    monkeypatch.setattr(sogp_kernels, 'LAPACK_AVAILABLE', False)  # f2py, generator phases
    ref, b = run()
    assert len(fast) == len(ref) >= 2
    for u, v in zip(fast, ref, strict=True):
        assert u.tobytes() == v.tobytes()
    assert a.n_evaluations == b.n_evaluations
    assert a.last_objective == b.last_objective


@pytest.mark.parametrize('compiled', [True, False])
def test_ncg_norm_and_finite_helpers_equal_numpy(monkeypatch, compiled: bool) -> None:
    from inverse_dynamics_learner import ncg

    if compiled and not sogp_kernels.LAPACK_AVAILABLE:
        pytest.skip('numba not importable')
    monkeypatch.setattr(sogp_kernels, 'LAPACK_AVAILABLE', compiled and
                        sogp_kernels.LAPACK_AVAILABLE)
    rng = np.random.default_rng(10)
    for n in (1, 3, 26, 100):
        for scale in (1e-200, 1.0, 1e150, 1e300):
            v = rng.normal(size=n) * scale
            with np.errstate(over='ignore'):  # 1e300: both overflow to inf alike
                assert ncg._norm(v) == float(np.linalg.norm(v))
            assert ncg._finite(1.0, v) is True
    big = np.full(4, 1e308)  # finite entries whose sum overflows: the exact check decides
    assert ncg._finite(0.0, big) is True
    for bad in (np.nan, np.inf, -np.inf):
        v = rng.normal(size=5)
        v[2] = bad
        assert ncg._finite(0.0, v) is False
        assert ncg._finite(bad, np.zeros(3)) is False


def _reference_advance_builds(self) -> None:
    """`SogpLearner._advance_builds` before speed pass 6 (gathers by index arrays)."""
    if self._build is None:
        self._build = self._new_build()
    b = self._build
    budget = self.rebuild_updates_per_tick
    while budget > 0 and b.prefix_pos < len(b.prefixes):
        j = b.prefixes[b.prefix_pos][0]
        end = b.prefix_pos
        while end < len(b.prefixes) and end - b.prefix_pos < budget and (
                b.prefixes[end][0] == j):
            end += 1
        chunk = b.prefixes[b.prefix_pos:end]
        Y = np.zeros((len(chunk), self.n_joints))
        Y[:, j] = [p[2] for p in chunk]
        if b.theta is not None:
            Y[:, j] += self._prior_delta(np.array([p[1] for p in chunk]), b.theta)[:, j]
        b.shadow.update_batch(np.array([p[1] for p in chunk]), Y,
                              np.array([p[3] for p in chunk]), outputs=[j])
        budget -= end - b.prefix_pos
        b.prefix_pos = end
    b.next_id = max(b.next_id, self._oldest_replay_id())
    newest = self.gp.n_observed
    count = min(budget, newest - b.next_id)
    if count > 0:
        ids = np.arange(b.next_id, b.next_id + count, dtype=np.int64)
        rows = ids % self.replay_size
        if b.theta is not None:
            R = self._rb_t[rows] - self.prior.torques(self._rb_x[rows], b.theta)
        else:
            R = self._rb_r[rows]
            if self.adaptive_prior:
                stale = ids < self._prior_fresh_id
                if stale.any():
                    rs = rows[stale]
                    R = R.copy()
                    R[stale] = self._rb_t[rs] - self.prior.torques(self._rb_x[rs], None)
        if self._rb_m[rows[:, None], b.joint_index].all():
            b.shadow.update_batch(self._rb_z[rows], R, ids, outputs=b.joint_index)
        else:
            for k, (i, sample_id) in enumerate(zip(rows, ids, strict=True)):
                for j in b.joints:
                    if self._rb_m[i, j]:
                        b.shadow.update_output(j, self._rb_z[i], float(R[k, j]), int(sample_id))
        b.next_id += count
    if b.prefix_pos == len(b.prefixes) and b.next_id >= newest:
        for j in b.joints:
            self.gp.install_output(j, b.shadow, j)
            self.n_swaps[j] += 1
        if b.theta is not None:
            self._swap_prior(b.theta)
        self._build = None


@pytest.mark.parametrize('stuck', [0.0, 0.3])
def test_learner_builds_equal_the_reference_through_wraps_and_prior_refreshes(
        stuck: float) -> None:
    # the default learner (adaptive prior, prior refreshes, replay swaps) with a small replay
    # buffer, so that builds read rows across the ring's wrap and stale rows; with stuck > 0
    # some labels are not learned (the per-sample path)
    import types

    from inverse_dynamics_learner.learner_setup import build_learner_component
    from sim_node.cli import load_run_config
    from sim_node.scenario import learner_prior

    config = load_run_config(None, ['learner.sogp.replay_size=37',
                                    'learner.prior_rls.refresh_samples=60',
                                    f'learner.sogp.stuck_velocity={stuck}'])

    def make():
        lc = build_learner_component(config['learner'], learner_prior(config),
                                     report_timing=False)
        return lc.learner

    fast, ref = make(), make()
    ref._advance_builds = types.MethodType(_reference_advance_builds, ref)
    rng = np.random.default_rng(11)
    t = np.arange(400)[:, None] * 0.01
    w = np.linspace(0.7, 1.9, 6)[None, :]
    q, qd, qdd = np.sin(w * t), w * np.cos(w * t), -w * w * np.sin(w * t)
    tau = 3 * np.sin(q) + 0.5 * qd + 0.1 * rng.normal(size=q.shape)
    for i in range(400):
        for lrn in (fast, ref):
            lrn.observe(q[i], qd[i], qdd[i], tau[i])
            lrn.tick()
            if i % 20 == 5:
                lrn.rebuild()
        a, b = fast.predict(q[i], qd[i], qdd[i]), ref.predict(q[i], qd[i], qdd[i])
        assert a[0].tobytes() == b[0].tobytes() and a[1].tobytes() == b[1].tobytes()
    assert fast.n_swaps.sum() == ref.n_swaps.sum() > 20
    assert fast.n_prior_refreshes == ref.n_prior_refreshes > 0
    if stuck:
        assert fast.n_stuck_labels.sum() > 0
