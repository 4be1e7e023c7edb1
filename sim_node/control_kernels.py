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
Compiled (numba) kernel of the controller's per-step law (``ControllerComponent.update``).

τ = τ_ff + Kp·e + Kd·ė with e = q_d − q, ė = q̇_d − q̇, clamped to the effort limits: the same
IEEE operations in the same order as the numpy expressions of the component (no fast-math, so
no FMA contraction), so the commands are bit for bit equal (``test/test_loop_fast_paths.py``).
NaN propagates through the clamp as it does through ``np.maximum``/``np.minimum`` (the
component then refuses the command).  ``AVAILABLE`` is False without numba; the component then
runs the numpy expressions.
"""

from __future__ import annotations

import numpy as np
from sim_node.plant_kernels import _jit, AVAILABLE

__all__ = ['AVAILABLE', 'pd_command', 'warm_up']

_WARM = False


@_jit
def pd_command(q_table: np.ndarray, qd_table: np.ndarray, i: int, q: np.ndarray,
               qd: np.ndarray, kp: np.ndarray, kd: np.ndarray, tau_ff: np.ndarray,
               use_ff: bool, lower: np.ndarray, upper: np.ndarray, error: np.ndarray,
               tau: np.ndarray) -> float:
    """
    Write e = q_d − q (n,) rad into ``error`` and the clamped PD(+FF) torque (n,) N·m into ``tau``.

    ``q_table``, ``qd_table`` (N, n): desired positions rad and velocities rad/s, row ``i`` is
    now; ``q``, ``qd`` (n,) measured; gains ``kp`` N·m/rad, ``kd`` N·m·s/rad; ``tau_ff`` (n,)
    N·m added when ``use_ff``; ``lower`` <= τ <= ``upper`` (n,) N·m.  Returns Σ|τ_j| N·m
    (NaN or inf when an entry is), for the caller's finiteness test.
    """
    total = 0.0
    for j in range(q.shape[0]):
        e = q_table[i, j] - q[j]
        ed = qd_table[i, j] - qd[j]
        fb = kp[j] * e + kd[j] * ed
        t = tau_ff[j] + fb if use_ff else fb
        if t < lower[j]:  # np.maximum / np.minimum, NaN kept
            t = lower[j]
        if t > upper[j]:
            t = upper[j]
        error[j] = e
        tau[j] = t
        total += abs(t)
    return total


def warm_up() -> None:
    """Compile (or load from the cache) the kernel once per process."""
    global _WARM
    if _WARM or not AVAILABLE:
        return
    z = np.zeros(2)
    table = np.zeros((1, 2))
    table.flags.writeable = False  # (the trajectory tables and the stored joint states are
    ro = np.zeros(2)               # read-only arrays)
    ro.flags.writeable = False
    pd_command(table, table, 0, ro, ro, z, z, z, True, -np.ones(2), np.ones(2), np.empty(2),
               np.empty(2))
    _WARM = True
