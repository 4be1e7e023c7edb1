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
Compiled (numba) kernels of the stick-slip substep of `PumaSimulator`, and its compiled dynamics.

A substep with `StickSlipFriction` is: friction torque per joint (slipping: Stribeck law; stuck:
the holding torque) → τ_net = τ_applied − τ_f → q̈ = ABA(q, q̇, τ_net) (Pinocchio, C++, called
from Python between the two kernels) → the Karnopp event rule per joint → q̇ ← q̇_new,
q += h·q̇.  The scalar Python loops of the reference (`PumaSimulator._stick_slip_substeps_py`)
cost ≈ 30 µs per step on 6 joints; these kernels do the same IEEE operations in the same order
(no fast-math, so no FMA contraction or reassociation; ``exp`` is the C library's), so the
trajectories are bit-for-bit those of the reference (tested in ``test/test_simulator.py``).

Coefficient layout ``coef`` (6, n): rows Tc⁺, Tc⁻, b, Ts/Tc − 1, Ts⁺, Ts⁻ (N·m, N·m·s/rad, 1,
N·m); ``inv_vs`` = 1/v_s (s/rad).  State: ``stuck`` (n,) bool, ``hold`` (n,) N·m, updated in
place.  numba is optional: ``AVAILABLE`` is False without it and the simulator then runs the
Python reference.

With ``PumaSimulator(dynamics='compiled')`` (``puma_sim.dynamics``) the ABA and diag M(q) are
compiled here too, instead of Pinocchio's ``aba`` / ``crba`` (each ≈ 2.7 µs warm through
boost.python, plus the eigenpy conversions): the same rigid-body algorithms, another
implementation, so they agree with Pinocchio's to rounding (≈ 1e-15 relative, tested in
``test/test_speed7_plant.py``), not bit for bit:

* `aba`: Featherstone's articulated-body algorithm, q̈ (n,) rad/s² = M(q)⁻¹(τ − C(q, q̇)q̇ −
  g(q)), with the rotor inertia ``model.armature`` added to each joint's D = SᵀUᵢ + Iₐ (as
  Pinocchio does) and gravity as a fictitious base acceleration −g;
* `mass_diagonal`: diag M(q) (n,) kg·m² by composite rigid bodies (armature included);
* `fused_step`: the whole stick-slip plant step of `PumaSimulator._step_fused_aba` in one
  call (actuation, every substep's ABA + event rule + integration, the bounds test, copies and
  sensing), diag M(q) computed in the kernel when an event needs it and it is not cached.

