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
Logs of robots other than the Puma for the replay tests, simulated with pinocchio.

``chain_urdf`` writes a serial arm of revolute joints (the URDFs in ``test/data/`` come from it:
``python test/robot_logs.py`` regenerates them). ``simulate`` runs such an arm at 1 kHz under a
PD law around sums of sines plus the true gravity torque, integrating ``aba`` with RK4 over each
1 ms step with the torque held constant, and returns what its ``/joint_states`` carry: position
rad, velocity rad/s and the effort applied over the step that ended at the stamp (N·m), as the
conventions and the plant do. ``write_joint_states`` records such data to MCAP.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from inverse_dynamics_learner import ros_messages as rm
from inverse_dynamics_learner.recording import McapRecorder
import numpy as np

DATA = Path(__file__).resolve().parent / 'data'
ARM3 = DATA / 'arm3.urdf'
ARM3_APRIORI = DATA / 'arm3_apriori.urdf'
ARM7 = DATA / 'arm7.urdf'
#: The reference repeats every 1 / PERIODIC_HZ = 4 s (its sines are harmonics of 0.25 Hz).
PERIODIC_HZ = 0.25


def chain_urdf(name: str, joint_names: list[str], masses: list[float], lengths: list[float],
               axes: list[str]) -> str:
    """Return the URDF of a serial arm; link i: ``masses[i]`` kg, ``lengths[i]`` m long."""
    parts = [f'<?xml version="1.0"?>\n<robot name="{name}">', '  <link name="base"/>']
    parent = 'base'
    offset = 0.1
    for i, (jn, m, length, axis) in enumerate(zip(joint_names, masses, lengths, axes,
                                                  strict=True)):
        link = f'link_{i + 1}'
        ixx = m * length**2 / 12 + m * 0.03**2 / 4
        izz = m * 0.03**2 / 2
        xyz = {'x': '1 0 0', 'y': '0 1 0', 'z': '0 0 1'}[axis]
        parts += [
            f'  <joint name="{jn}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="{link}"/>',
            f'    <origin xyz="0 0 {offset:.4f}" rpy="0 0 0"/>',
            f'    <axis xyz="{xyz}"/>',
            '    <limit lower="-3.14" upper="3.14" effort="200" velocity="5"/>',
            '    <dynamics damping="0.0" friction="0.0"/>',
            '  </joint>',
            f'  <link name="{link}">',
            '    <inertial>',
            f'      <origin xyz="0.02 0.01 {length / 2:.4f}" rpy="0 0 0"/>',
            f'      <mass value="{m:.4f}"/>',
            f'      <inertia ixx="{ixx:.6f}" ixy="0" ixz="0" iyy="{ixx:.6f}" iyz="0" '
            f'izz="{izz:.6f}"/>',
            '    </inertial>',
            '  </link>',
        ]
        parent, offset = link, length
    parts.append('</robot>\n')
    return '\n'.join(parts)


def write_urdfs() -> None:
    """Write test/data/arm3.urdf, arm3_apriori.urdf (masses +25 %, -20 %, +30 %), arm7.urdf."""
    names3 = ['shoulder', 'elbow', 'wrist']
    masses3, lengths3, axes3 = [3.0, 2.0, 1.0], [0.4, 0.35, 0.2], ['z', 'y', 'y']
    DATA.mkdir(exist_ok=True)
    ARM3.write_text(chain_urdf('arm3', names3, masses3, lengths3, axes3))
    wrong = [m * f for m, f in zip(masses3, [1.25, 0.8, 1.3], strict=True)]
    ARM3_APRIORI.write_text(chain_urdf('arm3_apriori', names3, wrong, lengths3, axes3))
    names7 = [f'arm_joint_{i + 1}' for i in range(7)]
    ARM7.write_text(chain_urdf('arm7', names7, [4.0, 3.5, 2.5, 2.0, 1.2, 0.8, 0.4],
                               [0.3, 0.3, 0.3, 0.25, 0.2, 0.1, 0.08],
                               ['z', 'y', 'z', 'y', 'z', 'y', 'z']))


