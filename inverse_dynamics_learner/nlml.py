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
Negative log marginal likelihood (NLML) of exact GP regression and its analytic gradient.

For inputs ``X`` (N, d), targets ``y`` (N,) (zero prior mean: pass residuals y − m(x)), a kernel
``k`` with log-hyperparameters ``φ`` (P,) and Gaussian noise variance σ_n², with
``K = k(X, X) + σ_n² I``::

    NLML = ½ yᵀK⁻¹y + ½ log|K| + (N/2) log 2π
    ∂NLML/∂φ_p = ½ tr((K⁻¹ − ααᵀ) ∂K/∂φ_p),   α = K⁻¹y.

The parameter vector is ``log_params = [kernel log params …, log σ_n²]`` (P+1,), see
:mod:`inverse_dynamics_learner.kernels` (SE: P = 2, ARD: P = d + 1).

Cost: one Cholesky factorisation and one inverse from it (O(N³)), plus O(N²d) BLAS work. The
(P, N, N) tensor dK/dφ is never formed: with M = (K⁻¹ − ααᵀ)∘K_f the trace terms are
``½ ΣM`` (log θ1), ``−½ Σ M∘(θ2 D)`` (SE log θ2) and, per ARD dimension i,
``−θ2_i (mᵀx_i² − x_iᵀ M x_i)`` with ``m = M·1`` (from (x_ai − x_bi)² = x_ai² + x_bi² − 2x_ai x_bi,
on inputs centred on their mean to limit cancellation).

If the Cholesky factorisation fails, a diagonal jitter of 1e-10, 1e-8, 1e-6 times the mean
diagonal of K is tried in turn (the returned value and gradient are then those of the jittered
matrix, the jitter being treated as a constant); if K is still not positive definite a
:class:`NotPositiveDefiniteError` (a ValueError) is raised.

