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


"""Physical effects of the realistic plant (issue 9), each against an independent truth."""

from __future__ import annotations

import math

from inverse_dynamics_learner import ros_messages as rm
import numpy as np
import pinocchio as pin
import pytest
from sim_node import plant_kernels
from sim_node.friction import FrictionModel, StickSlipFriction
from sim_node.plant_component import PlantComponent
from sim_node.puma560 import (
    build_model,
    com_length_scales,
    default_puma560,
    perturbed_parameters,
    QN,
    RigidBodyDynamics,
    with_payload,
)
from sim_node.scenario import build_closed_loop, build_simulator, PUMA_SIM_SCHEMA
from sim_node.simulator import PumaSimulator
from sim_node.worlds import world_config

PARAMS = default_puma560()
MODEL = build_model(PARAMS)
NAMES = [f'joint_{i + 1}' for i in range(6)]
Q0 = np.array([0.1, 0.7, -2.9, 0.2, 0.6, -0.1])
MS = 1_000_000


def _zero_gravity_model() -> pin.Model:
    model = build_model(PARAMS)
    model.gravity.linear = np.zeros(3)
    return model


def _one_joint(inertia: float = 1.0) -> pin.Model:
    """Return a one revolute-Z joint model (axis along gravity: no gravity torque)."""
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), 'joint_1')
    model.appendBodyToJoint(jid, pin.Inertia(1.0, np.zeros(3), np.diag([1.0, 1.0, inertia])),
                            pin.SE3.Identity())
    model.effortLimit = np.array([1e3])
    return model


# ------------------------------------------------------------------ encoders and drive velocity
def test_published_position_steps_are_whole_encoder_counts() -> None:
    sim = PumaSimulator(_zero_gravity_model(), None, gear_ratios=PARAMS.gear_ratios,
                        encoder_counts=1000)
    sim.reset(Q0, np.array([0.03, -0.02, 0.025, 0.03, -0.02, 0.03]))  # < 1 count per step
    qm = np.array([sim.step(np.zeros(6)).q_measured for _ in range(300)])
    count = 2 * math.pi / (1000 * np.abs([-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686]))
    steps = np.diff(qm, axis=0) / count
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)
    for j in range(6):  # the smallest non-zero change is one count
        nz = np.abs(steps[:, j])[np.abs(steps[:, j]) > 0.5]
        assert nz.size > 10 and nz.min() == pytest.approx(1.0, abs=1e-6)
    true_q = np.array(sim.state.q)
    assert np.all(np.abs(sim.state.q_measured - true_q) <= count + 1e-12)


def test_drive_velocity_is_the_low_passed_difference_of_the_counts() -> None:
    fc, dt = 150.0, 1e-3
    sim = PumaSimulator(MODEL, None, gear_ratios=PARAMS.gear_ratios, encoder_counts=1000,
                        velocity_source='drive', velocity_cutoff_hz=fc)
    sim.reset(Q0)
    rng = np.random.default_rng(0)
    states = [sim.state] + [sim.step(rng.normal(0, 5.0, 6)) for _ in range(400)]
    qm = np.array([s.q_measured for s in states])
    vm = np.array([s.qd_measured for s in states])
    alpha = 1 - math.exp(-2 * math.pi * fc * dt)
    v = np.zeros(6)
    for k in range(1, len(states)):  # a second implementation of the drive's estimator
        v = v + alpha * ((qm[k] - qm[k - 1]) / dt - v)
        np.testing.assert_allclose(vm[k], v, atol=1e-9)
    true_v = np.array([s.qd for s in states])
    assert not np.allclose(vm, true_v, atol=1e-3)              # it is not the true state
    # but it follows it: the filter lag is 1/(2π fc) ≈ 1 ms plus half a step of difference
    lagged = np.array([s.qd for s in states[:-2]])
    assert np.sqrt(np.mean((vm[2:] - lagged) ** 2)) < 0.5 * np.sqrt(np.mean(true_v ** 2))


# ------------------------------------------------------------------ latency
def _plant(sim: PumaSimulator, **kw: object) -> PlantComponent:
    return PlantComponent(sim, NAMES, command_timeout=1.0, **kw)