def simulate(urdf: str | Path, duration_s: float, seed: int = 0, dt: float = 1e-3
             ) -> dict[str, np.ndarray]:
    """
    Simulate the arm of ``urdf`` for ``duration_s`` s at steps of ``dt`` s.

    Returns {'t_ns' (K,), 'q', 'qd' (K, n) rad, rad/s, 'effort' (K, n) N·m applied over the
    step ending at t, 'qdd' (K, n) rad/s² the true acceleration at the end of the step} with
    K = duration_s / dt states after the initial one.
    """
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    n = model.nv
    rng = np.random.default_rng(seed)
    amp = rng.uniform(0.3, 0.8, (3, n))
    freq = PERIODIC_HZ * rng.integers(1, 4, (3, n))  # a repeating task: period 4 s
    phase = rng.uniform(0, 2 * np.pi, (3, n))
    kp, kd = 60.0, 12.0

    def reference(t: float) -> tuple[np.ndarray, np.ndarray]:
        w = 2 * np.pi * freq
        return (np.sum(amp * np.sin(w * t + phase), axis=0),
                np.sum(amp * w * np.cos(w * t + phase), axis=0))

    def accel(q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return np.array(pin.aba(model, data, q, qd, tau))

    q, qd = reference(0.0)
    steps = int(round(duration_s / dt))
    out = {k: np.empty((steps, n)) for k in ('q', 'qd', 'effort', 'qdd')}
    mass = np.diag(pin.crba(model, data, q))
    for k in range(steps):
        t = k * dt
        qr, qdr = reference(t)
        gravity = np.array(pin.computeGeneralizedGravity(model, data, q))
        if k % 50 == 0:
            mass = np.diag(pin.crba(model, data, q)).copy()
        tau = gravity + mass * (kp * (qr - q) + kd * (qdr - qd))
        k1q, k1v = qd, accel(q, qd, tau)
        k2q, k2v = qd + dt / 2 * k1v, accel(q + dt / 2 * k1q, qd + dt / 2 * k1v, tau)
        k3q, k3v = qd + dt / 2 * k2v, accel(q + dt / 2 * k2q, qd + dt / 2 * k2v, tau)
        k4q, k4v = qd + dt * k3v, accel(q + dt * k3q, qd + dt * k3v, tau)
        q = q + dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        qd = qd + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        out['q'][k], out['qd'][k], out['effort'][k] = q, qd, tau
        out['qdd'][k] = accel(q, qd, tau)
    out['t_ns'] = np.arange(1, steps + 1, dtype=np.int64) * int(round(dt * 1e9))
    return out


def true_torque(urdf: str | Path, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
                ) -> np.ndarray:
    """Return the inverse dynamics (RNEA) of the arm of ``urdf`` at (N, n) states, (N, n) N·m."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    rows = zip(q, qd, qdd, strict=True)
    return np.vstack([pin.rnea(model, data, a, b, c) for a, b, c in rows])


def write_joint_states(path: str | Path, streams: dict[str, tuple[list[str], dict]],
                       trailing_bytes: dict[str, bytes] | None = None,
                       empty_effort: tuple[str, ...] = (), time_offset_ns: int = 0) -> Path:
    """
    Record JointState topics to one MCAP: ``streams`` maps topic -> (joint names, simulate()).

    Messages are interleaved in time order; ``trailing_bytes[topic]`` is appended after the CDR
    content of every message of that topic; the topics in ``empty_effort`` carry no effort.
    """
    trailing = trailing_bytes or {}
    topics = dict.fromkeys(streams, (rm.JOINT_STATE, 'sensor_data'))
    events = sorted((int(sim['t_ns'][k]) + time_offset_ns, topic, k)
                    for topic, (_names, sim) in streams.items()
                    for k in range(len(sim['t_ns'])))
    with McapRecorder(path, topics) as rec:
        for t, topic, k in events:
            names, sim = streams[topic]
            msg = rm.joint_state(t, names, sim['q'][k], sim['qd'][k], sim['effort'][k])
            if topic in empty_effort:
                msg = dataclasses.replace(msg, effort=np.zeros(0))
            if topic in trailing:
                rec.write_serialized(topic, rm.serialize_cdr(msg, rm.JOINT_STATE)
                                     + trailing[topic], t)
            else:
                rec.write(topic, msg, t)
    return Path(path)


ARMS = ('left_arm', 'right_arm')
GRIPPERS = ('left_gripper', 'right_gripper')


def seven_joint_bag(path: str | Path, duration_s: float = 30.0) -> dict[str, Any]:
    """
    Write a two-arm robot's log as ``ros2 bag record`` would hold it (one MCAP file).

    Four JointState topics at 1 kHz: ``/robot/left_arm/joint_states`` and
    ``/robot/right_arm/joint_states`` (7 joints ``<arm>_joint_1..7`` each: the arm7 URDF
    simulated with seeds 1 and 2; every right-arm message carries 8 bytes after its CDR
    content, which rosbags refuses and mcap_ros2 decodes), ``/robot/<side>_gripper/joint_states``
    (one finger joint each, no effort). Returns {topic: (names, simulate() data)}.
    """
    streams: dict[str, Any] = {}
    for seed, arm in enumerate(ARMS, start=1):
        names = [f'{arm}_joint_{i + 1}' for i in range(7)]
        streams[f'/robot/{arm}/joint_states'] = (names, simulate(ARM7, duration_s, seed=seed))
    for gripper, arm in zip(GRIPPERS, ARMS, strict=True):
        sim = streams[f'/robot/{arm}/joint_states'][1]
        finger = {k: (v[:, :1] if v.ndim == 2 else v) for k, v in sim.items()}
        streams[f'/robot/{gripper}/joint_states'] = ([f'{gripper}_finger'], finger)
    write_joint_states(path, streams,
                       trailing_bytes={'/robot/right_arm/joint_states': bytes(8)},
                       empty_effort=tuple(f'/robot/{g}/joint_states' for g in GRIPPERS))
    return streams


if __name__ == '__main__':
    import sys

    write_urdfs()
    if len(sys.argv) > 1:  # python test/robot_logs.py BAG.mcap: the docs' two-arm example log
        seven_joint_bag(sys.argv[1])
