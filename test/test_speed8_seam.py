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
The plant component's per-step path (issue 12, round 2, seam8) against its reference paths.

`_joint_state_sealed` (the sealed names cached per ``checked``)
against the public `joint_state` and `parse_joint_state`, and every fallback; `_clock_trusted`
against `clock`; `PumaSimulator.step_valid` against `step` on every step
path; `PlantComponent.update` (the due commands) against the method
`_apply_due_commands` called first and against the latency rule itself; `_make_state` (a
`_StateBuilder` that becomes a `SimState`) against the dataclass constructor.
"""

import copy
from dataclasses import astuple, fields, FrozenInstanceError, replace
import pickle

from inverse_dynamics_learner import ros_messages as rm
import numpy as np
import pytest
from sim_node.cli import load_run_config
from sim_node.plant_component import COMMANDS, PlantComponent
from sim_node.scenario import build_simulator
from sim_node.simulator import _make_state, _StateBuilder, SimState

NAMES = [f'joint_{i + 1}' for i in range(6)]
CHECKED = rm._checked_names(tuple(NAMES), 'names')
RNG = np.random.default_rng(8)


def _fields(msg):
    """Return the message's fields as plain Python values (arrays as lists)."""
    return (type(msg), msg.__msgtype__, type(msg.header), msg.header.__msgtype__,
            type(msg.header.stamp), msg.header.stamp.__msgtype__, msg.header.stamp.sec,
            msg.header.stamp.nanosec, msg.header.frame_id, list(msg.name),
            msg.position.tolist(), msg.velocity.tolist(), msg.effort.tolist(),
            list(vars(msg)), list(vars(msg.header)), list(vars(msg.header.stamp)))


@pytest.mark.parametrize('stamp', [0, 1, 999_999_999, 1_000_000_000, 12_345_678_901,
                                   (2**31) * 1_000_000_000 - 1])
def test_sealed_joint_state_equals_public(stamp):
    p, v, e = RNG.normal(size=(3, 6))
    msg = rm._joint_state_sealed(stamp, NAMES, CHECKED, p, v, e)
    assert _fields(msg) == _fields(rm.joint_state(stamp, NAMES, p, v, e))
    assert rm.serialize(msg) == rm.serialize(rm.joint_state(stamp, NAMES, p, v, e))
    for arr, src in ((msg.position, p), (msg.velocity, v), (msg.effort, e)):
        assert not arr.flags.writeable and not np.shares_memory(arr, src)
        with pytest.raises(ValueError):
            arr.flags.writeable = True
    assert msg.name is not NAMES
    parsed = rm._parse_joint_state_sealed(msg, list(NAMES))
    assert parsed.position is msg.position and parsed.effort is msg.effort
    ref = rm.parse_joint_state(msg, list(NAMES))
    assert parsed.stamp_ns == ref.stamp_ns == stamp


def test_sealed_names_follow_checked_and_edits():
    p, v, e = RNG.normal(size=(3, 6))
    msg = rm._joint_state_sealed(5, NAMES, CHECKED, p, v, e)
    msg.name.reverse()  # the receiver edits its message: the record's names are unchanged
    ref = rm.parse_joint_state(msg, list(NAMES))  # (reordered by name)
    got = rm._parse_joint_state_sealed(msg, list(NAMES))
    assert got.position.tolist() == ref.position.tolist() == p[::-1].tolist()
    msg2 = rm._joint_state_sealed(6, NAMES, CHECKED, p, v, e)
    assert rm._parse_joint_state_sealed(msg2, list(NAMES)).position is msg2.position
    # another `checked` (other names): the cache follows it
    other = [f'j{i}' for i in range(6)]
    msg3 = rm._joint_state_sealed(7, other, rm._checked_names(tuple(other), 'names'), p, v, e)
    assert list(msg3.name) == other
    assert rm._parse_joint_state_sealed(msg3, list(other)).position is msg3.position
    ref3 = rm._parse_joint_state_sealed(msg3, other[::-1])
    assert ref3.position.tolist() == p[::-1].tolist()  # (public parse: other order)
    # names no longer equal to `checked`: the public builder, its errors
    for names in (NAMES[:5], NAMES[::-1], tuple(NAMES), NAMES + ['x'], ['a'] * 6):
        try:
            want = _fields(rm.joint_state(8, names, p, v, e))
        except ValueError as err:
            with pytest.raises(type(err)) as got:
                rm._joint_state_sealed(8, names, CHECKED, p, v, e)
            assert str(got.value) == str(err)
            continue
        assert _fields(rm._joint_state_sealed(8, names, CHECKED, p, v, e)) == want
    mutable = list(NAMES)
    rm._joint_state_sealed(9, mutable, CHECKED, p, v, e)
    mutable[0] = 'changed'
    assert list(rm._joint_state_sealed(10, mutable, CHECKED, p, v, e).name) == mutable


@pytest.mark.parametrize('stamp', [-1, (2**31) * 1_000_000_000, 1.5, True, np.int64(3)])
def test_sealed_joint_state_bad_stamps_take_public_path(stamp):
    p, v, e = RNG.normal(size=(3, 6))
    try:
        want = _fields(rm.joint_state(stamp, NAMES, p, v, e))
    except (ValueError, TypeError) as err:
        with pytest.raises(type(err)):
            rm._joint_state_sealed(stamp, NAMES, CHECKED, p, v, e)
        return
    assert _fields(rm._joint_state_sealed(stamp, NAMES, CHECKED, p, v, e)) == want


