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
The ``learner`` node's parameters and the factory that builds a learner from them.

Shared by the ``learner`` ROS node and the ROS-free runner, so that one params file gives the
same learner either way.  ``learner`` picks the algorithm (``sogp`` default, ``lwpr``, ``spgp``,
``none`` = the rigid-body prior alone, ``rls`` = that prior identified online, alone) and
``prior`` the mean function (``full`` rigid-body inverse dynamics, ``gravity`` G(q) only,
``none`` zero).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from inverse_dynamics_learner.params import ParamSchema, ParamSpec
import numpy as np

LEARNERS = ('sogp', 'lwpr', 'spgp', 'none', 'rls')
PRIORS = ('full', 'gravity', 'none')
PRIOR_ADAPTATIONS = ('none', 'rls')
DEFAULT_JOINT_NAMES = [f'joint_{i + 1}' for i in range(6)]
#: Link-side motor inertia G²·Jm of the Puma 560 (Robotics Toolbox Jm and G), kg·m².
PUMA_ARMATURE = [0.784029968642, 2.324814845, 0.576873331938, 0.19079062612368,
                 0.170706291657, 0.194064505668]
#: The same of the shipped a-priori model (config/puma560_apriori.urdf: seed 0, 10 % error on
#: everything including Jm), kg·m²; test_prior_parity checks it against sim_node.
APRIORI_ARMATURE = [0.8135795454940444, 2.336603666055297, 0.6269509577891532,
                    0.19438893848473643, 0.1613911085740623, 0.20520762389218222]
#: what the simulated a-priori model gets wrong (sim_node.puma560.MODEL_ERROR_SCOPES)
MODEL_ERROR_SCOPES = ('full', 'paper')

