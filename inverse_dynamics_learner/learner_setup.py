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
Build the learner component of the ``learner`` node from its validated parameters (no ROS).

The node and ``invdyn replay`` call these two functions, so the node module only moves
messages. The prior comes from the robot's URDF (``urdf_path``): rigid-body inverse dynamics
(``prior: full``) or gravity only (``gravity``) of that model, or zero (``none``). The
a-priori friction of the simulation (``prior_friction``) is not part of a URDF and is not used
here; the ROS-free runner, which knows the simulated robot, builds its prior in code.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from inverse_dynamics_learner import resources
from inverse_dynamics_learner.learner_component import LearnerComponent
from inverse_dynamics_learner.learner_config import build_learner
from inverse_dynamics_learner.priors import RigidBodyPrior, ZeroPrior

#: The shipped Puma 560 URDF, found by :mod:`resources` (package data after a plain ``pip
#: install``, ``config/`` of a source checkout, or ``share/<pkg>/config/``).
SOURCE_URDF = resources.config_path_or_default('puma560.urdf')
#: The a-priori Puma 560 (10 % parameter error, seed 0; ``python -m sim_node.urdf --a-priori``)
#: that the learner uses as its prior when ``urdf_path`` is empty (found like ``SOURCE_URDF``).
SOURCE_APRIORI_URDF = resources.config_path_or_default('puma560_apriori.urdf')


def urdf_prior(params: Mapping[str, Any], default_urdf: str | Path | None = None) -> Any:
    """
    Return the prior ``prior(X (N, 3n)) -> (N, n)`` N·m selected by ``params['prior']``.

    ``params['urdf_path']`` (or ``default_urdf`` when empty) names the URDF; its joints must be
    ``params['joint_names']`` in that order, else ValueError. ``prior_armature`` (kg·m²) is added
    as motor inertia and, for the full prior with ``prior_friction``, the URDF's
    ``<dynamics damping friction>`` become viscous + tanh-smoothed Coulomb friction.
    """
    names = list(params['joint_names'])
    if params['prior'] == 'none':
        return ZeroPrior(len(names))
    path = params['urdf_path'] or (str(default_urdf) if default_urdf else '')
    if not path:
        raise ValueError("learner.urdf_path must name the robot's URDF for prior "
                         f"{params['prior']!r} (or set prior: none)")
    if not Path(path).is_file():
        raise ValueError(f'learner.urdf_path must name an existing URDF file, got {path!r}')
    full = params['prior'] == 'full'
    armature = list(params['prior_armature']) or None
    prior = RigidBodyPrior(path, mode=params['prior'],
                           friction='urdf' if full and params['prior_friction'] else None,
                           armature=armature,
                           coulomb_velocity_scale=params['prior_coulomb_velocity_scale'])
    model_names = list(prior.model.names)[1:]
    if model_names != names:
        raise ValueError(f'learner.joint_names {names} must equal the joints of {path} in '
                         f'model order: {model_names}')
    return prior


def build_learner_component(params: Mapping[str, Any], prior: Any,
                            report_timing: bool = True) -> LearnerComponent:
    """
    Return the learner component for a validated ``learner`` section and a prior.

    A non-empty ``model_path`` starts from that saved model (``model_io.load_learner`` with
    ``prior``); otherwise a fresh learner (``build_learner``) is built. The ROS node and the
    runner both build their learner here; the runner passes ``report_timing=False`` so that
    its logs are reproducible.
    """
    learner = build_learner(params, prior, seed=params['model_seed'])
    if params['model_path']:
        from inverse_dynamics_learner.model_io import load_learner

        # the learner's own prior: an adaptive prior (prior_adaptation) wraps ``prior``
        learner = load_learner(params['model_path'], prior=getattr(learner, 'prior', prior))
    return LearnerComponent(
        learner, list(params['joint_names']), update_rate_hz=params['update_rate_hz'],
        acceleration_half_window=params['acceleration_half_window'],
        sample_window=params['sample_window'], sample_source=params['sample_source'],
        sample_min_messages=params['sample_min_messages'],
        diagnostics_rate_hz=params['diagnostics_rate_hz'],
        learning_enabled=params['learning_enabled'], report_timing=report_timing)
