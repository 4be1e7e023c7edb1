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
The closed loop's fast paths give exactly what the general code gives.

* ``ros_messages.serialize_cdr`` (hand-written CDR writers for the 1 kHz types) against the
  rosbags serialiser, byte for byte, on random messages and on unusual ones (fallbacks);
* the vectorised ``parse_joint_trajectory`` against its general path (the fast path disabled);
* ``RigidBodyPrior`` on a batch against one ``pinocchio.rnea`` call per row.
"""

from __future__ import annotations

from inverse_dynamics_learner import ros_messages as rm
import numpy as np
import pinocchio as pin
import pytest
from stubs import general_parse_joint_trajectory

RNG = np.random.default_rng(7)


def _rosbags(msg):
    return bytes(rm.TYPESTORE.serialize_cdr(msg, msg.__msgtype__, little_endian=True))


def _names(n):
    return [('j' * int(RNG.integers(1, 9))) + str(i) + ('é' * int(RNG.integers(0, 2)))
            for i in range(n)]


@pytest.mark.parametrize('trial', range(40))
def test_fast_cdr_equals_rosbags_on_random_messages(trial):
    n = int(RNG.integers(1, 8))
    names = _names(n)
    frame = 'f' * int(RNG.integers(0, 7))
    stamp = int(RNG.integers(0, 2**40))

    def vec():
        return RNG.normal(size=n) if RNG.random() < 0.7 else None

    msgs = [rm.joint_state(stamp, names, RNG.normal(size=n), vec(), vec(), frame_id=frame),
            rm.clock(stamp),
            rm.float64_multiarray(RNG.normal(size=int(RNG.integers(0, 9))))]
    k = int(RNG.integers(1, 5))

    def mat():
        return RNG.normal(size=(k, n)) if RNG.random() < 0.6 else None

    times = np.cumsum(RNG.integers(1, 10**9, size=k))
    msgs.append(rm.joint_trajectory(stamp, names, times, mat(), mat(), mat(), mat(),
                                    frame_id=frame))
    for msg in msgs:
        assert bytes(rm.serialize_cdr(msg, msg.__msgtype__)) == _rosbags(msg), msg.__msgtype__


def test_fast_cdr_falls_back_on_unusual_fields():
    names = ['a', 'b']
    msg = rm.joint_state(1, names, np.zeros(2), np.zeros(2), np.zeros(2))
    msg.position = np.array([1.0, 2.0], dtype='>f8')  # foreign byte order
    assert bytes(rm.serialize_cdr(msg, rm.JOINT_STATE)) == _rosbags(msg)
    arr = rm.float64_multiarray(np.arange(3.0))
    arr.layout.dim = [rm.TYPESTORE.types['std_msgs/msg/MultiArrayDimension'](
        label='x', size=3, stride=3)]
    assert bytes(rm.serialize_cdr(arr, rm.FLOAT64_MULTIARRAY)) == _rosbags(arr)
    traj = rm.joint_trajectory(1, names, [0, 5], np.ones((2, 2)))
    traj.points[1].positions = np.arange(4.0)[::2]  # a strided view (rosbags refuses it)
    fast = bytes(rm.serialize_cdr(traj, rm.JOINT_TRAJECTORY))
    traj.points[1].positions = np.ascontiguousarray(traj.points[1].positions)
    assert fast == _rosbags(traj)
    diag = rm.diagnostic_array(3, 'n', 'hw', {'a': 1.5})
    assert bytes(rm.serialize_cdr(diag, rm.DIAGNOSTIC_ARRAY)) == _rosbags(diag)


@pytest.mark.parametrize('trial', range(10))
def test_vectorised_trajectory_parser_equals_general_path(trial):
    n, k = 6, int(RNG.integers(1, 12))
    names = [f'joint_{i + 1}' for i in range(n)]
    fields = [RNG.normal(size=(k, n)) if RNG.random() < 0.7 else None for _ in range(4)]
    fields[0] = RNG.normal(size=(k, n))
    msg = rm.joint_trajectory(int(RNG.integers(0, 2**40)), names,
                              np.cumsum(RNG.integers(1, 10**6, size=k)), *fields)
    want = list(RNG.permutation(names)) if trial % 2 else names
    fast = rm.parse_joint_trajectory(msg, want)
    slow = general_parse_joint_trajectory(msg, want, ('positions',))
    assert fast.stamp_ns == slow.stamp_ns
    for a, b in zip(fast[1:], slow[1:], strict=True):
        if b is None:
            assert a is None
        else:
            np.testing.assert_array_equal(a, b)
            assert a.dtype == b.dtype and a.shape == b.shape
    fast.positions[:] = 0.0  # the result owns its data
    assert not np.all(msg.points[0].positions == 0.0)


@pytest.mark.parametrize('edit, reason', [
    (lambda m: setattr(m.points[2], 'velocities', np.array([0, 1, np.nan, 3, 4, 5.0])),
     'nonfinite'),
    (lambda m: setattr(m.points[1], 'positions', np.zeros((6, 1))), 'length'),
    (lambda m: setattr(m.points[1], 'positions', np.zeros(5)), 'length'),
    (lambda m: setattr(m.points[0], 'velocities', np.zeros(0)), 'length'),
    (lambda m: setattr(m.points[3].time_from_start, 'nanosec', 2 * 10**9), 'stamp'),
    (lambda m: setattr(m, 'joint_names', m.joint_names[:5] + ['x']), 'names'),
])
def test_vectorised_trajectory_parser_rejects_like_general_path(edit, reason):
    names = [f'joint_{i + 1}' for i in range(6)]
    msg = rm.joint_trajectory(0, names, np.arange(5) * 1000, RNG.normal(size=(5, 6)),
                              RNG.normal(size=(5, 6)))
    edit(msg)
    with pytest.raises(rm.MessageError) as fast:
        rm.parse_joint_trajectory(msg, names)
    with pytest.raises(rm.MessageError) as slow:
        general_parse_joint_trajectory(msg, names, ('positions',))
    assert fast.value.reason == slow.value.reason == reason
    assert str(fast.value) == str(slow.value)


def test_list_fields_are_accepted_like_the_general_path():
    names = ['a', 'b']
    msg = rm.joint_trajectory(0, names, [0, 5], np.ones((2, 2)))
    msg.points[0].positions = [1, 2]  # ints in a list: the general path converts them
    got = rm.parse_joint_trajectory(msg, names)
    np.testing.assert_array_equal(got.positions, [[1.0, 2.0], [1.0, 1.0]])
    assert got.positions.dtype == np.float64


def test_rigid_body_prior_batch_matches_rnea_per_row():
    from inverse_dynamics_learner.priors import RigidBodyPrior

    model = pin.buildSampleModelManipulator()
    prior = RigidBodyPrior(model, 'full', friction=lambda qd: 0.5 * qd)
    n = model.nv
    X = RNG.normal(size=(9, 3 * n))
    data = model.createData()
    want = np.array([pin.rnea(model, data, x[:n], x[n:2 * n], x[2 * n:]) for x in X])
    np.testing.assert_allclose(prior(X), want + 0.5 * X[:, n:2 * n], rtol=0, atol=1e-12)
    grav = RigidBodyPrior(model, 'gravity')
    want_g = np.array([pin.computeGeneralizedGravity(model, data, x[:n]) for x in X])
    np.testing.assert_allclose(grav(X), want_g, rtol=0, atol=1e-12)
