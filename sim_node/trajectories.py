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
Reference trajectories: the task-space 'asterisk', its inverse kinematics, and sums of sines.

`AsteriskTrajectory` is a star of ``n_rays`` straight strokes of length ``ray_length`` from a
centre point, in the plane perpendicular to the tool axis, with the tool orientation held.
Each stroke goes out and back in ``stroke_duration`` seconds along s(τ) = L·sin⁴(πτ),
τ ∈ [0, 1]: position, velocity, acceleration and jerk are zero at the centre, so strokes join
C³-smoothly and the trajectory starts at rest. Peak tool speed 4.08·L/T, peak acceleration
4π²·L/T² (at the tip).

`inverse_kinematics` samples a task trajectory on a fixed grid over one period and solves full-pose
Newton IK per sample (warm-started), then q̇ = J⁻¹ẋ and q̈ = J⁻¹(ẍ − J̇q̇), with J̇q̇ Pinocchio's
classical frame acceleration at q̈ = 0 (frame LOCAL_WORLD_ALIGNED). The result is a periodic
`JointTrajectory` with O(1) lookup.

Example::

    model = build_model(default_puma560())
    traj = asterisk_joint_trajectory(model)        # defaults: 8 rays, 0.10 m, 0.8 s strokes
    q, qd, qdd = traj.sample(0.1234)               # (6,) each: rad, rad/s, rad/s²
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math

import numpy as np
import pinocchio as pin
from sim_node.puma560 import QN, TOOL_FRAME, wrap_to_limits

__all__ = [
    'AsteriskTrajectory',
    'JointTrajectory',
    'SumOfSinesTrajectory',
    'TaskSpaceSamples',
    'TrajectoryError',
    'asterisk_joint_trajectory',
    'heldout_joint_trajectory',
    'inverse_kinematics',
]

DEFAULT_STROKE_DURATION = 0.8
DEFAULT_RAY_LENGTH = 0.10
DEFAULT_N_RAYS = 8


class TrajectoryError(ValueError):
    """Raised when a trajectory violates joint limits, nears a singularity or IK fails."""