Model layout ``dyn`` (nb + 1, D_COLS) float64: row i (body i, parents before children) holds
the joint placement rotation R (row-major, 9) and translation p (3, m) in the parent frame,
the unit joint axis (3), the body's 6×6 spatial inertia at the joint frame in the [linear,
angular] order (row-major, 36; kg, kg·m, kg·m²), the armature (kg·m²) and the parent index
(−1 = base, as a float); row nb holds gravity (3, m/s²).  Built by `chain_model` from a
Pinocchio model (joints RX, RY, RZ or unaligned revolute, see
`inverse_dynamics_learner.rigid_body_kernels.chain_of`).  Work space ``scr`` (nb + 1,
B_COLS).  No fast-math: the same code gives the same bits wherever it is called from, so the
simulator's numpy path (which calls `aba` through `PumaSimulator._aba`) and `fused_step`
agree bit for bit.  All of it lives in this one file because numba's on-disk cache is
invalidated by the kernel's own source file only: `fused_step` calls the packed kernels
above, and a change to them must recompile it.
"""

from __future__ import annotations

import math
from typing import Any

from inverse_dynamics_learner.rigid_body_kernels import chain_of
import numpy as np

try:  # numba is a declared dependency, but the plant must work without it
    import numba
except ImportError:  # pragma: no cover - exercised only where numba is missing
    numba = None

AVAILABLE = numba is not None
_WARM = False
_WARM_DYNAMICS = False


def _jit(fn: Any) -> Any:
    """Compile with numba.njit (no fast-math), cached on disk where possible."""
    if numba is None:
        return fn
    try:
        return numba.njit(cache=True, nogil=True)(fn)
    except Exception:  # noqa: BLE001 - no writable cache locator: compile per process
        return numba.njit(cache=False, nogil=True)(fn)


@_jit
def stick_slip_net_torque(qd: np.ndarray, stuck: np.ndarray, hold: np.ndarray,
                          coef: np.ndarray, inv_vs: float, tau_applied: np.ndarray,
                          tau_f: np.ndarray, tau_net: np.ndarray) -> None:
    """Write the friction torque τ_f (n,) N·m and τ_net = τ_applied − τ_f (n,) N·m."""
    for j in range(qd.shape[0]):
        x = qd[j]
        if stuck[j]:
            f = hold[j]
        elif x > 0.0:
            y = x * inv_vs
            f = coef[0, j] * (1.0 + coef[3, j] * math.exp(-y * y)) + coef[2, j] * x
        elif x < 0.0:
            y = x * inv_vs
            f = coef[1, j] * (1.0 + coef[3, j] * math.exp(-y * y)) + coef[2, j] * x
        else:
            f = 0.0
        tau_f[j] = f
        tau_net[j] = tau_applied[j] - f


@_jit
def stick_slip_advance(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, h: float,
                       stuck: np.ndarray, hold: np.ndarray, tau_f: np.ndarray,
                       coef: np.ndarray, m_diag: np.ndarray, have_m: bool,
                       new: np.ndarray) -> int:
    """
    Apply the event rule and integrate: q̇ ← q̇_new, q += h·q̇ (in place).

    Returns -1 without changing anything when an event needs diag M(q) (``m_diag`` (n,) kg·m²)
    and ``have_m`` is False (the caller evaluates it and calls again); else the number of
    joints that went through the event rule (0: every joint slipped on in its direction).
    """
    n = qd.shape[0]
    events = 0
    for j in range(n):
        new[j] = qd[j] + h * qdd[j]
        if stuck[j] or not qd[j] * new[j] > 0.0:
            events += 1
    if events and not have_m:
        return -1
    if events:
        for j in range(n):
            if not stuck[j] and qd[j] * new[j] > 0.0:
                continue  # slipping on in the same direction
            net = tau_f[j] + m_diag[j] * qdd[j]
            tsp = coef[4, j]
            tsn = coef[5, j]
            if stuck[j] and not (tsn <= net and net <= tsp):
                ts = tsp if net > 0.0 else tsn
                new[j] = h * (net - ts) / m_diag[j]  # breaks away
                stuck[j] = False
                hold[j] = 0.0
            else:  # sticks (or reaches / crosses zero and is caught)
                new[j] = 0.0
                stuck[j] = True
                hold[j] = tsn if net < tsn else (tsp if net > tsp else net)
    for j in range(n):
        qd[j] = new[j]
        q[j] += qd[j] * h
    return events


@_jit
def actuate(cmd: np.ndarray, lower: np.ndarray, upper: np.ndarray, noise: np.ndarray,
            use_noise: bool, ripple_sin: np.ndarray, ripple_amp: np.ndarray, use_ripple: bool,
            tau_command: np.ndarray, tau_applied: np.ndarray) -> None:
    """
    Clamp the command and add the actuator's noise and ripple (all (n,) N·m except below).

    ``tau_command`` = min(max(cmd, lower), upper); ``tau_applied`` = tau_command + noise (if
    ``use_noise``) + ripple_sin·ripple_amp (if ``use_ripple``; ``ripple_sin`` = sin(k·G·q + φ),
    computed by the caller with numpy's sin, dimensionless).  The same operations in the same
    order as `PumaSimulator`'s numpy path.
    """
    for j in range(cmd.shape[0]):
        c = cmd[j]
        lo = lower[j]
        c = c if c >= lo else lo  # np.maximum (the command is finite)
        hi = upper[j]
        c = c if c <= hi else hi  # np.minimum (an inf limit keeps c)
        tau_command[j] = c
        a = c + noise[j] if use_noise else c
        if use_ripple:
            a = a + ripple_sin[j] * ripple_amp[j]
        tau_applied[j] = a


@_jit
def sense(q: np.ndarray, qd: np.ndarray, quantise: bool, inv_resolution: np.ndarray,
          resolution: np.ndarray, drive: bool, q_counted: np.ndarray, v_filtered: np.ndarray,
          keep: float, gain: float, q_meas: np.ndarray, qd_meas: np.ndarray) -> None:
    """
    Sense the true state q (n,) rad, q̇ (n,) rad/s as the drive does, without random noise.

    Encoder reading q_c = floor(q/res)·res (``quantise``; else q), written to ``q_meas`` and
    ``q_counted`` (updated in place); velocity (``drive``) v ← keep·v + gain·(q_c − q_c,prev)
    in ``v_filtered`` (in place) with keep = 1 − α and gain = α/dt, else q̇; written to
    ``qd_meas``.  The same operations in the same order as `PumaSimulator._measure`.
    """
    for j in range(q.shape[0]):
        x = q[j]
        if quantise:
            x = math.floor(x * inv_resolution[j]) * resolution[j]
        if drive:
            raw = (x - q_counted[j]) * gain
            v = v_filtered[j] * keep + raw
            v_filtered[j] = v
        else:
            v = qd[j]
        q_counted[j] = x
        q_meas[j] = x
        qd_meas[j] = v


@_jit
def actuate_net_torque(cmd: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                       noise: np.ndarray, use_noise: bool, ripple_sin: np.ndarray,
                       ripple_amp: np.ndarray, use_ripple: bool, tau_command: np.ndarray,
                       tau_applied: np.ndarray, qd: np.ndarray, stuck: np.ndarray,
                       hold: np.ndarray, coef: np.ndarray, inv_vs: float, tau_f: np.ndarray,
                       tau_net: np.ndarray) -> None:
    """
    `actuate` followed by `stick_slip_net_torque` of the first substep, in one call.

    The same operations in the same order as the two kernels called one after the other
    (the friction of the first substep reads ``tau_applied`` as `actuate` wrote it).
    """
    actuate(cmd, lower, upper, noise, use_noise, ripple_sin, ripple_amp, use_ripple,
            tau_command, tau_applied)
    stick_slip_net_torque(qd, stuck, hold, coef, inv_vs, tau_applied, tau_f, tau_net)


@_jit
def advance_net_torque(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, h: float,
                       stuck: np.ndarray, hold: np.ndarray, tau_f: np.ndarray,
                       coef: np.ndarray, m_diag: np.ndarray, have_m: bool, new: np.ndarray,
                       next_substep: bool, inv_vs: float, tau_applied: np.ndarray,
                       tau_net: np.ndarray) -> int:
    """
    Advance one substep and prepare the next substep's torques, in one call.

    `stick_slip_advance`, then (if it advanced and ``next_substep``) the next substep's
    `stick_slip_net_torque`; returns what `stick_slip_advance` returns.  On -1 (diag M(q)
    needed, nothing changed) the caller fills ``m_diag`` and calls again.
    """
    events = stick_slip_advance(q, qd, qdd, h, stuck, hold, tau_f, coef, m_diag, have_m, new)
    if events >= 0 and next_substep:
        stick_slip_net_torque(qd, stuck, hold, coef, inv_vs, tau_applied, tau_f, tau_net)
    return events


@_jit
def advance_finish(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, h: float,
                   stuck: np.ndarray, hold: np.ndarray, tau_f: np.ndarray, coef: np.ndarray,
                   m_diag: np.ndarray, have_m: bool, new: np.ndarray, bound_qd2: float,
                   bound_q2: float, out: np.ndarray, q_meas: np.ndarray,
                   qd_meas: np.ndarray, sensing: bool, quantise: bool,
                   inv_resolution: np.ndarray, resolution: np.ndarray, drive: bool,
                   q_counted: np.ndarray, v_filtered: np.ndarray, keep: float, gain: float,
                   use_ripple: bool, ripple_gain: np.ndarray, ripple_phase: np.ndarray,
                   ripple_arg: np.ndarray) -> int:
    """
    Run the step's last substep and its end in one call: advance, bounds, copies, sensing.

    `stick_slip_advance` (returns -1 as it does, nothing changed: the caller fills ``m_diag``
    and calls again); then, only if Σq̇² < ``bound_qd2`` and Σq² < ``bound_q2`` (squared
    bounds, rad²/s² and rad², set a little inside the simulator's norm bounds so that this
    test never accepts a state the exact norm test rejects), the new q, q̇ copied to rows 2,
    3 of ``out`` (4, n), the sensing (`sense`, if ``sensing``) into ``q_meas``, ``qd_meas``
    (n,) and (if ``use_ripple``) the next step's ripple argument k·G·q + φ into
    ``ripple_arg`` (the operations of the numpy path's multiply and add); returns the events
    (>= 0).  Otherwise
    returns -2 after the advance (nothing copied or sensed): the caller checks the bounds
    exactly and finishes the step itself.
    """
    events = stick_slip_advance(q, qd, qdd, h, stuck, hold, tau_f, coef, m_diag, have_m, new)
    if events < 0:
        return events
    n = q.shape[0]
    sq = 0.0
    sv = 0.0
    for j in range(n):
        sq += q[j] * q[j]
        sv += qd[j] * qd[j]
    if not (sv < bound_qd2 and sq < bound_q2):  # (NaN and overflow fail too)
        return -2
    q_new = out[2]
    qd_new = out[3]
    for j in range(n):
        q_new[j] = q[j]
        qd_new[j] = qd[j]
    if sensing:
        sense(q_new, qd_new, quantise, inv_resolution, resolution, drive, q_counted,
              v_filtered, keep, gain, q_meas, qd_meas)
    if use_ripple:
        for j in range(n):
            ripple_arg[j] = ripple_gain[j] * q[j] + ripple_phase[j]
    return events


# Packed arguments of the fused step (`PumaSimulator._step_fused`): each kernel argument costs
# ≈ 0.03–0.05 µs to unbox, so the simulator's vectors travel as the rows of three arrays.
#: rows of the work array W (n,)-vectors, state and scratch, float64 (rad, rad/s, N·m)
W_Q, W_QD, W_HOLD, W_TAU_F, W_TAU_NET, W_NEW, W_MDIAG, W_QC, W_VF, W_RARG, W_RSIN = range(11)
W_ROWS = 11
#: rows of the constants C: effort limits (lower, upper), ripple amplitude, the 6 friction
#: coefficient rows (``coef``), 1/encoder resolution, resolution, k·G, ripple phase φ
C_LOWER, C_UPPER, C_AMP, C_COEF, C_INVRES, C_RES, C_RGAIN, C_RPHASE = 0, 1, 2, 3, 9, 10, 11, 12
C_ROWS = 13
#: the scalars S: h (s), 1/v_s (s/rad), squared bounds on ‖q̇‖ and ‖q‖, filter keep, gain
S_H, S_INV_VS, S_BOUND_QD2, S_BOUND_Q2, S_KEEP, S_GAIN = range(6)
#: the flags F (bool): actuator noise, ripple, sensing, quantise, drive velocity
F_NOISE, F_RIPPLE, F_SENSING, F_QUANTISE, F_DRIVE = range(5)


@_jit
def packed_actuate(cmd: np.ndarray, act_block: np.ndarray, i: int, out: np.ndarray,
                   stuck: np.ndarray, w: np.ndarray, c: np.ndarray, f: np.ndarray,
                   s: np.ndarray) -> None:
    """
    `actuate_net_torque` on the packed arguments: τ_command, τ_applied into ``out`` rows 0, 1.

    The actuator noise is row ``i`` of ``act_block`` (read only if F_NOISE), the ripple's
    sine the row W_RSIN (if F_RIPPLE); then the first substep's friction and τ_net.  The
    same operations in the same order as `actuate` + `stick_slip_net_torque`.
    """
    use_noise = f[F_NOISE]
    use_ripple = f[F_RIPPLE]
    for j in range(cmd.shape[0]):
        x = cmd[j]
        lo = c[C_LOWER, j]
        x = x if x >= lo else lo  # np.maximum (the command is finite)
        hi = c[C_UPPER, j]
        x = x if x <= hi else hi  # np.minimum (an inf limit keeps x)
        out[0, j] = x
        a = x + act_block[i, j] if use_noise else x
        if use_ripple:
            a = a + w[W_RSIN, j] * c[C_AMP, j]
        out[1, j] = a
    stick_slip_net_torque(w[W_QD], stuck, w[W_HOLD], c[C_COEF:C_COEF + 6], s[S_INV_VS],
                          out[1], w[W_TAU_F], w[W_TAU_NET])


@_jit
def packed_advance(qdd: np.ndarray, stuck: np.ndarray, have_m: bool, out: np.ndarray,
                   w: np.ndarray, c: np.ndarray, s: np.ndarray) -> int:
    """`advance_net_torque` (a substep before the last) on the packed arguments."""
    return advance_net_torque(w[W_Q], w[W_QD], qdd, s[S_H], stuck, w[W_HOLD], w[W_TAU_F],
                              c[C_COEF:C_COEF + 6], w[W_MDIAG], have_m, w[W_NEW], True,
                              s[S_INV_VS], out[1], w[W_TAU_NET])


@_jit
def packed_finish(qdd: np.ndarray, stuck: np.ndarray, have_m: bool, out: np.ndarray,
                  q_meas: np.ndarray, qd_meas: np.ndarray, w: np.ndarray, c: np.ndarray,
                  f: np.ndarray, s: np.ndarray) -> int:
    """`advance_finish` (the last substep and the step's end) on the packed arguments."""
    return advance_finish(w[W_Q], w[W_QD], qdd, s[S_H], stuck, w[W_HOLD], w[W_TAU_F],
                          c[C_COEF:C_COEF + 6], w[W_MDIAG], have_m, w[W_NEW], s[S_BOUND_QD2],
                          s[S_BOUND_Q2], out, q_meas, qd_meas, f[F_SENSING], f[F_QUANTISE],
                          c[C_INVRES], c[C_RES], f[F_DRIVE], w[W_QC], w[W_VF], s[S_KEEP],
                          s[S_GAIN],
                          f[F_RIPPLE], c[C_RGAIN], c[C_RPHASE], w[W_RARG])


# ---- the compiled dynamics (``dynamics='compiled'``) -------------------------------------

#: columns of a body row of ``dyn``: rotation, translation, axis, spatial inertia, armature,
#: parent index
D_R, D_P, D_AXIS, D_INERTIA, D_ARMATURE, D_PARENT = 0, 9, 12, 15, 51, 52
D_COLS = 53
#: columns of a body row of the work space ``scr``: rotation parent → body (row-major, 9),
#: velocity (6), bias acceleration (6), acceleration (6), articulated inertia (36), bias
#: force (6), U (6), D, u; the last row: the 6×6 transform, a 6×6 product, q̈ of a later
#: substep (n ≤ 8 here: `chain_model` refuses more bodies)
B_ROT, B_V, B_C, B_A, B_IA, B_PA, B_U, B_D, B_UU = 0, 9, 15, 21, 27, 63, 69, 75, 76
B_X, B_T, B_QDD = 0, 36, 72
B_COLS = 80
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
            s[B_ROT + 3 * r] = a0 * j00 + a1 * j10 + a2 * j20
            s[B_ROT + 3 * r + 1] = a0 * j01 + a1 * j11 + a2 * j21
            s[B_ROT + 3 * r + 2] = a0 * j02 + a1 * j12 + a2 * j22
        par = int(row[D_PARENT])
        if par < 0:
            vl0 = vl1 = vl2 = w0 = w1 = w2 = 0.0
        else:
            # parent velocity in this frame: w' = Rᵀw, v' = Rᵀ(v − p × w)
            pv = scr[par]
            px = row[D_P]
            py = row[D_P + 1]
            pz = row[D_P + 2]
            pw0 = pv[B_V + 3]
            pw1 = pv[B_V + 4]
            pw2 = pv[B_V + 5]
            d0 = pv[B_V] - (py * pw2 - pz * pw1)
            d1 = pv[B_V + 1] - (pz * pw0 - px * pw2)
            d2 = pv[B_V + 2] - (px * pw1 - py * pw0)
            vl0 = s[B_ROT] * d0 + s[B_ROT + 3] * d1 + s[B_ROT + 6] * d2
            vl1 = s[B_ROT + 1] * d0 + s[B_ROT + 4] * d1 + s[B_ROT + 7] * d2
            vl2 = s[B_ROT + 2] * d0 + s[B_ROT + 5] * d1 + s[B_ROT + 8] * d2
            w0 = s[B_ROT] * pw0 + s[B_ROT + 3] * pw1 + s[B_ROT + 6] * pw2
            w1 = s[B_ROT + 1] * pw0 + s[B_ROT + 4] * pw1 + s[B_ROT + 7] * pw2
            w2 = s[B_ROT + 2] * pw0 + s[B_ROT + 5] * pw1 + s[B_ROT + 8] * pw2
        v = qd[i]
        wq0 = ux * v
        wq1 = uy * v
        wq2 = uz * v
        # bias acceleration c = v × S q̇ (the parent part of v: S q̇ × S q̇ = 0)
        s[B_C] = vl1 * wq2 - vl2 * wq1
        s[B_C + 1] = vl2 * wq0 - vl0 * wq2
        s[B_C + 2] = vl0 * wq1 - vl1 * wq0
        s[B_C + 3] = w1 * wq2 - w2 * wq1
        s[B_C + 4] = w2 * wq0 - w0 * wq2
        s[B_C + 5] = w0 * wq1 - w1 * wq0
        s[B_V] = vl0
        s[B_V + 1] = vl1
        s[B_V + 2] = vl2
        s[B_V + 3] = w0 + wq0
        s[B_V + 4] = w1 + wq1
        s[B_V + 5] = w2 + wq2


def _add_congruence(dyn, scr, i, par):  # noqa: ANN001, ANN202, C901
    """
    IA of ``par`` += Xᵀ·IA_i·X, X the motion transform parent → body i (R, p of body i).

    On the 3×3 blocks [[A, B], [Bᵀ, C]] of IA_i: the rotation to the parent frame (A' =
    R·A·Rᵀ, B' = R·B·Rᵀ, C' = R·C·Rᵀ, R body → parent), then the shift by p: [[A', B''],
    [B''ᵀ, C' + [p]×B' − B''ᵀ[p]×]] with B'' = B' − A'[p]×; straight-line code on locals
    (the rows of ``scr`` may alias, so values are loaded once).
    """
    s = scr[i]
    d = scr[par]
    px = dyn[i, D_P]
    py = dyn[i, D_P + 1]
    pz = dyn[i, D_P + 2]
    r00 = s[B_ROT + 0]
    r01 = s[B_ROT + 1]
    r02 = s[B_ROT + 2]
    r10 = s[B_ROT + 3]
    r11 = s[B_ROT + 4]
    r12 = s[B_ROT + 5]
    r20 = s[B_ROT + 6]
    r21 = s[B_ROT + 7]
    r22 = s[B_ROT + 8]
    a00 = s[B_IA + 0]
    a01 = s[B_IA + 1]
    a02 = s[B_IA + 2]
    a10 = s[B_IA + 6]
    a11 = s[B_IA + 7]
    a12 = s[B_IA + 8]
    a20 = s[B_IA + 12]
    a21 = s[B_IA + 13]
    a22 = s[B_IA + 14]
    b00 = s[B_IA + 3]
    b01 = s[B_IA + 4]
    b02 = s[B_IA + 5]
    b10 = s[B_IA + 9]
    b11 = s[B_IA + 10]
    b12 = s[B_IA + 11]
    b20 = s[B_IA + 15]
    b21 = s[B_IA + 16]
    b22 = s[B_IA + 17]
    c00 = s[B_IA + 21]
    c01 = s[B_IA + 22]
    c02 = s[B_IA + 23]
    c10 = s[B_IA + 27]
    c11 = s[B_IA + 28]
    c12 = s[B_IA + 29]
    c20 = s[B_IA + 33]
    c21 = s[B_IA + 34]
    c22 = s[B_IA + 35]
    t00 = a00 * r00 + a01 * r01 + a02 * r02
    t01 = a00 * r10 + a01 * r11 + a02 * r12
    t02 = a00 * r20 + a01 * r21 + a02 * r22
    t10 = a10 * r00 + a11 * r01 + a12 * r02
    t11 = a10 * r10 + a11 * r11 + a12 * r12
    t12 = a10 * r20 + a11 * r21 + a12 * r22
    t20 = a20 * r00 + a21 * r01 + a22 * r02
    t21 = a20 * r10 + a21 * r11 + a22 * r12
    t22 = a20 * r20 + a21 * r21 + a22 * r22
    ap00 = r00 * t00 + r01 * t10 + r02 * t20
    ap01 = r00 * t01 + r01 * t11 + r02 * t21
    ap02 = r00 * t02 + r01 * t12 + r02 * t22
    ap10 = r10 * t00 + r11 * t10 + r12 * t20
    ap11 = r10 * t01 + r11 * t11 + r12 * t21
    ap12 = r10 * t02 + r11 * t12 + r12 * t22
    ap20 = r20 * t00 + r21 * t10 + r22 * t20
    ap21 = r20 * t01 + r21 * t11 + r22 * t21
    ap22 = r20 * t02 + r21 * t12 + r22 * t22
    t00 = b00 * r00 + b01 * r01 + b02 * r02
    t01 = b00 * r10 + b01 * r11 + b02 * r12
    t02 = b00 * r20 + b01 * r21 + b02 * r22
    t10 = b10 * r00 + b11 * r01 + b12 * r02
    t11 = b10 * r10 + b11 * r11 + b12 * r12
    t12 = b10 * r20 + b11 * r21 + b12 * r22
    t20 = b20 * r00 + b21 * r01 + b22 * r02
    t21 = b20 * r10 + b21 * r11 + b22 * r12
    t22 = b20 * r20 + b21 * r21 + b22 * r22
    bp00 = r00 * t00 + r01 * t10 + r02 * t20
    bp01 = r00 * t01 + r01 * t11 + r02 * t21
    bp02 = r00 * t02 + r01 * t12 + r02 * t22
    bp10 = r10 * t00 + r11 * t10 + r12 * t20
    bp11 = r10 * t01 + r11 * t11 + r12 * t21
    bp12 = r10 * t02 + r11 * t12 + r12 * t22
    bp20 = r20 * t00 + r21 * t10 + r22 * t20
    bp21 = r20 * t01 + r21 * t11 + r22 * t21
    bp22 = r20 * t02 + r21 * t12 + r22 * t22
    t00 = c00 * r00 + c01 * r01 + c02 * r02
    t01 = c00 * r10 + c01 * r11 + c02 * r12
    t02 = c00 * r20 + c01 * r21 + c02 * r22
    t10 = c10 * r00 + c11 * r01 + c12 * r02
    t11 = c10 * r10 + c11 * r11 + c12 * r12
    t12 = c10 * r20 + c11 * r21 + c12 * r22
    t20 = c20 * r00 + c21 * r01 + c22 * r02
    t21 = c20 * r10 + c21 * r11 + c22 * r12
    t22 = c20 * r20 + c21 * r21 + c22 * r22
    cp00 = r00 * t00 + r01 * t10 + r02 * t20
    cp01 = r00 * t01 + r01 * t11 + r02 * t21
    cp02 = r00 * t02 + r01 * t12 + r02 * t22
    cp10 = r10 * t00 + r11 * t10 + r12 * t20
    cp11 = r10 * t01 + r11 * t11 + r12 * t21
    cp12 = r10 * t02 + r11 * t12 + r12 * t22
    cp20 = r20 * t00 + r21 * t10 + r22 * t20
    cp21 = r20 * t01 + r21 * t11 + r22 * t21
    cp22 = r20 * t02 + r21 * t12 + r22 * t22
    bb00 = bp00 - (ap01 * pz - ap02 * py)
    bb01 = bp01 - (ap02 * px - ap00 * pz)
    bb02 = bp02 - (ap00 * py - ap01 * px)
    bb10 = bp10 - (ap11 * pz - ap12 * py)
    bb11 = bp11 - (ap12 * px - ap10 * pz)
    bb12 = bp12 - (ap10 * py - ap11 * px)
    bb20 = bp20 - (ap21 * pz - ap22 * py)
    bb21 = bp21 - (ap22 * px - ap20 * pz)
    bb22 = bp22 - (ap20 * py - ap21 * px)
    u00 = py * bp20 - pz * bp10
    u10 = pz * bp00 - px * bp20
    u20 = px * bp10 - py * bp00
    u01 = py * bp21 - pz * bp11
    u11 = pz * bp01 - px * bp21
    u21 = px * bp11 - py * bp01
    u02 = py * bp22 - pz * bp12
    u12 = pz * bp02 - px * bp22
    u22 = px * bp12 - py * bp02
    v00 = bb10 * pz - bb20 * py
    v01 = bb20 * px - bb00 * pz
    v02 = bb00 * py - bb10 * px
    v10 = bb11 * pz - bb21 * py
    v11 = bb21 * px - bb01 * pz
    v12 = bb01 * py - bb11 * px
    v20 = bb12 * pz - bb22 * py
    v21 = bb22 * px - bb02 * pz
    v22 = bb02 * py - bb12 * px
    d[B_IA + 0] += ap00
    d[B_IA + 3] += bb00
    d[B_IA + 18] += bb00
    d[B_IA + 21] += cp00 + u00 - v00
    d[B_IA + 1] += ap01
    d[B_IA + 4] += bb01
    d[B_IA + 24] += bb01
    d[B_IA + 22] += cp01 + u01 - v01
    d[B_IA + 2] += ap02
    d[B_IA + 5] += bb02
    d[B_IA + 30] += bb02
    d[B_IA + 23] += cp02 + u02 - v02
    d[B_IA + 6] += ap10
    d[B_IA + 9] += bb10
    d[B_IA + 19] += bb10
    d[B_IA + 27] += cp10 + u10 - v10
    d[B_IA + 7] += ap11
    d[B_IA + 10] += bb11
    d[B_IA + 25] += bb11
    d[B_IA + 28] += cp11 + u11 - v11
    d[B_IA + 8] += ap12
    d[B_IA + 11] += bb12
    d[B_IA + 31] += bb12
    d[B_IA + 29] += cp12 + u12 - v12
    d[B_IA + 12] += ap20
    d[B_IA + 15] += bb20
    d[B_IA + 20] += bb20
    d[B_IA + 33] += cp20 + u20 - v20
    d[B_IA + 13] += ap21
    d[B_IA + 16] += bb21
    d[B_IA + 26] += bb21
    d[B_IA + 34] += cp21 + u21 - v21
    d[B_IA + 14] += ap22
    d[B_IA + 17] += bb22
    d[B_IA + 32] += bb22
    d[B_IA + 35] += cp22 + u22 - v22


def _aba(dyn, q, qd, tau, qdd, scr):  # noqa: ANN001, ANN202
    """Articulated-body algorithm: q̈ (n,) rad/s² of (q rad, q̇ rad/s, τ N·m), into ``qdd``."""
    nb = dyn.shape[0] - 1
    _kinematics(dyn, q, qd, scr)
    for i in range(nb):  # IA = I, pA = v ×* I v
        row = dyn[i]
        s = scr[i]
        for k in range(36):
            s[B_IA + k] = row[D_INERTIA + k]
        vl0 = s[B_V]
        vl1 = s[B_V + 1]
        vl2 = s[B_V + 2]
        w0 = s[B_V + 3]
        w1 = s[B_V + 4]
        w2 = s[B_V + 5]
        f0 = 0.0
        f1 = 0.0
        f2 = 0.0
        n0 = 0.0
        n1 = 0.0
        n2 = 0.0
        for k in range(6):
            vk = s[B_V + k]
            f0 += row[D_INERTIA + k] * vk
            f1 += row[D_INERTIA + 6 + k] * vk
            f2 += row[D_INERTIA + 12 + k] * vk
            n0 += row[D_INERTIA + 18 + k] * vk
            n1 += row[D_INERTIA + 24 + k] * vk
            n2 += row[D_INERTIA + 30 + k] * vk
        # v ×* f = (w × F, w × N + v × F)
        s[B_PA] = w1 * f2 - w2 * f1
        s[B_PA + 1] = w2 * f0 - w0 * f2
        s[B_PA + 2] = w0 * f1 - w1 * f0
        s[B_PA + 3] = (w1 * n2 - w2 * n1) + (vl1 * f2 - vl2 * f1)
        s[B_PA + 4] = (w2 * n0 - w0 * n2) + (vl2 * f0 - vl0 * f2)
        s[B_PA + 5] = (w0 * n1 - w1 * n0) + (vl0 * f1 - vl1 * f0)
    for i in range(nb - 1, -1, -1):  # pass 2: articulated inertias, bias forces
        row = dyn[i]
        s = scr[i]
        ux = row[D_AXIS]
        uy = row[D_AXIS + 1]
        uz = row[D_AXIS + 2]
        for r in range(6):  # U = IA·S
            s[B_U + r] = (s[B_IA + 6 * r + 3] * ux + s[B_IA + 6 * r + 4] * uy
                          + s[B_IA + 6 * r + 5] * uz)
        d = ux * s[B_U + 3] + uy * s[B_U + 4] + uz * s[B_U + 5] + row[D_ARMATURE]
        uu = tau[i] - (ux * s[B_PA + 3] + uy * s[B_PA + 4] + uz * s[B_PA + 5])
        s[B_D] = d
        s[B_UU] = uu
        par = int(row[D_PARENT])
        if par >= 0:
            g = uu / d
            for r in range(6):  # Ia = IA − U Uᵀ/D (in place), pa = pA + Ia c + U u/D
                ur = s[B_U + r] / d
                for k in range(6):
                    s[B_IA + 6 * r + k] -= ur * s[B_U + k]
            for r in range(6):
                acc = 0.0
                for k in range(6):
                    acc += s[B_IA + 6 * r + k] * s[B_C + k]
                s[B_PA + r] += acc + s[B_U + r] * g
            _add_congruence(dyn, scr, i, par)
            # pA_parent += Xᵀ pa: F' = R F, N' = R N + p × F'
            pp = scr[par]
            px = row[D_P]
            py = row[D_P + 1]
            pz = row[D_P + 2]
            f0 = (s[B_ROT] * s[B_PA] + s[B_ROT + 1] * s[B_PA + 1]
                  + s[B_ROT + 2] * s[B_PA + 2])
            f1 = (s[B_ROT + 3] * s[B_PA] + s[B_ROT + 4] * s[B_PA + 1]
                  + s[B_ROT + 5] * s[B_PA + 2])
            f2 = (s[B_ROT + 6] * s[B_PA] + s[B_ROT + 7] * s[B_PA + 1]
                  + s[B_ROT + 8] * s[B_PA + 2])
            pp[B_PA] += f0
            pp[B_PA + 1] += f1
            pp[B_PA + 2] += f2
            pp[B_PA + 3] += (s[B_ROT] * s[B_PA + 3] + s[B_ROT + 1] * s[B_PA + 4]
                             + s[B_ROT + 2] * s[B_PA + 5]) + (py * f2 - pz * f1)
            pp[B_PA + 4] += (s[B_ROT + 3] * s[B_PA + 3] + s[B_ROT + 4] * s[B_PA + 4]
                             + s[B_ROT + 5] * s[B_PA + 5]) + (pz * f0 - px * f2)
            pp[B_PA + 5] += (s[B_ROT + 6] * s[B_PA + 3] + s[B_ROT + 7] * s[B_PA + 4]
                             + s[B_ROT + 8] * s[B_PA + 5]) + (px * f1 - py * f0)
    gx = dyn[nb, 0]
    gy = dyn[nb, 1]
    gz = dyn[nb, 2]
    for i in range(nb):  # pass 3: accelerations
        row = dyn[i]
        s = scr[i]
        par = int(row[D_PARENT])
        if par < 0:  # a' = X·(−g, 0) + c
            for r in range(3):
                s[B_A + r] = -(s[B_ROT + r] * gx + s[B_ROT + 3 + r] * gy
                               + s[B_ROT + 6 + r] * gz)
                s[B_A + 3 + r] = 0.0
        else:
            # parent acceleration in this frame: w' = Rᵀw, v' = Rᵀ(v − p × w)
            pa = scr[par]
            px = row[D_P]
            py = row[D_P + 1]
            pz = row[D_P + 2]
            pw0 = pa[B_A + 3]
            pw1 = pa[B_A + 4]
            pw2 = pa[B_A + 5]
            d0 = pa[B_A] - (py * pw2 - pz * pw1)
            d1 = pa[B_A + 1] - (pz * pw0 - px * pw2)
            d2 = pa[B_A + 2] - (px * pw1 - py * pw0)
            for r in range(3):
                s[B_A + r] = s[B_ROT + r] * d0 + s[B_ROT + 3 + r] * d1 + s[B_ROT + 6 + r] * d2
                s[B_A + 3 + r] = (s[B_ROT + r] * pw0 + s[B_ROT + 3 + r] * pw1
                                  + s[B_ROT + 6 + r] * pw2)
        for r in range(6):
            s[B_A + r] += s[B_C + r]
        ux = row[D_AXIS]
        uy = row[D_AXIS + 1]
        uz = row[D_AXIS + 2]
        ua = 0.0
        for r in range(6):
            ua += s[B_U + r] * s[B_A + r]
        a = (s[B_UU] - ua) / s[B_D]
        qdd[i] = a
        s[B_A + 3] += ux * a
        s[B_A + 4] += uy * a
        s[B_A + 5] += uz * a


def _mass_diagonal(dyn, q, scr, out):  # noqa: ANN001, ANN202
    """Write diag M(q) (n,) kg·m² into ``out``: composite rigid-body inertias + armature."""
    nb = dyn.shape[0] - 1
    _kinematics(dyn, q, q, scr)  # (only the rotations are used)
    for i in range(nb):
        row = dyn[i]
        s = scr[i]
        for k in range(36):
            s[B_IA + k] = row[D_INERTIA + k]
    for i in range(nb - 1, -1, -1):
        row = dyn[i]
        s = scr[i]
        ux = row[D_AXIS]
        uy = row[D_AXIS + 1]
        uz = row[D_AXIS + 2]
        m = 0.0
        for r in range(3):
            u_r = ux if r == 0 else (uy if r == 1 else uz)
            m += u_r * (s[B_IA + 6 * (r + 3) + 3] * ux + s[B_IA + 6 * (r + 3) + 4] * uy
                        + s[B_IA + 6 * (r + 3) + 5] * uz)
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
    packed_actuate(cmd, act_block, i, out, stuck, w, c, f, s)
    q = w[W_Q]
    qd = w[W_QD]
    net = w[W_TAU_NET]
    computed = 0
    qdd = out[4]
    _aba(dyn, q, qd, net, qdd, scr)
    for _ in range(substeps - 1):
        if packed_advance(qdd, stuck, have_m, out, w, c, s) < 0:
            _mass_diagonal(dyn, q, scr, w[W_MDIAG])
            computed = 1
            have_m = True
            packed_advance(qdd, stuck, True, out, w, c, s)
        qdd = scr[nb, B_QDD:B_QDD + nb]
        _aba(dyn, q, qd, net, qdd, scr)
    rc = packed_finish(qdd, stuck, have_m, out, q_meas, qd_meas, w, c, f, s)
    if rc == -1:
        _mass_diagonal(dyn, q, scr, w[W_MDIAG])
        computed = 1
        rc = packed_finish(qdd, stuck, True, out, q_meas, qd_meas, w, c, f, s)
    return computed + (2 if rc == -2 else 0)


_kinematics = _jit(_kinematics)
_add_congruence = _jit(_add_congruence)
aba = _jit(_aba)
_aba = aba
mass_diagonal = _jit(_mass_diagonal)
_mass_diagonal = mass_diagonal
fused_step = _jit(_fused_step)


def fast_entry(kernel: Any, *example: Any) -> Any:
    """
    Return ``kernel``'s compiled entry point for the argument types of ``example``.

    Calling a numba dispatcher resolves the type of every argument first (≈ 0.05–0.1 µs per
    argument, ≈ 0.8 µs of a 15-argument kernel call); the entry point compiled for one
    signature skips that and only unboxes.  It does **not** check the types: the caller must
    pass exactly the types of ``example`` (float64 C-contiguous arrays of the same ndim, bool,
    float) on every call.  Returns ``kernel`` itself (the checked dispatcher, or the plain
    Python function without numba) when no entry point can be had.
    """
    if not AVAILABLE or not isinstance(kernel, numba.core.dispatcher.Dispatcher):
        return kernel
    try:
        kernel(*example)  # compiles (or loads) the specialisation for these types
        sig = tuple(numba.typeof(a) for a in example)
        return kernel.overloads[sig].entry_point
    except Exception:  # noqa: BLE001 - an internal of numba moved: the checked call
        return kernel


def warm_up() -> None:
    """Compile (or load from the cache) the kernels once per process."""
    global _WARM
    if _WARM or not AVAILABLE:
        return
    n = 2
    q, qd, qdd = np.zeros(n), np.array([0.1, -0.1]), np.ones(n)
    stuck = np.zeros(n, dtype=bool)
    hold, tf, net, new = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    coef = np.ones((6, n))
    stick_slip_net_torque(qd, stuck, hold, coef, 50.0, np.ones(n), tf, net)
    stick_slip_advance(q, qd, qdd, 5e-4, stuck, hold, tf, coef, np.ones(n), True, new)
    z = np.zeros(n)
    actuate(qd, -np.ones(n), np.ones(n), z, True, z, z, True, np.empty(n), np.empty(n))
    sense(q, qd, True, np.ones(n), np.ones(n), True, np.zeros(n), np.zeros(n), 0.5, 2.0,
          np.empty(n), np.empty(n))
    actuate_net_torque(qd, -np.ones(n), np.ones(n), z, True, z, z, True, np.empty(n),
                       np.empty(n), qd, stuck, hold, coef, 50.0, tf, net)
    advance_net_torque(q, qd, qdd, 5e-4, stuck, hold, tf, coef, np.ones(n), True, new, True,
                       50.0, np.ones(n), net)
    out = np.zeros((4, n))
    advance_finish(q, qd, qdd, 5e-4, stuck, hold, tf, coef, np.ones(n), True, new, 1e4, 1e6,
                   out, np.zeros(n), np.zeros(n), True, True, np.ones(n), np.ones(n), True,
                   np.zeros(n), np.zeros(n), 0.5, 2.0, True, np.ones(n), np.zeros(n), np.zeros(n))
    w, c = np.zeros((W_ROWS, n)), np.ones((C_ROWS, n))
    f, sc = np.ones(5, dtype=bool), np.array([5e-4, 50.0, 1e4, 1e6, 0.5, 2.0])
    packed_actuate(qd, np.zeros((3, n)), 1, out, stuck, w, c, f, sc)
    packed_advance(qdd, stuck, True, out, w, c, sc)
    packed_finish(qdd, stuck, True, out, np.zeros(n), np.zeros(n), w, c, f, sc)
    _WARM = True


def warm_up_dynamics() -> None:
    """Compile (or load from the cache) the dynamics' kernels once per process (one joint)."""
    global _WARM_DYNAMICS
    if _WARM_DYNAMICS or not AVAILABLE:
        return
    warm_up()
    n = 1
    dyn = np.zeros((2, D_COLS))
    dyn[0, D_R:D_R + 9] = np.eye(3).reshape(9)
    dyn[0, D_AXIS + 2] = 1.0
    dyn[0, D_INERTIA:D_INERTIA + 36] = np.eye(6).reshape(36)
    dyn[0, D_PARENT] = -1.0
    scr = np.zeros((2, B_COLS))
    z = np.zeros(n)
    aba(dyn, z, z, z, np.empty(n), scr)
    mass_diagonal(dyn, z, scr, np.empty(n))
    _WARM_DYNAMICS = True
