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
Issue 12, sixth pass (recording and runner): each fast path against a second implementation.

* ``ros_messages.serialize_cdr`` / ``cdr_serializer`` for JointState (cached layout of the
  constant parts), Clock and Float64MultiArray (one ``struct`` call for the fixed part):
  bytes against rosbags' ``TYPESTORE.serialize_cdr``, through cache hits, misses (names,
  frame id, lengths), odd field values (which must fall back to rosbags and give its bytes
  or its error) and later edits of a serialised message.
* ``McapRecorder.write``'s common case: the whole file against the general write path
  (``publish_time_ns`` given), and readable by mcap and rosbags.
* ``Runner``: its per-step bookkeeping (time accumulators per component type, subscriber
  table resolved at construction) against a direct model of the schedule, and its batch
  hand-over to a recorder that refuses a message (dropped, the later ones kept).
"""

from __future__ import annotations

from pathlib import Path
import subprocess
import sys

from inverse_dynamics_learner import ros_messages as rm
from inverse_dynamics_learner.recording import (
    CONVENTION_TOPICS,
    McapRecorder,
    read_messages,
    summarize,
    ZSTD_LEVEL,
)
from mcap.reader import make_reader
import numpy as np
import pytest
from stubs import rosbags_cdr

NAMES = [f'joint_{i}' for i in range(1, 7)]


def _both(msg):
    """Return the bytes of serialize_cdr and of the bound serialiser (must be equal)."""
    a = bytes(rm.serialize_cdr(msg, msg.__msgtype__))
    b = bytes(rm.cdr_serializer(msg.__msgtype__)(msg))
    assert a == b
    return a


def _outcome(fn, msg):
    """Return ('ok', bytes) or ('error', exception type) of fn(msg)."""
    try:
        return 'ok', bytes(fn(msg))
    except Exception as exc:  # noqa: BLE001 - the type is what is compared
        return 'error', type(exc)


def _js(rng, names=NAMES, frame_id='', n=6, nv=None, ne=None, stamp_ns=None):
    nv = n if nv is None else nv
    ne = n if ne is None else ne
    stamp = int(rng.integers(0, 2**40)) if stamp_ns is None else stamp_ns
    msg = rm.joint_state(stamp, names[:n] if len(names) >= n else names,
                         rng.standard_normal(n), frame_id=frame_id)
    msg.velocity = rng.standard_normal(nv)
    msg.effort = rng.standard_normal(ne)
    return msg


def test_joint_state_cdr_equals_rosbags_through_layout_hits_and_misses():
    rng = np.random.default_rng(0)
    cases = []
    for _ in range(5):
        cases.append(_js(rng))  # hits of one layout
    cases += [_js(rng, names=['a', 'bb', 'ccc', 'dddd', 'eeeee', 'ffffff']),  # other names
              _js(rng, frame_id='base_link'), _js(rng, frame_id='x'),  # other frame ids
              _js(rng, nv=0, ne=0), _js(rng, ne=0), _js(rng, nv=0),  # empty sequences
              _js(rng, names=NAMES[:3], n=3), _js(rng, names=[], n=0),
              _js(rng, names=['é', 'ß', 'x' * 37, 'y', 'z', 'w']),  # multi-byte UTF-8
              _js(rng)]
    for stamp in (0, 2**31 * 10**9 - 1, 999_999_999, 10**9):
        cases.append(_js(rng, stamp_ns=stamp))
    for msg in cases + cases[::-1]:  # every order of hits and misses
        assert _both(msg) == rosbags_cdr(msg)


def test_joint_state_layout_is_not_changed_by_edits_of_a_serialised_message():
    rng = np.random.default_rng(1)
    msg = _js(rng)
    first = _both(msg)
    assert first == rosbags_cdr(msg)
    msg.name[2] = 'renamed'  # the layout keeps its own copy of the names
    assert _both(msg) == rosbags_cdr(msg) != first
    msg.name = tuple(msg.name)  # a tuple of names: the general layout, same bytes
    assert _both(msg) == rosbags_cdr(msg)
    msg.header.frame_id = 'f'
    assert _both(msg) == rosbags_cdr(msg)
    other = _js(rng)
    assert _both(other) == rosbags_cdr(other)


def test_joint_state_strided_arrays_serialise_like_their_contiguous_copies():
    rng = np.random.default_rng(2)
    msg = _js(rng)
    base = rng.standard_normal(12)
    msg.position = base[::2]  # a strided view (rosbags refuses those; the values count)
    want = _js(rng)
    want.header, want.velocity, want.effort = msg.header, msg.velocity, msg.effort
    want.position = np.ascontiguousarray(base[::2])
    assert _both(msg) == rosbags_cdr(want)


@pytest.mark.parametrize('edit', [
    lambda m: setattr(m, 'position', m.position.astype(np.float32)),
    lambda m: setattr(m, 'velocity', list(m.velocity)),
    lambda m: setattr(m, 'effort', m.effort.reshape(2, 3)),
    lambda m: setattr(m, 'name', ['a', 2, 'c', 'd', 'e', 'f']),
    lambda m: setattr(m, 'name', [np.array([1.0, 2.0])] * 6),
    lambda m: setattr(m, 'name', 'abcdef'),
    lambda m: setattr(m.header, 'frame_id', None),
    lambda m: setattr(m.header, 'frame_id', b'bytes'),
    lambda m: setattr(m.header.stamp, 'sec', 2**31),
    lambda m: setattr(m.header.stamp, 'nanosec', -1),
    lambda m: setattr(m.header.stamp, 'sec', 1.5),
    lambda m: setattr(m, 'name', ['\udcff'] * 6),
], ids=['float32', 'list', '2-D', 'int name', 'array names', 'str names', 'no frame id',
        'bytes frame id', 'sec overflow', 'negative nanosec', 'float sec', 'surrogate'])
def test_joint_state_odd_values_give_rosbags_bytes_or_its_error(edit):
    rng = np.random.default_rng(3)
    warm = _js(rng)
    assert _both(warm) == rosbags_cdr(warm)  # a cached layout exists
    msg = _js(rng)
    edit(msg)
    want = _outcome(rosbags_cdr, msg)
    assert _outcome(lambda m: rm.serialize_cdr(m, rm.JOINT_STATE), msg) == want
    assert _outcome(rm.cdr_serializer(rm.JOINT_STATE), msg) == want
    assert _both(warm) == rosbags_cdr(warm)  # and the cache still serves the common case


@pytest.mark.parametrize('stamp', [0, 1, 999_999_999, 10**9, 123_456_789_012, 2**31 * 10**9 - 1])
def test_clock_cdr_equals_rosbags(stamp):
    msg = rm.clock(stamp)
    assert _both(msg) == rosbags_cdr(msg)


@pytest.mark.parametrize('sec, nanosec', [(2**31, 0), (-2**31 - 1, 0), (0, 2**32), (0, -1),
                                          (0.5, 0)])
def test_clock_out_of_range_gives_rosbags_error(sec, nanosec):
    msg = rm.clock(0)
    msg.clock.sec, msg.clock.nanosec = sec, nanosec
    want = _outcome(rosbags_cdr, msg)
    assert want[0] == 'error'
    assert _outcome(lambda m: rm.serialize_cdr(m, rm.CLOCK), msg) == want
    assert _outcome(rm.cdr_serializer(rm.CLOCK), msg) == want
    msg.clock.sec, msg.clock.nanosec = -2**31, 0  # the int32 minimum is a valid stamp
    assert _both(msg) == rosbags_cdr(msg)


@pytest.mark.parametrize('n', [0, 1, 6, 7])
@pytest.mark.parametrize('offset', [0, 3, 2**32 - 1])
def test_float64_multiarray_cdr_equals_rosbags(n, offset):
    msg = rm.float64_multiarray(np.random.default_rng(n).standard_normal(n))
    msg.layout.data_offset = offset
    assert _both(msg) == rosbags_cdr(msg)


@pytest.mark.parametrize('edit', [
    lambda m: m.layout.dim.append(rm.TYPESTORE.types['std_msgs/msg/MultiArrayDimension'](
        label='x', size=6, stride=6)),
    lambda m: setattr(m, 'data', m.data.astype(np.float32)),
    lambda m: setattr(m, 'data', m.data[::2]),
    lambda m: setattr(m, 'data', list(m.data)),
    lambda m: setattr(m.layout, 'data_offset', 2**32),
    lambda m: setattr(m.layout, 'data_offset', -1),
], ids=['dim', 'float32', 'strided', 'list', 'offset overflow', 'negative offset'])
def test_float64_multiarray_odd_values_follow_rosbags(edit):
    msg = rm.float64_multiarray(np.arange(6.0))
    edit(msg)
    want = _outcome(rosbags_cdr, msg)
    if type(msg.data) is np.ndarray and want[0] == 'error' and not msg.data.flags.c_contiguous:
        # rosbags refuses strided views; the values of the view are what is written
        copy = rm.float64_multiarray(np.ascontiguousarray(msg.data))
        want = ('ok', rosbags_cdr(copy))
    assert _outcome(lambda m: rm.serialize_cdr(m, rm.FLOAT64_MULTIARRAY), msg) == want
    assert _outcome(rm.cdr_serializer(rm.FLOAT64_MULTIARRAY), msg) == want


def test_bound_serialiser_of_other_types_and_unknown_type():
    diag = rm.diagnostic_array(5, 'learner', 'hw', {'a': 1.5, 'b': 'x'})
    assert bytes(rm.cdr_serializer(rm.DIAGNOSTIC_ARRAY)(diag)) == rosbags_cdr(diag)
    with pytest.raises(ValueError, match='typename must be a ROS 2 Jazzy message type'):
        rm.cdr_serializer('pkg/msg/Nope')


def test_bound_serialiser_generates_the_rosbags_codecs_when_bound():
    """The type's rosbags codecs exist once bound (first use, not inside the loop)."""
    code = (
        'from inverse_dynamics_learner import ros_messages as rm\n'
        'before = rm.DIAGNOSTIC_ARRAY in rm.TYPESTORE.cache\n'
        'rm.cdr_serializer(rm.DIAGNOSTIC_ARRAY)\n'
        'print(before, rm.DIAGNOSTIC_ARRAY in rm.TYPESTORE.cache,'
        ' "diagnostic_msgs/msg/KeyValue" in rm.TYPESTORE.cache)\n'
    )
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True, cwd=Path(__file__).resolve().parents[1])
    assert out.stdout.split() == ['False', 'True', 'True']


