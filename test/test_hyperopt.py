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


"""Tests for online hyperparameter adaptation and batch fit (inverse_dynamics_learner.hyperopt)."""

from __future__ import annotations

from inverse_dynamics_learner import sogp_kernels
from inverse_dynamics_learner.hyperopt import (
    batch_fit,
    default_log_bounds,
    HyperparameterAdapter,
    initial_guess,
)
from inverse_dynamics_learner.kernels import make_kernel
import inverse_dynamics_learner.nlml as nlml_module
from inverse_dynamics_learner.nlml import NLMLObjective
import numpy as np
import pytest


def _target(X: np.ndarray) -> np.ndarray:
    # depends strongly on inputs 0 and 1, weakly on 2, not at all on 3: ARD should find that
    return np.sin(2.0 * X[:, 0]) + 0.5 * X[:, 1] ** 2 + 0.1 * X[:, 2]


def _data(n: int, seed: int, d: int = 4):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.5, 1.5, size=(n, d))
    return X, _target(X) + 0.05 * rng.normal(size=n)


def _gp_rmse(kernel, log_noise: float, X, y, Xt, yt) -> float:
    """Held-out RMSE of exact GP mean prediction (dense solve, independent of the library)."""
    K = kernel(X) + np.exp(log_noise) * np.eye(len(y))
    mean = kernel(Xt, X) @ np.linalg.solve(K, y)
    return float(np.sqrt(np.mean((mean - yt) ** 2)))


POOR_GUESS = {'amplitude': 0.01, 'length_scale': 20.0}  # tiny signal, far too smooth
POOR_LOG_NOISE = 0.0  # σ_n² = 1, twenty times the signal variance guess


@pytest.mark.parametrize('kernel_type', ['se', 'ard'])
def test_adaptation_lowers_objective_and_test_error(kernel_type: str) -> None:
    X, y = _data(60, seed=0)
    Xt, yt = _data(400, seed=1)
    yt = _target(Xt)
    k0 = make_kernel(kernel_type, 4, **POOR_GUESS)
    adapter = HyperparameterAdapter(k0, POOR_LOG_NOISE, lambda: (X, y))
    obj = NLMLObjective(X, y, kernel_type)
    f_start = obj(adapter.log_params)[0]
    rmse_start = _gp_rmse(k0, POOR_LOG_NOISE, X, y, Xt, yt)
    accepted_values = [f_start]
    for _ in range(1500):
        new = adapter.step()
        if new is not None:
            np.testing.assert_array_equal(new, adapter.log_params)
            accepted_values.append(obj(new)[0])
    assert adapter.n_accepted >= 2 and adapter.n_runs >= 3  # restarts keep it going
    assert np.all(np.diff(accepted_values) < 0)  # every accepted run lowered the NLML
    assert accepted_values[-1] < f_start - 10.0
    rmse_end = _gp_rmse(adapter.kernel, adapter.log_noise, X, y, Xt, yt)
    assert rmse_end < 0.5 * rmse_start
    # the online result is close to the batch optimum on the same data
    fit = batch_fit(X, y, k0, POOR_LOG_NOISE)
    assert accepted_values[-1] == pytest.approx(fit.nlml, abs=0.05 * abs(fit.nlml) + 0.5)
    if kernel_type == 'ard':  # the irrelevant input gets the longest length scale
        assert np.argmax(adapter.kernel.length_scales) == 3


def test_at_most_one_nlml_evaluation_per_step(nlml_phases) -> None:
    calls = nlml_phases
    X, y = _data(40, seed=2)
    adapter = HyperparameterAdapter(make_kernel('ard', 4, **POOR_GUESS), 0.0, lambda: (X, y))
    phases = set()
    for _ in range(400):
        before = calls['evaluations']
        phases.add(adapter.phase)
        adapter.step()
        assert calls['evaluations'] - before <= 1
    assert calls['evaluations'] == adapter.n_evaluations > 100
    assert calls['phases'] == nlml_module.EVALUATION_PHASES * calls['evaluations']
    assert {'start_run', 'line_search_start', 'line_search', 'update'} <= phases


@pytest.mark.parametrize('kernel_type,compiled', [('ard', True), ('ard', False), ('se', None)])
def test_split_evaluations_take_the_same_path_one_phase_per_step(
        nlml_phases, kernel_type: str, compiled: bool | None) -> None:
    # The split adapter evaluates each segment's point ahead, one phase per step: the same
    # points, values and accepted parameters as the unsplit one (bit for bit), in more steps.
    if compiled and not sogp_kernels.AVAILABLE:
        pytest.skip('numba not installed')
    calls = nlml_phases
    X, y = _data(40, seed=3)
    kernel = make_kernel(kernel_type, 4, **POOR_GUESS)

    def run(split: bool, steps: int):
        adapter = HyperparameterAdapter(kernel, 0.0, lambda: (X, y), compiled=compiled,
                                        split_evaluations=split, max_iter=4)
        accepted, per_step = [], []
        while len(accepted) < 3 and adapter.n_steps < steps:
            before = dict(calls)
            new = adapter.step()
            per_step.append((calls['evaluations'] - before['evaluations'],
                             calls['phases'] - before['phases']))
            if new is not None:
                accepted.append(new)
        return adapter, accepted, np.array(per_step)

    plain, accepted_plain, _ = run(False, 2000)
    split, accepted_split, per_step = run(True, 20000)
    assert len(accepted_plain) == 3 and len(accepted_split) == 3
    for a, b in zip(accepted_plain, accepted_split, strict=True):
        np.testing.assert_array_equal(a, b)
    assert split.n_evaluations == plain.n_evaluations
    assert split.last_objective == plain.last_objective
    assert per_step[:, 1].max() == 1  # never more than one phase in a step
    assert per_step[:, 0].sum() == split.n_evaluations  # every evaluation was run ahead
    # the segments' evaluations were all answered from the phases run ahead
    assert split._objective is None or split._objective.n_ahead_missed == 0
    assert split.n_steps > 3 * plain.n_steps


