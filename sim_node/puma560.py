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
Puma 560 parameter table, Pinocchio model builder and perturbed a-priori models.

The default table is Peter Corke's Robotics Toolbox (RTB) Puma 560 (standard DH, θ_i = q_i,
offsets 0). Joint i is a revolute-Z joint; the fixed part of link i is SE3(Rx(α_i), [a_i, 0, d_i]),
which carries link i's inertia (given in that DH link frame) and places joint i+1. Motor inertia
enters the model as armature G²·Jm on the link side.

Effort limits (link side, N·m) are the maximum joint torques of B. Armstrong, O. Khatib and
J. Burdick, "The explicit dynamic model and inertial parameters of the PUMA 560 arm", ICRA 1986,
Table 7: [97.6, 186.4, 89.4, 24.2, 20.1, 21.3]. Velocity limits (rad/s) are P. Corke's measured
motor saturation speeds referred to the links ("Visual Control of Robots", 1996, Table 2.21):
[1.92, 1.51, 2.40, 5.34, 5.09, 5.74]. RTB itself carries neither.

Example::

    params = default_puma560()
    model = build_model(params)
    dyn = RigidBodyDynamics(model)
    tau_g = dyn.gravity(QN)          # (6,) N·m
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
import dataclasses
from dataclasses import dataclass
import math

import numpy as np
import pinocchio as pin

__all__ = [
    'JOINT_NAMES',
    'QN',
    'QR',
    'QZ',
    'TABLE_COLUMNS',
    'TOOL_FRAME',
    'LinkParameters',
    'RigidBodyDynamics',
    'RobotParameters',
    'build_model',
    'default_puma560',
    'joint_names',
    'perturbed_parameters',
    'with_payload',
    'com_length_scales',
    'MODEL_ERROR_SCOPES',
    'wrap_to_limits',
]

#: Named poses (rad): zero angle, ready (arm straight up), nominal (dextrous, arm forward).
QZ = np.zeros(6)
QR = np.array([0.0, math.pi / 2, -math.pi / 2, 0.0, 0.0, 0.0])
QN = np.array([0.0, math.pi / 4, math.pi, 0.0, math.pi / 4, 0.0])
for _pose in (QZ, QR, QN):
    _pose.setflags(write=False)

#: Name of the tool frame (the DH frame of the last link) in models built here.
TOOL_FRAME = 'tool0'

#: Column layout of `RobotParameters.from_table` / `to_table` (SI units, angles in rad).
TABLE_COLUMNS = (
    'd', 'a', 'alpha', 'mass', 'com_x', 'com_y', 'com_z', 'ixx', 'iyy', 'izz',
    'motor_inertia', 'gear_ratio', 'viscous', 'coulomb_pos', 'coulomb_neg',
)

JOINT_NAMES = tuple(f'joint_{i + 1}' for i in range(6))


def joint_names(n: int) -> tuple[str, ...]:
    """Return the joint names ``joint_1`` … ``joint_n`` for an n-joint robot."""
    return tuple(f'joint_{i + 1}' for i in range(n))


