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


"""Sealed trajectories (/reference, /feedforward) against the public builder and parser."""

import copy

from inverse_dynamics_learner import ros_messages as rm
import numpy as np
import pytest
from sim_node.cli import load_run_config
from sim_node.puma560 import JOINT_NAMES
from sim_node.scenario import build_closed_loop
from sim_node.worlds import override_strings

NAMES = list(JOINT_NAMES)
K, N = 10, 6
REQ = ('positions', 'velocities', 'accelerations')


def _data(seed, k=K, efforts=False):
    rng = np.random.default_rng(seed)
    times = np.arange(k, dtype=np.int64) * 1_000_000 + 10_000_000
    blocks = [rng.normal(size=(k, N)) for _ in range(4 if efforts else 3)]
    return times, blocks


def _sealed(stamp, times, blocks):
    stack = rm._sealed_copy(np.stack(blocks))
    fields = tuple(stack) + (None,) * (4 - len(blocks))
    return rm._joint_trajectory_sealed(stamp, list(NAMES), rm._sealed_copy(times), fields)


def _public(stamp, times, blocks):
    return rm.joint_trajectory(stamp, NAMES, times, *blocks)


def _same_parse(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        if x is None or y is None:
            assert x is None and y is None
        elif isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape
            assert x.tobytes() == y.tobytes()
        else:
            assert x == y


def _outcome(fn, *args, **kwargs):
    try:
        return 'ok', fn(*args, **kwargs)
    except (ValueError, AttributeError) as err:  # (points deleted: the public AttributeError)
        return 'error', (type(err), getattr(err, 'reason', None), str(err))


@pytest.mark.parametrize('efforts', [False, True])
def test_sealed_message_is_the_public_one_and_immutable(efforts):
    times, blocks = _data(1, efforts=efforts)
    msg, ref = _sealed(123_456_789_012, times, blocks), _public(123_456_789_012, times, blocks)
    assert rm.serialize(msg) == rm.serialize(ref)
    assert rm.serialize_cdr(msg, rm.JOINT_TRAJECTORY) == rm.serialize_cdr(ref,
                                                                          rm.JOINT_TRAJECTORY)
    req = REQ + (('efforts',) if efforts else ())
    got = rm._parse_joint_trajectory_sealed(msg, list(NAMES), require=req)
    _same_parse(got, rm.parse_joint_trajectory(ref, NAMES, require=req))
    lazy = msg.__dict__[rm._BLOCKS]
    assert got.times_from_start_ns is lazy[0]  # the message's own arrays, no copies
    assert all(g is b for g, b in zip(got[2:], lazy[1], strict=True))
    for arr in [got.times_from_start_ns] + [b for b in got[2:] if b is not None]:
        assert rm._is_sealed(arr) and not arr.flags.writeable
        with pytest.raises(ValueError):
            arr.setflags(write=True)
        with pytest.raises(ValueError):
            arr[0] = 0
    assert msg.joint_names == ref.joint_names and msg.header == ref.header
    for p, r in zip(msg.points, ref.points, strict=True):  # lazy points as the public ones
        for f in ('positions', 'velocities', 'accelerations', 'effort'):
            assert getattr(p, f).tobytes() == getattr(r, f).tobytes()
        assert p.time_from_start == r.time_from_start
    assert not rm._is_sealed(np.zeros(3)) and not rm._is_sealed(np.zeros(3)[1:])


def _changes():
    def points_read(m):
        m.points  # noqa: B018 (made: the public parser reads them)

    def points_replaced(m):
        m.points = m.points[:-1]

    def names_reversed(m):
        m.joint_names = m.joint_names[::-1]

    def names_edited(m):
        m.joint_names[0] = 'other'

    def names_duplicate(m):
        m.joint_names[1] = m.joint_names[0]

    def names_tuple(m):
        m.joint_names = tuple(m.joint_names)

    def stamp_bad(m):
        m.header.stamp.nanosec = 2 * rm._NS

    def stamp_float(m):
        m.header.stamp.sec = 1.5

    def stamp_new(m):
        m.header.stamp = rm.ns_to_time(7)

    def lazy_times(m):
        m.__dict__[rm._BLOCKS][0] = np.arange(K, dtype=np.int64)[::-1].copy()

    def lazy_blocks(m):
        lazy = m.__dict__[rm._BLOCKS]
        bad = lazy[1][0].copy()
        bad[2, 3] = np.nan
        lazy[1] = (bad,) + lazy[1][1:]

    def lazy_list(m):
        m.__dict__[rm._BLOCKS] = list(m.__dict__[rm._BLOCKS])

    def msgtype(m):
        m.__msgtype__ = rm.JOINT_STATE

    def points_deleted(m):
        del m.points

    return [None, points_read, points_replaced, names_reversed, names_edited, names_duplicate,
            names_tuple, stamp_bad, stamp_float, stamp_new, lazy_times, lazy_blocks, lazy_list,
            msgtype, points_deleted]


@pytest.mark.parametrize('change', _changes(), ids=lambda c: 'none' if c is None else c.__name__)
@pytest.mark.parametrize('expected, require', [
    (NAMES, REQ), (NAMES[::-1], REQ), (tuple(NAMES), REQ), (NAMES, ('positions', 'efforts')),
    (NAMES, 'positions'), (NAMES, ('bogus',)), (NAMES[:5], REQ)])
def test_sealed_parse_equals_the_public_parse_after_any_change(change, expected, require):
    times, blocks = _data(2)
    msg = _sealed(5_000_000_000, times, blocks)
    twin = copy.copy(msg)  # (made before any change: the same content, not sealed)
    twin.__dict__.pop('points', None)
    if change is not None:
        change(msg)
    ref = copy.deepcopy(msg)  # (not sealed: the public parser's result on the same content)
    a = _outcome(rm._parse_joint_trajectory_sealed, msg, list(expected) if type(
        expected) is list else expected, require=require)
    b = _outcome(rm.parse_joint_trajectory, ref, expected, require=require)
    assert a[0] == b[0], (a, b)
    if a[0] == 'ok':
        _same_parse(a[1], b[1])
    else:
        assert a[1] == b[1]
    assert twin is not msg


def test_only_the_last_two_sealed_messages_are_taken_unchecked():
    times, blocks = _data(3)
    msgs = [_sealed(i * 10_000_000, times, blocks) for i in range(4)]
    calls = []
    real = rm.parse_joint_trajectory
    try:
        rm.parse_joint_trajectory = lambda *a, **k: calls.append(1) or real(*a, **k)
        out = [rm._parse_joint_trajectory_sealed(m, list(NAMES), require=REQ) for m in msgs]
    finally:
        rm.parse_joint_trajectory = real
    assert len(calls) == 2  # the two older ones: the public parser (its copies)
    for m, got in zip(msgs, out, strict=True):
        _same_parse(got, real(m, NAMES, require=REQ))
    assert out[0].positions.flags.writeable and not out[3].positions.flags.writeable


def _learner():
    loop = build_closed_loop(load_run_config(None, override_strings('realistic') + [
        'invdyn.plots=false', 'invdyn.progress=false', 'invdyn.record=false']))
    return loop.learner


@pytest.mark.parametrize('sealed_ref', [True, False])
@pytest.mark.parametrize('bad', [None, 'nan', 'inf', 'shape', 'list', 'float32'])
def test_feedforward_build_equals_the_public_builder(sealed_ref, bad):
    learner = _learner()
    times, blocks = _data(4)
    msg = _sealed(20_000_000, times, blocks) if sealed_ref else _public(20_000_000, times,
                                                                        blocks)
    ref = rm._parse_joint_trajectory_sealed(msg, list(NAMES), require=REQ)
    tau = np.random.default_rng(5).normal(size=(K, N))
    if bad == 'nan':
        tau[3, 2] = np.nan
    elif bad == 'inf':
        tau[0, 0] = -np.inf
    elif bad == 'shape':
        tau = tau[:, :5]
    elif bad == 'list':
        tau = tau.tolist()
    elif bad == 'float32':
        tau = tau.astype(np.float32)
    a = _outcome(learner._feedforward_message, ref, tau)
    b = _outcome(rm.joint_trajectory, ref.stamp_ns, NAMES, ref.times_from_start_ns,
                 ref.positions, ref.velocities, ref.accelerations, efforts=tau)
    assert a[0] == b[0], (a, b)
    if a[0] == 'error':
        assert a[1] == b[1]
        return
    ff, pub = a[1], b[1]
    assert rm.serialize(ff) == rm.serialize(pub)
    req = ('positions', 'efforts')
    _same_parse(rm._parse_joint_trajectory_sealed(ff, list(NAMES), require=req),
                rm.parse_joint_trajectory(pub, NAMES, require=req))
    lazy = ff.__dict__[rm._BLOCKS]
    taken = sealed_ref and bad is None  # (float32, a list: the public builder converts)
    assert rm._is_sealed(lazy[1][3]) == taken  # the sealed builder: prediction sealed
    if taken:
        assert lazy[1][0] is ref.positions  # the reference's immutable blocks, shared
        assert not np.shares_memory(lazy[1][3], tau)
        tau[:] = 0.0  # the learner's array written later: the message does not change
        assert rm.serialize(ff) == rm.serialize(pub)


def _run(steps, public):
    real = (rm._joint_trajectory_sealed, rm._parse_joint_trajectory_sealed)
    if public:  # the reference paths: the trusted builder of writeable copies, public parser
        def build(stamp, names, times, blocks):
            return rm._joint_trajectory_trusted(
                stamp, names, times.copy(), tuple(None if b is None else b.copy()
                                                  for b in blocks))
        rm._joint_trajectory_sealed = build
        rm._parse_joint_trajectory_sealed = lambda m, e, *, require: \
            rm.parse_joint_trajectory(m, e, require=require)
    try:
        loop = build_closed_loop(load_run_config(None, override_strings('realistic') + [
            'invdyn.plots=false', 'invdyn.progress=false', 'invdyn.record=false']))
        runner, ctrl = loop.runner, loop.controller
        taus, sealed_rows, parses = [], 0, []
        parse = rm.parse_joint_trajectory
        rm.parse_joint_trajectory = lambda *a, **k: parses.append(1) or parse(*a, **k)
        try:
            for _ in range(steps):
                runner.step()
                taus.append(ctrl.last_tau.tobytes())
                ff = ctrl.last_tau_ff
                if ff is not None:
                    assert not ff.flags.writeable
                    sealed_rows += rm._is_sealed(ff)
        finally:
            rm.parse_joint_trajectory = parse
        sent = loop.learner.feedforward_published
        return taus, sealed_rows, len(parses), sent
    finally:
        rm._joint_trajectory_sealed, rm._parse_joint_trajectory_sealed = real


def test_closed_loop_with_sealed_trajectories_equals_the_public_paths():
    fast, sealed_rows, parses, sent = _run(600, False)
    slow, slow_sealed, slow_parses, slow_sent = _run(600, True)
    assert fast == slow  # every command bit for bit
    assert sent == slow_sent >= 55
    assert slow_sealed == 0 and slow_parses >= 2 * slow_sent
    assert sealed_rows >= 500  # the controller's feedforward rows: the learner's sealed block
    assert parses <= 2 + slow_parses // 10  # nearly every message took the sealed parse
