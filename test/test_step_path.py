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
        for name in obj.__dataclass_fields__:  # (a built trajectory makes its points when read)
            getattr(obj, name)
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


def _outcome(fn, *args, **kwargs):
    """Return a comparable result of ``fn(...)``: the arrays' bytes or the error's reason/text."""
    try:
        out = fn(*args, **kwargs)
    except rm.MessageError as err:
        return ('error', err.reason, str(err))
    return tuple(None if x is None else (x if isinstance(x, int) else
                                         (x.dtype.str, x.shape, x.tobytes())) for x in out)


def _joint_state_variants(rng, n):
    names = [f'j{i}' for i in range(n)]
    q, qd, tau = (rng.standard_normal(n) for _ in range(3))

    def msg(**over):
        m = rm.joint_state(int(rng.integers(0, 10**12)), names, q, qd, tau)
        for key, value in over.items():
            if key == 'nanosec':
                m.header.stamp.nanosec = value
            elif key == 'sec':
                m.header.stamp.sec = value
            else:
                setattr(m, key, value)
        return m

    bad = np.array(q)
    bad[n // 2] = np.nan
    yield msg()
    yield msg(name=names[::-1])
    yield msg(name=names[:-1] + ['other'])
    yield msg(effort=rm._EMPTY)
    yield msg(velocity=rm._EMPTY)
    for field in ('position', 'velocity', 'effort'):
        yield msg(**{field: bad.copy()})
        yield msg(**{field: np.zeros(n + 1)})
        yield msg(**{field: np.zeros(n, dtype=np.float32)})
        yield msg(**{field: [0.5] * n})
        yield msg(**{field: np.full(n, 1e308)})  # finite values whose sum overflows
    yield msg(nanosec=10**9)
    yield msg(sec=np.int64(3))


@pytest.mark.parametrize('seed', range(3))
def test_joint_state_parser_fast_path_equals_the_general_path(seed):
    from types import SimpleNamespace

    rng = np.random.default_rng(seed)
    n = 6
    names = [f'j{i}' for i in range(n)]
    for m in _joint_state_variants(rng, n):
        # the same fields in an object of another class take the general path
        proxy = SimpleNamespace(**vars(m))
        for require in (True, False):
            for want in (names, names[::-1]):
                fast = _outcome(rm.parse_joint_state, m, want, require_effort=require)
                general = _outcome(rm.parse_joint_state, proxy, want, require_effort=require)
                assert fast == general


@pytest.mark.parametrize('chunk_size', [200, 5000, 10**6])
def test_recorder_fast_write_gives_the_bytes_of_the_general_path(tmp_path, chunk_size):
    rng = np.random.default_rng(chunk_size)
    names = [f'joint_{i}' for i in range(1, 7)]
    topics = recording.CONVENTION_TOPICS
    plan = []
    t = {'/joint_states': 0, '/clock': 0}
    for _ in range(400):  # per-topic increasing times, across topics also going back
        topic = '/joint_states' if rng.random() < 0.6 else '/clock'
        t[topic] += int(rng.integers(0, 3)) * 1000
        msg = (rm.joint_state(t[topic], names, *rng.standard_normal((3, 6)))
               if topic == '/joint_states' else rm.clock(t[topic]))
        plan.append((topic, msg, t[topic]))
    files = []
    for general in (False, True):
        (tmp_path / str(general)).mkdir()
        path = tmp_path / str(general) / 'run.mcap'  # (the name is in the metadata)
        with recording.McapRecorder(path, topics, chunk_size=chunk_size) as rec:
            for topic, msg, stamp in plan:
                if general:  # an explicit publish time takes the general path
                    rec.write(topic, msg, stamp, publish_time_ns=stamp)
                else:
                    rec.write(topic, msg, stamp)
        files.append(path.read_bytes())
    assert files[0] == files[1]


def _built(fn, *args):
    try:
        return _fields(fn(*args))
    except ValueError as err:
        return ('error', str(err))


@pytest.mark.parametrize('seed', range(3))
def test_joint_state_builder_and_command_parser_fast_paths_equal_the_general_paths(seed):
    from types import SimpleNamespace

    rng = np.random.default_rng(seed)
    n = 6
    names = [f'j{i}' for i in range(n)]
    good = rng.standard_normal(n)
    bad = good.copy()
    bad[seed] = np.inf
    for q, qd, tau in ((good, good * 2, good * 3), (bad, good, good), (good, bad, good),
                       (good, good, bad), (good, np.full(n, 1e308), np.full(n, 1e308)),
                       (good, good[:-1], good), (good, good, good.astype(np.float32))):
        # lists take the general path (the same checks, the same conversion to float64)
        assert _built(rm.joint_state, 7, names, q, qd, tau) == \
            _built(rm.joint_state, 7, names, q.tolist(), qd.tolist(), tau.tolist())
    for data in (good, bad, good[:-1], good.astype(np.float32), np.full(n, 1e308)):
        m = rm.Float64MultiArray(layout=rm.MultiArrayLayout(dim=[], data_offset=0), data=data)
        proxy = SimpleNamespace(**vars(m))  # another class: the general path
        for count in (n, n - 1):
            fast, general = (_outcome(lambda x, c: (rm.parse_float64_multiarray(x, c),), x, count)
                             for x in (m, proxy))
            assert fast == general


class _Ticker:
    """Publishes /clock every step and /joint_states every other step; counts what it gets."""

    inputs = {'/joint_states': rm.JOINT_STATE}
    outputs = {'/clock': rm.CLOCK, '/joint_states': rm.JOINT_STATE}
    period_ns = 1000

    def __init__(self):
        self.received = []

    def receive(self, topic, msg):
        self.received.append((topic, msg))

    def update(self, now_ns):
        out = [('/clock', rm.clock(now_ns))]
        if now_ns % 2000 == 0:
            out.append(('/joint_states', rm.joint_state(now_ns, ['a'], [now_ns * 1e-9])))
        return out


class _ListRecorder:
    """Keeps what it is given, serialised at once."""

    def __init__(self):
        self.messages = []

    def write(self, topic, msg, log_time_ns):
        self.messages.append((topic, log_time_ns, rm.serialize(msg)))


@pytest.mark.parametrize('batch', [1, 7, 64, 1000])
def test_runner_records_every_message_in_order_whatever_the_batch(batch):
    from sim_node.runner import Runner

    runs = []
    for b in (1, batch):
        rec = _ListRecorder()
        ticker = _Ticker()
        runner = Runner([ticker], step_ns=1000, recorder=rec, record_batch=b)
        runner.run(101)  # flushes at its end
        for _ in range(5):  # stepped by hand: flushed on request
            runner.step()
        assert len(rec.messages) <= 101 + 51 + 8
        runner.flush_recording()
        runs.append((rec.messages, [(t, rm.serialize(m)) for t, m in ticker.received]))
        assert len(rec.messages) == sum(runner.message_counts.values()) == 106 + 53
    assert runs[0] == runs[1]
    # another recorder takes over after what is queued went to the first one
    first, second = _ListRecorder(), _ListRecorder()
    runner = Runner([_Ticker()], step_ns=1000, recorder=first, record_batch=batch)
    for _ in range(3):
        runner.step()
    runner.recorder = second
    runner.run(2)
    assert [t for _, t, _ in first.messages] == [0, 0, 1000, 2000, 2000]
    assert [t for _, t, _ in second.messages] == [3000, 4000, 4000]
    with pytest.raises(ValueError, match='record_batch'):
        Runner([_Ticker()], step_ns=1000, record_batch=0)