def _finite_positive(name: str, value: float) -> float:
    """Return ``value`` as a finite float > 0 or raise ValueError naming it."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a number > 0, got {value!r}') from None
    if not math.isfinite(x) or x <= 0.0:
        raise ValueError(f'{name} must be finite and > 0, got {x}')
    return x


def _finite_array(name: str, value: object, shape: tuple[int, ...]) -> np.ndarray:
    """Return a finite float copy of ``value`` with ``shape`` or raise ValueError naming it."""
    arr = np.array(value, dtype=float)
    if arr.shape != shape:
        raise ValueError(f'{name} must have shape {shape}, got {arr.shape}')
    if not np.all(np.isfinite(arr)):
        raise ValueError(f'{name} must be finite')
    return arr


def _grid_size(period: float, dt: float) -> int:
    """Return N = period/dt, which must be an integer (to 1e-9 relative)."""
    n = round(period / dt)
    if n < 2 or abs(n * dt - period) > 1e-9 * period:
        raise ValueError(f'period {period} s must be an integer multiple (>= 2) of dt {dt} s')
    return n


@dataclass(frozen=True, eq=False)
class TaskSpaceSamples:
    """
    Task-space samples of a trajectory on its time grid (for plotting and checks).

    Attributes
    ----------
    times
        (N,) s.
    position, velocity, acceleration
        tool-frame origin in the world, (N, 3) m, m/s, m/s².
    rotation
        the held tool orientation, (3, 3).

    """

    times: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    rotation: np.ndarray


class AsteriskTrajectory:
    """
    Task-space asterisk: ``n_rays`` out-and-back strokes from ``centre``, orientation held.

    Parameters
    ----------
    centre
        star centre in the world frame, (3,) m.
    rotation
        tool orientation held throughout, (3, 3) rotation matrix; the strokes lie in the
        plane spanned by its first two columns (perpendicular to the tool z axis).
    n_rays
        number of strokes, >= 1; ray k points at angle 2πk/n_rays from the tool x axis.
    ray_length
        stroke length L (m), > 0.
    stroke_duration
        time T for one out-and-back stroke (s), > 0.

    """

    def __init__(
        self,
        centre: np.ndarray,
        rotation: np.ndarray,
        n_rays: int = DEFAULT_N_RAYS,
        ray_length: float = DEFAULT_RAY_LENGTH,
        stroke_duration: float = DEFAULT_STROKE_DURATION,
    ) -> None:
        """Validate the geometry and timing (raises ValueError naming the argument)."""
        self.centre = _finite_array('centre', centre, (3,))
        rot = _finite_array('rotation', rotation, (3, 3))
        if not np.allclose(rot.T @ rot, np.eye(3), atol=1e-9) or np.linalg.det(rot) < 0:
            raise ValueError('rotation must be a proper rotation matrix (3, 3)')
        if isinstance(n_rays, bool) or not isinstance(n_rays, int | np.integer) or n_rays < 1:
            raise ValueError(f'n_rays must be an int >= 1, got {n_rays!r}')
        self.rotation = rot
        self.n_rays = int(n_rays)
        self.ray_length = _finite_positive('ray_length', ray_length)
        self.stroke_duration = _finite_positive('stroke_duration', stroke_duration)
        angles = 2.0 * math.pi * np.arange(self.n_rays) / self.n_rays
        self.directions = np.cos(angles)[:, None] * rot[:, 0] + np.sin(angles)[:, None] * rot[:, 1]

    @classmethod
    def from_pose(
        cls,
        model: pin.Model,
        q: np.ndarray = QN,
        frame: str = TOOL_FRAME,
        **kwargs: float,
    ) -> AsteriskTrajectory:
        """Centre the asterisk on ``frame``'s pose at joint configuration ``q`` (rad)."""
        if not model.existFrame(frame):
            raise ValueError(f'frame {frame!r} does not exist in the model')
        q = _finite_array('q', q, (model.nq,))
        data = model.createData()
        pin.framesForwardKinematics(model, data, q)
        pose = data.oMf[model.getFrameId(frame)]
        return cls(pose.translation.copy(), pose.rotation.copy(), **kwargs)

    @property
    def period(self) -> float:
        """Duration of the whole star, n_rays · stroke_duration (s)."""
        return self.n_rays * self.stroke_duration

    @property
    def peak_speed(self) -> float:
        """Peak tool speed (m/s): 4.08·L/T (the max of 4π sin³ cos is 3√3π/4)."""
        return 3.0 * math.sqrt(3.0) * math.pi / 4.0 * self.ray_length / self.stroke_duration

    @property
    def peak_acceleration(self) -> float:
        """Peak tool acceleration (m/s²): 4π²·L/T², reached at the tip of each ray."""
        return 4.0 * math.pi**2 * self.ray_length / self.stroke_duration**2

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tool position (m), velocity (m/s), acceleration (m/s²) at time ``t`` s, (3,) each."""
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f't must be finite, got {t}')
        T = self.stroke_duration
        k_abs = math.floor(t / T)
        tau = t / T - k_abs
        if tau >= 1.0:  # rounding guard
            k_abs, tau = k_abs + 1, 0.0
        direction = self.directions[k_abs % self.n_rays]
        L = self.ray_length
        s, c = math.sin(math.pi * tau), math.cos(math.pi * tau)
        pos = L * s**4
        vel = 4.0 * math.pi * L * s**3 * c / T
        acc = 4.0 * math.pi**2 * L * (3.0 * s**2 * c**2 - s**4) / T**2
        return self.centre + pos * direction, vel * direction, acc * direction


class JointTrajectory:
    """
    Periodic joint trajectory on a fixed time grid with O(1) lookup.

    Parameters
    ----------
    q, qd, qdd
        samples at times k·dt, k = 0 … N−1, (N, n) each (rad, rad/s, rad/s²); the
        trajectory repeats with period N·dt (sample N equals sample 0).
    dt
        grid step (s).
    task_space
        optional task-space samples on the same grid (for plotting).

    """

    def __init__(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        qdd: np.ndarray,
        dt: float,
        task_space: TaskSpaceSamples | None = None,
    ) -> None:
        """Store read-only copies of the samples (raises ValueError on shape mismatch / NaN)."""
        q = np.array(q, dtype=float)
        if q.ndim != 2 or q.shape[0] < 2 or q.shape[1] < 1:
            raise ValueError(f'q must have shape (N >= 2, n), got {q.shape}')
        qd = _finite_array('qd', qd, q.shape)
        qdd = _finite_array('qdd', qdd, q.shape)
        if not np.all(np.isfinite(q)):
            raise ValueError('q must be finite')
        self.dt = _finite_positive('dt', dt)
        for arr in (q, qd, qdd):
            arr.setflags(write=False)
        self.q, self.qd, self.qdd = q, qd, qdd
        self.n_samples, self.n_joints = q.shape
        self.task_space = task_space

    @property
    def period(self) -> float:
        """Period N·dt (s)."""
        return self.n_samples * self.dt

    @property
    def times(self) -> np.ndarray:
        """Grid times k·dt, (N,) s."""
        return np.arange(self.n_samples) * self.dt

    def sample_index(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Grid sample k (taken modulo N): read-only (n,) views of q, q̇, q̈."""
        i = int(k) % self.n_samples
        return self.q[i], self.qd[i], self.qdd[i]

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        (q, q̇, q̈) at time ``t`` s (periodic), (n,) each; quintic Hermite between grid points.

        Exact (the grid values) at t = k·dt; between grid points the interpolant matches q, q̇, q̈
        at both ends (error O(dt⁶) in q).
        """
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f't must be finite, got {t}')
        x = t / self.dt
        k = math.floor(x)
        u = x - k
        if u < 1e-9 or u > 1.0 - 1e-9:
            return self.sample_index(round(x))
        i0 = k % self.n_samples
        i1 = (i0 + 1) % self.n_samples
        h = self.dt
        p0, v0, a0 = self.q[i0], self.qd[i0] * h, self.qdd[i0] * h * h
        p1, v1, a1 = self.q[i1], self.qd[i1] * h, self.qdd[i1] * h * h
        u2, u3 = u * u, u * u * u
        u4, u5 = u3 * u, u3 * u2
        b = (1 - 10 * u3 + 15 * u4 - 6 * u5, u - 6 * u3 + 8 * u4 - 3 * u5,
             0.5 * u2 - 1.5 * u3 + 1.5 * u4 - 0.5 * u5, 10 * u3 - 15 * u4 + 6 * u5,
             -4 * u3 + 7 * u4 - 3 * u5, 0.5 * u3 - u4 + 0.5 * u5)
        db = (-30 * u2 + 60 * u3 - 30 * u4, 1 - 18 * u2 + 32 * u3 - 15 * u4,
              u - 4.5 * u2 + 6 * u3 - 2.5 * u4, 30 * u2 - 60 * u3 + 30 * u4,
              -12 * u2 + 28 * u3 - 15 * u4, 1.5 * u2 - 4 * u3 + 2.5 * u4)
        ddb = (-60 * u + 180 * u2 - 120 * u3, -36 * u + 96 * u2 - 60 * u3,
               1 - 9 * u + 18 * u2 - 10 * u3, 60 * u - 180 * u2 + 120 * u3,
               -24 * u + 84 * u2 - 60 * u3, 3 * u - 12 * u2 + 10 * u3)
        pts = (p0, v0, a0, p1, v1, a1)
        q = sum(c * p for c, p in zip(b, pts, strict=True))
        qd = sum(c * p for c, p in zip(db, pts, strict=True)) / h
        qdd = sum(c * p for c, p in zip(ddb, pts, strict=True)) / (h * h)
        return q, qd, qdd

    def peak_abs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-joint max |q − q(0)| (rad), max |q̇| (rad/s), max |q̈| (rad/s²), (n,) each."""
        return (np.abs(self.q - self.q[0]).max(axis=0), np.abs(self.qd).max(axis=0),
                np.abs(self.qdd).max(axis=0))


