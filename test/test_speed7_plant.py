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
The plant's compiled dynamics (issue 12, seventh pass) against Pinocchio and the numpy path.

`plant_kernels.aba` / `mass_diagonal` against ``pin.aba`` / ``pin.crba`` on random states of the
Puma models (the plant and the a-priori model as the scenario builds them, both shipped URDFs,
zero armature) and of random revolute trees; `PumaSimulator` with ``dynamics='compiled'``
(the whole step in one kernel call, `_step_fused_aba`) against its numpy path with the same
dynamics, bit for bit, and the existing paths with ``dynamics='pinocchio'`` likewise;
physics (energy of the frictionless plant) against Pinocchio's; the new parameter's errors.

Tolerance of the dynamics: both implementations compute the same exact quantities by
different sequences of O(n) well-scaled floating-point operations (3×3 rotations, 6×6
inertias, n ≤ 8 divisions by D_i ≥ the armature or a link inertia), so each differs from the
exact result by a few hundred ulps at most for the conditioning of these models; 1e-12
relative (of the largest |q̈_j| or of each M_jj) is far above that and far below any modelling
error.
"""

from pathlib import Path

from inverse_dynamics_learner.params import ConfigError
import numpy as np
import pinocchio as pin
import pytest
from sim_node import plant_kernels
from sim_node.cli import load_run_config
from sim_node.friction import FrictionModel, StickSlipFriction
from sim_node.puma560 import build_model, default_puma560, perturbed_parameters, RigidBodyDynamics
from sim_node.scenario import build_simulator, controller_a_priori_model, PUMA_SIM_SCHEMA
from sim_node.simulator import PumaSimulator, SimulationDivergedError
from sim_node.urdf import load_model
from stubs import assert_same_state, PLANT_PATH_CONFIGS, plant_test_torques

CONFIG_DIR = Path(__file__).resolve().parents[1] / 'config'
PARAMS = default_puma560()
MODEL = build_model(PARAMS)
Q0 = np.array([0.0, 0.8, -3.0, 0.1, 0.7, 0.0])
QD0 = np.array([0.3, -0.2, 0.3, 0.5, -0.5, 0.4])
needs_numba = pytest.mark.skipif(not plant_kernels.AVAILABLE, reason='numba not importable')


def _zero_armature(model):
    m = model.copy()
    m.armature = np.zeros(m.nv)
    return m


def _random_tree(seed):
    """Return a revolute tree (RX, RY, RZ, unaligned axes, branches, random inertias)."""
    rng = np.random.default_rng(seed)
    model = pin.Model()
    kinds = [pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ]
    for i in range(1, 8):
        parent = 0 if i == 1 else int(rng.integers(0, i))  # (a tree, not only a chain)
        if rng.random() < 0.3:
            axis = rng.normal(size=3)
            joint = pin.JointModelRevoluteUnaligned(axis / np.linalg.norm(axis))
        else:
            joint = kinds[int(rng.integers(0, 3))]()
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=0.3, size=3))
        jid = model.addJoint(parent, joint, placement, f'j{i}')
        a = rng.normal(size=(3, 3))
        inertia = pin.Inertia(float(rng.uniform(0.5, 5.0)), rng.normal(scale=0.1, size=3),
                              a @ a.T * 0.05 + 0.01 * np.eye(3))
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
    model.armature = rng.uniform(0.0, 0.5, model.nv) * (rng.random(model.nv) < 0.7)
    model.gravity.linear = rng.normal(scale=5.0, size=3)
    return model


def _models():
    apriori = controller_a_priori_model({'model_seed': 0, 'model_error': 0.1,
                                         'model_error_scope': 'paper'})
    return {
        'plant': MODEL,
        'apriori': apriori,
        'apriori_full': build_model(perturbed_parameters(PARAMS, 3, 0.2, 'full')),
        'urdf': load_model((CONFIG_DIR / 'puma560.urdf').read_text()),
        'urdf_apriori': load_model((CONFIG_DIR / 'puma560_apriori.urdf').read_text()),
        'plant_zero_armature': _zero_armature(MODEL),
        'urdf_zero_armature': pin.buildModelFromUrdf(str(CONFIG_DIR / 'puma560.urdf')),
        'tree0': _random_tree(0),
        'tree1': _random_tree(1),
    }


MODELS = _models()


@pytest.mark.parametrize('name', sorted(MODELS))
def test_compiled_aba_and_mass_diagonal_equal_pinocchio(name):
    model = MODELS[name]
    data = model.createData()
    dyn = plant_kernels.chain_model(model)
    assert dyn is not None
    n = model.nv
    scr = np.zeros((n + 1, plant_kernels.B_COLS))
    rng = np.random.default_rng(len(name))
    if 'zero_armature' in name:
        assert not np.any(model.armature)
    worst_aba = worst_m = 0.0
    for k in range(400):
        scale = 10.0 ** rng.uniform(-3, 1)  # slow to fast states, large to small torques
        q = rng.uniform(-np.pi, np.pi, n) * (1.0 if k % 7 else 10.0)
        qd = rng.normal(scale=3.0 * scale, size=n) * (k % 5 != 0)  # also at rest
        tau = rng.normal(scale=50.0 / scale, size=n)
        ref = pin.aba(model, data, q, qd, tau)
        out = np.full(n, np.nan)
        plant_kernels.aba(dyn, q, qd, tau, out, scr)
        err = np.max(np.abs(out - ref)) / np.max(np.abs(ref))
        worst_aba = max(worst_aba, err)
        m_ref = pin.crba(model, data, q).diagonal()
        m = np.full(n, np.nan)
        plant_kernels.mass_diagonal(dyn, q, scr, m)
        worst_m = max(worst_m, float(np.max(np.abs(m - m_ref) / np.abs(m_ref))))
    assert worst_aba <= 1e-12, worst_aba
    assert worst_m <= 1e-12, worst_m


def test_compiled_aba_sees_armature_and_gravity():
    # independent of Pinocchio's ABA: M(q)·q̈ + C(q, q̇)q̇ + g(q) = τ through pin.rnea, with
    # and without the armature (which rnea includes as Iₐ·q̈) and gravity
    rng = np.random.default_rng(5)
    for model in (MODEL, _zero_armature(MODEL)):
        m = model.copy()
        data = m.createData()
        dyn = plant_kernels.chain_model(m)
        scr = np.zeros((m.nv + 1, plant_kernels.B_COLS))
        for _ in range(50):
            q, qd, tau = rng.normal(size=6), rng.normal(size=6), rng.normal(scale=20, size=6)
            qdd = np.empty(6)
            plant_kernels.aba(dyn, q, qd, tau, qdd, scr)
            back = pin.rnea(m, data, q, qd, qdd)
            assert np.allclose(back, tau, rtol=0, atol=1e-10 * np.max(np.abs(tau)))
    # the armature changes q̈ (so it is in the kernel), gravity too
    q, qd, tau = np.full(6, 0.3), np.zeros(6), np.zeros(6)
    a, b = np.empty(6), np.empty(6)
    plant_kernels.aba(plant_kernels.chain_model(MODEL), q, qd, tau, a, np.zeros((7, 80)))
    plant_kernels.aba(plant_kernels.chain_model(_zero_armature(MODEL)), q, qd, tau, b,
                      np.zeros((7, 80)))
    assert np.max(np.abs(a - b)) > 1e-3 and np.max(np.abs(a)) > 1e-2


def test_chain_model_refuses_unsupported_models():
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), 'slide')
    model.appendBodyToJoint(jid, pin.Inertia.Random(), pin.SE3.Identity())
    assert plant_kernels.chain_model(model) is None
    with pytest.raises(ValueError, match="dynamics='compiled' needs"):
        PumaSimulator(model, dynamics='compiled')
    for bad in ('Compiled', 'numba', '', None, 1):
        with pytest.raises(ValueError, match='dynamics must be one of'):
            PumaSimulator(MODEL, dynamics=bad)


def test_dynamics_parameter_is_in_the_schema_and_builds_the_simulator():
    spec = PUMA_SIM_SCHEMA['dynamics']
    assert spec.default == 'compiled' and spec.description
    for name in ('asterisk.yaml', 'ideal.yaml'):
        assert load_run_config(str(CONFIG_DIR / name), [])['puma_sim']['dynamics'] == 'compiled'
    assert load_run_config(None, [])['puma_sim']['dynamics'] == 'compiled'
    for value in ('pinocchio', 'compiled'):
        cfg = load_run_config(None, [f'puma_sim.dynamics={value}'])
        sim = build_simulator(cfg['puma_sim'])
        assert sim.dynamics == value and (sim._dyn is not None) == (value == 'compiled')
    with pytest.raises(ConfigError, match='dynamics'):
        load_run_config(None, ['puma_sim.dynamics=numba'])


DYNAMICS = ('pinocchio', 'compiled')


def _pair(dynamics, **kw):
    """(compiled paths, numpy path) simulators of one configuration and dynamics."""
    sims = []
    for compiled in (True, False):
        sim = PumaSimulator(MODEL, StickSlipFriction.from_parameters(PARAMS), seed=4,
                            gear_ratios=PARAMS.gear_ratios, effort_limits=PARAMS.effort_limits,
                            dynamics=dynamics, **kw)
        sim._compiled = compiled and plant_kernels.AVAILABLE
        sim.reset(Q0, QD0)
        sims.append(sim)
    return sims


def _same_sims(a, b, k):
    assert_same_state(a.state, b.state, k)
    assert np.array_equal(a.stuck, b.stuck), k
    assert a._hold.tobytes() == b._hold.tobytes(), k
    assert a._m_diag == b._m_diag and a._m_diag_step == b._m_diag_step, k  # the diag M cache


@needs_numba
@pytest.mark.parametrize('dynamics', DYNAMICS)
@pytest.mark.parametrize('config', PLANT_PATH_CONFIGS)
def test_fused_step_is_bit_for_bit_the_numpy_path_for_both_dynamics(config, dynamics):
    fused, ref = _pair(dynamics, **dict(config))
    assert fused._fusable and fused._compiled and not ref._compiled
    assert fused.dynamics == ref.dynamics == dynamics
    # the compiled dynamics: the one-call step; Pinocchio's: the sixth pass's fused step
    expect = '_step_fused_aba' if dynamics == 'compiled' else '_step_fused'
    assert fused._step_fused.__func__ is getattr(PumaSimulator, expect)
    rbd = RigidBodyDynamics(MODEL)
    calls, events = [], []
    real = fused._step_fused
    fused._step_fused = lambda cmd: calls.append(1) or real(cmd)
    for k in range(1500):
        tau = plant_test_torques(fused, rbd, PARAMS, k)
        before = fused._m_diag_step
        fused.step(tau)
        ref.step(tau)
        events.append(fused._m_diag_step != before)
        _same_sims(fused, ref, k)
        if k == 700:  # a reset between steps: the ripple argument must follow the new state
            assert_same_state(fused.reset(Q0 + 0.1, -QD0), ref.reset(Q0 + 0.1, -QD0), k)
    assert len(calls) == 1500
    assert 20 < sum(events) < 1500  # diag M evaluated in some steps (kernel), cached in others
    st = fused.state  # the block's rows: read-only, each the state's own, one fresh per step
    for name in ('q', 'qd', 'tau_command', 'tau_applied', 'qdd_true'):
        assert not getattr(st, name).flags.writeable
    before = fused.state
    fused.step(np.zeros(6))
    assert not np.shares_memory(before.q, fused.state.q)
    assert not np.shares_memory(before.qdd_true, fused.state.qdd_true)
    assert not np.shares_memory(fused.state.q, fused.state.qd)


@needs_numba
@pytest.mark.parametrize('dynamics', DYNAMICS)
def test_noisy_configurations_keep_the_unfused_compiled_step(dynamics):
    for kw in ({'position_noise': 1e-4}, {'effort_source': 'measured', 'effort_noise': 0.1},
               {'position_noise': 1e-4, 'encoder_counts': 1000.0, 'velocity_source': 'drive',
                'torque_noise': 0.2, 'torque_ripple': 0.3, 'ripple_cycles': 2.0}):
        fused, ref = _pair(dynamics, **kw)
        assert not fused._fusable
        rbd = RigidBodyDynamics(MODEL)
        for k in range(800):
            tau = plant_test_torques(fused, rbd, PARAMS, k)
            fused.step(tau)
            ref.step(tau)
            _same_sims(fused, ref, k)


def _count_exact_checks(sim):
    """Count the fused steps that fell back to the exact bounds check (they sense in Python)."""
    calls = []
    real_sense, real_diverge = sim._k_sense, sim._diverge

    def counting(*args):
        calls.append(1)
        return real_sense(*args)

    def diverge(*args):
        calls.append(1)
        return real_diverge(*args)
    sim._k_sense = counting
    sim._diverge = diverge
    return calls


@needs_numba
@pytest.mark.parametrize('dynamics', DYNAMICS)
def test_fused_step_near_and_beyond_the_bounds_is_the_numpy_path(dynamics):
    kw = {'max_velocity': 6.0, 'torque_ripple': 0.3, 'ripple_cycles': 2.0,
          'encoder_counts': 1000.0, 'velocity_source': 'drive'}
    fused, ref = _pair(dynamics, **kw)
    push = np.array([0, 0, 0, 0, 0, 40.0])
    exact = _count_exact_checks(fused)
    for k in range(400):
        try:
            fused.step_valid(push)
        except SimulationDivergedError as err:
            with pytest.raises(SimulationDivergedError) as ref_err:
                ref.step_valid(push)
            assert str(err) == str(ref_err.value)
            break
        ref.step_valid(push)
        _same_sims(fused, ref, k)
    else:
        pytest.fail('never diverged')
    assert exact == [1]
    for step in (fused.step, ref.step):
        with pytest.raises(SimulationDivergedError, match='reset'):
            step(push)
    # inside the bounds but outside the kernel's margin: the exact check accepts the state
    fused, ref = _pair(dynamics, **kw)
    exact = _count_exact_checks(fused)
    bound = fused._scalars[plant_kernels.S_BOUND_QD2]
    for k in range(60):
        fused._scalars[plant_kernels.S_BOUND_QD2] = 0.0 if k % 3 else bound
        fused.step(push * 0.1)
        ref.step(push * 0.1)
        _same_sims(fused, ref, k)
        assert fused._ripple_ready == (k % 3 == 0)
    assert len(exact) == 40


def test_bad_commands_are_refused_with_compiled_dynamics_and_leave_the_state():
    sim = PumaSimulator(MODEL, StickSlipFriction.from_parameters(PARAMS), dynamics='compiled')
    sim.reset(Q0, QD0)
    st = sim.step(np.zeros(6))
    for bad in (np.zeros(5), [np.nan] * 6, [0, 0, np.inf, 0, 0, 0]):
        with pytest.raises(ValueError, match='tau must'):
            sim.step(bad)
        assert sim.state is st
    assert sim.step(np.ones(6)).step == 2


@pytest.mark.parametrize('friction', ['none', 'smooth', 'stick_slip'])
def test_compiled_dynamics_follow_pinocchios_trajectory_and_energy(friction):
    # the same physics: with the two dynamics, trajectories agree to rounding-driven drift
    # over a short horizon, and a frictionless plant conserves energy alike
    fr = {'none': None, 'smooth': FrictionModel.from_parameters(PARAMS),
          'stick_slip': StickSlipFriction.from_parameters(PARAMS)}[friction]
    sims = [PumaSimulator(MODEL, fr, dynamics=d, substeps=4) for d in DYNAMICS]
    for sim in sims:
        sim.reset(Q0, QD0 * 3.0)
    energies = [[], []]
    for k in range(300):
        tau = np.zeros(6) if friction == 'none' else 20.0 * np.sin(np.arange(6) + 0.01 * k)
        states = [sim.step(tau) for sim in sims]
        for e, sim in zip(energies, sims, strict=True):
            e.append(sim.energy())
        a, b = states
        assert np.allclose(a.q, b.q, rtol=0, atol=1e-9), k
        assert np.allclose(a.qdd_true, b.qdd_true, rtol=1e-8, atol=1e-8), k
    e_p, e_c = np.array(energies)
    assert np.allclose(e_c, e_p, rtol=1e-9, atol=1e-9)
    if friction == 'none':  # semi-implicit Euler: bounded energy error, no drift
        assert np.ptp(e_c) < 1e-2 * abs(e_c[0]) + 1e-2


def test_numpy_path_uses_the_selected_dynamics():
    # without numba kernels (the numpy path) the compiled dynamics still serve every ABA and
    # diag M: its numbers differ from Pinocchio's in the last bits only
    paths = {}
    for d in DYNAMICS:
        sim = PumaSimulator(MODEL, StickSlipFriction.from_parameters(PARAMS), dynamics=d)
        sim._compiled = False
        sim.reset(Q0, QD0)
        rbd = RigidBodyDynamics(MODEL)
        for k in range(200):
            sim.step(plant_test_torques(sim, rbd, PARAMS, k + 600))
        paths[d] = sim.state
    a, b = paths['compiled'], paths['pinocchio']
    assert np.allclose(a.q, b.q, rtol=0, atol=1e-9)
    assert a.qdd_true.tobytes() != b.qdd_true.tobytes()  # (another rounding: it is used)


@needs_numba
def test_compiled_dynamics_are_compiled_at_construction_not_in_the_loop():
    # every configuration (stick-slip fused, noisy, smooth friction on the numpy path, no
    # friction): after the constructor no kernel gains a specialisation while stepping
    kernels = (plant_kernels.aba, plant_kernels.mass_diagonal, plant_kernels.fused_step)
    for friction, kw in ((StickSlipFriction.from_parameters(PARAMS), {}),
                         (StickSlipFriction.from_parameters(PARAMS), {'position_noise': 1e-4}),
                         (FrictionModel.from_parameters(PARAMS), {}), (None, {})):
        sim = PumaSimulator(MODEL, friction, dynamics='compiled', **kw)
        sim.reset(Q0, QD0)
        before = [len(k.overloads) for k in kernels]
        rbd = RigidBodyDynamics(MODEL)
        for k in range(300):
            sim.step(plant_test_torques(sim, rbd, PARAMS, k + 600))
        assert [len(k.overloads) for k in kernels] == before
