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
Link-side joint friction: viscous plus (optionally tanh-smoothed) asymmetric Coulomb.

τ_f(q̇) = b·q̇ + c(q̇), with b = G²B and, for the exact model (velocity_scale = 0),
c = |G|Tc⁺ for q̇ > 0, |G|Tc⁻ for q̇ < 0, 0 at q̇ = 0. With velocity_scale v_s > 0 the sign is
replaced by s = tanh(q̇/v_s): c = ½(c⁺ − c⁻)·s + ½(c⁺ + c⁻)·|s|, which tends to c⁺ / c⁻ for
q̇ ≫ v_s / q̇ ≪ −v_s. Friction opposes motion: the plant sees τ − τ_f.

Stability bound for an explicit (semi-implicit Euler) integrator with step h: near q̇ = 0 the
smoothed Coulomb term is a damper of slope max(c⁺, −c⁻)/v_s, so the velocity update is stable
when h·λ_max(M⁻¹D) < 2 (and free of sign-flipping chatter when < 1), D = diag(b + c_max/v_s).
Because M(q) ⪰ diag(armature), λ_max(M⁻¹D) ≤ max_i D_i / armature_i — a configuration-free bound
given by `max_damping_rate`. See docs/sim.md for the numbers of the Puma 560.

Example::

    f = FrictionModel.from_parameters(default_puma560(), velocity_scale=0.05)
    tau_f = f(np.ones(6))          # (6,) N·m; also accepts (N, 6)