def _finite_scalar(name: str, value: float, *, nonneg: bool = False) -> float:
    """Return ``value`` as float, raising ValueError naming ``name`` if not finite (or < 0)."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a real number, got {value!r}') from None
    if not math.isfinite(x):
        raise ValueError(f'{name} must be finite, got {x}')
    if nonneg and x < 0.0:
        raise ValueError(f'{name} must be >= 0, got {x}')
    return x


def _frozen_array(name: str, value: object, shape: tuple[int, ...]) -> np.ndarray:
    """Return a read-only float64 copy of ``value`` with ``shape`` or raise ValueError."""
    arr = np.array(value, dtype=float, copy=True)
    if arr.shape != shape:
        raise ValueError(f'{name} must have shape {shape}, got {arr.shape}')
    if not np.all(np.isfinite(arr)):
        raise ValueError(f'{name} must be finite, got {arr.tolist()}')
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class LinkParameters:
    """
    One row of the DH/dynamics table: link geometry, inertia, drive and friction.

    Attributes
    ----------
    d
        DH offset along z_{i-1} (m).
    a
        DH length along x_i (m).
    alpha
        DH twist about x_i (rad).
    mass
        link mass (kg), >= 0.
    com
        centre of mass in the DH link frame, (3,) m.
    inertia
        inertia about the centre of mass in link-frame axes, (3, 3) kg·m² (a (3,)
        diagonal [Ixx, Iyy, Izz] is accepted); symmetric positive semi-definite.
    motor_inertia
        motor rotor inertia Jm (kg·m², motor side), >= 0.
    gear_ratio
        gear ratio G (motor/link, sign gives direction), non-zero.
    viscous
        motor-side viscous friction B (N·m·s/rad), >= 0.
    coulomb_pos
        motor-side Coulomb friction for q̇ > 0, Tc⁺ (N·m), >= 0.
    coulomb_neg
        motor-side Coulomb friction for q̇ < 0, Tc⁻ (N·m), <= 0.

    """

    d: float
    a: float
    alpha: float
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    motor_inertia: float = 0.0
    gear_ratio: float = 1.0
    viscous: float = 0.0
    coulomb_pos: float = 0.0
    coulomb_neg: float = 0.0

    def __post_init__(self) -> None:
        """Validate and normalise every field (raises ValueError naming the field)."""
        setf = object.__setattr__
        for name in ('d', 'a', 'alpha'):
            setf(self, name, _finite_scalar(name, getattr(self, name)))
        for name in ('mass', 'motor_inertia', 'viscous', 'coulomb_pos'):
            setf(self, name, _finite_scalar(name, getattr(self, name), nonneg=True))
        cneg = _finite_scalar('coulomb_neg', self.coulomb_neg)
        if cneg > 0.0:
            raise ValueError(f'coulomb_neg (Tc-) must be <= 0 N·m, got {cneg}')
        setf(self, 'coulomb_neg', cneg)
        g = _finite_scalar('gear_ratio', self.gear_ratio)
        if g == 0.0:
            raise ValueError('gear_ratio must be non-zero, got 0.0')
        setf(self, 'gear_ratio', g)
        setf(self, 'com', _frozen_array('com', self.com, (3,)))
        inertia = np.array(self.inertia, dtype=float)
        if inertia.shape == (3,):
            inertia = np.diag(inertia)
        if inertia.shape != (3, 3):
            raise ValueError(
                f'inertia must be a (3,) diagonal or (3, 3) matrix in kg·m², got {inertia.shape}'
            )
        if not np.all(np.isfinite(inertia)):
            raise ValueError(f'inertia must be finite, got {inertia.tolist()}')
        if not np.allclose(inertia, inertia.T, rtol=0.0, atol=1e-12):
            raise ValueError(f'inertia must be symmetric, got {inertia.tolist()}')
        eig_min = float(np.linalg.eigvalsh(inertia).min())
        if eig_min < -1e-12:
            raise ValueError(
                f'inertia must be positive semi-definite (kg·m²), smallest eigenvalue {eig_min}'
            )
        inertia = 0.5 * (inertia + inertia.T)
        inertia.setflags(write=False)
        setf(self, 'inertia', inertia)

    def replace(self, **changes: object) -> LinkParameters:
        """Return a validated copy with some fields replaced."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True, eq=False)
