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
Scenario parameters (``puma_sim``, ``controller``, ``invdyn``) and the closed-loop builder.

One params file (``config/asterisk.yaml``) configures the three ROS nodes and the ROS-free
runner: the node sections are read by the nodes and the runner alike; the ``invdyn`` section
(run length, output) only by the runner.  :func:`build_closed_loop` turns a validated config
into the three components and the runner that drives them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from inverse_dynamics_learner.learner_component import LearnerComponent
from inverse_dynamics_learner.learner_config import (
    DEFAULT_JOINT_NAMES,
    LEARNER_SCHEMA,
)
from inverse_dynamics_learner.learner_setup import build_learner_component
from inverse_dynamics_learner.params import Config, ParamSchema, ParamSpec
from inverse_dynamics_learner.priors import RigidBodyPrior, ZeroPrior
import numpy as np
from sim_node.controller_component import CONTROL_LAWS, ControllerComponent
from sim_node.controllers import CT_KD, CT_KP, PD_KD, PD_KP
from sim_node.friction import FrictionModel, StickSlipFriction
from sim_node.plant_component import PlantComponent
from sim_node.puma560 import (
    build_model,
    default_puma560,
    MODEL_ERROR_SCOPES,
    perturbed_parameters,
    PUMA_EFFORT_LIMITS,
    QN,
    RobotParameters,
    with_payload,
    wrap_to_limits,
)
from sim_node.runner import Runner
from sim_node.simulator import DYNAMICS, EFFORT_SOURCES, PumaSimulator, VELOCITY_SOURCES
from sim_node.trajectories import (
    asterisk_joint_trajectory,
    heldout_joint_trajectory,
    JointTrajectory,
    SumOfSinesTrajectory,
)

#: qn with joint 3 at −π instead of π (the same pose, inside the joint limits), rad.
QN_IN_LIMITS = np.array([0.0, np.pi / 4, -np.pi, 0.0, np.pi / 4, 0.0])

FRICTION_MODELS = ('stick_slip', 'smooth')
#: The realistic plant's friction differs from RTB's (the prior's) by these factors (docs/sim.md).
PLANT_COULOMB_SCALE = [1.25, 0.8, 1.2, 0.75, 1.3, 0.8]
PLANT_VISCOUS_SCALE = [0.75, 1.3, 0.8, 1.25, 0.7, 1.2]
#: 0.5 % of the effort limits: white actuator noise (and the effort measurement noise), N·m.
PLANT_TORQUE_NOISE = [round(0.005 * x, 4) for x in PUMA_EFFORT_LIMITS.tolist()]
#: 0.5 % of the effort limits: ripple amplitude, N·m.
PLANT_TORQUE_RIPPLE = list(PLANT_TORQUE_NOISE)