def _run_commands(plant: PlantComponent, commands: np.ndarray) -> list:
    """Run the plant as the runner does: update at t, then the command of t arrives."""
    out = []
    for k, tau in enumerate(commands):
        out += [m for topic, m in plant.update(k * MS) if topic == '/joint_states']
        plant.receive('/effort_controller/commands', rm.float64_multiarray(tau))
    return out


def _lag_of_motion(command_latency: float, measurement_latency: float) -> int:
    """Lag (steps) of the peak cross-correlation of a white torque and the published motion."""
    sim = PumaSimulator(_zero_gravity_model(), None)
    sim.reset(Q0)
    plant = _plant(sim, command_latency=command_latency,
                   measurement_latency=measurement_latency)
    rng = np.random.default_rng(1)
    u = rng.normal(0.0, 2.0, (1500, 6))
    msgs = _run_commands(plant, u)
    t_pub = np.arange(len(u))[len(u) - len(msgs):]  # publication step of each message
    v = np.array([m.velocity for m in msgs])[:, 3]
    acc = np.diff(v)                                # motion seen between two publications
    pub = t_pub[1:]
    lags = range(0, 10)
    corr = [np.dot(acc[pub - lag >= 0], u[pub[pub - lag >= 0] - lag, 3]) for lag in lags]
    return int(np.argmax(corr))


def test_cross_correlation_of_command_and_motion_shifts_by_the_latency() -> None:
    base = _lag_of_motion(0.0, 0.0)
    assert base == 1      # the command of t acts over [t, t + 1 ms]: seen at t + 1 ms
    assert _lag_of_motion(0.001, 0.0) == base + 1
    assert _lag_of_motion(0.003, 0.0) == base + 3
    assert _lag_of_motion(0.0, 0.001) == base + 1
    assert _lag_of_motion(0.0, 0.003) == base + 3
    assert _lag_of_motion(0.001, 0.001) == base + 2


@pytest.mark.parametrize('latency_steps', [0, 2])
def test_applied_command_follows_latency_gaps_and_timeout(latency_steps: int) -> None:
    # commands arrive at irregular steps (bursts, gaps longer than the 3 ms timeout); the
    # setpoint of every step is checked against a direct model of the schedule: the newest
    # command received at or before k − 1 − L acts over [k − 1, k] ms (received at r, it acts
    # from r + L and times out 3 ms after that), else zero torque
    sim = PumaSimulator(_zero_gravity_model(), None, effort_source='commanded')
    sim.reset(Q0)
    plant = PlantComponent(sim, NAMES, command_timeout=0.003,
                           command_latency=latency_steps * 1e-3)
    rng = np.random.default_rng(4)
    arrives = rng.random(400) < 0.6
    arrives[100:110] = False  # a gap beyond the timeout
    u = rng.normal(0.0, 1.0, (400, 6))
    received: list[tuple[int, np.ndarray]] = []
    timeouts = 0
    for k in range(400):
        plant.update(k * MS)
        if k:
            start = k - 1
            due = [(r, c) for r, c in received if r <= start - latency_steps]
            want = np.zeros(6)
            if due:
                r, c = due[-1]
                if k - (r + latency_steps) <= 3:
                    want = c
                else:
                    timeouts += 1
            np.testing.assert_array_equal(sim.state.tau_command, want, err_msg=str(k))
        if arrives[k]:
            plant.receive('/effort_controller/commands', rm.float64_multiarray(u[k]))
            received.append((k, u[k]))
    assert plant.timeouts == timeouts > 10


def test_stamps_are_measurement_times_and_effort_is_the_delayed_clamped_command() -> None:
    sim = PumaSimulator(MODEL, None, effort_limits=PARAMS.effort_limits,
                        torque_noise=0.3, effort_source='commanded')
    sim.reset(Q0)
    plant = _plant(sim, command_latency=0.002, measurement_latency=0.001)
    rng = np.random.default_rng(2)
    u = rng.normal(0.0, 80.0, (60, 6))              # often beyond the effort limits
    msgs = _run_commands(plant, u)
    assert len(msgs) == 59                          # nothing is a measurement of t < 0
    stamps = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in msgs])
    np.testing.assert_array_equal(stamps, np.arange(59) * MS)   # published 1 ms late
    eff = np.array([m.effort for m in msgs])
    clamped = np.clip(u, -PARAMS.effort_limits, PARAMS.effort_limits)
    # the measurement of t = k ms reports the setpoint of the step [k − 1, k] ms, i.e. the
    # command received at k − 1 − 2 ms; before the first one acts, zero torque
    for k in range(59):
        want = clamped[k - 3] if k >= 3 else np.zeros(6)
        np.testing.assert_array_equal(eff[k], want)
    # the plant applied more than the setpoint: the actuator noise the learner never sees
    assert np.std(sim.state.tau_applied - sim.state.tau_command) > 0.05