def _messages(k_steps=2500):
    """Return a stream like the closed loop's: 1 kHz JointState, Clock, command, 100 Hz rest."""
    rng = np.random.default_rng(7)
    out = []
    for k in range(k_steps):
        t = k * 1_000_000
        out.append(('/joint_states', rm.joint_state(t, NAMES, *rng.standard_normal((3, 6))), t))
        out.append(('/clock', rm.clock(t), t))
        out.append(('/effort_controller/commands',
                    rm.float64_multiarray(rng.standard_normal(6)), t))
        if k % 10 == 0:
            traj = rm.joint_trajectory(t, NAMES, np.arange(1, 11) * 1_000_000,
                                       positions=rng.standard_normal((10, 6)),
                                       velocities=rng.standard_normal((10, 6)),
                                       accelerations=rng.standard_normal((10, 6)))
            out.append(('/reference', traj, t))
        if k % 1000 == 0:
            out.append(('/learner/diagnostics',
                        rm.diagnostic_array(t, 'learner', 'sim', {'n': k}), t))
    return out


def test_recorder_common_write_path_gives_the_general_path_file(tmp_path: Path):
    msgs = _messages()
    (tmp_path / 'a').mkdir()
    (tmp_path / 'b').mkdir()
    fast, slow = tmp_path / 'a' / 'run.mcap', tmp_path / 'b' / 'run.mcap'  # (same name)
    # a small chunk size, so that many chunks are cut in the middle of the stream
    with McapRecorder(fast, CONVENTION_TOPICS, chunk_size=64 * 1024) as rec:
        for topic, msg, t in msgs:
            rec.write(topic, msg, t)
    with McapRecorder(slow, CONVENTION_TOPICS, chunk_size=64 * 1024) as rec:
        for topic, msg, t in msgs:
            rec.write(topic, msg, t, publish_time_ns=t)  # the general path
    assert fast.read_bytes() == slow.read_bytes()
    info = summarize(fast)
    assert info.message_count == len(msgs) and info.chunk_count > 5
    assert info.compression == {'zstd'}
    with open(fast, 'rb') as fh:  # mcap's reader checks every chunk's CRC
        got = [(c.topic, m.log_time, m.data) for _s, c, m in make_reader(fh).iter_messages(
            log_time_order=False)]
    assert got == [(topic, t, rosbags_cdr(msg)) for topic, msg, t in msgs]
    decoded = list(read_messages(fast))  # rosbags decodes every message
    assert len(decoded) == len(msgs)
    assert [d.topic for d in decoded].count('/clock') == 2500


