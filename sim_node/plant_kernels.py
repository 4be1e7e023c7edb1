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
Compiled (numba) kernels of the stick-slip substep of `PumaSimulator` (everything but the ABA).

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
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

try:  # numba is a declared dependency, but the plant must work without it
    import numba
except ImportError:  # pragma: no cover - exercised only where numba is missing
    numba = None

AVAILABLE = numba is not None
_WARM = False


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
