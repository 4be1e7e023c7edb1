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
Sparse online Gaussian process regression (Csató & Opper 2002), Gaussian likelihood.

The posterior of a zero-mean GP after the data seen so far is represented on a set of at most
``max_basis`` basis vectors (BVs) x_i by

* mean      f(x)   = kᵀα                         (k_i = k(x_i, x))
* variance  σ²(x)  = k(x, x) + kᵀCk              (C is negative semi-definite)
* Q = K_BV⁻¹, the inverse Gram matrix of the BVs, grown by rank-1 updates (never inverted).

One observation (x, y) with noise variance σ_n² gives q = (y − kᵀα)/(σ_n² + σ²(x)) and
r = −1/(σ_n² + σ²(x)).  The novelty γ = k(x,x) − kᵀQk decides between the *full* update (x
becomes a BV: α ← [α; 0] + q s, C ← [C 0; 0 0] + r s sᵀ with s = [Ck; 1], Q grows by rank 1)
and the *sparse* (projected) update with s = Ck + ê, ê = Qk, which keeps the basis.  When the
basis exceeds ``max_basis`` the BV with the smallest score |α_i|²/(Q_ii + C_ii) is removed with
Csató's exact deletion equations (thesis eq. 3.19), and BVs whose own novelty 1/Q_ii falls below
``duplicate_tolerance``·k(x_i, x_i) are removed the same way.  This follows Csató's Matlab OGP
toolbox and the C++ ``libsogp`` (Grollman).

Implementation notes
--------------------
``SparseOnlineGPBank`` holds ``n_outputs`` *independent* SOGPs (own BVs, hyperparameters and noise)
that observe the same input at the same time, stored as stacked, pre-allocated arrays of
``max_basis + 1`` slots so that all outputs are updated by one set of vectorised numpy operations
(this is what makes a 6-joint update cheap).  Free slots have zero rows/columns in α, C and Q, so
they never contribute; a new BV goes into the first free slot.  ``SparseOnlineGP`` is the
single-output view.