def test_zstd_level_is_libmcaps_default_for_rosbag2_jazzy():
    # libmcap v1.3.0 (vendored by rosbag2 Jazzy) maps CompressionLevel::Default to zstd 1
    assert ZSTD_LEVEL == 1


class _Comp:
    """A component that logs its calls; two instances may share a type (one timer)."""

    def __init__(self, log, name, period_ns, inputs, outputs, produce):
        self.log, self.name, self.period_ns = log, name, period_ns
        self.inputs, self.outputs, self._produce = inputs, outputs, produce

    def receive(self, topic, msg):
        self.log.append(('receive', self.name, topic, msg))

    def update(self, now_ns):
        self.log.append(('update', self.name, now_ns))
        return self._produce(now_ns)


class _Other(_Comp):
    """A second component type (its own timer)."""


def _graph(log):
    a = _Comp(log, 'a', 1000, {'/y': 't'}, {'/x': 't', '/z': 't'},
              lambda now: [('/x', now), ('/z', -now)] if now % 3000 == 0 else [('/x', now)])
    b = _Comp(log, 'b', 2000, {'/x': 't', '/z': 't'}, {'/y': 't'}, lambda now: [('/y', now)])
    c = _Other(log, 'c', 5000, {'/x': 't', '/y': 't'}, {}, lambda now: [])
    return [a, b, c]