def _solve_pose(
    model: pin.Model,
    data: pin.Data,
    fid: int,
    target: pin.SE3,
    q0: np.ndarray,
    tol: float,
    max_iterations: int,
) -> np.ndarray | None:
    """Newton iterations on log6(target⁻¹·pose) from ``q0``; return q or None if no convergence."""
    q = q0.copy()
    for _ in range(max_iterations):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, fid)
        delta = target.actInv(data.oMf[fid])
        err = pin.log6(delta).vector
        if float(np.linalg.norm(err)) < tol:
            return q
        J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL)
        Jl = pin.Jlog6(delta) @ J
        try:
            dq = np.linalg.solve(Jl, -err)
        except np.linalg.LinAlgError:
            lam = 1e-6
            dq = -Jl.T @ np.linalg.solve(Jl @ Jl.T + lam * np.eye(6), err)
        step = float(np.max(np.abs(dq)))
        if step > 0.5:  # limit the Newton step (rad)
            dq *= 0.5 / step
        q = q + dq
    return None


def inverse_kinematics(
    model: pin.Model,
    task: AsteriskTrajectory,
    q_init: np.ndarray,
    frame: str = TOOL_FRAME,
    dt: float = 1e-3,
    tol: float = 1e-12,
    max_iterations: int = 50,
    limit_margin: float = 0.0,
    min_singular_value: float = 0.02,
    velocity_limits: np.ndarray | None = None,
) -> JointTrajectory:
    """
    Convert one period of a task trajectory into a periodic `JointTrajectory` on a dt grid.

    Solves full-pose IK (position and the task's held orientation) at t = k·dt, k = 0 … N−1,
    warm-starting from the previous sample (the first from ``q_init``, which should be near the
    pose at t = 0, e.g. the pose the task was centred on). Raises `TrajectoryError` naming the time
    and joint if IK does not converge, a sample leaves [lower + margin, upper − margin] (rad),
    the smallest singular value of the 6×6 Jacobian drops below ``min_singular_value``, or
    (when given) |q̇| exceeds ``velocity_limits`` (n,) rad/s.
    """
    if model.nv != 6 or model.nq != 6:
        raise ValueError(f'model must have 6 revolute joints for 6-D pose IK, got nv={model.nv}')
    if not model.existFrame(frame):
        raise ValueError(f'frame {frame!r} does not exist in the model')
    q = _finite_array('q_init', q_init, (6,))
    dt = _finite_positive('dt', dt)
    tol = _finite_positive('tol', tol)
    n_samples = _grid_size(task.period, dt)
    if limit_margin < 0 or not math.isfinite(limit_margin):
        raise ValueError(f'limit_margin must be finite and >= 0 rad, got {limit_margin}')
    vlim = None if velocity_limits is None else _finite_array(
        'velocity_limits', velocity_limits, (6,))
    lower = np.array(model.lowerPositionLimit) + limit_margin
    upper = np.array(model.upperPositionLimit) - limit_margin
    data = model.createData()
    fid = model.getFrameId(frame)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    zero = np.zeros(6)
    Q = np.empty((n_samples, 6))
    QD = np.empty((n_samples, 6))
    QDD = np.empty((n_samples, 6))
    P = np.empty((n_samples, 3))
    V = np.empty((n_samples, 3))
    A = np.empty((n_samples, 3))
    twist = np.zeros(6)
    acc = np.zeros(6)
    for k in range(n_samples):
        t = k * dt
        p, v, a = task.sample(t)
        P[k], V[k], A[k] = p, v, a
        target = pin.SE3(task.rotation, p)
        q_sol = _solve_pose(model, data, fid, target, q, tol, max_iterations)
        if q_sol is None:
            raise TrajectoryError(f'IK did not converge at t={t:.4f} s (sample {k}), '
                                  f'target position {p.tolist()} m')
        q = q_sol
        bad = np.flatnonzero((q < lower) | (q > upper))
        if bad.size:
            j = int(bad[0])
            raise TrajectoryError(
                f'joint_{j + 1} leaves its limits at t={t:.4f} s: q={q[j]:.4f} rad, allowed '
                f'[{lower[j]:.4f}, {upper[j]:.4f}] rad (margin {limit_margin} rad)'
            )
        J = pin.computeFrameJacobian(model, data, q, fid, lwa)
        sigma_min = float(np.linalg.svd(J, compute_uv=False)[-1])
        if sigma_min < min_singular_value:
            raise TrajectoryError(
                f'trajectory nears a singularity at t={t:.4f} s: smallest Jacobian singular '
                f'value {sigma_min:.3g} < {min_singular_value} (q={np.round(q, 4).tolist()})'
            )
        twist[:3] = v
        qd = np.linalg.solve(J, twist)
        pin.forwardKinematics(model, data, q, qd, zero)
        jdot_qd = pin.getFrameClassicalAcceleration(model, data, fid, lwa).vector
        acc[:3] = a
        qdd = np.linalg.solve(J, acc - jdot_qd)
        if vlim is not None:
            bad = np.flatnonzero(np.abs(qd) > vlim)
            if bad.size:
                j = int(bad[0])
                raise TrajectoryError(f'joint_{j + 1} exceeds its velocity limit at '
                                      f't={t:.4f} s: |qd|={abs(qd[j]):.3f} > {vlim[j]} rad/s')
        Q[k], QD[k], QDD[k] = q, qd, qdd
    task_samples = TaskSpaceSamples(np.arange(n_samples) * dt, P, V, A, task.rotation.copy())
    for arr in (P, V, A):
        arr.setflags(write=False)
    return JointTrajectory(Q, QD, QDD, dt, task_samples)


