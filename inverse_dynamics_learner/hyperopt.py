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
Online hyperparameter adaptation for one GP output, and the initial batch fit.

:class:`HyperparameterAdapter` minimises the negative log marginal likelihood (NLML,
:mod:`inverse_dynamics_learner.nlml`) of the log-hyperparameters ``[kernel log params…, log σ_n²]``
with the resumable nonlinear CG of :mod:`inverse_dynamics_learner.ncg`, one segment per
:meth:`~HyperparameterAdapter.step` (at most one NLML evaluation per call), so that it can run
inside a control loop. Each run:

1. takes a snapshot ``X (N, d), y (N,)`` from the ``buffer()`` callback (the caller supplies the
   basis vectors with their stored targets plus a window of recent samples). The snapshot stays
   fixed for the whole run: CG's line search and conjugacy assume one fixed objective (the secant
   compares gradients taken at different steps, PR compares residuals of consecutive iterations),
   and the acceptance test compares the objective before and after on the *same* data;
2. runs NCG from the current log-parameters;
3. accepts the result only if it is finite, inside the bounds and lowers the objective on the
   snapshot (if the best point lies outside the bounds it is clipped and re-evaluated in one extra
   step, phase ``"verify"``); otherwise the old parameters stay;
4. the next :meth:`~HyperparameterAdapter.step` starts a new run from the current point on a fresh
   snapshot, so adaptation continues for the life of the model.

The objective is NLML + optional weak Gaussian prior on the log-parameters + a soft quadratic
wall ``½·w·dist(φ, [lower, upper])²`` (``bound_penalty`` w, zero inside the bounds) that keeps
NCG (an unconstrained method) near the box, and optionally the same wall on a *relative* noise
floor log σ_n² − log θ1 ≥ log ρ (``min_noise_ratio`` ρ).  The floor is there for the sparse
online GP: the snapshot (BVs + a short window) is fitted almost exactly by the exact GP, so the
NLML drives σ_n² towards 0, but the online model with its M basis vectors cannot represent the
function that well; with σ_n² far below its approximation error every projected update pulls
the mean through the newest sample and the model chases the current part of the trajectory.