PUMA_SIM_SCHEMA = ParamSchema(
    'puma_sim',
    [
        ParamSpec('joint_names', 'list[str]', DEFAULT_JOINT_NAMES, '', 'joint names'),
        ParamSpec('rate_hz', float, 1000.0, 'Hz', 'plant step rate (1/dt)', '>0'),
        ParamSpec('substeps', int, 2, '', 'semi-implicit Euler substeps per step', '[1, 100]'),
        ParamSpec('dynamics', str, 'compiled', '',
                  "forward dynamics of the plant: pinocchio (Pinocchio's ABA and CRBA) or "
                  'compiled (the same algorithms compiled with numba, the whole step in one '
                  'call; equal to rounding, about 1e-15 relative, so runs differ in their bits)',
                  DYNAMICS),
        ParamSpec('friction', bool, True, '', 'simulate joint friction'),
        ParamSpec('friction_model', str, 'stick_slip', '',
                  'plant friction law: stick_slip (Coulomb + stiction + Stribeck + viscous, '
                  'exact sign law) or smooth (the tanh-smoothed viscous + Coulomb of the prior)',
                  FRICTION_MODELS),
        ParamSpec('coulomb_velocity_scale', float, 0.05, 'rad/s',
                  'tanh smoothing scale of Coulomb friction (smooth model; also the prior)',
                  '>=0'),
        ParamSpec('stiction_ratio', float, 1.3, '',
                  'breakaway over Coulomb level Ts/Tc (stick_slip)', '[1, 5]'),
        ParamSpec('stribeck_velocity', float, 0.02, 'rad/s',
                  'Stribeck velocity v_s of the drop from Ts to Tc (stick_slip)', '>0'),
        ParamSpec('coulomb_scale', 'list[float]', PLANT_COULOMB_SCALE, '',
                  "plant Coulomb levels relative to RTB's (the prior's) per joint", '>=0',
                  length=6),
        ParamSpec('viscous_scale', 'list[float]', PLANT_VISCOUS_SCALE, '',
                  "plant viscous coefficients relative to RTB's per joint", '>=0', length=6),
        ParamSpec('payload_mass', float, 0.0, 'kg',
                  'tool payload mass at payload_com (unknown to the a-priori model); 0 = none',
                  '[0, 5]'),
        ParamSpec('payload_com', 'list[float]', [0.0, 0.0, 0.05], 'm',
                  'payload centre of mass in the flange frame (tool0)', length=3),
        ParamSpec('encoder_counts', float, 1000.0, 'counts/rev',
                  'encoder counts per motor revolution: positions are quantised to '
                  '2π/(counts·|G_j|) rad; 0 = exact', '>=0'),
        ParamSpec('velocity_source', str, 'drive', '',
                  'measured velocity: drive (backward difference of the counts, low-passed) '
                  'or true (the exact state)', VELOCITY_SOURCES),
        ParamSpec('velocity_cutoff_hz', float, 150.0, 'Hz',
                  "cutoff of the drive's first-order velocity low-pass; 0 = raw difference",
                  '>=0'),
        ParamSpec('position_noise', float, 0.0, 'rad', 'std of measured-position noise', '>=0'),
        ParamSpec('velocity_noise', float, 0.0, 'rad/s', 'std of measured-velocity noise',
                  '>=0'),
        ParamSpec('torque_noise', 'list[float]', PLANT_TORQUE_NOISE, 'N·m',
                  'std of the white actuator torque noise per step', '>=0', length=6),
        ParamSpec('torque_ripple', 'list[float]', PLANT_TORQUE_RIPPLE, 'N·m',
                  'amplitude of the position-dependent torque ripple A·sin(k·G·q + φ)', '>=0',
                  length=6),
        ParamSpec('ripple_cycles', float, 12.0, '1/rev',
                  'ripple periods k per motor revolution', '>0'),
        ParamSpec('effort_source', str, 'commanded', '',
                  'effort in /joint_states: commanded (the setpoint applied over the step, '
                  'after latency and clamp), measured (applied torque + effort_noise) or '
                  'applied (the true applied torque, ideal world)', EFFORT_SOURCES),
        ParamSpec('effort_noise', 'list[float]', PLANT_TORQUE_NOISE, 'N·m',
                  "std of the drive's torque measurement noise (effort_source measured)",
                  '>=0', length=6),
        ParamSpec('measurement_latency', float, 0.001, 's',
                  '/joint_states published at t carries the measurement of t − latency '
                  '(a multiple of 1/rate_hz)', '[0, 0.1]'),
        ParamSpec('command_latency', float, 0.001, 's',
                  'a command received at t acts from t + latency (a multiple of 1/rate_hz)',
                  '[0, 0.1]'),
        ParamSpec('stamp_jitter', float, 0.0, 's',
                  'std of the /joint_states stamp error (clipped to ±0.45 step)', '[0, 0.01]'),
        ParamSpec('drop_probability', float, 0.0, '',
                  'probability that a /joint_states message is dropped', '[0, 0.9]'),
        ParamSpec('seed', int, 0, '',
                  'seed of all plant randomness (sensor, actuator, ripple phase, timing)', '>=0'),
        ParamSpec('start_on_trajectory', bool, True, '',
                  "start at rest at the first point of the controller's desired trajectory "
                  '(else at initial_position)'),
        ParamSpec('initial_position', 'list[float]', QN_IN_LIMITS.tolist(), 'rad',
                  'initial joint positions (at rest) when start_on_trajectory is false',
                  length=6),
        ParamSpec('command_timeout', float, 0.05, 's',
                  'apply zero torque when no command arrived for this long', '>0'),
        ParamSpec('loop_nice', int, -10, '',
                  "nice value of the ROS node's 1 kHz plant thread (negative = more CPU share "
                  'than other processes; needs CAP_SYS_NICE, else left unchanged with a '
                  'warning); not used by invdyn', '[-20, 19]'),
    ],
    description='Simulated Puma 560 (publishes /joint_states and /clock, subscribes '
                '/effort_controller/commands).',
)

