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
``AdaptiveRigidBodyPrior``: a rigid-body prior whose inertial and friction parameters are learned.

The rigid-body inverse dynamics is linear in the inertial parameters, τ = Y(q, q̇, q̈)·θ
(``pinocchio.computeJointTorqueRegressor``: 10 per body, [m, m·c (3), I at the joint frame
(6)]; compiled: the batch kernels of ``rigid_body_kernels``), and so are motor inertia and the
prior's friction law.  Per joint j four more columns:
armature q̈_j (kg·m²), viscous q̇_j (N·m·s/rad), and the odd and even parts of the tanh-smoothed
asymmetric Coulomb law, tanh(q̇_j/v) and |tanh(q̇_j/v)| (N·m; the form of
``sim_node.friction.FrictionModel`` and of the URDF prior's friction).  With 6 bodies p = 84.

Bayesian linear regression on that regressor (semiparametric inverse dynamics, Nguyen-Tuong &
Peters 2010): prior θ ~ N(θ0, S²), S = diag(s) with s_i = √((ρ·|θ0_i|)² + floor_i²) (relative
std ρ plus an absolute floor per parameter kind, see ``STD_FLOORS``); joint-j labels
τ_j = Y_j·θ + ε, ε ~ N(0, σ_j²).  The update works in normalised coordinates φ = S⁻¹(θ − θ0) in
square-root information form: an upper-triangular R and z with RᵀR = Λ = I + Σ A_kᵀA_k and
Rᵀz = Σ A_kᵀb_k, A_k = W½·Y(x_k)·S, b_k = W½(τ_k − Y(x_k)θ0).  New rows are stacked under
[R | z] and re-triangularised (never forming the Gram matrix, whose rounding swamps I once
the data weight is large: an information-form Cholesky failed at σ = 1e-7 N·m in the tests).
Compiled (default): each sample's rows are folded at once by Givens rotations in numba (O(p²)
per row, a flat cost per sample); reference (``compiled=False``): rows are batched and folded
by scipy's Householder QR every ≥ p rows.  |R_ii| ≥ 1 never decreases, so Λ and the posterior
covariance S·Λ⁻¹·S stay symmetric positive definite; the estimate is θ̂ = θ0 + S·R⁻¹z (one
triangular solve).

* ``mode="full"``: θ0 is the a-priori model (inertias, armature, friction); at zero data the
  prior equals that ``RigidBodyPrior`` (to rounding).
* ``mode="gravity"``: only the gravity-relevant parameters (m, m·c) start at the model's values;
  rotational inertias, armature and friction start at 0 with the broad ``UNKNOWN_STD``.  At rest
  (q̇ = q̈ = 0) the prior equals G(q) of the model.

Rows of joint j with |q̇_j| < ``stiction_velocity`` are not used: under stiction the torque of a
joint at rest is set-valued (anything within the breakaway band), so that label is no function
of the state.  Non-finite input raises ValueError naming the field and leaves the state unchanged.

The prior evaluates with its *serving* parameters ``theta`` (``__call__``); ``update`` only
changes the information, and ``adopt`` makes the current estimate (or given parameters) the
serving ones.  The learner decides when (see ``SogpLearner`` and docs/learner.md): a GP models
the residual against the serving prior, so that prior must not move under its stored residuals.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .priors import _check_inputs, RigidBodyPrior

#: Absolute floors of the prior std per parameter kind, in SI units: mass kg, first moment m·c
#: kg·m, inertia at the joint frame kg·m², armature kg·m², viscous N·m·s/rad, Coulomb N·m.
STD_FLOORS = {'mass': 0.1, 'first_moment': 0.01, 'inertia': 0.01, 'armature': 0.01,
              'viscous': 0.1, 'coulomb': 0.2}
#: Prior std (same units) of the parameters a gravity-only user does not know (start at 0).
UNKNOWN_STD = {'inertia': 1.0, 'armature': 1.0, 'viscous': 5.0, 'coulomb': 5.0}
ADAPTIVE_MODES = ('full', 'gravity')