def test_measured_effort_is_the_applied_torque_plus_measurement_noise() -> None:
    sim = PumaSimulator(MODEL, None, torque_noise=0.4, effort_source='measured',
                        effort_noise=0.2, seed=3)
    sim.reset(Q0)
    states = [sim.step(np.full(6, 1.0)) for _ in range(2000)]
    d = np.array([s.effort_measured - s.tau_applied for s in states])
    np.testing.assert_allclose(d.std(axis=0), 0.2, rtol=0.1)
    a = np.array([s.tau_applied - s.tau_command for s in states])
    np.testing.assert_allclose(a.std(axis=0), 0.4, rtol=0.1)
    assert abs(np.corrcoef(d[:, 0], a[:, 0])[0, 1]) < 0.1


def test_torque_ripple_follows_the_motor_angle() -> None:
    sim = PumaSimulator(MODEL, None, gear_ratios=PARAMS.gear_ratios, torque_ripple=0.5,
                        ripple_cycles=12.0, seed=4)
    sim.reset(Q0, np.full(6, 0.2))
    q_start, ripple = [], []
    for _ in range(200):
        st = sim.step(np.zeros(6))
        q_start.append(st.q_start)
        ripple.append(st.tau_applied - st.tau_command)
    q_start, ripple = np.array(q_start), np.array(ripple)
    arg = 12.0 * PARAMS.gear_ratios * q_start
    for j in range(6):  # ripple = A·sin(arg + φ): fit φ by least squares, residual ~ 0
        basis = np.column_stack([np.sin(arg[:, j]), np.cos(arg[:, j])])
        coef, res, *_ = np.linalg.lstsq(basis, ripple[:, j], rcond=None)
        assert math.hypot(*coef) == pytest.approx(0.5, rel=1e-9)
        np.testing.assert_allclose(basis @ coef, ripple[:, j], atol=1e-9)


def test_drops_and_jitter() -> None:
    sim = PumaSimulator(MODEL, None)
    sim.reset(QN)
    plant = _plant(sim, drop_probability=0.2, stamp_jitter=2e-4, seed=5)
    n = 5000
    msgs = _run_commands(plant, np.zeros((n, 6)))
    # binomial: mean 0.8 n, sd sqrt(n·0.2·0.8) ≈ 28
    assert abs(len(msgs) - 0.8 * n) < 4 * math.sqrt(n * 0.16)
    assert plant.dropped == n - len(msgs)
    stamps = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in msgs])
    assert np.all(np.diff(stamps) > 0)
    err = (stamps - np.round(stamps / MS) * MS) * 1e-9
    assert np.all(np.abs(err) <= 0.45e-3 + 1e-12)
    assert np.std(err) == pytest.approx(2e-4, rel=0.1)


# ------------------------------------------------------------------ stick-slip friction
def _one_joint_sim(**kw: object) -> tuple[PumaSimulator, StickSlipFriction]:
    f = StickSlipFriction([0.5], [2.0], [-2.0], stiction_ratio=1.4, stribeck_velocity=0.02)
    return PumaSimulator(_one_joint(), f, **kw), f


def test_joint_sticks_below_breakaway_and_slips_above() -> None:
    sim, f = _one_joint_sim()
    ts = 2.0 * 1.4
    for tau, moves in ((0.97 * ts, False), (-0.97 * ts, False), (1.03 * ts, True),
                       (-1.03 * ts, True)):
        sim.reset(np.zeros(1))
        for _ in range(500):
            st = sim.step(np.array([tau]))
        if moves:
            assert np.sign(st.qd[0]) == np.sign(tau) and abs(st.q[0]) > 1e-3
        else:
            assert st.q[0] == 0.0 and st.qd[0] == 0.0 and sim.stuck[0]
    # hysteresis: once slipping, a torque between Tc and Ts keeps it sliding
    sim.reset(np.zeros(1))
    for _ in range(200):
        sim.step(np.array([1.05 * ts]))
    for _ in range(500):
        st = sim.step(np.array([0.9 * ts]))
    assert st.qd[0] > 0.05 and not sim.stuck[0]
    # and below Tc it comes to rest and sticks again
    for _ in range(3000):
        st = sim.step(np.array([0.8 * 2.0]))
    assert st.qd[0] == 0.0 and sim.stuck[0]


