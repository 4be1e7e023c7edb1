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
``SogpLearner``: online inverse-dynamics learning for n joints with sparse online GPs.

One sparse online GP per joint (own BVs, kernel hyperparameters and noise) models the residual
τ − m(x) of a prior mean m (zero, gravity or full rigid-body model, see ``priors.py``) over the
GP input z = [scaling(x), tanh(qd/v)] (4n,), x = [q, qd, qdd] (3n,); the friction features
tanh(qd/v) (``friction_features`` = v) turn a Coulomb step at qd = 0 into a smooth function of
z (without them z = scaling(x), 3n).  All joints see the same input, so the input
is scaled and the prior evaluated once per sample and the n GPs are updated together by the
vectorised ``SparseOnlineGPBank``.

Hyperparameters (per joint: amplitude, length-scale(s), noise) are adapted online by
``HyperparameterAdapter`` (NLML minimised with resumable nonlinear CG).  ``tick()`` advances the
optimiser by ONE segment (at most one NLML evaluation) of ONE joint, round-robin over the joints
(``tick_mode="round_robin"``, the default, keeps the cost of a tick bounded by one segment), or of
every joint (``tick_mode="all"``).  New hyperparameters are used only when a run finishes and is
accepted, and the next run starts from the new point on a fresh data snapshot.

Swaps without information loss: every sample is also kept in a bounded replay buffer (the last
``replay_size`` samples).  An accepted run starts building a new model for its joint with the new
hyperparameters: first the joint's BVs older than the buffer (the summary of older data), then the
buffer from its oldest sample on, at most ``rebuild_updates_per_tick`` SOGP updates per ``tick()``;
samples that arrive meanwhile enter the buffer and are fed too.  Joints installed while a build
runs are queued and built together next (one vectorised update per sample).  The old model serves
predictions (and keeps learning) until the new one has caught up with the newest sample, then it is
swapped in.  Runs whose hyperparameters differ from the model's by at most ``swap_threshold`` (log
units) keep the model: a sparse model with a full basis is path dependent, so any rebuild re-rolls
its basis.  A joint that lost definiteness (``check_health`` / the per-update checks) is repaired
by the SOGP keeping its mean; only if that is impossible is it rebuilt from its BVs at once and
then on the replay buffer as above, with unchanged hyperparameters.  ``replay_size = 0`` gives the
earlier behaviour: an immediate rebuild from the BVs and the hyperparameter window.

The objective of a run is the exact GP NLML on a buffer = the joint's BVs with their stored
residual targets (a spread-out summary of everything seen, chosen by novelty) plus the last
``window`` samples (the current operating region and data not in the basis), so N ≤ max_basis +
window stays small enough for one NLML evaluation per tick.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .hyperopt import batch_fit, HyperparameterAdapter, initial_guess
from .inputs import joint_inputs
from .kernels import Kernel, make_kernel
from .priors import ZeroPrior
from .scaling import InputScaling
from .sogp import SparseOnlineGPBank
from .sogp_kernels import combine_prediction, gp_input_row, gp_input_rows, residual_and_replay
from .threads import limit_blas_threads

_F64 = np.dtype(np.float64)


class _Glue:
    """
    Work arrays of the compiled single-state ``observe``/``predict`` path, reused every call.

    x (3n,) = [q, qd, qdd] with X its (1, 3n) view; t (n,) the torques with T (1, n); Z (1, dg)
    the GP input with z = Z[0] and F = Z[:, 3n:] the friction features; r (n,) the residual;
    mean, var (1, n) with the rows mean1, var1.  Pure scratch: copies (deepcopy, pickle) get
    fresh arrays, so that the views stay views.
    """

    def __init__(self, n: int, dg: int) -> None:
        d = 3 * n
        self.n, self.dg = n, dg
        self.x = np.zeros(d)
        self.X = self.x[None, :]
        self.t = np.zeros(n)
        self.T = self.t[None, :]
        self.Z = np.zeros((1, dg))
        self.z = self.Z[0]
        self.F = self.Z[:, d:]
        self.r = np.zeros(n)
        self.none = np.zeros(0)
        self.mean = np.zeros((1, n))
        self.mean1 = self.mean[0]
        self.var = np.zeros((1, n))
        self.var1 = self.var[0]

    def __reduce__(self) -> tuple[type, tuple[int, int]]:
        """Copy as new scratch arrays of the same sizes."""
        return (_Glue, (self.n, self.dg))


class _Build:
    """
    New models for a set of joints, built together on the replay buffer.

    ``shadow`` has one output per joint of the learner (so that each buffered sample costs one
    vectorised update for all of them); only the outputs in ``joints`` are swapped in.  Each
    joint's prefix (its BVs older than the buffer) is fed to its output alone first.
    """

    def __init__(self, shadow: SparseOnlineGPBank, joints: list[int],
                 prefixes: list[tuple[int, np.ndarray, np.ndarray, int]], next_id: int) -> None:
        self.shadow = shadow
        self.joints = joints
        self.prefixes = prefixes  # (output, x (d,), y, id) in feeding order
        self.prefix_pos = 0
        self.next_id = next_id
        self.theta: np.ndarray | None = None  # adaptive prior's parameters for a refresh
        self.joint_index = np.array(joints, np.int64)  # joints as an index array


PriorFn = Callable[[np.ndarray], np.ndarray]
TICK_MODES = ('round_robin', 'all')


def _per_joint(value: Any, n: int, name: str) -> np.ndarray:
    a = np.array(value, dtype=float)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,) or not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise ValueError(f'{name} must be a number > 0 or an array ({n},) of numbers > 0')
    return a


