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
Sixth pass (issue 12): built trajectories with lazily made points, and their fast paths.

A ``JointTrajectory`` from ``ros_messages.joint_trajectory`` makes its point objects only when
``points`` is first read; until then the parser and the CDR writer read the builder's (K, n)
arrays.  Every check here compares against the message the rosbags constructors make from the
same numbers (the reference): fields, equality, copies, pickles, rosbags' CDR bytes, the
general parser's arrays and errors.
"""

import copy
import pickle

from inverse_dynamics_learner import ros_messages as rm
import numpy as np
import pytest
from sim_node import control_kernels
from sim_node.controller_component import ControllerComponent
from sim_node.controllers import PD_KD, PD_KP
from sim_node.puma560 import build_model, default_puma560, JOINT_NAMES
from sim_node.trajectories import asterisk_joint_trajectory
from stubs import general_parse_joint_trajectory, step_feedforward_model

NS = 10**9
ALL = ('positions', 'velocities', 'accelerations', 'efforts')


def _case(seed, k=None, n=None, big_times=False):
    """Return (stamp, names, times, blocks, frame) for a random trajectory."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 8)) if n is None else n
    k = int(rng.integers(1, 26)) if k is None else k
    names = [f'j{i}' for i in range(n)]
    stamp = int(rng.integers(0, 2**31 * NS))
    step = 3 * NS if big_times else int(rng.choice([1_000_000, 7, 2 * NS]))
    times = np.cumsum(rng.integers(1, step + 1, k)) - (1 if seed % 3 == 0 else 0)
    times = times.astype(np.int64)
    blocks = [rng.standard_normal((k, n)) if rng.random() < 0.7 else None for _ in range(4)]
    frame = ['', 'base', 'wörld_frame'][seed % 3]
    return stamp, names, times, blocks, frame