"""

from __future__ import annotations

import math

import numpy as np
from sim_node.puma560 import RobotParameters

__all__ = ['FrictionModel', 'StickSlipFriction']


def _vector(name: str, value: object, n: int | None, *, sign: int = 0) -> np.ndarray:
    """Return a finite (n,) float array; ``sign`` +1 requires >= 0, −1 requires <= 0."""
    arr = np.array(value, dtype=float)
    if arr.ndim != 1 or (n is not None and arr.shape[0] != n):
        want = f'({n},)' if n is not None else '(n,)'
        raise ValueError(f'{name} must have shape {want}, got {arr.shape}')
    if not np.all(np.isfinite(arr)):
        raise ValueError(f'{name} must be finite, got {arr.tolist()}')
    if sign > 0 and np.any(arr < 0):
        raise ValueError(f'{name} must be >= 0 (N·m or N·m·s/rad), got {arr.tolist()}')
    if sign < 0 and np.any(arr > 0):
        raise ValueError(f'{name} must be <= 0 N·m, got {arr.tolist()}')
    arr.setflags(write=False)
    return arr


def _coefficients(viscous: object, coulomb_pos: object,
                  coulomb_neg: object) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """
    Validate the coefficients both friction laws share; return (n, b, Tc⁺, Tc⁻).

    b (n,) N·m·s/rad >= 0 fixes n; Tc⁺ (n,) N·m >= 0, Tc⁻ (n,) N·m <= 0 (ValueError naming the
    field otherwise).
    """
    b = _vector('viscous', viscous, None, sign=1)
    n = b.shape[0]
    cp = _vector('coulomb_pos', coulomb_pos, n, sign=1)
    cn = _vector('coulomb_neg', coulomb_neg, n, sign=-1)
    return n, b, cp, cn


def _speed(name: str, value: object, *, positive: bool) -> float:
    """Return the velocity ``value`` (rad/s) as a finite float > 0 (``positive``) or >= 0."""
    rel = '>' if positive else '>='
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a number {rel} 0 rad/s, got {value!r}') from None
    if not math.isfinite(x) or (x <= 0.0 if positive else x < 0.0):
        raise ValueError(f'{name} must be finite and {rel} 0 rad/s, got {x}')
    return x


def _velocities(qd: object, n: int) -> np.ndarray:
    """Return ``qd`` as a finite float array (n,) or (N, n) rad/s, or raise ValueError."""
    v = np.asarray(qd, dtype=float)
    if v.ndim not in (1, 2) or v.shape[-1] != n:
        raise ValueError(f'qd must have shape ({n},) or (N, {n}), got {v.shape}')
    # (n,): one float sum (finite => every entry finite; no overflow warning), else the exact
    # check
    if not (v.ndim == 1 and math.isfinite(sum(v.tolist()))) and not np.all(np.isfinite(v)):
        raise ValueError('qd must be finite')
    return v


class FrictionModel:
    """
    Viscous + asymmetric Coulomb joint friction on the link side, τ_f(q̇) in N·m.

    Parameters
    ----------
    viscous
        link-side viscous coefficients b = G²B, (n,) N·m·s/rad, >= 0.
    coulomb_pos
        link-side Coulomb level for q̇ > 0, |G|Tc⁺, (n,) N·m, >= 0.
    coulomb_neg
        link-side Coulomb level for q̇ < 0, |G|Tc⁻, (n,) N·m, <= 0.
    velocity_scale
        tanh smoothing scale v_s (rad/s), >= 0; 0 gives the exact sign law.

    """

    def __init__(
        self,
        viscous: np.ndarray,
        coulomb_pos: np.ndarray,
        coulomb_neg: np.ndarray,
        velocity_scale: float = 0.05,
    ) -> None:
        """Validate and store the coefficients (see class docstring for units)."""
        n, b, cp, cn = _coefficients(viscous, coulomb_pos, coulomb_neg)
        vs = _speed('velocity_scale', velocity_scale, positive=False)
        self.n = n
        self.viscous = b
        self.coulomb_pos = cp
        self.coulomb_neg = cn
        self.velocity_scale = vs
        self._half_diff = 0.5 * (cp - cn)
        self._half_sum = 0.5 * (cp + cn)
        self._inv_vs = 1.0 / vs if vs > 0.0 else 0.0
        self._s = np.empty(n)

    @classmethod
    def from_parameters(
        cls, params: RobotParameters, velocity_scale: float = 0.05
    ) -> FrictionModel:
        """Build the link-side model from motor-side table values (G²B, |G|Tc⁺, |G|Tc⁻)."""
        if not isinstance(params, RobotParameters):
            raise ValueError(f'params must be RobotParameters, got {type(params).__name__}')
        return cls(params.link_viscous, params.link_coulomb_pos, params.link_coulomb_neg,
                   velocity_scale)

    @classmethod
    def zero(cls, n: int) -> FrictionModel:
        """Return a friction-free model for n joints."""
        z = np.zeros(n)
        return cls(z, z, z, 0.0)

    def torque(self, qd: np.ndarray) -> np.ndarray:
        """Friction torque τ_f for joint velocities ``qd`` (n,) or (N, n) rad/s, same shape N·m."""
        v = _velocities(qd, self.n)
        if self._inv_vs > 0.0:
            s = np.tanh(v * self._inv_vs)
        else:
            s = np.sign(v)
        return self.viscous * v + self._half_diff * s + self._half_sum * np.abs(s)

    __call__ = torque

    def torque_into(self, qd: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Fast unchecked (n,) path for the simulator: write τ_f(qd) into ``out`` and return it."""
        s = self._s
        if self._inv_vs > 0.0:
            np.multiply(qd, self._inv_vs, out=s)
            np.tanh(s, out=s)
        else:
            np.sign(qd, out=s)
        np.multiply(self._half_diff, s, out=out)
        np.abs(s, out=s)
        s *= self._half_sum
        out += s
        np.multiply(self.viscous, qd, out=s)
        out += s
        return out

    def max_damping_rate(self, armature: np.ndarray) -> float:
        """
        Upper bound on λ_max(M⁻¹D) (1/s) given the armature (n,) kg·m² (M ⪰ diag(armature)).

        D_i = b_i + max(c⁺_i, −c⁻_i)/v_s is the linearised friction slope. Semi-implicit Euler
        with step h is stable for h·rate < 2. Returns inf for the exact (v_s = 0) law when any
        Coulomb level is non-zero, and for zero armature on a damped joint.
        """
        arm = _vector('armature', armature, self.n, sign=1)
        cmax = np.maximum(self.coulomb_pos, -self.coulomb_neg)
        if self.velocity_scale > 0.0:
            slope = self.viscous + cmax / self.velocity_scale
        else:
            slope = np.where(cmax > 0.0, np.inf, self.viscous)
        with np.errstate(divide='ignore', invalid='ignore'):
            rate = np.where(slope > 0.0, slope / arm, 0.0)
        return float(np.max(rate)) if rate.size else 0.0


