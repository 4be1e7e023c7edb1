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
Seventh pass (issue 12): the sealed message fast paths against the public ones.

Every fast path is compared with the reference path (the public builders and parsers, the
copying tracking log) on the same input, including each fallback: messages changed in place
after they were built, older messages, other name orders, bad stamps and values.
"""

from inverse_dynamics_learner import ros_messages as rm
import numpy as np
import pytest
from sim_node import control_kernels
from sim_node.cli import load_run_config
from sim_node.controller_component import ControllerComponent
from sim_node.controllers import PD_KD, PD_KP
from sim_node.friction import StickSlipFriction
from sim_node.metrics import TrackingLog
from sim_node.plant_component import PlantComponent
from sim_node.puma560 import build_model, default_puma560, JOINT_NAMES, PUMA_EFFORT_LIMITS
from sim_node.scenario import build_closed_loop
from sim_node.simulator import PumaSimulator
from sim_node.trajectories import asterisk_joint_trajectory
from sim_node.worlds import override_strings

NAMES = [f'joint_{i + 1}' for i in range(6)]
CHECKED = rm._checked_names(tuple(NAMES), 'names')


def _fields(obj, sealed=False):
    """Class, field order, values, dtype and flags of a message (sealed: values and dtype)."""
    if hasattr(obj, '__msgtype__') and hasattr(obj, '__dict__'):
        return (type(obj), [(k, _fields(v, sealed)) for k, v in vars(obj).items()])
    if isinstance(obj, list):
        return ('list', [_fields(x, sealed) for x in obj])
    if isinstance(obj, np.ndarray):
        flags = (obj.flags.writeable, obj.flags.owndata) if not sealed else 'sealed'
        return ('ndarray', obj.dtype.str, obj.shape, obj.tobytes(), flags)
    return (type(obj), obj)


def _outcome(fn, *args, **kwargs):
    """Return a comparable result of a builder or parser: values and dtypes, or the error."""
    try:
        out = fn(*args, **kwargs)
    except rm.MessageError as err:
        return ('error', 'MessageError', err.reason, str(err))
    except ValueError as err:
        return ('error', type(err).__name__, str(err))
    if isinstance(out, np.ndarray):
        return ('array', out.dtype.str, out.shape, out.tobytes())
    return tuple(x if x is None else (type(x), x) if isinstance(x, (int, float)) else
                 (x.dtype.str, x.shape, x.tobytes()) for x in out)


def _sealed_js(rng, stamp=None):
    q, qd, tau = (rng.standard_normal(6) for _ in range(3))
    stamp = int(rng.integers(0, 2**31 * 10**9)) if stamp is None else stamp
    return rm._joint_state_sealed(stamp, NAMES, CHECKED, q, qd, tau), (stamp, q, qd, tau)


# ---------------------------------------------------------------------------- JointState


@pytest.mark.parametrize('seed', range(3))
def test_sealed_joint_state_is_the_trusted_message_with_read_only_arrays(seed):
    rng = np.random.default_rng(seed)
    msg, (stamp, q, qd, tau) = _sealed_js(rng)
    want = rm._joint_state_trusted(stamp, NAMES, CHECKED, q, qd, tau)
    assert _fields(msg, sealed=True) == _fields(want, sealed=True)
    for field, src in (('position', q), ('velocity', qd), ('effort', tau)):
        arr = getattr(msg, field)
        assert not arr.flags.writeable and not np.shares_memory(arr, src)
        with pytest.raises(ValueError, match='WRITEABLE'):  # immutable: no one can write it
            arr.flags.writeable = True
        assert arr.flags.c_contiguous and arr.flags.aligned  # (the kernel's array type)
        assert src.flags.writeable  # the caller's arrays are not touched
    assert rm._SEALED_JS[0] is msg
    assert rm.serialize_cdr(msg, rm.JOINT_STATE) == rm.serialize_cdr(want, rm.JOINT_STATE)
    # what the trusted builder does not trust: the public builder (its errors), nothing sealed
    for stamp_bad, names in ((-1, NAMES), (2**31 * 10**9, NAMES), (1.5, NAMES),
                             (np.int64(5), NAMES), (7, NAMES[:-1] + ['joint_1']),
                             (7, NAMES[::-1]), (7, tuple(NAMES))):
        got = None
        try:
            got = ('ok', _fields(rm._joint_state_sealed(stamp_bad, names, CHECKED, q, qd, tau)))
        except ValueError as err:
            got = ('error', str(err))
        try:
            want = ('ok', _fields(rm.joint_state(stamp_bad, names, q, qd, tau)))
        except ValueError as err:
            want = ('error', str(err))
        assert got == want
        assert rm._SEALED_JS[0] is msg  # (still the last one sealed)


def _replace_position(m):
    m.position = m.position.copy()


def _replace_with_read_only_nan(m):
    bad = m.position.copy()
    bad[0] = np.inf
    bad.flags.writeable = False
    m.position = bad


def _names_reversed_in_place(m):
    m.name.reverse()
    # (the arrays stay: a permuted message, which the general parse maps by name)


def _names_wrong(m):
    m.name[0] = 'other'


def _stamp_bad(m):
    m.header.stamp.nanosec = 10**9


def _stamp_float(m):
    m.header.stamp.sec = 1.0


def _type_changed(m):
    m.__msgtype__ = 'std_msgs/msg/Float64MultiArray'


def _effort_empty(m):
    m.effort = rm._EMPTY


def _header_replaced(m):
    m.header = rm.Header(stamp=rm.Time(sec=3, nanosec=4), frame_id='')


CHANGES = [None, _replace_position, _replace_with_read_only_nan,
           _names_reversed_in_place, _names_wrong, _stamp_bad, _stamp_float, _type_changed,
           _effort_empty, _header_replaced]


@pytest.mark.parametrize('require_effort', [False, True])
@pytest.mark.parametrize('change', CHANGES, ids=lambda c: 'none' if c is None else c.__name__)
def test_sealed_parse_is_parse_joint_state_after_every_kind_of_change(change, require_effort):
    rng = np.random.default_rng(3)
    msg, _ = _sealed_js(rng)
    if change is not None:
        change(msg)
    want = _outcome(rm.parse_joint_state, msg, NAMES, require_effort=require_effort)
    got = _outcome(rm._parse_joint_state_sealed, msg, NAMES, require_effort=require_effort)
    assert got == want
    if want[0] != 'error':
        out = rm._parse_joint_state_sealed(msg, NAMES, require_effort=require_effort)
        fast = out.position is msg.position
        assert fast == (change is None or change is _header_replaced)
        if not fast:  # the public parse's own writeable copies
            assert out.position.flags.writeable
            assert not np.shares_memory(out.position, msg.position)
        else:
            assert not out.position.flags.writeable and out.velocity is msg.velocity


def test_sealed_parse_falls_back_for_older_messages_and_other_expected_names():
    rng = np.random.default_rng(4)
    old, _ = _sealed_js(rng)
    new, _ = _sealed_js(rng)
    out = rm._parse_joint_state_sealed(old, NAMES, require_effort=False)
    assert out.position is not old.position  # not the last sealed: checked copies
    assert _outcome(rm._parse_joint_state_sealed, old, NAMES) == \
        _outcome(rm.parse_joint_state, old, NAMES)
    for expected in (tuple(NAMES), NAMES[::-1], NAMES[:-1], NAMES[:-1] + ['joint_1'],
                     np.array(NAMES), 'joint_1'):
        for fn in (rm._parse_joint_state_sealed, rm.parse_joint_state):
            if isinstance(expected, str):
                with pytest.raises(ValueError, match='not a str'):
                    fn(new, expected)
        if not isinstance(expected, str):
            assert _outcome(rm._parse_joint_state_sealed, new, expected) == \
                _outcome(rm.parse_joint_state, new, expected)
    # a public message is never taken for a sealed one
    pub = rm.joint_state(5, NAMES, new.position, new.velocity, new.effort)
    assert rm._parse_joint_state_sealed(pub, NAMES).position is not pub.position


# ---------------------------------------------------------------------------- Float64MultiArray


def test_sealed_command_is_the_public_message_with_an_immutable_copy():
    rng = np.random.default_rng(5)
    tau = rng.standard_normal(6)
    keep = tau.copy()
    msg = rm._float64_multiarray_sealed(tau)
    assert tau.flags.writeable and not np.shares_memory(msg.data, tau)  # (a copy)
    assert not msg.data.flags.writeable
    with pytest.raises(ValueError, match='WRITEABLE'):  # immutable: no one can write it
        msg.data.flags.writeable = True
    assert _fields(msg, sealed=True) == _fields(rm.float64_multiarray(keep), sealed=True)
    assert rm.serialize_cdr(msg, rm.FLOAT64_MULTIARRAY) == \
        rm.serialize_cdr(rm.float64_multiarray(keep), rm.FLOAT64_MULTIARRAY)
    # other arrays: sealed when float64 (n,) C-contiguous (a view too), else the public
    # builder (its copy, its checks and errors) and nothing sealed
    base = rng.standard_normal(12)
    for values, sealed in ((base[:6], True), (base[::2], False),
                           (base.astype(np.float32), False), (list(base[:6]), False),
                           (base.reshape(2, 6), False), ([1.0, np.nan], False),
                           (np.array([[np.inf]]), False)):
        try:
            want = ('ok', _fields(rm.float64_multiarray(values), sealed=True))
        except ValueError as err:
            want = ('error', str(err))
        try:
            out = rm._float64_multiarray_sealed(values)
            got = ('ok', _fields(out, sealed=True))
            assert out.data.flags.writeable != sealed
            assert (rm._SEALED_F64[0] is out) == sealed
        except ValueError as err:
            got = ('error', str(err))
        assert got == want


def _cmd_changes():
    def replaced(m):
        m.data = np.full(6, 0.5)

    def replaced_ro_nan(m):
        bad = np.full(6, np.nan)
        bad.flags.writeable = False
        m.data = bad

    def retyped(m):
        m.__msgtype__ = rm.JOINT_STATE

    return [None, replaced, replaced_ro_nan, retyped]


@pytest.mark.parametrize('n', [6, 5, 0, -1, True, 6.0, np.int64(6)])
@pytest.mark.parametrize('change', _cmd_changes(),
                         ids=lambda c: 'none' if c is None else c.__name__)
def test_sealed_command_parse_is_the_public_parse(change, n):
    rng = np.random.default_rng(6)
    older = rm._float64_multiarray_sealed(rng.standard_normal(6))
    msg = rm._float64_multiarray_sealed(rng.standard_normal(6))
    if change is not None:
        change(msg)
    for m in (msg, older):
        want = _outcome(rm.parse_float64_multiarray, m, n)
        assert _outcome(rm._parse_float64_multiarray_sealed, m, n) == want
        if want[0] != 'error':
            out = rm._parse_float64_multiarray_sealed(m, n)
            assert out.flags.writeable and not np.shares_memory(out, m.data)  # a copy


# ---------------------------------------------------------------------------- components


def _controller(control='pd_feedforward'):
    traj = asterisk_joint_trajectory(build_model(default_puma560()), n_rays=2)
    return ControllerComponent(traj, list(JOINT_NAMES), control, PD_KP, PD_KD,
                               PUMA_EFFORT_LIMITS), traj


@pytest.mark.parametrize('control', ['pd_feedforward', 'pd'])
def test_controller_on_sealed_joint_states_commands_what_it_commands_on_public_ones(control):
    rng = np.random.default_rng(7)
    (a, traj), (b, _) = _controller(control), _controller(control)
    names = list(JOINT_NAMES)
    checked = rm._checked_names(tuple(names), 'names')
    for k in range(400):
        now = k * 1_000_000
        q = traj.q[k % traj.n_samples] + 1e-3 * rng.normal(size=6)
        qd = traj.qd[k % traj.n_samples] + 1e-3 * rng.normal(size=6)
        eff = rng.normal(size=6)
        sealed = rm._joint_state_sealed(now, names, checked, q, qd, eff)
        public = rm.joint_state(now, names, q, qd, eff)
        if k % 50 == 3:  # now and then a message changed after it was built
            changed = sealed.position.copy()
            changed[0] += 1e-4
            sealed.position = changed
            public.position[0] += 1e-4
        a.receive('/joint_states', sealed)
        b.receive('/joint_states', public)
        for c in (a, b):  # stored read-only whichever path parsed it (one kernel type)
            assert not c._q.flags.writeable and not c._qd.flags.writeable
        assert a._q.tobytes() == b._q.tobytes()
        if k % 10 == 0 and k % 130:
            times = np.arange(10, dtype=np.int64) * 1_000_000
            ff = rm.joint_trajectory(now, names, times, traj.q[:10],
                                     efforts=rng.normal(size=(10, 6)))
            a.receive('/feedforward', ff)
            b.receive('/feedforward', ff)
        outs = [dict(c.update(now)) for c in (a, b)]
        x, y = (o['/effort_controller/commands'] for o in outs)
        assert x.data.tobytes() == y.data.tobytes() and a.last_error.tobytes() == \
            b.last_error.tobytes()
        assert x.data is a.last_tau and not a.last_tau.flags.writeable
        assert a.last_tau_ff is None or not a.last_tau_ff.flags.writeable
        assert rm.parse_float64_multiarray(x, 6).tobytes() == \
            rm._parse_float64_multiarray_sealed(x, 6).tobytes()
    assert a.rejected == b.rejected and a.feedforward_missing == b.feedforward_missing
    # a bad joint state is still rejected with the public parser's reason
    bad = rm._joint_state_sealed(10**9, names, checked, q, qd, eff)
    bad.position = np.where(np.arange(6) == 3, np.nan, bad.position)
    a.receive('/joint_states', bad)
    assert a.rejected['/joint_states:nonfinite'] == 1


@pytest.mark.skipif(not control_kernels.AVAILABLE, reason='numba not importable')
def test_controller_binds_the_kernel_entry_for_the_read_only_states():
    c, traj = _controller()
    assert c._pd is not control_kernels.pd_command and c._pd_traj is traj
    ro = np.zeros(6)
    ro.flags.writeable = False
    numba = pytest.importorskip('numba')
    sigs = list(control_kernels.pd_command.overloads)
    assert any(sig[3] == numba.typeof(ro) and sig[7] == numba.typeof(ro) for sig in sigs)


def test_plant_takes_sealed_and_public_commands_alike():
    params = default_puma560()
    model = build_model(params)
    plants = []
    for _ in range(2):
        sim = PumaSimulator(model, StickSlipFriction.from_parameters(params), seed=1,
                            gear_ratios=params.gear_ratios, encoder_counts=1000.0,
                            velocity_source='drive', torque_noise=0.2)
        sim.reset(np.array([0.0, 0.8, -3.0, 0.1, 0.7, 0.0]))
        plants.append(PlantComponent(sim, list(JOINT_NAMES), command_latency=0.001))
    rng = np.random.default_rng(9)
    for k in range(60):
        now = k * 1_000_000
        outs = [dict(p.update(now)) for p in plants]
        js = [o['/joint_states'] for o in outs]
        assert js[0].position.tobytes() == js[1].position.tobytes()
        assert not js[0].position.flags.writeable and rm._SEALED_JS[0] is js[1]
        tau = 5.0 * rng.normal(size=6)
        if k == 20:
            tau[2] = np.nan  # the sealed builder is only for finite commands: public here
        plants[0].receive('/effort_controller/commands', rm._float64_multiarray_sealed(tau)
                          if k != 20 else rm.float64_multiarray(np.zeros(6)))
        try:
            plants[1].receive('/effort_controller/commands', rm.float64_multiarray(tau))
        except ValueError:
            plants[1].receive('/effort_controller/commands',
                              rm.float64_multiarray(np.zeros(6)))
        for p in plants:
            for _, cmd in p._pending:
                assert cmd.flags.writeable
    assert [p._pending[-1][1].tobytes() for p in plants][0] == \
        [p._pending[-1][1].tobytes() for p in plants][1]


# ---------------------------------------------------------------------------- tracking log


@pytest.mark.parametrize('block', [1, 3, 256])
def test_tracking_log_by_reference_equals_the_copying_log(block):
    rng = np.random.default_rng(block)
    n = 4
    ref, log = TrackingLog(5, n), TrackingLog(5, n)
    log.BLOCK = block
    for k in range(700):
        t = k * 1e-3
        d, q, tau = (rng.standard_normal(n) for _ in range(3))
        ff = None if k % 7 == 0 else rng.standard_normal(n)
        if k % 97 == 5:  # now and then a copying row in between
            log.append(t, d - q, tau, ff)
        else:
            log.append_refs(t, d, q, tau, ff)
        ref.append(t, d - q, tau, ff)
        assert log.size == ref.size == k + 1
        if k % 131 == 0:  # reading the arrays writes what is pending
            np.testing.assert_array_equal(log.error[:log.size], ref.error[:ref.size])
    a, b = log.view(), ref.view()
    for key in ('time', 'error', 'tau', 'tau_ff'):
        assert a[key].tobytes() == b[key].tobytes(), key
    assert np.isnan(a['tau_ff'][0]).all()


def _loop_config(world, control):
    extra = [f'controller.control={control}'] if control else []
    return load_run_config(None, override_strings(world) + extra + [
        'invdyn.plots=false', 'invdyn.progress=false', 'invdyn.record=false',
        'learner.learner=none'])


@pytest.mark.parametrize('world, control', [('realistic', None), ('ideal', None),
                                            ('realistic', 'computed_torque'),
                                            ('ideal', 'pd')])
def test_every_array_the_loop_logs_by_reference_never_changes(world, control):
    loop = build_closed_loop(_loop_config(world, control))
    runner, ctrl, sim = loop.runner, loop.controller, loop.plant.simulator
    log, ref = TrackingLog(10, 6), TrackingLog(10, 6)
    seen = {}
    fast = 0
    for _ in range(600):
        t = runner.now_ns * 1e-9
        runner.step()
        desired = ctrl.last_desired
        if desired is None or sim.state.q.flags.writeable:  # run_job copies (reset state)
            assert runner.now_ns <= 2_000_000
            log.append(t, ctrl.last_error if desired is None else desired - sim.state.q,
                       ctrl.last_tau, ctrl.last_tau_ff)
            ref.append(t, ctrl.last_error if desired is None else desired - sim.state.q,
                       ctrl.last_tau, ctrl.last_tau_ff)
            continue
        fast += ctrl._q is rm._SEALED_JS[1]  # the sealed parse took the plant's message
        kept = (desired, sim.state.q, ctrl.last_tau, ctrl.last_tau_ff)
        for role, arr in zip(('desired', 'q', 'tau', 'tau_ff'), kept, strict=True):
            if arr is None:
                continue
            assert not arr.flags.writeable, role
            if role in ('q', 'tau'):  # a new array every step
                assert id(arr) not in seen or seen[id(arr)] is not arr, role
                seen[id(arr)] = arr
        log.append_refs(t, *kept)
        ref.append(t, desired - sim.state.q, ctrl.last_tau.copy(),
                   None if ctrl.last_tau_ff is None else ctrl.last_tau_ff.copy())
    a, b = log.view(), ref.view()
    for key in ('time', 'error', 'tau', 'tau_ff'):
        assert a[key].tobytes() == b[key].tobytes(), key
    assert not np.isnan(a['tau_ff'][-1]).any() or control == 'pd'
    assert fast >= 590
