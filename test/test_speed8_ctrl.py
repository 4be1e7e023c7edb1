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


"""Fast paths of the controller's round-2 pass (ctrl8) against their reference paths."""

import copy

from inverse_dynamics_learner import ros_messages as rm
import numpy as np
import pytest
from sim_node.controller_component import ControllerComponent
from sim_node.controllers import PD_KD, PD_KP
from sim_node.puma560 import JOINT_NAMES, PUMA_EFFORT_LIMITS
from sim_node.trajectories import JointTrajectory

STEP = 1_000_000
REF = 10_000_000


def _traj(rng, n_samples=137, n=6):
    return JointTrajectory(rng.normal(size=(n_samples, n)), rng.normal(size=(n_samples, n)),
                           rng.normal(size=(n_samples, n)), 1e-3)


def _ctrl(traj):
    return ControllerComponent(traj, list(JOINT_NAMES), 'pd_feedforward', PD_KP, PD_KD,
                               PUMA_EFFORT_LIMITS)


def _expected(now, traj, origin, names=JOINT_NAMES):
    """Build the /reference window by its definition: the sample of each absolute time."""
    first = now + (0 if now == 0 else REF)
    times = np.arange(first, now + 2 * REF, STEP, dtype=np.int64)
    rows = ((times - origin) // STEP) % traj.n_samples
    return rm.joint_trajectory(now, list(names), times - now, traj.q[rows], traj.qd[rows],
                               traj.qdd[rows])


def _same(msg, ref):
    assert rm.serialize(msg) == rm.serialize(ref)
    a = rm.parse_joint_trajectory(msg, JOINT_NAMES)
    b = rm.parse_joint_trajectory(ref, JOINT_NAMES)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert msg.joint_names == ref.joint_names and msg.header == ref.header
    for p, r in zip(msg.points, ref.points, strict=True):  # the lazy points, made on reading
        for f in ('positions', 'velocities', 'accelerations', 'effort'):
            np.testing.assert_array_equal(getattr(p, f), getattr(r, f))
        assert p.time_from_start == r.time_from_start


@pytest.mark.parametrize('n_samples', [137, 200, 25])
def test_reference_windows_are_the_defined_rows_wrapping_or_not(n_samples):
    rng = np.random.default_rng(n_samples)
    traj = _traj(rng, n_samples)
    ctrl = _ctrl(traj)
    calls = []
    real = rm.joint_trajectory
    try:
        rm.joint_trajectory = lambda *a, **k: calls.append(1) or real(*a, **k)
        msgs = [(now, ctrl._reference_message(now)) for now in range(0, 60 * REF, REF)]
    finally:
        rm.joint_trajectory = real
    wraps = 0
    for now, msg in msgs:
        _same(msg, _expected(now, traj, 0))
        first = now + (0 if now == 0 else REF)
        i0 = (first // STEP) % n_samples
        wraps += i0 + len(msg.points) > n_samples
    assert len(calls) == wraps  # only the wrapping windows take the general builder
    assert (wraps > 0) == (n_samples % 10 != 0)
    # the sealed (non-wrapping) messages' arrays are immutable: writing one's points raises;
    # a writeable one (the general builder's) is its own: writing it changes no other message
    a, b = ctrl._reference_message(3 * REF), ctrl._reference_message(3 * REF)
    if a.points[0].positions.flags.writeable:
        a.points[0].positions[:] = 1e9
    else:
        with pytest.raises(ValueError):
            a.points[0].positions[:] = 1e9
        with pytest.raises(ValueError):
            a.points[0].positions.setflags(write=True)
    _same(b, _expected(3 * REF, traj, 0))
    assert not np.shares_memory(traj.q, a.points[0].positions)


def test_reference_after_a_trajectory_switch_takes_the_new_trajectory():
    rng = np.random.default_rng(3)
    old, new = _traj(rng, 137), _traj(rng, 91)
    ctrl = _ctrl(old)
    ctrl._q = ctrl._qd = np.zeros(6)
    start = 40 * REF
    ctrl.switch_trajectory(new, start)
    for now in range(0, 80 * REF, REF):
        (topic, msg), *_ = ctrl.update(now)
        assert topic == '/reference'
        first = now + (0 if now == 0 else REF)
        traj, origin = (new, start) if first >= start else (old, 0)
        _same(msg, _expected(now, traj, origin))


def test_reference_falls_back_when_tables_or_names_are_not_the_trusted_ones():
    rng = np.random.default_rng(5)
    traj = _traj(rng, 137)
    ctrl = _ctrl(traj)
    _same(ctrl._reference_message(REF), _expected(REF, traj, 0))
    # tables replaced by writeable copies (another table: not the stack made before)
    traj.q = traj.q + 1.0
    _same(ctrl._reference_message(2 * REF), _expected(2 * REF, traj, 0))
    traj.qd = traj.qd.copy()
    traj.qd[25] = np.nan  # the general builder's error, as before
    with pytest.raises(ValueError, match='velocities must be finite'):
        ctrl._reference_message(REF)
    # names changed after construction: the general builder's checks and errors
    traj2 = _traj(rng, 137)
    ctrl2 = _ctrl(traj2)
    _same(ctrl2._reference_message(REF), _expected(REF, traj2, 0))
    ctrl2.joint_names[1] = ctrl2.joint_names[0]
    with pytest.raises(ValueError, match='duplicates'):
        ctrl2._reference_message(2 * REF)
    ctrl2.joint_names[1] = 'other'
    names = list(JOINT_NAMES)
    names[1] = 'other'
    msg = ctrl2._reference_message(2 * REF)
    assert rm.serialize(msg) == rm.serialize(_expected(2 * REF, traj2, 0, names))
    # a deep copy of a fast message is the same message
    _same(copy.deepcopy(ctrl._reference_message(0)), _expected(0, traj, 0))


def test_commands_are_the_numpy_laws_and_stay_unchanged_after_later_steps():
    rng = np.random.default_rng(11)
    traj = _traj(rng, 137)
    fast, ref = _ctrl(traj), _ctrl(traj)
    ref._compiled = False  # the numpy expressions
    kept = []
    for k in range(250):
        now = k * STEP
        if k % 10 == 0:  # feedforward for the next 20 steps, as the learner sends it
            ff = rm.joint_trajectory(now, list(JOINT_NAMES), np.arange(20) * STEP,
                                     rng.normal(size=(20, 6)), None, None,
                                     rng.normal(scale=30.0, size=(20, 6)))
            for c in (fast, ref):
                c.receive('/feedforward', ff)
        js = rm.joint_state(now + 1, list(JOINT_NAMES), rng.normal(size=6),
                            rng.normal(size=6), np.zeros(6))
        for c in (fast, ref):
            c.receive('/joint_states', js)
        a, b = fast.update(now), ref.update(now)
        assert [t for t, _ in a] == [t for t, _ in b]
        cmd_a, cmd_b = a[-1][1], b[-1][1]
        np.testing.assert_array_equal(cmd_a.data, cmd_b.data)
        np.testing.assert_array_equal(fast.last_error, ref.last_error)
        np.testing.assert_array_equal(fast.last_tau, ref.last_tau)
        assert fast.last_tau is cmd_a.data and not fast.last_tau.flags.writeable
        kept.append((cmd_a, cmd_a.data.copy(), fast.last_error, fast.last_error.copy()))
    assert fast.feedforward_missing == ref.feedforward_missing
    for cmd, data, err, err_copy in kept:  # nothing of a step is written by a later one
        np.testing.assert_array_equal(cmd.data, data)
        np.testing.assert_array_equal(err, err_copy)
    assert len({id(c.data) for c, *_ in kept}) == len(kept)