LEARNER_SCHEMA = ParamSchema(
    'learner',
    [
        ParamSpec('joint_names', 'list[str]', DEFAULT_JOINT_NAMES, '',
                  'joint names in learner order; messages are mapped by name'),
        ParamSpec('learner', str, 'sogp', '',
                  'learning algorithm (none = the rigid-body prior alone, rls = the prior '
                  'identified online by prior_rls alone, no GP)', LEARNERS),
        ParamSpec('prior', str, 'full', '',
                  'prior mean: full rigid-body inverse dynamics, gravity only, or zero', PRIORS),
        ParamSpec('prior_adaptation', str, 'rls', '',
                  "identify the SOGP learner's rigid-body prior online (rls: Bayesian linear "
                  'regression on the inertial, armature and friction parameters, prior_rls.*; '
                  'no effect with prior none)',
                  PRIOR_ADAPTATIONS),
        ParamSpec('prior_rls.relative_std', float, 0.2, '',
                  'prior std of each a-priori parameter relative to its value (plus absolute '
                  'floors, docs/learner.md)', '>=0'),
        ParamSpec('prior_rls.noise_std', float, 10.0, 'N·m',
                  'label noise std per joint assumed by the parameter identification', '>0'),
        ParamSpec('prior_rls.stiction_velocity', float, 0.02, 'rad/s',
                  'joint rows with |qd| below this are not used by the identification '
                  '(set-valued torque at rest under stiction)', '>=0'),
        ParamSpec('prior_rls.refresh_samples', int, 500, 'samples',
                  'the SOGP takes the identified prior every this many samples (all joints '
                  'rebuilt on the replay buffer against it, swapped in together; 0 = never)',
                  '[0, 100000000]'),
        ParamSpec('prior_friction', bool, True, '',
                  'add the a-priori friction model to the full prior (simulation only)'),
        ParamSpec('urdf_path', str, '', '',
                  'URDF of the robot for the rigid-body prior; empty = the shipped a-priori '
                  'Puma 560 (config/puma560_apriori.urdf) in the ROS node, the same model '
                  'built in code (with asymmetric Coulomb friction) in the runner'),
        ParamSpec('prior_armature', 'list[float]', APRIORI_ARMATURE, 'kg·m²',
                  'motor inertia G²·Jm added to the URDF prior (URDF has no field for it; '
                  'default: that of the shipped a-priori model); empty = none'),
        ParamSpec('prior_coulomb_velocity_scale', float, 0.05, 'rad/s',
                  'tanh scale of the Coulomb friction in the URDF prior', '>0'),
        ParamSpec('model_error', float, 0.1, '',
                  'relative error of the a-priori inertial and friction parameters '
                  '(simulation only)', '[0, 1)'),
        ParamSpec('model_error_scope', str, 'full', '',
                  'what the a-priori model gets wrong: full (masses, inertias, friction, motor '
                  'inertias, centres of mass) or paper (masses, inertias, friction); '
                  'simulation only', MODEL_ERROR_SCOPES),
        ParamSpec('model_seed', int, 0, '', 'seed of the a-priori model error', '>=0'),
        ParamSpec('update_rate_hz', float, 100.0, 'Hz', 'learner tick rate', '>0'),
        ParamSpec('sample_window', float, 0.08, 's',
                  'window of the zero-phase training-sample fit on the message stamps '
                  '(samples are half a window old)', '(0, 1]'),
        ParamSpec('sample_source', str, 'position', '',
                  'signal differentiated for the acceleration: quantised but unlagged positions, '
                  'or the drive velocities', ('position', 'velocity')),
        ParamSpec('sample_min_messages', int, 8, 'messages',
                  'a sample window with fewer messages gives no sample (counted)', '[5, 100000]'),
        ParamSpec('acceleration_half_window', int, 0, 'messages',
                  'deprecated: 0 = use sample_window; h > 0 = the old estimator over 2h + 1 '
                  'messages (velocity fit, mean of the two centre efforts)', '[0, 100]'),
        ParamSpec('diagnostics_rate_hz', float, 1.0, 'Hz', 'rate of /learner/diagnostics', '>0'),
        ParamSpec('learning_enabled', bool, True, '', 'learn from incoming samples'),
        ParamSpec('model_path', str, '', '', 'start from this saved model (.npz), if set'),
        ParamSpec('save_path', str, 'learner_model.npz', '',
                  'where ~/save_model writes the model (.npz)'),
        ParamSpec('sogp.max_basis', int, 35, '', 'maximum number of basis vectors', '[1, 2000]'),
        ParamSpec('sogp.tolerance', float, 1e-3, '',
                  'novelty tolerance relative to k(x, x) for a full update', '>=0'),
        ParamSpec('sogp.kernel', str, 'ard', '', 'covariance function', ('ard', 'se')),
        ParamSpec('sogp.noise', float, 0.01, '(N·m)²', 'initial noise variance', '>0'),
        ParamSpec('sogp.amplitude', float, 1.0, '(N·m)²', 'initial kernel amplitude θ1', '>0'),
        ParamSpec('sogp.length_scale', float, 1.0, 'scaled input units',
                  'initial length scale ℓ (θ2 = 1/(2ℓ²))', '>0'),
        ParamSpec('sogp.adapt_hyperparameters', bool, True, '',
                  'adapt hyperparameters online (one NCG segment per tick)'),
        ParamSpec('sogp.window', int, 50, 'samples',
                  'recent samples added to the BVs in the hyperparameter objective', '[1, 1000]'),
        ParamSpec('sogp.replay_size', int, 3000, 'samples',
                  'recent samples kept to rebuild a model after a hyperparameter swap '
                  '(0 = rebuild at once from the basis vectors and the window)', '[0, 1000000]'),
        ParamSpec('sogp.rebuild_updates_per_tick', int, 20, 'updates',
                  'SOGP updates per tick spent on a pending rebuild (the old model serves until '
                  'it is done)', '[1, 1000000]'),
        ParamSpec('sogp.split_evaluations', bool, False, '',
                  "spread each of the hyperparameter optimiser's NLML evaluations over 4 ticks "
                  "and a run's snapshot over 1 (same optimiser path, more ticks): bounds a "
                  'tick for learning at ~1 kHz'),
        ParamSpec('sogp.swap_threshold', float, 0.1, 'log units',
                  "install new hyperparameters only if one differs from the model's by more "
                  'than this in log space', '>=0'),
        ParamSpec('sogp.friction_features', float, 0.1, 'rad/s',
                  'velocity scale v of the GP inputs tanh(qd/v) added for Coulomb friction '
                  '(0 = off)', '>=0'),
        ParamSpec('sogp.min_noise_ratio', float, 1e-2, '',
                  'noise floor of the hyperparameter optimiser relative to the kernel amplitude '
                  '(σ_n² >= ratio·θ1; 0 = none)', '>=0'),
        ParamSpec('sogp.compiled', bool, True, '',
                  'run the SOGP updates in compiled numba kernels when numba is importable '
                  '(false = numpy reference path)'),
        ParamSpec('sogp.blas_threads', int, 1, 'threads',
                  "limit the process's BLAS/OpenMP thread pools to this many threads "
                  '(0 = leave them unchanged)', '[0, 1024]'),
        ParamSpec('sogp.stuck_velocity', float, 0.0, 'rad/s',
                  'a joint whose velocity stays below this for ±stuck_horizon around a sample is '
                  'stuck: its label is not learned (set-valued under stiction); 0 = learn all',
                  '>=0'),
        ParamSpec('sogp.stuck_horizon', float, 0.04, 's',
                  'time around a sample over which a stuck joint stays below stuck_velocity '
                  '(|qd| + |qdd|·horizon <= stuck_velocity)', '>=0'),
        ParamSpec('sogp.std_guard', float, 1.0, '',
                  'exponent k of the predictive-std guard: the GP correction is scaled by '
                  '(1 - var/amplitude)^k so an unsure GP falls back to the prior (0 = off)',
                  '[0, 100]'),
        ParamSpec('lwpr.init_d', float, 25.0, '', 'initial distance metric D = init_d·I', '>0'),
        ParamSpec('lwpr.init_alpha', float, 50.0, '', 'initial metric learning rate', '>0'),
        ParamSpec('lwpr.w_gen', float, 0.1, '', 'activation below which a field is created',
                  '(0, 1)'),
        ParamSpec('spgp.n_pseudo', int, 35, '', 'number of pseudo-inputs M', '[1, 1000]'),
        ParamSpec('spgp.retrain_period_samples', int, 1000, 'samples',
                  'retrain in batch every this many samples', '[1, 10000000]'),
        ParamSpec('spgp.max_iter', int, 100, '', 'optimiser iterations per retraining',
                  '[1, 100000]'),
    ],
    description='Online inverse-dynamics learner (subscribes /joint_states and /reference, '
                'publishes /feedforward and /learner/diagnostics).',
)


