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
Issue 12, seventh pass (recording): each fast path against a second implementation.

* ``McapRecorder.write_many`` against the per-message ``write`` (and through it the general
  path): whole files byte for byte, over many chunks and batch sizes, and with refused
  messages (unknown topic, another type, bad or decreasing times, a closed recorder) and
  messages the fast CDR writers hand to rosbags in the middle of a batch: the same errors,
  the same file, the iterator left just past the refused message.
* ``Runner.flush_recording`` handing its batches to ``write_many``: the file of a recorder
  without ``write_many`` (per-message path), also when a message is refused.
* The files are read back by mcap's reader (chunk CRCs) and decoded by rosbags.
"""

from __future__ import annotations

from pathlib import Path

from inverse_dynamics_learner import ros_messages as rm
from inverse_dynamics_learner.recording import (
    CONVENTION_TOPICS,
    McapRecorder,
    read_messages,
    summarize,
)
from mcap.reader import make_reader
import numpy as np
import pytest
from stubs import rosbags_cdr

NAMES = [f'joint_{i}' for i in range(1, 7)]


def _stream(k_steps=2500, seed=7):
    """Return a stream like the closed loop's: 1 kHz JointState, Clock, command, 100 Hz rest."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(k_steps):
        t = k * 1_000_000
        out.append(('/joint_states', rm.joint_state(t, NAMES, *rng.standard_normal((3, 6))), t))
        out.append(('/clock', rm.clock(t), t))
        out.append(('/effort_controller/commands',
                    rm.float64_multiarray(rng.standard_normal(6)), t))
        if k % 10 == 0:
            times = np.arange(20) * 1_000_000
            out.append(('/reference', rm.joint_trajectory(
                t, NAMES, times, positions=rng.standard_normal((20, 6)),
                velocities=rng.standard_normal((20, 6)),
                accelerations=rng.standard_normal((20, 6))), t))
            out.append(('/feedforward', rm.joint_trajectory(
                t, NAMES, times, positions=rng.standard_normal((20, 6)),
                velocities=rng.standard_normal((20, 6)),
                accelerations=rng.standard_normal((20, 6)),
                efforts=rng.standard_normal((20, 6))), t))
        if k % 1000 == 0:
            out.append(('/learner/diagnostics',
                        rm.diagnostic_array(t, 'learner', 'sim', {'n': k}), t))
    return out


def _feed(rec, items, batch, many):
    """
    Write ``items`` in batches, continuing after each refused message like the runner does.

    Returns the (error type, message) of every refusal in order.
    """
    errors = []
    for start in range(0, len(items), batch):
        it = iter(items[start:start + batch])
        while True:
            try:
                if many:
                    rec.write_many(it)
                else:
                    for topic, msg, t in it:
                        rec.write(topic, msg, t)
                break
            except Exception as exc:  # noqa: BLE001 - the type and text are compared
                errors.append((type(exc), str(exc)))
    return errors


def _files(tmp_path, items, batch, chunk_size=64 * 1024, close=True):
    """Record ``items`` per message and with write_many; return both paths and both errors."""
    paths, errors = [], []
    for name, many in (('each', False), ('many', True)):
        (tmp_path / name).mkdir(exist_ok=True)
        path = tmp_path / name / 'run.mcap'  # (same file name: it is in the metadata)
        rec = McapRecorder(path, CONVENTION_TOPICS, chunk_size=chunk_size)
        errors.append(_feed(rec, items, batch, many))
        if close:
            rec.close()
        paths.append(path)
    return paths, errors


@pytest.mark.parametrize('batch', [1, 7, 64, 100_000])
def test_write_many_gives_the_per_message_file(tmp_path: Path, batch):
    items = _stream()
    (each, many), (e1, e2) = _files(tmp_path, items, batch)
    assert e1 == e2 == []
    assert many.read_bytes() == each.read_bytes()
    info = summarize(many)
    assert info.message_count == len(items) and info.chunk_count > 5
    with open(many, 'rb') as fh:  # mcap's reader checks every chunk's CRC
        got = [(c.topic, m.log_time, m.data) for _s, c, m in make_reader(fh).iter_messages(
            log_time_order=False)]
    assert got == [(topic, t, rosbags_cdr(msg)) for topic, msg, t in items]
    decoded = list(read_messages(many))  # rosbags decodes every message
    assert [(d.topic, d.log_time_ns) for d in decoded] == [(x, t) for x, _m, t in items]