def test_split_evaluation_is_dropped_by_set_log_params() -> None:
    X, y = _data(30, seed=4)
    adapter = HyperparameterAdapter(make_kernel('ard', 4), 0.0, lambda: (X, y),
                                    split_evaluations=True)
    adapter.step()  # snapshot
    adapter.step()  # first phase of the first evaluation
    assert adapter._pending is not None
    adapter.set_log_params(adapter.log_params + 0.1)
    assert adapter._pending is None and adapter.phase == 'start_run'
    for _ in range(40):  # runs again from the new point
        adapter.step()
    assert adapter.n_evaluations >= 5


def test_split_evaluations_must_be_a_bool() -> None:
    with pytest.raises(ValueError, match='split_evaluations must be True or False'):
        HyperparameterAdapter(make_kernel('ard', 4), 0.0, lambda: (None, None),
                              split_evaluations=1)


def test_snapshot_is_taken_once_per_run_and_stays_fixed() -> None:
    Xall, yall = _data(200, seed=3)
    state = {'n': 20, 'calls': 0}

    def growing_buffer():
        state['calls'] += 1
        n = state['n']
        state['n'] += 7  # the live data keep changing between snapshots
        return Xall[:n], yall[:n]

    adapter = HyperparameterAdapter(
        make_kernel('se', 4, **POOR_GUESS), 0.0, growing_buffer, max_iter=3
    )
    sizes = []
    for _ in range(300):
        was_running = adapter.running
        adapter.step()
        if not was_running:
            sizes.append(adapter.last_buffer_size)
    assert state['calls'] == adapter.n_runs == len(sizes) >= 3
    assert sizes == list(range(20, 20 + 7 * len(sizes), 7))


def test_waits_for_minimum_buffer_without_evaluating() -> None:
    X, y = _data(30, seed=4)
    n = {'rows': 5}
    adapter = HyperparameterAdapter(
        make_kernel('se', 4), 0.0, lambda: (X[: n['rows']], y[: n['rows']]), min_buffer=10
    )
    for _ in range(3):
        assert adapter.step() is None
        assert adapter.phase == 'waiting_for_data' and adapter.n_evaluations == 0
    n['rows'] = 30
    adapter.step()
    assert adapter.n_evaluations == 1 and adapter.running


def test_no_improvement_keeps_parameters_and_restarts() -> None:
    X, y = _data(50, seed=5)
    fit = batch_fit(X, y, make_kernel('ard', 4), -3.0, max_iter=500)
    adapter = HyperparameterAdapter(
        fit.kernel, fit.log_noise, lambda: (X, y), tol_grad_abs=1e3  # "converged" at once
    )
    lp = adapter.log_params
    for _ in range(5):
        assert adapter.step() is None
    assert adapter.n_rejected == adapter.n_runs == 5 and adapter.n_accepted == 0
    np.testing.assert_array_equal(adapter.log_params, lp)
    assert 'rejected' in adapter.last_status


def test_results_stay_within_bounds() -> None:
    X, y = _data(60, seed=6)
    lo, hi = default_log_bounds('ard', 4)
    hi[0] = np.log(0.05)  # amplitude capped well below the signal variance (~0.4)
    lo[-1] = np.log(0.2)  # noise floor well above the true 0.0025
    adapter = HyperparameterAdapter(
        make_kernel('ard', 4, amplitude=0.01, length_scale=5.0), np.log(0.5), lambda: (X, y),
        bounds=(lo, hi),
    )
    obj = NLMLObjective(X, y, 'ard')
    f_prev = obj(adapter.log_params)[0]
    phases = set()
    for _ in range(1500):
        phases.add(adapter.phase)
        new = adapter.step()
        if new is not None:
            assert np.all(new >= lo) and np.all(new <= hi)
            f_new = obj(new)[0]
            assert f_new < f_prev
            f_prev = f_new
    assert adapter.n_accepted >= 1
    lp = adapter.log_params
    assert lp[0] == pytest.approx(hi[0], abs=1e-2) and lp[-1] == pytest.approx(lo[-1], abs=1e-2)
    assert 'verify' in phases  # results beyond the bounds were clipped and re-evaluated