def adaptive_prior(params: Mapping[str, Any], prior: Any) -> Any:
    """
    Wrap a rigid-body ``prior`` into an ``AdaptiveRigidBodyPrior`` (``prior_rls.*`` settings).

    An adaptive prior is returned as it is; a zero prior or a user callable raises ValueError.
    """
    from inverse_dynamics_learner.adaptive_prior import AdaptiveRigidBodyPrior
    from inverse_dynamics_learner.priors import RigidBodyPrior

    if isinstance(prior, AdaptiveRigidBodyPrior):
        return prior
    if not isinstance(prior, RigidBodyPrior):
        raise ValueError('learner.prior_adaptation rls needs a rigid-body prior (prior: full or '
                         f'gravity), got {type(prior).__name__}')
    return AdaptiveRigidBodyPrior.from_prior(
        prior, relative_std=params['prior_rls.relative_std'],
        noise_std=params['prior_rls.noise_std'],
        stiction_velocity=params['prior_rls.stiction_velocity'])


def build_learner(
    params: Mapping[str, Any],
    prior: Callable[[np.ndarray], np.ndarray],
    seed: int = 0,
) -> Any:
    """
    Build the learner selected by ``params['learner']`` around ``prior``.

    ``params`` is the validated ``learner`` section (see ``LEARNER_SCHEMA``), ``prior`` a
    callable ``prior(X (N, 3n)) -> (N, n)`` N·m, ``seed`` the seed of learners with a random
    initialisation (SPGP). The result has the Learner protocol (observe, tick, predict,
    diagnostics, reset).

    """
    n = len(params['joint_names'])
    kind = params['learner']
    if kind == 'rls':
        from inverse_dynamics_learner.prior_only import PriorOnlyLearner

        return PriorOnlyLearner(n, adaptive_prior(params, prior))
    if params.get('prior_adaptation', 'none') == 'rls' and kind == 'sogp':
        from inverse_dynamics_learner.priors import RigidBodyPrior

        if isinstance(prior, RigidBodyPrior):  # a zero or user prior has nothing to identify
            prior = adaptive_prior(params, prior)
    if kind == 'none':
        from inverse_dynamics_learner.prior_only import PriorOnlyLearner

        return PriorOnlyLearner(n, prior)
    if kind == 'sogp':
        from inverse_dynamics_learner.learner import SogpLearner

        return SogpLearner(
            n, prior,
            kernel=params['sogp.kernel'],
            max_basis=params['sogp.max_basis'],
            tolerance=params['sogp.tolerance'],
            noise=params['sogp.noise'],
            amplitude=params['sogp.amplitude'],
            length_scale=params['sogp.length_scale'],
            adapt_hyperparameters=params['sogp.adapt_hyperparameters'],
            window=params['sogp.window'],
            friction_features=params['sogp.friction_features'],
            min_noise_ratio=params['sogp.min_noise_ratio'],
            replay_size=params['sogp.replay_size'],
            rebuild_updates_per_tick=params['sogp.rebuild_updates_per_tick'],
            swap_threshold=params['sogp.swap_threshold'],
            adapter_options={'split_evaluations': params['sogp.split_evaluations']},
            compiled=None if params['sogp.compiled'] else False,
            blas_threads=params['sogp.blas_threads'],
            stuck_velocity=params['sogp.stuck_velocity'],
            stuck_horizon=params['sogp.stuck_horizon'],
            prior_refresh_samples=params['prior_rls.refresh_samples'],
            std_guard=params['sogp.std_guard'],
        )
    if kind == 'lwpr':
        from inverse_dynamics_learner.lwpr import LwprLearner

        return LwprLearner(n, prior, init_D=params['lwpr.init_d'],
                           init_alpha=params['lwpr.init_alpha'], w_gen=params['lwpr.w_gen'])
    if kind == 'spgp':
        from inverse_dynamics_learner.spgp import SpgpLearner

        return SpgpLearner(n, prior, n_pseudo=params['spgp.n_pseudo'],
                           retrain_period_samples=params['spgp.retrain_period_samples'],
                           max_iter=params['spgp.max_iter'], seed=seed)
    raise ValueError(f'learner must be one of {LEARNERS}, got {kind!r}')