Supported kernels are the squared exponential k = θ1·exp(−θ2‖x − x'‖²) and its ARD variant
k = θ1·exp(−Σ_i θ2_i (x_i − x'_i)²) (``inverse_dynamics_learner.kernels``): any object with
``log_params`` = [log θ1, log θ2] or [log θ1, log θ2_1..d].  Inputs are used as given (scale them
before, see ``scaling.py``); targets are whatever the caller models (the learner passes the
residual y − m(x) of a prior mean m).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
import logging
from typing import Any

import numpy as np
from scipy.linalg import lapack

from . import sogp_kernels

_LOG = logging.getLogger(__name__)

#: relative floor of the predictive variance (fraction of k(x, x)), as libsogp's 1e-12 clamp.
_VAR_FLOOR = 1e-12
#: a predictive variance or novelty below −_NEG_TOL·k(x, x) means C or Q lost definiteness.
_NEG_TOL = 1e-6
#: eigenvalue tolerance of the periodic definiteness check, relative to ‖Q‖_F.
_EIG_TOL = 1e-7


def _cholesky_ok(A: np.ndarray) -> bool:
    """Return True if the symmetric A (m, m) has a Cholesky factor (is numerically ≻ 0)."""
    _, info = lapack.dpotrf(A, lower=1, clean=0)
    return info == 0


def kernel_weights(kernel: Any, n_inputs: int) -> tuple[float, np.ndarray]:
    """
    Return (amplitude θ1, inverse squared length-scales θ2 (d,)) of an SE or ARD kernel.

    The kernel is recognised by its number of log-hyperparameters: 2 → isotropic SE (θ2 repeated
    over the d inputs), d + 1 → ARD.  Raises ValueError for anything else or non-finite values.
    """
    try:
        lp = np.asarray(kernel.log_params, dtype=float).ravel()
    except (AttributeError, TypeError, ValueError) as exc:
        raise ValueError(
            'kernel must expose log_params = [log θ1, log θ2] (SE) or [log θ1, log θ2 (d,)] (ARD)'
        ) from exc
    if not np.all(np.isfinite(lp)):
        raise ValueError(f'kernel log_params must be finite, got {lp}')
    if lp.size == 2:
        w = np.full(n_inputs, np.exp(lp[1]))
    elif lp.size == n_inputs + 1:
        w = np.exp(lp[1:])
    else:
        raise ValueError(
            f'kernel has {lp.size} log-hyperparameters; expected 2 (SE) or {n_inputs + 1} '
            f'(ARD over {n_inputs} inputs)'
        )
    return float(np.exp(lp[0])), w


def _check_positive(name: str, value: float) -> float:
    v = float(value)
    if not np.isfinite(v) or v <= 0.0:
        raise ValueError(f'{name} must be a finite number > 0, got {value!r}')
    return v


def _check_nonneg(name: str, value: float) -> float:
    v = float(value)
    if not np.isfinite(v) or v < 0.0:
        raise ValueError(f'{name} must be a finite number >= 0, got {value!r}')
    return v


class SparseOnlineGPBank:
    """
    n independent single-output sparse online GPs over the same d-dimensional input.

    Parameters
    ----------
    kernels:
        one SE/ARD kernel per output (see ``kernel_weights``).
    noise:
        observation-noise variances σ_n² (n,) in target units squared (N·m² for torques), > 0.
    n_inputs:
        input dimension d.
    max_basis:
        maximum number of BVs per output (default 35, as in the paper).
    tolerance:
        relative novelty threshold: a point becomes a BV when γ > tolerance·k(x, x) (γ ≥ 0 when
        tolerance is 0); otherwise it is absorbed by the projected (sparse) update.
    duplicate_tolerance:
        a BV whose novelty w.r.t. the other BVs, 1/Q_ii, drops below duplicate_tolerance·k(x,x) is
        removed (geometric score); bounds the condition number of the BV Gram matrix.
    check_every:
        each output's C and Q are symmetrised and their definiteness checked (Cholesky) once
        per this many observations (one output at a time, every check_every/n observations, to
        bound the cost of a call); on failure the output is repaired keeping its mean (Q
        recomputed as K_BV⁻¹, C projected onto its valid set; ``_repair_one``) or, if K_BV is not
        positive definite, rebuilt from its stored BVs (logged warning).  Cheap checks on every
        update (negative predictive variance or novelty) do the same.
    compiled:
        True: the per-sample update, deletion and single-input prediction run in the numba
        kernels of ``sogp_kernels`` (ValueError if numba is not importable); False: the numpy
        reference implementation below; None (default): compiled when numba is importable.  The
        two agree to rounding (≈ 1e-13 relative); the kernels are compiled (or loaded from
        numba's cache) here, so no JIT happens in a control loop.

    """

    def __init__(
        self,
        kernels: Sequence[Any],
        noise: Sequence[float] | np.ndarray,
        n_inputs: int,
        max_basis: int = 35,
        tolerance: float = 1e-3,
        duplicate_tolerance: float = 1e-6,
        check_every: int = 1000,
        compiled: bool | None = None,
    ) -> None:
        sogp_kernels.check_compiled(compiled)
        if int(n_inputs) != n_inputs or n_inputs < 1:
            raise ValueError(f'n_inputs must be an integer >= 1, got {n_inputs!r}')
        if int(max_basis) != max_basis or max_basis < 1:
            raise ValueError(f'max_basis must be an integer >= 1, got {max_basis!r}')
        if int(check_every) != check_every or check_every < 1:
            raise ValueError(f'check_every must be an integer >= 1, got {check_every!r}')
        kernels = list(kernels)
        n = len(kernels)
        if n < 1:
            raise ValueError('kernels must contain at least one kernel (one per output)')
        noise_arr = np.asarray(noise, dtype=float).reshape(-1)
        if noise_arr.shape != (n,):
            raise ValueError(f'noise must have shape ({n},) (one variance per output)')
        for j, v in enumerate(noise_arr):
            _check_positive(f'noise[{j}]', v)
        d = int(n_inputs)
        amps, ws = zip(*(kernel_weights(k, d) for k in kernels), strict=True)
        self.n_outputs = n
        self.n_inputs = d
        self.max_basis = int(max_basis)
        self.tolerance = _check_nonneg('tolerance', tolerance)
        self.duplicate_tolerance = _check_nonneg('duplicate_tolerance', duplicate_tolerance)
        self.check_every = int(check_every)
        self.kernels = kernels
        self._amp = np.array(amps, dtype=float)
        self._w = np.array(ws, dtype=float)
        self._noise = noise_arr.copy()
        m1 = self.max_basis + 1
        self._alpha = np.zeros((n, m1))
        self._C = np.zeros((n, m1, m1))
        self._Q = np.zeros((n, m1, m1))
        self._bv = np.zeros((n, m1, d))
        self._target = np.zeros((n, m1))
        self._active = np.zeros((n, m1), dtype=bool)
        self._stamp = np.zeros((n, m1), dtype=np.int64)  # insertion order of each BV
        self._size = np.zeros(n, dtype=np.int64)
        self.n_observed = 0
        self.n_rebuilds = 0
        self.n_repairs = 0
        self._ar = np.arange(n)
        self._check_period = max(1, self.check_every // n)
        self._next_check = 0
        self.compiled = bool(sogp_kernels.AVAILABLE if compiled is None else compiled)
        self._k = np.zeros((n, m1))  # scratch of the compiled kernels
        self._ck = np.zeros((n, m1))
        self._qk = np.zeros((n, m1))
        self._stats = np.zeros((n, 3))
        self._col = np.zeros((2, m1))
        self._pm = np.zeros(n)
        self._pv = np.zeros(n)
        self._all = np.arange(n, dtype=np.int64)
        if self.compiled:
            sogp_kernels.warm_up()
        #: called as ``on_failure(output)`` after an output lost definiteness, could not be
        #: repaired and was rebuilt from its stored BVs (the learner then schedules a rebuild
        #: on its replay buffer)
        self.on_failure: Callable[[int], None] | None = None

    # ------------------------------------------------------------------ public API
    @property
    def noise(self) -> np.ndarray:
        """Observation-noise variances σ_n² (n,)."""
        return self._noise.copy()

    @property
    def amplitudes(self) -> np.ndarray:
        """Kernel amplitudes θ1 (n,) (N·m)² of the outputs (a read-only view)."""
        v = self._amp.view()
        v.flags.writeable = False
        return v

    @property
    def basis_size(self) -> np.ndarray:
        """Return number of BVs per output (n,) int."""
        return self._size.copy()

    def observe(self, x: np.ndarray, y: np.ndarray) -> None:
        """
        Learn one sample: input x (d,) and one target per output y (n,).

        Raises ValueError (state unchanged) for a wrong shape or non-finite values.
        """
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if x.shape != (self.n_inputs,):
            raise ValueError(f'x must have shape ({self.n_inputs},), got {x.shape}')
        if y.shape != (self.n_outputs,):
            raise ValueError(f'y must have shape ({self.n_outputs},), got {y.shape}')
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise ValueError('x and y must be finite (no NaN/Inf)')
        self.observe_unchecked(x, y)

    def observe_unchecked(self, x: np.ndarray, y: np.ndarray) -> None:
        """
        Do the same as ``observe`` without input validation (x (d,), y (n,) float64, finite).

        The sample gets the id ``n_observed`` (before increment); BVs remember it (``basis_ids``).
        """
        self.observe_contiguous(np.ascontiguousarray(x), np.ascontiguousarray(y))

    def observe_contiguous(self, x: np.ndarray, y: np.ndarray) -> None:
        """
        ``observe_unchecked`` for C-contiguous float64 x (d,), y (n,) (the learner's hot path).

        Compiled: one call of the update kernel (the same call as ``_update`` makes).
        """
        stamp = self.n_observed
        if not self.compiled:
            self._update(slice(None), x[None, :], y, stamp)
        elif self._update_one(x, y, stamp, self._all, True):
            self._recover_compiled(slice(None), x[None, :], y, stamp)
        self.n_observed += 1
        if self.n_observed % self._check_period == 0:  # one output per check: bounded cost
            self._check_one(self._next_check)
            self._next_check = (self._next_check + 1) % self.n_outputs

    def predict(
        self, X: np.ndarray, return_var: bool = True, include_noise: bool = False
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """
        Posterior mean (N, n) and variance (N, n) of each output at inputs X (N, d) or (d,).

        The variance is that of the latent function; ``include_noise`` adds σ_n² (the predictive
        variance of a new observation y).  For a single input (d,) the results are (n,).
        """
        X = np.asarray(X, dtype=float)
        single = X.ndim == 1
        X2 = X[None, :] if single else X
        if X2.ndim != 2 or X2.shape[1] != self.n_inputs:
            raise ValueError(f'X must have shape (N, {self.n_inputs}) or ({self.n_inputs},)')
        if not np.all(np.isfinite(X2)):
            raise ValueError('X must be finite (no NaN/Inf)')
        mean, var = self.predict_unchecked(X2, return_var, include_noise)
        if single:
            return mean[0], (None if var is None else var[0])
        return mean, var

    def predict_unchecked(
        self, X: np.ndarray, return_var: bool = True, include_noise: bool = False
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """``predict`` for X (N, d) float64 without validation; returns (N, n) arrays."""
        N = X.shape[0]
        if N == 1 and self.compiled:
            sogp_kernels.predict_one(self._alpha, self._C, self._bv, self._amp, self._w,
                                     self._noise, np.ascontiguousarray(X[0]), return_var,
                                     include_noise, self._k,
                                     self._pm, self._pv)
            return self._pm[None, :].copy(), (self._pv[None, :].copy() if return_var else None)
        if N == 1:
            k = self._kvec(slice(None), X)  # (n, m1)
            mean = np.einsum('nm,nm->n', k, self._alpha)[None, :]
            if not return_var:
                return mean, None
            ck = np.einsum('nij,nj->ni', self._C, k)
            var = self._amp + np.einsum('nm,nm->n', k, ck)
            np.maximum(var, 0.0, out=var)
            if include_noise:
                var += self._noise
            return mean, var[None, :]
        mean = np.empty((N, self.n_outputs))
        var = np.empty((N, self.n_outputs)) if return_var else None
        if self.compiled and N <= 64:  # small batches (a /reference): one compiled loop
            sogp_kernels.predict_many(self._alpha, self._C, self._bv, self._amp, self._w,
                                      self._noise, np.ascontiguousarray(X), return_var,
                                      include_noise, self._k, mean,
                                      var if var is not None else mean)
            return mean, var
        bw = self._bv * self._w[:, None, :]  # (n, m1, d)
        bwb = np.einsum('nmd,nmd->nm', bw, self._bv)  # (n, m1)
        chunk = 2048
        for a in range(0, N, chunk):
            Xc = X[a:a + chunk]
            xwx = (Xc * Xc) @ self._w.T  # (Nc, n)
            cross = np.matmul(Xc[None, :, :], bw.transpose(0, 2, 1))  # (n, Nc, m1)
            r2 = xwx.T[:, :, None] + bwb[:, None, :] - 2.0 * cross
            np.maximum(r2, 0.0, out=r2)
            K = np.exp(-r2)
            K *= self._amp[:, None, None]
            mean[a:a + chunk] = np.einsum('nkm,nm->kn', K, self._alpha)
            if var is not None:
                kc = np.matmul(K, self._C)
                v = self._amp[None, :] + np.einsum('nkm,nkm->kn', kc, K)
                np.maximum(v, 0.0, out=v)
                var[a:a + chunk] = v
        if var is not None and include_noise:
            var += self._noise
        return mean, var

    def predict_one_into(self, x: np.ndarray, return_var: bool, mean: np.ndarray,
                         var: np.ndarray) -> None:
        """
        Compiled single-input prediction into mean (n,) and (if return_var) latent var (n,).

        x (d,) C-contiguous float64, finite; no validation (the learner's hot path).  The same
        kernel call as ``predict_unchecked`` makes for one input (bit for bit).
        """
        sogp_kernels.predict_one(self._alpha, self._C, self._bv, self._amp, self._w, self._noise,
                                 x, return_var, False, self._k, mean, var)

    def predict_mean_unchecked(self, x: np.ndarray) -> np.ndarray:
        """Posterior mean (n,) at one input x (d,) float64, no validation (hot path)."""
        if self.compiled:
            sogp_kernels.predict_one(self._alpha, self._C, self._bv, self._amp, self._w,
                                     self._noise, np.ascontiguousarray(x), False, False, self._k,
                                     self._pm, self._pv)
            return self._pm.copy()
        diff = self._bv - x
        diff *= diff
        r2 = np.matmul(diff, self._w[:, :, None])[:, :, 0]
        np.negative(r2, out=r2)
        np.exp(r2, out=r2)
        r2 *= self._alpha
        return r2.sum(axis=1) * self._amp

    def rebuild(
        self,
        output: int,
        kernel: Any | None = None,
        noise: float | None = None,
        extra_X: np.ndarray | None = None,
        extra_y: np.ndarray | None = None,
        reason: str = 'hyperparameter change',
        extra_ids: np.ndarray | None = None,
    ) -> None:
        """
        Recompute output ``output``'s posterior from its stored BVs and targets.

        Optionally with a new kernel and noise variance (after a hyperparameter change).  The
        stored (x_i, y_i) are re-run through the online updates in their original insertion order
        (optionally followed by extra samples extra_X (N, d), extra_y (N,) with sample ids
        extra_ids (N,) int, default −1).  With tolerance 0 and
        no deletions this equals the exact GP posterior on the BV set; under new length-scales the
        novelty test absorbs BVs that became redundant instead of producing an ill-conditioned Q.
        Invalid arguments raise ValueError and leave the model unchanged.
        """
        j = self._check_output(output)
        amp, w = self._amp[j], self._w[j].copy()
        if kernel is not None:
            amp, w = kernel_weights(kernel, self.n_inputs)
        nz = self._noise[j] if noise is None else _check_positive('noise', noise)
        if (extra_X is None) != (extra_y is None):
            raise ValueError('extra_X and extra_y must be given together')
        if extra_X is not None:
            extra_X = np.asarray(extra_X, dtype=float)
            extra_y = np.asarray(extra_y, dtype=float).reshape(-1)
            if extra_X.ndim != 2 or extra_X.shape[1] != self.n_inputs:
                raise ValueError(f'extra_X must have shape (N, {self.n_inputs})')
            if extra_y.shape != (extra_X.shape[0],):
                raise ValueError(f'extra_y must have shape ({extra_X.shape[0]},)')
            if not (np.all(np.isfinite(extra_X)) and np.all(np.isfinite(extra_y))):
                raise ValueError('extra_X and extra_y must be finite')
            n_extra = extra_X.shape[0]
            extra_ids = (
                np.full(n_extra, -1, np.int64)
                if extra_ids is None
                else np.asarray(extra_ids, dtype=np.int64).reshape(-1)
            )
            if extra_ids.shape != (n_extra,):
                raise ValueError(f'extra_ids must have shape ({n_extra},)')
        if kernel is not None:
            self.kernels[j] = kernel
        self._amp[j] = amp
        self._w[j] = w
        self._noise[j] = nz
        self._rebuild_one(
            j, extra_X, extra_y, reason, log=kernel is None and noise is None, ids=extra_ids
        )

    def check_health(self) -> bool:
        """
        Symmetrise C and Q and check definiteness; rebuild broken outputs. True if all fine.

        Checks Q ≻ 0 (inverse Gram), −C ⪰ 0 and Q + C ⪰ 0 (the BV posterior covariance
        K(Q + C)K ⪰ 0) up to an eigenvalue tolerance relative to ‖Q‖_F (Cholesky factorisations
        of Q, tol·I − C and Q + C + tol·I).
        """
        ok = [self._check_one(j) for j in range(self.n_outputs)]  # check every output
        return all(ok)

    def _check_one(self, j: int) -> bool:
        """Symmetrise and check output j (see ``check_health``); rebuild it on failure."""
        for M in (self._C[j], self._Q[j]):
            M += M.T.copy()
            M *= 0.5
        idx = np.flatnonzero(self._active[j])
        ok = True
        if idx.size:
            Qa = self._Q[j][np.ix_(idx, idx)]
            Ca = self._C[j][np.ix_(idx, idx)]
            # Cholesky factorisations, not eigenvalues: ≈ 1/10 of the cost (at M = 200 three
            # eigvalsh made one observe in 166 take ≈ 5 ms); tolerance relative to ‖Q‖_F ≥ λmax
            tol = _EIG_TOL * max(float(np.linalg.norm(Qa)), 1e-300)
            shift = tol * np.eye(idx.size)
            reason = None
            if not _cholesky_ok(Qa):
                reason = 'Q not positive definite (Cholesky failed)'
            elif not _cholesky_ok(shift - Ca):
                reason = 'C not negative semi-definite'
            elif not _cholesky_ok(Qa + Ca + shift):
                reason = 'Q + C not positive semi-definite'
            if reason is not None:
                ok = False
                self._repair_or_rebuild(j, reason)
        return ok

    def _repair_or_rebuild(self, j: int, reason: str) -> None:
        """Repair output j keeping its mean (``_repair_one``), else rebuild it from its BVs."""
        if self._repair_one(j, reason):
            return
        self._rebuild_one(j, None, None, reason, log=True)
        if self.on_failure is not None:
            self.on_failure(j)

    def _repair_one(self, j: int, reason: str) -> bool:
        """
        Restore Q = K_BV⁻¹ and project C onto its valid set, keeping α (the mean) unchanged.

        With K_BV = L Lᵀ and M = Lᵀ C L the BV posterior covariance is L (I + M) Lᵀ, valid iff
        −I ⪯ M ⪯ 0: M's eigenvalues are clipped to [−1, 0] (the nearest valid C in that metric).
        Returns False (nothing changed) if K_BV is not numerically positive definite.
        """
        idx = np.flatnonzero(self._active[j])
        if idx.size == 0:
            return False
        X = self._bv[j, idx]
        d2 = (((X[:, None, :] - X[None, :, :]) ** 2) * self._w[j]).sum(axis=2)
        K = self._amp[j] * np.exp(-d2)
        try:
            L = np.linalg.cholesky(K)
        except np.linalg.LinAlgError:
            return False
        Linv = np.linalg.solve(L, np.eye(idx.size))
        if not np.all(np.isfinite(Linv)):
            return False
        C = self._C[j][np.ix_(idx, idx)]
        M = L.T @ (0.5 * (C + C.T)) @ L
        ev, V = np.linalg.eigh(0.5 * (M + M.T))
        M = (V * np.clip(ev, -1.0, 0.0)) @ V.T
        ix = np.ix_(idx, idx)
        self._C[j][ix] = Linv.T @ M @ Linv
        self._Q[j][ix] = Linv.T @ Linv
        _LOG.warning('SOGP output %d: repaired C and Q (mean kept): %s', j, reason)
        self.n_repairs += 1
        return True

    def reset(self) -> None:
        """Forget all data (keep hyperparameters)."""
        for a in (self._alpha, self._C, self._Q, self._bv, self._target, self._stamp):
            a[...] = 0
        self._active[...] = False
        self._size[...] = 0
        self.n_observed = 0

    def basis(self, output: int) -> tuple[np.ndarray, np.ndarray]:
        """BV inputs (m, d) and stored targets (m,) of one output, in insertion order."""
        j = self._check_output(output)
        idx = self._order(j)
        return self._bv[j, idx].copy(), self._target[j, idx].copy()

    def basis_ids(self, output: int) -> np.ndarray:
        """Sample ids (m,) int of one output's BVs (``n_observed`` when added), insertion order."""
        j = self._check_output(output)
        return self._stamp[j, self._order(j)].copy()

    def posterior(self, output: int) -> dict[str, np.ndarray]:
        """α (m,), C (m, m) and Q (m, m) of one output over its BVs in insertion order."""
        j = self._check_output(output)
        idx = self._order(j)
        return {
            'alpha': self._alpha[j, idx].copy(),
            'C': self._C[j][np.ix_(idx, idx)].copy(),
            'Q': self._Q[j][np.ix_(idx, idx)].copy(),
        }

    def state_arrays(self) -> dict[str, np.ndarray]:
        """All state as named arrays (copies) for saving; inverse of ``load_state_arrays``."""
        return {
            'amp': self._amp.copy(),
            'w': self._w.copy(),
            'noise': self._noise.copy(),
            'alpha': self._alpha.copy(),
            'C': self._C.copy(),
            'Q': self._Q.copy(),
            'bv': self._bv.copy(),
            'target': self._target.copy(),
            'active': self._active.copy(),
            'stamp': self._stamp.copy(),
            'size': self._size.copy(),
            'counters': np.array([self.n_observed, self.n_rebuilds], np.int64),
        }

    def load_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        """Restore state saved by ``state_arrays`` (shapes must match); ValueError otherwise."""
        new: dict[str, np.ndarray] = {}
        for name, ref in self.state_arrays().items():
            if name not in arrays:
                raise ValueError(f'missing SOGP state array {name!r}')
            a = np.asarray(arrays[name])
            if a.shape != ref.shape:
                raise ValueError(f'SOGP state {name!r} has shape {a.shape}, need {ref.shape}')
            if a.dtype.kind != ref.dtype.kind:
                raise ValueError(f'SOGP state {name!r} has dtype {a.dtype}, need {ref.dtype}')
            if a.dtype.kind == 'f' and not np.all(np.isfinite(a)):
                raise ValueError(f'SOGP state array {name!r} contains NaN/Inf')
            new[name] = a.astype(ref.dtype, copy=True)
        if np.any(new['noise'] <= 0) or np.any(new['amp'] <= 0) or np.any(new['w'] <= 0):
            raise ValueError('saved hyperparameters must be > 0')
        if not np.array_equal(new['active'].sum(axis=1), new['size']):
            raise ValueError('saved SOGP basis sizes are inconsistent with the active slots')
        self._amp, self._w, self._noise = new['amp'], new['w'], new['noise']
        self._alpha, self._C, self._Q = new['alpha'], new['C'], new['Q']
        self._bv, self._target, self._active = new['bv'], new['target'], new['active']
        self._stamp, self._size = new['stamp'], new['size']
        self.n_observed, self.n_rebuilds = (int(v) for v in new['counters'])

    def update_output(self, output: int, x: np.ndarray, y: float, sample_id: int) -> None:
        """
        One online update of output ``output`` alone with x (d,) float64, target y, id sample_id.

        No validation and ``n_observed`` is not advanced (used to build a model on stored data).
        """
        self._update(slice(output, output + 1), x[None, :], np.array([y]), int(sample_id))

    def update_all(self, x: np.ndarray, y: np.ndarray, sample_id: int) -> None:
        """Do ``update_output`` for every output at once: x (d,), y (n,) float64, finite."""
        self._update(slice(None), x[None, :], y, int(sample_id))

    def update_batch(
        self,
        X: np.ndarray,
        Y: np.ndarray,
        ids: np.ndarray,
        outputs: Sequence[int] | np.ndarray | None = None,
    ) -> None:
        """
        ``update_output``/``update_all`` for the samples X (N, d), Y (N, n), ids (N,) in order.

        ``outputs`` (distinct ints, None = all) are the outputs that must be updated; only their
        columns of Y are used.  The compiled path updates exactly those; the numpy path updates
        a single listed output alone and otherwise all outputs with all columns of Y (one
        vectorised update, as ``update_all``), which gives the listed outputs the same result.
        One compiled call for all N samples; no validation.
        """
        X = np.ascontiguousarray(X, dtype=float)
        ids = np.ascontiguousarray(ids, dtype=np.int64)
        Y = np.asarray(Y, dtype=float).reshape(X.shape[0], self.n_outputs)
        outs = self._all if outputs is None else np.asarray(outputs, dtype=np.int64).reshape(-1)
        if not self.compiled:
            for t in range(X.shape[0]):
                if outs.size == 1:
                    j = int(outs[0])
                    self._update(slice(j, j + 1), X[t:t + 1], Y[t, j:j + 1].copy(), int(ids[t]))
                else:
                    self._update(slice(None), X[t:t + 1], Y[t].copy(), int(ids[t]))
            return
        Ys = np.ascontiguousarray(Y[:, outs])
        t = 0
        while t < X.shape[0]:
            t += sogp_kernels.update_many(
                self._alpha, self._C, self._Q, self._bv, self._target, self._active, self._stamp,
                self._size, self._amp, self._w, self._noise, X[t:], Ys[t:], ids[t:], outs,
                self.tolerance, self.max_basis, self.duplicate_tolerance, _VAR_FLOOR, _NEG_TOL,
                self._k, self._ck, self._qk, self._stats, self._col)
            if t < X.shape[0]:  # sample t needs a repair first: the Python path handles it
                for jj, j in enumerate(outs):
                    self._update(slice(j, j + 1), X[t:t + 1], Ys[t, jj:jj + 1].copy(),
                                 int(ids[t]))
                t += 1

    def install_output(
        self, output: int, source: SparseOnlineGPBank, source_output: int = 0
    ) -> None:
        """
        Replace output ``output``'s posterior, kernel and noise by output ``source_output``.

        ``source`` is another bank (the model built on the replay buffer).

        ``source`` must have the same n_inputs and max_basis (ValueError otherwise).
        """
        j = self._check_output(output)
        i = source._check_output(source_output)
        if source.n_inputs != self.n_inputs or source.max_basis != self.max_basis:
            raise ValueError('source must have the same n_inputs and max_basis')
        for name in ('_alpha', '_C', '_Q', '_bv', '_target', '_active', '_stamp', '_size',
                     '_amp', '_w', '_noise'):
            getattr(self, name)[j] = getattr(source, name)[i]
        self.kernels[j] = source.kernels[i]
        self.n_rebuilds += 1

    def set_kernel(self, output: int, kernel: Any) -> None:
        """Replace the kernel object of one output without touching the posterior (for loading)."""
        j = self._check_output(output)
        amp, w = kernel_weights(kernel, self.n_inputs)
        if not (np.isclose(amp, self._amp[j], rtol=1e-12) and np.allclose(w, self._w[j], 1e-12)):
            raise ValueError("kernel hyperparameters differ from the stored posterior's")
        self.kernels[j] = kernel

    # ------------------------------------------------------------------ internals
    def _check_output(self, output: int) -> int:
        if int(output) != output or not 0 <= output < self.n_outputs:
            raise ValueError(f'output must be an integer in [0, {self.n_outputs}), got {output!r}')
        return int(output)

    def _order(self, j: int) -> np.ndarray:
        idx = np.flatnonzero(self._active[j])
        return idx[np.argsort(self._stamp[j, idx], kind='stable')]

    def _kvec(self, sl: slice, x: np.ndarray) -> np.ndarray:
        """k(BV, x) (n_sl, m1) for x (1, d) or (n_sl, d)."""
        diff = self._bv[sl] - x[:, None, :]
        diff *= diff
        r2 = np.matmul(diff, self._w[sl, :, None])[:, :, 0]
        np.negative(r2, out=r2)
        np.exp(r2, out=r2)
        r2 *= self._amp[sl, None]
        return r2

    def _update(
        self, sl: slice, x: np.ndarray, y: np.ndarray, stamp: int, retry: bool = True
    ) -> None:
        """One online update of the outputs in slice ``sl`` with x (1, d), y (n_sl,), id stamp."""
        if self.compiled and x.shape[0] == 1:
            j0 = 0 if sl.start is None else sl.start
            j1 = self.n_outputs if sl.stop is None else sl.stop
            if self._update_one(np.ascontiguousarray(x[0]), np.ascontiguousarray(y), stamp,
                                self._all[j0:j1], retry):
                self._recover_compiled(sl, x, y, stamp)
            return
        return self._update_numpy(sl, x, y, stamp, retry)

    def _update_one(self, x: np.ndarray, y: np.ndarray, stamp: int, outs: np.ndarray,
                    retry: bool) -> bool:
        """
        Run the compiled update of outputs ``outs`` with x (d,), y (len(outs),) C-contiguous.

        Returns True if the kernel refused the sample (σ² and γ in ``_stats``: recover it).
        """
        return bool(sogp_kernels.update_one(
            self._alpha, self._C, self._Q, self._bv, self._target, self._active, self._stamp,
            self._size, self._amp, self._w, self._noise, x, y, stamp, outs,
            self.tolerance, self.max_basis, self.duplicate_tolerance, _VAR_FLOOR, _NEG_TOL,
            retry, self._k, self._ck, self._qk, self._stats, self._col))

    def _recover_compiled(self, sl: slice, x: np.ndarray, y: np.ndarray, stamp: int) -> None:
        """After the update kernel refused a sample (stats hold σ² and γ): ``_recover`` it."""
        j0 = 0 if sl.start is None else sl.start
        j1 = self.n_outputs if sl.stop is None else sl.stop
        stats = self._stats[j0:j1]
        amp = self._amp[j0:j1]
        bad = (stats[:, 1] < -_NEG_TOL * amp) | (stats[:, 2] < -_NEG_TOL * amp)
        self._recover(sl, x, y, bad, stats[:, 1].copy(), stamp)

    def _update_numpy(
        self, sl: slice, x: np.ndarray, y: np.ndarray, stamp: int, retry: bool = True
    ) -> None:
        """Run the numpy reference implementation of ``_update`` (vectorised over the outputs)."""
        amp = self._amp[sl]
        alpha, C, Q, active = self._alpha[sl], self._C[sl], self._Q[sl], self._active[sl]
        k = self._kvec(sl, x)
        ck = np.einsum('nij,nj->ni', C, k)
        qk = np.einsum('nij,nj->ni', Q, k)  # ê, the projection coefficients
        mean = np.einsum('nm,nm->n', k, alpha)
        s2 = amp + np.einsum('nm,nm->n', k, ck)
        gamma = amp - np.einsum('nm,nm->n', k, qk)
        bad = (s2 < -_NEG_TOL * amp) | (gamma < -_NEG_TOL * amp)
        if retry and bad.any():
            self._recover(sl, x, y, bad, s2, stamp)
            return
        floor = _VAR_FLOOR * amp
        np.maximum(s2, floor, out=s2)
        denom = self._noise[sl] + s2
        r = -1.0 / denom
        q = (y - mean) / denom
        full = (gamma >= self.tolerance * amp) & (gamma > floor)
        n_sl = alpha.shape[0]
        ar = self._ar[:n_sl]
        size = self._size[sl]
        delete = None
        if full.any():
            slot = np.argmin(active, axis=1)
            at_cap = full & (size >= self.max_basis)
            if at_cap.any():
                # Scores |α_i|²/(Q_ii + C_ii) after the full update, from O(m) quantities.  If
                # the new point itself scores lowest, "add then delete it" equals the sparse
                # update exactly (Csató's thesis), so do that and skip the O(m²) work.
                s_f = ck.copy()
                s_f[ar, slot] = 1.0
                e_f = qk.copy()
                e_f[ar, slot] = -1.0
                a_new = alpha + q[:, None] * s_f
                ig = 1.0 / np.where(full, gamma, 1.0)
                dq = Q.diagonal(axis1=1, axis2=2) + (e_f * e_f) * ig[:, None]
                dc = C.diagonal(axis1=1, axis2=2) + (s_f * s_f) * r[:, None]
                act = active.copy()
                act[ar, slot] = True
                with np.errstate(over='ignore'):
                    score = np.where(act, a_new * a_new / np.maximum(dq + dc, 1e-300), np.inf)
                loc = np.argmin(score, axis=1)
                replace = at_cap & (loc == slot)
                full &= ~replace
                delete = at_cap & ~replace
                if not delete.any():
                    delete = None
        notfull = ~full
        s = ck
        if notfull.any():
            s += qk * notfull[:, None]
        if full.any():
            s[ar, slot] = full
        alpha += q[:, None] * s
        ss = np.einsum('ni,nj->nij', s, s)
        ss *= r[:, None, None]
        C += ss
        if not full.any():
            return
        e = qk
        e[ar, slot] = -1.0
        wgt = np.where(full, 1.0 / np.where(full, gamma, 1.0), 0.0)
        ee = np.einsum('ni,nj->nij', e, e)
        ee *= wgt[:, None, None]
        Q += ee
        fi = np.flatnonzero(full)
        sj = slot[fi]
        self._bv[sl][fi, sj] = x[0] if x.shape[0] == 1 else x[fi]
        self._target[sl][fi, sj] = y[fi]
        active[fi, sj] = True
        self._stamp[sl][fi, sj] = stamp
        size[fi] += 1
        if delete is not None:
            self._delete(sl, delete, loc)
        if self.duplicate_tolerance > 0.0:
            self._prune_duplicates(sl, full)

    def _recover(
        self, sl: slice, x: np.ndarray, y: np.ndarray, bad: np.ndarray, s2: np.ndarray, stamp: int
    ) -> None:
        """Rebuild outputs whose C or Q lost definiteness, then redo this sample one by one."""
        base = 0 if sl.start is None else sl.start
        for i in range(bad.size):
            j = base + i
            if bad[i]:
                why = 'negative predictive variance' if s2[i] < 0 else 'negative novelty'
                self._repair_or_rebuild(j, why + ' (C or Q lost definiteness)')
            self._update(slice(j, j + 1), x, y[i:i + 1], stamp, retry=False)

    def _prune_duplicates(self, sl: slice, rows: np.ndarray) -> None:
        """Delete BVs with 1/Q_ii < duplicate_tolerance·k_ii in the outputs flagged by rows."""
        thr = 1.0 / (self.duplicate_tolerance * self._amp[sl])  # Q_ii > thr <=> 1/Q_ii small
        Q, active, size = self._Q[sl], self._active[sl], self._size[sl]
        while True:
            diagq = Q.diagonal(axis1=1, axis2=2)
            hit = (diagq > thr[:, None]) & active
            rows = rows & hit.any(axis=1) & (size > 1)
            if not rows.any():
                return
            loc = np.argmax(np.where(hit, diagq, -np.inf), axis=1)
            self._delete(sl, rows, loc)

    def _delete(self, sl: slice, mask: np.ndarray, loc: np.ndarray) -> None:
        """
        Remove BV slot loc[i] of the outputs with mask[i] (Csató's exact deletion equations).

        α̂ = α − α*·Q*/q*,  Ĉ = C + c*·Q*Q*ᵀ/q*² − (Q*C*ᵀ + C*Q*ᵀ)/q*,  Q̂ = Q − Q*Q*ᵀ/q*, where
        * is the removed slot, Q* and C* its columns without the slot itself.
        """
        Q, C, alpha = self._Q[sl], self._C[sl], self._alpha[sl]
        n_sl = alpha.shape[0]
        ar = self._ar[:n_sl]
        qs = Q[ar, :, loc]  # (n_sl, m1) copies of column loc (= row, symmetric)
        cs = C[ar, :, loc]
        qstar = qs[ar, loc].copy()
        cstar = cs[ar, loc].copy()
        astar = alpha[ar, loc]
        qs[ar, loc] = 0.0
        cs[ar, loc] = 0.0
        iq = np.where(mask, 1.0 / np.where(mask, qstar, 1.0), 0.0)  # 0 for untouched outputs
        alpha -= (astar * iq)[:, None] * qs
        qq = np.einsum('ni,nj->nij', qs, qs)
        qc = np.einsum('ni,nj->nij', qs, cs)
        qc += qc.transpose(0, 2, 1)
        qc *= iq[:, None, None]
        C -= qc
        Q -= qq * iq[:, None, None]
        qq *= (cstar * iq * iq)[:, None, None]
        C += qq
        mi = np.flatnonzero(mask)
        li = loc[mi]
        for M in (Q, C):
            M[mi, li, :] = 0.0
            M[mi, :, li] = 0.0
        alpha[mi, li] = 0.0
        self._bv[sl][mi, li] = 0.0
        self._target[sl][mi, li] = 0.0
        self._active[sl][mi, li] = False
        self._size[sl][mi] -= 1

    def _rebuild_one(
        self,
        j: int,
        extra_X: np.ndarray | None,
        extra_y: np.ndarray | None,
        reason: str,
        log: bool,
        ids: np.ndarray | None = None,
    ) -> None:
        idx = self._order(j)
        X = self._bv[j, idx].copy()
        y = self._target[j, idx].copy()
        st = self._stamp[j, idx].copy()
        if extra_X is not None:
            X = np.vstack([X, extra_X])
            y = np.concatenate([y, extra_y])
            st = np.concatenate([st, ids if ids is not None else np.full(len(extra_y), -1)])
        if log:
            _LOG.warning('SOGP output %d: rebuilding from %d stored BVs: %s', j, idx.size, reason)
        for a in (self._alpha, self._C, self._Q, self._bv, self._target, self._stamp):
            a[j] = 0
        self._active[j] = False
        self._size[j] = 0
        sl = slice(j, j + 1)
        for i in range(X.shape[0]):
            self._update(sl, X[i:i + 1], y[i:i + 1], int(st[i]), retry=False)
        self.n_rebuilds += 1


class SparseOnlineGP(SparseOnlineGPBank):
    """
    Single-output sparse online GP (Csató & Opper 2002); see the module docstring.

    ``SparseOnlineGP(kernel, noise, n_inputs, max_basis=35, tolerance=1e-3, ...)`` with a scalar
    noise variance σ_n² > 0; ``observe(x (d,), y float)``; ``predict(X)`` → mean (N,), var (N,).
    """

    def __init__(
        self,
        kernel: Any,
        noise: float,
        n_inputs: int,
        max_basis: int = 35,
        tolerance: float = 1e-3,
        duplicate_tolerance: float = 1e-6,
        check_every: int = 1000,
        compiled: bool | None = None,
    ) -> None:
        _check_positive('noise', noise)
        super().__init__(
            [kernel], [noise], n_inputs, max_basis, tolerance, duplicate_tolerance, check_every,
            compiled,
        )

    @property
    def kernel(self) -> Any:
        """Return the kernel object."""
        return self.kernels[0]

    def observe(self, x: np.ndarray, y: float | np.ndarray) -> None:  # type: ignore[override]
        """Learn one sample x (d,), scalar target y; ValueError on bad input (state unchanged)."""
        y_arr = np.asarray(y, dtype=float).reshape(-1)
        if y_arr.shape != (1,):
            raise ValueError(f'y must be a scalar, got shape {np.shape(y)}')
        super().observe(x, y_arr)

    def predict(  # type: ignore[override]
        self, X: np.ndarray, return_var: bool = True, include_noise: bool = False
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Posterior mean (N,) and variance (N,) at X (N, d); scalars' arrays () for x (d,)."""
        mean, var = super().predict(X, return_var, include_noise)
        return mean[..., 0], (None if var is None else var[..., 0])

    def rebuild(  # type: ignore[override]
        self,
        kernel: Any | None = None,
        noise: float | None = None,
        extra_X: np.ndarray | None = None,
        extra_y: np.ndarray | None = None,
        reason: str = 'hyperparameter change',
    ) -> None:
        """Rebuild the posterior from the stored BVs/targets, optionally with new kernel/noise."""
        super().rebuild(0, kernel, noise, extra_X, extra_y, reason)