def test_stribeck_drop_in_steady_state_friction_versus_velocity() -> None:
    sim, f = _one_joint_sim()
    tc, ts, b, vs = 2.0, 2.8, 0.5, 0.02
    measured = {}
    for v_ref in (0.004, 0.01, 0.02, 0.04, 0.1, 0.3):
        sim.reset(np.zeros(1))
        integ, taus = 0.0, []
        for k in range(4000):  # PI velocity loop; friction = mean torque at steady state
            e = v_ref - sim.state.qd[0]
            integ += e * 1e-3
            tau = 300.0 * e + 3000.0 * integ
            sim.step(np.array([tau]))
            if k >= 3000:
                taus.append(tau)
        measured[v_ref] = float(np.mean(taus))
        expect = tc + (ts - tc) * math.exp(-(v_ref / vs) ** 2) + b * v_ref
        assert measured[v_ref] == pytest.approx(expect, rel=0.02), v_ref
    assert measured[0.004] > measured[0.02] > measured[0.04]     # the drop
    assert measured[0.3] > measured[0.1]                         # then viscous growth


def test_puma_rests_against_friction_without_creating_energy() -> None:
    params = PARAMS
    model = build_model(params)
    sim = PumaSimulator(model, StickSlipFriction.from_parameters(params), seed=0)
    rbd = RigidBodyDynamics(model)
    sim.reset(np.array([0.0, 0.8, -3.0, 0.1, 0.7, 0.0]),
              np.array([0.3, -0.2, 0.3, 0.5, -0.5, 0.4]))
    kinetic = []
    for _ in range(3000):
        st = sim.step(rbd.gravity(sim.state.q))                # gravity compensated
        M = rbd.mass_matrix(st.q)
        kinetic.append(0.5 * st.qd @ M @ st.qd)
    kinetic = np.array(kinetic)
    # friction only removes energy (up to the ZOH of the gravity torque over one step)
    assert np.all(np.diff(kinetic) <= 1e-6 * kinetic.max())
    assert kinetic[-1] == 0.0 and np.all(sim.stuck)            # the arm comes to rest
    q_rest = sim.state.q.copy()
    for _ in range(500):
        st = sim.step(rbd.gravity(q_rest))
    np.testing.assert_array_equal(st.q, q_rest)                 # and stays there


def test_realistic_default_closed_loop_runs_2_s_without_diverging() -> None:
    config = world_config('realistic')
    loop = build_closed_loop(config)
    errs = []
    for _ in range(2000):
        loop.runner.step()
        if loop.controller.last_desired is not None:
            errs.append(loop.controller.last_desired - loop.plant.simulator.state.q)
    errs = np.array(errs)
    assert np.all(np.isfinite(errs)) and np.degrees(np.abs(errs)).max() < 10.0
    sim = loop.plant.simulator
    assert isinstance(sim.friction, StickSlipFriction) and sim.encoder_counts == 1000


# ------------------------------------------------------------------ model error and payload
def test_full_model_error_reaches_motor_inertia_and_centres_of_mass() -> None:
    paper = perturbed_parameters(PARAMS, seed=0, rel_error=0.1, scope='paper')
    full = perturbed_parameters(PARAMS, seed=0, rel_error=0.1, scope='full')
    scales = com_length_scales(PARAMS)
    for true, p, f, r in zip(PARAMS.links, paper.links, full.links, scales, strict=True):
        assert (p.mass, p.viscous, p.coulomb_pos) == (f.mass, f.viscous, f.coulomb_pos)
        np.testing.assert_array_equal(p.com, true.com)
        assert p.motor_inertia == true.motor_inertia
        assert f.motor_inertia != true.motor_inertia
        assert abs(f.motor_inertia / true.motor_inertia - 1) <= 0.1
        if r > 0:  # every component moves, zero ones too, by at most 10 % of the scale
            d = np.abs(f.com - true.com)
            assert np.all(d > 0) and np.all(d <= 0.1 * r + 1e-15)
    # the controller's and the prior's models see it: the armature and gravity differ
    assert not np.allclose(full.armature, PARAMS.armature, rtol=1e-3)
    g_true = RigidBodyDynamics(build_model(PARAMS)).gravity(QN)
    g_paper = RigidBodyDynamics(build_model(paper)).gravity(QN)
    g_full = RigidBodyDynamics(build_model(full)).gravity(QN)
    assert np.abs(g_full - g_paper)[1:].max() > 0.05 and np.abs(g_full - g_true).max() > 0.05


