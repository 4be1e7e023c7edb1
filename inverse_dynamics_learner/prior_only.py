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


"""The no-learning baseline: predict the prior (rigid-body model) and ignore data."""

from __future__ import annotations

from collections.abc import Callable
from math import isfinite

import numpy as np

from .inputs import joint_inputs

_ND = np.ndarray
_F64 = np.dtype(np.float64)


class PriorOnlyLearner:
    """
    Learner-protocol object whose prediction is the prior mean alone.

    With the perturbed rigid-body prior this is the paper's computed-torque baseline: the
    (wrong) model, never corrected.

    Parameters
    ----------
    n_joints
        Number of joints n.
    prior
        Callable ``prior(X (N, 3n)) -> (N, n)`` torques, N·m.

    """

    def __init__(self, n_joints: int, prior: Callable[[np.ndarray], np.ndarray]) -> None:
        if int(n_joints) != n_joints or n_joints < 1:
            raise ValueError(f'n_joints must be a positive integer, got {n_joints!r}')
        if not callable(prior):
            raise ValueError('prior must be a callable prior(X (N, 3n)) -> (N, n)')
        self.n_joints = int(n_joints)
        self.prior = prior
        self.samples_seen = 0
        self.adaptive_prior = bool(getattr(prior, 'adaptive', False))
        self._unadopted = 0

    def observe(self, q, qd, qdd, tau) -> None:
        """Validate and count one sample; an adaptive prior learns it (the only model)."""
        n = self.n_joints
        if (not self.adaptive_prior and type(q) is _ND and type(qd) is _ND
                and type(qdd) is _ND and type(tau) is _ND and q.dtype is _F64
                and qd.dtype is _F64 and qdd.dtype is _F64 and tau.dtype is _F64
                and q.shape == qd.shape == qdd.shape == tau.shape == (n,)
                and isfinite(sum(q.tolist()) + sum(qd.tolist()) + sum(qdd.tolist())
                             + sum(tau.tolist()))):
            # the checks below at once (a finite sum proves every entry finite; anything else,
            # an overflowing sum too, takes the exact checks), with nothing else to do
            self.samples_seen += 1
            return
        X, _ = joint_inputs(q, qd, qdd, n)
        t = np.asarray(tau, dtype=float)
        if t.shape != (n,) or not np.all(np.isfinite(t)):
            raise ValueError(f'tau must be a finite array of shape ({n},)')
        if self.adaptive_prior:
            self.prior.update(X[:1], t[None, :])
            self._unadopted += 1
        self.samples_seen += 1

    def tick(self) -> None:
        """Adaptive prior: serve its newest estimate (nothing else depends on it); else nothing."""
        if self.adaptive_prior and self._unadopted:
            self.prior.adopt()
            self._unadopted = 0

    def predict(self, q, qd, qdd) -> tuple[np.ndarray, np.ndarray]:
        """Prior torque (n,) or (N, n) N·m, and a zero std of the same shape."""
        X, single = joint_inputs(q, qd, qdd, self.n_joints)
        # X is checked (finite float64, C-contiguous): a prior's unchecked evaluation is its
        # call without the second validation
        evaluate = getattr(self.prior, 'evaluate_unchecked', None)
        m = evaluate(X) if evaluate is not None else self.prior(X)
        tau = np.asarray(m, dtype=float).reshape(X.shape[0], self.n_joints)
        std = np.zeros(tau.shape)
        return (tau[0], std[0]) if single else (tau, std)

    def reset(self) -> None:
        """Forget the sample count (and what an adaptive prior learned)."""
        self.samples_seen = 0
        if self.adaptive_prior:
            self.prior.reset()
            self._unadopted = 0

    def diagnostics(self) -> dict[str, float | int | str]:
        """Flat diagnostics: learner kind and samples seen."""
        return {'learner': 'none', 'samples_seen': self.samples_seen, 'basis_size': 0}
