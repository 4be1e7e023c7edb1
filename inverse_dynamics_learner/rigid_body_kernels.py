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
Compiled (numba) rigid-body dynamics of a serial chain of revolute joints, linear in θ.

The adaptive prior (``adaptive_prior.py``) evaluates τ = Y(x)·θ with θ = 10 dynamic parameters
per body [m, m·c (3), I at the joint frame: xx, xy, yy, xz, yz, zz] (Pinocchio's
``toDynamicParameters`` order) followed by 4 per joint (armature, viscous, odd and even
Coulomb).  Pinocchio does this one state per Python call (``computeJointTorqueRegressor``
≈ 6 µs + ≈ 12 µs of Python to place it; ``rnea``); these kernels do a batch of states in one call:

* `torques`: recursive Newton-Euler with the spatial inertia written in the dynamic parameters
  (f = m·a − h×α, n = h×a + I_o·α plus the velocity terms; no division by the mass, so any θ
  works, also an unphysical one), plus the joint columns;
* `regressor`: Y (N, n, p), each body's 6×10 force-per-parameter block propagated to the joints
  it loads.

Supported joints: revolute about the x, y, z axis or an unaligned unit axis (``JointModelRX``,
``RY``, ``RZ``, ``RevoluteUnaligned``), parents before children, nq = nv.  `chain_of` returns
the arrays these kernels need, or None for a model they do not support (then the Pinocchio
path serves).  Agreement with Pinocchio to rounding is tested in ``test_adaptive_prior.py``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .sogp_kernels import _jit, _jit_inline, AVAILABLE

_AXES = {'JointModelRX': (1.0, 0.0, 0.0), 'JointModelRY': (0.0, 1.0, 0.0),
         'JointModelRZ': (0.0, 0.0, 1.0)}


def chain_of(model: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                  np.ndarray] | None:
    """
    (parents (nb,), R (nb, 3, 3), p (nb, 3), axes (nb, 3), gravity (3,)) of a Pinocchio model.

    Parents are body indices (−1 = the base), R and p the joint placements in the parent frame,
    axes the unit joint axes (joint frame), gravity m/s².  None if a joint is not supported.
    """
    nb = model.njoints - 1
    if model.nq != nb or model.nv != nb:
        return None
    parents = np.empty(nb, np.int64)
    R = np.empty((nb, 3, 3))
    p = np.empty((nb, 3))
    axes = np.empty((nb, 3))
    for i in range(1, model.njoints):
        name = model.joints[i].shortname()
        if name in _AXES:
            axes[i - 1] = _AXES[name]
        elif name == 'JointModelRevoluteUnaligned':
            try:
                axis = np.asarray(model.joints[i].extract().axis, float).reshape(3)
            except (AttributeError, TypeError, ValueError):
                return None
            if not abs(float(np.linalg.norm(axis)) - 1.0) < 1e-12:
                return None
            axes[i - 1] = axis
        else:
            return None
        parents[i - 1] = model.parents[i] - 1
        if parents[i - 1] >= i - 1:
            return None
        R[i - 1] = model.jointPlacements[i].rotation
        p[i - 1] = model.jointPlacements[i].translation
    return parents, R, p, axes, np.asarray(model.gravity.linear, float).copy()


def _cross(a, b, out):  # noqa: ANN001, ANN202
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


def _act_inv(R, p, src, dst, tmp):  # noqa: ANN001, ANN202
    """Parent motion src (6,) [lin, ang] in the joint frame: w' = Rᵀw, v' = Rᵀ(v − p × w)."""
    _cross(p, src[3:], tmp)
    for k in range(3):
        dst[3 + k] = R[0, k] * src[3] + R[1, k] * src[4] + R[2, k] * src[5]
        dst[k] = (R[0, k] * (src[0] - tmp[0]) + R[1, k] * (src[1] - tmp[1])
                  + R[2, k] * (src[2] - tmp[2]))