def test_relative_noise_floor_holds_for_every_accepted_result() -> None:
    # noise-free data: without a floor the NLML drives σ_n² far below 1e-3·θ1
    rng = np.random.default_rng(8)
    X = rng.uniform(-1.5, 1.5, size=(60, 4))
    y = _target(X)
    k0 = make_kernel('ard', 4, amplitude=0.3, length_scale=1.0)
    free = HyperparameterAdapter(k0, np.log(0.01), lambda: (X, y))
    floored = HyperparameterAdapter(k0, np.log(0.01), lambda: (X, y), min_noise_ratio=1e-2)
    obj = NLMLObjective(X, y, 'ard')
    f_prev = obj(floored.log_params)[0]
    for _ in range(1500):
        free.step()
        new = floored.step()
        if new is not None:
            assert new[-1] - new[0] >= np.log(1e-2) - 1e-12  # σ_n² >= 0.01·θ1 exactly
            f_new = obj(new)[0]  # the plain NLML (no wall) also decreases: a real optimum
            assert f_new < f_prev
            f_prev = f_new
    assert free.n_accepted >= 1 and floored.n_accepted >= 1
    assert free.log_params[-1] - free.log_params[0] < np.log(1e-3)  # the floor was binding
    assert floored.log_params[-1] - floored.log_params[0] < np.log(1e-2) + 0.2


def test_relative_noise_floor_wall_gradient_matches_finite_differences() -> None:
    from inverse_dynamics_learner.hyperopt import _Objective

    X, y = _data(25, seed=9)
    lo, hi = default_log_bounds('ard', 4)
    obj = _Objective(X, y, 'ard', None, lo, hi, 100.0, np.log(1e-2))
    lp = np.r_[np.log(0.5), np.zeros(4), np.log(1e-4)]  # noise 100× below the floor
    f, g = obj(lp)
    f_plain, _ = NLMLObjective(X, y, 'ard')(lp)
    short = np.log(1e-2) - (lp[-1] - lp[0])
    assert f == pytest.approx(f_plain + 50.0 * short ** 2, rel=1e-12)
    h = 1e-6
    fd = np.array([(obj(lp + h * e)[0] - obj(lp - h * e)[0]) / (2 * h) for e in np.eye(6)])
    np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-5)


def test_bad_buffer_raises_and_leaves_state_unchanged() -> None:
    X, y = _data(30, seed=7)
    box = {'data': (X, y)}
    adapter = HyperparameterAdapter(make_kernel('ard', 4), 0.0, lambda: box['data'])
    for _ in range(7):
        adapter.step()
    X_nan = X.copy()
    X_nan[3, 1] = np.nan
    for bad in [(X_nan, y), (X[:, :3], y), (X, y[:-1]), (X, np.full(30, np.inf))]:
        box['data'] = bad
        adapter.set_log_params(adapter.log_params)  # abort the run: next step snapshots
        before = (adapter.log_params, adapter.diagnostics())
        with pytest.raises(ValueError, match='buffer'):
            adapter.step()
        np.testing.assert_array_equal(adapter.log_params, before[0])
        assert adapter.diagnostics() == before[1]


@pytest.mark.parametrize(
    'kwargs',
    [
        {'log_noise': np.nan},
        {'buffer': None},
        {'min_buffer': 1},
        {'max_iter': -1},
        {'sigma0': 0.0},
        {'bounds': (np.zeros(6), np.zeros(6))},
        {'bounds': (np.zeros(3), np.ones(3))},
        {'prior_std': -1.0},
        {'bound_penalty': 0.0},
        {'min_noise_ratio': -1e-3},
        {'min_noise_ratio': np.nan},
        {'kernel': 'se'},
    ],
)
def test_bad_settings_raise_value_error(kwargs) -> None:
    args = {'kernel': make_kernel('ard', 4), 'log_noise': 0.0, 'buffer': lambda: _data(20, 0)}
    args.update(kwargs)
    with pytest.raises(ValueError):
        HyperparameterAdapter(**args)


def test_batch_fit_methods_agree_and_improve() -> None:
    X, y = _data(80, seed=8)
    Xt = _data(300, seed=9)[0]
    yt = _target(Xt)
    k_init, ln_init = initial_guess(X, y, 'ard')
    assert k_init.d == 4 and np.isfinite(ln_init)
    fits = {m: batch_fit(X, y, k_init, ln_init, max_iter=300, method=m) for m in ('lbfgs', 'ncg')}
    for fit in fits.values():
        assert fit.nlml < fit.nlml_initial - 10.0
        direct = NLMLObjective(X, y, 'ard')(fit.log_params)[0]
        assert fit.nlml == pytest.approx(direct, rel=1e-10)
        assert _gp_rmse(fit.kernel, fit.log_noise, X, y, Xt, yt) < 0.5 * _gp_rmse(
            k_init, ln_init, X, y, Xt, yt
        )
    assert fits['ncg'].nlml == pytest.approx(fits['lbfgs'].nlml, abs=0.1)
    with pytest.raises(ValueError, match='method'):
        batch_fit(X, y, k_init, ln_init, method='adam')
    with pytest.raises(ValueError, match='batch_fit'):
        batch_fit(X[:, :3], y, k_init, ln_init)