CONTROLLER_SCHEMA = ParamSchema(
    'controller',
    [
        ParamSpec('joint_names', 'list[str]', DEFAULT_JOINT_NAMES, '', 'joint names'),
        ParamSpec('control', str, 'pd_feedforward', '', 'control law', CONTROL_LAWS),
        ParamSpec('rate_hz', float, 1000.0, 'Hz', 'control rate', '>0'),
        ParamSpec('reference_rate_hz', float, 100.0, 'Hz', 'rate of /reference', '>0'),
        ParamSpec('kp', 'list[float]', PD_KP.tolist(), 'N·m/rad',
                  'PD position gains (pd_feedforward, pd)', '>=0', length=6),
        ParamSpec('kd', 'list[float]', PD_KD.tolist(), 'N·m·s/rad',
                  'PD velocity gains (pd_feedforward, pd)', '>=0', length=6),
        ParamSpec('ct_kp', 'list[float]', CT_KP.tolist(), '1/s²',
                  'computed-torque position gains', '>=0', length=6),
        ParamSpec('ct_kd', 'list[float]', CT_KD.tolist(), '1/s',
                  'computed-torque velocity gains', '>=0', length=6),
        ParamSpec('effort_limits', 'list[float]', PUMA_EFFORT_LIMITS.tolist(), 'N·m',
                  'torque command clamp', '>0', length=6),
        ParamSpec('trajectory', str, 'asterisk', '', 'desired trajectory',
                  ('asterisk', 'sines')),
        ParamSpec('asterisk.n_rays', int, 8, '', 'number of strokes of the star', '[1, 64]'),
        ParamSpec('asterisk.ray_length', float, 0.10, 'm', 'stroke length', '(0, 0.5]'),
        ParamSpec('asterisk.stroke_duration', float, 0.8, 's',
                  'time of one out-and-back stroke', '>0'),
        ParamSpec('sines.period', float, 10.0, 's', 'period of the sum-of-sines trajectory',
                  '>0'),
        ParamSpec('sines.seed', int, 0, '', 'seed of the sum-of-sines trajectory', '>=0'),
        ParamSpec('model_error', float, 0.1, '',
                  'relative error of the a-priori model used for M̂(q)', '[0, 1)'),
        ParamSpec('model_error_scope', str, 'full', '',
                  'what the a-priori model gets wrong: full (masses, inertias, friction, motor '
                  'inertias, centres of mass) or paper (masses, inertias, friction)',
                  MODEL_ERROR_SCOPES),
        ParamSpec('model_seed', int, 0, '', 'seed of the a-priori model error', '>=0'),
    ],
    description='Trajectory generation and joint torque control (publishes /reference and '
                '/effort_controller/commands, subscribes /joint_states and /feedforward).',
)

RUNNER_SCHEMA = ParamSchema(
    'invdyn',
    [
        ParamSpec('duration', float, 64.0, 's', 'simulated run length (default 10 cycles)',
                  '>0'),
        ParamSpec('record', bool, True, '', 'record all topics to run.mcap'),
        ParamSpec('plots', bool, True, '', 'write PNG plots'),
        ParamSpec('progress', bool, True, '', 'show a progress bar'),
        ParamSpec('heldout_duration', float, 0.0, 's',
                  'after the run, play the held-out motion (smooth random joint motion) with '
                  'learning off for this long, from the next cycle boundary; 0 = off', '>=0'),
        ParamSpec('heldout_seed', int, 0, '', 'seed of the held-out motion', '>=0'),
    ],
    description='ROS-free runner options (ignored by the ROS nodes).',
)

SCHEMAS = (PUMA_SIM_SCHEMA, CONTROLLER_SCHEMA, LEARNER_SCHEMA, RUNNER_SCHEMA)


