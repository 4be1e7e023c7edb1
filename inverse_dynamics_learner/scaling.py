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
Per-dimension input scaling for learners whose inputs mix units (rad, rad/s, rad/s²).

The learner input is x = [q, qd, qdd] (3n,).  ``InputScaling`` maps it to z = (x − offset)/scale so
that one kernel length-scale means a comparable distance in every dimension.  The scaling is part
of the model: it is saved with it and must not change while the model holds data (the BVs are
stored scaled).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np


def _vector(value: Any, name: str, d: int | None = None) -> np.ndarray:
    a = np.array(value, dtype=float).reshape(-1) if np.ndim(value) <= 1 else None
    if a is None or (d is not None and a.shape != (d,)) or a.size == 0:
        want = f'({d},)' if d is not None else '(d,)'
        raise ValueError(f'{name} must be a 1-D array of shape {want}, got {np.shape(value)}')
    if not np.all(np.isfinite(a)):
        raise ValueError(f'{name} must be finite (no NaN/Inf)')
    return a


class InputScaling:
    """
    Affine per-dimension input map z = (x − offset)/scale; offset, scale (d,), scale > 0.

    Units: offset in the units of each input (rad, rad/s, rad/s²); scale in the same units per
    unit of z.
    """

    def __init__(self, offset: Any, scale: Any) -> None:
        """Create from offset (d,) and scale (d,) > 0; ValueError otherwise."""
        off = _vector(offset, 'offset')
        sc = _vector(scale, 'scale', off.size)
        if np.any(sc <= 0):
            raise ValueError('scale must be > 0 in every dimension')
        self.offset = off
        self.scale = sc
        self._inv = 1.0 / sc

    @property
    def d(self) -> int:
        """Input dimension d."""
        return int(self.offset.size)

    @classmethod
    def identity(cls, d: int) -> InputScaling:
        """No scaling: offset 0, scale 1 for d inputs."""
        if int(d) != d or d < 1:
            raise ValueError(f'd must be an integer >= 1, got {d!r}')
        return cls(np.zeros(int(d)), np.ones(int(d)))

    @classmethod
    def from_data(cls, X: Any, min_scale: float = 1e-3) -> InputScaling:
        """
        Centre on the mean and divide by the standard deviation of a batch X (N, d).

        Dimensions with a standard deviation below ``min_scale`` (in their units) get scale
        ``min_scale`` so that a constant input does not blow up.
        """
        A = np.asarray(X, dtype=float)
        if A.ndim != 2 or A.shape[0] < 2:
            raise ValueError(f'X must have shape (N, d) with N >= 2, got {A.shape}')
        if not np.all(np.isfinite(A)):
            raise ValueError('X must be finite (no NaN/Inf)')
        if not (np.isfinite(min_scale) and min_scale > 0):
            raise ValueError(f'min_scale must be > 0, got {min_scale!r}')
        return cls(A.mean(axis=0), np.maximum(A.std(axis=0), min_scale))

    @classmethod
    def from_joint_ranges(
        cls,
        q_min: Sequence[float] | np.ndarray,
        q_max: Sequence[float] | np.ndarray,
        qd_max: Sequence[float] | np.ndarray,
        qdd_max: Sequence[float] | np.ndarray,
    ) -> InputScaling:
        """
        Scaling for x = [q, qd, qdd] from joint ranges (each (n,)).

        q is centred on the middle of [q_min, q_max] (rad) and scaled by half the range; qd and qdd
        are scaled by their maximum magnitudes qd_max (rad/s) and qdd_max (rad/s²), all > 0.
        """
        lo = _vector(q_min, 'q_min')
        n = lo.size
        hi = _vector(q_max, 'q_max', n)
        vd = _vector(qd_max, 'qd_max', n)
        ad = _vector(qdd_max, 'qdd_max', n)
        if np.any(hi <= lo):
            raise ValueError('q_max must be > q_min for every joint')
        if np.any(vd <= 0) or np.any(ad <= 0):
            raise ValueError('qd_max and qdd_max must be > 0 for every joint')
        offset = np.concatenate([(lo + hi) / 2.0, np.zeros(n), np.zeros(n)])
        scale = np.concatenate([(hi - lo) / 2.0, vd, ad])
        return cls(offset, scale)

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Scaled inputs z (N, d) or (d,) from X of the same shape (no validation)."""
        return (X - self.offset) * self._inv

    def transform_into(self, X: np.ndarray, out: np.ndarray) -> np.ndarray:
        """``transform(X)`` written into ``out`` (same shape as X, e.g. a column block); out."""
        np.subtract(X, self.offset, out=out)
        out *= self._inv
        return out

    def inverse(self, Z: np.ndarray) -> np.ndarray:
        """Original-unit inputs from scaled ones, (N, d) or (d,)."""
        return Z * self.scale + self.offset

    def to_arrays(self) -> dict[str, np.ndarray]:
        """{"scaling_offset": (d,), "scaling_scale": (d,)} for saving."""
        return {'scaling_offset': self.offset.copy(), 'scaling_scale': self.scale.copy()}

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, Any]) -> InputScaling:
        """Inverse of ``to_arrays``; ValueError on missing or malformed entries."""
        try:
            return cls(arrays['scaling_offset'], arrays['scaling_scale'])
        except KeyError as exc:
            raise ValueError(f'missing scaling array {exc}') from None

    def __eq__(self, other: object) -> bool:
        """Equal offsets and scales."""
        if not isinstance(other, InputScaling):
            return NotImplemented
        return bool(
            np.array_equal(self.offset, other.offset) and np.array_equal(self.scale, other.scale)
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        """Short description."""
        return f'InputScaling(d={self.d})'
