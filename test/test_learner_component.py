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


"""Tests of the learner component's training samples (time window, legacy key, skip counts)."""

import logging

from inverse_dynamics_learner import ros_messages as rm
from inverse_dynamics_learner.acceleration import AccelerationEstimator, SampleEstimator
from inverse_dynamics_learner.learner_component import JOINT_STATES, LearnerComponent
import numpy as np
import pytest
from stubs import RecordingLearner

NAMES = [f'joint_{i + 1}' for i in range(2)]


def _send(comp, stamps_s, accel=(2.0, -1.0)):
    """Joint states of a constant-acceleration motion; effort = acceleration (unit inertia)."""
    a = np.array(accel)
    for t in stamps_s:
        q, qd = 0.5 * a * t**2 + 0.1, a * t
        comp.receive(JOINT_STATES, rm.joint_state(int(round(t * 1e9)), NAMES, q, qd, a))


def test_default_is_the_time_window_estimator_on_irregular_stamps():
    learner = RecordingLearner()
    comp = LearnerComponent(learner, NAMES, report_timing=False)
    assert isinstance(comp.estimator, SampleEstimator)
    assert comp.estimator.window == pytest.approx(0.08)
    rng = np.random.default_rng(0)
    stamps = np.cumsum(rng.uniform(1e-3, 5e-3, 90))  # ~330 Hz with gaps, like the ROS graph
    _send(comp, stamps)
    comp.update(int(stamps[-1] * 1e9))
    q, qd, qdd, tau = learner.samples[-1]
    np.testing.assert_allclose(qdd, [2.0, -1.0], rtol=1e-6)  # positions rounded in float
    np.testing.assert_allclose(tau, [2.0, -1.0], rtol=1e-12)
    # the sample is the window centre, not the newest message: q̇ = a·t_c with t_c ≈ t_N − 40 ms
    tc = qd[0] / 2.0
    assert stamps[-1] - 0.041 < tc < stamps[-1] - 0.039 + 0.003


def test_too_few_messages_are_counted_in_the_diagnostics():
    learner = RecordingLearner()
    comp = LearnerComponent(learner, NAMES, report_timing=False)
    _send(comp, np.arange(1, 8) * 20e-3)  # 50 Hz: 5 messages per 80 ms window
    comp.update(140_000_000)
    assert learner.samples == []
    assert comp.diagnostics()['samples_skipped/too_few_messages'] == 1


def test_legacy_half_window_keeps_working_with_a_warning(caplog):
    with caplog.at_level(logging.WARNING):
        comp = LearnerComponent(RecordingLearner(), NAMES, acceleration_half_window=5)
    assert isinstance(comp.estimator, AccelerationEstimator)
    assert 'deprecated' in caplog.text
    with pytest.raises(ValueError, match='acceleration_half_window must be an integer >= 0'):
        LearnerComponent(RecordingLearner(), NAMES, acceleration_half_window=-1)
    with pytest.raises(ValueError, match='window must be a duration'):
        LearnerComponent(RecordingLearner(), NAMES, sample_window=-0.1)
