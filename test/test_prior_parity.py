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


"""The ROS learner node's URDF prior and the runner's code-built prior are the same model."""

from inverse_dynamics_learner.learner import SogpLearner
from inverse_dynamics_learner.learner_config import (
    APRIORI_ARMATURE,
    LEARNER_SCHEMA,
    PUMA_ARMATURE,
)
from inverse_dynamics_learner.learner_setup import SOURCE_APRIORI_URDF, urdf_prior
from inverse_dynamics_learner.model_io import load_learner, save_learner
import numpy as np
import pytest
from sim_node.cli import load_run_config
from sim_node.puma560 import default_puma560, perturbed_parameters
from sim_node.scenario import learner_prior
from sim_node.urdf import to_urdf


def _inputs(rng, n=40, min_speed=0.0):
    q = rng.uniform(-1.0, 1.0, (n, 6))
    qd = rng.uniform(-1.5, 1.5, (n, 6))
    qd = np.sign(qd) * np.maximum(np.abs(qd), min_speed)
    qdd = rng.uniform(-10.0, 10.0, (n, 6))
    return np.hstack([q, qd, qdd])


def test_shipped_a_priori_urdf_is_the_seed0_perturbed_model():
    expected = to_urdf(perturbed_parameters(default_puma560(), seed=0, rel_error=0.1,
                                            scope='full'))
    assert SOURCE_APRIORI_URDF.read_text() == expected, \
        'regenerate with: python -m sim_node.urdf --a-priori'


def test_armature_constants_are_the_puma_and_the_a_priori_motor_inertia():
    np.testing.assert_allclose(PUMA_ARMATURE, default_puma560().armature, rtol=1e-12)
    wrong = perturbed_parameters(default_puma560(), seed=0, rel_error=0.1, scope='full')
    np.testing.assert_allclose(APRIORI_ARMATURE, wrong.armature, rtol=1e-12)
    assert LEARNER_SCHEMA['prior_armature'].default == APRIORI_ARMATURE
    assert np.all(np.abs(np.array(APRIORI_ARMATURE) / PUMA_ARMATURE - 1) > 1e-3)


def test_node_prior_equals_runner_prior_without_friction():
    config = load_run_config(None, ['learner.prior_friction=false'])
    runner = learner_prior(config)
    node = urdf_prior(dict(config['learner']), SOURCE_APRIORI_URDF)
    X = _inputs(np.random.default_rng(0))
    np.testing.assert_allclose(node(X), runner(X), rtol=1e-9, atol=1e-9)


def test_node_prior_friction_differs_only_by_the_asymmetric_coulomb_half_gap():
    config = load_run_config(None, [])
    runner = learner_prior(config)
    node = urdf_prior(dict(config['learner']), SOURCE_APRIORI_URDF)
    X = _inputs(np.random.default_rng(1), min_speed=1.0)  # tanh saturated: |q̇| >= 1 rad/s
    wrong = perturbed_parameters(default_puma560(), seed=0, rel_error=0.1)
    half_gap = np.abs(wrong.link_coulomb_pos + wrong.link_coulomb_neg) / 2
    diff = node(X) - runner(X)
    assert np.all(np.abs(diff) <= half_gap + 1e-6)
    assert np.abs(diff).max() > 0.01  # the two laws do differ (asymmetric Coulomb)


def test_runner_with_urdf_path_uses_the_node_prior():
    config = load_run_config(None, [f'learner.urdf_path={SOURCE_APRIORI_URDF}'])
    node = urdf_prior(dict(config['learner']))
    X = _inputs(np.random.default_rng(2))
    np.testing.assert_array_equal(learner_prior(config)(X), node(X))


def test_loading_a_model_with_another_prior_is_an_error(tmp_path):
    params = dict(LEARNER_SCHEMA.defaults())
    urdf = urdf_prior(params, SOURCE_APRIORI_URDF)
    runner = learner_prior(load_run_config(None, []))
    learner = SogpLearner(6, runner)
    X = _inputs(np.random.default_rng(3), n=5)
    for x in X:
        learner.observe(x[:6], x[6:12], x[12:], np.zeros(6))
    path = tmp_path / 'm.npz'
    save_learner(learner, path)
    with pytest.raises(ValueError, match='trained against the prior'):
        load_learner(path, prior=urdf)
    same = load_learner(path, prior=learner_prior(load_run_config(None, [])))
    np.testing.assert_array_equal(same.predict(X[:, :6], X[:, 6:12], X[:, 12:])[0],
                                  learner.predict(X[:, :6], X[:, 6:12], X[:, 12:])[0])
    swapped = load_learner(path, prior=urdf, allow_prior_change=True)
    assert swapped.prior is urdf