An optional weak Gaussian prior on the log-parameters (a log-normal prior on θ), see
:class:`LogNormalPrior`, adds ``½ Σ ((φ − μ)/s)²`` to keep the parameters bounded when the data do
not identify them (e.g. the noise on a small buffer).
"""

from __future__ import annotations

from collections.abc import Generator
import math
from typing import Any

import numpy as np
from scipy.linalg import lapack

from . import sogp_kernels
from .kernels import _sq_dists_unchecked, KERNEL_TYPES

__all__ = [
    'EVALUATION_PHASES',
    'JITTER_LEVELS',
    'LogNormalPrior',
    'NLMLObjective',
    'NotPositiveDefiniteError',
    'n_log_params',
    'negative_log_marginal_likelihood',
]

JITTER_LEVELS: tuple[float, ...] = (0.0, 1e-10, 1e-8, 1e-6)
"""Relative diagonal jitters (× mean diag of K) tried in turn by the Cholesky factorisation."""

EVALUATION_PHASES = 4
"""Phases of one evaluation in :meth:`NLMLObjective.phases` (and ``next()`` calls it takes)."""

_LOG_2PI = float(np.log(2.0 * np.pi))


class NotPositiveDefiniteError(ValueError):
    """K + σ_n² I is not numerically positive definite even with the largest jitter."""


def n_log_params(kernel_type: str, d: int) -> int:
    """Return the length P+1 of ``log_params`` (kernel log params, log σ_n²) for ``d`` inputs."""
    if kernel_type not in KERNEL_TYPES:
        raise ValueError(
            f'kernel_type must be one of {sorted(KERNEL_TYPES)}, got {kernel_type!r}'
        )
    return 3 if kernel_type == 'se' else d + 2


class LogNormalPrior:
    """
    Weak Gaussian prior on log-parameters: penalty ½ Σ ((φ − mean)/std)² (constant dropped).

    ``mean`` and ``std`` are arrays (P+1,) (or scalars, broadcast) in log units; an entry with
    ``std = inf`` is unpenalised. Typical use: mean = initial guess, std = 3 (a factor e³ ≈ 20 is
    one standard deviation).
    """

    def __init__(self, mean: Any, std: Any) -> None:
        """Store the prior; raises ValueError if ``mean`` is not finite or ``std`` is not > 0."""
        m = np.array(mean, dtype=np.float64)
        s = np.array(std, dtype=np.float64)
        if m.ndim > 1 or s.ndim > 1:
            raise ValueError('mean and std must be scalars or 1-D arrays (P+1,)')
        if not np.isfinite(m).all():
            raise ValueError('mean must be finite')
        if np.isnan(s).any() or (s <= 0).any():
            raise ValueError('std must be > 0 (inf allowed for no prior on an entry)')
        self.mean = m
        self.std = s
        self._inv_var = 1.0 / (s * s)

    def __call__(self, log_params: np.ndarray) -> tuple[float, np.ndarray]:
        """Return the penalty and its gradient (P+1,) at ``log_params`` (P+1,)."""
        r = log_params - self.mean
        g = r * self._inv_var
        if g.shape != log_params.shape:
            raise ValueError(
                f'prior has shape {self.mean.shape}/{self.std.shape}, log_params has '
                f'{log_params.shape}'
            )
        return 0.5 * float(r @ g), g


class NLMLObjective:
    """
    NLML on a fixed data set, callable as ``f, grad = obj(log_params)``.

    Validates and preprocesses ``X`` (N, d) and ``y`` (N,) once (centring; for SE the squared
    distance matrix (N, N) is cached since it does not depend on the parameters), so repeated
    evaluations -- an optimiser run on a fixed snapshot -- only pay for the parameter-dependent
    work. ``kernel_type`` is ``"se"`` or ``"ard"``; ``prior`` an optional :class:`LogNormalPrior`.
    ``sq_dists`` optionally supplies the precomputed squared distances (N, N) of ``X`` (SE only;
    lets several outputs with the same inputs share them).

    With ``raise_on_failure=False`` a non-positive-definite K gives ``(inf, nan…)`` instead of an
    exception (what an optimiser wants: it then backs off). ``n_evaluations`` counts calls;
    ``last_jitter`` is the absolute jitter used by the last call.

    ``compiled`` (ARD only): True builds K_f and the gradient in the numba kernels of
    :mod:`sogp_kernels` (one pass over the lower triangle each; the Cholesky and the inverse
    stay LAPACK), False runs the numpy reference below, None (default) uses numba when it is
    importable.  The two agree to rounding (≈ 1e-13 relative; ``test_nlml.py``).
    """

    def __init__(
        self,
        X: Any,
        y: Any,
        kernel_type: str,
        *,
        prior: LogNormalPrior | None = None,
        sq_dists: Any | None = None,
        raise_on_failure: bool = True,
        compiled: bool | None = None,
    ) -> None:
        """Validate and cache the data set; see the class docstring for the arguments."""
        sogp_kernels.check_compiled(compiled)
        if not isinstance(kernel_type, str) or kernel_type not in KERNEL_TYPES:
            raise ValueError(
                f'kernel_type must be one of {sorted(KERNEL_TYPES)}, got {kernel_type!r}'
            )
        Xa = np.asarray(X, dtype=np.float64)
        if Xa.ndim != 2 or Xa.shape[0] < 1 or Xa.shape[1] < 1:
            raise ValueError(f'X must be a 2-D array of shape (N, d), N ≥ 1, got {Xa.shape}')
        ya = np.asarray(y, dtype=np.float64)
        if ya.shape != (Xa.shape[0],):
            raise ValueError(f'y must have shape ({Xa.shape[0]},) to match X, got {ya.shape}')
        if not np.isfinite(Xa).all():
            raise ValueError('X must contain only finite values (no NaN/Inf)')
        if not np.isfinite(ya).all():
            raise ValueError('y must contain only finite values (no NaN/Inf)')
        n, d = Xa.shape
        self.kernel_type = kernel_type
        self.n = n
        self.d = d
        self.n_params = n_log_params(kernel_type, d)
        if prior is not None:
            if not isinstance(prior, LogNormalPrior):
                raise ValueError('prior must be a LogNormalPrior or None')
            try:
                prior(np.zeros(self.n_params))
            except ValueError as exc:
                raise ValueError(
                    f'prior does not fit log_params ({self.n_params},): {exc}'
                ) from None
        self.prior = prior
        self.raise_on_failure = bool(raise_on_failure)
        self._y = ya.copy()
        Xc = Xa - Xa.mean(axis=0)
        self._Xc = Xc
        if kernel_type == 'se':
            if sq_dists is None:
                self._D = _sq_dists_unchecked(Xc, Xc, True)
            else:
                D = np.array(sq_dists, dtype=np.float64)
                if D.shape != (n, n) or not np.isfinite(D).all() or (D < 0).any():
                    raise ValueError(
                        f'sq_dists must be a finite non-negative ({n}, {n}) array, got {D.shape}'
                    )
                self._D = D
        else:
            if sq_dists is not None:
                raise ValueError("sq_dists is only supported for kernel_type 'se'")
            self._Xc2 = Xc * Xc
        self.compiled = kernel_type == 'ard' and bool(
            sogp_kernels.AVAILABLE if compiled is None else compiled)
        if self.compiled:
            sogp_kernels.warm_up()
            self._Xc = np.ascontiguousarray(Xc)
            self._Kf = np.empty((n, n))
            self._e = np.empty(n * (n - 1) // 2)
        #: LAPACK through the compiled kernels on work arrays (else scipy's f2py wrappers)
        self._lapack = self.compiled and sogp_kernels.LAPACK_AVAILABLE
        if self._lapack:
            self._A = np.empty((n, n))  # Lᵀ, C order (= L in LAPACK's Fortran sense)
            self._Linv = np.empty((n, n))  # (L⁻¹)ᵀ, then K⁻¹ (its transpose: Fortran view)
            self._KinvF = self._Linv.T
            self._alpha = np.empty(n)
            self._diag = slice(None, None, n + 1)
            #: the kernels as entry points for these work arrays' types (no type resolution)
            (self._sq_dists_k, self._fill_k, self._chol_k, self._trtri_k, self._lauum_k,
             self._grad_k, self._finite_k) = sogp_kernels.nlml_entries(n == 1)
        self.n_evaluations = 0
        self.last_jitter = 0.0

    def _check(self, log_params: Any) -> np.ndarray:
        lp = np.asarray(log_params, dtype=np.float64)
        if lp.shape != (self.n_params,):
            raise ValueError(
                f'log_params must have shape ({self.n_params},) = [kernel log params…, '
                f'log noise variance], got {lp.shape}'
            )
        if not np.isfinite(lp).all():
            raise ValueError('log_params must contain only finite values (no NaN/Inf)')
        return lp

    def __call__(self, log_params: Any) -> tuple[float, np.ndarray]:
        """Return (NLML [+ prior], gradient (P+1,)) at ``log_params`` (P+1,)."""
        if self._lapack:
            lp = self._check(log_params)
            extreme = bool(sogp_kernels.log_params_flags(lp, lp, lp) & 4)
            return self.evaluate_unchecked(lp, extreme)
        return run_phases(self.phases(log_params))

    @property
    def direct(self) -> bool:
        """Return True if :meth:`evaluate_unchecked` runs the evaluation in one piece."""
        return self._lapack

    def evaluate_unchecked(self, lp: np.ndarray, extreme: bool = True
                           ) -> tuple[float, np.ndarray]:
        """
        Return the call's (f, g) for checked log-parameters lp, float64 (P+1,) and finite.

        ``extreme``: some entry may overflow or underflow exp() (|lp| > 708; False skips the
        errstate guard and the finite check of θ, which then cannot fail).  For the compiled
        ARD path with the LAPACK kernels (:attr:`direct`) the four phases run in one piece
        without the generator, operation for operation as :meth:`phases` (same bits); otherwise
        it runs the phases.
        """
        if not self._lapack:
            return run_phases(self.phases(lp))
        self.n_evaluations += 1
        try:
            f, g = self._evaluate_direct(lp, extreme)
        except NotPositiveDefiniteError:
            if self.raise_on_failure:
                raise
            return self._failure()
        return self._with_prior(lp, f, g)

    def _failure(self) -> tuple[float, np.ndarray]:
        """Return the value of a failed evaluation (not raised): (inf, NaN gradient (P+1,))."""
        return float('inf'), np.full(self.n_params, np.nan)

    def _with_prior(self, lp: np.ndarray, f: float, g: np.ndarray) -> tuple[float, np.ndarray]:
        """Return (f, g) of the likelihood plus the hyperparameter prior's, if there is one."""
        if self.prior is not None:
            fp, gp = self.prior(lp)
            f += fp
            g = g + gp
        return f, g

    def _evaluate_direct(self, lp: np.ndarray, extreme: bool) -> tuple[float, np.ndarray]:
        """`_evaluate` + `_evaluate_compiled` + `_factor_phases_compiled` without the yields."""
        theta = self._theta(lp, extreme)
        theta1 = float(theta[0])
        noise = float(theta[-1])
        t2 = theta[1:-1]
        Kf = self._Kf
        e = self._e
        self._sq_dists_k(self._Xc, t2, e)
        np.exp(e, out=e)
        self._fill_k(e, theta1, Kf)
        f = self._factor_compiled(Kf, noise, theta1)
        self._invert_compiled()
        g = np.empty(self.n_params)
        self._grad_k(self._KinvF, self._alpha, Kf, self._Xc, t2, noise, g)
        if not (math.isfinite(f) and self._finite_k(g)):
            raise NotPositiveDefiniteError(
                'NLML or its gradient is not finite (ill-conditioned K)'
            )
        return f, g

    def phases(self, log_params: Any) -> Generator[None, None, tuple[float, np.ndarray]]:
        """
        Return the same evaluation as a call, cut into :data:`EVALUATION_PHASES` phases.

        A generator: each ``next()`` runs one phase (kernel matrix; Cholesky, α and NLML;
        triangular inverse L⁻¹; K⁻¹ = L⁻ᵀL⁻¹ and the gradient) and the last one returns
        (NLML [+ prior], gradient (P+1,)) as ``StopIteration.value`` (:func:`run_phases` runs
        all of them). The arithmetic is the call's, operation for operation, so the results are
        the same bits. ``log_params`` is checked (ValueError) when the first phase runs. The
        data and the work arrays are the objective's: do not interleave two evaluations of one
        objective.
        """
        lp = self._check(log_params)
        self.n_evaluations += 1
        try:
            f, g = yield from self._evaluate(lp)
        except NotPositiveDefiniteError:
            if self.raise_on_failure:
                raise
            return self._failure()
        return self._with_prior(lp, f, g)

    @staticmethod
    def _theta(lp: np.ndarray, extreme: bool = True) -> np.ndarray:
        """
        Return θ = exp(lp); NotPositiveDefiniteError if an entry overflows.

        ``extreme`` False: no entry can over- or underflow (|lp| <= 708), so no guard and no
        check are needed.
        """
        if not extreme:
            return np.exp(lp)
        with np.errstate(over='ignore', under='ignore', invalid='ignore'):
            theta = np.exp(lp)
        if not np.isfinite(theta).all():
            raise NotPositiveDefiniteError(
                f'log_params {lp} overflow exp(); the covariance is not representable'
            )
        return theta

    def _evaluate(self, lp: np.ndarray) -> Generator[None, None, tuple[float, np.ndarray]]:
        theta = self._theta(lp)
        theta1 = float(theta[0])
        noise = float(theta[-1])
        n = self.n
        diag = slice(None, None, n + 1)
        if self.compiled:
            return (yield from self._evaluate_compiled(theta, theta1, noise, diag))
        if self.kernel_type == 'se':
            S = self._D * (-theta[1])
        else:
            # −Σ_i θ2_i (x_ai − x_bi)² = 2 (X∘θ2) Xᵀ − a − aᵀ with a = X²θ2 (centred X)
            t2 = theta[1:-1]
            a2 = self._Xc2 @ t2
            S = (self._Xc * t2) @ self._Xc.T
            S *= 2.0
            S -= a2[:, None]
            S -= a2
            np.minimum(S, 0.0, out=S)
            S.flat[diag] = 0.0
        Kf = np.exp(S, out=S)
        Kf *= theta1
        yield  # phase 1 done: K_f
        f, alpha, Kinv = yield from self._factor_phases(Kf, noise, theta1, diag)
        M = Kinv + Kinv.T
        M.flat[diag] *= 0.5
        # W = K⁻¹ − ααᵀ; M = W∘K_f; all trace terms are sums over M.
        M -= np.outer(alpha, alpha)
        tr_w = float(M.trace())
        M *= Kf
        g = np.empty(self.n_params)
        g[0] = 0.5 * float(M.sum())
        if self.kernel_type == 'se':
            # ∂K/∂logθ2 = −θ2 D∘K_f  ->  −½ θ2 Σ M∘D
            g[1] = -0.5 * theta[1] * float(np.vdot(M, self._D))
        else:
            # Σ_ab M_ab (x_ai − x_bi)² = 2 (mᵀx_i² − x_iᵀ M x_i), m = M·1 (M symmetric)
            m = M.sum(axis=1)
            per_dim = m @ self._Xc2 - np.einsum('ij,ij->j', self._Xc, M @ self._Xc)
            g[1:-1] = -t2 * per_dim
        g[-1] = 0.5 * noise * tr_w
        if not (np.isfinite(f) and np.isfinite(g).all()):
            raise NotPositiveDefiniteError(
                'NLML or its gradient is not finite (ill-conditioned K)'
            )
        return f, g

    def _factor_phases(self, Kf: np.ndarray, noise: float, theta1: float, diag: slice,
                       ) -> Generator[None, None, tuple[float, np.ndarray, np.ndarray]]:
        """
        Phases 2 and 3 of an evaluation; return (NLML f, α (n,), K⁻¹ (n, n), lower triangle).

        Phase 2: the Cholesky factor of K = K_f + σ_n² I, α = K⁻¹y and f; phase 3: L⁻¹; the
        caller's last phase starts with K⁻¹ = L⁻ᵀL⁻¹ (dtrtri + dlauum = dpotri, same bits).
        """
        L, alpha, logdet_half = self._cholesky(Kf, noise, theta1, diag)
        f = 0.5 * float(self._y @ alpha) + logdet_half + 0.5 * self.n * _LOG_2PI
        yield  # phase 2 done: Cholesky, α, NLML
        Linv = _triangular_inverse(L)
        yield  # phase 3 done: L⁻¹
        return f, alpha, _inverse_from_triangular_inverse(Linv)

    def _cholesky(self, Kf: np.ndarray, noise: float, theta1: float,
                  diag: slice) -> tuple[np.ndarray, np.ndarray, float]:
        """
        Factor K = K_f + σ_n² I (K_f unchanged); return L (n, n), α = K⁻¹y (n,), ½ log|K|.

        Records the jitter the Cholesky needed in ``last_jitter``.
        """
        L, jitter = _cholesky_with_jitter(Kf, noise, theta1 + noise)
        self.last_jitter = jitter
        alpha, _ = lapack.dpotrs(L, self._y, lower=1)
        return L, alpha, float(np.log(L.flat[diag]).sum())

    def _evaluate_compiled(self, theta: np.ndarray, theta1: float, noise: float,
                           diag: slice) -> Generator[None, None, tuple[float, np.ndarray]]:
        """ARD `_evaluate` with K_f and the gradient sums in numba (same maths)."""
        t2 = theta[1:-1]
        Kf = self._Kf
        e = self._e
        sogp_kernels.ard_neg_sq_dists(self._Xc, t2, e)
        np.exp(e, out=e)
        sogp_kernels.ard_fill_kernel(e, theta1, Kf)
        yield  # phase 1 done: K_f
        if self._lapack:
            f, alpha, Kinv = yield from self._factor_phases_compiled(Kf, noise, theta1, diag)
        else:
            f, alpha, Kinv = yield from self._factor_phases(Kf, noise, theta1, diag)
        g = np.empty(self.n_params)
        sogp_kernels.ard_nlml_gradient(Kinv, alpha, Kf, self._Xc, t2, noise, g)
        if not (np.isfinite(f) and np.isfinite(g).all()):
            raise NotPositiveDefiniteError(
                'NLML or its gradient is not finite (ill-conditioned K)'
            )
        return f, g

    def _factor_phases_compiled(self, Kf: np.ndarray, noise: float, theta1: float, diag: slice,
                                ) -> Generator[None, None, tuple[float, np.ndarray, np.ndarray]]:
        """
        `_factor_phases` with the LAPACK calls in compiled kernels on the work arrays.

        The same routines on the same bytes (see ``sogp_kernels.chol_solve``), the same jitter
        sequence and errors; K⁻¹ is returned as a Fortran-ordered view, as dlauum's output.
        """
        f = self._factor_compiled(Kf, noise, theta1)
        yield  # phase 2 done: Cholesky, α, NLML
        self._invert_compiled(1)
        yield  # phase 3 done: L⁻¹
        self._invert_compiled(2)
        return f, self._alpha, self._KinvF

    def _factor_compiled(self, Kf: np.ndarray, noise: float, theta1: float) -> float:
        """Cholesky with jitter, α = K⁻¹y into the work arrays; return the NLML f."""
        A, alpha = self._A, self._alpha
        potrf, potrs = sogp_kernels.LAPACK_ADDRESSES[:2]
        scale = theta1 + noise
        last_info = 0
        for rel in JITTER_LEVELS:
            jitter = rel * scale
            info = self._chol_k(Kf, noise + jitter, self._y, A, alpha, potrf, potrs)
            if info == 0:
                break
            last_info = info
        else:
            raise _not_positive_definite(self.n, last_info)
        self.last_jitter = jitter
        return (0.5 * float(self._y @ alpha) + float(np.log(A.flat[self._diag]).sum())
                + 0.5 * self.n * _LOG_2PI)

    def _invert_compiled(self, steps: int = 3) -> None:
        """K⁻¹ from the factor in the work arrays: L⁻¹ (steps & 1: dtrtri), L⁻ᵀL⁻¹ (& 2)."""
        if steps & 1:
            info = self._trtri_k(self._A, self._Linv, sogp_kernels.LAPACK_ADDRESSES[2])
            if info != 0:
                raise NotPositiveDefiniteError(
                    f'inverse from Cholesky failed (LAPACK info={info})')
        if steps & 2:
            info = self._lauum_k(self._Linv, sogp_kernels.LAPACK_ADDRESSES[3])
            if info != 0:
                raise NotPositiveDefiniteError(
                    f'inverse from Cholesky failed (LAPACK info={info})')