def test_payload_is_a_point_mass_at_the_flange_offset() -> None:
    com = np.array([0.01, -0.02, 0.05])
    loaded = with_payload(PARAMS, 0.8, com)
    # independent truth: RNEA of the loaded model = RNEA of the bare model + the point mass's
    # wrench, obtained by adding it as a separate body on the last joint
    ref = build_model(PARAMS)
    ref.appendBodyToJoint(6, pin.Inertia(0.8, com, np.zeros((3, 3))), pin.SE3.Identity())
    model = build_model(loaded)
    rng = np.random.default_rng(6)
    for _ in range(5):
        q, qd, qdd = rng.uniform(-1, 1, (3, 6))
        np.testing.assert_allclose(pin.rnea(model, model.createData(), q, qd, qdd),
                                   pin.rnea(ref, ref.createData(), q, qd, qdd), atol=1e-10)
    assert with_payload(PARAMS, 0.0, com) is PARAMS


# ------------------------------------------------------------------ the ideal world
def test_ideal_world_plant_is_the_old_plant() -> None:
    """The ideal world's plant gives the old plant's states for a fixed torque sequence."""
    ideal = world_config('ideal')['puma_sim']
    new = build_simulator(ideal)
    # (the same forward dynamics, puma_sim.dynamics: the ideal world does not choose them)
    old = PumaSimulator(build_model(default_puma560()),
                        FrictionModel.from_parameters(default_puma560(), velocity_scale=0.05),
                        dt=1e-3, substeps=2, seed=0, dynamics=ideal['dynamics'])
    rng = np.random.default_rng(7)
    new.reset(Q0)
    old.reset(Q0)
    for tau in rng.normal(0, 20.0, (500, 6)):
        a, b = new.step(tau), old.step(tau)
        for field in ('q', 'qd', 'q_measured', 'qd_measured', 'qdd_true', 'tau_applied'):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
        np.testing.assert_array_equal(a.effort_measured, b.tau_applied)
    # and that old plant is a semi-implicit Euler of ABA with tanh friction (second
    # implementation): q̈ = ABA(q, q̇, τ − τ_f(q̇)), q̇ += h q̈, q += h q̇, h = 0.5 ms
    f = FrictionModel.from_parameters(default_puma560(), velocity_scale=0.05)
    sim = build_simulator(ideal)
    q, qd = Q0.copy(), np.zeros(6)
    sim.reset(Q0)
    data = MODEL.createData()
    for tau in rng.normal(0, 20.0, (50, 6)):
        st = sim.step(tau)
        tau = np.clip(tau, -PARAMS.effort_limits, PARAMS.effort_limits)
        for _ in range(2):
            c = 0.5 * (f.coulomb_pos - f.coulomb_neg) * np.tanh(qd / 0.05) \
                + 0.5 * (f.coulomb_pos + f.coulomb_neg) * np.abs(np.tanh(qd / 0.05))
            qd = qd + 5e-4 * pin.aba(MODEL, data, q, qd, tau - f.viscous * qd - c)
            q = q + 5e-4 * qd
    np.testing.assert_allclose(st.q, q, atol=1e-10)


def test_ideal_world_plant_component_publishes_the_true_state_at_once() -> None:
    ideal = dict(world_config('ideal')['puma_sim'])
    plant = PlantComponent(build_simulator(ideal), NAMES)
    plant.simulator.reset(Q0)
    msgs = _run_commands(plant, np.full((5, 6), 3.0))
    assert len(msgs) == 5
    st = plant.simulator.state
    np.testing.assert_array_equal(msgs[-1].position, st.q)
    np.testing.assert_array_equal(msgs[-1].velocity, st.qd)
    np.testing.assert_array_equal(msgs[-1].effort, st.tau_applied)


