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
The plant's sixth-pass fast paths (issue 12) against their reference paths.

`PumaSimulator._step_fused` (one output block per step, the last substep fused with the end of
the step, the ripple argument computed ahead) against the numpy path, including its fallbacks
(exact bounds check near a bound, divergence, reset between steps, configurations it does not
cover); the plant component's trusted message builders against the public ones.
"""

import dataclasses

from inverse_dynamics_learner import ros_messages as rm
import numpy as np
import pytest
from sim_node import plant_kernels
from sim_node.friction import StickSlipFriction
from sim_node.plant_component import PlantComponent
from sim_node.puma560 import build_model, default_puma560, RigidBodyDynamics
from sim_node.simulator import PumaSimulator, SimulationDivergedError
from stubs import assert_same_state, PLANT_PATH_CONFIGS, plant_test_torques

PARAMS = default_puma560()
MODEL = build_model(PARAMS)
Q0 = np.array([0.0, 0.8, -3.0, 0.1, 0.7, 0.0])
QD0 = np.array([0.3, -0.2, 0.3, 0.5, -0.5, 0.4])


def _pair(**kw):
    sims = []
    for compiled in (True, False):
        sim = PumaSimulator(MODEL, StickSlipFriction.from_parameters(PARAMS), seed=4,
                            gear_ratios=PARAMS.gear_ratios, effort_limits=PARAMS.effort_limits,
                            **kw)
        sim._compiled = compiled and plant_kernels.AVAILABLE
        sim.reset(Q0, QD0)
        sims.append(sim)
    return sims


@pytest.mark.skipif(not plant_kernels.AVAILABLE, reason='numba not importable')
@pytest.mark.parametrize('config', PLANT_PATH_CONFIGS)
def test_fused_step_is_bit_for_bit_the_numpy_path(config):
    fused, ref = _pair(**dict(config))
    assert fused._fusable and fused._compiled and not ref._compiled
    rbd = RigidBodyDynamics(MODEL)
    calls = []
    real = fused._step_fused
    fused._step_fused = lambda cmd: calls.append(1) or real(cmd)
    for k in range(1500):
        tau = plant_test_torques(fused, rbd, PARAMS, k)
        assert_same_state(fused.step(tau), ref.step(tau), k)
        if k == 700:  # a reset between steps: the ripple argument must follow the new state
            assert_same_state(fused.reset(Q0 + 0.1, -QD0), ref.reset(Q0 + 0.1, -QD0), k)
    assert len(calls) == 1500
    assert np.array_equal(fused.stuck, ref.stuck)
    st = fused.state  # the block's rows: read-only, each the state's own, one fresh per step
    for name in ('q', 'qd', 'tau_command', 'tau_applied'):
        assert not getattr(st, name).flags.writeable
    before = fused.state
    fused.step(np.zeros(6))
    assert not np.shares_memory(before.q, fused.state.q)
    assert not np.shares_memory(fused.state.q, fused.state.qd)


@pytest.mark.skipif(not plant_kernels.AVAILABLE, reason='numba not importable')
def test_noisy_configurations_keep_the_unfused_compiled_step():
    for kw in ({'position_noise': 1e-4}, {'effort_source': 'measured', 'effort_noise': 0.1}):
        fused, ref = _pair(**kw)
        assert not fused._fusable
        for k in range(50):
            assert_same_state(fused.step(np.full(6, 0.5)), ref.step(np.full(6, 0.5)), k)


@pytest.mark.skipif(not plant_kernels.AVAILABLE, reason='numba not importable')
def test_fused_step_near_and_beyond_the_bounds_is_the_numpy_path():
    # a joint spun up towards max_velocity: the kernel's squared-norm test hands the steps
    # near the bound to the exact check (the fallback), then the state blows up on both
    fused, ref = _pair(max_velocity=6.0, torque_ripple=0.3, ripple_cycles=2.0,
                       encoder_counts=1000.0, velocity_source='drive')
    push = np.array([0, 0, 0, 0, 0, 40.0])
    exact = _count_exact_checks(fused)
    for k in range(400):
        try:
            a = fused.step_valid(push)
        except SimulationDivergedError as err:
            with pytest.raises(SimulationDivergedError) as ref_err:
                ref.step_valid(push)
            assert str(err) == str(ref_err.value)
            break
        assert_same_state(a, ref.step_valid(push), k)
    else:
        pytest.fail('never diverged')
    assert exact == [1]  # (the blow-up itself: the kernel's test cannot accept it)
    for step in (fused.step, ref.step):
        with pytest.raises(SimulationDivergedError, match='reset'):
            step(push)
    # a state inside the bounds but outside the kernel's margin: the exact check accepts it
    # and the step is finished in Python (copies, sensing), the ripple argument recomputed
    fused, ref = _pair(max_velocity=6.0, torque_ripple=0.3, ripple_cycles=2.0,
                       encoder_counts=1000.0, velocity_source='drive')
    exact = _count_exact_checks(fused)
    bound = fused._scalars[plant_kernels.S_BOUND_QD2]
    for k in range(60):
        # every third step the kernel's test passes, the others the exact check runs
        fused._scalars[plant_kernels.S_BOUND_QD2] = 0.0 if k % 3 else bound
        assert_same_state(fused.step(push * 0.1), ref.step(push * 0.1), k)
        assert fused._ripple_ready == (k % 3 == 0)
    assert len(exact) == 40


def _count_exact_checks(sim):
    """Count the fused steps that fell back to the exact bounds check (they sense in Python)."""
    calls = []
    real_sense = sim._k_sense

    def counting(*args):
        calls.append(1)
        return real_sense(*args)
    sim._k_sense = counting
    real_diverge = sim._diverge

    def diverge(*args):
        calls.append(1)
        return real_diverge(*args)
    sim._diverge = diverge
    return calls


def _fields(obj):
    if hasattr(obj, '__msgtype__') and hasattr(obj, '__dict__'):
        return (type(obj), [(k, _fields(v)) for k, v in vars(obj).items()])
    if isinstance(obj, list):
        return ('list', [_fields(x) for x in obj])
    if isinstance(obj, np.ndarray):
        return ('ndarray', obj.dtype.str, obj.shape, obj.tobytes(), obj.flags.writeable,
                obj.flags.owndata)
    return (type(obj), obj)


def _outcome(fn, *args):
    try:
        return ('ok', _fields(fn(*args)))
    except ValueError as err:
        return ('error', type(err), str(err))


@pytest.mark.parametrize('seed', range(3))
def test_trusted_builders_make_what_the_public_builders_make(seed):
    rng = np.random.default_rng(seed)
    n = 6
    names = [f'joint_{i + 1}' for i in range(n)]
    checked = rm._checked_names(tuple(names), 'names')
    q, qd, tau = (rng.standard_normal(n) for _ in range(3))
    ro = q.copy()
    ro.flags.writeable = False  # the simulator's read-only rows: the message gets copies
    for stamp in (0, int(rng.integers(0, 2**31 * 10**9)), 2**31 * 10**9 - 1, np.int64(5),
                  -1, 2**31 * 10**9, 1.5):
        for pos in (q, ro):
            want = _outcome(rm.joint_state, stamp, names, pos, qd, tau)
            got = _outcome(rm._joint_state_trusted, stamp, names, checked, pos, qd, tau)
            assert got == want
        assert _outcome(rm._clock_trusted, stamp) == _outcome(rm.clock, stamp)
    msg = rm._joint_state_trusted(7, names, checked, ro, qd, tau)
    assert msg.position.flags.writeable and not np.shares_memory(msg.position, ro)
    assert msg.name is not names and msg.name == names
    # names changed after the check, or never valid: the public builder (its checks, errors)
    for other in (names[:-1], names[:-1] + ['joint_1'], names[:-1] + [''], tuple(names),
                  ['a', 'b', 'c', 'd', 'e', 'f']):
        want = _outcome(rm.joint_state, 9, other, q, qd, tau)
        assert _outcome(rm._joint_state_trusted, 9, other, checked, q, qd, tau) == want


def test_plant_component_messages_equal_the_public_builders():
    sim = PumaSimulator(MODEL, StickSlipFriction.from_parameters(PARAMS), seed=2,
                        gear_ratios=PARAMS.gear_ratios, encoder_counts=1000.0,
                        velocity_source='drive', torque_noise=0.2)
    sim.reset(Q0)
    names = [f'joint_{i + 1}' for i in range(6)]
    plant = PlantComponent(sim, names, measurement_latency=0.001, command_latency=0.001)
    seen = []
    for k in range(30):
        now = k * 1_000_000
        for topic, msg in plant.update(now):
            if topic == '/joint_states':
                want = rm.joint_state(rm.time_to_ns(msg.header.stamp), names, msg.position,
                                      msg.velocity, msg.effort)
                for field in ('position', 'velocity', 'effort'):  # the plant seals its arrays:
                    # immutable copies, views of bytes (test_speed7_graph.py)
                    setattr(want, field, np.frombuffer(getattr(want, field).tobytes()))
                assert _fields(msg) == _fields(want)
                seen.append(msg)
            else:
                assert _fields(msg) == _fields(rm.clock(now))
        plant.receive('/effort_controller/commands', rm.float64_multiarray(np.full(6, 0.1)))
    assert len(seen) == 29
    # names edited in place after construction: the public builder's check still applies
    plant.joint_names[0] = ''
    with pytest.raises(ValueError, match='non-empty str'):
        plant.update(30 * 1_000_000)
    bad = PlantComponent(sim, ['a', 'a', 'b', 'c', 'd', 'e'])
    with pytest.raises(ValueError, match='duplicates'):
        bad.update(0)


def test_sim_state_stays_the_frozen_dataclass():
    sim = PumaSimulator(MODEL, StickSlipFriction.from_parameters(PARAMS),
                        torque_ripple=0.2, ripple_cycles=1.0)
    sim.reset(Q0)
    st = sim.step(np.zeros(6))
    assert dataclasses.is_dataclass(st)
    with pytest.raises(dataclasses.FrozenInstanceError):
        st.q = None
    assert dataclasses.replace(st, step=3).step == 3
