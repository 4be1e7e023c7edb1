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
Compiled (numba) forward dynamics of a revolute chain, and the whole plant step in one call.

`PumaSimulator` with ``dynamics='compiled'`` uses these instead of Pinocchio's ``aba`` /
``crba`` (each ≈ 2.7 µs warm through boost.python, plus the eigenpy conversions): the same
rigid-body algorithms, another implementation, so the results agree with Pinocchio's to
rounding (≈ 1e-15 relative, tested in ``test/test_speed7_plant.py``), not bit for bit.

* `aba`: Featherstone's articulated-body algorithm, q̈ (n,) rad/s² = M(q)⁻¹(τ − C(q, q̇)q̇ −
  g(q)), with the rotor inertia ``model.armature`` added to each joint's D = SᵀUᵢ + Iₐ (as
  Pinocchio does) and gravity as a fictitious base acceleration −g;
* `mass_diagonal`: diag M(q) (n,) kg·m² by composite rigid bodies (armature included);
* `fused_step`: the stick-slip plant step of `PumaSimulator._step_fused` (actuation, every
  substep's ABA + event rule + integration, the bounds test, copies and sensing) with these
  dynamics, diag M(q) computed in the kernel when an event needs it and it is not cached.

Model layout ``dyn`` (nb + 1, D_COLS) float64: row i (body i, parents before children) holds
the joint placement rotation R (row-major, 9) and translation p (3, m) in the parent frame,
the unit joint axis (3), the body's 6×6 spatial inertia at the joint frame in the [linear,
angular] order (row-major, 36; kg, kg·m, kg·m²), the armature (kg·m²) and the parent index
(−1 = base, as a float); row nb holds gravity (3, m/s²).  Built by `chain_model` from a
Pinocchio model (joints RX, RY, RZ or unaligned revolute, see
`inverse_dynamics_learner.rigid_body_kernels.chain_of`).  Work space ``scr`` (nb + 1,
S_COLS).  No fast-math (no FMA contraction or reassociation): the same code gives the same
bits wherever it is called from, so the simulator's numpy path (which calls `aba` through
`PumaSimulator._aba`) and `fused_step` agree bit for bit.
"""

from __future__ import annotations

import math
from typing import Any

from inverse_dynamics_learner.rigid_body_kernels import chain_of
import numpy as np
from sim_node import plant_kernels as pk
from sim_node.plant_kernels import _jit

AVAILABLE = pk.AVAILABLE
_WARM = False

#: columns of a body row of ``dyn``: rotation, translation, axis, spatial inertia, armature,
#: parent index
D_R, D_P, D_AXIS, D_INERTIA, D_ARMATURE, D_PARENT = 0, 9, 12, 15, 51, 52
D_COLS = 53
#: columns of a body row of the work space ``scr``: rotation parent → body (row-major, 9),
#: velocity (6), bias acceleration (6), acceleration (6), articulated inertia (36), bias
#: force (6), U (6), D, u; the last row: the 6×6 transform, a 6×6 product, q̈ of a later
#: substep (n ≤ 8 here: `chain_model` refuses more bodies)
S_ROT, S_V, S_C, S_A, S_IA, S_PA, S_U, S_D, S_UU = 0, 9, 15, 21, 27, 63, 69, 75, 76
S_X, S_T, S_QDD = 0, 36, 72
S_COLS = 80
MAX_BODIES = 8


def chain_model(model: Any) -> np.ndarray | None:
    """
    Return ``dyn`` (nb + 1, D_COLS) of a Pinocchio model (see the module docstring), or None.

    None when `chain_of` does not support the model's joints or it has more than MAX_BODIES
    bodies.
    """
    chain = chain_of(model)
    if chain is None:
        return None
    parents, R, p, axes, grav = chain
    nb = parents.shape[0]
    if nb > MAX_BODIES or nb < 1:
        return None
    dyn = np.zeros((nb + 1, D_COLS))
    for i in range(nb):
        inert = model.inertias[i + 1]
        m = float(inert.mass)
        c = np.asarray(inert.lever, float).reshape(3)
        ic = np.asarray(inert.inertia, float).reshape(3, 3)
        cx = np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])
        spatial = np.zeros((6, 6))
        spatial[:3, :3] = m * np.eye(3)
        spatial[:3, 3:] = -m * cx
        spatial[3:, :3] = m * cx
        spatial[3:, 3:] = ic - m * (cx @ cx)
        row = dyn[i]
        row[D_R:D_R + 9] = R[i].reshape(9)
        row[D_P:D_P + 3] = p[i]
        row[D_AXIS:D_AXIS + 3] = axes[i]
        row[D_INERTIA:D_INERTIA + 36] = spatial.reshape(36)
        row[D_ARMATURE] = float(model.armature[i])
        row[D_PARENT] = float(parents[i])
    dyn[nb, :3] = grav
    return dyn


def _kinematics(dyn, q, qd, scr):  # noqa: ANN001, ANN202
    """Rotations, velocities and bias accelerations of every body into ``scr`` (pass 1)."""
    nb = dyn.shape[0] - 1
    for i in range(nb):
        row = dyn[i]
        s = scr[i]
        ux = row[D_AXIS]
        uy = row[D_AXIS + 1]
        uz = row[D_AXIS + 2]
        sn = math.sin(q[i])
        cs = math.cos(q[i])
        t = 1.0 - cs
        j00 = cs + t * ux * ux
        j01 = t * ux * uy - sn * uz
        j02 = t * ux * uz + sn * uy
        j10 = t * ux * uy + sn * uz
        j11 = cs + t * uy * uy
        j12 = t * uy * uz - sn * ux
        j20 = t * ux * uz - sn * uy
        j21 = t * uy * uz + sn * ux
        j22 = cs + t * uz * uz
        for r in range(3):  # R = R_placement · R_joint(q)
            a0 = row[D_R + 3 * r]
            a1 = row[D_R + 3 * r + 1]
            a2 = row[D_R + 3 * r + 2]
            s[S_ROT + 3 * r] = a0 * j00 + a1 * j10 + a2 * j20
            s[S_ROT + 3 * r + 1] = a0 * j01 + a1 * j11 + a2 * j21
            s[S_ROT + 3 * r + 2] = a0 * j02 + a1 * j12 + a2 * j22
        par = int(row[D_PARENT])
        if par < 0:
            vl0 = vl1 = vl2 = w0 = w1 = w2 = 0.0
        else:
            # parent velocity in this frame: w' = Rᵀw, v' = Rᵀ(v − p × w)
            pv = scr[par]
            px = row[D_P]
            py = row[D_P + 1]
            pz = row[D_P + 2]
            pw0 = pv[S_V + 3]
            pw1 = pv[S_V + 4]
            pw2 = pv[S_V + 5]
            d0 = pv[S_V] - (py * pw2 - pz * pw1)
            d1 = pv[S_V + 1] - (pz * pw0 - px * pw2)
            d2 = pv[S_V + 2] - (px * pw1 - py * pw0)
            vl0 = s[S_ROT] * d0 + s[S_ROT + 3] * d1 + s[S_ROT + 6] * d2
            vl1 = s[S_ROT + 1] * d0 + s[S_ROT + 4] * d1 + s[S_ROT + 7] * d2
            vl2 = s[S_ROT + 2] * d0 + s[S_ROT + 5] * d1 + s[S_ROT + 8] * d2
            w0 = s[S_ROT] * pw0 + s[S_ROT + 3] * pw1 + s[S_ROT + 6] * pw2
            w1 = s[S_ROT + 1] * pw0 + s[S_ROT + 4] * pw1 + s[S_ROT + 7] * pw2
            w2 = s[S_ROT + 2] * pw0 + s[S_ROT + 5] * pw1 + s[S_ROT + 8] * pw2
        v = qd[i]
        wq0 = ux * v
        wq1 = uy * v
        wq2 = uz * v
        # bias acceleration c = v × S q̇ (the parent part of v: S q̇ × S q̇ = 0)
        s[S_C] = vl1 * wq2 - vl2 * wq1
        s[S_C + 1] = vl2 * wq0 - vl0 * wq2
        s[S_C + 2] = vl0 * wq1 - vl1 * wq0
        s[S_C + 3] = w1 * wq2 - w2 * wq1
        s[S_C + 4] = w2 * wq0 - w0 * wq2
        s[S_C + 5] = w0 * wq1 - w1 * wq0
        s[S_V] = vl0
        s[S_V + 1] = vl1
        s[S_V + 2] = vl2
        s[S_V + 3] = w0 + wq0
        s[S_V + 4] = w1 + wq1
        s[S_V + 5] = w2 + wq2


def _add_congruence(dyn, scr, i, par):  # noqa: ANN001, ANN202
    """
    IA of ``par`` += Xᵀ·IA_i·X, X the motion transform parent → body i (R, p of body i).

    In two stages on the 3×3 blocks [[A, B], [Bᵀ, C]] of IA_i: rotation (R·A·Rᵀ, R·B·Rᵀ,
    R·C·Rᵀ, with R body → parent), then the shift by p: [[A', B' − A'[p]×], [·ᵀ, C' +
    [p]×B' − B''ᵀ[p]×]].  The last row of ``scr`` is the work space.
    """
    nb = dyn.shape[0] - 1
    s = scr[i]
    t = scr[nb]
    d = scr[par]
    px = dyn[i, D_P]
    py = dyn[i, D_P + 1]
    pz = dyn[i, D_P + 2]
    for blk in range(3):  # A (rows 0-2, cols 0-2), B (rows 0-2, cols 3-5), C (rows 3-5, 3-5)
        r0 = 3 if blk == 2 else 0
        c0 = 0 if blk == 0 else 3
        for r in range(3):  # T1 = M·Rᵀ
            m0 = s[S_IA + 6 * (r0 + r) + c0]
            m1 = s[S_IA + 6 * (r0 + r) + c0 + 1]
            m2 = s[S_IA + 6 * (r0 + r) + c0 + 2]
            for k in range(3):
                t[S_T + 3 * r + k] = (m0 * s[S_ROT + 3 * k] + m1 * s[S_ROT + 3 * k + 1]
                                      + m2 * s[S_ROT + 3 * k + 2])
        for r in range(3):  # M' = R·T1
            a0 = s[S_ROT + 3 * r]
            a1 = s[S_ROT + 3 * r + 1]
            a2 = s[S_ROT + 3 * r + 2]
            for k in range(3):
                t[S_X + 9 * blk + 3 * r + k] = (a0 * t[S_T + k] + a1 * t[S_T + 3 + k]
                                                + a2 * t[S_T + 6 + k])
    ra = S_X
    rb = S_X + 9
    rc = S_X + 18
    for r in range(3):  # B'' = B' − A'[p]× (row r: A'_r × p)
        a0 = t[ra + 3 * r]
        a1 = t[ra + 3 * r + 1]
        a2 = t[ra + 3 * r + 2]
        t[S_T + 3 * r] = t[rb + 3 * r] - (a1 * pz - a2 * py)
        t[S_T + 3 * r + 1] = t[rb + 3 * r + 1] - (a2 * px - a0 * pz)
        t[S_T + 3 * r + 2] = t[rb + 3 * r + 2] - (a0 * py - a1 * px)
    for k in range(3):  # [p]×B' (column k: p × B'_k) into S_T + 9
        b0 = t[rb + k]
        b1 = t[rb + 3 + k]
        b2 = t[rb + 6 + k]
        t[S_T + 9 + k] = py * b2 - pz * b1
        t[S_T + 12 + k] = pz * b0 - px * b2
        t[S_T + 15 + k] = px * b1 - py * b0
    for r in range(3):  # B''ᵀ[p]× (row r: B''_col r × p) into S_T + 18
        x0 = t[S_T + r]
        x1 = t[S_T + 3 + r]
        x2 = t[S_T + 6 + r]
        t[S_T + 18 + 3 * r] = x1 * pz - x2 * py
        t[S_T + 18 + 3 * r + 1] = x2 * px - x0 * pz
        t[S_T + 18 + 3 * r + 2] = x0 * py - x1 * px
    for r in range(3):
        for k in range(3):
            bpp = t[S_T + 3 * r + k]
            d[S_IA + 6 * r + k] += t[ra + 3 * r + k]
            d[S_IA + 6 * r + 3 + k] += bpp
            d[S_IA + 6 * (3 + k) + r] += bpp
            d[S_IA + 6 * (3 + r) + 3 + k] += (t[rc + 3 * r + k] + t[S_T + 9 + 3 * r + k]
                                              - t[S_T + 18 + 3 * r + k])


def _aba(dyn, q, qd, tau, qdd, scr):  # noqa: ANN001, ANN202
    """Articulated-body algorithm: q̈ (n,) rad/s² of (q rad, q̇ rad/s, τ N·m), into ``qdd``."""
    nb = dyn.shape[0] - 1
    _kinematics(dyn, q, qd, scr)
    for i in range(nb):  # IA = I, pA = v ×* I v
        row = dyn[i]
        s = scr[i]
        for k in range(36):
            s[S_IA + k] = row[D_INERTIA + k]
        vl0 = s[S_V]
        vl1 = s[S_V + 1]
        vl2 = s[S_V + 2]
        w0 = s[S_V + 3]
        w1 = s[S_V + 4]
        w2 = s[S_V + 5]
        f0 = 0.0
        f1 = 0.0
        f2 = 0.0
        n0 = 0.0
        n1 = 0.0
        n2 = 0.0
        for k in range(6):
            vk = s[S_V + k]
            f0 += row[D_INERTIA + k] * vk
            f1 += row[D_INERTIA + 6 + k] * vk
            f2 += row[D_INERTIA + 12 + k] * vk
            n0 += row[D_INERTIA + 18 + k] * vk
            n1 += row[D_INERTIA + 24 + k] * vk
            n2 += row[D_INERTIA + 30 + k] * vk
        # v ×* f = (w × F, w × N + v × F)
        s[S_PA] = w1 * f2 - w2 * f1
        s[S_PA + 1] = w2 * f0 - w0 * f2
        s[S_PA + 2] = w0 * f1 - w1 * f0
        s[S_PA + 3] = (w1 * n2 - w2 * n1) + (vl1 * f2 - vl2 * f1)
        s[S_PA + 4] = (w2 * n0 - w0 * n2) + (vl2 * f0 - vl0 * f2)
        s[S_PA + 5] = (w0 * n1 - w1 * n0) + (vl0 * f1 - vl1 * f0)
    for i in range(nb - 1, -1, -1):  # pass 2: articulated inertias, bias forces
        row = dyn[i]
        s = scr[i]
        ux = row[D_AXIS]
        uy = row[D_AXIS + 1]
        uz = row[D_AXIS + 2]
        for r in range(6):  # U = IA·S
            s[S_U + r] = (s[S_IA + 6 * r + 3] * ux + s[S_IA + 6 * r + 4] * uy
                          + s[S_IA + 6 * r + 5] * uz)
        d = ux * s[S_U + 3] + uy * s[S_U + 4] + uz * s[S_U + 5] + row[D_ARMATURE]
        uu = tau[i] - (ux * s[S_PA + 3] + uy * s[S_PA + 4] + uz * s[S_PA + 5])
        s[S_D] = d
        s[S_UU] = uu
        par = int(row[D_PARENT])
        if par >= 0:
            g = uu / d
            for r in range(6):  # Ia = IA − U Uᵀ/D (in place), pa = pA + Ia c + U u/D
                ur = s[S_U + r] / d
                for k in range(6):
                    s[S_IA + 6 * r + k] -= ur * s[S_U + k]
            for r in range(6):
                acc = 0.0
                for k in range(6):
                    acc += s[S_IA + 6 * r + k] * s[S_C + k]
                s[S_PA + r] += acc + s[S_U + r] * g
            _add_congruence(dyn, scr, i, par)
            # pA_parent += Xᵀ pa: F' = R F, N' = R N + p × F'
            pp = scr[par]
            px = row[D_P]
            py = row[D_P + 1]
            pz = row[D_P + 2]
            f0 = (s[S_ROT] * s[S_PA] + s[S_ROT + 1] * s[S_PA + 1]
                  + s[S_ROT + 2] * s[S_PA + 2])
            f1 = (s[S_ROT + 3] * s[S_PA] + s[S_ROT + 4] * s[S_PA + 1]
                  + s[S_ROT + 5] * s[S_PA + 2])
            f2 = (s[S_ROT + 6] * s[S_PA] + s[S_ROT + 7] * s[S_PA + 1]
                  + s[S_ROT + 8] * s[S_PA + 2])
            pp[S_PA] += f0
            pp[S_PA + 1] += f1
            pp[S_PA + 2] += f2
            pp[S_PA + 3] += (s[S_ROT] * s[S_PA + 3] + s[S_ROT + 1] * s[S_PA + 4]
                             + s[S_ROT + 2] * s[S_PA + 5]) + (py * f2 - pz * f1)
            pp[S_PA + 4] += (s[S_ROT + 3] * s[S_PA + 3] + s[S_ROT + 4] * s[S_PA + 4]
                             + s[S_ROT + 5] * s[S_PA + 5]) + (pz * f0 - px * f2)
            pp[S_PA + 5] += (s[S_ROT + 6] * s[S_PA + 3] + s[S_ROT + 7] * s[S_PA + 4]
                             + s[S_ROT + 8] * s[S_PA + 5]) + (px * f1 - py * f0)
    gx = dyn[nb, 0]
    gy = dyn[nb, 1]
    gz = dyn[nb, 2]
    for i in range(nb):  # pass 3: accelerations
        row = dyn[i]
        s = scr[i]
        par = int(row[D_PARENT])
        if par < 0:  # a' = X·(−g, 0) + c
            for r in range(3):
                s[S_A + r] = -(s[S_ROT + r] * gx + s[S_ROT + 3 + r] * gy
                               + s[S_ROT + 6 + r] * gz)
                s[S_A + 3 + r] = 0.0
        else:
            # parent acceleration in this frame: w' = Rᵀw, v' = Rᵀ(v − p × w)
            pa = scr[par]
            px = row[D_P]
            py = row[D_P + 1]
            pz = row[D_P + 2]
            pw0 = pa[S_A + 3]
            pw1 = pa[S_A + 4]
            pw2 = pa[S_A + 5]
            d0 = pa[S_A] - (py * pw2 - pz * pw1)
            d1 = pa[S_A + 1] - (pz * pw0 - px * pw2)
            d2 = pa[S_A + 2] - (px * pw1 - py * pw0)
            for r in range(3):
                s[S_A + r] = s[S_ROT + r] * d0 + s[S_ROT + 3 + r] * d1 + s[S_ROT + 6 + r] * d2
                s[S_A + 3 + r] = (s[S_ROT + r] * pw0 + s[S_ROT + 3 + r] * pw1
                                  + s[S_ROT + 6 + r] * pw2)
        for r in range(6):
            s[S_A + r] += s[S_C + r]
        ux = row[D_AXIS]
        uy = row[D_AXIS + 1]
        uz = row[D_AXIS + 2]
        ua = 0.0
        for r in range(6):
            ua += s[S_U + r] * s[S_A + r]
        a = (s[S_UU] - ua) / s[S_D]
        qdd[i] = a
        s[S_A + 3] += ux * a
        s[S_A + 4] += uy * a
        s[S_A + 5] += uz * a


def _mass_diagonal(dyn, q, scr, out):  # noqa: ANN001, ANN202
    """Write diag M(q) (n,) kg·m² into ``out``: composite rigid-body inertias + armature."""
    nb = dyn.shape[0] - 1
    _kinematics(dyn, q, q, scr)  # (only the rotations are used)
    for i in range(nb):
        row = dyn[i]
        s = scr[i]
        for k in range(36):
            s[S_IA + k] = row[D_INERTIA + k]
    for i in range(nb - 1, -1, -1):
        row = dyn[i]
        s = scr[i]
        ux = row[D_AXIS]
        uy = row[D_AXIS + 1]
        uz = row[D_AXIS + 2]
        m = 0.0
        for r in range(3):
            u_r = ux if r == 0 else (uy if r == 1 else uz)
            m += u_r * (s[S_IA + 6 * (r + 3) + 3] * ux + s[S_IA + 6 * (r + 3) + 4] * uy
                        + s[S_IA + 6 * (r + 3) + 5] * uz)
        out[i] = m + row[D_ARMATURE]
        par = int(row[D_PARENT])
        if par >= 0:
            _add_congruence(dyn, scr, i, par)


def _fused_step(cmd, act_block, i, out, stuck, have_m, q_meas, qd_meas, w, c, f, s, dyn,
                scr, substeps):  # noqa: ANN001, ANN202
    """
    One stick-slip plant step (`PumaSimulator._step_fused`) with these dynamics, one call.

    ``out`` (5, n): τ_command, τ_applied, q, q̇ after the step, q̈ of the first substep;
    the other arguments as `plant_kernels.packed_actuate` / `packed_finish`.  Returns
    1 (bit 0) if diag M(q) was computed (into w[W_MDIAG]: the caller records the step) and
    2 (bit 1) if the state is near or beyond a bound (nothing copied or sensed; the caller
    checks the bounds exactly and finishes the step, as with `packed_finish`'s −2).
    """
    nb = dyn.shape[0] - 1
    pk.packed_actuate(cmd, act_block, i, out, stuck, w, c, f, s)
    q = w[pk.W_Q]
    qd = w[pk.W_QD]
    net = w[pk.W_TAU_NET]
    computed = 0
    qdd = out[4]
    _aba(dyn, q, qd, net, qdd, scr)
    for _ in range(substeps - 1):
        if pk.packed_advance(qdd, stuck, have_m, out, w, c, s) < 0:
            _mass_diagonal(dyn, q, scr, w[pk.W_MDIAG])
            computed = 1
            have_m = True
            pk.packed_advance(qdd, stuck, True, out, w, c, s)
        qdd = scr[nb, S_QDD:S_QDD + nb]
        _aba(dyn, q, qd, net, qdd, scr)
    rc = pk.packed_finish(qdd, stuck, have_m, out, q_meas, qd_meas, w, c, f, s)
    if rc == -1:
        _mass_diagonal(dyn, q, scr, w[pk.W_MDIAG])
        computed = 1
        rc = pk.packed_finish(qdd, stuck, True, out, q_meas, qd_meas, w, c, f, s)
    return computed + (2 if rc == -2 else 0)


_kinematics = _jit(_kinematics)
_add_congruence = _jit(_add_congruence)
aba = _jit(_aba)
_aba = aba
mass_diagonal = _jit(_mass_diagonal)
_mass_diagonal = mass_diagonal
fused_step = _jit(_fused_step)


def warm_up() -> None:
    """Compile (or load from the cache) the kernels once per process (a one-joint chain)."""
    global _WARM
    if _WARM or not AVAILABLE:
        return
    pk.warm_up()
    n = 1
    dyn = np.zeros((2, D_COLS))
    dyn[0, D_R:D_R + 9] = np.eye(3).reshape(9)
    dyn[0, D_AXIS + 2] = 1.0
    dyn[0, D_INERTIA:D_INERTIA + 36] = np.eye(6).reshape(36)
    dyn[0, D_PARENT] = -1.0
    scr = np.zeros((2, S_COLS))
    z = np.zeros(n)
    aba(dyn, z, z, z, np.empty(n), scr)
    mass_diagonal(dyn, z, scr, np.empty(n))
    _WARM = True