def test_write_many_with_the_default_chunk_size_and_a_general_path_reference(tmp_path):
    items = _stream(4000, seed=3)
    (each, many), _errors = _files(tmp_path, items, 64, chunk_size=768 * 1024)
    (tmp_path / 'general').mkdir()
    general = tmp_path / 'general' / 'run.mcap'
    with McapRecorder(general, CONVENTION_TOPICS) as rec:
        for topic, msg, t in items:
            rec.write(topic, msg, t, publish_time_ns=t)  # the general path
    assert many.read_bytes() == each.read_bytes() == general.read_bytes()
    assert summarize(many).chunk_count >= 2


def _odd_stream():
    """Return a stream with refused and unusual messages in the middle of batches."""
    items = _stream(300, seed=11)
    js = rm.joint_state(5, NAMES, np.zeros(6))
    f32 = rm.joint_state(7, NAMES, np.zeros(6))
    f32.position = f32.position.astype(np.float32)  # handed to rosbags, which refuses it
    overflow = rm.clock(0)
    overflow.clock.sec = 2**31  # rosbags raises its own error: nothing written
    renamed = rm.clock(0)
    renamed.__msgtype__ = 'other/msg/Type'  # an instance that says it is another type
    other_class = rm.TYPESTORE.types[rm.CLOCK](clock=rm.clock(3).clock)  # (constructor)
    dim = rm.float64_multiarray(np.arange(6.0))
    dim.layout.dim.append(rm.TYPESTORE.types['std_msgs/msg/MultiArrayDimension'](
        label='x', size=6, stride=6))
    odd_commands = [dim, rm.float64_multiarray(np.zeros(0)), rm.float64_multiarray(np.ones(7))]
    for edit in (lambda m: setattr(m, 'data', m.data.astype(np.float32)),
                 lambda m: setattr(m, 'data', m.data[::2]),
                 lambda m: setattr(m, 'data', list(m.data)),
                 lambda m: setattr(m, 'data', m.data.reshape(2, 3)),
                 lambda m: setattr(m.layout, 'data_offset', 2**32),
                 lambda m: setattr(m.layout, 'data_offset', 7),
                 lambda m: setattr(m, 'layout', None)):
        odd_commands.append(rm.float64_multiarray(np.arange(6.0)))
        edit(odd_commands[-1])
    odd_clocks = []
    for sec, nanosec in ((-2**31, 0), (2**31 - 1, 999_999_999), (0, 2**32), (1.5, 0),
                         (np.int64(4), np.uint32(5))):
        odd_clocks.append(rm.clock(0))
        odd_clocks[-1].clock.sec, odd_clocks[-1].clock.nanosec = sec, nanosec
    no_clock = rm.clock(0)
    del no_clock.clock
    odd_clocks.append(no_clock)
    near = lambda t: t  # noqa: E731 - the time of the message the edit is put before
    edits = [
        (5, '/nope', js, near),  # unknown topic
        (40, '/clock', js, near),  # another type
        (80, '/joint_states', js, lambda t: t - 2_000_000),  # back in time on its topic
        (81, '/joint_states', js, lambda t: -1),  # negative
        (82, '/joint_states', js, lambda t: 2**63),  # too large
        (83, '/joint_states', js, float),  # not an int
        (84, '/joint_states', js, lambda t: True),  # a bool
        (85, '/effort_controller/commands', rm.float64_multiarray(np.ones(6)),
         np.int64),  # an integer type: accepted
        (120, '/clock', overflow, near),
        (121, '/clock', renamed, near),
        (130, '/joint_states', f32, near),
        (131, '/clock', other_class, near),
        # a time before the latest of other topics but not of its own: accepted
        (200, '/learner/diagnostics', rm.diagnostic_array(1, 'l', 'h', {'a': 1}),
         lambda t: 1_000_000),
    ]
    edits += [(140 + 3 * i, '/effort_controller/commands', m, near)
              for i, m in enumerate(odd_commands)]
    edits += [(230 + 2 * i, '/clock', m, near) for i, m in enumerate(odd_clocks)]
    for offset, (pos, topic, msg, when) in enumerate(edits):
        items.insert(pos + offset, (topic, msg, when(items[pos + offset][2])))
    return items