def _not_positive_definite(n: int, last_info: int) -> NotPositiveDefiniteError:
    return NotPositiveDefiniteError(
        f'K + σ_n² I ({n}×{n}) is not positive definite even with jitter '
        f'{JITTER_LEVELS[-1]:g}×mean(diag) (LAPACK dpotrf info={last_info}); '
        'check for duplicate inputs with tiny noise or extreme hyperparameters'
    )


def run_phases(phases: Generator[None, None, Any]) -> Any:
    """Run a phased evaluation (a generator, e.g. :meth:`NLMLObjective.phases`) to its end."""
    while True:
        try:
            next(phases)
        except StopIteration as stop:
            return stop.value


def _triangular_inverse(L: np.ndarray) -> np.ndarray:
    """
    Return L⁻¹ (n, n) of a lower Cholesky factor (LAPACK dtrtri; the upper triangle stays 0).

    dtrtri followed by dlauum is exactly LAPACK's dpotri (which calls the two in turn), so the
    K⁻¹ of the two phases is dpotri's, bit for bit.
    """
    Linv, info = lapack.dtrtri(L, lower=1)
    if info != 0:
        raise NotPositiveDefiniteError(f'inverse from Cholesky failed (LAPACK info={info})')
    return Linv


def _inverse_from_triangular_inverse(Linv: np.ndarray) -> np.ndarray:
    """Return K⁻¹ = L⁻ᵀL⁻¹ (n, n) from L⁻¹, lower triangle only (LAPACK dlauum), as dpotri."""
    Kinv, info = lapack.dlauum(Linv, lower=1)
    if info != 0:
        raise NotPositiveDefiniteError(f'inverse from Cholesky failed (LAPACK info={info})')
    return Kinv