class SogpLearner:
    """
    Sparse-online-GP inverse-dynamics learner for n joints (the ``Learner`` protocol).

    Parameters
    ----------
    n_joints:
        number of joints n; inputs are x = [q, qd, qdd] (3n,) rad, rad/s, rad/s².
    prior:
        callable ``prior(X (N, 3n)) -> (N, n)`` torques N·m (default: ``ZeroPrior(n)``).
    kernel:
        ``"ard"`` (one length-scale per input) or ``"se"`` (the paper's isotropic kernel).
    max_basis, tolerance, duplicate_tolerance:
        SOGP settings (see ``SparseOnlineGPBank``); defaults 35, 1e-3, 1e-6.
    noise:
        initial noise variance σ_n² per joint, (N·m)², scalar or (n,) (default 0.01).
    amplitude:
        initial kernel amplitude θ1 = prior variance of the residual per joint, (N·m)² (1.0).
    length_scale:
        initial length-scale ℓ in *scaled* input units (θ2 = 1/(2ℓ²)), scalar (1.0).
    scaling:
        ``InputScaling`` (3n,); default identity, replaced by ``InputScaling.from_data`` in
        ``fit_initial_hyperparameters`` if none was given and the model holds no data.
    adapt_hyperparameters:
        run the online optimiser in ``tick()`` (default True).
    window, window_stride:
        the hyperparameter buffer and a rebuild use the last ``window`` samples taken every
        ``window_stride``-th observation (defaults 50 and 10; a stride > 1 spreads the window
        over a longer stretch of trajectory, which identifies the hyperparameters better).
    tick_mode:
        ``"round_robin"`` (one joint's segment per tick, default) or ``"all"``.
    adapter_options:
        keyword options for ``HyperparameterAdapter`` (e.g. ``max_iter``, ``prior_std``); a
        ``min_noise_ratio`` given here wins over the argument of that name.
    friction_features:
        velocity scale v (rad/s) of the friction features: the GP input is the scaled x followed
        by tanh(qd/v) (n,), so that a Coulomb-friction step at qd = 0 (in the residual of an
        imperfect friction model) is a smooth function of the GP input; 0 disables them (GP
        input = scaled x, 3n).  Default 0.1 rad/s.
    min_noise_ratio:
        relative noise floor ρ of the hyperparameter optimiser, σ_n² ≥ ρ·θ1 per joint (default
        1e-2; 0 = none): the sparse model's noise must cover its approximation error, which the
        exact-GP NLML on the small snapshot does not see.
    replay_size:
        samples kept in the replay buffer on which a swap rebuilds the joint's model (default
        3000; 0 = rebuild at once from the BVs and the window, the earlier behaviour).
    rebuild_updates_per_tick:
        SOGP updates spent per ``tick()`` on pending rebuilds (all joints together; default 20).
    swap_threshold:
        an accepted run is installed only if some log-hyperparameter (log θ1, log θ2, log σ_n²)
        differs from the model's by more than this (default 0.1, i.e. ~10 %); smaller changes
        keep the model (a rebuild of a sparse model with a full basis is path dependent and
        re-rolls its basis; the optimiser continues from its new point and the difference is
        installed once it exceeds the threshold).
    compiled:
        SOGP updates and single-state predictions in numba kernels (True), the numpy reference
        (False) or numba when importable (None, default); see ``SparseOnlineGPBank``.  With
        False a prior that has a ``compiled`` switch (``RigidBodyPrior``,
        ``AdaptiveRigidBodyPrior``) is set to its reference path too.
    blas_threads:
        limit the process's BLAS/OpenMP thread pools to this many threads at construction
        (default 1; 0 or None = leave them; ``threads.limit_blas_threads``).
    stuck_velocity, stuck_horizon:
        v_s (rad/s) and h (s): joint j of a sample counts as stuck when |qd_j| + |qdd_j|·h ≤
        v_s (its velocity stays below v_s for ±h around the sample); that joint's label is not
        learned (the other joints' are), not used by the hyperparameter optimiser and not fed
        to rebuilds.  With stiction, a stuck joint's inverse dynamics is set-valued (any torque
        inside the breakaway band gives zero acceleration), so its label is no function of the
        GP input and only inflates the learned noise.  Defaults 0 (off: every label is
        learned; measured in docs/learner.md) and 0.04 s (half the default sample window).
    prior_refresh_samples:
        with an adaptive prior (``AdaptiveRigidBodyPrior``, attribute ``adaptive``), which
        learns its parameters from every observed sample: every this many samples (and only
        when no rebuild is pending) the prior's current estimate is taken as the new target and
        every joint's model is rebuilt on the replay buffer against it (residuals recomputed
        from the raw samples, the old BVs' targets corrected); the new prior and the rebuilt
        GPs are swapped in together, so that the GP always models the residual of the prior it
        is served with.  Early refreshes come sooner (after 50 samples, then doubling: 50, 100,
        200, ... samples since the start) while the identification moves most.  0 = never
        refresh.  Default 500 (5 s at 100 Hz).
    std_guard:
        exponent k of the predictive-std guard: the GP correction is multiplied by
        w = (1 − σ*²/θ1)^k clipped to [0, 1] (σ*² the latent predictive variance, θ1 the kernel
        amplitude), so an unsure GP falls back towards the prior beyond the posterior's own
        shrinkage; w = 1 where the basis pins the function, 0 far from it.  0 = off (default).
        Not applied with a ``ZeroPrior``: there is no knowledge to fall back to.

    """

    def __init__(
        self,
        n_joints: int,
        prior: PriorFn | None = None,
        kernel: str = 'ard',
        max_basis: int = 35,
        tolerance: float = 1e-3,
        noise: float | Sequence[float] = 0.01,
        amplitude: float | Sequence[float] = 1.0,
        length_scale: float = 1.0,
        scaling: InputScaling | None = None,
        adapt_hyperparameters: bool = True,
        window: int = 50,
        window_stride: int = 10,
        tick_mode: str = 'round_robin',
        duplicate_tolerance: float = 1e-6,
        adapter_options: dict[str, Any] | None = None,
        friction_features: float = 0.1,
        min_noise_ratio: float = 1e-2,
        replay_size: int = 3000,
        rebuild_updates_per_tick: int = 20,
        swap_threshold: float = 0.1,
        compiled: bool | None = None,
        blas_threads: int | None = 1,
        stuck_velocity: float = 0.0,
        stuck_horizon: float = 0.04,
        prior_refresh_samples: int = 500,
        std_guard: float = 0.0,
    ) -> None:
        limit_blas_threads(blas_threads)
        if isinstance(n_joints, bool) or int(n_joints) != n_joints or n_joints < 1:
            raise ValueError(f'n_joints must be an integer >= 1, got {n_joints!r}')
        n = int(n_joints)
        d = 3 * n
        if prior is None:
            prior = ZeroPrior(n)
        if not callable(prior):
            raise ValueError('prior must be a callable prior(X (N, 3n)) -> (N, n) N·m')
        if kernel not in ('ard', 'se'):
            raise ValueError(f"kernel must be 'ard' or 'se', got {kernel!r}")
        if tick_mode not in TICK_MODES:
            raise ValueError(f'tick_mode must be one of {TICK_MODES}, got {tick_mode!r}')
        if isinstance(window, bool) or int(window) != window or window < 0:
            raise ValueError(f'window must be an integer >= 0, got {window!r}')
        if isinstance(window_stride, bool) or int(window_stride) != window_stride or (
            window_stride < 1
        ):
            raise ValueError(f'window_stride must be an integer >= 1, got {window_stride!r}')
        if scaling is not None and (not isinstance(scaling, InputScaling) or scaling.d != d):
            raise ValueError(f'scaling must be an InputScaling over {d} inputs')
        noise_arr = _per_joint(noise, n, 'noise')
        amp_arr = _per_joint(amplitude, n, 'amplitude')
        ls = float(length_scale)
        if not (np.isfinite(ls) and ls > 0):
            raise ValueError(f'length_scale must be a number > 0, got {length_scale!r}')
        ff = float(friction_features) if np.isscalar(friction_features) else float('nan')
        if not (np.isfinite(ff) and ff >= 0):
            raise ValueError(
                f'friction_features must be a velocity scale >= 0 rad/s, got {friction_features!r}'
            )
        for name, value, low in (('replay_size', replay_size, 0),
                                 ('rebuild_updates_per_tick', rebuild_updates_per_tick, 1),
                                 ('prior_refresh_samples', prior_refresh_samples, 0)):
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
                raise ValueError(f'{name} must be an integer >= {low}, got {value!r}')
        st = float(swap_threshold) if np.isscalar(swap_threshold) else float('nan')
        if not (np.isfinite(st) and st >= 0):
            raise ValueError(f'swap_threshold must be a number >= 0, got {swap_threshold!r}')
        for name, value in (('stuck_velocity', stuck_velocity),
                            ('stuck_horizon', stuck_horizon)):
            v = float(value) if np.isscalar(value) else float('nan')
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f'{name} must be a number >= 0 (rad/s, s), got {value!r}')
        self.stuck_velocity = float(stuck_velocity)
        self.stuck_horizon = float(stuck_horizon)
        sg = float(std_guard) if np.isscalar(std_guard) else float('nan')
        if not (np.isfinite(sg) and sg >= 0):
            raise ValueError(f'std_guard must be a number >= 0, got {std_guard!r}')
        self.std_guard = sg if not isinstance(prior, ZeroPrior) else 0.0
        self._std_guard_setting = sg
        nr = float(min_noise_ratio) if np.isscalar(min_noise_ratio) else float('nan')
        if not (np.isfinite(nr) and nr >= 0):
            raise ValueError(f'min_noise_ratio must be a number >= 0, got {min_noise_ratio!r}')
        self.friction_features = ff
        dg = d + n if ff > 0 else d
        self.n_gp_inputs = dg
        kernels = [
            make_kernel(kernel, dg, amplitude=amp_arr[j], length_scale=ls) for j in range(n)
        ]
        self.n_joints = n
        self.n_inputs = d
        self.prior = prior
        self.kernel_type = kernel
        self.adapt_hyperparameters = bool(adapt_hyperparameters)
        self.window = int(window)
        self.window_stride = int(window_stride)
        self.tick_mode = tick_mode
        self.adapter_options = {'min_noise_ratio': nr, **dict(adapter_options or {})}
        self.scaling = scaling if scaling is not None else InputScaling.identity(d)
        self._scaling_given = scaling is not None
        self.gp = SparseOnlineGPBank(
            kernels, noise_arr, dg, max_basis, tolerance, duplicate_tolerance, compiled=compiled
        )
        self._adapters = [self._make_adapter(j, kernels[j], noise_arr[j]) for j in range(n)]
        self._win_z = np.zeros((self.window, dg))
        self._win_r = np.zeros((self.window, n))
        self._win_id = np.full(self.window, -1, np.int64)
        self._win_m = np.ones((self.window, n), bool)  # joint labels learned (not stuck)
        self._win_count = 0
        self._next_joint = 0
        self.n_ticks = 0
        self.n_swaps = np.zeros(n, np.int64)
        self.swap_threshold = st
        self.n_swaps_skipped = np.zeros(n, np.int64)
        self.replay_size = int(replay_size)
        self.rebuild_updates_per_tick = int(rebuild_updates_per_tick)
        self._rb_z = np.zeros((self.replay_size, dg))
        self._rb_r = np.zeros((self.replay_size, n))
        self._rb_m = np.ones((self.replay_size, n), bool)
        self.n_stuck_labels = np.zeros(n, np.int64)
        self._rb_first_id = 0  # id of the first sample stored since reset/load
        self._build: _Build | None = None
        self._queued: dict[int, tuple[Kernel, float]] = {}  # joint -> (kernel, noise)
        self.gp.on_failure = self._on_gp_failure
        # adaptive prior: raw samples in the replay buffer, refresh bookkeeping
        self.adaptive_prior = bool(getattr(prior, 'adaptive', False))
        self._evaluate_and_update = getattr(prior, 'evaluate_and_update', None) if (
            self.adaptive_prior) else None
        if hasattr(prior, 'compiled') and not self.gp.compiled:  # a full numpy reference:
            prior.compiled = False  # the rigid-body priors' Pinocchio path (and scipy fold)
        self.prior_refresh_samples = int(prior_refresh_samples)
        self._rb_x = np.zeros((self.replay_size if self.adaptive_prior else 0, d))
        self._rb_t = np.zeros((self._rb_x.shape[0], n))
        self._prior_fresh_id = 0  # replay residuals of older samples are against an old prior
        self._prior_refresh_id = 0  # sample id at the last prior swap
        self._refresh_theta: np.ndarray | None = None
        self.n_prior_refreshes = 0

    # ------------------------------------------------------------------ helpers
    @property
    def max_basis(self) -> int:
        """Maximum number of BVs per joint."""
        return self.gp.max_basis

    @property
    def kernels(self) -> list[Kernel]:
        """Return current kernel of each joint."""
        return list(self.gp.kernels)

    @property
    def noise(self) -> np.ndarray:
        """Return current noise variance σ_n² (n,) per joint, (N·m)²."""
        return self.gp.noise

    @property
    def n_observed(self) -> int:
        """Return number of samples learned."""
        return self.gp.n_observed

    def _make_adapter(self, j: int, kernel: Kernel, noise: float) -> HyperparameterAdapter:
        return HyperparameterAdapter(
            kernel, float(np.log(noise)), lambda j=j: self._buffer(j),
            **{'compiled': self.gp.compiled, **self.adapter_options}
        )

    def gp_inputs(self, X: np.ndarray, scaling: InputScaling | None = None) -> np.ndarray:
        """GP inputs (N, n_gp_inputs) of X (N, 3n): scaled x, then tanh(qd/v) if enabled."""
        sc = self.scaling if scaling is None else scaling
        if self.friction_features <= 0:
            return sc.transform(X)
        n, d = self.n_joints, self.n_inputs
        Z = np.empty((X.shape[0], d + n))  # = hstack(transform(X), tanh(qd/v)), in place
        sc.transform_into(X, Z[:, :d])
        F = Z[:, d:]
        np.multiply(X[:, n:2 * n], 1.0 / self.friction_features, out=F)
        np.tanh(F, out=F)
        return Z

    def _guard_weight(self, var: np.ndarray) -> np.ndarray:
        """Return the std-guard weights (N, n) in [0, 1] of latent variances var (N, n) (N·m)²."""
        w = 1.0 - var / self.gp.amplitudes  # amplitudes θ1 = exp(log θ1) of the kernels
        np.clip(w, 0.0, 1.0, out=w)
        return w if self.std_guard == 1.0 else w ** self.std_guard

    def _prior(self, X: np.ndarray) -> np.ndarray:
        m = np.asarray(self.prior(X), dtype=float)
        if m.shape != (X.shape[0], self.n_joints):
            raise ValueError(
                f'prior returned shape {m.shape}, expected ({X.shape[0]}, {self.n_joints})'
            )
        return m

    def _window_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Window in time order: Z (w, 3n), residuals R (w, n), ids (w,), learned mask (w, n)."""
        c = min(self._win_count, self.window)
        if c < self.window:
            return self._win_z[:c], self._win_r[:c], self._win_id[:c], self._win_m[:c]
        start = self._win_count % self.window
        order = np.r_[start:self.window, 0:start]
        return self._win_z[order], self._win_r[order], self._win_id[order], self._win_m[order]

    def _window_keep(self, j: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint j's window samples that are neither BVs nor stuck: Z, R[:, j], ids."""
        Z, R, ids, m = self._window_arrays()
        keep = ~np.isin(ids, self.gp.basis_ids(j)) & m[:, j]
        return Z[keep], R[keep, j], ids[keep]

    def _buffer(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        """Hyperparameter data of joint j: BVs + stored targets, then window samples not BVs."""
        bv, tg = self.gp.basis(j)
        Z, r, _ = self._window_keep(j)
        return np.vstack([bv, Z]), np.concatenate([tg, r])

    def learned_joints(self, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """
        Which joints' labels a sample teaches, (n,) bool, from qd (n,) rad/s and qdd (n,) rad/s².

        False for a stuck joint: |qd| + |qdd|·stuck_horizon ≤ stuck_velocity (see the class
        docstring); all True when ``stuck_velocity`` is 0.
        """
        if self.stuck_velocity <= 0:
            return np.ones(self.n_joints, bool)
        return np.abs(qd) + np.abs(qdd) * self.stuck_horizon > self.stuck_velocity

    # ------------------------------------------------------------------ protocol
    def observe(self, q: Any, qd: Any, qdd: Any, tau: Any) -> None:
        """
        Learn one sample: q (n,) rad, qd (n,) rad/s, qdd (n,) rad/s², tau (n,) N·m.

        Bad input raises ValueError naming the argument; the model is then unchanged.
        """
        if (type(q) is np.ndarray and type(qd) is np.ndarray and type(qdd) is np.ndarray
                and type(tau) is np.ndarray and self.gp.compiled and self._observe_fast(
                    q, qd, qdd, tau)):
            return
        X, single = joint_inputs(q, qd, qdd, self.n_joints)
        if not single:
            raise ValueError(f'q, qd, qdd must have shape ({self.n_joints},) for observe()')
        t = np.asarray(tau, dtype=float)
        if t.shape != (self.n_joints,):
            raise ValueError(f'tau must have shape ({self.n_joints},), got {t.shape}')
        if not np.all(np.isfinite(t)):
            raise ValueError('tau must be finite (no NaN/Inf)')
        n = self.n_joints
        if self._evaluate_and_update is not None:  # adaptive prior: one regressor for both
            r = t - self._evaluate_and_update(X, t[None, :])[0]
        else:
            r = t - self._prior(X)[0]
            if self.adaptive_prior:
                self.prior.update(X, t[None, :])
        learn = self.learned_joints(X[0, n:2 * n], X[0, 2 * n:])
        if self.adaptive_prior:
            if self.replay_size:
                i = self.gp.n_observed % self.replay_size
                self._rb_x[i], self._rb_t[i] = X[0], t
        self._observe_scaled(self.gp_inputs(X)[0], r, learn)

    def _glue_arrays(self) -> _Glue:
        """Return the compiled path's work arrays (made on first use, again if dg changed)."""
        g = getattr(self, '_glue', None)
        if g is None or g.dg != self.n_gp_inputs:
            g = self._glue = _Glue(self.n_joints, self.n_gp_inputs)
        return g

    def _observe_fast(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                      tau: np.ndarray) -> bool:
        """
        ``observe`` of float64 arrays (n,) through the compiled glue; False if not taken.

        One kernel call checks the arguments (lengths, NaN/Inf) and builds x, z and t in the
        work arrays (the same operations as the general path, bit for bit); False (nothing
        changed) sends anything else to the general path, which raises its errors.  Then the
        same kernels and numpy calls as the general path, without its re-validation.
        """
        if not (q.dtype is _F64 and qd.dtype is _F64 and qdd.dtype is _F64
                and tau.dtype is _F64 and q.ndim == 1 and qd.ndim == 1 and qdd.ndim == 1
                and tau.ndim == 1 and tau.shape[0] == q.shape[0]):
            return False
        g = self._glue_arrays()
        sc = self.scaling
        ff = self.friction_features
        if not gp_input_row(q, qd, qdd, tau, g.t, sc.offset, sc._inv,
                            1.0 / ff if ff > 0 else 0.0, g.x, g.z):
            return False
        n = self.n_joints
        eau = self._evaluate_and_update
        if eau is not None:  # adaptive prior: one regressor for both
            row = self._observe_row_of(eau)
            m = row(g.X, g.T) if row is not None else eau(g.X.copy(), g.T.copy())
        else:
            evaluate = getattr(self.prior, 'evaluate_unchecked', None)
            m = evaluate(g.X) if evaluate is not None else self._prior(g.X.copy())
            if self.adaptive_prior:
                self.prior.update(g.X.copy(), g.T.copy())
        if ff > 0:
            np.tanh(g.F, out=g.F)
        learn = None if self.stuck_velocity <= 0 else self.learned_joints(g.x[n:2 * n],
                                                                          g.x[2 * n:])
        if learn is not None and not learn.all():  # stuck joints: the general bookkeeping
            np.subtract(g.t, m[0], out=g.r)
            if self.adaptive_prior and self.replay_size:
                i = self.gp.n_observed % self.replay_size
                self._rb_x[i], self._rb_t[i] = g.x, g.t
            self._observe_scaled(g.z, g.r, learn)
            return True
        sample_id = self.gp.n_observed
        residual_and_replay(g.t, m, g.x, g.z, g.r, self._rb_x, self._rb_t, self._rb_z,
                            self._rb_r, self._rb_m,
                            sample_id % self.replay_size if self.replay_size else -1,
                            self.adaptive_prior)
        self.gp.observe_contiguous(g.z, g.r)
        if self.window and sample_id % self.window_stride == 0:
            self._window_store(g.z, g.r, sample_id, None)
        return True

    def _observe_row_of(self, eau: Any) -> Any:
        """Return the ``observe_row`` of the prior of ``evaluate_and_update`` eau, or None."""
        cached = getattr(self, '_row_cache', None)  # (eau, its observe_row), looked up once
        if cached is None or cached[0] is not eau:
            row = getattr(eau.__self__, 'observe_row', None) if hasattr(eau, '__self__') else None
            cached = self._row_cache = (eau, row)
        return cached[1]

    def _observe_scaled(self, z: np.ndarray, r: np.ndarray,
                        learn: np.ndarray | None = None) -> None:
        """Learn GP input z (dg,) and residual r (n,) (C-contiguous); learn None = all joints."""
        sample_id = self.gp.n_observed
        if learn is not None and learn.all():
            learn = None
        if self.replay_size:
            i = sample_id % self.replay_size
            self._rb_z[i] = z
            self._rb_r[i] = r
            self._rb_m[i] = True if learn is None else learn
        if learn is None:
            self.gp.observe_contiguous(z, r)
        else:  # stuck joints: update the others alone; the sample id is used up either way
            self.n_stuck_labels += ~learn
            for j in np.flatnonzero(learn):
                self.gp.update_output(int(j), z, float(r[j]), sample_id)
            self.gp.n_observed += 1
        if self.window and sample_id % self.window_stride == 0:
            self._window_store(z, r, sample_id, learn)

    def _window_store(self, z: np.ndarray, r: np.ndarray, sample_id: int,
                      learn: np.ndarray | None) -> None:
        """Put a sample into the hyperparameter window (learn None = every joint learned)."""
        i = self._win_count % self.window
        self._win_z[i] = z
        self._win_r[i] = r
        self._win_id[i] = sample_id
        self._win_m[i] = True if learn is None else learn
        self._win_count += 1

    def tick(self) -> None:
        """
        Advance the hyperparameter optimiser by one segment (≤ 1 NLML evaluation per joint).

        Round-robin mode: one joint per call.  First, pending rebuilds advance by at most
        ``rebuild_updates_per_tick`` updates.  When a joint's run finishes with accepted
        hyperparameters that differ by more than ``swap_threshold``, a rebuild of that joint on
        the replay buffer starts (swapped in when done); a joint with a pending rebuild pauses
        its optimiser.
        """
        self.n_ticks += 1
        if (self.adaptive_prior and self.prior_refresh_samples and self.replay_size
                and self._build is None and self._refresh_theta is None
                and self.gp.n_observed - self._prior_refresh_id >= self._refresh_interval()):
            self._start_prior_refresh()
        if self._build is not None or self._queued:
            self._advance_builds()
        if not self.adapt_hyperparameters:
            return
        if self.tick_mode == 'all':
            joints = range(self.n_joints)
        else:
            joints = [self._next_joint]
            self._next_joint = (self._next_joint + 1) % self.n_joints
        build = self._build
        for j in joints:
            # a joint with a pending rebuild (``builds_pending``) waits: its next run starts on
            # the rebuilt model's snapshot
            if j in self._queued or (build is not None and j in build.joints):
                continue
            new = self._adapters[j].step()
            if new is None:
                continue
            current = np.r_[self.gp.kernels[j].log_params, np.log(self.gp.noise[j])]
            if np.max(np.abs(new - current)) > self.swap_threshold:
                self._install(j, self._adapters[j].kernel, float(np.exp(new[-1])))
            else:  # the model's hyperparameters are as good: keep its posterior
                self.n_swaps_skipped[j] += 1

    def _install(self, j: int, kernel: Kernel, noise: float) -> None:
        if self.replay_size:
            self._queued[j] = (kernel, noise)
            return
        Z, r, ids = self._window_keep(j)
        self.gp.rebuild(j, kernel, noise, extra_X=Z, extra_y=r, extra_ids=ids)
        self.n_swaps[j] += 1

    # ------------------------------------------------------------------ adaptive prior
    def _refresh_interval(self) -> int:
        """Return the samples between prior refreshes: 50, doubling, up to the set number."""
        return min(self.prior_refresh_samples, max(50, self._prior_refresh_id))

    def _start_prior_refresh(self) -> None:
        """Queue every joint for a rebuild against the adaptive prior's current estimate."""
        self._refresh_theta = self.prior.estimate()
        for j in range(self.n_joints):
            if j not in self._queued:
                self._queued[j] = (self.gp.kernels[j], float(self.gp.noise[j]))

    def _replay_residuals(self, rows: slice | np.ndarray, ids: np.ndarray,
                          theta: np.ndarray | None) -> np.ndarray:
        """
        Residuals (k, n) N·m of replay rows (a slice or (k,) indices; ids (k,)) against a prior.

        The result may be a view of the buffer (do not write to it).

        ``theta`` None: the serving prior (rows older than the last prior swap are recomputed
        from the raw samples); else the adaptive prior with parameters ``theta`` (all rows).
        """
        if theta is not None:  # every row against the build's prior (same values as below)
            return self._rb_t[rows] - self.prior.torques(self._rb_x[rows], theta)
        R = self._rb_r[rows]
        if not self.adaptive_prior:
            return R
        stale = ids < self._prior_fresh_id
        if stale.any():
            rs = (np.arange(rows.start, rows.stop) if isinstance(rows, slice) else rows)[stale]
            R = R.copy()
            R[stale] = self._rb_t[rs] - self.prior.torques(self._rb_x[rs], theta)
        return R

    def _prior_delta(self, Z: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """Return the serving prior minus the one with ``theta`` at GP inputs Z (k, d), N·m."""
        X = self.scaling.inverse(Z[:, :self.n_inputs])
        return self.prior.torques(X) - self.prior.torques(X, theta)  # RNEA, = Y·(θs − θ)

    def _swap_prior(self, theta: np.ndarray) -> None:
        """Serve the adaptive prior with ``theta``; the window's residuals follow it."""
        used = self._win_id >= 0
        if used.any():
            self._win_r[used] += self._prior_delta(self._win_z[used], theta)
        self.prior.adopt(theta)
        self._prior_fresh_id = self.gp.n_observed
        self._prior_refresh_id = self.gp.n_observed
        self.n_prior_refreshes += 1

    # ------------------------------------------------------------------ rebuilds on the buffer
    def _oldest_replay_id(self) -> int:
        return max(self._rb_first_id, self.gp.n_observed - self.replay_size)

    def _replay_ids(self) -> np.ndarray:
        """Sample ids (k,) held in the replay buffer, oldest first."""
        return np.arange(self._oldest_replay_id(), self.gp.n_observed, dtype=np.int64)

    def _new_build(self) -> _Build:
        """Start building the queued joints: their old BVs first, then the buffer for all."""
        gp = self.gp
        kernels, noise = list(gp.kernels), gp.noise
        for j, (k, nz) in self._queued.items():
            kernels[j], noise[j] = k, nz
        shadow = SparseOnlineGPBank(kernels, noise, gp.n_inputs, gp.max_basis, gp.tolerance,
                                    gp.duplicate_tolerance, compiled=gp.compiled)
        oldest = self._oldest_replay_id()
        joints = sorted(self._queued)
        prefixes = []
        for j in joints:
            bv, tg = gp.basis(j)
            ids = gp.basis_ids(j)
            prefixes += [(j, bv[i], float(tg[i]), int(ids[i])) for i in np.flatnonzero(
                ids < oldest)]
        self._queued = {}
        build = _Build(shadow, joints, prefixes, oldest)
        build.theta, self._refresh_theta = self._refresh_theta, None
        return build

    def _on_gp_failure(self, j: int) -> None:
        """Joint j could not be repaired and was rebuilt from its BVs: rebuild it on the buffer."""
        if self.replay_size and j not in self.builds_pending:
            self._queued[j] = (self.gp.kernels[j], float(self.gp.noise[j]))

    def _advance_builds(self) -> None:
        """Spend ≤ rebuild_updates_per_tick SOGP updates on the build; swap in when done."""
        if self._build is None:
            self._build = self._new_build()
        b = self._build
        budget = self.rebuild_updates_per_tick
        while budget > 0 and b.prefix_pos < len(b.prefixes):  # one batched call per joint
            j = b.prefixes[b.prefix_pos][0]
            end = b.prefix_pos
            while end < len(b.prefixes) and end - b.prefix_pos < budget and (
                    b.prefixes[end][0] == j):
                end += 1
            chunk = b.prefixes[b.prefix_pos:end]
            Y = np.zeros((len(chunk), self.n_joints))
            Y[:, j] = [p[2] for p in chunk]
            if b.theta is not None:  # old BVs' targets: from the serving prior to the new one
                Y[:, j] += self._prior_delta(np.array([p[1] for p in chunk]), b.theta)[:, j]
            b.shadow.update_batch(np.array([p[1] for p in chunk]), Y,
                                  np.array([p[3] for p in chunk]), outputs=[j])
            budget -= end - b.prefix_pos
            b.prefix_pos = end
        # samples overwritten before they were fed are skipped (a buffer too small for the
        # arrival rate and budget); the newest replay_size samples are always there
        b.next_id = max(b.next_id, self._oldest_replay_id())
        newest = self.gp.n_observed
        count = min(budget, newest - b.next_id)
        if count > 0:  # only the joints being built: the shadow's other outputs are not used
            ids = np.arange(b.next_id, b.next_id + count, dtype=np.int64)
            first = b.next_id % self.replay_size
            # the rows of the ids: a slice (views of the buffer, no gathers) unless they wrap
            rows: slice | np.ndarray = (slice(first, first + count)
                                        if first + count <= self.replay_size
                                        else ids % self.replay_size)
            R = self._replay_residuals(rows, ids, b.theta)
            if self._rb_m[rows][:, b.joint_index].all():  # all labels of those joints
                b.shadow.update_batch(self._rb_z[rows], R, ids, outputs=b.joint_index)
            else:  # some joints were stuck: per sample, only the labels that are learned
                for k, (i, sample_id) in enumerate(zip(ids % self.replay_size, ids,
                                                       strict=True)):
                    for j in b.joints:
                        if self._rb_m[i, j]:
                            b.shadow.update_output(j, self._rb_z[i], float(R[k, j]),
                                                   int(sample_id))
            b.next_id += count
        if b.prefix_pos == len(b.prefixes) and b.next_id >= newest:
            for j in b.joints:
                self.gp.install_output(j, b.shadow, j)
                self.n_swaps[j] += 1
            if b.theta is not None:
                self._swap_prior(b.theta)
            self._build = None

    def rebuild(self, joint: int | None = None) -> None:
        """
        Schedule a rebuild of one joint's model (all if None) on the replay buffer.

        With the joint's current hyperparameters; the current model serves until the rebuilt one
        has caught up (see the module docstring).  Without a replay buffer the rebuild is
        immediate, from the BVs and the window.
        """
        joints = range(self.n_joints) if joint is None else [joint]
        for j in joints:
            if isinstance(j, bool) or int(j) != j or not 0 <= j < self.n_joints:
                raise ValueError(f'joint must be an integer in [0, {self.n_joints}), got {j!r}')
        for j in joints:
            self._install(int(j), self.gp.kernels[j], float(self.gp.noise[j]))

    @property
    def builds_pending(self) -> list[int]:
        """Joints whose rebuilt model is not swapped in yet (being built or queued)."""
        building = self._build.joints if self._build is not None else []
        return sorted(set(building) | set(self._queued))

    def predict(self, q: Any, qd: Any, qdd: Any) -> tuple[np.ndarray, np.ndarray]:
        """
        Torque mean and std for one state ((n,) each) or a batch ((N, n) each), N·m.

        The std is that of the learned torque function (model uncertainty, noise excluded).
        """
        if (type(q) is np.ndarray and type(qd) is np.ndarray and type(qdd) is np.ndarray
                and self.gp.compiled):
            out = self._predict_fast(q, qd, qdd, True)
            if out is not None:
                return out
        X, single = joint_inputs(q, qd, qdd, self.n_joints)
        m0 = self._prior(X)
        mean, var = self.gp.predict_unchecked(self.gp_inputs(X), True)
        if self.std_guard > 0:
            mean = mean * self._guard_weight(var)
        tau = m0 + mean
        std = np.sqrt(var)
        return (tau[0], std[0]) if single else (tau, std)

    def predict_mean(self, q: Any, qd: Any, qdd: Any) -> np.ndarray:
        """Torque mean only, (n,) for one state or (N, n) for a batch, N·m (cheaper)."""
        if (type(q) is np.ndarray and type(qd) is np.ndarray and type(qdd) is np.ndarray
                and self.gp.compiled):
            out = self._predict_fast(q, qd, qdd, False)
            if out is not None:
                return out[0]
        X, single = joint_inputs(q, qd, qdd, self.n_joints)
        m0 = self._prior(X)
        Z = self.gp_inputs(X)
        if self.std_guard > 0:
            mean, var = self.gp.predict_unchecked(Z, True)
            tau = m0 + mean * self._guard_weight(var)
            return tau[0] if single else tau
        if single:
            return m0[0] + self.gp.predict_mean_unchecked(Z[0])
        mean, _ = self.gp.predict_unchecked(Z, False)
        return m0 + mean

    def _predict_fast(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                      with_std: bool) -> tuple[np.ndarray, np.ndarray | None] | None:
        """
        ``predict`` (``predict_mean`` if not with_std: std None) through the compiled glue.

        For float64 arrays (n,) or (N, n), a prior with ``evaluate_unchecked`` and a std guard
        of exponent 0 or 1; None (nothing done) sends anything else to the general path.  One
        kernel call checks the arguments and builds the inputs, then the same prior, tanh and
        GP kernels as the general path, and one kernel for the guard, τ and the std (the same
        operations, bit for bit).
        """
        guard = self.std_guard
        evaluate = getattr(self.prior, 'evaluate_unchecked', None)
        if (evaluate is None or not (guard == 0.0 or guard == 1.0) or q.dtype is not _F64
                or qd.dtype is not _F64 or qdd.dtype is not _F64 or q.ndim != qd.ndim
                or q.ndim != qdd.ndim):
            return None
        sc = self.scaling
        ff = self.friction_features
        inv_v = 1.0 / ff if ff > 0 else 0.0
        n = self.n_joints
        gp = self.gp
        if q.ndim == 1:
            g = self._glue_arrays()
            if not gp_input_row(q, qd, qdd, g.none, g.none, sc.offset, sc._inv, inv_v, g.x,
                                g.z):
                return None
            m0 = evaluate(g.X)
            if ff > 0:
                np.tanh(g.F, out=g.F)
            if not with_std and guard == 0.0:  # the mean alone, as predict_mean_unchecked
                gp.predict_one_into(g.z, False, g.mean1, g.var1)
                return m0[0] + g.mean1, None
            gp.predict_one_into(g.z, True, g.mean1, g.var1)
            tau = np.empty((1, n))
            std = np.empty((1, n))
            combine_prediction(m0, g.mean, g.var, gp._amp, guard > 0, tau, std)
            return tau[0], std[0]
        if q.ndim != 2:
            return None
        N = q.shape[0]
        X = np.empty((N, self.n_inputs))
        Z = np.empty((N, self.n_gp_inputs))
        if not gp_input_rows(q, qd, qdd, sc.offset, sc._inv, inv_v, X, Z):
            return None
        m0 = evaluate(X)
        if ff > 0:
            F = Z[:, self.n_inputs:]
            np.tanh(F, out=F)
        if not with_std and guard == 0.0:
            mean, _ = gp.predict_unchecked(Z, False)
            return m0 + mean, None
        mean, var = gp.predict_unchecked(Z, True)
        tau = np.empty((N, n))
        std = np.empty((N, n))
        combine_prediction(m0, mean, var, gp._amp, guard > 0, tau, std)
        return tau, std

    def diagnostics(self) -> dict[str, float | int | str]:
        """Flat dict: basis sizes, hyperparameters, optimiser phases, counters."""
        out: dict[str, float | int | str] = {
            'learner': 'sogp',
            'samples': int(self.gp.n_observed),
            'ticks': int(self.n_ticks),
            'rebuilds': int(self.gp.n_rebuilds),
            'max_basis': int(self.max_basis),
            'kernel': self.kernel_type,
            'replay_samples': int(min(self.gp.n_observed - self._rb_first_id, self.replay_size)),
            'rebuilds_pending': len(self.builds_pending),
            'repairs': int(self.gp.n_repairs),
        }
        if self.adaptive_prior:
            out['prior_refreshes'] = int(self.n_prior_refreshes)
            out['prior_rows'] = int(np.sum(self.prior.n_rows))
            out['prior_rows_rejected'] = int(np.sum(self.prior.n_rejected))
        sizes = self.gp.basis_size
        for j in range(self.n_joints):
            p = f'joint{j + 1}_'
            k = self.gp.kernels[j]
            lp = k.log_params
            out[p + 'basis_size'] = int(sizes[j])
            out[p + 'amplitude'] = float(np.exp(lp[0]))
            out[p + 'length_scale_mean'] = float(np.mean(1.0 / np.sqrt(2.0 * np.exp(lp[1:]))))
            out[p + 'noise'] = float(self.gp.noise[j])
            out[p + 'swaps'] = int(self.n_swaps[j])
            out[p + 'swaps_skipped'] = int(self.n_swaps_skipped[j])
            out[p + 'stuck_labels'] = int(self.n_stuck_labels[j])
            a = self._adapters[j]
            out[p + 'phase'] = a.phase
            out[p + 'runs'] = int(a.n_runs)
            out[p + 'accepted'] = int(a.n_accepted)
        return out

    def fit_initial_hyperparameters(
        self,
        Q: Any,
        QD: Any,
        QDD: Any,
        TAU: Any,
        max_points: int = 400,
        seed: int = 0,
    ) -> None:
        """
        Batch-fit each joint's hyperparameters on a recording ("motor babbling").

        Q, QD, QDD, TAU are (N, n) rad, rad/s, rad/s², N·m.  If no scaling was given and the
        model holds no data, the input scaling is first set from this batch.  At most max_points
        rows (random subset) enter the O(N³) fit.  The model's posterior is rebuilt with the new
        hyperparameters; the samples themselves are not learned (call ``observe`` for that).
        """
        X, single = joint_inputs(Q, QD, QDD, self.n_joints)
        T = np.asarray(TAU, dtype=float)
        if single or X.shape[0] < 2:
            raise ValueError(f'Q, QD, QDD must have shape (N, {self.n_joints}) with N >= 2')
        if T.shape != (X.shape[0], self.n_joints) or not np.all(np.isfinite(T)):
            raise ValueError(
                f'TAU must be a finite array of shape ({X.shape[0]}, {self.n_joints})'
            )
        if isinstance(max_points, bool) or int(max_points) != max_points or max_points < 2:
            raise ValueError(f'max_points must be an integer >= 2, got {max_points!r}')
        R = T - self._prior(X)
        if X.shape[0] > max_points:
            idx = np.sort(np.random.default_rng(seed).choice(X.shape[0], max_points, False))
            X, R = X[idx], R[idx]
        scaling = self.scaling
        if not self._scaling_given and self.gp.n_observed == 0:
            scaling = InputScaling.from_data(X)
        Z = self.gp_inputs(X, scaling)
        fits = []
        for j in range(self.n_joints):
            k0, ln0 = initial_guess(Z, R[:, j], self.kernel_type)
            fits.append(batch_fit(Z, R[:, j], k0, ln0))
        self.scaling = scaling
        self._build, self._queued = None, {}
        for j, fit in enumerate(fits):
            self._adapters[j].set_log_params(fit.log_params)
            self.gp.rebuild(j, fit.kernel, float(np.exp(fit.log_noise)))

    def reset(self) -> None:
        """Forget all data (BVs, window, optimiser runs); keep hyperparameters and scaling."""
        self.gp.reset()
        self._build, self._queued = None, {}
        self._rb_first_id = 0
        self._win_count = 0
        self._win_id[...] = -1
        self._win_m[...] = True
        self._rb_m[...] = True
        if self.adaptive_prior:
            self.prior.reset()
        self._prior_fresh_id = self._prior_refresh_id = 0
        self._refresh_theta = None
        for j in range(self.n_joints):
            k = self.gp.kernels[j]
            self._adapters[j].set_log_params(np.r_[k.log_params, np.log(self.gp.noise[j])])

    # ------------------------------------------------------------------ persistence
    def get_config(self) -> dict[str, Any]:
        """Return constructor settings as a JSON-serialisable dict (used by ``model_io``)."""
        return {
            'n_joints': self.n_joints,
            'kernel': self.kernel_type,
            'max_basis': self.gp.max_basis,
            'tolerance': self.gp.tolerance,
            'duplicate_tolerance': self.gp.duplicate_tolerance,
            'adapt_hyperparameters': self.adapt_hyperparameters,
            'window': self.window,
            'window_stride': self.window_stride,
            'tick_mode': self.tick_mode,
            'adapter_options': self.adapter_options,
            'friction_features': self.friction_features,
            'replay_size': self.replay_size,
            'rebuild_updates_per_tick': self.rebuild_updates_per_tick,
            'swap_threshold': self.swap_threshold,
            'stuck_velocity': self.stuck_velocity,
            'stuck_horizon': self.stuck_horizon,
            'prior_refresh_samples': self.prior_refresh_samples,
            'std_guard': self._std_guard_setting,
        }

    def get_state_arrays(self) -> dict[str, np.ndarray]:
        """Learned state as named numpy arrays (copies) for saving."""
        out = {f'gp_{k}': v for k, v in self.gp.state_arrays().items()}
        out['kernel_log_params'] = np.array([k.log_params for k in self.gp.kernels])
        out.update(self.scaling.to_arrays())
        out['window_z'] = self._win_z.copy()
        out['window_r'] = self._win_r.copy()
        out['window_id'] = self._win_id.copy()
        out['window_learned'] = self._win_m.copy()
        out['learner_counters'] = np.array(
            [self._win_count, self._next_joint, self.n_ticks, int(self._scaling_given)],
            np.int64,
        )
        out['n_swaps'] = self.n_swaps.copy()
        out['friction_features'] = np.array([self.friction_features])
        ids = self._replay_ids()
        out['replay_z'] = self._rb_z[ids % max(self.replay_size, 1)]
        out['replay_r'] = self._rb_r[ids % max(self.replay_size, 1)]
        if self.adaptive_prior:  # residuals against the serving prior; its state
            if ids.size:
                out['replay_r'] = self._replay_residuals(ids % self.replay_size, ids, None)
            out.update({f'prior_{k}': v for k, v in self.prior.get_state_arrays().items()})
            out['prior_refresh'] = np.array([self._prior_refresh_id, self.n_prior_refreshes],
                                            np.int64)
        out['replay_learned'] = self._rb_m[ids % max(self.replay_size, 1)]
        out['replay_first_id'] = np.array([ids[0] if ids.size else self.gp.n_observed], np.int64)
        return out

    def set_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        """Restore state written by ``get_state_arrays``; ValueError if anything is malformed."""
        try:
            lps = np.asarray(arrays['kernel_log_params'], dtype=float)
            scaling = InputScaling.from_arrays(arrays)
            win = [np.asarray(arrays[k]) for k in ('window_z', 'window_r', 'window_id')]
            counters = np.asarray(arrays['learner_counters'], dtype=np.int64)
            swaps = np.asarray(arrays['n_swaps'], dtype=np.int64)
            # files written before the friction features existed have none (GP input = x)
            ff = np.asarray(arrays.get('friction_features', [0.0]), dtype=float).reshape(-1)
        except KeyError as exc:
            raise ValueError(f'missing learner array {exc}') from None
        if ff.shape != (1,) or not np.isfinite(ff[0]) or ff[0] < 0:
            raise ValueError('saved friction_features must be one number >= 0')
        if scaling.d != self.n_inputs:
            raise ValueError('saved scaling has the wrong dimension')
        if win[0].shape[0] != self.window or win[0].ndim != 2 or (
            win[1].shape != self._win_r.shape or win[2].shape != self._win_id.shape
        ):
            raise ValueError('saved window arrays have the wrong shape')
        win_m = np.asarray(arrays.get('window_learned', np.ones(win[1].shape, bool)), bool)
        if win_m.shape != win[1].shape:
            raise ValueError('saved window_learned must have the shape of window_r')
        if counters.shape != (4,) or swaps.shape != (self.n_joints,):
            raise ValueError('saved learner counters have the wrong shape')
        dg = self.n_inputs + (self.n_joints if ff[0] > 0 else 0)
        n_lp = 2 if self.kernel_type == 'se' else dg + 1
        if lps.shape != (self.n_joints, n_lp) or win[0].shape[1] != dg:
            raise ValueError('saved kernel or window arrays do not match the saved GP inputs')
        n_seen = int(np.asarray(arrays.get('gp_counters', [0])).reshape(-1)[0])
        if 'replay_z' in arrays:
            rb_z = np.asarray(arrays['replay_z'], dtype=float)
            rb_r = np.asarray(arrays['replay_r'], dtype=float)
            # files written before the stuck-joint mask: every label was learned
            rb_m = np.asarray(arrays.get('replay_learned', np.ones(rb_r.shape, bool)), bool)
            rb_first = int(np.asarray(arrays['replay_first_id']).reshape(-1)[0])
            k = rb_z.shape[0]
            if (rb_z.shape != (k, dg) or rb_r.shape != (k, self.n_joints)
                    or rb_m.shape != rb_r.shape
                    or rb_first + k != n_seen
                    or not (np.all(np.isfinite(rb_z)) and np.all(np.isfinite(rb_r)))):
                raise ValueError(
                    f'saved replay buffer must hold the last k samples, (k, {dg}) and '
                    f'(k, {self.n_joints}), finite')
            keep = min(k, self.replay_size)  # a smaller buffer keeps the newest samples
            rb_z, rb_r, rb_first = rb_z[k - keep:], rb_r[k - keep:], n_seen - keep
            rb_m = rb_m[k - keep:]
        else:  # files written before the replay buffer existed: start with an empty buffer
            rb_z, rb_r = np.zeros((0, dg)), np.zeros((0, self.n_joints))
            rb_m = np.ones(rb_r.shape, bool)
            rb_first = n_seen
        kernels = [
            make_kernel(self.kernel_type, dg).with_log_params(lps[j])
            for j in range(self.n_joints)
        ]
        gp = SparseOnlineGPBank(
            kernels, self.gp.noise, dg, self.gp.max_basis, self.gp.tolerance,
            self.gp.duplicate_tolerance, compiled=self.gp.compiled,
        )
        gp_arrays = {k[3:]: v for k, v in arrays.items() if k.startswith('gp_')}
        gp.load_state_arrays(gp_arrays)
        refresh = np.zeros(2, np.int64)
        if self.adaptive_prior and 'prior_theta' in arrays:  # validates before changing it
            refresh = np.asarray(arrays.get('prior_refresh', refresh), np.int64).reshape(-1)
            if refresh.shape != (2,):
                raise ValueError('saved prior_refresh must be 2 integers')
            self.prior.set_state_arrays(
                {k[6:]: v for k, v in arrays.items() if k.startswith('prior_')})
        self.gp = gp
        self.friction_features = float(ff[0])
        self.n_gp_inputs = dg
        for j, k in enumerate(kernels):
            self.gp.set_kernel(j, k)
            self._adapters[j] = self._make_adapter(j, k, float(self.gp.noise[j]))
        self.scaling = scaling
        self._win_z, self._win_r = win[0].astype(float), win[1].astype(float)
        self._win_id = win[2].astype(np.int64)
        self._win_m = win_m.copy()
        self._win_count, self._next_joint, self.n_ticks = (int(v) for v in counters[:3])
        self._scaling_given = bool(counters[3])
        self.n_swaps = swaps.copy()
        self.gp.on_failure = self._on_gp_failure
        self._build, self._queued = None, {}
        self._rb_z = np.zeros((self.replay_size, dg))
        self._rb_r = np.zeros((self.replay_size, self.n_joints))
        self._rb_m = np.ones((self.replay_size, self.n_joints), bool)
        if rb_z.shape[0]:
            pos = np.arange(rb_first, n_seen) % self.replay_size
            self._rb_z[pos], self._rb_r[pos], self._rb_m[pos] = rb_z, rb_r, rb_m
        self._rb_first_id = rb_first
        if self.adaptive_prior:  # raw samples back from the inputs and the serving prior
            self._rb_x = np.zeros((self.replay_size, self.n_inputs))
            self._rb_t = np.zeros((self.replay_size, self.n_joints))
            if rb_z.shape[0]:
                Xr = self.scaling.inverse(rb_z[:, :self.n_inputs])
                self._rb_x[pos], self._rb_t[pos] = Xr, rb_r + self.prior.torques(Xr)
            self._prior_fresh_id = rb_first
            self._prior_refresh_id, self.n_prior_refreshes = int(refresh[0]), int(refresh[1])
            self._refresh_theta = None
