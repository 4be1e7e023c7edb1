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
Fast paths of the closed loop's per-step work (fourth pass) against their reference paths.

Each fast path is compared with an independent implementation: the ``mcap`` library's record
writer, the message classes' own constructors and rosbags' CDR, the simulator's numpy path.
"""

from __future__ import annotations

from inverse_dynamics_learner import recording
from inverse_dynamics_learner import ros_messages as rm
from mcap.data_stream import RecordBuilder
from mcap.records import MessageIndex
import numpy as np
import pytest


@pytest.mark.parametrize('count', [1, 2, 7, 300])
def test_message_index_record_is_the_mcap_librarys_bytes(count):
    rng = np.random.default_rng(count)
    times = rng.integers(0, 2**63 - 1, count, dtype=np.int64).tolist()
    offsets = rng.integers(0, 2**40, count, dtype=np.int64).tolist()
    flat = [v for pair in zip(times, offsets, strict=True) for v in pair]
    builder = RecordBuilder()
    MessageIndex(channel_id=count % 7 + 1, records=list(zip(times, offsets, strict=True))
                 ).write(builder)
    assert recording._message_index_record(count % 7 + 1, flat) == builder.end()


def _fields(obj):
    """Everything a message object holds, recursively: class, field order, values, dtypes."""
    if hasattr(obj, '__msgtype__') and hasattr(obj, '__dict__'):
        return (type(obj), [(k, _fields(v)) for k, v in vars(obj).items() if k != rm._BLOCKS])
    if isinstance(obj, list):
        return ('list', [_fields(x) for x in obj])
    if isinstance(obj, np.ndarray):
        return ('ndarray', obj.dtype.str, obj.shape, obj.tobytes(), obj.flags.writeable)
    return (type(obj), obj)


def _stamp(ns):
    return rm.Time(sec=ns // 10**9, nanosec=ns % 10**9)


@pytest.mark.parametrize('seed', range(4))
def test_builders_make_what_the_message_constructors_make(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 8))
    names = [f'j{i}' for i in range(n)]
    stamp = int(rng.integers(0, 2**31 * 10**9))
    q, qd, tau = (rng.standard_normal(n) for _ in range(3))
    frame = '' if seed % 2 else 'base'
    want = rm.JointState(header=rm.Header(stamp=_stamp(stamp), frame_id=frame), name=names,
                         position=q.copy(), velocity=qd.copy(), effort=tau.copy())
    assert _fields(rm.joint_state(stamp, names, q, qd, tau, frame_id=frame)) == _fields(want)
    want = rm.JointState(header=rm.Header(stamp=_stamp(stamp), frame_id=''), name=names,
                         position=q.copy(), velocity=rm._EMPTY, effort=rm._EMPTY)
    assert _fields(rm.joint_state(stamp, names, q)) == _fields(want)
    assert _fields(rm.clock(stamp)) == _fields(rm.Clock(clock=_stamp(stamp)))
    want = rm.Float64MultiArray(layout=rm.MultiArrayLayout(dim=[], data_offset=0),
                                data=tau.copy())
    assert _fields(rm.float64_multiarray(tau)) == _fields(want)
    k = int(rng.integers(1, 12))
    times = np.cumsum(rng.integers(1, 3 * 10**9, k))
    blocks = [rng.standard_normal((k, n)) if rng.random() < 0.7 else None for _ in range(4)]
    rows = [[rm._EMPTY] * k if b is None else [r.copy() for r in b] for b in blocks]
    points = [rm.JointTrajectoryPoint(positions=p, velocities=v, accelerations=a, effort=e,
                                      time_from_start=rm.Duration(sec=t // 10**9,
                                                                  nanosec=t % 10**9))
              for p, v, a, e, t in zip(*rows, times.tolist(), strict=True)]
    want = rm.JointTrajectory(header=rm.Header(stamp=_stamp(stamp), frame_id=frame),
                              joint_names=names, points=points)
    got = rm.joint_trajectory(stamp, names, times, *blocks, frame_id=frame)
    assert _fields(got) == _fields(want)
    assert rm.serialize_cdr(got, rm.JOINT_TRAJECTORY) == bytes(
        rm.TYPESTORE.serialize_cdr(want, rm.JOINT_TRAJECTORY, little_endian=True))
