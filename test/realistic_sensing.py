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
Realistic sensing synthesised around the ideal Puma 560 plant, for tests and benchmarks.

The plant (``sim_node.simulator.PumaSimulator``, no friction, step ``h``) tracks a smooth motion
with a computed-torque law on its TRUE state, so the command is a smooth torque; the plant
applies command + white torque noise (std ``torque_noise`` N·m per step).  The messages carry
what a drive reports: positions quantised to 2π/(counts·|G_j|) rad, velocity = backward
difference of the quantised positions through a first-order low-pass (``velocity_cutoff`` Hz),
effort = the command of the last step (not the applied torque).  Messages are published at
irregular intervals (1 to 3 plant steps) and a fraction ``drop`` of them is lost.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sim_node.puma560 import build_model, default_puma560, RigidBodyDynamics
from sim_node.simulator import PumaSimulator


@dataclass
class Stream:
    """Messages (stamps_ns (M,), q, qd, effort (M, n)) and the plant's truth per step."""

    stamps_ns: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    effort: np.ndarray
    t: np.ndarray          # (K + 1,) s, plant step times
    q_true: np.ndarray     # (K + 1, n) rad
    qd_true: np.ndarray    # (K + 1, n) rad/s
    qdd_true: np.ndarray   # (K, n) rad/s², acceleration over step k (t_k, t_{k+1}]
    tau_applied: np.ndarray  # (K, n) N·m
    command: np.ndarray      # (K, n) N·m
    quantum: np.ndarray      # (n,) rad
    dynamics: RigidBodyDynamics

    def truth_at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return the true q, qd (interpolated) and qdd (step containing t) at time t, s."""
        k = int(np.clip(np.searchsorted(self.t, t) - 1, 0, len(self.t) - 2))
        f = (t - self.t[k]) / (self.t[k + 1] - self.t[k])
        q = (1 - f) * self.q_true[k] + f * self.q_true[k + 1]
        qd = (1 - f) * self.qd_true[k] + f * self.qd_true[k + 1]
        return q, qd, self.qdd_true[k]


def reference(t: np.ndarray, q0: np.ndarray, amp: np.ndarray, freq: np.ndarray):
    """Smooth joint motion q0 + A sin(2π f t): q, qd, qdd (N, n)."""
    w = 2 * np.pi * freq
    ph = np.outer(t, w)
    return q0 + amp * np.sin(ph), amp * w * np.cos(ph), -amp * w**2 * np.sin(ph)


def realistic_stream(
    duration: float = 2.0,
    h: float = 5e-4,
    torque_noise: float = 0.5,
    counts: int = 1000,
    velocity_cutoff: float = 150.0,
    drop: float = 0.1,
    seed: int = 0,
    amplitude: float = 0.4,
    ideal_sensing: bool = False,
    speed: float = 1.0,
) -> Stream:
    """
    Run the plant for ``duration`` s and return the messages and the truth (see module).

    ``ideal_sensing``: every step is published with the true q, qd and the applied torque as
    effort (only the torque noise remains: the per-step jitter of the applied torque).
    ``speed`` scales the frequencies of the motion (0.31–0.61 Hz at 1) and divides its amplitude
    (0.4 rad at 1, ``amplitude``) by the same factor, so that velocities stay comparable.
    """
    rng = np.random.default_rng(seed)
    params = default_puma560()
    model = build_model(params)
    n = model.nv
    dyn = RigidBodyDynamics(model)
    sim = PumaSimulator(model, None, dt=h, substeps=1, effort_limits=np.full(n, np.inf))
    q0 = np.array([0.0, -0.6, 0.4, 0.0, 0.5, 0.0])
    amp = amplitude / speed * np.array([1.0, 0.6, 0.8, 1.2, 1.0, 1.5])
    freq = speed * np.array([0.31, 0.43, 0.37, 0.53, 0.47, 0.61])
    K = int(round(duration / h))
    t = np.arange(K + 1) * h
    qr, qdr, qddr = reference(t, q0, amp, freq)
    sim.reset(qr[0], qdr[0])
    quantum = 2 * np.pi / (counts * np.abs(params.gear_ratios))
    qt, qdt = np.zeros((K + 1, n)), np.zeros((K + 1, n))
    qt[0], qdt[0] = qr[0], qdr[0]
    acc, applied, cmds = np.zeros((K, n)), np.zeros((K, n)), np.zeros((K, n))
    kp, kd = 400.0, 40.0
    for k in range(K):
        st = sim.state
        cmd = dyn.rnea(st.q, st.qd, qddr[k] + kp * (qr[k] - st.q) + kd * (qdr[k] - st.qd))
        tau = cmd + torque_noise * rng.standard_normal(n)
        new = sim.step(tau)
        qt[k + 1], qdt[k + 1] = new.q, new.qd
        acc[k], applied[k], cmds[k] = new.qdd_true, new.tau_applied, cmd
    if ideal_sensing:
        steps = np.arange(1, K + 1)
        return Stream(
            stamps_ns=np.round(t[steps] * 1e9).astype(np.int64), q=qt[steps], qd=qdt[steps],
            effort=applied[steps - 1], t=t, q_true=qt, qd_true=qdt, qdd_true=acc,
            tau_applied=applied, command=cmds, quantum=np.zeros(n), dynamics=dyn)
    qq = np.round(qt / quantum) * quantum
    v_raw = np.vstack([np.zeros((1, n)), np.diff(qq, axis=0) / h])
    v_raw[0] = qdr[0]
    alpha = 1.0 - np.exp(-2 * np.pi * velocity_cutoff * h)
    vf = np.empty_like(v_raw)
    vf[0] = v_raw[0]
    for k in range(1, K + 1):
        vf[k] = vf[k - 1] + alpha * (v_raw[k] - vf[k - 1])
    steps = np.cumsum(rng.integers(1, 4, size=K))
    steps = steps[steps <= K]
    steps = steps[rng.random(steps.size) >= drop]
    return Stream(
        stamps_ns=np.round(t[steps] * 1e9).astype(np.int64), q=qq[steps], qd=vf[steps],
        effort=cmds[steps - 1], t=t, q_true=qt, qd_true=qdt, qdd_true=acc, tau_applied=applied,
        command=cmds, quantum=quantum, dynamics=dyn)
