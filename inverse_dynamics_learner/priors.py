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
Prior mean functions m(x) for the learners: zero, rigid-body (Pinocchio RNEA) and gravity-only.

A prior is any callable ``prior(X (N, 3n)) -> (N, n)`` joint torques (N·m), where a row of X is
x = [q (rad), qd (rad/s), qdd (rad/s²)].  The learners model the residual τ − m(x), so with no data
their prediction is the prior exactly.

``RigidBodyPrior`` works for any robot given as a ``pinocchio.Model`` or a URDF file whose joints
each have one position and one velocity coordinate (revolute / prismatic, nq = nv = n):

* ``mode="full"``:    τ = M(q)q̈ + C(q, q̇)q̇ + G(q)  (``pinocchio.rnea``), plus ``friction(qd)``;
* ``mode="gravity"``: τ = G(q)                     (``pinocchio.computeGeneralizedGravity``).

``describe()`` gives a JSON-serialisable description that ``prior_from_description`` turns back
into an equal prior (the model is embedded as URDF text, or as Pinocchio's own text serialisation
when a Model object was given).  A custom friction callable or a user callable cannot be
serialised; its description says so (``"serialisable": False``) and loading then needs the prior
passed again.
"""

from __future__ import annotations

from collections.abc import Callable
import os
from pathlib import Path
from typing import Any

import numpy as np

PriorFn = Callable[[np.ndarray], np.ndarray]
PRIOR_NAMES = ('zero', 'full', 'gravity')


_F64 = np.dtype(np.float64)


def _check_inputs(X: Any, n: int) -> np.ndarray:
    """Rows X (N, 3n) (or one row (3n,)) as a float64 array; ValueError naming X otherwise."""
    if type(X) is np.ndarray and X.dtype is _F64 and X.ndim == 2 and X.shape[1] == 3 * n:
        if np.isfinite(X).all():  # the common case: no conversion, one reduction
            return X
        raise ValueError('X must be finite (no NaN/Inf)')
    A = np.asarray(X, dtype=float)
    if A.ndim == 1:
        A = A[None, :]
    if A.ndim != 2 or A.shape[1] != 3 * n:
        raise ValueError(f'X must have shape (N, {3 * n}) = [q, qd, qdd] rows, got {np.shape(X)}')
    if not np.all(np.isfinite(A)):
        raise ValueError('X must be finite (no NaN/Inf)')
    return A


class ZeroPrior:
    """The zero mean m(x) = 0 for n joints: X (N, 3n) -> zeros (N, n) N·m."""

    def __init__(self, n_joints: int) -> None:
        """Create for n_joints >= 1."""
        if int(n_joints) != n_joints or n_joints < 1:
            raise ValueError(f'n_joints must be an integer >= 1, got {n_joints!r}')
        self.n_joints = int(n_joints)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """Zeros (N, n) for X (N, 3n)."""
        A = _check_inputs(X, self.n_joints)
        return np.zeros((A.shape[0], self.n_joints))

    def evaluate_unchecked(self, A: np.ndarray) -> np.ndarray:
        """Zeros (N, n) for checked rows A (N, 3n) (the learner's hot path)."""
        return np.zeros((A.shape[0], self.n_joints))

    def describe(self) -> dict[str, Any]:
        """JSON-serialisable description."""
        return {'name': 'zero', 'n_joints': self.n_joints, 'serialisable': True}


class ModelJointFriction:
    """
    Joint friction from a model's URDF ``<dynamics damping friction>`` tags, link side.

    τ_f = damping·q̇ + friction·tanh(q̇ / velocity_scale) (N·m), with Pinocchio's
    ``model.damping`` (N·m·s/rad) and ``model.friction`` (N·m, a symmetric Coulomb level: URDF
    cannot hold different levels for the two directions). Callable on QD (N, n) rad/s.
    """

    def __init__(self, model: Any, velocity_scale: float = 0.05) -> None:
        vs = float(velocity_scale)
        if not np.isfinite(vs) or vs <= 0:
            raise ValueError(f'velocity_scale must be > 0 rad/s, got {velocity_scale!r}')
        self.damping = np.array(model.damping, dtype=float)
        self.coulomb = np.array(model.friction, dtype=float)
        self.velocity_scale = vs

    def __call__(self, QD: np.ndarray) -> np.ndarray:
        """Return the friction torques (N, n) N·m for joint velocities QD (N, n) rad/s."""
        QD = np.asarray(QD, dtype=float)
        return self.damping * QD + self.coulomb * np.tanh(QD / self.velocity_scale)

    def __repr__(self) -> str:
        """Describe the friction law for saved-model metadata."""
        return f'ModelJointFriction(velocity_scale={self.velocity_scale})'


class RigidBodyPrior:
    """
    Rigid-body inverse dynamics of a Pinocchio model as a prior mean.

    Parameters
    ----------
    model:
        a ``pinocchio.Model`` or the path of a URDF file (``pinocchio.buildModelFromUrdf``).
    mode:
        ``"full"`` (RNEA, M(q)q̈ + C(q, q̇)q̇ + G(q)) or ``"gravity"`` (G(q) only).
    friction:
        optional callable ``friction(QD (N, n) rad/s) -> (N, n) N·m`` added in ``"full"`` mode;
        ``"urdf"`` uses the model's own ``<dynamics damping friction>`` (`ModelJointFriction`).
    armature:
        optional (n,) kg·m² motor inertia G²·Jm added to the model's armature (URDF has no
        field for it, so a URDF-built model has none).
    coulomb_velocity_scale:
        tanh scale (rad/s) of the Coulomb term when ``friction="urdf"``.
    compiled:
        evaluate batches in the numba Newton-Euler kernel of ``rigid_body_kernels`` (True; the
        model's inertias and armature as parameters, equal to Pinocchio to rounding), or one
        Pinocchio call per state (False, the reference); None (default) = numba when importable
        and the joints are supported.  Settable later (``prior.compiled = False``).

    """

    def __init__(
        self,
        model: Any,
        mode: str = 'full',
        friction: Callable[[np.ndarray], np.ndarray] | str | None = None,
        armature: Any = None,
        coulomb_velocity_scale: float = 0.05,
        compiled: bool | None = None,
    ) -> None:
        import pinocchio as pin

        if isinstance(friction, str) and friction != 'urdf':
            raise ValueError(f"friction must be a callable, 'urdf' or None, got {friction!r}")

        if mode not in ('full', 'gravity'):
            raise ValueError(f"mode must be 'full' or 'gravity', got {mode!r}")
        if friction is not None and friction != 'urdf' and not callable(friction):
            raise ValueError('friction must be None or a callable friction(QD (N, n)) -> (N, n)')
        self.urdf_path: str | None = None
        self.urdf_text: str | None = None
        if isinstance(model, str | os.PathLike):
            path = Path(model)
            if not path.is_file():
                raise ValueError(f'model must be a pinocchio.Model or an existing URDF: {path}')
            try:
                self.urdf_text = path.read_text()
                built = pin.buildModelFromUrdf(str(path))
            except Exception as exc:  # pinocchio raises RuntimeError/ValueError variants
                raise ValueError(f'model: cannot build a Pinocchio model from {path}: {exc}') \
                    from exc
            self.urdf_path = str(path)
            model = built
        elif not isinstance(model, pin.Model):
            raise ValueError(
                f'model must be a pinocchio.Model or a URDF path, got {type(model).__name__}'
            )
        if model.nq != model.nv or model.nv < 1:
            raise ValueError(
                f'model must have one position and velocity coordinate per joint (nq == nv), '
                f'got nq={model.nq}, nv={model.nv}'
            )
        arm = None
        if armature is not None:
            arm = np.array(armature, dtype=float).reshape(-1)
            if arm.shape != (model.nv,) or not np.all(np.isfinite(arm)) or np.any(arm < 0):
                raise ValueError(f'armature must be {model.nv} finite values >= 0 kg·m², '
                                 f'got {armature!r}')
            model = model.copy()
            model.armature = np.array(model.armature) + arm
        self.armature = arm
        self.coulomb_velocity_scale = float(coulomb_velocity_scale)
        self.friction_kind = 'urdf' if friction == 'urdf' else None
        if friction == 'urdf':
            friction = ModelJointFriction(model, coulomb_velocity_scale)
        self._pin = pin
        self.model = model
        self.data = model.createData()
        self.mode = mode
        self.friction = friction
        self.n_joints = int(model.nv)
        self._chain: tuple[np.ndarray, ...] | None = None
        self._compiled = False
        self.compiled = compiled

    @property
    def compiled(self) -> bool:
        """Whether batches are evaluated by the compiled kernel (see the class docstring)."""
        return self._compiled

    @compiled.setter
    def compiled(self, value: bool | None) -> None:
        from . import rigid_body_kernels, sogp_kernels

        sogp_kernels.check_compiled(value, require_numba=False)  # needs a chain too, below
        chain = rigid_body_kernels.chain_of(self.model) if sogp_kernels.AVAILABLE else None
        if value and chain is None:
            raise ValueError('compiled=True needs numba and a chain of revolute joints')
        self._compiled = chain is not None and value is not False
        if self._compiled:
            rigid_body_kernels.warm_up()
            self._rbk = rigid_body_kernels
            n, nb = self.n_joints, self.model.njoints - 1
            theta = np.zeros(10 * nb + 4 * n)  # inertias and armature; friction comes apart
            for i in range(1, self.model.njoints):
                theta[10 * (i - 1):10 * i] = self.model.inertias[i].toDynamicParameters()
            theta[10 * nb:10 * nb + n] = self.model.armature
            self._theta = theta
            self._chain = chain

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """Torques (N, n) N·m for rows x = [q, qd, qdd] of X (N, 3n)."""
        return self.evaluate_unchecked(_check_inputs(X, self.n_joints))

    def evaluate_unchecked(self, A: np.ndarray) -> np.ndarray:
        """``self(A)`` for finite float64 rows A (N, 3n), without validation (hot path)."""
        n = self.n_joints
        if self._compiled:
            out = np.empty((A.shape[0], n))
            if self.mode == 'gravity':  # G(q) = RNEA at rest
                A = np.concatenate([A[:, :n], np.zeros((A.shape[0], 2 * n))], axis=1)
            self._rbk.torques(*self._chain, self._theta, 0.0, np.ascontiguousarray(A), out)
            if self.mode == 'full' and self.friction is not None:
                f = np.asarray(self.friction(A[:, n:2 * n]), dtype=float)
                if f.shape != out.shape:
                    raise ValueError(f'friction must return shape {out.shape}, got {f.shape}')
                out += f
            return out
        out = np.empty((A.shape[0], n))
        pin, model, data = self._pin, self.model, self.data
        if self.mode == 'gravity':
            for i in range(A.shape[0]):
                out[i] = pin.computeGeneralizedGravity(model, data, A[i, :n])
            return out
        for i in range(A.shape[0]):
            out[i] = pin.rnea(model, data, A[i, :n], A[i, n:2 * n], A[i, 2 * n:])
        if self.friction is not None:
            f = np.asarray(self.friction(A[:, n:2 * n]), dtype=float)
            if f.shape != out.shape:
                raise ValueError(f'friction must return shape {out.shape}, got {f.shape}')
            out += f
        return out

    def describe(self) -> dict[str, Any]:
        """JSON-serialisable description; ``prior_from_description`` rebuilds the prior from it."""
        desc: dict[str, Any] = {
            'name': self.mode,
            'n_joints': self.n_joints,
            'urdf_path': self.urdf_path,
            'friction': None if self.friction is None else repr(self.friction),
            'friction_kind': self.friction_kind,
            'coulomb_velocity_scale': self.coulomb_velocity_scale,
            'armature': None if self.armature is None else self.armature.tolist(),
            'serialisable': self.friction is None or self.friction_kind == 'urdf',
        }
        if self.urdf_text is not None:
            desc['urdf_text'] = self.urdf_text
        else:
            desc['pinocchio_model'] = self.model.saveToString()
        return desc


def make_prior(
    name: str,
    n_joints: int | None = None,
    model: Any = None,
    friction: Callable[[np.ndarray], np.ndarray] | None = None,
) -> PriorFn:
    """
    Build a prior by name: ``"zero"`` (needs n_joints), ``"full"``/``"gravity"`` (need model).

    Unknown names raise ValueError listing the known ones.
    """
    if name not in PRIOR_NAMES:
        raise ValueError(f'prior name must be one of {PRIOR_NAMES}, got {name!r}')
    if name == 'zero':
        if n_joints is None:
            raise ValueError("n_joints is required for the 'zero' prior")
        return ZeroPrior(n_joints)
    if model is None:
        raise ValueError(f'model (pinocchio.Model or URDF path) is required for {name!r}')
    prior = RigidBodyPrior(model, mode=name, friction=friction)
    if n_joints is not None and prior.n_joints != n_joints:
        raise ValueError(f'model has {prior.n_joints} joints, n_joints={n_joints}')
    return prior


def describe_prior(prior: PriorFn) -> dict[str, Any]:
    """Return a description of any prior: ``describe()``, or a stub for plain callables."""
    describe = getattr(prior, 'describe', None)
    if callable(describe):
        desc = dict(describe())
        desc.setdefault('serialisable', True)
        return desc
    return {'name': 'custom', 'repr': repr(prior), 'serialisable': False}


def prior_from_description(desc: dict[str, Any]) -> PriorFn:
    """Rebuild a prior from ``describe_prior`` output; ValueError if it is not serialisable."""
    import pinocchio as pin

    name = desc.get('name')
    if not desc.get('serialisable', False):
        raise ValueError(
            f'the saved prior ({name!r}, {desc.get("repr", desc.get("friction"))}) cannot be '
            'restored from the file; pass it again: load_learner(path, prior=...)'
        )
    if name == 'zero':
        return ZeroPrior(int(desc['n_joints']))
    if name == 'adaptive':
        from .adaptive_prior import AdaptiveRigidBodyPrior

        return AdaptiveRigidBodyPrior.from_description(desc)
    if name in ('full', 'gravity'):
        if 'urdf_text' in desc:
            model = pin.buildModelFromXML(desc['urdf_text'])
            prior = RigidBodyPrior(model, mode=name, friction=desc.get('friction_kind'),
                                   armature=desc.get('armature'),
                                   coulomb_velocity_scale=desc.get('coulomb_velocity_scale',
                                                                   0.05))
            prior.urdf_text = desc['urdf_text']
            prior.urdf_path = desc.get('urdf_path')
            return prior
        if 'pinocchio_model' in desc:
            model = pin.Model()
            model.loadFromString(desc['pinocchio_model'])
            return RigidBodyPrior(model, mode=name, friction=desc.get('friction_kind'),
                                  coulomb_velocity_scale=desc.get('coulomb_velocity_scale',
                                                                  0.05))
    raise ValueError(f'unknown or incomplete prior description (name {name!r})')