def _friction_parameters(friction: Any, n: int) -> tuple[np.ndarray, float]:
    """Viscous, odd and even Coulomb levels (3, n) and the tanh scale v of a prior's friction."""
    if friction is None:
        return np.zeros((3, n)), 0.05
    if all(hasattr(friction, a) for a in ('viscous', 'coulomb_pos', 'coulomb_neg',
                                          'velocity_scale')):
        cp = np.asarray(friction.coulomb_pos, float)
        cn = np.asarray(friction.coulomb_neg, float)
        return (np.array([np.asarray(friction.viscous, float), 0.5 * (cp - cn), 0.5 * (cp + cn)]),
                float(friction.velocity_scale))
    if all(hasattr(friction, a) for a in ('damping', 'coulomb', 'velocity_scale')):
        return (np.array([np.asarray(friction.damping, float), np.asarray(friction.coulomb, float),
                          np.zeros(n)]), float(friction.velocity_scale))
    raise ValueError('friction: the adaptive prior needs viscous + Coulomb friction '
                     '(FrictionModel or URDF friction), got a custom callable')


class AdaptiveRigidBodyPrior:
    """
    Rigid-body prior τ = Y(x)·θ with θ identified online by Bayesian linear regression.

    Parameters
    ----------
    model:
        ``pinocchio.Model`` (kinematics; its inertias are not used after construction).
    theta0:
        (p,) prior mean of θ: 10 per body (kg, kg·m, kg·m²), then armature (n,) kg·m²,
        viscous (n,) N·m·s/rad, odd and even Coulomb (n,) each N·m.
    theta_std:
        (p,) prior std of θ, same units, > 0.
    mode:
        ``"full"`` or ``"gravity"`` (what the user knew; for the description only).
    velocity_scale:
        tanh scale v of the Coulomb columns, rad/s (0 = exact sign).
    noise_std:
        label noise std σ_j per joint, N·m, scalar or (n,), > 0.
    stiction_velocity:
        rows of joint j with |q̇_j| < this (rad/s) are not learned; >= 0.
    compiled:
        fold each sample's rows into [R | z] at once with the numba Givens kernel (True), or
        batch them and re-triangularise with scipy's Householder QR every ≥ p rows (False, the
        reference); None (default) = numba when importable.  Both give the same posterior to
        rounding (test_adaptive_prior.py).  Settable later (``prior.compiled = False``).

    Use ``from_prior`` to build one from a ``RigidBodyPrior``.

    """

    adaptive = True

    def __init__(self, model: Any, theta0: Any, theta_std: Any, mode: str = 'full',
                 velocity_scale: float = 0.05, noise_std: Any = 10.0,
                 stiction_velocity: float = 0.02, compiled: bool | None = None) -> None:
        import pinocchio as pin

        if not isinstance(model, pin.Model) or model.nq != model.nv or model.nv < 1:
            raise ValueError('model must be a pinocchio.Model with nq == nv >= 1')
        if mode not in ADAPTIVE_MODES:
            raise ValueError(f'mode must be one of {ADAPTIVE_MODES}, got {mode!r}')
        n = int(model.nv)
        nb = model.njoints - 1
        p = 10 * nb + 4 * n
        th0 = np.array(theta0, dtype=float).reshape(-1)
        sd = np.array(theta_std, dtype=float).reshape(-1)
        if th0.shape != (p,) or not np.all(np.isfinite(th0)):
            raise ValueError(f'theta0 must be {p} finite numbers, got shape {th0.shape}')
        if sd.shape != (p,) or not np.all(np.isfinite(sd)) or np.any(sd <= 0):
            raise ValueError(f'theta_std must be {p} finite numbers > 0, got shape {sd.shape}')
        vs = float(velocity_scale)
        if not np.isfinite(vs) or vs < 0:
            raise ValueError(f'velocity_scale must be >= 0 rad/s, got {velocity_scale!r}')
        ns = np.array(noise_std, dtype=float)
        if ns.ndim == 0:
            ns = np.full(n, float(ns))
        if ns.shape != (n,) or not np.all(np.isfinite(ns)) or np.any(ns <= 0):
            raise ValueError(f'noise_std must be a number > 0 N·m or ({n},) of them')
        sv = float(stiction_velocity)
        if not np.isfinite(sv) or sv < 0:
            raise ValueError(f'stiction_velocity must be >= 0 rad/s, got {stiction_velocity!r}')
        self._pin = pin
        self.model = model.copy()
        self.model.armature = np.zeros(n)  # armature is a column of Y, not part of the model
        self.data = self.model.createData()
        self.n_joints = n
        self.n_params = p
        self.mode = mode
        self.velocity_scale = vs
        self.noise_std = ns
        self.stiction_velocity = sv
        self.theta0 = th0
        self.theta_std = sd
        self.theta = th0.copy()  # the serving parameters
        self.sqrt_info = np.hstack([np.eye(p), np.zeros((p, 1))])  # [R | z], RᵀR = Λ
        self._pending: list[np.ndarray] = []  # weighted rows [A | b] not yet folded in
        self._pending_rows = 0
        self.n_rows = np.zeros(n, np.int64)  # rows learned per joint
        self.n_rejected = np.zeros(n, np.int64)  # rows rejected as at rest
        self._compiled = False
        self._chain: tuple[np.ndarray, ...] | None = None  # the compiled dynamics' model arrays
        self.compiled = compiled
        self._nb10 = p - 4 * n
        self._diag = np.arange(n) * (p + 1) + self._nb10  # flat (n·p) index of column nb10 + j
        self._row = np.zeros(p + 1)  # work row of the compiled fold
        self._inv_noise = 1.0 / self.noise_std

    @property
    def compiled(self) -> bool:
        """Whether the rows are folded by the numba Givens kernel (see the class docstring)."""
        return self._compiled

    @compiled.setter
    def compiled(self, value: bool | None) -> None:
        from . import sogp_kernels

        sogp_kernels.check_compiled(value)
        self._fold()  # pending rows of the reference path go in first
        self._compiled = bool(sogp_kernels.AVAILABLE if value is None else value)
        if self._compiled:
            from . import rigid_body_kernels

            sogp_kernels.warm_up()
            rigid_body_kernels.warm_up()
            self._rbk, self._fold_kernel = rigid_body_kernels, sogp_kernels.fold_regressor
            if self._chain is None:  # None again for joints the kernels do not support
                self._chain = rigid_body_kernels.chain_of(self.model)
            if self._chain is not None:  # the regressor of one state, reused by `observe_row`
                self._y1 = np.zeros((1, self.n_joints, self.n_params))

    @classmethod
    def from_prior(cls, prior: RigidBodyPrior, relative_std: float = 0.2,
                   noise_std: Any = 10.0, stiction_velocity: float = 0.02,
                   velocity_scale: float | None = None) -> AdaptiveRigidBodyPrior:
        """
        Start from a ``RigidBodyPrior`` (its mode, model, armature and friction form).

        ``relative_std`` ρ (dimensionless, >= 0) with ``STD_FLOORS``; in gravity mode the
        unknown parameters get ``UNKNOWN_STD``.  ``velocity_scale`` (rad/s) of the Coulomb
        columns defaults to the prior friction's.  A full prior is checked: at random states
        Y·θ0 must reproduce it (else ValueError, e.g. for a friction law of another form).
        """
        if not isinstance(prior, RigidBodyPrior):
            raise ValueError(f'prior must be a RigidBodyPrior, got {type(prior).__name__}')
        rho = float(relative_std)
        if not np.isfinite(rho) or rho < 0:
            raise ValueError(f'relative_std must be a number >= 0, got {relative_std!r}')
        model = prior.model
        n = prior.n_joints
        full = prior.mode == 'full'
        inertial = np.concatenate([np.asarray(model.inertias[i].toDynamicParameters(), float)
                                   for i in range(1, model.njoints)])
        fr, vs = _friction_parameters(prior.friction if full else None, n)
        if velocity_scale is not None:
            vs = float(velocity_scale)
        nb = model.njoints - 1
        kinds = np.array((['mass'] + ['first_moment'] * 3 + ['inertia'] * 6) * nb
                         + ['armature'] * n + ['viscous'] * n + ['coulomb'] * (2 * n))
        theta0 = np.concatenate([inertial, np.asarray(model.armature, float), fr.reshape(-1)])
        floors = np.array([STD_FLOORS[k] for k in kinds])
        std = np.sqrt((rho * np.abs(theta0)) ** 2 + floors ** 2)
        if not full:
            unknown = ~np.isin(kinds, ('mass', 'first_moment'))
            theta0[unknown] = 0.0
            std[unknown] = [UNKNOWN_STD[k] for k in kinds[unknown]]
        out = cls(model, theta0, std, mode=prior.mode, velocity_scale=vs, noise_std=noise_std,
                  stiction_velocity=stiction_velocity)
        rng = np.random.default_rng(0)
        X = np.hstack([rng.uniform(-2, 2, (4, n)), rng.uniform(-1, 1, (4, n)),
                       rng.uniform(-3, 3, (4, n))])
        if not full:
            X[:, n:] = 0.0
        ref, got = prior(X), out(X)
        if not np.allclose(got, ref, rtol=1e-9, atol=1e-9 * (1 + np.abs(ref).max())):
            raise ValueError('prior: its dynamics is not linear in the adaptive parameters '
                             f'(max deviation {np.abs(got - ref).max():.3g} N·m)')
        return out

    # ------------------------------------------------------------------ evaluation
    def regressor(self, X: Any) -> np.ndarray:
        """Regressor Y (N, n, p) of rows x = [q, qd, qdd] of X (N, 3n); τ = Y·θ in N·m."""
        return self._regressor(_check_inputs(X, self.n_joints))

    def _regressor(self, A: np.ndarray) -> np.ndarray:
        """``regressor`` of checked rows A (N, 3n)."""
        n = self.n_joints
        nb10 = self.n_params - 4 * n
        N = A.shape[0]
        Y = np.zeros((N, n, self.n_params))
        if self._chain is not None and self._compiled:
            self._rbk.regressor(*self._chain, self.velocity_scale, np.ascontiguousarray(A), Y)
            return Y
        qd = A[:, n:2 * n]
        s = np.tanh(qd / self.velocity_scale) if self.velocity_scale > 0 else np.sign(qd)
        pin, model, data = self._pin, self.model, self.data
        for i in range(N):
            Y[i, :, :nb10] = pin.computeJointTorqueRegressor(model, data, A[i, :n], A[i, n:2 * n],
                                                             A[i, 2 * n:])
        flat = Y.reshape(N, -1)  # column nb10 + k·n + j of row j is flat index j·(p + 1) + ...
        diag = self._diag
        flat[:, diag] = A[:, 2 * n:]
        flat[:, diag + n] = qd
        flat[:, diag + 2 * n] = s
        flat[:, diag + 3 * n] = np.abs(s)
        return Y

    def torques(self, X: Any, theta: Any = None) -> np.ndarray:
        """
        Torques (N, n) N·m of X (N, 3n) with parameters ``theta`` (p,) (None = serving).

        Compiled: the Newton-Euler kernel of ``rigid_body_kernels`` (Y·θ without forming Y, any
        θ); reference: ``regressor(X) @ theta`` with Pinocchio's regressor.
        """
        th = self.theta if theta is None else np.asarray(theta, dtype=float)
        A = _check_inputs(X, self.n_joints)
        if th.shape != (self.n_params,):
            raise ValueError(f'theta must have shape ({self.n_params},), got {th.shape}')
        if self._chain is not None and self._compiled:
            out = np.empty((A.shape[0], self.n_joints))
            self._rbk.torques(*self._chain, th if th.flags.c_contiguous else th.copy(),
                              self.velocity_scale, A if A.flags.c_contiguous else A.copy(), out)
            return out
        return self._regressor(A) @ th

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """Torques (N, n) N·m for rows x = [q, qd, qdd] of X (N, 3n), serving parameters."""
        return self.torques(X)

    def evaluate_unchecked(self, A: np.ndarray) -> np.ndarray:
        """
        ``self(A)`` for C-contiguous, finite float64 rows A (N, 3n), without validation.

        The learner's hot path (it has checked its inputs); the same computation as ``torques``.
        """
        if self._chain is not None and self._compiled:
            out = np.empty((A.shape[0], self.n_joints))
            self._rbk.torques(*self._chain, self.theta, self.velocity_scale, A, out)
            return out
        return self.torques(A)

    # ------------------------------------------------------------------ learning
    def update(self, X: Any, tau: Any) -> int:
        """
        Learn samples X (N, 3n) [rad, rad/s, rad/s²] with torques tau (N, n) N·m.

        Rows of a joint at rest (|q̇_j| < ``stiction_velocity``) are skipped.  Returns the number
        of joint rows learned.  Bad input raises ValueError; the state is then unchanged.
        """
        try:
            A = _check_inputs(X, self.n_joints)
        except ValueError as exc:
            raise ValueError(f'X: {exc}') from None
        n = self.n_joints
        T = np.asarray(tau, dtype=float)
        if T.ndim == 1:
            T = T[None, :]
        if T.shape != (A.shape[0], n):
            raise ValueError(f'tau must have shape ({A.shape[0]}, {n}) N·m, got {np.shape(tau)}')
        if not np.all(np.isfinite(T)):
            raise ValueError('tau must be finite (no NaN/Inf)')
        return self._learn(A, T, self._regressor(A))

    def evaluate_and_update(self, X: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """
        Return the serving torques (N, n) N·m of X (N, 3n), then ``update(X, tau)``.

        One regressor for both (the learner's ``observe``; X and tau must be finite, the
        caller checks that, the shapes are checked here).  The torques are those of the
        serving θ before the update (``update`` does not change them), Y·θ exactly as
        ``regressor(X) @ theta``.
        """
        A = np.asarray(X, dtype=float)
        T = np.asarray(tau, dtype=float)
        n = self.n_joints
        if A.ndim != 2 or A.shape[1] != 3 * n or T.shape != (A.shape[0], n):
            raise ValueError(f'X must be (N, {3 * self.n_joints}) and tau (N, {self.n_joints})')
        Y = self._regressor(A)
        out = Y @ self.theta
        self._learn(A, T, Y)
        return out

    def observe_row(self, A: np.ndarray, T: np.ndarray) -> np.ndarray:
        """
        ``evaluate_and_update`` of one state, without validation: torques (1, n) N·m.

        A (1, 3n) and T (1, n) C-contiguous, finite float64 (the learner's ``observe`` has
        checked them).  Compiled: the regressor goes into a reused work array (the kernel
        writes the same entries every time, the others stay 0) and the rows are folded by the
        same kernel call as ``_learn`` makes, so the result is that of ``evaluate_and_update``
        bit for bit; otherwise ``evaluate_and_update`` itself.
        """
        if self._chain is None or not self._compiled:
            return self.evaluate_and_update(A, T)
        Y = self._y1
        self._rbk.regressor(*self._chain, self.velocity_scale, A, Y)
        out = Y @ self.theta
        self._fold_kernel(self.sqrt_info, Y, T, A, self.theta0, self.theta_std, self._inv_noise,
                          self.stiction_velocity, self.n_rows, self.n_rejected, self._row)
        return out

    def _learn(self, A: np.ndarray, T: np.ndarray, Y: np.ndarray) -> int:
        """``update`` of checked rows A (N, 3n), T (N, n) with their regressor Y (N, n, p)."""
        if self._compiled:  # fold at once, row by row: O(p²) per row, no batch spike
            return int(self._fold_kernel(
                self.sqrt_info, Y, np.ascontiguousarray(T), np.ascontiguousarray(A), self.theta0,
                self.theta_std, self._inv_noise, self.stiction_velocity, self.n_rows,
                self.n_rejected, self._row))
        n = self.n_joints
        keep = np.abs(A[:, n:2 * n]) >= self.stiction_velocity  # (N, n)
        w = keep / self.noise_std  # W½ per row, 0 for rejected rows
        n_keep = int(keep.sum())
        self.n_rows += keep.sum(axis=0)
        self.n_rejected += A.shape[0] - keep.sum(axis=0)
        Aw = (Y * self.theta_std) * w[:, :, None]  # (N, n, p)
        b = (T - Y @ self.theta0) * w
        rows = keep.reshape(-1)
        if n_keep:
            self._pending.append(np.hstack([Aw.reshape(-1, self.n_params)[rows],
                                            b.reshape(-1)[rows, None]]))
            self._pending_rows += n_keep
        if self._pending_rows >= self.n_params:
            self._fold()
        return n_keep

    def _fold(self) -> None:
        """Fold the pending rows into [R | z] (Householder QR of the stacked rows)."""
        if not self._pending:
            return
        import scipy.linalg as sla

        M = np.vstack([self.sqrt_info] + self._pending)
        R = sla.qr(M, mode='r', overwrite_a=True, check_finite=False)[0]
        self.sqrt_info = np.triu(R[:self.n_params])
        self._pending, self._pending_rows = [], 0

    @property
    def info(self) -> np.ndarray:
        """Information matrix Λ = RᵀR (p, p) in normalised coordinates."""
        self._fold()
        R = self.sqrt_info[:, :-1]
        return R.T @ R

    def estimate(self) -> np.ndarray:
        """Posterior mean θ̂ (p,) of the parameters (same units as ``theta0``)."""
        import scipy.linalg as sla

        self._fold()
        phi = sla.solve_triangular(self.sqrt_info[:, :-1], self.sqrt_info[:, -1])
        return self.theta0 + self.theta_std * phi

    def covariance(self) -> np.ndarray:
        """Return the posterior covariance of θ, S·Λ⁻¹·S = S·R⁻¹R⁻ᵀ·S, shape (p, p)."""
        import scipy.linalg as sla

        self._fold()
        Rinv = sla.solve_triangular(self.sqrt_info[:, :-1], np.eye(self.n_params))
        return self.theta_std[:, None] * (Rinv @ Rinv.T) * self.theta_std[None, :]

    def adopt(self, theta: Any = None) -> np.ndarray:
        """Serve ``theta`` (p,) (default: the current estimate); return it."""
        th = self.estimate() if theta is None else np.array(theta, dtype=float).reshape(-1)
        if th.shape != (self.n_params,) or not np.all(np.isfinite(th)):
            raise ValueError(f'theta must be {self.n_params} finite numbers')
        self.theta = th.copy()
        return th

    def reset(self) -> None:
        """Forget all data: information back to the prior, serving parameters θ0."""
        self.theta = self.theta0.copy()
        self.sqrt_info = np.hstack([np.eye(self.n_params), np.zeros((self.n_params, 1))])
        self._pending, self._pending_rows = [], 0
        self.n_rows[...] = 0
        self.n_rejected[...] = 0

    # ------------------------------------------------------------------ persistence
    def describe(self) -> dict[str, Any]:
        """JSON-serialisable description (the state is in ``get_state_arrays``)."""
        return {
            'name': 'adaptive', 'mode': self.mode, 'n_joints': self.n_joints,
            'pinocchio_model': self.model.saveToString(),
            'theta0': self.theta0.tolist(), 'theta_std': self.theta_std.tolist(),
            'velocity_scale': self.velocity_scale, 'noise_std': self.noise_std.tolist(),
            'stiction_velocity': self.stiction_velocity, 'friction': None,
            'friction_kind': 'adaptive', 'serialisable': True,
        }

    @classmethod
    def from_description(cls, desc: dict[str, Any]) -> AdaptiveRigidBodyPrior:
        """Rebuild from ``describe()`` output (state at zero data)."""
        import pinocchio as pin

        model = pin.Model()
        model.loadFromString(desc['pinocchio_model'])
        return cls(model, desc['theta0'], desc['theta_std'], mode=desc['mode'],
                   velocity_scale=desc['velocity_scale'], noise_std=desc['noise_std'],
                   stiction_velocity=desc['stiction_velocity'])

    def get_state_arrays(self) -> dict[str, np.ndarray]:
        """Learned state (copies): serving θ, square-root information [R | z], row counters."""
        self._fold()
        return {'theta': self.theta.copy(), 'sqrt_info': self.sqrt_info.copy(),
                'rows': np.array([self.n_rows, self.n_rejected], np.int64)}

    def set_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        """Restore ``get_state_arrays`` output; ValueError (state unchanged) if malformed."""
        p, n = self.n_params, self.n_joints
        try:
            th = np.asarray(arrays['theta'], float)
            sq = np.asarray(arrays['sqrt_info'], float)
            rows = np.asarray(arrays['rows'], np.int64)
        except KeyError as exc:
            raise ValueError(f'missing adaptive-prior array {exc}') from None
        if th.shape != (p,) or sq.shape != (p, p + 1) or rows.shape != (2, n):
            raise ValueError(f'adaptive-prior arrays must be theta ({p},), sqrt_info '
                             f'({p}, {p + 1}), rows (2, {n})')
        if not (np.all(np.isfinite(th)) and np.all(np.isfinite(sq))):
            raise ValueError('adaptive-prior arrays must be finite')
        R = sq[:, :-1]
        if np.any(np.tril(R, -1) != 0) or np.any(np.abs(np.diag(R)) < 1 - 1e-12):
            raise ValueError('adaptive-prior sqrt_info must be upper triangular with '
                             '|R_ii| >= 1 (information ⪰ I)')
        self.theta, self.sqrt_info = th.copy(), sq.copy()
        self._pending, self._pending_rows = [], 0
        self.n_rows, self.n_rejected = rows[0].copy(), rows[1].copy()
