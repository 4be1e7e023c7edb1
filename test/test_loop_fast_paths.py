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
The closed loop's per-step fast paths against their reference paths.

Each fast path (batched joint-state input of the learner component, the estimator's batch
push and window search, ...) must give exactly what the one-message-at-a-time reference gives:
the same bytes, the same counters, the same errors.
"""

import copy
import logging

from inverse_dynamics_learner import learner_component as lc_module
from inverse_dynamics_learner import ros_messages as rm
from inverse_dynamics_learner.acceleration import SampleEstimator
from inverse_dynamics_learner.learner_component import JOINT_STATES, LearnerComponent
import numpy as np
import pytest
from sim_node import control_kernels, plant_kernels
from sim_node.controller_component import ControllerComponent
from sim_node.controllers import PD_KD, PD_KP
from sim_node.friction import StickSlipFriction
from sim_node.puma560 import (
    build_model,
    default_puma560,
    JOINT_NAMES,
    PUMA_EFFORT_LIMITS,
    RigidBodyDynamics,
)
from sim_node.simulator import PumaSimulator
from sim_node.trajectories import asterisk_joint_trajectory, JointTrajectory
from stubs import general_parse_joint_trajectory, RecordingLearner

NAMES = [f'joint_{i + 1}' for i in range(3)]


def _states(rng, count, start_ns=0, step_ns=1_000_000):
    """Random joint states (stamp ns, q, qd, effort) at a jittered 1 kHz rate."""
    stamps = start_ns + step_ns * np.arange(1, count + 1) + rng.integers(0, 400_000, count)
    return [(int(s), rng.normal(size=3), rng.normal(size=3), rng.normal(size=3))
            for s in stamps]


@pytest.mark.parametrize('capacity', [16, 50, 1024])
def test_push_many_equals_push_one_by_one_also_across_the_ring_wrap(capacity):
    rng = np.random.default_rng(1)
    one = SampleEstimator(3, window=0.012, min_messages=8, capacity=capacity)
    many = SampleEstimator(3, window=0.012, min_messages=8, capacity=capacity)
    states = _states(rng, 300)
    for k in range(0, len(states), 7):  # batches of 7 (not a divisor of any capacity)
        batch = states[k:k + 7]
        for s in batch:
            one.push(*s)
        fields = [np.stack([s[i] for s in batch]) for i in (1, 2, 3)]
        many.push_many(np.array([s[0] for s in batch]), *fields)
        a, b = one.estimate(), many.estimate()
        assert (a is None) == (b is None)
        if a is not None:
            assert a.stamp_ns == b.stamp_ns
            for x, y in zip((a.q, a.qd, a.qdd, a.tau), (b.q, b.qd, b.qdd, b.tau), strict=True):
                assert x.tobytes() == y.tobytes()
    assert one.skipped == many.skipped


def test_push_many_rejects_bad_batches_and_leaves_the_buffer_unchanged():
    rng = np.random.default_rng(2)
    est = SampleEstimator(3, window=0.012, min_messages=8, capacity=32)
    for s in _states(rng, 20):
        est.push(*s)
    before = est.estimate()
    good = np.zeros((2, 3))
    bad = good.copy()
    bad[1, 2] = np.nan
    last = int(est._last_stamp)
    with pytest.raises(ValueError, match='increase'):
        est.push_many(np.array([last + 10, last + 5]), good, good, good)
    with pytest.raises(ValueError, match='increase'):
        est.push_many(np.array([last, last + 5]), good, good, good)
    with pytest.raises(ValueError, match='finite'):
        est.push_many(np.array([last + 1, last + 2]), good, bad, good)
    with pytest.raises(ValueError, match='shape'):
        est.push_many(np.array([last + 1, last + 2]), good, good, np.zeros((2, 2)))
    after = est.estimate()
    assert before.tau.tobytes() == after.tau.tobytes() and before.stamp_ns == after.stamp_ns


def _component():
    return LearnerComponent(RecordingLearner(3), NAMES, update_rate_hz=100.0, sample_window=0.012,
                            sample_min_messages=8, report_timing=False)


def _bad_messages(rng, stamp_ns):
    """Malformed joint states of every kind the parser rejects, all at ``stamp_ns``."""
    q = rng.normal(size=3)
    nan = q.copy()
    nan[0] = np.nan
    msgs = [rm.joint_state(stamp_ns, NAMES, q, q, q) for _ in range(6)]
    msgs[0].position = nan                       # nonfinite
    msgs[1].velocity = q[:2].copy()              # length
    msgs[2].effort = rm._EMPTY                   # missing (effort is required)
    msgs[3].name = ['joint_1', 'joint_2', 'x']   # names
    msgs[4].header.stamp.nanosec = 2_000_000_000  # stamp
    msgs[5].position = q.astype(np.float32)      # not float64: the general path converts it
    return msgs


def test_batched_input_equals_the_per_message_path_with_bad_and_reordered_messages(caplog):
    rng = np.random.default_rng(3)
    fast, ref = _component(), _component()
    perm = [2, 0, 1]
    t = 0
    for tick in range(1, 40):
        msgs = []
        while t < tick * 10_000_000:
            t += 1_000_000 + int(rng.integers(0, 300_000))
            q, qd, e = rng.normal(size=(3, 3))
            msgs.append(rm.joint_state(t, NAMES, q, qd, e))
        if tick % 5 == 0:   # some malformed ones in between
            msgs[3:3] = _bad_messages(rng, t - 1)
        if tick % 7 == 0:   # a stamp that goes backwards
            msgs.insert(2, rm.joint_state(5, NAMES, *rng.normal(size=(3, 3))))
        if tick % 9 == 0:   # joints in another order (mapped by name)
            q, qd, e = rng.normal(size=(3, 3))
            t += 1_000_000
            msgs.append(rm.joint_state(t, [NAMES[i] for i in perm], q[perm], qd[perm], e[perm]))
        for m in msgs:
            fast.receive(JOINT_STATES, m)
            ref.on_joint_state(m)
        fast.update(tick * 10_000_000)
        ref.update(tick * 10_000_000)
    assert fast.rejected == ref.rejected and sum(ref.rejected.values()) > 10
    assert {k.split(':')[1] for k in ref.rejected} >= {
        'nonfinite', 'length', 'missing', 'names', 'stamp', 'stamp_not_increasing'}
    a, b = np.array(fast.learner.samples), np.array(ref.learner.samples)
    assert a.shape == b.shape and len(a) > 20 and a.tobytes() == b.tobytes()
    assert repr(fast.diagnostics()) == repr(ref.diagnostics())  # (NaN std: compare text)


def test_queued_joint_states_are_counted_when_read_before_a_tick():
    rng = np.random.default_rng(4)
    comp = _component()
    for m in _bad_messages(rng, 1_000_000)[:2]:
        comp.receive(JOINT_STATES, m)
    assert comp.rejected == {'/joint_states:nonfinite': 1, '/joint_states:length': 1}
    assert comp.diagnostics()['rejected_total'] == 2
    comp.receive(JOINT_STATES, rm.joint_state(3_000_000, NAMES, *rng.normal(size=(3, 3))))
    assert comp.estimator._count == 1  # reading the estimator decodes the queue first


def test_joint_state_queue_stays_bounded_without_ticks_and_loses_nothing():
    rng = np.random.default_rng(6)
    fast, ref = _component(), _component()
    count = 5 * lc_module.JS_QUEUE_LIMIT + 7
    for stamp, q, qd, e in _states(rng, count):
        msg = rm.joint_state(stamp, NAMES, q, qd, e)
        fast.receive(JOINT_STATES, msg)
        ref.on_joint_state(msg)
        assert len(fast._js_queue) < lc_module.JS_QUEUE_LIMIT  # no tick ever came
    a, b = fast.estimator, ref.estimator
    assert a._count == b._count == min(count, b._ring_size)
    for name in ('_q', '_qd', '_effort', '_stamps'):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name


def test_a_bad_message_is_logged_once_with_its_reason(caplog):
    comp = _component()
    rng = np.random.default_rng(5)
    with caplog.at_level(logging.WARNING):
        for k in range(3):
            comp.receive(JOINT_STATES, _bad_messages(rng, (k + 1) * 1_000_000)[0])
        comp.update(10_000_000)
    assert comp.rejected['/joint_states:nonfinite'] == 3
    assert caplog.text.count('rejected /joint_states message (nonfinite)') == 1


@pytest.mark.parametrize('capacity', [16, 23, 64])
def test_window_search_equals_a_search_of_the_whole_ordered_ring(capacity):
    rng = np.random.default_rng(6)
    est = SampleEstimator(3, window=0.012, min_messages=8, capacity=capacity)
    for s in _states(rng, 200):
        est.push(*s)
        c = est._count  # the reference: order the whole ring, search it
        idx = (est._head - c + np.arange(c)) % capacity
        first = np.searchsorted(est._stamps[idx], est._last_stamp - est._window_ns)
        assert est._window_indices().tolist() == idx[first:].tolist()


_SENSING = [
    # the realistic world's sensing and actuator (encoders, drive velocity, noise, ripple)
    {'encoder_counts': 4000.0, 'velocity_source': 'drive', 'velocity_cutoff_hz': 300.0,
     'torque_noise': 0.3, 'torque_ripple': 0.2, 'ripple_cycles': 2.0,
     'effort_source': 'commanded'},
    # every other branch: no encoders, random sensor noise, measured effort, no ripple
    {'position_noise': 1e-4, 'velocity_noise': 1e-3, 'torque_noise': 0.1,
     'effort_source': 'measured', 'effort_noise': 0.05},
    {'encoder_counts': 1000.0, 'velocity_source': 'true', 'effort_source': 'applied',
     'torque_ripple': 0.5, 'ripple_cycles': 1.0},
]


@pytest.mark.skipif(not plant_kernels.AVAILABLE, reason='numba not importable')
@pytest.mark.parametrize('sensing', _SENSING)
def test_compiled_plant_step_is_bit_for_bit_the_numpy_path(sensing):
    params = default_puma560()
    model = build_model(params)
    sims = []
    for compiled in (True, False):
        sim = PumaSimulator(model, StickSlipFriction.from_parameters(params), seed=3,
                            gear_ratios=params.gear_ratios, effort_limits=params.effort_limits,
                            **sensing)
        sim._compiled = compiled
        sim.reset(np.array([0.0, 0.8, -3.0, 0.1, 0.7, 0.0]),
                  np.array([0.3, -0.2, 0.3, 0.5, -0.5, 0.4]))
        sims.append(sim)
    assert sims[0]._compiled and not sims[1]._compiled
    assert sims[0]._k_advance is not plant_kernels.advance_net_torque  # bound entry points
    rbd = RigidBodyDynamics(model)
    breakaway = StickSlipFriction.from_parameters(params).static_pos
    fields = ('q', 'qd', 'q_measured', 'qd_measured', 'qdd_true', 'tau_applied', 'q_start',
              'qd_start', 'tau_command', 'effort_measured')
    for k in range(2500):  # coast to rest, then break away and reverse; clamp at the limits
        tau = rbd.gravity(sims[0].state.q)
        if k >= 1200:
            tau = tau + 1.5 * breakaway * np.sin(np.arange(6) + k * 0.004)
        if k % 500 == 7:
            tau = tau + 10.0 * params.effort_limits  # clamped
        if k % 3 == 0:  # a strided command (the entry points take contiguous arrays only)
            tau = np.repeat(tau, 2)[::2]
            assert not tau.flags.c_contiguous
        a, b = (s.step(tau) for s in sims)
        assert a.time == b.time and a.step == b.step
        for name in fields:
            assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), (k, name)
            assert getattr(a, name).flags.writeable == getattr(b, name).flags.writeable
    assert np.array_equal(sims[0].stuck, sims[1].stuck)


@pytest.mark.skipif(not plant_kernels.AVAILABLE, reason='numba not importable')
def test_kernel_entry_points_compute_what_the_dispatchers_compute():
    rng = np.random.default_rng(5)

    def args(seed_arrays):
        q, qd, inv_res, res, qc, vf = (a.copy() for a in seed_arrays)
        return [q, qd, True, inv_res, res, True, qc, vf, 0.25, 3.0, np.empty(4), np.empty(4)]

    seed = [rng.normal(size=4) for _ in range(6)]
    fast = plant_kernels.fast_entry(plant_kernels.sense, *args(seed))
    assert fast is not plant_kernels.sense
    a, b = args(seed), args(seed)
    fast(*a)
    plant_kernels.sense(*b)
    for x, y in zip(a, b, strict=True):
        if isinstance(x, np.ndarray):
            assert x.tobytes() == y.tobytes()
    # fallbacks: a plain function, or examples the kernel cannot take, give the checked call

    def plain(x):
        return x
    assert plant_kernels.fast_entry(plain, 1.0) is plain
    assert plant_kernels.fast_entry(plant_kernels.sense, 'q') is plant_kernels.sense


@pytest.mark.parametrize('compiled', [True, False])
def test_step_of_a_validated_command_is_step(compiled):
    # the plant component's `step_valid` (no second conversion and check) gives the states
    # `step` gives, and refuses to go on after a blow-up as `step` does
    from sim_node.simulator import SimulationDivergedError
    params = default_puma560()
    model = build_model(params)
    sims = []
    for _ in range(2):
        sim = PumaSimulator(model, StickSlipFriction.from_parameters(params), seed=1,
                            gear_ratios=params.gear_ratios, effort_limits=np.full(6, 1e6),
                            encoder_counts=1000.0, velocity_source='drive',
                            torque_noise=0.2, torque_ripple=0.3, ripple_cycles=3.0,
                            max_velocity=8.0)
        sim._compiled = compiled and plant_kernels.AVAILABLE
        sim.reset(np.array([0.0, 0.8, -3.0, 0.1, 0.7, 0.0]))
        sims.append(sim)
    rbd = RigidBodyDynamics(model)
    rng = np.random.default_rng(9)
    for k in range(400):
        tau = rbd.gravity(sims[0].state.q) + rng.normal(0.0, 3.0, 6)
        a, b = sims[0].step(tau), sims[1].step_valid(tau)
        assert a.time == b.time
        for name in ('q', 'qd', 'q_measured', 'qd_measured', 'qdd_true', 'tau_applied',
                     'tau_command', 'effort_measured'):
            assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), (k, name)
    push = np.array([0, 0, 0, 0, 0, 500.0])
    for step in (sims[0].step, sims[1].step_valid):
        with pytest.raises(SimulationDivergedError, match='joint_'):
            for _ in range(1000):
                step(push)
        with pytest.raises(SimulationDivergedError, match='reset'):
            step(push)


def test_fast_state_constructor_builds_the_dataclass_state():
    import dataclasses

    from sim_node.simulator import _make_state, SimState
    values = [0.25, 7] + [np.full(3, float(k)) for k in range(10)]
    fast, ref = _make_state(*values), SimState(*values)
    assert type(fast) is SimState
    for f in dataclasses.fields(SimState):
        assert getattr(fast, f.name) is getattr(ref, f.name)
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.time = 1.0
    assert dataclasses.replace(fast, step=8).step == 8 and repr(fast) == repr(ref)


@pytest.mark.parametrize('source', ['position', 'velocity'])
def test_reused_fit_of_a_steady_rate_is_bit_for_bit_a_fresh_fit(source):
    rng = np.random.default_rng(7)
    cached = SampleEstimator(3, window=0.02, min_messages=8, source=source)
    fresh = SampleEstimator(3, window=0.02, min_messages=8, source=source)
    t, hits = 0, 0
    for k in range(600):
        # steady 1 kHz, then jittered stamps, then a gap, then steady again
        t += 1_000_000 + (int(rng.integers(0, 200_000)) if 200 <= k < 300 else 0)
        t += 6_000_000 if k == 400 else 0  # > max_gap = 5 ms
        state = (t, *rng.normal(size=(3, 3)))
        cached.push(*state)
        fresh.push(*state)
        hits += cached._fit_cache is not None and cached._fit_cache[0] == (
            cached._stamps[cached._window_indices()]
            - cached._stamps[cached._window_indices()][0]).tobytes()
        fresh._fit_cache = None  # always the full fit
        a, b = cached.estimate(), fresh.estimate()
        assert (a is None) == (b is None), k
        if a is not None:
            assert a.stamp_ns == b.stamp_ns
            for x, y in zip((a.q, a.qd, a.qdd, a.tau), (b.q, b.qd, b.qdd, b.tau), strict=True):
                assert x.tobytes() == y.tobytes(), k
            assert cached.last_weights.tobytes() == fresh.last_weights.tobytes()
    assert cached.skipped == fresh.skipped and cached.skipped['gap'] > 0
    assert hits > 300  # the steady parts reuse the fit


@pytest.mark.skipif(not control_kernels.AVAILABLE, reason='numba not importable')
@pytest.mark.parametrize('control', ['pd_feedforward', 'pd'])
@pytest.mark.parametrize('layout', ['C', 'F'])
def test_compiled_controller_law_is_bit_for_bit_the_numpy_path(control, layout):
    traj = asterisk_joint_trajectory(build_model(default_puma560()), n_rays=2)
    if layout == 'F':  # tables in Fortran order: the checked dispatcher, not the entry point
        traj = JointTrajectory(*(np.asfortranarray(a) for a in (traj.q, traj.qd, traj.qdd)),
                               dt=traj.dt)
        assert not traj.q.flags.c_contiguous
    names = list(JOINT_NAMES)
    ctrls = [ControllerComponent(traj, names, control, PD_KP, PD_KD, PUMA_EFFORT_LIMITS)
             for _ in range(2)]
    ctrls[1]._compiled = False
    assert ctrls[0]._compiled
    assert (ctrls[0]._pd_traj is traj) == (layout == 'C')
    assert (ctrls[0]._pd is control_kernels.pd_command) == (layout == 'F')
    rng = np.random.default_rng(8)
    seen_clamp = seen_missing = False
    for k in range(3000):
        now = k * 1_000_000
        # measured state near the desired one; now and then far off (clamped torques)
        far = 50.0 if k % 97 == 0 else 1e-3
        q = traj.q[k % traj.n_samples] + far * rng.normal(size=6)
        qd = traj.qd[k % traj.n_samples] + far * rng.normal(size=6)
        js = rm.joint_state(now, names, q, qd, None)
        if k % 10 == 0 and k % 300 != 0:  # feedforward for the next 10 ms (some missing)
            times = np.arange(10, dtype=np.int64) * 1_000_000
            pts = traj.q[(k + np.arange(10)) % traj.n_samples]
            ff = rm.joint_trajectory(now, names, times, pts, efforts=rng.normal(size=(10, 6)))
        else:
            ff = None
        outs = []
        for c in ctrls:
            c.receive('/joint_states', js)
            if ff is not None:
                c.receive('/feedforward', ff)
            outs.append(dict(c.update(now)))
        a, b = (o['/effort_controller/commands'].data for o in outs)
        assert a.tobytes() == b.tobytes(), k
        assert ctrls[0].last_error.tobytes() == ctrls[1].last_error.tobytes()
        seen_clamp |= bool(np.any(np.abs(a) == PUMA_EFFORT_LIMITS))
        seen_missing |= ctrls[0].last_tau_ff is None
    assert seen_clamp and seen_missing
    assert ctrls[0].feedforward_missing == ctrls[1].feedforward_missing


def _rosbags_cdr(msg):
    return bytes(rm.TYPESTORE.serialize_cdr(msg, msg.__msgtype__, little_endian=True))


def _edits():
    """Return changes made to a built trajectory after building (each must be seen)."""
    def write_in_place(m):
        m.points[1].positions[2] = 7.0

    def replace_array(m):
        m.points[0].velocities = np.arange(3.0)

    def replace_point(m):
        m.points[2] = rm.JointTrajectoryPoint(
            positions=np.ones(3), velocities=np.ones(3), accelerations=np.ones(3),
            effort=rm._EMPTY, time_from_start=m.points[2].time_from_start)

    def append_point(m):
        p = m.points[-1]
        m.points.append(rm.JointTrajectoryPoint(
            positions=p.positions.copy(), velocities=p.velocities.copy(),
            accelerations=p.accelerations.copy(), effort=rm._EMPTY,
            time_from_start=rm.Duration(sec=9, nanosec=0)))

    def new_list(m):
        m.points = list(m.points[:2])

    def change_time(m):
        m.points[1].time_from_start.nanosec += 1

    def nan_in_place(m):
        m.points[0].accelerations[0] = np.nan

    def rename(m):
        m.joint_names = [NAMES[2], NAMES[0], NAMES[1]]

    def deep_copy_then_write(m):
        c = copy.deepcopy(m)
        c.points[1].positions[0] = 3.0  # a copy's rows are not views of the copied blocks
        m.__dict__.update(c.__dict__)

    return [write_in_place, replace_array, replace_point, append_point, new_list,
            change_time, nan_in_place, rename, deep_copy_then_write]


@pytest.mark.parametrize('edit', _edits(), ids=lambda f: f.__name__)
def test_built_trajectory_fast_paths_see_every_later_change(edit):
    rng = np.random.default_rng(9)
    times = np.arange(4, dtype=np.int64) * 1_000_000
    msg = rm.joint_trajectory(5_000_000, NAMES, times, rng.normal(size=(4, 3)),
                              rng.normal(size=(4, 3)), rng.normal(size=(4, 3)),
                              frame_id='f')
    assert rm._built_blocks(msg) is not None
    edit(msg)
    assert bytes(rm.serialize_cdr(msg, rm.JOINT_TRAJECTORY)) == _rosbags_cdr(msg)
    require = ('positions', 'velocities', 'accelerations')
    try:
        want = general_parse_joint_trajectory(msg, NAMES, require)
    except rm.MessageError as err:
        with pytest.raises(rm.MessageError) as got:
            rm.parse_joint_trajectory(msg, NAMES, require=require)
        assert got.value.reason == err.reason
        return
    have = rm.parse_joint_trajectory(msg, NAMES, require=require)
    assert have.stamp_ns == want.stamp_ns
    assert have.times_from_start_ns.tolist() == want.times_from_start_ns.tolist()
    for a, b in zip(have[2:], want[2:], strict=True):
        assert (a is None and b is None) or a.tobytes() == b.tobytes()


def test_built_trajectory_parse_returns_arrays_the_caller_owns():
    pos = np.ones((2, 3))
    msg = rm.joint_trajectory(0, NAMES, np.array([0, 1]), pos, efforts=np.zeros((2, 3)))
    parsed = rm.parse_joint_trajectory(msg, NAMES, require=('positions', 'efforts'))
    parsed.positions[0, 0] = 5.0
    parsed.efforts[1, 1] = 5.0
    assert msg.points[0].positions[0] == 1.0 and msg.points[1].effort[1] == 0.0
    assert pos[0, 0] == 1.0  # the builder copied its input
