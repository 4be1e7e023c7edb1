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


"""Tests of the prior mean functions against independent rigid-body computations."""

from __future__ import annotations

import json

from inverse_dynamics_learner import sogp_kernels
from inverse_dynamics_learner.priors import (
    describe_prior,
    make_prior,
    prior_from_description,
    RigidBodyPrior,
    ZeroPrior,
)
import numpy as np
import pinocchio as pin
import pytest

PENDULUM_URDF = """<?xml version="1.0"?>
<robot name="pendulum">
  <link name="base"/>
  <link name="arm">
    <inertial>
      <origin xyz="0 0 -{lc}" rpy="0 0 0"/>
      <mass value="{m}"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/>
  </joint>
</robot>
"""


def _samples(model, N, seed=0):
    rng = np.random.default_rng(seed)
    n = model.nv
    return np.hstack(
        [rng.uniform(-2, 2, (N, n)), rng.normal(0, 1, (N, n)), rng.normal(0, 3, (N, n))]
    )


def test_full_prior_equals_mass_matrix_plus_nonlinear_effects():
    model = pin.buildSampleModelManipulator()
    data = model.createData()
    X = _samples(model, 20)
    n = model.nv
    tau = RigidBodyPrior(model, mode='full')(X)
    for i, x in enumerate(X):
        q, qd, qdd = x[:n], x[n:2 * n], x[2 * n:]
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle
        expect = M @ qdd + pin.nonLinearEffects(model, data, q, qd)
        np.testing.assert_allclose(tau[i], expect, rtol=1e-9, atol=1e-9)


def test_gravity_prior_and_friction():
    model = pin.buildSampleModelManipulator()
    data = model.createData()
    n = model.nv
    X = _samples(model, 10, seed=1)
    g = RigidBodyPrior(model, mode='gravity')(X)
    for i, x in enumerate(X):
        zero = np.zeros(n)
        np.testing.assert_allclose(g[i], pin.rnea(model, data, x[:n], zero, zero), atol=1e-10)
    assert np.max(np.abs(g)) > 0.1  # gravity acts on this model

    def friction(QD):
        return 0.5 * QD + 0.2 * np.sign(QD)

    full = RigidBodyPrior(model, 'full')(X)
    with_f = RigidBodyPrior(model, 'full', friction=friction)(X)
    np.testing.assert_allclose(with_f - full, friction(X[:, n:2 * n]), atol=1e-12)


def test_urdf_prior_matches_pendulum_closed_form(tmp_path):
    m, lc, iyy = 2.0, 0.5, 0.03
    path = tmp_path / 'pendulum.urdf'
    path.write_text(PENDULUM_URDF.format(m=m, lc=lc, iyy=iyy))
    prior = make_prior('full', n_joints=1, model=path)
    rng = np.random.default_rng(4)
    X = rng.uniform(-2, 2, (15, 3))
    q, qdd = X[:, 0], X[:, 2]
    expect = (iyy + m * lc**2) * qdd + m * 9.81 * lc * np.sin(q)
    np.testing.assert_allclose(prior(X)[:, 0], expect, rtol=1e-10, atol=1e-10)
    grav = make_prior('gravity', model=str(path))
    np.testing.assert_allclose(grav(X)[:, 0], m * 9.81 * lc * np.sin(q), atol=1e-10)


def test_descriptions_round_trip(tmp_path):
    path = tmp_path / 'pendulum.urdf'
    path.write_text(PENDULUM_URDF.format(m=1.0, lc=0.3, iyy=0.02))
    model = pin.buildSampleModelManipulator()
    X6 = _samples(model, 5, seed=2)
    X1 = np.random.default_rng(0).normal(size=(5, 3))
    for prior, X in (
        (RigidBodyPrior(path, 'full'), X1),
        (RigidBodyPrior(model, 'gravity'), X6),
        (RigidBodyPrior(model, 'full'), X6),
        (ZeroPrior(6), X6),
    ):
        desc = json.loads(json.dumps(describe_prior(prior)))  # JSON-safe
        again = prior_from_description(desc)
        np.testing.assert_array_equal(again(X), prior(X))
    path.unlink()  # a URDF-based prior is reloadable without the file (text embedded)
    again = prior_from_description(json.loads(json.dumps(describe_prior(RigidBodyPrior(
        model, 'full')))))
    assert again.n_joints == 6


def test_non_serialisable_priors_fail_clearly():
    model = pin.buildSampleModelManipulator()
    desc = describe_prior(RigidBodyPrior(model, 'full', friction=lambda qd: 0 * qd))
    assert desc['serialisable'] is False
    with pytest.raises(ValueError, match='pass it again'):
        prior_from_description(desc)
    desc = describe_prior(lambda X: np.zeros((len(X), 2)))
    assert desc['name'] == 'custom'
    with pytest.raises(ValueError, match='pass it again'):
        prior_from_description(desc)