def asterisk_joint_trajectory(
    model: pin.Model,
    centre_pose: np.ndarray = QN,
    n_rays: int = DEFAULT_N_RAYS,
    ray_length: float = DEFAULT_RAY_LENGTH,
    stroke_duration: float = DEFAULT_STROKE_DURATION,
    dt: float = 1e-3,
    frame: str = TOOL_FRAME,
    **ik_options: object,
) -> JointTrajectory:
    """
    Return the paper's asterisk about the tool pose at ``centre_pose`` (default qn), in joints.

    Defaults: 8 rays of 0.10 m, 0.8 s per out-and-back stroke (period 6.4 s), 1 kHz grid.
    ``centre_pose`` is first shifted by multiples of 2π into the joint limits (qn's q3 = π
    becomes −π, the same pose). ``ik_options`` are passed to `inverse_kinematics`.
    """
    centre_pose = wrap_to_limits(_finite_array('centre_pose', centre_pose, (model.nq,)),
                                 model.lowerPositionLimit, model.upperPositionLimit)
    task = AsteriskTrajectory.from_pose(model, centre_pose, frame, n_rays=n_rays,
                                        ray_length=ray_length, stroke_duration=stroke_duration)
    return inverse_kinematics(model, task, centre_pose, frame=frame, dt=dt, **ik_options)