@dataclass
class ClosedLoop:
    """The components of one closed-loop run and the runner that steps them."""

    runner: Runner
    plant: PlantComponent
    controller: ControllerComponent
    learner: LearnerComponent
    trajectory: JointTrajectory
    joint_names: list[str]
    heldout: JointTrajectory | None = None
    heldout_start_ns: int | None = None
    heldout_seed: int | None = None

    def begin_heldout(self, now_ns: int, duration: float, seed: int = 0) -> int:
        """
        Switch to the held-out motion with learning off; return its start time (ns).

        Learning stops at once (``learner.set_learning(False)``); the controller keeps
        following the training trajectory up to its next cycle boundary at or after
        ``now_ns``, where that trajectory is at rest at its start pose, and from there follows
        `heldout_joint_trajectory` (seeded by ``seed``, ``duration`` s, starting at rest at
        that pose). The learner keeps predicting the feedforward, now for the new points
        (the first reference window after the switch, published before it, still holds the
        training trajectory's points, at rest at the same pose). Call it once, between two
        runner steps (``now_ns`` = ``runner.now_ns``).
        """
        if self.heldout is not None:
            raise ValueError('begin_heldout was already called for this closed loop')
        if not duration > 0:
            raise ValueError(f'heldout duration must be > 0 s, got {duration!r}')
        period_ns = int(round(self.trajectory.period * 1e9))
        start_ns = -(-int(now_ns) // period_ns) * period_ns
        model = self.plant.simulator.model
        traj = heldout_joint_trajectory(
            self.trajectory.q[0], model.lowerPositionLimit, model.upperPositionLimit,
            duration, seed=seed, dt=self.trajectory.dt)
        self.learner.set_learning(False)
        self.controller.switch_trajectory(traj, start_ns)
        self.heldout, self.heldout_start_ns, self.heldout_seed = traj, start_ns, int(seed)
        return start_ns


def desired_trajectory(section: dict[str, Any], model: Any, dt: float) -> JointTrajectory:
    """Build the controller's periodic desired trajectory from its params section."""
    if section['trajectory'] == 'asterisk':
        try:
            return asterisk_joint_trajectory(
                model, n_rays=section['asterisk.n_rays'],
                ray_length=section['asterisk.ray_length'],
                stroke_duration=section['asterisk.stroke_duration'], dt=dt)
        except ValueError as err:
            raise ValueError(f'controller.asterisk.* (n_rays, ray_length, stroke_duration) give '
                             f'an infeasible trajectory: {err}') from err
    centre = wrap_to_limits(QN, model.lowerPositionLimit, model.upperPositionLimit)
    sines = SumOfSinesTrajectory(centre, model.lowerPositionLimit, model.upperPositionLimit,
                                 seed=section['sines.seed'],
                                 base_frequency=1.0 / section['sines.period'])
    return sines.to_joint_trajectory(dt)


def initial_position(sim_p: Mapping[str, Any], model: Any,
                     trajectory: JointTrajectory) -> np.ndarray:
    """
    Return the plant's initial joint positions (n,) rad from the ``puma_sim`` section.

    With ``start_on_trajectory`` (default) the first point of the controller's trajectory, so
    that the run starts with zero tracking error; else ``initial_position`` (checked against the
    joint limits). ROS params files cannot hold empty lists, hence the separate switch.
    """
    if sim_p['start_on_trajectory']:
        return trajectory.sample_index(0)[0].copy()
    q0 = np.array(sim_p['initial_position'], dtype=float)
    low, high = model.lowerPositionLimit, model.upperPositionLimit
    if np.any(q0 < low) or np.any(q0 > high):
        raise ValueError(f'puma_sim.initial_position must lie within the joint limits '
                         f'[{low.round(3).tolist()}, {high.round(3).tolist()}] rad, '
                         f'got {q0.tolist()}')
    return q0


def build_prior(section: dict[str, Any], model: Any, friction: Any) -> Any:
    """Build the learner's prior mean: rigid-body model (full or gravity) of ``model``, or zero."""
    n = len(section['joint_names'])
    if section['prior'] == 'none':
        return ZeroPrior(n)
    if section['prior'] == 'gravity':
        return RigidBodyPrior(model, 'gravity')
    return RigidBodyPrior(model, 'full', friction=friction if section['prior_friction'] else None)


def learner_prior(config: Config) -> Any:
    """
    Return the learner's prior mean for a validated config, as the runner uses it.

    With ``learner.urdf_path`` set, the prior is built from that URDF exactly as the ``learner``
    ROS node builds it (`learner_setup.urdf_prior`: armature from ``prior_armature``, symmetric
    URDF friction). With it empty, the perturbed a-priori Puma model (``model_error``,
    ``model_seed``) is built in code, with the simulator's asymmetric Coulomb friction law; the
    shipped ``config/puma560_apriori.urdf`` is the same model for seed 0 and 10 % error, except
    that URDF holds the mean of the two Coulomb levels.
    """
    learn_p = config['learner']
    if learn_p['urdf_path']:
        from inverse_dynamics_learner.learner_setup import urdf_prior

        return urdf_prior(learn_p)
    params = perturbed_parameters(default_puma560(), seed=learn_p['model_seed'],
                                  rel_error=learn_p['model_error'],
                                  scope=learn_p['model_error_scope'])
    friction = FrictionModel.from_parameters(
        params, velocity_scale=config['puma_sim']['coulomb_velocity_scale'])
    return build_prior(learn_p, build_model(params), friction)


def plant_parameters(sim_p: Mapping[str, Any]) -> RobotParameters:
    """Return the true robot of the ``puma_sim`` section: RTB's Puma 560 plus the tool payload."""
    return with_payload(default_puma560(), sim_p['payload_mass'], sim_p['payload_com'])


def plant_friction(sim_p: Mapping[str, Any],
                   params: RobotParameters) -> FrictionModel | StickSlipFriction | None:
    """Return the plant friction law of a ``puma_sim`` section (None: friction off)."""
    if not sim_p['friction']:
        return None
    if sim_p['friction_model'] == 'smooth' and list(sim_p['coulomb_scale']) == [1.0] * 6 \
            and list(sim_p['viscous_scale']) == [1.0] * 6:
        # exactly today's (ideal-world) model, bit for bit
        return FrictionModel.from_parameters(params, sim_p['coulomb_velocity_scale'])
    cs = np.array(sim_p['coulomb_scale'], dtype=float)
    vs = np.array(sim_p['viscous_scale'], dtype=float)
    if sim_p['friction_model'] == 'smooth':
        return FrictionModel(params.link_viscous * vs, params.link_coulomb_pos * cs,
                             params.link_coulomb_neg * cs, sim_p['coulomb_velocity_scale'])
    return StickSlipFriction.from_parameters(
        params, stiction_ratio=sim_p['stiction_ratio'],
        stribeck_velocity=sim_p['stribeck_velocity'], coulomb_scale=cs, viscous_scale=vs)


def build_simulator(sim_p: Mapping[str, Any]) -> PumaSimulator:
    """Return the plant of a validated ``puma_sim`` section (not yet reset)."""
    params = plant_parameters(sim_p)
    return PumaSimulator(
        build_model(params), plant_friction(sim_p, params), dt=1.0 / sim_p['rate_hz'],
        substeps=sim_p['substeps'], dynamics=sim_p['dynamics'],
        position_noise=sim_p['position_noise'], velocity_noise=sim_p['velocity_noise'],
        seed=sim_p['seed'],
        gear_ratios=params.gear_ratios, encoder_counts=sim_p['encoder_counts'],
        velocity_source=sim_p['velocity_source'],
        velocity_cutoff_hz=sim_p['velocity_cutoff_hz'],
        torque_noise=sim_p['torque_noise'], torque_ripple=sim_p['torque_ripple'],
        ripple_cycles=sim_p['ripple_cycles'], effort_source=sim_p['effort_source'],
        effort_noise=sim_p['effort_noise'])


def build_plant(sim_p: Mapping[str, Any], trajectory: JointTrajectory) -> PlantComponent:
    """
    Return the plant component (simulator + drive I/O timing) of a ``puma_sim`` section.

    Reset at rest at its initial position (`initial_position`, given the controller's desired
    trajectory). The runner and the ``puma_sim`` node both build it here.
    """
    sim = build_simulator(sim_p)
    sim.reset(initial_position(sim_p, sim.model, trajectory))
    try:
        return PlantComponent(
            sim, list(sim_p['joint_names']), command_timeout=sim_p['command_timeout'],
            measurement_latency=sim_p['measurement_latency'],
            command_latency=sim_p['command_latency'], stamp_jitter=sim_p['stamp_jitter'],
            drop_probability=sim_p['drop_probability'], seed=sim_p['seed'])
    except ValueError as err:
        raise ValueError(f'puma_sim: {err}') from err


def controller_a_priori_model(ctrl_p: Mapping[str, Any]) -> Any:
    """Return the controller's a-priori model for M̂(q) (``model_error*``, ``model_seed``)."""
    return build_model(perturbed_parameters(
        default_puma560(), seed=ctrl_p['model_seed'], rel_error=ctrl_p['model_error'],
        scope=ctrl_p['model_error_scope']))


def build_closed_loop(config: Config, recorder: Any = None) -> ClosedLoop:
    """
    Build plant, controller, learner and runner from a validated config.

    The plant is the true Puma 560; the learner's prior and the controller's M̂ use the
    perturbed a-priori model (``model_error``, ``model_seed`` of each section).
    """
    sim_p, ctrl_p, learn_p = config['puma_sim'], config['controller'], config['learner']
    names = list(sim_p['joint_names'])
    for section, p in (('controller', ctrl_p), ('learner', learn_p)):
        if list(p['joint_names']) != names:
            raise ValueError(f'{section}.joint_names must equal puma_sim.joint_names {names}')
    if len(names) != 6:
        raise ValueError(f"puma_sim.joint_names must list the Puma's 6 joints, got {names}")
    dt = 1.0 / sim_p['rate_hz']
    if abs(ctrl_p['rate_hz'] - sim_p['rate_hz']) > 1e-9:
        raise ValueError('controller.rate_hz must equal puma_sim.rate_hz in the runner')
    step_ns = int(round(dt * 1e9))
    if abs(step_ns * 1e-9 - dt) > 1e-12:
        raise ValueError(f'puma_sim.rate_hz must give a whole number of nanoseconds per step, '
                         f'got {sim_p["rate_hz"]} Hz')
    for key, rate in (('learner.update_rate_hz', learn_p['update_rate_hz']),
                      ('learner.diagnostics_rate_hz', learn_p['diagnostics_rate_hz']),
                      ('controller.reference_rate_hz', ctrl_p['reference_rate_hz'])):
        period_ns = int(round(1e9 / rate))
        if key != 'learner.diagnostics_rate_hz' and period_ns % step_ns:
            divisors = [sim_p['rate_hz'] / k for k in range(1, 21)
                        if abs(round(sim_p['rate_hz'] / k) - sim_p['rate_hz'] / k) < 1e-9]
            raise ValueError(
                f'{key} = {rate} Hz must divide the plant rate puma_sim.rate_hz = '
                f'{sim_p["rate_hz"]} Hz (a whole number of steps per tick), e.g. '
                f'{[round(d, 6) for d in divisors[:8]]}')
    model = build_model(default_puma560())  # kinematics of the trajectory
    trajectory = desired_trajectory(ctrl_p, model, dt)
    plant = build_plant(sim_p, trajectory)

    ctrl_apriori = controller_a_priori_model(ctrl_p)
    ct = ctrl_p['control'] == 'computed_torque'
    controller = ControllerComponent(
        trajectory, names, ctrl_p['control'],
        kp=ctrl_p['ct_kp'] if ct else ctrl_p['kp'], kd=ctrl_p['ct_kd'] if ct else ctrl_p['kd'],
        effort_limits=ctrl_p['effort_limits'], dt=dt,
        reference_period=1.0 / ctrl_p['reference_rate_hz'], a_priori_model=ctrl_apriori)

    prior = learner_prior(config)
    learner_component = build_learner_component(learn_p, prior, report_timing=False)
    runner = Runner([plant, controller, learner_component],
                    step_ns=int(round(dt * 1e9)), recorder=recorder)
    return ClosedLoop(runner, plant, controller, learner_component, trajectory, names)


def a_priori_error_table(config: Config) -> np.ndarray:
    """Relative errors (m, I, B, Tc+, Tc−) per link of the learner's a-priori model, (6, 5)."""
    true_params = default_puma560()
    p = config['learner']
    wrong = perturbed_parameters(true_params, seed=p['model_seed'], rel_error=p['model_error'])
    rows = []
    for a, b in zip(true_params.links, wrong.links, strict=True):
        def rel(x: float, y: float) -> float:
            return float(y / x - 1.0) if x else 0.0
        rows.append([rel(a.mass, b.mass), rel(float(np.trace(a.inertia)),
                     float(np.trace(b.inertia))), rel(a.viscous, b.viscous),
                     rel(a.coulomb_pos, b.coulomb_pos), rel(a.coulomb_neg, b.coulomb_neg)])
    return np.array(rows)
