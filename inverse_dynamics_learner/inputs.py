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


"""Validation of the learners' inputs: joint positions, velocities and accelerations."""

from __future__ import annotations

from typing import Any

import numpy as np

_ND = np.ndarray
_F64 = np.dtype(np.float64)
_concatenate = np.concatenate
_isfinite = np.isfinite
_and_reduce = np.logical_and.reduce


def joint_inputs(q: Any, qd: Any, qdd: Any, n_joints: int) -> tuple[np.ndarray, bool]:
    """
    Stack q (rad), qd (rad/s), qdd (rad/s²) into learner inputs X = [q, qd, qdd].

    Each argument is (n,) for one state or (N, n) for a batch, all of the same shape. Returns
    X (N, 3n) float64 and whether a single state (n,) was given. Raises ValueError naming the
    argument for a non-numeric value, a wrong shape, NaN/Inf, or shapes that differ.
    """
    n = n_joints
    if (type(q) is _ND and type(qd) is _ND and type(qdd) is _ND and q.dtype is _F64
            and qd.dtype is _F64 and qdd.dtype is _F64):  # the fast paths: float64 arrays
        shape = q.shape
        if shape == qd.shape == qdd.shape:
            if shape == (n,):  # one state
                X = _concatenate((q, qd, qdd))
                if _and_reduce(_isfinite(X), None):
                    return X[None, :], True
            elif len(shape) == 2 and shape[1] == n:  # a batch
                X = _concatenate((q, qd, qdd), axis=1)
                if _and_reduce(_isfinite(X), None):
                    return X, False
    # the general path (also every error)
    arrs = []
    for name, value in (('q', q), ('qd', qd), ('qdd', qdd)):
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            arr = None
        if arr is None or arr.ndim not in (1, 2) or arr.shape[-1] != n:
            shape = type(value).__name__ if arr is None else arr.shape
            raise ValueError(f'{name} must have shape ({n},) or (N, {n}), got {shape}')
        if not np.all(np.isfinite(arr)):
            raise ValueError(f'{name} must be finite (no NaN/Inf)')
        arrs.append(arr)
    if not (arrs[0].shape == arrs[1].shape == arrs[2].shape):
        raise ValueError(f'q, qd and qdd must have the same shape, got '
                         f'{[a.shape for a in arrs]}')
    if arrs[0].ndim == 1:
        return np.concatenate(arrs)[None, :], True
    return np.hstack(arrs), False