@pytest.mark.parametrize('batch', [1, 3, 64, 100_000])
def test_write_many_refuses_and_falls_back_like_write(tmp_path: Path, batch):
    items = _odd_stream()
    (each, many), (e1, e2) = _files(tmp_path, items, batch, chunk_size=8 * 1024)
    assert e1 == e2
    # (refused: 7 by the recorder's checks, 11 by rosbags; the others are in both files,
    # some of them serialised by rosbags after the fast writer gave up)
    assert len(e1) == 18
    assert [t for t, _text in e1].count(ValueError) >= 9
    assert many.read_bytes() == each.read_bytes()
    assert summarize(many).chunk_count > 3
    assert len(list(read_messages(many))) == len(items) - 18


def test_write_many_leaves_the_iterator_just_past_a_refused_message(tmp_path: Path):
    items = _stream(20)
    bad = ('/joint_states', items[0][1], 0)  # back in time once t > 0 was written
    it = iter(items[:30] + [bad] + items[30:])
    with McapRecorder(tmp_path / 'run.mcap', CONVENTION_TOPICS) as rec:
        with pytest.raises(ValueError, match='went backwards'):
            rec.write_many(it)
        assert sum(rec.message_counts.values()) == 30
        assert next(it) == items[30]  # the one after the refused message
        rec.write_many(it)
        assert sum(rec.message_counts.values()) == len(items) - 1
    with McapRecorder(tmp_path / 'closed.mcap', CONVENTION_TOPICS) as rec:
        rec.close()
        it = iter(items[:3])
        with pytest.raises(ValueError, match='closed'):
            rec.write_many(it)
        assert next(it) == items[1]
    rec = McapRecorder(tmp_path / 'empty.mcap', CONVENTION_TOPICS)
    rec.write_many([])  # nothing to write: nothing happens
    rec.close()
    assert summarize(tmp_path / 'empty.mcap').message_count == 0


def test_write_many_state_after_an_error_then_more_writes(tmp_path: Path):
    """After a refusal inside write_many the recorder's state is what write leaves."""
    items = _stream(600)
    paths = []
    for name, many in (('each', False), ('many', True)):
        (tmp_path / name).mkdir()
        path = tmp_path / name / 'run.mcap'
        rec = McapRecorder(path, CONVENTION_TOPICS, chunk_size=16 * 1024)
        bad = rm.clock(0)
        bad.clock.nanosec = -1  # rosbags' error, raised by serialisation
        half = len(items) // 2
        batch = items[:half] + [('/clock', bad, items[half][2])] + items[half:]
        _feed(rec, batch, 10_000, many)
        rec.write('/clock', rm.clock(10**12), 10**12)  # the per-message path afterwards
        assert rec.message_counts['/clock'] == 601
        rec.close()
        paths.append(path)
    assert paths[0].read_bytes() == paths[1].read_bytes()


class _EachOnly:
    """A recorder that offers only ``write`` (the runner's per-message path)."""

    def __init__(self, rec):
        self._rec = rec

    def write(self, topic, msg, log_time_ns):
        self._rec.write(topic, msg, log_time_ns)


class _Source:
    """A component that publishes a prepared stream (by log time), some of it unrecordable."""

    def __init__(self, items):
        self.inputs, self.period_ns = {}, 1_000_000
        self.outputs = {topic: '' for topic, _m, _t in items}
        self._by_time = {}
        for topic, msg, t in items:
            self._by_time.setdefault(t, []).append((topic, msg))

    def update(self, now_ns):
        return self._by_time.get(now_ns, [])

    def receive(self, topic, msg):  # pragma: no cover - subscribes to nothing
        raise AssertionError


@pytest.mark.parametrize('every', [1, 64])
def test_runner_hands_batches_to_write_many_like_each_write(tmp_path: Path, every):
    from sim_node.runner import Runner

    items = _stream(700)
    items.insert(500, ('/unknown', rm.clock(1), items[499][2]))  # refused: dropped
    paths, errors = [], []
    for name in ('each', 'many'):
        (tmp_path / name).mkdir()
        path = tmp_path / name / 'run.mcap'
        rec = McapRecorder(path, CONVENTION_TOPICS, chunk_size=32 * 1024)
        runner = Runner([_Source(items)], recorder=_EachOnly(rec) if name == 'each' else rec,
                        record_batch=10**9)  # (flushed below, every `every` steps)
        got = []
        for k in range(700):
            runner.step()
            while k % every == 0 or k == 699:
                try:
                    runner.flush_recording()
                    break
                except ValueError as exc:  # the rest stays queued: flush again
                    got.append(str(exc))
        rec.close()
        paths.append(path)
        errors.append(got)
    assert errors[0] == errors[1] and len(errors[0]) == 1
    assert paths[0].read_bytes() == paths[1].read_bytes()
    assert summarize(paths[1]).message_count == len(items) - 1


