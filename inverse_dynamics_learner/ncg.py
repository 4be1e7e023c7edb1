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
Nonlinear conjugate gradient (Polak–Ribière, secant line search) as a resumable state machine.

The method is Shewchuk's "nonlinear CG with secant line search and Polak–Ribière" (J. R.
Shewchuk, *An Introduction to the Conjugate Gradient Method Without the Agonizing Pain*, 1994,
§14 and Appendix B4), without preconditioning. It minimises a smooth f: Rⁿ → R given
``fun_grad(x (n,)) -> (f, grad (n,))``.

The paper (Algorithm 2) splits the method into atomic segments so that one segment runs per control
tick; each :meth:`NonlinearConjugateGradient.step` call runs exactly one of them and calls
``fun_grad`` **at most once**:

=====================  ==================  =======================================================
phase                  paper lines         work
=====================  ==================  =======================================================
``"initialise"``       1–2                 r ← −f'(x), d ← r (one evaluation)
``"line_search_start"`` 3–5                j ← 0, η_prev ← f'(x + σ0 d)ᵀd (one evaluation)
``"line_search"``      6–12 (one pass)     η ← f'(x)ᵀd, α ← α·η/(η_prev − η), x ← x + αd (one
                                           evaluation; none in the first pass, where x is the
                                           line start whose gradient is already known)
``"update"``           13–18               r ← −f'(x), PR+ β, new d (one evaluation, or none when
                                           x is a point whose gradient is already known: the last
                                           line-search step was exactly 0, or the step is
                                           rejected and x falls back to the best point evaluated
                                           in this line search)
``"finished"``         --                  nothing; :attr:`result` is available
=====================  ==================  =======================================================