def test_default_section_is_the_realistic_world() -> None:
    sim = build_simulator(PUMA_SIM_SCHEMA.defaults())
    assert isinstance(sim.friction, StickSlipFriction)
    np.testing.assert_allclose(sim.encoder_resolution,
                               2 * math.pi / (1000 * np.abs(PARAMS.gear_ratios)))
    assert sim.velocity_source == 'drive' and sim.effort_source == 'commanded'
    assert np.all(sim.torque_noise > 0) and np.all(sim.torque_ripple > 0)
    # plant friction differs from the prior's (RTB) levels by tens of per cent
    ratio = sim.friction.coulomb_pos / PARAMS.link_coulomb_pos
    assert np.all(np.abs(ratio - 1) >= 0.15)


def test_ros_node_plant_is_the_runner_plant() -> None:
    """The puma_sim node's builder gives the runner's realistic plant, message for message."""
    from sim_node import node_setup
    from sim_node.cli import load_run_config

    config = load_run_config(None, [])
    runner_plant = build_closed_loop(config).plant
    node_plant = node_setup.build_plant_component(config['puma_sim'], config['controller'])
    commands = np.random.default_rng(8).normal(0.0, 5.0, (300, 6))
    a = _run_commands(runner_plant, commands)
    b = _run_commands(node_plant, commands)
    assert len(a) == len(b) == 299                       # the realistic 1 ms latency
    assert [rm.serialize(m) for m in a] == [rm.serialize(m) for m in b]
    assert isinstance(node_plant.simulator.friction, StickSlipFriction)


def test_stick_slip_law_matches_its_formula_and_differs_from_the_prior_shape() -> None:
    f = StickSlipFriction.from_parameters(PARAMS, stiction_ratio=1.3, stribeck_velocity=0.02)
    v = np.linspace(-0.5, 0.5, 101)[:, None] * np.ones(6)
    tc = np.where(v > 0, PARAMS.link_coulomb_pos, PARAMS.link_coulomb_neg)
    want = np.where(v == 0, 0.0, tc * (1 + 0.3 * np.exp(-(v / 0.02) ** 2))) \
        + PARAMS.link_viscous * v
    np.testing.assert_allclose(f(v), want, rtol=1e-12, atol=1e-12)
    prior = FrictionModel.from_parameters(PARAMS)            # tanh(q̇/0.05): a smooth law
    small = np.full(6, 0.01)
    assert np.all(f(small) > 1.25 * prior(small))           # stiction, not a smooth ramp
    with pytest.raises(ValueError, match='stiction_ratio'):
        StickSlipFriction(np.ones(6), np.ones(6), -np.ones(6), stiction_ratio=0.9)


@pytest.mark.skipif(not plant_kernels.AVAILABLE, reason='numba not importable')
def test_compiled_stick_slip_substeps_are_bit_for_bit_the_python_reference() -> None:
    # Coasting to rest (joints stick one by one), then a torque that breaks some joints away
    # and leaves others stuck, reversing: every branch of the event rule is taken.
    sims = []
    for compiled in (True, False):
        sim = PumaSimulator(MODEL, StickSlipFriction.from_parameters(PARAMS), seed=0,
                            torque_noise=0.2, substeps=3)
        sim._compiled = compiled
        sim.reset(np.array([0.0, 0.8, -3.0, 0.1, 0.7, 0.0]),
                  np.array([0.3, -0.2, 0.3, 0.5, -0.5, 0.4]))
        sims.append(sim)
    rbd = RigidBodyDynamics(MODEL)
    breakaway = StickSlipFriction.from_parameters(PARAMS).static_pos
    stuck_seen, slip_seen = set(), set()
    for k in range(3000):
        tau = rbd.gravity(sims[0].state.q)
        if k >= 1500:
            tau = tau + 1.5 * breakaway * np.sin(np.arange(6) + k * 0.004)
        a, b = (s.step(tau) for s in sims)
        for name in ('q', 'qd', 'qdd_true', 'tau_applied'):
            assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), (k, name)
        assert np.array_equal(sims[0].stuck, sims[1].stuck)
        stuck_seen.update(np.flatnonzero(sims[0].stuck).tolist())
        slip_seen.update(np.flatnonzero(~sims[0].stuck).tolist())
    assert stuck_seen == slip_seen == set(range(6))            # all joints stuck and slipped