def _outcome(fn, msg):
    """Return ('ok', bytes) or ('error', exception type) of fn(msg)."""
    try:
        return 'ok', bytes(fn(msg))
    except Exception as exc:  # noqa: BLE001 - the type is what is compared
        return 'error', type(exc)


def _traj(rng, k, counts, frame_id='', names=NAMES, t0=0):
    """Return a builder-made trajectory with K points and ``counts`` values per field."""
    arrays = [None if n is None else rng.standard_normal((k, n)) for n in counts]
    times = np.sort(rng.integers(0, 5 * 10**9, size=k)) if k else np.zeros(0, np.int64)
    return rm.joint_trajectory(t0, names, times, *arrays, frame_id=frame_id)


_SHAPES = [(20, (6, 6, 6, None)), (20, (6, 6, 6, 6)), (10, (6, 6, None, None)),
           (1, (6, None, None, None)), (3, (4, 4, 4, 4)), (7, (5, 5, 5, 5)),
           (4, (None, 3, None, 3)), (2, (1, 1, 1, 1)), (2, (6, 6, 6, 6))]


@pytest.mark.parametrize('frame_id', ['', 'abcd', 'base_link'])
@pytest.mark.parametrize('prefix', ['j', 'jnt', 'joint_'])  # (the points start at 0 or 4 mod 8)
def test_trajectory_cdr_equals_rosbags_for_shapes_and_phases(frame_id, prefix):
    rng = np.random.default_rng(len(frame_id))
    for _round in range(2):  # plans made, then reused
        for k, counts in _SHAPES:
            names = [f'{prefix}{i}' for i in range(max(n or 0 for n in counts))]
            msg = _traj(rng, k, counts, frame_id, names)
            lazy = bytes(rm.serialize_cdr(msg, rm.JOINT_TRAJECTORY))  # points never made
            assert lazy == bytes(rm.cdr_serializer(rm.JOINT_TRAJECTORY)(msg))
            assert lazy == rosbags_cdr(msg)  # (rosbags reads the points: made now)
            assert bytes(rm.serialize_cdr(msg, rm.JOINT_TRAJECTORY)) == lazy  # made points


def test_trajectory_cdr_follows_edits_of_made_points_and_blocks():
    rng = np.random.default_rng(5)
    msg = _traj(rng, 20, (6, 6, 6, None))
    msg.points[3].time_from_start.sec = 7  # (the durations are read from the points)
    msg.points[4].positions[2] = 42.0  # a row view of the block: the block shows it
    assert bytes(rm.serialize_cdr(msg, rm.JOINT_TRAJECTORY)) == rosbags_cdr(msg)
    msg.points[5].velocities = np.arange(6.0)  # replaced: the general writer
    assert bytes(rm.serialize_cdr(msg, rm.JOINT_TRAJECTORY)) == rosbags_cdr(msg)
    big = _traj(rng, 3, (6, None, None, None))
    big.points[1].time_from_start.sec = 2**31  # out of int32: rosbags' error
    with pytest.raises(Exception) as want:
        rosbags_cdr(big)
    with pytest.raises(want.type):
        rm.serialize_cdr(big, rm.JOINT_TRAJECTORY)


@pytest.mark.parametrize('edit', [
    lambda b: b[1].astype(np.float32), lambda b: b[1].astype(np.int64),
    lambda b: b[1][:, :3].copy(), lambda b: b[1][:, 1:4], lambda b: b[1][:4],
    lambda b: b[1][0],
], ids=['float32', 'int64', 'other n', 'column slice', 'other K', '1-D'])
def test_trajectory_odd_blocks_follow_the_points_they_make(edit):
    rng = np.random.default_rng(9)
    msg = _traj(rng, 5, (6, 6, None, None))
    lazy = rm._lazy_blocks(msg)
    blocks = list(lazy[1])
    blocks[1] = edit(blocks)  # (the builder never does this: a second opinion)
    lazy[1] = tuple(blocks)
    if blocks[1].ndim != 2 or blocks[1].shape[0] != 5:
        with pytest.raises(Exception):  # noqa: B017 - not writable: some error, no bytes
            rm.serialize_cdr(msg, rm.JOINT_TRAJECTORY)
        return
    lazy_outcome = _outcome(lambda m: rm.serialize_cdr(m, rm.JOINT_TRAJECTORY), msg)
    want = _outcome(rosbags_cdr, msg)  # of the points made from the odd block
    assert lazy_outcome == want
    assert _outcome(lambda m: rm.serialize_cdr(m, rm.JOINT_TRAJECTORY), msg) == want