def _model(components, steps, step_ns):
    """Return the runner's contract: call order and deliveries, counts, recorded triples."""
    log, counts, recorded = [], {}, []
    subs = {}
    for comp in components:
        for topic in comp.inputs:
            subs.setdefault(topic, []).append(comp)
    for k in range(steps):
        now = k * step_ns
        for comp in components:
            if now % comp.period_ns:
                continue
            log.append(('update', comp.name, now))
            for topic, msg in comp._produce(now):
                counts[topic] = counts.get(topic, 0) + 1
                recorded.append((topic, msg, now))
                for sub in subs.get(topic, []):
                    log.append(('receive', sub.name, topic, msg))
    return log, counts, recorded


class _Keep:
    """A recorder that keeps what it is given and refuses the listed (topic, msg)."""

    def __init__(self, refuse=()):
        self.messages, self.refuse = [], set(refuse)

    def write(self, topic, msg, log_time_ns):
        if (topic, msg) in self.refuse:
            raise ValueError(f'refused {topic} {msg}')
        self.messages.append((topic, msg, log_time_ns))


@pytest.mark.parametrize('batch', [1, 5, 64])
def test_runner_steps_like_a_model_of_its_schedule(batch):
    from sim_node.runner import Runner

    log = []
    comps = _graph(log)
    rec = _Keep()
    runner = Runner(comps, step_ns=1000, recorder=rec, record_batch=batch)
    runner.run(61)
    want_log, want_counts, want_recorded = _model(_graph([]), 61, 1000)
    assert log == want_log
    assert dict(runner.message_counts) == want_counts
    assert rec.messages == want_recorded
    seconds = runner.seconds_by_component
    assert list(seconds) == ['_Comp', '_Other']  # by type name: a and b share a timer
    assert all(v > 0 for v in seconds.values())
    seconds['_Comp'] = -1.0  # a copy: the runner's accounting is not changed through it
    assert runner.seconds_by_component['_Comp'] > 0


def test_runner_drops_a_refused_message_and_keeps_the_later_ones():
    from sim_node.runner import Runner

    log = []
    rec = _Keep(refuse={('/y', 4000)})
    runner = Runner(_graph(log), step_ns=1000, recorder=rec, record_batch=1000)
    for _ in range(10):
        runner.step()
    _l, _c, want = _model(_graph([]), 10, 1000)
    with pytest.raises(ValueError, match='refused /y 4000'):
        runner.flush_recording()
    i = want.index(('/y', 4000, 4000))
    assert rec.messages == want[:i]
    runner.flush_recording()  # what came after the refused message is still queued
    assert rec.messages == want[:i] + want[i + 1:]
    runner.flush_recording()  # nothing left, nothing twice
    assert rec.messages == want[:i] + want[i + 1:]