:func:`batch_fit` fits the initial hyperparameters on a short recording ("motor babbling") with
scipy's L-BFGS-B, which handles the bounds exactly (``method="ncg"`` uses the same NCG instead).
"""

from __future__ import annotations

from collections.abc import Callable, Generator
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import minimize

from . import sogp_kernels
from .kernels import Kernel, KERNEL_TYPES, make_kernel
from .ncg import NonlinearConjugateGradient
from .nlml import LogNormalPrior, n_log_params, NLMLObjective, run_phases

_F64 = np.dtype(np.float64)

__all__ = [
    'DEFAULT_AMPLITUDE_RANGE',
    'DEFAULT_INV_SQ_LENGTH_RANGE',
    'DEFAULT_NOISE_RANGE',
    'BatchFitResult',
    'HyperparameterAdapter',
    'batch_fit',
    'default_log_bounds',
    'initial_guess',
]

DEFAULT_AMPLITUDE_RANGE = (1e-6, 1e6)
"""Default bounds on θ1 = k(x, x) (target units², e.g. (N·m)²)."""
DEFAULT_INV_SQ_LENGTH_RANGE = (5e-7, 5e3)
"""Default bounds on θ2 (input units⁻²): length scales ℓ = 1/sqrt(2θ2) from 0.01 to 1000."""
DEFAULT_NOISE_RANGE = (1e-8, 1e4)
"""Default bounds on the noise variance σ_n² (target units²)."""


def default_log_bounds(kernel_type: str, d: int) -> tuple[np.ndarray, np.ndarray]:
    """
    Return (lower, upper) bounds (P+1,) on the log-parameters from the DEFAULT_* ranges.

    Intended for inputs scaled to O(1) (see :mod:`inverse_dynamics_learner.scaling`).
    """
    p = n_log_params(kernel_type, d)
    lo = np.empty(p)
    hi = np.empty(p)
    lo[0], hi[0] = np.log(DEFAULT_AMPLITUDE_RANGE)
    lo[1:-1], hi[1:-1] = np.log(DEFAULT_INV_SQ_LENGTH_RANGE)
    lo[-1], hi[-1] = np.log(DEFAULT_NOISE_RANGE)
    return lo, hi


def _check_bounds(bounds: Any, p: int) -> tuple[np.ndarray, np.ndarray]:
    try:
        lo = np.array(bounds[0], dtype=np.float64)
        hi = np.array(bounds[1], dtype=np.float64)
    except (TypeError, IndexError, ValueError):
        raise ValueError(f'bounds must be a pair (lower, upper) of arrays ({p},)') from None
    lo = np.broadcast_to(lo, (p,)).copy() if lo.ndim == 0 else lo
    hi = np.broadcast_to(hi, (p,)).copy() if hi.ndim == 0 else hi
    if lo.shape != (p,) or hi.shape != (p,):
        raise ValueError(
            f'bounds must be a pair (lower, upper) of arrays ({p},), got {lo.shape}, {hi.shape}'
        )
    if not (np.isfinite(lo).all() and np.isfinite(hi).all()) or (lo >= hi).any():
        raise ValueError('bounds must be finite with lower < upper in every entry')
    return lo, hi


def _check_data(X: Any, y: Any, d: int | None, where: str) -> tuple[np.ndarray, np.ndarray]:
    Xa = np.asarray(X, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    if Xa.ndim != 2 or (d is not None and Xa.shape[1] != d):
        want = f'(N, {d})' if d is not None else '(N, d)'
        raise ValueError(f'{where}: X must have shape {want}, got {Xa.shape}')
    if ya.shape != (Xa.shape[0],):
        raise ValueError(f'{where}: y must have shape ({Xa.shape[0]},), got {ya.shape}')
    if not (np.isfinite(Xa).all() and np.isfinite(ya).all()):
        raise ValueError(f'{where}: X and y must contain only finite values (no NaN/Inf)')
    return Xa, ya


class _Objective:
    """NLML (+ prior) + soft bound walls; (inf, nan) when K is not positive definite."""

    def __init__(
        self,
        X: np.ndarray,
        y: np.ndarray,
        kernel_type: str,
        prior: LogNormalPrior | None,
        lower: np.ndarray,
        upper: np.ndarray,
        weight: float,
        log_noise_ratio: float = -np.inf,
        compiled: bool | None = None,
    ) -> None:
        self.nlml = NLMLObjective(X, y, kernel_type, prior=prior, raise_on_failure=False,
                                  compiled=compiled)
        #: the NLML runs in one piece (`_call_direct`): compiled ARD with the LAPACK kernels
        self._direct = self.nlml.direct
        self.lower = lower
        self.upper = upper
        self.weight = weight
        self.log_noise_ratio = log_noise_ratio
        self.first_f: float | None = None
        self._ahead: tuple[np.ndarray, tuple[float, np.ndarray]] | None = None
        #: calls at another point than the one evaluated ahead (0 unless misused)
        self.n_ahead_missed = 0

    def __call__(self, lp: np.ndarray) -> tuple[float, np.ndarray]:
        ahead = self._ahead
        if ahead is not None:
            self._ahead = None
            if np.array_equal(ahead[0], lp):  # evaluated ahead, phase by phase
                return ahead[1]
            self.n_ahead_missed += 1
        if (self._direct and type(lp) is np.ndarray and lp.dtype == _F64
                and lp.shape == self.lower.shape):
            return self._call_direct(lp)
        return run_phases(self.phases(lp))

    def _call_direct(self, lp: np.ndarray) -> tuple[float, np.ndarray]:
        """
        Run the call in one piece (compiled NLML with its LAPACK kernels): the same bits.

        One compiled pass classifies lp (finite; outside the box, i.e. the wall's excess is
        nonzero; |lp| > 708 for exp), instead of the checks of `phases` and the NLML's.
        """
        flags = sogp_kernels.log_params_flags(lp, self.lower, self.upper)
        if not flags & 1:
            return float('inf'), np.full(lp.shape, np.nan)
        f, g = self.nlml.evaluate_unchecked(lp, bool(flags & 4))
        return self._walls(lp, f, g, bool(flags & 2))

    def phases(self, lp: np.ndarray) -> Generator[None, None, tuple[float, np.ndarray]]:
        """Return the call's evaluation as a generator of resumable phases, as the NLML's."""
        if not np.isfinite(lp).all():
            return float('inf'), np.full(lp.shape, np.nan)
        f, g = yield from self.nlml.phases(lp)
        excess = np.maximum(lp - self.upper, 0.0) - np.maximum(self.lower - lp, 0.0)
        return self._walls(lp, f, g, bool(excess.any()), excess)

    def _walls(self, lp: np.ndarray, f: float, g: np.ndarray, outside: bool,
               excess: np.ndarray | None = None) -> tuple[float, np.ndarray]:
        """Add the soft walls to the NLML's (f, g) at lp; ``outside``: excess is nonzero."""
        if outside:
            if excess is None:
                excess = np.maximum(lp - self.upper, 0.0) - np.maximum(self.lower - lp, 0.0)
            f = f + 0.5 * self.weight * float(excess @ excess)
            g = g + self.weight * excess
        # relative noise floor: log σ_n² − log θ1 >= log_noise_ratio (soft wall as above)
        short = self.log_noise_ratio - (lp[-1] - lp[0])
        if short > 0:
            f = f + 0.5 * self.weight * short * short
            g = g.copy()
            g[-1] -= self.weight * short
            g[0] += self.weight * short
        if self.first_f is None:
            self.first_f = f
        return f, g

    def evaluated_ahead(self, lp: np.ndarray, value: tuple[float, np.ndarray]) -> None:
        """Keep ``value`` = phases(lp)'s result for the next call at exactly lp (not copied)."""
        self._ahead = (lp, value)