class RobotParameters:
    """
    Parameter table of a serial revolute robot (standard DH) plus limits and gravity.

    Attributes
    ----------
    links
        one `LinkParameters` per joint, base to tip.
    lower_limits, upper_limits
        joint position limits, (n,) rad, lower < upper.
    effort_limits
        link-side torque limits, (n,) N·m, > 0.
    velocity_limits
        link-side speed limits, (n,) rad/s, > 0.
    gravity
        gravity vector in the base frame, (3,) m/s².
    name
        robot name (used in the URDF).

    """

    links: tuple[LinkParameters, ...]
    lower_limits: np.ndarray
    upper_limits: np.ndarray
    effort_limits: np.ndarray
    velocity_limits: np.ndarray
    gravity: np.ndarray = dataclasses.field(
        default_factory=lambda: np.array([0.0, 0.0, -9.81])
    )
    name: str = 'puma560'

    def __post_init__(self) -> None:
        """Validate sizes, limits and gravity (raises ValueError naming the field)."""
        links = tuple(self.links)
        if len(links) < 1:
            raise ValueError('links must contain at least one LinkParameters')
        for i, link in enumerate(links):
            if not isinstance(link, LinkParameters):
                raise ValueError(f'links[{i}] must be LinkParameters, got {type(link).__name__}')
        object.__setattr__(self, 'links', links)
        n = len(links)
        for name in ('lower_limits', 'upper_limits', 'effort_limits', 'velocity_limits'):
            object.__setattr__(self, name, _frozen_array(name, getattr(self, name), (n,)))
        bad = np.flatnonzero(self.lower_limits >= self.upper_limits)
        if bad.size:
            raise ValueError(
                f'lower_limits must be < upper_limits (rad); violated for joint_{bad[0] + 1}'
            )
        for name in ('effort_limits', 'velocity_limits'):
            bad = np.flatnonzero(getattr(self, name) <= 0.0)
            if bad.size:
                raise ValueError(f'{name} must be > 0; violated for joint_{bad[0] + 1}')
        object.__setattr__(self, 'gravity', _frozen_array('gravity', self.gravity, (3,)))

    @property
    def n_joints(self) -> int:
        """Return the number of joints n."""
        return len(self.links)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names ``joint_1`` … ``joint_n``."""
        return joint_names(self.n_joints)

    @property
    def gear_ratios(self) -> np.ndarray:
        """Gear ratios G, (n,)."""
        return np.array([lk.gear_ratio for lk in self.links])

    @property
    def armature(self) -> np.ndarray:
        """Link-side reflected motor inertia G²·Jm, (n,) kg·m²."""
        return np.array([lk.gear_ratio**2 * lk.motor_inertia for lk in self.links])

    @property
    def link_viscous(self) -> np.ndarray:
        """Link-side viscous friction G²·B, (n,) N·m·s/rad."""
        return np.array([lk.gear_ratio**2 * lk.viscous for lk in self.links])

    @property
    def link_coulomb_pos(self) -> np.ndarray:
        """Link-side Coulomb friction for q̇ > 0, |G|·Tc⁺, (n,) N·m (>= 0)."""
        return np.array([abs(lk.gear_ratio) * lk.coulomb_pos for lk in self.links])

    @property
    def link_coulomb_neg(self) -> np.ndarray:
        """Link-side Coulomb friction for q̇ < 0, |G|·Tc⁻, (n,) N·m (<= 0)."""
        return np.array([abs(lk.gear_ratio) * lk.coulomb_neg for lk in self.links])

    def replace(self, **changes: object) -> RobotParameters:
        """Return a validated copy with some fields replaced."""
        return dataclasses.replace(self, **changes)

    def to_table(self) -> np.ndarray:
        """
        Return the table as an (n, 15) array with columns `TABLE_COLUMNS` (diagonal inertia).

        Off-diagonal inertia products, if any, are not representable and raise ValueError.
        """
        rows = []
        for i, lk in enumerate(self.links):
            if np.any(lk.inertia != np.diag(np.diag(lk.inertia))):
                raise ValueError(f'links[{i}].inertia has products of inertia; no table form')
            rows.append([lk.d, lk.a, lk.alpha, lk.mass, *lk.com, *np.diag(lk.inertia),
                         lk.motor_inertia, lk.gear_ratio, lk.viscous, lk.coulomb_pos,
                         lk.coulomb_neg])
        return np.array(rows)

    @classmethod
    def from_table(
        cls,
        table: np.ndarray | Sequence[Sequence[float]],
        lower_limits: np.ndarray | Sequence[float],
        upper_limits: np.ndarray | Sequence[float],
        effort_limits: np.ndarray | Sequence[float],
        velocity_limits: np.ndarray | Sequence[float],
        gravity: np.ndarray | Sequence[float] = (0.0, 0.0, -9.81),
        name: str = 'puma560',
        expected_joints: int | None = None,
    ) -> RobotParameters:
        """
        Build parameters from an (n, 15) table with columns `TABLE_COLUMNS`.

        Raises ValueError naming ``table`` for a wrong shape (or a row count other than
        ``expected_joints`` when given) and naming the row and field for a bad value.
        """
        arr = np.asarray(table, dtype=float)
        ncol = len(TABLE_COLUMNS)
        if arr.ndim != 2 or arr.shape[1] != ncol or arr.shape[0] < 1:
            raise ValueError(
                f'table must have shape (n, {ncol}) with columns {TABLE_COLUMNS}, '
                f'got {arr.shape}'
            )
        if expected_joints is not None and arr.shape[0] != expected_joints:
            raise ValueError(
                f'table must have {expected_joints} rows (one per joint), got {arr.shape[0]}'
            )
        links = []
        for i, row in enumerate(arr):
            try:
                links.append(LinkParameters(
                    d=row[0], a=row[1], alpha=row[2], mass=row[3], com=row[4:7],
                    inertia=row[7:10], motor_inertia=row[10], gear_ratio=row[11],
                    viscous=row[12], coulomb_pos=row[13], coulomb_neg=row[14],
                ))
            except ValueError as exc:
                raise ValueError(f'table row {i} (joint_{i + 1}): {exc}') from None
        return cls(tuple(links), lower_limits, upper_limits, effort_limits, velocity_limits,
                   gravity, name)


_PUMA_TABLE = np.array([
    # d        a       alpha   m     rx       ry      rz      Ixx     Iyy     Izz
    #   Jm      G          B         Tc+       Tc-
    [0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.35, 0.0,
     200e-6, -62.6111, 1.48e-3, 0.395, -0.435],
    [0.0, 0.4318, 0.0, 17.4, -0.3638, 0.006, 0.2275, 0.13, 0.524, 0.539,
     200e-6, 107.815, 0.817e-3, 0.126, -0.071],
    [0.15005, 0.0203, -math.pi / 2, 4.8, -0.0203, -0.0141, 0.070, 0.066, 0.086, 0.0125,
     200e-6, -53.7063, 1.38e-3, 0.132, -0.105],
    [0.4318, 0.0, math.pi / 2, 0.82, 0.0, 0.019, 0.0, 1.8e-3, 1.3e-3, 1.8e-3,
     33e-6, 76.0364, 71.2e-6, 11.2e-3, -16.9e-3],
    [0.0, 0.0, -math.pi / 2, 0.34, 0.0, 0.0, 0.0, 0.3e-3, 0.4e-3, 0.3e-3,
     33e-6, 71.923, 82.6e-6, 9.26e-3, -14.5e-3],
    [0.0, 0.0, 0.0, 0.09, 0.0, 0.0, 0.032, 0.15e-3, 0.15e-3, 0.04e-3,
     33e-6, 76.686, 36.7e-6, 3.96e-3, -10.5e-3],
])

_DEG = math.pi / 180.0
_PUMA_LOWER = np.array([-160.0, -45.0, -225.0, -110.0, -100.0, -266.0]) * _DEG
_PUMA_UPPER = np.array([160.0, 225.0, 45.0, 170.0, 100.0, 266.0]) * _DEG
#: Armstrong, Khatib & Burdick (1986), Table 7, maximum joint torques (N·m).
PUMA_EFFORT_LIMITS = np.array([97.6, 186.4, 89.4, 24.2, 20.1, 21.3])
#: Corke (1996), Table 2.21, load-referenced maximum joint speeds (rad/s).
PUMA_VELOCITY_LIMITS = np.array([1.92, 1.51, 2.40, 5.34, 5.09, 5.74])


def default_puma560() -> RobotParameters:
    """Return the RTB Puma 560 parameters with the limits documented in this module."""
    return RobotParameters.from_table(
        _PUMA_TABLE, _PUMA_LOWER, _PUMA_UPPER, PUMA_EFFORT_LIMITS, PUMA_VELOCITY_LIMITS,
        expected_joints=6,
    )


def _rot_x(alpha: float) -> np.ndarray:
    """Rotation matrix about x by ``alpha`` rad, (3, 3)."""
    c, s = math.cos(alpha), math.sin(alpha)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def wrap_to_limits(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """
    Return q (n,) rad with each angle shifted by a multiple of 2π into [lower, upper].

    RTB's qn has q3 = π, outside RTB's own joint-3 range [−225°, 45°]; the same pose with
    q3 = −π is inside. Angles that no 2π shift brings inside are returned unchanged.
    """
    q = np.array(q, dtype=float)
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    if q.ndim != 1 or lo.shape != q.shape or hi.shape != q.shape:
        raise ValueError(f'q, lower, upper must share a (n,) shape, got {q.shape}, {lo.shape}, '
                         f'{hi.shape}')
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise ValueError('q, lower, upper must be finite')
    out = q.copy()
    for j in range(q.size):
        shifted = lo[j] + np.mod(q[j] - lo[j], 2.0 * math.pi)
        if shifted <= hi[j]:
            out[j] = shifted if not lo[j] <= q[j] <= hi[j] else q[j]
    return out


def dh_placement(link: LinkParameters) -> pin.SE3:
    """Return the fixed part SE3(Rx(α), [a, 0, d]) of a standard-DH link."""
    return pin.SE3(_rot_x(link.alpha), np.array([link.a, 0.0, link.d]))


def _set_limit(model: pin.Model, names: Sequence[str], value: np.ndarray) -> None:
    """Set the first existing limit attribute of ``names`` (Pinocchio 2/3/4 spellings)."""
    for name in names:
        if hasattr(model, name):
            setattr(model, name, value)


def build_model(params: RobotParameters) -> pin.Model:
    """
    Build the Pinocchio model (revolute-Z joints, armature G²·Jm, gravity, limits).

    Frames: ``link_i`` at joint i (as a URDF loader creates them) and ``tool0`` at the DH frame of
    the last link (RTB's end-effector frame).
    """
    if not isinstance(params, RobotParameters):
        raise ValueError(f'params must be RobotParameters, got {type(params).__name__}')
    model = pin.Model()
    model.name = params.name
    parent = 0
    placement = pin.SE3.Identity()
    frame_parent = 0
    jid = 0
    for i, link in enumerate(params.links):
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f'joint_{i + 1}')
        dh = dh_placement(link)
        inertia = pin.Inertia(link.mass, np.array(link.com), np.array(link.inertia))
        model.appendBodyToJoint(jid, dh.act(inertia), pin.SE3.Identity())
        joint_frame = model.addJointFrame(jid, frame_parent)
        frame_parent = model.addBodyFrame(f'link_{i + 1}', jid, pin.SE3.Identity(), joint_frame)
        parent = jid
        placement = dh
    model.addFrame(pin.Frame(TOOL_FRAME, jid, frame_parent, placement, pin.FrameType.OP_FRAME))
    model.armature = params.armature
    model.gravity.linear = np.array(params.gravity)
    model.lowerPositionLimit = np.array(params.lower_limits)
    model.upperPositionLimit = np.array(params.upper_limits)
    _set_limit(model, ('upperEffortLimit', 'effortLimit'), np.array(params.effort_limits))
    _set_limit(model, ('lowerEffortLimit',), -np.array(params.effort_limits))
    _set_limit(model, ('upperVelocityLimit', 'velocityLimit'), np.array(params.velocity_limits))
    _set_limit(model, ('lowerVelocityLimit',), -np.array(params.velocity_limits))
    return model


#: what `perturbed_parameters` gets wrong: 'paper' = masses, inertia tensors and friction (the
#: paper's "10 % error in the inertial parameters", the ideal world); 'full' = also the motor
#: inertias and the centres of mass (the realistic world).
MODEL_ERROR_SCOPES = ('full', 'paper')


def com_length_scales(params: RobotParameters) -> np.ndarray:
    """
    Per-link length scale of the centre-of-mass error, (n,) m: the radius of gyration.

    r_i = sqrt(trace(I_i)/m_i) (inertia about the CoM), 0 for a massless link. For the Puma 560:
    [0, 0.26, 0.19, 0.077, 0.054, 0.061] m.
    """
    out = []
    for lk in params.links:
        out.append(math.sqrt(float(np.trace(lk.inertia)) / lk.mass) if lk.mass > 0 else 0.0)
    return np.array(out)


def perturbed_parameters(
    params: RobotParameters, seed: int, rel_error: float = 0.1, scope: str = 'paper'
) -> RobotParameters:
    """
    Return an a-priori model with seeded errors in the inertial and friction parameters.

    Each link's mass and its inertia tensor are scaled by independent factors
    1 + rel_error·U(−1, 1); the motor-side viscous B, Tc⁺ and Tc⁻ likewise (the paper's "10 %
    error in the inertial parameters"). With ``scope='full'`` also the motor inertia Jm
    (factor 1 + rel_error·U(−1, 1)) and each centre-of-mass component (shifted by
    rel_error·U(−1, 1)·r_i, r_i = `com_length_scales`, so that zero components get an error
    too); these are drawn after the 'paper' factors, so both scopes share those. Kinematics and
    gear ratios are unchanged. Deterministic for a seed.
    """
    if not isinstance(params, RobotParameters):
        raise ValueError(f'params must be RobotParameters, got {type(params).__name__}')
    rel = _finite_scalar('rel_error', rel_error, nonneg=True)
    if rel >= 1.0:
        raise ValueError(f'rel_error must be in [0, 1), got {rel}')
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise ValueError(f'seed must be an int, got {seed!r}')
    if scope not in MODEL_ERROR_SCOPES:
        raise ValueError(f'scope must be one of {MODEL_ERROR_SCOPES}, got {scope!r}')
    rng = np.random.default_rng(int(seed))
    factors = 1.0 + rel * rng.uniform(-1.0, 1.0, size=(params.n_joints, 5))
    links = tuple(
        lk.replace(
            mass=lk.mass * f[0], inertia=lk.inertia * f[1], viscous=lk.viscous * f[2],
            coulomb_pos=lk.coulomb_pos * f[3], coulomb_neg=lk.coulomb_neg * f[4],
        )
        for lk, f in zip(params.links, factors, strict=True)
    )
    if scope == 'full':
        extra = rel * rng.uniform(-1.0, 1.0, size=(params.n_joints, 4))
        scales = com_length_scales(params)
        links = tuple(
            lk.replace(motor_inertia=lk.motor_inertia * (1.0 + e[0]),
                       com=np.asarray(lk.com) + e[1:] * r)
            for lk, e, r in zip(links, extra, scales, strict=True)
        )
    return params.replace(links=links)


def with_payload(params: RobotParameters, mass: float,
                 com: np.ndarray | Sequence[float] = (0.0, 0.0, 0.0)) -> RobotParameters:
    """
    Return ``params`` with a point-mass tool payload rigidly attached to the last link.

    ``mass`` kg >= 0 at ``com`` (3,) m in the flange frame (`TOOL_FRAME`, the last DH frame);
    the last link's mass, centre of mass and inertia about it are combined (parallel-axis
    theorem). ``mass = 0`` returns ``params`` unchanged.
    """
    m = _finite_scalar('payload mass', mass, nonneg=True)
    c = np.array(com, dtype=float)
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise ValueError(f'payload com must be a finite (3,) offset in m, got {c.tolist()}')
    if m == 0.0:
        return params
    last = params.links[-1]
    combined = pin.Inertia(last.mass, np.array(last.com), np.array(last.inertia)) \
        + pin.Inertia(m, c, np.zeros((3, 3)))
    link = last.replace(mass=float(combined.mass), com=np.array(combined.lever),
                        inertia=np.array(combined.inertia))
    return params.replace(links=params.links[:-1] + (link,))


class RigidBodyDynamics:
    """
    Rigid-body dynamics of a Pinocchio model (own `pin.Data`), optionally plus friction.

    ``inverse_dynamics(q, qd, qdd)`` = RNEA (with armature) + friction(q̇) is the exact
    link-side inverse dynamics of the simulated plant when given the plant's friction model;
    it accepts (n,) or batched (N, n) inputs. Instances are callables (same as
    ``inverse_dynamics``), so they plug into `ComputedTorqueController`.
    """

    def __init__(
        self, model: pin.Model, friction: Callable[[np.ndarray], np.ndarray] | None = None
    ) -> None:
        """Wrap ``model``; ``friction(qd) -> tau_f`` (N·m) is added in inverse dynamics."""
        if not isinstance(model, pin.Model):
            raise ValueError(f'model must be a pinocchio.Model, got {type(model).__name__}')
        if friction is not None and not callable(friction):
            raise ValueError('friction must be None or a callable friction(qd) -> tau')
        self.model = model
        self.data = model.createData()
        self.friction = friction
        self.n = model.nv
        # unchecked (n,) path of FrictionModel, used after this class has validated qd
        self._friction_into = getattr(friction, 'torque_into', None)
        self._buf = np.empty(self.n)

    def _vec(self, name: str, x: object) -> np.ndarray:
        """Return ``x`` as a finite float array of shape (n,) or (N, n), else ValueError."""
        arr = np.asarray(x, dtype=float)
        if arr.ndim not in (1, 2) or arr.shape[-1] != self.n:
            raise ValueError(f'{name} must have shape ({self.n},) or (N, {self.n}), '
                             f'got {arr.shape}')
        if arr.ndim == 1 and math.isfinite(np.dot(arr, arr)):
            return arr
        if not np.all(np.isfinite(arr)):
            raise ValueError(f'{name} must be finite')
        return arr

    def rnea(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Rigid-body inverse dynamics M q̈ + C + G (with armature), (n,)/(N, n) N·m."""
        q, qd, qdd = self._vec('q', q), self._vec('qd', qd), self._vec('qdd', qdd)
        if not (q.shape == qd.shape == qdd.shape):
            raise ValueError(f'q, qd, qdd must share a shape, got {q.shape}, {qd.shape}, '
                             f'{qdd.shape}')
        if q.ndim == 1:
            return pin.rnea(self.model, self.data, q, qd, qdd)
        out = np.empty_like(q)
        for k in range(q.shape[0]):
            out[k] = pin.rnea(self.model, self.data, q[k], qd[k], qdd[k])
        return out

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Joint torque for (q, q̇, q̈): RNEA + friction(q̇), (n,) or (N, n) N·m."""
        q_ = np.asarray(q, dtype=float)
        qd_ = np.asarray(qd, dtype=float)
        qdd_ = np.asarray(qdd, dtype=float)
        n = self.n
        if (q_.shape == (n,) and qd_.shape == (n,) and qdd_.shape == (n,)
                and math.isfinite(np.dot(q_, q_) + np.dot(qd_, qd_) + np.dot(qdd_, qdd_))):
            # fast path for one sample (the control loop): no per-argument re-validation
            tau = pin.rnea(self.model, self.data, q_, qd_, qdd_)
            if self._friction_into is not None:
                tau += self._friction_into(qd_, self._buf)
            elif self.friction is not None:
                tau += self.friction(qd_)
            return tau
        tau = self.rnea(q_, qd_, qdd_)
        if self.friction is not None:
            tau = tau + self.friction(qd_)
        return tau

    __call__ = inverse_dynamics

    def forward_dynamics(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint acceleration q̈ (rad/s²) for applied torque ``tau`` (N·m), friction subtracted."""
        q, qd, tau = self._vec('q', q), self._vec('qd', qd), self._vec('tau', tau)
        if q.ndim != 1 or qd.shape != q.shape or tau.shape != q.shape:
            raise ValueError(f'q, qd, tau must each have shape ({self.n},)')
        if self.friction is not None:
            tau = tau - self.friction(qd)
        return pin.aba(self.model, self.data, q, qd, tau)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torque G(q), (n,) N·m."""
        q = self._vec('q', q)
        if q.ndim != 1:
            raise ValueError(f'q must have shape ({self.n},), got {q.shape}')
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia matrix M(q) including armature, (n, n) kg·m², symmetric."""
        q = self._vec('q', q)
        if q.ndim != 1:
            raise ValueError(f'q must have shape ({self.n},), got {q.shape}')
        M = pin.crba(self.model, self.data, q).copy()
        return np.triu(M) + np.triu(M, 1).T

    def energy(self, q: np.ndarray, qd: np.ndarray) -> float:
        """Total mechanical energy ½ q̇ᵀM(q)q̇ + potential (J), armature included."""
        M = self.mass_matrix(q)
        qd = self._vec('qd', qd)
        pot = pin.computePotentialEnergy(self.model, self.data, np.asarray(q, dtype=float))
        return float(0.5 * qd @ M @ qd + pot)