def _kinematics(parents, Rpl, ppl, axes, grav, q, qd, qdd, Rl, V, A):  # noqa: ANN001, ANN202
    """Joint rotations Rl (nb, 3, 3) (parent → joint frame) and spatial v, a (nb, 6) [lin, ang]."""
    nb = parents.shape[0]
    tmp = np.empty(3)
    tmp2 = np.empty(3)
    for i in range(nb):
        u = axes[i]
        s = np.sin(q[i])
        c = np.cos(q[i])
        t = 1.0 - c
        Rj00 = c + t * u[0] * u[0]
        Rj01 = t * u[0] * u[1] - s * u[2]
        Rj02 = t * u[0] * u[2] + s * u[1]
        Rj10 = t * u[0] * u[1] + s * u[2]
        Rj11 = c + t * u[1] * u[1]
        Rj12 = t * u[1] * u[2] - s * u[0]
        Rj20 = t * u[0] * u[2] - s * u[1]
        Rj21 = t * u[1] * u[2] + s * u[0]
        Rj22 = c + t * u[2] * u[2]
        for r in range(3):  # Rl = Rpl · Rj
            a0, a1, a2 = Rpl[i, r, 0], Rpl[i, r, 1], Rpl[i, r, 2]
            Rl[i, r, 0] = a0 * Rj00 + a1 * Rj10 + a2 * Rj20
            Rl[i, r, 1] = a0 * Rj01 + a1 * Rj11 + a2 * Rj21
            Rl[i, r, 2] = a0 * Rj02 + a1 * Rj12 + a2 * Rj22
        par = parents[i]
        # parent motion: base v = 0, a = −g (gravity as a fictitious acceleration)
        for k in range(3):
            if par < 0:
                tmp[k] = -grav[k]  # linear a of the base
            else:
                tmp[k] = A[par, k]
        pv = ppl[i]
        if par < 0:
            for k in range(3):
                V[i, k] = 0.0
                V[i, 3 + k] = 0.0
            # a lin = Rlᵀ (−g), a ang = 0
            for k in range(3):
                A[i, k] = Rl[i, 0, k] * tmp[0] + Rl[i, 1, k] * tmp[1] + Rl[i, 2, k] * tmp[2]
                A[i, 3 + k] = 0.0
        else:
            _act_inv(Rl[i], pv, V[par], V[i], tmp2)
            _act_inv(Rl[i], pv, A[par], A[i], tmp2)
        # + S qd (angular); a += S qdd + v × S qd
        wq0, wq1, wq2 = u[0] * qd[i], u[1] * qd[i], u[2] * qd[i]
        v0, v1, v2 = V[i, 0], V[i, 1], V[i, 2]
        w0, w1, w2 = V[i, 3], V[i, 4], V[i, 5]
        A[i, 0] += v1 * wq2 - v2 * wq1
        A[i, 1] += v2 * wq0 - v0 * wq2
        A[i, 2] += v0 * wq1 - v1 * wq0
        A[i, 3] += w1 * wq2 - w2 * wq1 + u[0] * qdd[i]
        A[i, 4] += w2 * wq0 - w0 * wq2 + u[1] * qdd[i]
        A[i, 5] += w0 * wq1 - w1 * wq0 + u[2] * qdd[i]
        V[i, 3] += wq0
        V[i, 4] += wq1
        V[i, 5] += wq2


def _body_force(th, v, a, f):  # noqa: ANN001, ANN202
    """Spatial force f (6,) [force, moment] = I(θ)·a + v ×* I(θ)·v; θ (10,) dynamic parameters."""
    m = th[0]
    h0, h1, h2 = th[1], th[2], th[3]
    ixx, ixy, iyy, ixz, iyz, izz = th[4], th[5], th[6], th[7], th[8], th[9]
    # I·(v, w): F = m v − h × w, N = h × v + I_o w
    vl0, vl1, vl2, w0, w1, w2 = v[0], v[1], v[2], v[3], v[4], v[5]
    F0 = m * vl0 - (h1 * w2 - h2 * w1)
    F1 = m * vl1 - (h2 * w0 - h0 * w2)
    F2 = m * vl2 - (h0 * w1 - h1 * w0)
    N0 = (h1 * vl2 - h2 * vl1) + ixx * w0 + ixy * w1 + ixz * w2
    N1 = (h2 * vl0 - h0 * vl2) + ixy * w0 + iyy * w1 + iyz * w2
    N2 = (h0 * vl1 - h1 * vl0) + ixz * w0 + iyz * w1 + izz * w2
    al0, al1, al2, b0, b1, b2 = a[0], a[1], a[2], a[3], a[4], a[5]
    f[0] = m * al0 - (h1 * b2 - h2 * b1) + (w1 * F2 - w2 * F1)
    f[1] = m * al1 - (h2 * b0 - h0 * b2) + (w2 * F0 - w0 * F2)
    f[2] = m * al2 - (h0 * b1 - h1 * b0) + (w0 * F1 - w1 * F0)
    f[3] = ((h1 * al2 - h2 * al1) + ixx * b0 + ixy * b1 + ixz * b2
            + (w1 * N2 - w2 * N1) + (vl1 * F2 - vl2 * F1))
    f[4] = ((h2 * al0 - h0 * al2) + ixy * b0 + iyy * b1 + iyz * b2
            + (w2 * N0 - w0 * N2) + (vl2 * F0 - vl0 * F2))
    f[5] = ((h0 * al1 - h1 * al0) + ixz * b0 + iyz * b1 + izz * b2
            + (w0 * N1 - w1 * N0) + (vl0 * F1 - vl1 * F0))