NOTE: the loop conditions printed in the paper's Algorithm 2 are inverted (typos): line 3 reads
"while i < i_max and ‖r_i‖ ≤ ε_CG‖r_0‖" and line 12 "while j < j_max and ‖a d‖ ≤ ε_LS". This module
implements the standard method (Shewchuk B4): the outer loop continues while ‖r‖ > ε_CG‖r_0‖
(``tol_grad``; Shewchuk's δ_new > ε²δ_0) and the line search continues while ‖α d‖ > ε_LS
(``tol_line_search``; Shewchuk's α²δ_d > ε²).

Restarts (d ← r): Polak–Ribière "PR+" rule β ← max(0, β); every ``restart_every`` iterations
(default n); whenever the new direction is not a descent direction (dᵀr ≤ 0); and after a
rejected line search.

Safeguards (additions to Shewchuk, inactive on well-behaved problems such as quadratics):

* non-finite f or gradient at a line-search trial point: the step is halved back towards the last
  finite point (no secant update from garbage);
* the secant model has no minimum (curvature estimate ≤ 0 or not finite): step ``4·|α|`` downhill
  instead of jumping to the model's maximum;
* ``max_step`` caps the length ‖αd‖ of every single step (a trust radius, default unlimited);
* the line-search result is accepted only if f is finite and not above f at the line start
  (beyond 16·eps·|f| rounding noise);
  otherwise x falls back to the best point evaluated in that line search (f, gradient cached), the
  direction restarts and the trust radius is cut to a quarter of the distance explored (it doubles
  again, up to ``max_step``, after each accepted line search). When a line search made no
  progress at all and the radius is below ``tol_line_search`` the run ends with status
  ``"line_search_failed"``.

:attr:`best_x`/:attr:`best_f` track the lowest finite objective over all evaluated points;
:attr:`result` reports that point.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import math
from typing import Any

import numpy as np

from . import sogp_kernels

__all__ = ['PHASES', 'NCGResult', 'NonlinearConjugateGradient']

PHASES: tuple[str, ...] = ('initialise', 'line_search_start', 'line_search', 'update', 'finished')
"""The phases of :class:`NonlinearConjugateGradient`, in execution order."""

_EXPAND = 4.0  # step growth factor when the secant model has no minimum
_EPS = np.finfo(float).eps  # numpy float64, as np.finfo(float).eps


def _norm(v: np.ndarray) -> float:
    """Return float(np.linalg.norm(v)) of a float64 (n,) array: its sqrt(v.dot(v)), same bits."""
    return math.sqrt(v.dot(v))


def _finite(f: float, g: np.ndarray) -> bool:
    """Return bool(np.isfinite(f) and np.isfinite(g).all()) for a float f, float64 g (n,)."""
    if not math.isfinite(f):
        return False
    if sogp_kernels.LAPACK_AVAILABLE:  # one compiled pass (no temporary, no ufunc dispatch)
        return bool(sogp_kernels.all_finite(g))
    return bool(np.isfinite(g).all())


@dataclass(frozen=True)
class NCGResult:
    """
    Outcome of a finished run.

    ``x`` (n,) is the best evaluated point, ``f`` its objective, ``grad_norm`` ‖f'(x)‖;
    ``status`` is ``"converged"`` (‖r‖ ≤ max(tol_grad·‖r0‖, tol_grad_abs)), ``"max_iter"``,
    ``"line_search_failed"`` or ``"nonfinite_start"`` (f or its gradient not finite at x0).
    """

    x: np.ndarray
    f: float
    grad_norm: float
    n_iterations: int
    n_evaluations: int
    status: str

    @property
    def converged(self) -> bool:
        """Return True if the gradient tolerance was met."""
        return self.status == 'converged'


def _positive_int(value: Any, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise ValueError(f'{name} must be an integer ≥ {minimum}, got {value!r}')
    return int(value)


def _nonneg_float(
    value: Any, name: str, *, strict: bool = False, allow_inf: bool = False
) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a real number, got {value!r}') from None
    ok = (v > 0 if strict else v >= 0) and (np.isfinite(v) or (allow_inf and v == np.inf))
    if not ok:
        rel = '> 0' if strict else '≥ 0'
        raise ValueError(f"{name} must be {rel}{' (inf allowed)' if allow_inf else ''}, got {v!r}")
    return v


class NonlinearConjugateGradient:
    """
    Resumable Polak–Ribière nonlinear CG with secant line search (Shewchuk B4).

    ``fun_grad(x (n,)) -> (f, grad (n,))`` is the objective; ``x0`` (n,) the start;
    ``max_iter`` CG iterations (outer loop); ``max_line_search`` passes per line search (paper:
    25); ``tol_grad`` relative gradient tolerance ε_CG (stop when ‖r‖ ≤ ε_CG‖r0‖);
    ``tol_line_search`` ε_LS (stop a line search when ‖αd‖ ≤ ε_LS, in units of x); ``sigma0``
    σ0, the secant's initial step along d (Shewchuk's convention: the probe point is x + σ0·d).
    Keyword-only: ``tol_grad_abs`` absolute gradient tolerance, ``restart_every`` (default n),
    ``max_step`` trust radius on ‖αd‖ (default inf), ``sigma0_is_distance`` (default False:
    Shewchuk's convention; True: the probe is at distance σ0 from x, i.e. x + (σ0/‖d‖)·d, which
    makes σ0 independent of the gradient's scale). Drive with :meth:`step` (one segment, ≤ 1
    evaluation) or :meth:`run_to_completion`.
    """

    def __init__(
        self,
        fun_grad: Callable[[np.ndarray], tuple[float, np.ndarray]],
        x0: Any,
        max_iter: int = 100,
        max_line_search: int = 25,
        tol_grad: float = 1e-6,
        tol_line_search: float = 1e-8,
        sigma0: float = 1e-2,
        *,
        tol_grad_abs: float = 0.0,
        restart_every: int | None = None,
        max_step: float = float('inf'),
        sigma0_is_distance: bool = False,
    ) -> None:
        """Validate the settings; no evaluation happens before the first :meth:`step`."""
        if not callable(fun_grad):
            raise ValueError('fun_grad must be callable: fun_grad(x (n,)) -> (f, grad (n,))')
        x = np.array(x0, dtype=np.float64)
        if x.ndim != 1 or x.shape[0] < 1:
            raise ValueError(f'x0 must be a 1-D array of shape (n,), n ≥ 1, got shape {x.shape}')
        if not np.isfinite(x).all():
            raise ValueError('x0 must contain only finite values (no NaN/Inf)')
        n = x.shape[0]
        self._fun_grad = fun_grad
        self.n = n
        self.max_iter = _positive_int(max_iter, 'max_iter', 0)
        self.max_line_search = _positive_int(max_line_search, 'max_line_search', 1)
        self.tol_grad = _nonneg_float(tol_grad, 'tol_grad')
        self.tol_line_search = _nonneg_float(tol_line_search, 'tol_line_search')
        self.sigma0 = _nonneg_float(sigma0, 'sigma0', strict=True)
        self.tol_grad_abs = _nonneg_float(tol_grad_abs, 'tol_grad_abs')
        self.restart_every = (
            n if restart_every is None else _positive_int(restart_every, 'restart_every', 1)
        )
        self.max_step = _nonneg_float(max_step, 'max_step', strict=True, allow_inf=True)
        self.sigma0_is_distance = bool(sigma0_is_distance)

        self._phase = 'initialise'
        self._x = x
        self._f = float('nan')
        self._g = np.full(n, np.nan)
        self._x_evaluated = False  # (self._f, self._g) belong to self._x
        self._r = np.zeros(n)
        self._d = np.zeros(n)
        self._r_threshold = 0.0
        self._i = 0
        self._k = 0
        self._radius = self.max_step
        self.n_evaluations = 0
        self.n_steps = 0
        self.n_restarts = 0
        self.n_rejected_line_searches = 0
        self._best_x = x.copy()
        self._best_f = float('inf')
        self._best_g = np.full(n, np.nan)
        self._result: NCGResult | None = None
        # line-search state
        self._j = 0
        self._x_line = x
        self._f_line = float('nan')
        self._g_line = self._g
        self._d_norm = 0.0
        self._alpha = 0.0
        self._eta_prev = 0.0
        self._probe_ok = True
        self._x_prev = x  # last finite line-search point (the secant's previous point)
        self._lb_x = x  # best point evaluated in the current line search ...
        self._lb_f = float('inf')
        self._lb_g = self._g
        self._lb_is_start = True  # ... and whether that is the line start
        self._excursion = 0.0  # largest |a|·‖d‖ tried in the current line search

    # ------------------------------------------------------------------ public state
    @property
    def phase(self) -> str:
        """Return the segment the next :meth:`step` runs (one of :data:`PHASES`)."""
        return self._phase

    @property
    def finished(self) -> bool:
        """Return True once the run has ended (then :attr:`result` is set)."""
        return self._phase == 'finished'

    @property
    def x(self) -> np.ndarray:
        """Return the current point χ of the algorithm (n,) (moves in a line search; a copy)."""
        return self._x.copy()

    @property
    def direction(self) -> np.ndarray:
        """Return the current search direction d (n,) (a copy; zeros before initialisation)."""
        return self._d.copy()

    @property
    def iteration(self) -> int:
        """Return the number of completed CG iterations (outer loop, i in the paper)."""
        return self._i

    @property
    def best_x(self) -> np.ndarray:
        """Return the evaluated point of lowest finite objective so far (n,) (x0 before any)."""
        return self._best_x.copy()

    @property
    def best_f(self) -> float:
        """Objective at :attr:`best_x` (inf before the first finite evaluation)."""
        return self._best_f

    @property
    def result(self) -> NCGResult | None:
        """Return the :class:`NCGResult` once finished, else None."""
        return self._result

    # ------------------------------------------------------------------ driving
    def run_to_completion(self) -> NCGResult:
        """Call :meth:`step` until finished and return the result."""
        while not self.finished:
            self.step()
        assert self._result is not None
        return self._result

    def step(self) -> str:
        """
        Run one atomic segment (≤ 1 call of ``fun_grad``); return the phase just executed.

        Calling it after the run finished does nothing. If ``fun_grad`` raises, the exception
        propagates and the state is unchanged (the segment can be retried).
        """
        phase = self._phase
        if phase == 'finished':
            return phase
        if phase == 'initialise':
            self._step_initialise()
        elif phase == 'line_search_start':
            self._step_line_search_start()
        elif phase == 'line_search':
            self._step_line_search()
        else:
            self._step_update()
        self.n_steps += 1
        return phase

    def pending_point(self) -> np.ndarray | None:
        """
        Return the point (n,) at which the next :meth:`step` calls ``fun_grad``, else None.

        None when the next segment evaluates nothing (the first line-search pass, an update at a
        point whose gradient is known, a finished run). The point is computed exactly as the
        step computes it (same bits), so a caller can evaluate it ahead, e.g. spread over
        several control ticks, and answer the step's call from a cache. No state changes.
        """
        phase = self._phase
        if phase == 'initialise':
            return self._x.copy()
        if phase == 'line_search_start':
            _, sigma = self._probe()
            return self._x + sigma * self._d
        if phase == 'line_search':
            return None if self._j == 0 else self._x.copy()
        if phase == 'update':
            return None if self._x_evaluated else self._x.copy()
        return None

    # ------------------------------------------------------------------ internals
    def _evaluate(self, x: np.ndarray) -> tuple[float, np.ndarray, bool]:
        """Call fun_grad once; return (f, g, finite) and track the best point."""
        f_raw, g_raw = self._fun_grad(x.copy())
        g = np.array(g_raw, dtype=np.float64)
        if g.shape != (self.n,):
            raise ValueError(
                f'fun_grad must return a gradient of shape ({self.n},), got shape {g.shape}'
            )
        f = float(f_raw)
        self.n_evaluations += 1
        finite = _finite(f, g)
        if finite and f < self._best_f:
            self._best_x = x.copy()
            self._best_f = f
            self._best_g = g
        return f, g, finite

    def _finish(self, status: str) -> None:
        gnorm = float(np.linalg.norm(self._best_g)) if np.isfinite(self._best_f) else float('nan')
        self._result = NCGResult(
            x=self._best_x.copy(),
            f=self._best_f,
            grad_norm=gnorm,
            n_iterations=self._i,
            n_evaluations=self.n_evaluations,
            status=status,
        )
        self._phase = 'finished'

    def _step_initialise(self) -> None:
        # Algorithm 2 lines 1–2: r ← −f'(x), d ← r, i ← 0.
        f, g, finite = self._evaluate(self._x)
        if not finite:
            self._finish('nonfinite_start')
            return
        self._f, self._g, self._x_evaluated = f, g, True
        self._r = -g
        self._d = self._r.copy()
        r_norm = _norm(self._r)
        self._r_threshold = max(self.tol_grad * r_norm, self.tol_grad_abs)
        self._i = 0
        self._k = 0
        if r_norm <= self._r_threshold:
            self._finish('converged')
        elif self.max_iter == 0:
            self._finish('max_iter')
        else:
            self._phase = 'line_search_start'

    def _probe(self) -> tuple[float, float]:
        """Return (‖d‖, σ) of the line search's secant probe x + σd."""
        d_norm = _norm(self._d)
        sigma = self.sigma0 / d_norm if self.sigma0_is_distance else self.sigma0
        if sigma * d_norm > self._radius:
            sigma = self._radius / d_norm
        return d_norm, sigma

    def _step_line_search_start(self) -> None:
        # Lines 3–5: j ← 0, η_prev ← f'(x + σ0 d)ᵀd (Shewchuk: α ← −σ0).
        d = self._d
        d_norm, sigma = self._probe()
        f_s, g_s, finite = self._evaluate(self._x + sigma * d)
        # commit the state only after the evaluation succeeded
        self._j = 0
        self._x_line = self._x
        self._f_line = self._f
        self._g_line = self._g
        self._d_norm = d_norm
        self._lb_x, self._lb_f, self._lb_g, self._lb_is_start = self._x, self._f, self._g, True
        self._excursion = sigma * d_norm
        self._probe_ok = finite
        if finite:
            self._alpha = -sigma
            self._eta_prev = float(g_s @ d)
            if f_s < self._lb_f:
                self._lb_x, self._lb_f, self._lb_g = self._x + sigma * d, f_s, g_s
                self._lb_is_start = False
        else:
            # The probe blew up: no secant pair; the first pass takes a blind short step.
            self._alpha = sigma * 0.25
            self._eta_prev = float('nan')
        self._phase = 'line_search'

    def _step_line_search(self) -> None:
        # Lines 6–12, one pass: η ← f'(x)ᵀd; α ← α·η/(η_prev − η); x ← x + αd; j ← j + 1.
        d = self._d
        if self._j == 0:
            f_c, g_c, finite = self._f_line, self._g_line, True  # gradient at the line start
        else:
            f_c, g_c, finite = self._evaluate(self._x)
        j = self._j + 1
        if not finite:
            # Back off: halve the last step from the previous finite point.
            alpha = 0.5 * self._alpha
            self._alpha = alpha
            self._x = self._x_prev + alpha * d
            self._x_evaluated = False
            self._j = j
            if not (j < self.max_line_search and abs(alpha) * self._d_norm > self.tol_line_search):
                self._phase = 'update'
            return
        eta = float(g_c @ d)
        alpha = self._alpha
        if self._j == 0 and not self._probe_ok:
            step = alpha  # blind short step (probe was non-finite)
        elif eta == 0.0:
            step = 0.0
        else:
            denom = self._eta_prev - eta
            curvature = -denom / alpha  # (η − η_prev)/α, the secant estimate of dᵀf''d
            if math.isfinite(curvature) and curvature > 0.0:
                step = alpha * eta / denom  # Shewchuk's secant step
            else:
                step = -np.sign(eta) * _EXPAND * abs(alpha)
        if abs(step) * self._d_norm > self._radius:
            step = np.sign(step) * self._radius / self._d_norm
        if self._j > 0 and f_c < self._lb_f:
            self._lb_x, self._lb_f, self._lb_g, self._lb_is_start = self._x, f_c, g_c, False
        x_c = self._x
        self._x_prev = x_c
        self._eta_prev = eta
        self._alpha = step
        if step == 0.0:
            self._f, self._g, self._x_evaluated = f_c, g_c, True
        else:
            self._x = x_c + step * d
            self._x_evaluated = False
            self._excursion = max(
                self._excursion, _norm(self._x - self._x_line)
            )
        self._j = j
        if not (j < self.max_line_search and abs(step) * self._d_norm > self.tol_line_search):
            self._phase = 'update'

    def _step_update(self) -> None:
        # Lines 13–18: r ← −f'(x); β ← rᵀ(r − r_prev)/r_prevᵀr_prev (PR+); d ← r + βd; i ← i + 1.
        if self._x_evaluated:
            x, f, g, finite = self._x, self._f, self._g, True
        else:
            x = self._x
            f, g, finite = self._evaluate(x)
        # uphill beyond rounding noise of f (near a minimum f changes below eps·|f|)
        f_tol = 16.0 * _EPS * abs(self._f_line)
        rejected = not finite or f > self._f_line + f_tol
        no_progress = False
        if finite and not rejected and f < self._lb_f:
            self._lb_x, self._lb_f, self._lb_g, self._lb_is_start = x, f, g, False
        if rejected:
            # Fall back to the best point evaluated in this line search (gradient known).
            x, f, g = self._lb_x, self._lb_f, self._lb_g
            no_progress = self._lb_is_start
            self.n_rejected_line_searches += 1
        self._x, self._f, self._g, self._x_evaluated = x, f, g, True
        r_prev = self._r
        r = -g
        self._r = r
        beta = float(r @ (r - r_prev)) / float(r_prev @ r_prev)
        self._k += 1
        if rejected or self._k >= self.restart_every or not beta > 0.0:
            d = r.copy()
            self._k = 0
            self.n_restarts += 1
        else:
            d = r + beta * self._d
            if not float(d @ r) > 0.0:  # not a descent direction
                d = r.copy()
                self._k = 0
                self.n_restarts += 1
        self._d = d
        self._i += 1
        if rejected:
            self._radius = 0.25 * min(self._radius, self._excursion)
        elif not rejected and self._radius < self.max_step:
            self._radius = min(self.max_step, 2.0 * self._radius)
        if _norm(r) <= self._r_threshold:
            self._finish('converged')
        elif self._i >= self.max_iter:
            self._finish('max_iter')
        elif no_progress and self._radius <= self.tol_line_search:
            self._finish('line_search_failed')
        else:
            self._phase = 'line_search_start'
