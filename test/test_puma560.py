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


"""Tests of the Puma 560 parameter table, model builder, friction, perturbation and URDF."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from sim_node.friction import FrictionModel
from sim_node.puma560 import (
    build_model,
    default_puma560,
    LinkParameters,
    perturbed_parameters,
    QN,
    QR,
    QZ,
    RigidBodyDynamics,
    RobotParameters,
    TOOL_FRAME,
    wrap_to_limits,
)
from sim_node.urdf import DEFAULT_URDF_PATH, load_model, main, to_urdf


@pytest.fixture(scope='module')
def params() -> RobotParameters:
    return default_puma560()


@pytest.fixture(scope='module')
def exact(params: RobotParameters) -> RigidBodyDynamics:
    """Return the full RTB model with the unsmoothed, exact friction law, as RTB tests it."""
    return RigidBodyDynamics(build_model(params), FrictionModel.from_parameters(params, 0.0))


# --- published Robotics Toolbox check values at qn -------------------------------------------

def test_gravity_at_qn_matches_rtb(exact: RigidBodyDynamics) -> None:
    expected = [0.0, 31.6399, 6.0351, 0.0, 0.0283, 0.0]
    np.testing.assert_allclose(exact.gravity(QN), expected, atol=1e-3, rtol=0)


def test_inertia_matrix_at_qn_matches_rtb(exact: RigidBodyDynamics) -> None:
    M = exact.mass_matrix(QN)
    rows = [[3.6594, -0.4044, 0.1006, -0.0025, 0, 0],
            [-0.4044, 4.4137, 0.3509, 0, 0.0024, 0],
            [0.1006, 0.3509, 0.9378, 0, 0.0015, 0]]
    np.testing.assert_allclose(M[:3], rows, atol=1e-3, rtol=0)
    np.testing.assert_allclose(np.diag(M)[3:], [0.1925, 0.1713, 0.1941], atol=1e-3, rtol=0)
    np.testing.assert_allclose(M, M.T, atol=0)


def test_inverse_dynamics_at_qn_matches_rtb(exact: RigidBodyDynamics) -> None:
    tau = exact.inverse_dynamics(QN, np.ones(6), np.ones(6))
    expected = [32.4952, 60.867, 17.7436, 1.4545, 1.2991, 0.7138]
    np.testing.assert_allclose(tau, expected, atol=1e-3, rtol=0)


def test_forward_dynamics_at_qn_matches_rtb(exact: RigidBodyDynamics) -> None:
    qdd = exact.forward_dynamics(QN, [0.1, 0.2, 0.8, 0.2, 0.5, 1.0], [1, 3.2, 1.8, 0.1, 0.7, 4.6])
    expected = [-7.4102, -9.8432, -10.9694, -4.4314, -0.9881, 21.0228]
    np.testing.assert_allclose(qdd, expected, atol=1e-3, rtol=0)


def test_aba_inverts_rnea_on_random_states(exact: RigidBodyDynamics) -> None:
    rng = np.random.default_rng(1)
    for _ in range(50):
        q, qd, qdd = rng.uniform(-3, 3, size=(3, 6))
        tau = exact.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(exact.forward_dynamics(q, qd, tau), qdd, atol=1e-9, rtol=0)


def test_batched_inverse_dynamics_equals_loop(exact: RigidBodyDynamics) -> None:
    rng = np.random.default_rng(2)
    q, qd, qdd = rng.normal(size=(3, 7, 6))
    batch = exact.inverse_dynamics(q, qd, qdd)
    loop = np.array([exact.inverse_dynamics(q[k], qd[k], qdd[k]) for k in range(7)])
    np.testing.assert_allclose(batch, loop, atol=1e-12)


def test_armature_is_gear_squared_motor_inertia(params: RobotParameters) -> None:
    model = build_model(params)
    no_arm = build_model(params)
    no_arm.armature = np.zeros(6)
    M = pin.crba(model, model.createData(), QR)
    M0 = pin.crba(no_arm, no_arm.createData(), QR)
    expected = [(lk.gear_ratio ** 2) * lk.motor_inertia for lk in params.links]
    np.testing.assert_allclose(np.diag(M - M0), expected, rtol=1e-12)
    assert expected[0] == pytest.approx(62.6111 ** 2 * 200e-6)


def test_forward_kinematics_matches_dh_product(params: RobotParameters) -> None:
    """Independent truth: the standard-DH matrix product Rz(q)·Tz(d)·Tx(a)·Rx(α)."""
    model = build_model(params)
    data = model.createData()
    fid = model.getFrameId(TOOL_FRAME)
    rng = np.random.default_rng(3)
    for q in [QZ, QR, QN, *rng.uniform(-2, 2, size=(5, 6))]:
        T = np.eye(4)
        for qi, lk in zip(q, params.links, strict=True):
            c, s, ca, sa = math.cos(qi), math.sin(qi), math.cos(lk.alpha), math.sin(lk.alpha)
            T = T @ np.array([[c, -s * ca, s * sa, lk.a * c], [s, c * ca, -c * sa, lk.a * s],
                              [0, sa, ca, lk.d], [0, 0, 0, 1]])
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(data.oMf[fid].homogeneous, T, atol=1e-12)
    # RTB: at qz the tool is at (a2 + a3, -d3, d4) = (0.4521, -0.15005, 0.4318)
    pin.framesForwardKinematics(model, data, QZ)
    np.testing.assert_allclose(data.oMf[fid].translation, [0.4521, -0.15005, 0.4318],
                               atol=1e-12)


def test_model_metadata(params: RobotParameters) -> None:
    model = build_model(params)
    assert [model.names[i] for i in range(1, 7)] == [f'joint_{i}' for i in range(1, 7)]
    np.testing.assert_allclose(model.gravity.linear, [0, 0, -9.81])
    np.testing.assert_allclose(np.degrees(model.lowerPositionLimit),
                               [-160, -45, -225, -110, -100, -266])
    np.testing.assert_allclose(np.degrees(model.upperPositionLimit),
                               [160, 225, 45, 170, 100, 266])
    assert np.all(params.effort_limits > 0) and params.effort_limits[1] == 186.4


def test_wrap_to_limits_moves_qn_joint3_inside(params: RobotParameters) -> None:
    q = wrap_to_limits(QN, params.lower_limits, params.upper_limits)
    assert q[2] == pytest.approx(-math.pi)
    np.testing.assert_array_equal(np.delete(q, 2), np.delete(QN, 2))
    assert np.all(q >= params.lower_limits) and np.all(q <= params.upper_limits)


# --- friction ----------------------------------------------------------------------------------

def test_friction_exact_law_and_link_side_scaling(params: RobotParameters) -> None:
    f = FrictionModel.from_parameters(params, 0.0)
    G = params.gear_ratios
    B = np.array([lk.viscous for lk in params.links])
    tcp = np.array([lk.coulomb_pos for lk in params.links])
    tcn = np.array([lk.coulomb_neg for lk in params.links])
    qd = np.array([0.3, -0.2, 1.0, -1.0, 2.0, -0.01])
    expected = G**2 * B * qd + np.abs(G) * np.where(qd > 0, tcp, tcn)
    np.testing.assert_allclose(f(qd), expected, rtol=1e-13)
    np.testing.assert_array_equal(f(np.zeros(6)), np.zeros(6))


def test_friction_smoothing_limits_and_batch(params: RobotParameters) -> None:
    exact = FrictionModel.from_parameters(params, 0.0)
    smooth = FrictionModel.from_parameters(params, 0.05)
    fast = np.array([5.0, -5.0, 3.0, -3.0, 4.0, -4.0])
    np.testing.assert_allclose(smooth(fast), exact(fast), rtol=1e-6)  # tanh(60) = 1
    slow = np.full(6, 1e-6)
    assert np.all(np.abs(smooth(slow)) < 1e-3 * np.abs(exact(slow)))  # continuous at 0
    batch = np.random.default_rng(4).normal(size=(9, 6))
    np.testing.assert_allclose(smooth(batch), np.array([smooth(r) for r in batch]))
    out = np.empty(6)
    np.testing.assert_allclose(smooth.torque_into(batch[0], out), smooth(batch[0]), atol=1e-15)
    with pytest.raises(ValueError, match='qd'):
        smooth(np.ones(5))
    with pytest.raises(ValueError, match='qd'):
        smooth(np.array([np.nan, 0, 0, 0, 0, 0]))


def test_friction_bad_coefficients() -> None:
    with pytest.raises(ValueError, match='viscous'):
        FrictionModel([-1.0], [0.0], [0.0])
    with pytest.raises(ValueError, match='coulomb_neg'):
        FrictionModel([1.0], [0.1], [0.1])
    with pytest.raises(ValueError, match='coulomb_pos'):
        FrictionModel([1.0, 1.0], [0.1], [-0.1, -0.1])
    with pytest.raises(ValueError, match='velocity_scale'):
        FrictionModel([1.0], [0.1], [-0.1], velocity_scale=-1.0)


def test_damping_rate_bound_uses_armature(params: RobotParameters) -> None:
    f = FrictionModel.from_parameters(params, 0.05)
    cmax = np.maximum(params.link_coulomb_pos, -params.link_coulomb_neg)
    expected = np.max((params.link_viscous + cmax / 0.05) / params.armature)
    assert f.max_damping_rate(params.armature) == pytest.approx(expected)
    # the bound really bounds lambda_max(M^-1 D) at a pose
    M = RigidBodyDynamics(build_model(params)).mass_matrix(QN)
    D = np.diag(params.link_viscous + cmax / 0.05)
    lam = np.max(np.real(np.linalg.eigvals(np.linalg.solve(M, D))))
    assert lam <= expected


# --- validation --------------------------------------------------------------------------------

def _row(**kw: float) -> dict:
    base = {'d': 0.0, 'a': 0.1, 'alpha': 0.0, 'mass': 1.0, 'com': [0, 0, 0],
            'inertia': [0.1, 0.1, 0.1]}
    base.update(kw)
    return base


def test_bad_link_parameters_name_the_field() -> None:
    with pytest.raises(ValueError, match='mass'):
        LinkParameters(**_row(mass=-1.0))
    with pytest.raises(ValueError, match='positive semi-definite'):
        LinkParameters(**_row(inertia=[0.1, -0.2, 0.1]))
    with pytest.raises(ValueError, match='symmetric'):
        LinkParameters(**_row(inertia=[[0.1, 0.05, 0], [0, 0.1, 0], [0, 0, 0.1]]))
    with pytest.raises(ValueError, match='com'):
        LinkParameters(**_row(com=[0, 0]))
    with pytest.raises(ValueError, match='gear_ratio'):
        LinkParameters(**_row(), gear_ratio=0.0)
    with pytest.raises(ValueError, match='d must be finite'):
        LinkParameters(**_row(d=float('nan')))


def test_bad_table_names_table_and_row(params: RobotParameters) -> None:
    table = params.to_table()
    lims = (params.lower_limits, params.upper_limits, params.effort_limits,
            params.velocity_limits)
    with pytest.raises(ValueError, match='table must have shape'):
        RobotParameters.from_table(table[:, :-1], *lims)
    with pytest.raises(ValueError, match='table must have 6 rows'):
        RobotParameters.from_table(table[:5], *(x[:5] for x in lims), expected_joints=6)
    bad = table.copy()
    bad[2, 3] = -4.8
    with pytest.raises(ValueError, match=r'row 2 \(joint_3\).*mass'):
        RobotParameters.from_table(bad, *lims)
    with pytest.raises(ValueError, match='lower_limits'):
        RobotParameters.from_table(table, lims[1], lims[0], lims[2], lims[3])
    with pytest.raises(ValueError, match='effort_limits'):
        RobotParameters.from_table(table, lims[0], lims[1], lims[2][:5], lims[3])
    round_trip = RobotParameters.from_table(table, *lims)
    np.testing.assert_array_equal(round_trip.to_table(), table)


# --- perturbed a-priori model -------------------------------------------------------------------

def test_perturbed_parameters_bounds_and_determinism(params: RobotParameters) -> None:
    a = perturbed_parameters(params, seed=7)
    b = perturbed_parameters(params, seed=7)
    c = perturbed_parameters(params, seed=8)
    np.testing.assert_array_equal(a.to_table(), b.to_table())
    assert not np.array_equal(a.to_table(), c.to_table())
    ratios = []
    for lk, lp in zip(params.links, a.links, strict=True):
        if lk.mass > 0:
            ratios.append(lp.mass / lk.mass)
        ratios.append(lp.viscous / lk.viscous)
        ratios.append(lp.coulomb_pos / lk.coulomb_pos)
        ratios.append(lp.coulomb_neg / lk.coulomb_neg)
        nz = lk.inertia != 0
        r = lp.inertia[nz] / lk.inertia[nz]
        np.testing.assert_allclose(r, r[0])  # the tensor is scaled as a whole (stays PSD)
        ratios.append(r[0])
        np.testing.assert_array_equal(lp.com, lk.com)
        assert (lp.d, lp.a, lp.alpha, lp.gear_ratio) == (lk.d, lk.a, lk.alpha, lk.gear_ratio)
    ratios = np.array(ratios)
    assert np.all(np.abs(ratios - 1) <= 0.1) and np.std(ratios) > 0.02
    many = [perturbed_parameters(params, seed=s).links[1].mass / 17.4 for s in range(200)]
    assert min(many) < 0.92 and max(many) > 1.08  # fills U(0.9, 1.1)
    g_pert = RigidBodyDynamics(build_model(a)).gravity(QN)
    g_true = RigidBodyDynamics(build_model(params)).gravity(QN)
    assert 0.0 < np.abs(g_pert[1] - g_true[1]) < 0.11 * abs(g_true[1])
    with pytest.raises(ValueError, match='rel_error'):
        perturbed_parameters(params, seed=0, rel_error=-0.1)


# --- URDF ---------------------------------------------------------------------------------------

def test_urdf_model_equals_code_model(params: RobotParameters) -> None:
    model = build_model(params)
    urdf_model = load_model(to_urdf(params), params)
    assert urdf_model.nv == 6
    for i in range(1, 7):
        assert urdf_model.names[i] == f'joint_{i}'
        assert model.jointPlacements[i].isApprox(urdf_model.jointPlacements[i], 1e-12)
        assert model.inertias[i].isApprox(urdf_model.inertias[i], 1e-12)
    np.testing.assert_allclose(urdf_model.lowerPositionLimit, model.lowerPositionLimit)
    np.testing.assert_allclose(urdf_model.upperPositionLimit, model.upperPositionLimit)
    a, b = RigidBodyDynamics(model), RigidBodyDynamics(urdf_model)
    rng = np.random.default_rng(5)
    q, qd, qdd = rng.uniform(-3, 3, size=(3, 20, 6))
    np.testing.assert_allclose(a.rnea(q, qd, qdd), b.rnea(q, qd, qdd), atol=1e-10)
    np.testing.assert_allclose(a.mass_matrix(q[0]), b.mass_matrix(q[0]), atol=1e-12)
    da, db = model.createData(), urdf_model.createData()
    pin.framesForwardKinematics(model, da, q[1])
    pin.framesForwardKinematics(urdf_model, db, q[1])
    assert da.oMf[model.getFrameId(TOOL_FRAME)].isApprox(
        db.oMf[urdf_model.getFrameId(TOOL_FRAME)], 1e-12)


def test_urdf_of_perturbed_model_differs(params: RobotParameters) -> None:
    pert = load_model(to_urdf(perturbed_parameters(params, seed=1)), params)
    rng = np.random.default_rng(6)
    q, qd, qdd = rng.uniform(-2, 2, size=(3, 6))
    diff = RigidBodyDynamics(pert).rnea(q, qd, qdd) - RigidBodyDynamics(build_model(params)).rnea(
        q, qd, qdd)
    assert np.max(np.abs(diff)) > 1e-2


def test_shipped_urdf_is_up_to_date_and_cli_writes_it(params, tmp_path) -> None:  # noqa: ANN001
    text = to_urdf(params)
    assert DEFAULT_URDF_PATH.read_text(encoding='utf-8') == text, \
        'config/puma560.urdf is stale: run python -m sim_node.urdf'
    out = tmp_path / 'x' / 'p.urdf'
    assert main(['--output', str(out)]) == 0
    assert out.read_text(encoding='utf-8') == text


@pytest.mark.parametrize('cls', ['FrictionModel', 'StickSlipFriction'])
def test_both_friction_laws_reject_bad_shared_input_with_the_same_messages(cls: str) -> None:
    # the two classes share one validation of b, Tc⁺, Tc⁻ and of qd: the messages name the
    # field, the expected form and the value, the same for both laws
    from sim_node.friction import StickSlipFriction
    law = {'FrictionModel': FrictionModel, 'StickSlipFriction': StickSlipFriction}[cls]
    cases = [
        (([-1.0], [0.0], [0.0]), 'viscous must be >= 0 (N·m or N·m·s/rad), got [-1.0]'),
        (([1.0], [0.1], [0.1]), 'coulomb_neg must be <= 0 N·m, got [0.1]'),
        (([1.0, 1.0], [0.1], [-0.1, -0.1]), 'coulomb_pos must have shape (2,), got (1,)'),
        (([1.0], [np.nan], [-0.1]), 'coulomb_pos must be finite, got [nan]'),
    ]
    for args, message in cases:
        with pytest.raises(ValueError) as err:
            law(*args)
        assert str(err.value) == message
    f = law([1.0, 2.0], [0.1, 0.2], [-0.1, -0.2])
    for bad, message in ((np.ones(3), 'qd must have shape (2,) or (N, 2), got (3,)'),
                         (np.ones((4, 3)), 'qd must have shape (2,) or (N, 2), got (4, 3)'),
                         (np.array([np.inf, 0.0]), 'qd must be finite'),
                         (np.array([[0.0, 1.0], [np.nan, 0.0]]), 'qd must be finite'),
                         (np.array([1e200, 1e200]), None)):  # (its square overflows; finite)
        if message is None:
            with np.errstate(over='ignore'):  # (the Stribeck term's square overflows)
                assert np.all(np.isfinite(f(bad)))
            continue
        with pytest.raises(ValueError) as err:
            f(bad)
        assert str(err.value) == message


def test_friction_speed_parameters_keep_their_messages() -> None:
    from sim_node.friction import StickSlipFriction
    args = ([1.0], [0.1], [-0.1])
    for value, message in ((-1.0, 'velocity_scale must be finite and >= 0 rad/s, got -1.0'),
                           ('x', "velocity_scale must be a number >= 0 rad/s, got 'x'"),
                           (math.inf, 'velocity_scale must be finite and >= 0 rad/s, got inf')):
        with pytest.raises(ValueError) as err:
            FrictionModel(*args, velocity_scale=value)
        assert str(err.value) == message
    assert FrictionModel(*args, velocity_scale=0.0).velocity_scale == 0.0  # >= 0: 0 allowed
    for value, message in ((0.0, 'stribeck_velocity must be finite and > 0 rad/s, got 0.0'),
                           (None, 'stribeck_velocity must be a number > 0 rad/s, got None'),
                           (math.nan, 'stribeck_velocity must be finite and > 0 rad/s, got nan')):
        with pytest.raises(ValueError) as err:
            StickSlipFriction(*args, stribeck_velocity=value)
        assert str(err.value) == message