class StickSlipFriction:
    """
    Stick–slip joint friction on the link side: Coulomb + stiction + Stribeck drop + viscous.

    While slipping (q̇ ≠ 0) the friction torque is

        τ_f(q̇) = Tc(q̇) + (Ts(q̇) − Tc(q̇))·exp(−(q̇/v_s)²) + b·q̇,

    with Tc = Tc⁺ (q̇ > 0) or Tc⁻ (q̇ < 0) and Ts = stiction_ratio·Tc: the friction falls from the
    breakaway level Ts at rest to the Coulomb level Tc within a few v_s (the Stribeck effect).
    A joint at q̇ = 0 sticks while the net non-friction torque on it stays within
    [Ts⁻, Ts⁺]; `PumaSimulator` implements the stick/slip switching per substep (a Karnopp-style
    event rule, see simulator.py). No smoothing: the sign law is exact.

    Parameters
    ----------
    viscous
        link-side viscous coefficients b, (n,) N·m·s/rad, >= 0.
    coulomb_pos, coulomb_neg
        link-side Coulomb levels Tc⁺ >= 0 and Tc⁻ <= 0, (n,) N·m.
    stiction_ratio
        Ts/Tc, scalar or (n,), >= 1.
    stribeck_velocity
        v_s, rad/s, > 0.

    """

    def __init__(
        self,
        viscous: np.ndarray,
        coulomb_pos: np.ndarray,
        coulomb_neg: np.ndarray,
        stiction_ratio: float | np.ndarray = 1.3,
        stribeck_velocity: float = 0.02,
    ) -> None:
        """Validate and store the coefficients (see class docstring for units)."""
        n, b, cp, cn = _coefficients(viscous, coulomb_pos, coulomb_neg)
        ratio = np.array(stiction_ratio, dtype=float)
        if ratio.ndim == 0:
            ratio = np.full(n, float(ratio))
        if ratio.shape != (n,) or not np.all(np.isfinite(ratio)) or np.any(ratio < 1.0):
            raise ValueError(f'stiction_ratio must be >= 1 (Ts/Tc), scalar or ({n},), '
                             f'got {ratio.tolist()}')
        vs = _speed('stribeck_velocity', stribeck_velocity, positive=True)
        self.n = n
        self.viscous = b
        self.coulomb_pos = cp
        self.coulomb_neg = cn
        self.stiction_ratio = ratio
        self.stribeck_velocity = vs
        #: breakaway (static) levels Ts⁺ >= 0 and Ts⁻ <= 0, (n,) N·m
        self.static_pos = ratio * cp
        self.static_neg = ratio * cn
        self._half_diff = 0.5 * (cp - cn)
        self._half_sum = 0.5 * (cp + cn)
        self._rm1 = ratio - 1.0
        self._inv_vs = 1.0 / vs

    @classmethod
    def from_parameters(
        cls,
        params: RobotParameters,
        stiction_ratio: float | np.ndarray = 1.3,
        stribeck_velocity: float = 0.02,
        coulomb_scale: float | np.ndarray = 1.0,
        viscous_scale: float | np.ndarray = 1.0,
    ) -> StickSlipFriction:
        """Link-side model from the table (|G|Tc±, G²B), levels scaled per joint."""
        if not isinstance(params, RobotParameters):
            raise ValueError(f'params must be RobotParameters, got {type(params).__name__}')
        n = params.n_joints
        cs = np.broadcast_to(np.asarray(coulomb_scale, dtype=float), (n,))
        vsc = np.broadcast_to(np.asarray(viscous_scale, dtype=float), (n,))
        if np.any(cs < 0) or np.any(vsc < 0):
            raise ValueError('coulomb_scale and viscous_scale must be >= 0')
        return cls(params.link_viscous * vsc, params.link_coulomb_pos * cs,
                   params.link_coulomb_neg * cs, stiction_ratio, stribeck_velocity)

    def torque(self, qd: np.ndarray) -> np.ndarray:
        """
        Slipping friction τ_f for ``qd`` (n,) or (N, n) rad/s, same shape N·m.

        At q̇ = 0 exactly this returns 0: the sticking torque is a constraint force that only
        the simulator can compute.
        """
        v = _velocities(qd, self.n)
        s = np.sign(v)
        tc = self._half_diff * s + self._half_sum * np.abs(s)
        return tc * (1.0 + self._rm1 * np.exp(-(v * self._inv_vs) ** 2)) + self.viscous * v

    __call__ = torque