class HyperparameterAdapter:
    """
    Online NLML minimisation for ONE GP output, one NCG segment per :meth:`step`.

    ``kernel``: the current kernel (its type and log-parameters are the starting point);
    ``log_noise``: log σ_n² (noise variance in target units²); ``buffer``: callable returning the
    data snapshot ``(X (N, d), y (N,))`` (y = targets minus prior mean) at the start of each run.

    Keyword options (defaults in brackets): ``max_iter`` CG iterations per run [10];
    ``max_line_search`` [25, as in the paper]; ``tol_grad`` relative gradient tolerance [1e-3];
    ``tol_grad_abs`` absolute gradient-norm tolerance [0];
    ``tol_line_search`` in log units [1e-3]; ``sigma0`` secant probe distance in log units [0.05];
    ``max_step`` trust radius per step in log units [2.0, a factor e² ≈ 7.4]; ``min_buffer``
    minimum N before a run starts [10]; ``bounds`` (lower, upper) arrays (P+1,) in log units
    [:func:`default_log_bounds`]; ``prior_std`` std (scalar or (P+1,)) of a weak Gaussian prior on
    the log-parameters centred on the *initial* values [None = no prior]; ``bound_penalty``
    weight of the soft walls [100 per log-unit²]; ``min_noise_ratio`` ρ: relative noise floor
    σ_n² ≥ ρ·θ1, a soft wall like the bounds, enforced on the accepted result [0 = none];
    ``compiled``: the NLML + gradient of the ARD kernel in numba (True), numpy (False), numba if
    importable (None, default), see :class:`~inverse_dynamics_learner.nlml.NLMLObjective`;
    ``split_evaluations`` [False]: spread every NLML evaluation over
    :data:`~inverse_dynamics_learner.nlml.EVALUATION_PHASES` calls of :meth:`step` (kernel
    matrix; Cholesky; L⁻¹; K⁻¹ and gradient) and a run's snapshot over one more, so that one
    call does about a quarter of an evaluation (for tick rates near 1 kHz). The optimiser's
    path is the same, bit for bit; it only takes more calls.

    Counters for diagnostics: ``n_steps``, ``n_evaluations``, ``n_runs``, ``n_accepted``,
    ``n_rejected``, ``last_status``, ``last_improvement`` (objective decrease of the last
    accepted run), ``last_objective``.
    """

    def __init__(
        self,
        kernel: Kernel,
        log_noise: float,
        buffer: Callable[[], tuple[np.ndarray, np.ndarray]],
        *,
        max_iter: int = 10,
        max_line_search: int = 25,
        tol_grad: float = 1e-3,
        tol_grad_abs: float = 0.0,
        tol_line_search: float = 1e-3,
        sigma0: float = 0.05,
        max_step: float = 2.0,
        min_buffer: int = 10,
        bounds: tuple[Any, Any] | None = None,
        prior_std: Any | None = None,
        bound_penalty: float = 100.0,
        min_noise_ratio: float = 0.0,
        compiled: bool | None = None,
        split_evaluations: bool = False,
    ) -> None:
        """Validate the settings; no evaluation happens before the first :meth:`step`."""
        if not isinstance(split_evaluations, bool):
            raise ValueError(f'split_evaluations must be True or False, got {split_evaluations!r}')
        #: one NLML evaluation spread over several steps (see the class docstring)
        self.split_evaluations = split_evaluations
        self._pending: tuple[np.ndarray, Generator[None, None, Any]] | None = None
        sogp_kernels.check_compiled(compiled, require_numba=False)  # the NLML checks numba
        #: NLML + gradient in numba (True), numpy (False) or numba if importable (None)
        self.compiled = compiled
        if not isinstance(kernel, Kernel) or kernel.kernel_type not in KERNEL_TYPES:
            raise ValueError('kernel must be a SquaredExponential or ARDSquaredExponential')
        ln = float(log_noise) if np.isscalar(log_noise) else float('nan')
        if not np.isfinite(ln):
            raise ValueError(f'log_noise must be a finite number (log σ_n²), got {log_noise!r}')
        if not callable(buffer):
            raise ValueError('buffer must be callable: buffer() -> (X (N, d), y (N,))')
        if isinstance(min_buffer, bool) or not isinstance(min_buffer, int) or min_buffer < 2:
            raise ValueError(f'min_buffer must be an integer ≥ 2, got {min_buffer!r}')
        bp = float(bound_penalty)
        if not (np.isfinite(bp) and bp > 0):
            raise ValueError(f'bound_penalty must be > 0, got {bound_penalty!r}')
        nr = float(min_noise_ratio)
        if not (np.isfinite(nr) and nr >= 0):
            raise ValueError(f'min_noise_ratio must be a number >= 0, got {min_noise_ratio!r}')
        self.min_noise_ratio = nr
        self._log_noise_ratio = float(np.log(nr)) if nr > 0 else -np.inf
        self._kernel = kernel
        self._log_params = np.concatenate((kernel.log_params, [ln]))
        p = self._log_params.shape[0]
        d_for_bounds = kernel.d if kernel.d is not None else 1
        lo, hi = (
            default_log_bounds(kernel.kernel_type, d_for_bounds)
            if bounds is None
            else _check_bounds(bounds, p)
        )
        if lo.shape != (p,):
            raise ValueError(f'bounds must have shape ({p},)')
        self._lower, self._upper = lo, hi
        if prior_std is None:
            self._prior = None
        else:
            try:
                self._prior = LogNormalPrior(self._log_params.copy(), prior_std)
                self._prior(self._log_params)
            except ValueError as exc:
                raise ValueError(f'prior_std must be > 0, scalar or ({p},): {exc}') from None
        self._ncg_kwargs: dict[str, Any] = {
            'max_iter': max_iter,
            'max_line_search': max_line_search,
            'tol_grad': tol_grad,
            'tol_grad_abs': tol_grad_abs,
            'tol_line_search': tol_line_search,
            'sigma0': sigma0,
            'max_step': max_step,
            'sigma0_is_distance': True,
        }
        # validate the NCG settings once, now (raises ValueError naming the argument)
        NonlinearConjugateGradient(lambda x: (0.0, x), self._log_params, **self._ncg_kwargs)
        self._buffer = buffer
        self.min_buffer = min_buffer
        self.bound_penalty = bp
        self._ncg: NonlinearConjugateGradient | None = None
        self._objective: _Objective | None = None
        self._verify_x: np.ndarray | None = None
        self._phase = 'start_run'
        self.n_steps = 0
        self.n_evaluations = 0
        self.n_runs = 0
        self.n_accepted = 0
        self.n_rejected = 0
        self.last_status = ''
        self.last_improvement = 0.0
        self.last_objective = float('nan')
        self.last_buffer_size = 0

    # ------------------------------------------------------------------ state
    @property
    def kernel(self) -> Kernel:
        """Return the kernel with the currently accepted log-parameters."""
        return self._kernel

    @property
    def log_noise(self) -> float:
        """Return the currently accepted log σ_n² (noise variance in target units²)."""
        return float(self._log_params[-1])

    @property
    def log_params(self) -> np.ndarray:
        """Return the currently accepted [kernel log params…, log σ_n²] (P+1,) (a copy)."""
        return self._log_params.copy()

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the (lower, upper) log-parameter bounds, each (P+1,) (copies)."""
        return self._lower.copy(), self._upper.copy()

    @property
    def phase(self) -> str:
        """
        Return what the next :meth:`step` does.

        ``"start_run"`` (take a snapshot and evaluate at the current point),
        ``"waiting_for_data"`` (last snapshot had fewer than ``min_buffer`` rows; retry),
        an NCG phase (``"line_search_start"``, ``"line_search"``, ``"update"``), or
        ``"verify"`` (evaluate the clipped result).
        """
        if self._verify_x is not None:
            return 'verify'
        if self._ncg is not None:
            return self._ncg.phase
        return self._phase

    @property
    def running(self) -> bool:
        """Return True while a run (snapshot + NCG) is in progress."""
        return self._ncg is not None or self._verify_x is not None

    def set_log_params(self, log_params: Any) -> None:
        """Replace the current log-parameters (P+1,) (e.g. after a batch fit); aborts any run."""
        lp = np.array(log_params, dtype=np.float64)
        if lp.shape != self._log_params.shape or not np.isfinite(lp).all():
            raise ValueError(
                f'log_params must be a finite array of shape {self._log_params.shape}, '
                f'got shape {lp.shape}'
            )
        self._kernel = self._kernel.with_log_params(lp[:-1])
        self._log_params = lp
        self._abort()

    def _abort(self) -> None:
        if self._pending is not None:
            self._pending[1].close()
            self._pending = None
        self._ncg = None
        self._objective = None
        self._verify_x = None
        self._phase = 'start_run'

    # ------------------------------------------------------------------ driving
    def step(self) -> np.ndarray | None:
        """
        Run one segment (≤ 1 NLML evaluation; with ``split_evaluations`` one phase of one).

        Returns the new log-parameters (P+1,) when a run finishes and its result is accepted,
        else None. Raises ValueError (state unchanged) if ``buffer()`` returns malformed data.
        """
        out = self._step_split() if self.split_evaluations else self._segment()
        self.n_steps += 1
        return out

    def _segment(self) -> np.ndarray | None:
        """Run the next segment, with its one evaluation (answered ahead when split)."""
        if self._verify_x is not None:
            return self._step_verify()
        if self._ncg is None:
            return self._start_run()
        ncg = self._ncg
        before = ncg.n_evaluations
        ncg.step()
        self.n_evaluations += ncg.n_evaluations - before
        return self._conclude() if ncg.finished else None

    def _step_split(self) -> np.ndarray | None:
        """
        One phase: a run's snapshot, or one phase of the next segment's evaluation.

        The segment's point is known before it runs (``pending_point``; the clipped point to
        verify), so it is evaluated ahead phase by phase; the call that runs the last phase
        also runs the segment, whose evaluation is then answered from that result.
        """
        if self._pending is None:
            if self._verify_x is None and self._ncg is None:
                self._open_run()  # this call's work: the snapshot (or waiting for data)
                return None
            x = (self._verify_x.copy() if self._verify_x is not None
                 else self._ncg.pending_point())
            if x is None:  # this segment evaluates nothing
                return self._segment()
            assert self._objective is not None
            self._pending = (x, self._objective.phases(x))
        x, phases = self._pending
        try:
            next(phases)
        except StopIteration as stop:
            self._pending = None
            assert self._objective is not None
            self._objective.evaluated_ahead(x, stop.value)
            return self._segment()
        except BaseException:
            self._pending = None
            raise
        return None

    def _open_run(self) -> bool:
        """Take the snapshot and set up a run at the current point (False: too few rows)."""
        X, y = self._buffer()
        X, y = _check_data(X, y, self._kernel.d, 'buffer()')
        self.last_buffer_size = X.shape[0]
        if X.shape[0] < self.min_buffer:
            self._phase = 'waiting_for_data'
            return False
        objective = _Objective(
            X,
            y,
            self._kernel.kernel_type,
            self._prior,
            self._lower,
            self._upper,
            self.bound_penalty,
            self._log_noise_ratio,
            self.compiled,
        )
        self._ncg = NonlinearConjugateGradient(objective, self._log_params, **self._ncg_kwargs)
        self._objective = objective
        self.n_runs += 1
        return True

    def _start_run(self) -> np.ndarray | None:
        if not self._open_run():
            return None
        ncg = self._ncg
        assert ncg is not None
        try:
            ncg.step()  # initialise: the one evaluation of this step (objective at the start)
        except BaseException:
            self._abort()
            self.n_runs -= 1
            raise
        self.n_evaluations += ncg.n_evaluations
        return self._conclude() if ncg.finished else None

    def _conclude(self) -> np.ndarray | None:
        ncg = self._ncg
        objective = self._objective
        assert ncg is not None and objective is not None and ncg.result is not None
        res = ncg.result
        self._ncg = None
        if res.status == 'nonfinite_start' or not np.isfinite(res.f):
            return self._reject(res.status)
        x = res.x
        inside = bool(np.all(x >= self._lower) and np.all(x <= self._upper))
        floor_ok = x[-1] - x[0] >= self._log_noise_ratio
        if not (inside and floor_ok):
            self._verify_x = self._feasible(x)
            self.last_status = res.status
            return None
        return self._accept_if_better(x, res.f, res.status)

    def _feasible(self, x: np.ndarray) -> np.ndarray:
        """Return x clipped to the bounds with the noise raised to the relative floor."""
        z = np.clip(x, self._lower, self._upper)
        if z[-1] - z[0] < self._log_noise_ratio:
            z[-1] = min(z[0] + self._log_noise_ratio, self._upper[-1])
        return z

    def _step_verify(self) -> np.ndarray | None:
        objective = self._objective
        x = self._verify_x
        assert objective is not None and x is not None
        f, _ = objective(x)
        self.n_evaluations += 1
        self._verify_x = None
        status = self.last_status + '+clipped'
        if not np.isfinite(f):
            return self._reject(status)
        return self._accept_if_better(x, f, status)

    def _accept_if_better(self, x: np.ndarray, f: float, status: str) -> np.ndarray | None:
        objective = self._objective
        assert objective is not None and objective.first_f is not None
        f0 = objective.first_f
        self._objective = None
        self._phase = 'start_run'
        if not (np.isfinite(x).all() and f < f0 - 1e-12 * max(1.0, abs(f0))):
            return self._reject(status)
        self._kernel = self._kernel.with_log_params(x[:-1])
        self._log_params = x.copy()
        self.n_accepted += 1
        self.last_status = status
        self.last_improvement = float(f0 - f)
        self.last_objective = float(f)
        return x.copy()

    def _reject(self, status: str) -> None:
        self._objective = None
        self._verify_x = None
        self._phase = 'start_run'
        self.n_rejected += 1
        self.last_status = status + ':rejected'
        return None

    def diagnostics(self) -> dict[str, float | int | str]:
        """Return counters and the current parameters for logging (flat dict)."""
        out: dict[str, float | int | str] = {
            'phase': self.phase,
            'steps': self.n_steps,
            'evaluations': self.n_evaluations,
            'runs': self.n_runs,
            'accepted': self.n_accepted,
            'rejected': self.n_rejected,
            'last_status': self.last_status,
            'last_improvement': self.last_improvement,
            'last_objective': self.last_objective,
            'buffer_size': self.last_buffer_size,
            'log_noise': self.log_noise,
            'log_amplitude': float(self._log_params[0]),
        }
        return out


@dataclass(frozen=True)
class BatchFitResult:
    """
    Outcome of :func:`batch_fit`.

    ``kernel`` and ``log_noise`` (log σ_n²) are the fitted values, ``log_params`` (P+1,) both
    together; ``nlml``/``nlml_initial`` the objective after/before; ``success``/``message`` from
    the optimiser; ``method`` ``"lbfgs"`` or ``"ncg"``.
    """

    kernel: Kernel
    log_noise: float
    log_params: np.ndarray
    nlml: float
    nlml_initial: float
    n_evaluations: int
    success: bool
    message: str
    method: str


def batch_fit(
    X: Any,
    y: Any,
    kernel: Kernel,
    log_noise: float,
    max_iter: int = 200,
    *,
    method: str = 'lbfgs',
    bounds: tuple[Any, Any] | None = None,
    prior_std: Any | None = None,
) -> BatchFitResult:
    """
    Fit kernel and noise hyperparameters on a batch (N, d), (N,) by minimising the NLML.

    ``kernel``/``log_noise`` are the initial guess (see :func:`initial_guess`). ``method``:
    ``"lbfgs"`` (default; scipy L-BFGS-B, bounds exact) or ``"ncg"`` (this package's NCG with soft
    walls, result clipped to the bounds). ``max_iter`` caps optimiser iterations. The returned
    parameters are never worse than the initial guess on this data (else the guess is returned).
    O(N³) per evaluation: keep N ≲ 1000.
    """
    if not isinstance(kernel, Kernel) or kernel.kernel_type not in KERNEL_TYPES:
        raise ValueError('kernel must be a SquaredExponential or ARDSquaredExponential')
    if method not in ('lbfgs', 'ncg'):
        raise ValueError(f"method must be 'lbfgs' or 'ncg', got {method!r}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, int) or max_iter < 1:
        raise ValueError(f'max_iter must be an integer ≥ 1, got {max_iter!r}')
    ln = float(log_noise) if np.isscalar(log_noise) else float('nan')
    if not np.isfinite(ln):
        raise ValueError(f'log_noise must be a finite number (log σ_n²), got {log_noise!r}')
    Xa, ya = _check_data(X, y, kernel.d, 'batch_fit')
    if Xa.shape[0] < 2:
        raise ValueError(f'batch_fit needs at least 2 samples, got {Xa.shape[0]}')
    x0 = np.concatenate((kernel.log_params, [ln]))
    p = x0.shape[0]
    lo, hi = (
        default_log_bounds(kernel.kernel_type, Xa.shape[1])
        if bounds is None
        else _check_bounds(bounds, p)
    )
    prior = None if prior_std is None else LogNormalPrior(x0.copy(), prior_std)
    objective = _Objective(Xa, ya, kernel.kernel_type, prior, lo, hi, 100.0)
    x0c = np.clip(x0, lo, hi)
    f0, _ = objective(x0c)
    if method == 'lbfgs':
        res = minimize(
            objective,
            x0c,
            jac=True,
            method='L-BFGS-B',
            bounds=list(zip(lo, hi, strict=True)),
            options={'maxiter': max_iter},
        )
        x_best = np.clip(res.x, lo, hi)
        success, message = bool(res.success), str(res.message)
    else:
        ncg = NonlinearConjugateGradient(
            objective,
            x0c,
            max_iter=max_iter,
            tol_grad=1e-6,
            tol_line_search=1e-6,
            sigma0=0.05,
            max_step=2.0,
            sigma0_is_distance=True,
        )
        r = ncg.run_to_completion()
        x_best = np.clip(r.x, lo, hi)
        success, message = r.converged, r.status
    f_best, _ = objective(x_best)
    if not (np.isfinite(f_best) and f_best <= f0):
        x_best, f_best = x0c, f0
        success, message = False, f'no improvement over the initial guess ({message})'
    return BatchFitResult(
        kernel=kernel.with_log_params(x_best[:-1]),
        log_noise=float(x_best[-1]),
        log_params=x_best.copy(),
        nlml=float(f_best),
        nlml_initial=float(f0),
        n_evaluations=objective.nlml.n_evaluations,
        success=success,
        message=message,
        method=method,
    )


def initial_guess(X: Any, y: Any, kernel_type: str = 'ard') -> tuple[Kernel, float]:
    """
    Return a data-based starting point (kernel, log σ_n²) for X (N, d), y (N,).

    θ1 = var(y), length scale ℓ_i = std of input i (SE: the mean std), σ_n² = 0.1·var(y)
    (floors: var ≥ 1e-6, std ≥ 1e-3). A reasonable start for :func:`batch_fit`.
    """
    if not isinstance(kernel_type, str) or kernel_type not in KERNEL_TYPES:
        raise ValueError(f'kernel_type must be one of {sorted(KERNEL_TYPES)}, got {kernel_type!r}')
    Xa, ya = _check_data(X, y, None, 'initial_guess')
    if Xa.shape[0] < 2:
        raise ValueError(f'initial_guess needs at least 2 samples, got {Xa.shape[0]}')
    var = max(float(np.var(ya)), 1e-6)
    std = np.maximum(Xa.std(axis=0), 1e-3)
    ls: Any = float(std.mean()) if kernel_type == 'se' else std
    kernel = make_kernel(kernel_type, Xa.shape[1], amplitude=var, length_scale=ls)
    return kernel, float(np.log(0.1 * var))