def _cholesky_with_jitter(
    Kf: np.ndarray, noise: float, scale: float
) -> tuple[np.ndarray, float]:
    """
    Return (lower Cholesky of Kf + (noise + jitter) I, jitter) trying JITTER_LEVELS × scale.

    ``scale`` is the mean diagonal of K (θ1 + σ_n² for the stationary kernels here).
    """
    n = Kf.shape[0]
    last_info = 0
    for rel in JITTER_LEVELS:
        jitter = rel * scale
        A = Kf.copy()
        A.flat[:: n + 1] += noise + jitter
        L, info = lapack.dpotrf(A, lower=1, clean=1, overwrite_a=1)
        if info == 0:
            return L, jitter
        last_info = info
    raise _not_positive_definite(n, last_info)


def negative_log_marginal_likelihood(
    log_params: Any,
    X: Any,
    y: Any,
    kernel_type: str,
    *,
    prior: LogNormalPrior | None = None,
    sq_dists: Any | None = None,
) -> tuple[float, np.ndarray]:
    """
    Return (NLML, gradient (P+1,)) of exact GP regression.

    ``log_params`` (P+1,) = [kernel log params…, log σ_n²]; ``X`` (N, d); ``y`` (N,) targets
    (residuals w.r.t. the prior mean); ``kernel_type`` ``"se"`` or ``"ard"``. Optional
    ``prior`` (:class:`LogNormalPrior`) and, for SE, precomputed squared distances ``sq_dists``
    (N, N). Raises ValueError on bad input and :class:`NotPositiveDefiniteError` if K is not PD.
    For repeated evaluations on the same data use :class:`NLMLObjective`.
    """
    obj = NLMLObjective(X, y, kernel_type, prior=prior, sq_dists=sq_dists)
    return obj(log_params)