def _reference(stamp, names, times, blocks, frame):
    """Return the same message made by the rosbags constructors (no builder involved)."""
    k = times.shape[0]
    rows = [[rm._EMPTY] * k if b is None else [r.copy() for r in b] for b in blocks]
    points = [rm.JointTrajectoryPoint(positions=p, velocities=v, accelerations=a, effort=e,
                                      time_from_start=rm.Duration(sec=t // NS, nanosec=t % NS))
              for p, v, a, e, t in zip(*rows, times.tolist(), strict=True)]
    header = rm.Header(stamp=rm.Time(sec=stamp // NS, nanosec=stamp % NS), frame_id=frame)
    return rm.JointTrajectory(header=header, joint_names=list(names), points=points)


def _fields(obj):
    """Everything a message object holds, recursively, read through attribute access."""
    if hasattr(obj, '__dataclass_fields__'):
        return (type(obj), [(f, _fields(getattr(obj, f))) for f in obj.__dataclass_fields__])
    if isinstance(obj, list):
        return ('list', [_fields(x) for x in obj])
    if isinstance(obj, np.ndarray):
        return ('ndarray', obj.dtype.str, obj.shape, obj.tobytes(), obj.flags.writeable)
    return (type(obj), obj)


def _rosbags(msg):
    return bytes(rm.TYPESTORE.serialize_cdr(msg, rm.JOINT_TRAJECTORY, little_endian=True))


def _parsed(fn, *args, layout=False, **kwargs):
    """Return a comparable outcome: the arrays (memory layout too if asked) or the error."""
    try:
        out = fn(*args, **kwargs)
    except rm.MessageError as err:
        return ('error', err.reason, str(err))
    return tuple(x if isinstance(x, int) or x is None else
                 (x.dtype.str, x.shape, x.tobytes()) + ((x.strides,) if layout else ())
                 for x in out)


def _lazy(msg):
    return 'points' not in vars(msg) and rm._lazy_blocks(msg) is not None


@pytest.mark.parametrize('seed', range(24))
def test_lazy_cdr_is_rosbags_bytes_before_and_after_the_points_are_made(seed):
    case = _case(seed)
    want = _rosbags(_reference(*case))
    msg = rm.joint_trajectory(case[0], case[1], case[2], *case[3], frame_id=case[4])
    assert _lazy(msg)
    assert bytes(rm.serialize_cdr(msg, rm.JOINT_TRAJECTORY)) == want
    assert _lazy(msg)  # (serialising did not make the points)
    assert rm.serialize(msg) == want
    msg.points  # noqa: B018 (made now: the views' path)
    assert not _lazy(msg) and rm._built_blocks(msg) is not None
    assert bytes(rm.serialize_cdr(msg, rm.JOINT_TRAJECTORY)) == want
    assert _rosbags(msg) == want


@pytest.mark.parametrize('seed', range(12))
def test_lazy_message_reads_as_the_constructors_message(seed):
    case = _case(seed)
    ref = _reference(*case)
    msg = rm.joint_trajectory(case[0], case[1], case[2], *case[3], frame_id=case[4])
    assert type(msg) is rm.JointTrajectory and msg.__msgtype__ == rm.JOINT_TRAJECTORY
    assert _fields(msg) == _fields(ref)
    # once made: the instance dict in the constructor's field order (plus the private entry)
    assert [k for k in vars(msg) if k != rm._BLOCKS] == list(vars(ref))
    assert msg.points is msg.points
    rows = case[3][0] if case[3][0] is not None else []
    for point, row in zip(msg.points, rows, strict=False):
        assert point.positions.base is not None  # rows are views of the message's copies
        assert point.positions.tobytes() == row.tobytes()
    back = rm.deserialize(rm.serialize(msg), rm.JOINT_TRAJECTORY)
    assert _fields(back) == _fields(rm.deserialize(_rosbags(ref), rm.JOINT_TRAJECTORY))


def _eq(a, b):
    """Return a == b, or the exception's type (numpy: an empty array's truth is ambiguous)."""
    try:
        return a == b
    except ValueError as err:
        return type(err)


def test_equality_copy_and_pickle_as_for_the_constructors_message():
    for seed in range(6):
        stamp, names, times, blocks, frame = _case(seed, n=1)  # (1 value: == gives a bool)
        ref = _reference(stamp, names, times, blocks, frame)

        def built(stamp=stamp, names=names, times=times, blocks=blocks, frame=frame):
            return rm.joint_trajectory(stamp, names, times, *blocks, frame_id=frame)

        assert built() == ref and ref == built()
        other = _reference(stamp + 1, names, times, blocks, frame)
        assert built() != other
        for clone in (copy.copy, copy.deepcopy, lambda m: pickle.loads(pickle.dumps(m))):
            msg = built()
            c = clone(msg)
            assert type(c) is rm.JointTrajectory
            assert _fields(c) == _fields(clone(ref))  # (what a clone of ref holds)
            assert _eq(c, ref) == _eq(clone(ref), ref)
            assert [k for k in vars(c) if k != rm._BLOCKS] == list(vars(ref))
            assert _rosbags(c) == _rosbags(ref)
            assert bytes(rm.serialize_cdr(c, rm.JOINT_TRAJECTORY)) == _rosbags(ref)
        msg = built()
        c = copy.copy(msg)
        assert c.points is msg.points  # a shallow copy shares the points, as before
        d = copy.deepcopy(msg)
        assert d.points is not msg.points
        if msg.points[0].positions.size:
            d.points[0].positions[0] += 1.0  # the deep copy's rows are its own
            assert d.points[0].positions[0] != msg.points[0].positions[0]
            assert bytes(rm.serialize_cdr(d, rm.JOINT_TRAJECTORY)) == _rosbags(d)
        # pickled before the points are made: the pickle holds real points
        assert pickle.loads(pickle.dumps(built())).__dict__['points']


def test_points_can_be_set_and_deleted_like_a_plain_field():
    case = _case(5, k=4, n=3)
    ref = _reference(*case)
    msg = rm.joint_trajectory(case[0], case[1], case[2], *case[3], frame_id=case[4])
    del msg.points  # before they were made
    with pytest.raises(AttributeError, match='points'):
        msg.points  # noqa: B018
    assert rm._built_blocks(msg) is None
    msg.points = ref.points
    assert msg.points is ref.points and _rosbags(msg) == _rosbags(ref)
    msg = rm.joint_trajectory(case[0], case[1], case[2], *case[3], frame_id=case[4])
    msg.points  # noqa: B018
    del msg.points  # after
    with pytest.raises(AttributeError, match='points'):
        msg.points  # noqa: B018
    with pytest.raises(AttributeError):
        del msg.points
    # set before read: the new points are used by every path
    msg = rm.joint_trajectory(case[0], case[1], case[2], *case[3], frame_id=case[4])
    msg.points = ref.points[:2]
    assert rm._built_blocks(msg) is None and rm._lazy_blocks(msg) is None
    assert bytes(rm.serialize_cdr(msg, rm.JOINT_TRAJECTORY)) == _rosbags(msg)
    assert len(rm.parse_joint_trajectory(msg, case[1], require=()).times_from_start_ns) == 2
    # ordinary messages are untouched by the descriptor
    plain = rm.JointTrajectory(header=ref.header, joint_names=['a'], points=[])
    assert list(vars(plain)) == ['header', 'joint_names', 'points', '__msgtype__']
    assert plain.points == []
    bare = object.__new__(rm.JointTrajectory)
    with pytest.raises(AttributeError, match='points'):
        bare.points  # noqa: B018
    assert isinstance(vars(rm.JointTrajectory)['points'], rm._LazyPoints)


def _requires():
    return [(), ('positions',), ('positions', 'efforts'),
            ('positions', 'velocities', 'accelerations'), ALL]


@pytest.mark.parametrize('seed', range(16))
def test_lazy_parse_is_the_general_parse(seed):
    case = _case(seed)
    stamp, names, times, blocks, frame = case
    ref = _reference(*case)
    orders = [names, names[::-1], list(np.random.default_rng(seed).permutation(names)),
              names + ['extra'], names[:-1] or ['x']]
    for want_names in orders:
        for require in _requires():
            want = _parsed(general_parse_joint_trajectory, ref, want_names, require)
            msg = rm.joint_trajectory(stamp, names, times, *blocks, frame_id=frame)
            got = _parsed(rm.parse_joint_trajectory, msg, want_names, require=require)
            assert got == want, (want_names, require)
            assert _lazy(msg) or got[0] == 'error'  # (errors come from the general path)
            lazy = _parsed(rm.parse_joint_trajectory, msg, want_names, require=require,
                           layout=True)
            msg.points  # noqa: B018 (made: the views' path, the arrays laid out as there)
            assert _parsed(rm.parse_joint_trajectory, msg, want_names, require=require,
                           layout=True) == lazy


def test_lazy_parse_sees_header_and_name_changes_and_returns_owned_arrays():
    stamp, names, times, blocks, frame = _case(3, k=5, n=3)
    blocks = [np.ones((5, 3)), None, np.zeros((5, 3)), np.full((5, 3), 2.0)]

    def edited(edit):
        msg = rm.joint_trajectory(stamp, names, times, *blocks, frame_id=frame)
        ref = _reference(stamp, names, times, blocks, frame)
        edit(msg)
        edit(ref)
        return msg, ref

    def bad_nanosec(m):
        m.header.stamp.nanosec = NS

    def new_stamp(m):
        m.header.stamp = rm.Time(sec=3, nanosec=4)

    def permuted_names(m):
        m.joint_names = [names[1], names[2], names[0]]

    def duplicate_names(m):
        m.joint_names = [names[0], names[0], names[1]]

    def fewer_names(m):
        m.joint_names = names[:2]

    for edit in (bad_nanosec, new_stamp, permuted_names, duplicate_names, fewer_names):
        for require in _requires():
            msg, ref = edited(edit)
            want = _parsed(general_parse_joint_trajectory, ref, names, require)
            assert _parsed(rm.parse_joint_trajectory, msg, names, require=require) == want
            msg, ref = edited(edit)
            try:
                want_bytes = _rosbags(ref)
            except Exception as err:  # noqa: BLE001 (the same failure expected)
                with pytest.raises(type(err)):
                    rm.serialize_cdr(msg, rm.JOINT_TRAJECTORY)
            else:
                assert bytes(rm.serialize_cdr(msg, rm.JOINT_TRAJECTORY)) == want_bytes
    msg = rm.joint_trajectory(stamp, names, times, *blocks)
    parsed = rm.parse_joint_trajectory(msg, names, require=('positions',))
    parsed.positions[0, 0] = 9.0
    parsed.times_from_start_ns[0] = 99
    again = rm.parse_joint_trajectory(msg, names, require=('positions',))
    assert again.positions[0, 0] == 1.0 and again.times_from_start_ns[0] == times[0]
    assert msg.points[0].positions[0] == 1.0


def test_times_beyond_int32_seconds_fall_back_like_the_constructors_message():
    stamp, names, times, blocks, frame = _case(4, k=3, n=2)
    times = np.array([0, 5 * NS, 2**31 * NS + 7], dtype=np.int64)
    ref = _reference(stamp, names, times, blocks, frame)
    with pytest.raises(Exception) as want:  # noqa: PT011 (whatever rosbags raises)
        _rosbags(ref)
    msg = rm.joint_trajectory(stamp, names, times, *blocks, frame_id=frame)
    with pytest.raises(want.type):
        rm.serialize_cdr(msg, rm.JOINT_TRAJECTORY)
    ok = np.array([0, 5 * NS, (2**31 - 1) * NS + 7], dtype=np.int64)
    msg = rm.joint_trajectory(stamp, names, ok, *blocks, frame_id=frame)
    assert bytes(rm.serialize_cdr(msg, rm.JOINT_TRAJECTORY)) == _rosbags(
        _reference(stamp, names, ok, blocks, frame))


def test_duration_cache_is_bounded_and_exact():
    rm._DURATION_PAIRS.clear()
    for i in range(150):
        times = np.arange(3, dtype=np.int64) * (NS + i) + i
        pairs = rm._duration_pairs(times)
        want = [x for t in times.tolist() for x in (t // NS, t % NS)]
        assert pairs.tolist() == want
        assert len(rm._DURATION_PAIRS) <= 64


def test_layout_template_matches_the_loop_writer_for_every_phase():
    rng = np.random.default_rng(2)
    for phase in range(8):
        for _ in range(5):
            k, n = int(rng.integers(1, 9)), int(rng.integers(1, 5))
            counts = tuple(int(c) for c in rng.choice([0, n], 4))
            blocks = tuple(rng.standard_normal((k, n)) if c else None for c in counts)
            times = np.cumsum(rng.integers(1, 3 * NS, k)).astype(np.int64)
            got = rm._cdr_points_from_blocks(phase, None, blocks, times)
            msg = _reference(0, [f'j{i}' for i in range(n)], times, list(blocks), '')
            buf = []
            pos = phase
            for p in msg.points:  # the loop writer's rule, field by field
                for arr in (p.positions, p.velocities, p.accelerations, p.effort):
                    pos = rm._cdr_f64_seq(pos, arr, buf)
                pad = -pos & 3
                buf.append(rm._PAD[pad] + rm._TIME.pack(p.time_from_start.sec,
                                                        p.time_from_start.nanosec))
                pos += pad + 8
            assert got == b''.join(buf)


def _times_outcome(times):
    try:
        out = rm._times_ns(times)
    except ValueError as err:
        return ('error', str(err))
    return (out.dtype.str, out.tolist())


def test_checked_times_cache_gives_the_checks_outcome():
    cases = [np.arange(5, dtype=np.int64) * 7, np.array([3], dtype=np.int64),
             np.array([0, 0, 1], dtype=np.int64), np.array([-1, 2], dtype=np.int64),
             np.array([5, 4], dtype=np.int64), np.array([1, 2], dtype=np.int32),
             np.array([1.0, 2.0]), np.zeros(0, dtype=np.int64), [1, 2, 3]]
    first = [_times_outcome(t) for t in cases]
    again = [_times_outcome(t) for t in cases]  # (now from the cache where they passed)
    assert first == again
    assert first[2][0] == first[3][0] == first[4][0] == 'error'
    for t in cases[:2]:
        assert t.tobytes() in rm._TIMES_OK
    out = rm._times_ns(cases[0])
    out[0] = 99  # a copy, the caller's array untouched
    assert cases[0][0] == 0
    for i in range(100):  # bounded
        rm._times_ns(np.arange(3, dtype=np.int64) + i)
        assert len(rm._TIMES_OK) <= 64
    # the same bytes as a valid array but another dtype/shape are checked on their own
    assert _times_outcome(np.arange(5, dtype=np.int64).reshape(5, 1)[:, 0].reshape(1, 5)) \
        == _times_outcome(np.arange(5, dtype=np.int64).reshape(1, 5))
    assert _times_outcome(np.arange(5, dtype=np.int64).reshape(1, 5))[0] == 'error'


def _command_outcome(ctrl, now, q, qd, ff):
    ctrl.receive('/joint_states', rm.joint_state(now, list(JOINT_NAMES), q, qd))
    if ff is not None:
        ctrl.receive('/feedforward', ff)
    try:
        out = dict(ctrl.update(now))
    except ValueError as err:
        return ('error', str(err))
    return (out['/effort_controller/commands'].data.tobytes(), ctrl.last_error.tobytes())


@pytest.mark.skipif(not control_kernels.AVAILABLE, reason='numba not importable')
def test_compiled_law_refuses_exactly_the_commands_the_numpy_path_refuses():
    traj = asterisk_joint_trajectory(build_model(default_puma560()), n_rays=2)
    names = list(JOINT_NAMES)
    big = np.finfo(float).max
    # (joint state offset, velocity offset, feedforward scale): ordinary, sums that overflow
    # with finite entries (no clamp), entries that overflow (inf), inf - inf (NaN), 1e300s
    cases = [(1e-3, 0.0, 1.0), (1e306, 0.0, 1.0), (big, 0.0, 1.0), (big, -big, 1.0),
             (1e298, 0.0, 1.0), (-1e306, 0.0, 1e300), (0.0, 0.0, big)]
    for limits in (np.full(6, np.inf), np.full(6, 50.0)):
        for off, voff, scale in cases:
            ctrls = [ControllerComponent(traj, names, 'pd_feedforward', PD_KP, PD_KD, limits)
                     for _ in range(2)]
            ctrls[1]._compiled = False
            assert ctrls[0]._compiled
            outcomes = []
            for c in ctrls:
                ff = rm.joint_trajectory(0, names, np.array([0, 1_000_000], dtype=np.int64),
                                         traj.q[:2], efforts=np.full((2, 6), scale))
                with np.errstate(over='ignore', invalid='ignore'):  # (the numpy path's)
                    outcomes.append(_command_outcome(c, 0, traj.q[0] - off,
                                                     traj.qd[0] - voff, ff))
            assert outcomes[0] == outcomes[1], (limits[0], off, voff, scale)
            if off >= 1e306 and limits[0] == np.inf:
                assert outcomes[0][0] == 'error'


@pytest.mark.skipif(not control_kernels.AVAILABLE, reason='numba not importable')
def test_pd_kernel_returns_the_sum_of_absolute_torques():
    rng = np.random.default_rng(3)
    for _ in range(20):
        n = int(rng.integers(1, 8))
        table = rng.normal(size=(4, n))
        q, qd, ff = (rng.normal(size=n) * 10 for _ in range(3))
        lim = np.abs(rng.normal(size=n)) * 5
        e, tau = np.empty(n), np.empty(n)
        total = control_kernels.pd_command(table, table, 2, q, qd, np.full(n, 9.0),
                                           np.ones(n), ff, True, -lim, lim, e, tau)
        want = np.clip(ff + (9.0 * (table[2] - q) + (table[2] - qd)), -lim, lim)
        assert tau.tobytes() == want.tobytes()
        assert total == pytest.approx(float(np.abs(want).sum()), rel=1e-14)


@pytest.mark.parametrize('seed', range(3))
def test_feedforward_store_bound_on_and_off_the_grid(seed):
    """The store against a dict model: on-grid windows, off-grid ones, off-grid update times."""
    traj = asterisk_joint_trajectory(build_model(default_puma560()), n_rays=2)
    names = list(JOINT_NAMES)
    ctrl = ControllerComponent(traj, names, 'pd_feedforward', PD_KP, PD_KD, np.full(6, 1e3))
    ctrl.receive('/joint_states', rm.joint_state(0, names, traj.q[0], traj.qd[0]))
    rng = np.random.default_rng(seed)
    want: dict[int, np.ndarray] = {}
    now = 0
    for k in range(900):
        # mostly the 1 ms grid; now and then 0.3 ms off it (as a direct caller may)
        now += 1_000_000 if rng.random() < 0.97 or k < 300 else 300_000
        if k % 10 == 0 and rng.random() < 0.9:
            offs = np.arange(10, dtype=np.int64) * 1_000_000
            if k > 300 and rng.random() < 0.15:
                offs = offs + 500_000  # off the grid
            stamp = (now // 1_000_000 + int(rng.integers(-3, 8))) * 1_000_000
            stamp = max(stamp, 0)
            eff = rng.normal(size=(10, 6))
            ctrl.receive('/feedforward', rm.joint_trajectory(
                stamp, names, offs, traj.q[:10], efforts=eff))
            for t, e in zip((stamp + offs).tolist(), eff, strict=True):
                want[t] = e
        want = step_feedforward_model(ctrl, want, now, k)
        if want:
            assert now < ctrl._ff_oldest <= min(want) or ctrl._ff_oldest == min(want), k
        else:
            assert ctrl._ff_oldest is None or ctrl._ff_oldest > now, k
        assert not ctrl._ff_on_grid or all(t % 1_000_000 == 0 for t in ctrl._ff), k


def _each_matrix(values, k, n):
    """Return the reference outcome: `_matrix` field by field (the errors, or the copies)."""
    try:
        return [None if m is None else (m.dtype.str, m.shape, m.tobytes())
                for m in (rm._matrix(v, k, n, name)
                          for v, name in zip(values, rm._MATRIX_ARGS, strict=True))]
    except ValueError as err:
        return ('error', str(err))


def _all_matrices(values, k, n):
    try:
        return [None if m is None else (m.dtype.str, m.shape, m.tobytes())
                for m in rm._matrices(values, k, n)]
    except ValueError as err:
        return ('error', str(err))


def test_matrices_in_one_piece_match_the_field_by_field_checks():
    rng = np.random.default_rng(11)
    k, n = 5, 3
    big = np.finfo(float).max

    def good():
        return rng.normal(size=(k, n))

    def with_value(x):
        a = good()
        a[2, 1] = x
        return a

    variants = [good, lambda: None, lambda: with_value(np.nan), lambda: with_value(np.inf),
                lambda: np.full((k, n), big),  # finite, but the sum overflows
                lambda: rng.normal(size=(k + 1, n)), lambda: rng.normal(size=(k, n + 1)),
                lambda: good().astype(np.float32), lambda: good().tolist(),
                lambda: np.asfortranarray(good()), lambda: good()[:, ::-1],
                lambda: np.ones((k, n), dtype=np.int64), lambda: 'x']
    for _ in range(400):
        values = tuple(variants[int(i)]() if rng.random() < 0.5 else good()
                       for i in rng.integers(0, len(variants), 4))
        with np.errstate(over='ignore'):
            assert _all_matrices(values, k, n) == _each_matrix(values, k, n)
    values = tuple(good() for _ in range(4))
    blocks = rm._matrices(values, k, n)
    for v, b in zip(values, blocks, strict=True):
        v[0, 0] = 123.0  # the blocks are copies
        assert b[0, 0] != 123.0 and b.flags.c_contiguous and b.flags.writeable


def test_built_message_from_one_buffer_keeps_every_fast_path_honest():
    stamp, names, times, blocks, frame = _case(8, k=6, n=4)
    blocks = [np.ones((6, 4)), np.zeros((6, 4)), None, np.full((6, 4), 3.0)]
    msg = rm.joint_trajectory(stamp, names, times, *blocks, frame_id=frame)
    ref = _reference(stamp, names, times, blocks, frame)
    msg.points[2].velocities[1] = 9.0  # a write through a row: seen by CDR and parse
    ref.points[2].velocities[1] = 9.0
    assert rm._built_blocks(msg) is not None
    assert bytes(rm.serialize_cdr(msg, rm.JOINT_TRAJECTORY)) == _rosbags(ref)
    assert _parsed(rm.parse_joint_trajectory, msg, names, require=()) == _parsed(
        general_parse_joint_trajectory, ref, names, ())
    # the velocities block is a view of the same buffer as the positions: still no aliasing
    parsed = rm.parse_joint_trajectory(msg, names, require=())
    parsed.velocities[:] = -1.0
    assert msg.points[0].positions[0] == 1.0 and msg.points[0].velocities[0] == 0.0
    c = copy.deepcopy(msg)  # rows no longer views of the copied blocks: the general path
    assert rm._built_blocks(c) is None
    assert bytes(rm.serialize_cdr(c, rm.JOINT_TRAJECTORY)) == _rosbags(ref)