@pytest.mark.parametrize('stamp', [0, 7, 1_000_000_000, 98_765_432_101,
                                   (2**31) * 1_000_000_000 - 1, -1, 2**31 * 10**9, 2.0])
def test_clock_trusted_equals_clock(stamp):
    def fields(m):
        return (type(m), m.__msgtype__, type(m.clock), m.clock.__msgtype__, m.clock.sec,
                m.clock.nanosec, list(vars(m)), list(vars(m.clock)))
    try:
        want = fields(rm.clock(stamp))
    except (ValueError, TypeError) as err:
        with pytest.raises(type(err)):
            rm._clock_trusted(stamp)
        return
    assert fields(rm._clock_trusted(stamp)) == want


def _sim(overrides):
    return build_simulator(load_run_config(None, overrides)['puma_sim'])


STATE_FIELDS = ('time', 'step', 'q', 'qd', 'q_measured', 'qd_measured', 'qdd_true',
                'tau_applied', 'q_start', 'qd_start', 'tau_command', 'effort_measured')


@pytest.mark.parametrize('overrides', [
    [], ['puma_sim.dynamics=pinocchio'], ['puma_sim.position_noise=0.001'],
    ['puma_sim.effort_source=measured'], ['puma_sim.friction_model=smooth'],
    ['puma_sim.friction=false'], ['puma_sim.friction_model=smooth', 'puma_sim.dynamics=pinocchio'],
])
def test_step_valid_equals_step(overrides):
    try:
        a, b = _sim(overrides), _sim(overrides)
    except Exception as err:  # (a parameter this build does not have)
        pytest.skip(f'config {overrides}: {err}')
    q0 = np.array([0.0, 0.8, -3.0, 0.1, 0.7, 0.0])
    a.reset(q0)
    b.reset(q0)
    taus = RNG.normal(0, 20, size=(300, 6))
    for tau in taus:
        sa, sb = a.step(tau), b.step_valid(np.ascontiguousarray(tau))
        for f in STATE_FIELDS:
            assert np.array_equal(getattr(sa, f), getattr(sb, f)), f


class _ReferencePlant(PlantComponent):
    """The plant component whose due commands are taken by `_apply_due_commands` first."""

    def update(self, now_ns):
        last = self._last_update_ns
        lat = self.command_latency_steps
        if last is not None and lat:
            self._apply_due_commands(last)
        self.command_latency_steps = 0  # (update's own call then sees none)
        try:
            return super().update(now_ns)
        finally:
            self.command_latency_steps = lat


@pytest.mark.parametrize('latency_steps', [0, 1, 2, 5])
@pytest.mark.parametrize('gap', [False, True])
def test_plant_update_inline_commands_equal_reference(latency_steps, gap):
    q0 = np.array([0.0, 0.8, -3.0, 0.1, 0.7, 0.0])
    plants = []
    for cls in (PlantComponent, _ReferencePlant):
        sim = _sim([])
        sim.reset(q0)
        plants.append(cls(sim, NAMES, command_timeout=0.004, measurement_latency=0.001,
                          command_latency=latency_steps * 1e-3))
    taus = RNG.normal(0, 10, size=(200, 6))
    sent = {}
    for k in range(200):
        now = k * 1_000_000
        outs = [p.update(now) for p in plants]
        assert [t for t, _ in outs[0]] == [t for t, _ in outs[1]]
        for (_, m0), (_, m1) in zip(outs[0], outs[1], strict=True):
            assert _fields(m0) == _fields(m1) if hasattr(m0, 'header') else \
                (m0.clock.sec, m0.clock.nanosec) == (m1.clock.sec, m1.clock.nanosec)
        sa, sb = plants[0].simulator.state, plants[1].simulator.state
        assert sa.tau_command.tolist() == sb.tau_command.tolist()
        # the latency rule itself: the command received at step j acts over step j + lat + 1
        # (received during step j's publication, applied from its next update)
        j = k - 1 - latency_steps
        if k > 0 and j in sent and sent[j] is not None:
            want = np.clip(sent[j], -plants[0].simulator.effort_limits,
                           plants[0].simulator.effort_limits)
            assert sa.tau_command.tolist() == want.tolist()
        if gap and 80 <= k < 120:  # commands stop: the timeout (zero torque) on both
            sent[k] = None
            continue
        sent[k] = taus[k]
        for p in plants:
            p.receive(COMMANDS, rm.float64_multiarray(taus[k]))
    assert plants[0].timeouts == plants[1].timeouts
    assert (plants[0].timeouts > 0) == gap


def test_make_state_is_the_dataclass_object():
    vals = [0.25, 7] + [RNG.normal(size=6) for _ in range(10)]
    st = _make_state(*vals)
    ref = SimState(*vals)
    assert type(st) is SimState and not isinstance(st, _StateBuilder)
    for f in fields(SimState):
        assert getattr(st, f.name) is getattr(ref, f.name)
    assert st == ref and repr(st) == repr(ref)
    with pytest.raises(FrozenInstanceError):
        st.time = 1.0
    with pytest.raises(FrozenInstanceError):
        del st.q
    for obj in (st, ref):  # (a new attribute: whatever the dataclass raises, on both)
        with pytest.raises((AttributeError, TypeError)):
            obj.other = 1
    moved = replace(st, step=8)
    assert type(moved) is SimState and moved.step == 8 and moved.q is st.q
    assert copy.copy(st) == st and pickle.loads(pickle.dumps(st)).step == 7
    assert astuple(st)[:2] == (0.25, 7)