def test_bad_arguments(tmp_path):
    model = pin.buildSampleModelManipulator()
    with pytest.raises(ValueError, match='prior name must be one of'):
        make_prior('rnea-ish', model=model)
    with pytest.raises(ValueError, match='mode'):
        RigidBodyPrior(model, mode='inertia')
    with pytest.raises(ValueError, match='URDF'):
        RigidBodyPrior(tmp_path / 'missing.urdf')
    bad = tmp_path / 'bad.urdf'
    bad.write_text('<robot')
    with pytest.raises(ValueError, match='model'):
        RigidBodyPrior(bad)
    with pytest.raises(ValueError, match='model'):
        RigidBodyPrior(3.0)
    with pytest.raises(ValueError, match='n_joints'):
        make_prior('zero')
    with pytest.raises(ValueError, match='n_joints'):
        make_prior('full', n_joints=3, model=model)
    prior = RigidBodyPrior(model)
    with pytest.raises(ValueError, match=r'X must have shape \(N, 18\)'):
        prior(np.zeros((2, 17)))
    with pytest.raises(ValueError, match='finite'):
        prior(np.full((1, 18), np.nan))
    assert ZeroPrior(2)(np.ones((4, 6))).shape == (4, 2)


@pytest.mark.skipif(not sogp_kernels.AVAILABLE, reason='numba not importable')
@pytest.mark.parametrize('mode', ['full', 'gravity'])
def test_compiled_prior_equals_the_pinocchio_path(mode):
    model = pin.buildSampleModelManipulator()
    n = model.nv
    X = _samples(model, 15, seed=4)
    kw = {'friction': lambda qd: 0.3 * qd + np.tanh(qd)} if mode == 'full' else {}
    fast = RigidBodyPrior(model, mode, armature=np.linspace(0.1, 0.6, n), **kw)
    ref = RigidBodyPrior(model, mode, armature=np.linspace(0.1, 0.6, n), compiled=False, **kw)
    assert fast.compiled and not ref.compiled
    want = ref(X)  # one pinocchio.rnea / computeGeneralizedGravity call per row
    np.testing.assert_allclose(fast(X), want, rtol=0, atol=1e-11 * np.abs(want).max())
    np.testing.assert_allclose(fast(X[0]), want[:1], rtol=0, atol=1e-11 * np.abs(want).max())
    fast.compiled = False
    np.testing.assert_array_equal(fast(X), want)


@pytest.mark.skipif(not sogp_kernels.AVAILABLE, reason='numba not importable')
def test_compiled_dynamics_with_an_unaligned_axis_and_random_placements():
    """rigid_body_kernels = pinocchio.rnea and its regressor on an arbitrary 3-joint chain."""
    from inverse_dynamics_learner import rigid_body_kernels as rk

    pin.seed(3)
    model = pin.Model()
    parent = 0
    for k, joint in enumerate((pin.JointModelRevoluteUnaligned(np.array([1.0, 2.0, 2.0]) / 3),
                               pin.JointModelRY(), pin.JointModelRX())):
        parent = model.addJoint(parent, joint, pin.SE3.Random(), f'j{k}')
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Identity())
    data = model.createData()
    chain = rk.chain_of(model)
    assert chain is not None
    n, p = 3, 10 * 3 + 4 * 3
    theta = np.concatenate([model.inertias[i].toDynamicParameters() for i in range(1, 4)]
                           + [np.zeros(4 * n)])
    X = np.random.default_rng(5).normal(size=(7, 3 * n))
    out = np.empty((7, n))
    rk.torques(*chain, theta, 0.05, X, out)
    want = np.array([pin.rnea(model, data, x[:n], x[n:2 * n], x[2 * n:]) for x in X])
    np.testing.assert_allclose(out, want, rtol=0, atol=1e-12 * np.abs(want).max())
    Y = np.zeros((7, n, p))
    rk.regressor(*chain, 0.05, X, Y)
    Yp = np.array([pin.computeJointTorqueRegressor(model, data, x[:n], x[n:2 * n], x[2 * n:])
                   for x in X])
    np.testing.assert_allclose(Y[:, :, :30], Yp, rtol=0, atol=1e-12 * np.abs(Yp).max())
    np.testing.assert_array_equal(Y[:, :, 30 + n:30 + 2 * n], X[:, None, n:2 * n] * np.eye(n))
    prismatic = pin.Model()
    prismatic.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), 'slide')
    assert rk.chain_of(prismatic) is None  # not supported: the Pinocchio path serves