class SumOfSinesTrajectory:
    """
    Seeded joint-space sum of sines around a centre pose ("motor babbling" / excitation).

    q_j(t) = c_j + Σ_k a_jk sin(2π m_jk f0 t + φ_jk) with distinct integer harmonics
    m_jk ∈ [1, max_harmonic], random phases, and amplitudes scaled so that for every joint
    Σ|a| ≤ min(max_amplitude, distance from c to the nearer limit − margin),
    Σ|a|ω ≤ max_velocity and Σ|a|ω² ≤ max_acceleration. Periodic with period 1/f0.

    Parameters
    ----------
    centre
        centre pose c, (n,) rad, strictly inside the limits.
    lower, upper
        joint limits, (n,) rad.
    seed
        random seed (frequencies, phases, amplitude shares).
    n_components
        sines per joint, >= 1.
    base_frequency
        f0 (Hz), > 0.
    max_harmonic
        largest harmonic m (>= n_components).
    max_amplitude
        scalar or (n,) rad, > 0.
    max_velocity
        scalar or (n,) rad/s, > 0.
    max_acceleration
        scalar or (n,) rad/s², > 0.
    limit_margin
        distance kept from the joint limits (rad), >= 0.

    """

    def __init__(
        self,
        centre: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        seed: int = 0,
        n_components: int = 3,
        base_frequency: float = 0.1,
        max_harmonic: int = 8,
        max_amplitude: float | Sequence[float] = 0.5,
        max_velocity: float | Sequence[float] = 1.0,
        max_acceleration: float | Sequence[float] = 5.0,
        limit_margin: float = 0.05,
    ) -> None:
        """Draw the seeded components and scale them into the limits (see class docstring)."""
        c = np.array(centre, dtype=float)
        if c.ndim != 1 or c.size < 1 or not np.all(np.isfinite(c)):
            raise ValueError(f'centre must be a finite (n,) array, got shape {c.shape}')
        n = c.size
        lo = _finite_array('lower', lower, (n,))
        hi = _finite_array('upper', upper, (n,))
        if limit_margin < 0 or not math.isfinite(limit_margin):
            raise ValueError(f'limit_margin must be finite and >= 0 rad, got {limit_margin}')
        room = np.minimum(c - lo, hi - c) - limit_margin
        if np.any(room <= 0):
            j = int(np.flatnonzero(room <= 0)[0])
            raise ValueError(f'centre must lie inside the limits by more than limit_margin; '
                             f'violated for joint_{j + 1}')
        if isinstance(n_components, bool) or not isinstance(n_components, int) \
                or n_components < 1:
            raise ValueError(f'n_components must be an int >= 1, got {n_components!r}')
        if isinstance(max_harmonic, bool) or not isinstance(max_harmonic, int) \
                or max_harmonic < n_components:
            raise ValueError(f'max_harmonic must be an int >= n_components, got {max_harmonic!r}')
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
            raise ValueError(f'seed must be an int, got {seed!r}')
        f0 = _finite_positive('base_frequency', base_frequency)

        def per_joint(name: str, value: float | Sequence[float]) -> np.ndarray:
            arr = np.array(value, dtype=float)
            arr = np.full(n, float(arr)) if arr.ndim == 0 else arr
            if arr.shape != (n,) or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
                raise ValueError(f'{name} must be > 0, scalar or ({n},), got {arr.tolist()}')
            return arr

        amax = np.minimum(per_joint('max_amplitude', max_amplitude), room)
        vmax = per_joint('max_velocity', max_velocity)
        accmax = per_joint('max_acceleration', max_acceleration)
        rng = np.random.default_rng(int(seed))
        harmonics = np.stack([rng.choice(np.arange(1, max_harmonic + 1), n_components,
                                         replace=False) for _ in range(n)])
        omega = 2.0 * math.pi * f0 * harmonics
        phase = rng.uniform(0.0, 2.0 * math.pi, size=(n, n_components))
        share = rng.uniform(0.5, 1.0, size=(n, n_components))
        share /= share.sum(axis=1, keepdims=True)
        scale = np.minimum.reduce([
            amax, vmax / (share * omega).sum(axis=1), accmax / (share * omega**2).sum(axis=1)
        ])
        self.centre = c
        self.amplitudes = share * scale[:, None]
        self.omega = omega
        self.phase = phase
        self.base_frequency = f0
        self.n_joints = n

    @property
    def period(self) -> float:
        """Period 1/f0 (s)."""
        return 1.0 / self.base_frequency

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈) at time ``t`` s, (n,) each (rad, rad/s, rad/s²), closed form."""
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f't must be finite, got {t}')
        arg = self.omega * t + self.phase
        s, c = np.sin(arg), np.cos(arg)
        a = self.amplitudes
        return (self.centre + (a * s).sum(axis=1), (a * self.omega * c).sum(axis=1),
                -(a * self.omega**2 * s).sum(axis=1))

    def to_joint_trajectory(self, dt: float = 1e-3) -> JointTrajectory:
        """Tabulate one period on a dt grid as a periodic `JointTrajectory`."""
        dt = _finite_positive('dt', dt)
        n = _grid_size(self.period, dt)
        t = np.arange(n) * dt
        arg = self.omega[None] * t[:, None, None] + self.phase[None]
        a, w = self.amplitudes[None], self.omega[None]
        q = self.centre + (a * np.sin(arg)).sum(axis=2)
        qd = (a * w * np.cos(arg)).sum(axis=2)
        qdd = -(a * w**2 * np.sin(arg)).sum(axis=2)
        return JointTrajectory(q, qd, qdd, dt)


def heldout_joint_trajectory(
    start: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    duration: float,
    seed: int = 0,
    dt: float = 1e-3,
    ramp: float = 2.0,
    max_amplitude: float | Sequence[float] = 0.3,
    max_velocity: float | Sequence[float] = 0.8,
    max_acceleration: float | Sequence[float] = 8.0,
    base_frequency: float = 0.1,
) -> JointTrajectory:
    """
    Return a smooth random joint-space motion starting at rest at ``start`` (held-out motion).

    q(t) = q0 + s(t)·(S(t) − q0), with S a seeded `SumOfSinesTrajectory` around q0 (4 sines per
    joint, harmonics 1…12 of ``base_frequency`` Hz, so band-limited to 12·f0 = 1.2 Hz by
    default; amplitude, speed and acceleration bounds and the joint limits hold for S) and
    s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ = min(t/ramp, 1), a quintic ramp with s = ṡ = s̈ = 0 at t = 0:
    the motion leaves q0 with zero velocity and acceleration, so it joins a trajectory that is
    at rest at q0 (the asterisk at a cycle boundary). Tabulated on a ``dt`` grid for
    ``duration`` s plus one ramp, as a `JointTrajectory` (its wrap-around is not smooth: play
    at most ``duration`` s). The ramp adds at most 1.875·A/ramp rad/s to the speed bound.
    """
    q0 = np.array(start, dtype=float)
    dur = _finite_positive('duration', duration)
    dt = _finite_positive('dt', dt)
    ramp = _finite_positive('ramp', ramp)
    sines = SumOfSinesTrajectory(q0, lower, upper, seed=seed, n_components=4,
                                 base_frequency=base_frequency, max_harmonic=12,
                                 max_amplitude=max_amplitude, max_velocity=max_velocity,
                                 max_acceleration=max_acceleration)
    n = _grid_size(dur + ramp, dt)
    t = np.arange(n) * dt
    arg = sines.omega[None] * t[:, None, None] + sines.phase[None]
    a, w = sines.amplitudes[None], sines.omega[None]
    dev = (a * np.sin(arg)).sum(axis=2)
    dev_d = (a * w * np.cos(arg)).sum(axis=2)
    dev_dd = -(a * w**2 * np.sin(arg)).sum(axis=2)
    # s(0) = ṡ(0) = s̈(0) = 0 gives q(0) = q0, q̇(0) = 0, q̈(0) = 0 whatever S(0) is.
    tau = np.minimum(t / ramp, 1.0)[:, None]
    inside = (t < ramp)[:, None]
    s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    sd = np.where(inside, 30.0 * tau**2 * (1.0 - tau) ** 2 / ramp, 0.0)
    sdd = np.where(inside, 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / ramp**2, 0.0)
    q = q0 + s * dev
    qd = sd * dev + s * dev_d
    qdd = sdd * dev + 2.0 * sd * dev_d + s * dev_dd
    return JointTrajectory(q, qd, qdd, dt)