def _force_to_parent(Rl, p, f, out):  # noqa: ANN001, ANN202
    """Express force f (6,) of a joint frame in its parent frame: F' = R F, N' = R N + p × F'."""
    for r in range(3):
        out[r] = Rl[r, 0] * f[0] + Rl[r, 1] * f[1] + Rl[r, 2] * f[2]
    for r in range(3):
        out[3 + r] = Rl[r, 0] * f[3] + Rl[r, 1] * f[4] + Rl[r, 2] * f[5]
    out[3] += p[1] * out[2] - p[2] * out[1]
    out[4] += p[2] * out[0] - p[0] * out[2]
    out[5] += p[0] * out[1] - p[1] * out[0]


def _torques(parents, Rpl, ppl, axes, grav, theta, vs, X, out):  # noqa: ANN001, ANN202
    """τ = Y(x)·θ (N, n) for rows X (N, 3n) = [q, qd, qdd]; vs: Coulomb tanh scale (0 = sign)."""
    nb = parents.shape[0]
    n = nb
    b = 10 * nb
    Rl = np.empty((nb, 3, 3))
    V = np.empty((nb, 6))
    A = np.empty((nb, 6))
    Fb = np.empty((nb, 6))
    g = np.empty(6)
    for t in range(X.shape[0]):
        q = X[t, :n]
        qd = X[t, n:2 * n]
        qdd = X[t, 2 * n:]
        _kinematics(parents, Rpl, ppl, axes, grav, q, qd, qdd, Rl, V, A)
        for i in range(nb):
            _body_force(theta[10 * i:10 * i + 10], V[i], A[i], Fb[i])
        for i in range(nb - 1, -1, -1):
            u = axes[i]
            out[t, i] = u[0] * Fb[i, 3] + u[1] * Fb[i, 4] + u[2] * Fb[i, 5]
            par = parents[i]
            if par >= 0:
                _force_to_parent(Rl[i], ppl[i], Fb[i], g)
                for k in range(6):
                    Fb[par, k] += g[k]
        for j in range(n):
            v = qd[j]
            if vs > 0.0:
                s = np.tanh(v / vs)
            else:
                s = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
            out[t, j] += (theta[b + j] * qdd[j] + theta[b + n + j] * v + theta[b + 2 * n + j] * s
                          + theta[b + 3 * n + j] * abs(s))


def _regressor(parents, Rpl, ppl, axes, grav, vs, X, Y):  # noqa: ANN001, ANN202
    """Y (N, n, p) with τ = Y·θ for rows X (N, 3n); Y must be zero on entry (fills nonzeros)."""
    nb = parents.shape[0]
    n = nb
    b = 10 * nb
    Rl = np.empty((nb, 3, 3))
    V = np.empty((nb, 6))
    A = np.empty((nb, 6))
    e = np.zeros(10)
    blk = np.empty((10, 6))
    f = np.empty(6)
    for t in range(X.shape[0]):
        q = X[t, :n]
        qd = X[t, n:2 * n]
        qdd = X[t, 2 * n:]
        _kinematics(parents, Rpl, ppl, axes, grav, q, qd, qdd, Rl, V, A)
        for i in range(nb):
            for k in range(10):  # the force of unit parameter k of body i, in body i's frame
                e[k] = 1.0
                _body_force(e, V[i], A[i], blk[k])
                e[k] = 0.0
            j = i
            while j >= 0:  # joints carrying body i: project, then move up one frame
                u = axes[j]
                for k in range(10):
                    Y[t, j, 10 * i + k] = u[0] * blk[k, 3] + u[1] * blk[k, 4] + u[2] * blk[k, 5]
                par = parents[j]
                if par >= 0:
                    for k in range(10):
                        _force_to_parent(Rl[j], ppl[j], blk[k], f)
                        for r in range(6):
                            blk[k, r] = f[r]
                j = par
        for j in range(n):
            v = qd[j]
            if vs > 0.0:
                s = np.tanh(v / vs)
            else:
                s = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
            Y[t, j, b + j] = qdd[j]
            Y[t, j, b + n + j] = v
            Y[t, j, b + 2 * n + j] = s
            Y[t, j, b + 3 * n + j] = abs(s)


# helpers inlined into the two entry points (see sogp_kernels._jit_inline: same numbers whether
# compiled in this process or loaded from numba's cache)
_cross = _jit_inline(_cross)
_act_inv = _jit_inline(_act_inv)
_kinematics = _jit_inline(_kinematics)
_body_force = _jit_inline(_body_force)
_force_to_parent = _jit_inline(_force_to_parent)
torques = _jit(_torques)
regressor = _jit(_regressor)


def warm_up() -> None:
    """Compile (or load from the cache) both kernels on a one-joint chain."""
    if not AVAILABLE:
        return
    parents = np.array([-1], np.int64)
    R = np.eye(3)[None]
    p = np.zeros((1, 3))
    axes = np.array([[0.0, 0.0, 1.0]])
    g = np.array([0.0, 0.0, -9.81])
    X = np.zeros((1, 3))
    torques(parents, R, p, axes, g, np.ones(14), 0.05, X, np.zeros((1, 1)))
    regressor(parents, R, p, axes, g, 0.05, X, np.zeros((1, 1, 14)))
