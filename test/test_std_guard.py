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

"""Tests of the predictive-std guard of ``SogpLearner`` (``std_guard``): an unsure GP defers."""

from __future__ import annotations

from inverse_dynamics_learner.learner import SogpLearner
import numpy as np
import pytest

N = 2


def _prior(X: np.ndarray) -> np.ndarray:
    """Return a known prior: 3·sin(q) per joint, N·m."""
    return 3.0 * np.sin(X[:, :N])


def _pair(k: float) -> tuple[SogpLearner, SogpLearner]:
    """Return two learners fed the same data, without and with the guard (fixed hypers)."""
    out = []
    for guard in (0.0, k):
        lrn = SogpLearner(N, _prior, max_basis=15, adapt_hyperparameters=False,
                          friction_features=0.0, std_guard=guard, length_scale=0.7,
                          compiled=False)
        rng = np.random.default_rng(0)
        for _ in range(200):
            q, qd, qdd = rng.uniform(-1, 1, (3, N))
            tau = _prior(np.r_[q, qd, qdd][None])[0] + np.array([np.cos(q[0]), q[1] * qd[1]])
            lrn.observe(q, qd, qdd, tau)
        out.append(lrn)
    return out[0], out[1]


def test_guard_scales_the_correction_by_the_confidence() -> None:
    plain, guarded = _pair(2.0)
    rng = np.random.default_rng(1)
    Q, QD, QDD = rng.uniform(-1.5, 1.5, (3, 40, N))
    m0 = _prior(np.hstack([Q, QD, QDD]))
    tau0, std0 = plain.predict(Q, QD, QDD)
    amp = np.exp([k.log_params[0] for k in plain.kernels])
    w = np.clip(1 - std0 ** 2 / amp, 0, 1) ** 2
    tau1, std1 = guarded.predict(Q, QD, QDD)
    assert np.allclose(tau1, m0 + (tau0 - m0) * w, rtol=0, atol=1e-10)
    assert np.allclose(std1, std0)
    assert np.allclose(guarded.predict_mean(Q, QD, QDD), tau1, atol=1e-12)
    assert np.allclose(guarded.predict_mean(Q[0], QD[0], QDD[0]), tau1[0], atol=1e-12)
    assert np.all((w > 0.5) | (np.abs(tau1 - m0) <= np.abs(tau0 - m0)))  # never amplifies


def test_guard_falls_back_to_the_prior_far_from_data_and_is_off_at_zero() -> None:
    plain, guarded = _pair(1.0)
    far = np.full(N, 40.0)
    m0 = _prior(np.r_[far, far, far][None])[0]
    assert np.allclose(guarded.predict(far, far, far)[0], m0, atol=1e-12)
    _, off = _pair(0.0)
    x = np.full(N, 0.2)
    assert np.array_equal(off.predict(x, x, x)[0], plain.predict(x, x, x)[0])
    with pytest.raises(ValueError, match='std_guard'):
        SogpLearner(N, _prior, std_guard=-1.0)