def test_trajectory_times_beyond_int32_seconds_follow_rosbags():
    rng = np.random.default_rng(4)
    msg = _traj(rng, 3, (6, None, None, None))
    msg._idl_point_blocks[0] = np.array([0, 1, 2**31 * 10**9], dtype=np.int64)
    assert _outcome(lambda m: rm.serialize_cdr(m, rm.JOINT_TRAJECTORY), msg) == \
        _outcome(rosbags_cdr, msg)


def _via_writers(msg):
    fast, general, errors = rm.cdr_writers(msg.__msgtype__)
    if fast is None:
        return bytes(general(msg))
    try:
        data = fast(msg)
    except errors:
        return bytes(general(msg))
    return data if type(data) is bytes else b''.join(data)


def test_cdr_writers_give_what_the_bound_serialiser_gives():
    rng = np.random.default_rng(12)
    f32 = rm.joint_state(3, NAMES, np.zeros(6))
    f32.position = f32.position.astype(np.float32)
    tuple_names = rm.joint_state(3, NAMES, np.ones(6))
    tuple_names.name = tuple(tuple_names.name)
    overflow = rm.clock(0)
    overflow.clock.sec = 2**31
    listed = rm.float64_multiarray(np.arange(3.0))
    listed.data = [1.0, 2.0]
    msgs = [rm.joint_state(5, NAMES, *rng.standard_normal((3, 6))), f32, tuple_names,
            rm.clock(123), overflow, rm.float64_multiarray(np.arange(4.0)), listed,
            _traj(rng, 20, (6, 6, 6, None)), rm.diagnostic_array(1, 'l', 'h', {'a': 2})]
    for msg in msgs:
        assert _outcome(_via_writers, msg) == _outcome(rm.cdr_serializer(msg.__msgtype__), msg)
    assert rm.cdr_writers(rm.DIAGNOSTIC_ARRAY)[0] is None
    with pytest.raises(ValueError, match='typename must be a ROS 2 Jazzy message type'):
        rm.cdr_writers('pkg/msg/Nope')


@pytest.mark.parametrize('field', ['position', 'velocity', 'effort'])
@pytest.mark.parametrize('make', [
    lambda a: np.repeat(a, 2)[::2],  # strided: written from tobytes()
    lambda a: np.repeat(a, 3)[::-3][::-1],  # negative strides in between
    lambda a: np.lib.stride_tricks.as_strided(a, shape=(6,), strides=(0,)),  # stride 0
    lambda a: a[:1][::5],  # one element, any stride
    lambda a: a.reshape(6, 1),  # 2-D with the same length: rosbags
    lambda a: a.reshape(1, 6),
    lambda a: np.asarray(a[0]),  # 0-d: rosbags
    lambda a: np.frombuffer(a.tobytes(), dtype=np.float64),  # read-only buffer
], ids=['strided', 'reversed', 'stride 0', 'one', '6x1', '1x6', '0-d', 'read-only'])
def test_joint_state_arrays_of_any_layout_give_their_values(field, make):
    rng = np.random.default_rng(21)
    warm = rm.joint_state(1, NAMES, *rng.standard_normal((3, 6)))
    assert bytes(rm.serialize_cdr(warm, rm.JOINT_STATE)) == rosbags_cdr(warm)  # layout cached
    msg = rm.joint_state(2, NAMES, *rng.standard_normal((3, 6)))
    setattr(msg, field, make(getattr(msg, field)))
    arr = getattr(msg, field)
    if arr.ndim == 1:  # the same values, contiguous
        copy = rm.joint_state(2, NAMES, np.zeros(6))
        for name in ('position', 'velocity', 'effort'):
            setattr(copy, name, np.ascontiguousarray(getattr(msg, name)))
        want = ('ok', rosbags_cdr(copy))
    else:
        want = _outcome(rosbags_cdr, msg)
    assert _outcome(lambda m: rm.serialize_cdr(m, rm.JOINT_STATE), msg) == want
    assert _outcome(rm.cdr_serializer(rm.JOINT_STATE), msg) == want
    assert bytes(rm.serialize_cdr(warm, rm.JOINT_STATE)) == rosbags_cdr(warm)
