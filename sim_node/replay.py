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
Train the learner offline from a recorded ROS 2 MCAP log and report its prediction error.

``replay`` reads a ``sensor_msgs/JointState`` topic (``/joint_states`` by default, and
``/reference`` when present) from any ROS 2 MCAP file or rosbag2 directory, ours or one recorded
with ``ros2 bag record`` on any robot (joints are mapped by name, in any order; ``joints``
chooses and orders a subset), and drives a :class:`LearnerComponent` in log order exactly as the
runner does: per 1 ms step the runner delivers ``/joint_states(t)``, then ``/reference(t)``,
then runs the learner tick at ``t``; so before a message with log time ``m`` is delivered every
pending tick ``T < m`` runs (ticks at the multiples of the learner period, from the first one
at or after the first message, a ``/reference`` included), and after the last message the
remaining ticks ``T <= last`` run. Replaying the runner's own ``run.mcap`` with its
embedded config therefore gives the runner's learner bit for bit (same samples, same model,
same ``/feedforward``).

Configuration: ``--config`` (a params YAML), else the config the runner stored in the MCAP
(``custom_data['invdyn.config']`` of the rosbag2 metadata), else the defaults; ``--set``
overrides apply last. The prior: ``prior='none'`` learns from scratch on the log's joints;
``urdf=`` the robot's URDF (its joints looked up in the log by name); else, for a log that
carries the runner's config (or with ``prior_from='simulation'``), the runner's perturbed
a-priori Puma model (same ``model_seed``, ``model_error``, friction); otherwise the URDF prior
of the ``learner`` node (``urdf_path``, default the shipped ``puma560_apriori.urdf``).

The error report compares, at every learner tick, the torque predicted for the sample about to
be learned (before learning it: the prequential, online error) with the recorded effort, and
also the final model's and the prior's predictions over all samples: RMS (N·m) and nMSE per
joint, and per 1 s window; the last 20 % of the samples are also predicted by a copy of the
learner frozen before them, next to the prior alone (held-out). ``write_outputs`` writes
``replay.json`` (keys in docs/replay.md), ``replay.png`` and the model (.npz) that the
``learner`` node loads with ``model_path``.

Example::

    result = replay('runs/latest/run.mcap')
    report = write_outputs(result, 'runs/replay')      # replay.json, replay.png, model.npz
"""

from __future__ import annotations

from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

from inverse_dynamics_learner import learner_setup, params
from inverse_dynamics_learner.learner_component import LearnerComponent
from inverse_dynamics_learner.recording import read_messages, ReadStats, summarize
import numpy as np
from sim_node import scenario
from sim_node.json_files import write_json

JOINT_STATES = '/joint_states'
REFERENCE = '/reference'
CONFIG_KEY = 'invdyn.config'
PRIOR_SOURCES = ('auto', 'simulation', 'urdf')
PRIORS = ('full', 'gravity', 'none')
JOINT_STATE_TYPE = 'sensor_msgs/msg/JointState'
#: The last fifth of the samples is also predicted by the model frozen before it.
HOLDOUT_FRACTION = 0.2
_NS = 1_000_000_000


@dataclass
class ReplayResult:
    """
    What a replay produced.

    ``times_s`` (M,) tick times (s since the first message) of the M learned samples;
    ``inputs`` (M, 3n) = [q, qd, qdd] (rad, rad/s, rad/s²) and ``efforts`` (M, n) N·m of those
    samples; ``online_prediction`` (M, n) N·m the prediction for each sample just before it was
    learned; ``feedforward`` the (tick time ns, /feedforward message) pairs produced.
    """

    component: LearnerComponent
    config: params.Config
    config_source: str
    prior_source: str
    log_path: str
    times_s: np.ndarray
    inputs: np.ndarray
    efforts: np.ndarray
    online_prediction: np.ndarray
    feedforward: list[tuple[int, Any]] = field(default_factory=list)
    message_counts: dict[str, int] = field(default_factory=dict)
    start_ns: int = 0
    end_ns: int = 0
    topic: str = JOINT_STATES
    log_joint_names: list[str] = field(default_factory=list)
    reading: dict[str, Any] = field(default_factory=dict)
    learner_params: dict[str, Any] = field(default_factory=dict)
    prior: Any = None
    tick_log: list[int] = field(default_factory=list)
    heldout: dict[str, Any] | None = None


def embedded_config(path: str | PathLike[str]) -> str | None:
    """Return the params YAML the runner stored in the MCAP's rosbag2 metadata, or None."""
    from ruamel.yaml import YAML

    p = Path(path)
    files = sorted(p.glob('*.mcap')) if p.is_dir() else [p]
    for file in files:
        try:
            meta = summarize(file).metadata.get('rosbag2', {})
        except ValueError:  # no summary (interrupted recording): no metadata either
            continue
        text = meta.get('serialized_metadata')
        if not text:
            continue
        custom = (YAML(typ='safe', pure=True).load(text) or {}).get('custom_data') or {}
        if CONFIG_KEY in custom:
            value = str(custom[CONFIG_KEY])
            if '\n' not in value:  # newlines written unescaped in "...": YAML folded them
                value = _raw_double_quoted(text, CONFIG_KEY) or value
            return value
    return None


def _raw_double_quoted(text: str, key: str) -> str | None:
    """Return the double-quoted value of ``key`` in YAML ``text`` with its line breaks kept."""
    start = text.find(f'{key}: "')
    if start < 0:
        return None
    i = start + len(key) + 3
    out = []
    escapes = {'n': '\n', 't': '\t', '"': '"', '\\': '\\', '/': '/'}
    while i < len(text):
        c = text[i]
        if c == '\\' and i + 1 < len(text):
            out.append(escapes.get(text[i + 1], text[i + 1]))
            i += 2
            continue
        if c == '"':
            return ''.join(out)
        out.append(c)
        i += 1
    return None


def replay_config(path: str | PathLike[str], config_path: str | None = None,
                  overrides: list[str] | tuple[str, ...] = ()) -> tuple[params.Config, str]:
    """Return (config, source) with source 'file' (``config_path``), 'mcap' or 'defaults'."""
    if config_path:
        config, source = params.load_config(config_path, scenario.SCHEMAS), 'file'
    else:
        text = embedded_config(path)
        if text is not None:
            source = 'mcap'
            config = params.parse_config(text, scenario.SCHEMAS, f'{path} ({CONFIG_KEY})')
        else:
            config, source = params.load_config(None, scenario.SCHEMAS), 'defaults'
    if overrides:
        config = params.apply_overrides(config, list(overrides))
    return config, source


def simulation_prior(config: params.Config) -> Any:
    """Return the runner's prior: the perturbed a-priori Puma model of ``build_closed_loop``."""
    return scenario.learner_prior(config)


def _urdf_joint_names(urdf: str | PathLike[str]) -> list[str]:
    """Return the joint names of a URDF in pinocchio's model order (ValueError if unusable)."""
    import pinocchio as pin

    path = Path(urdf)
    if not path.is_file():
        raise ValueError(f'--urdf must name an existing URDF file, got {str(urdf)!r}')
    try:
        model = pin.buildModelFromUrdf(str(path))
    except Exception as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ValueError(f'--urdf {path}: not a URDF pinocchio can read ({first})') from None
    return list(model.names)[1:]


def _learner_params(config: params.Config, names: list[str], prior: str | None,
                    urdf: str | PathLike[str] | None) -> dict[str, Any]:
    """Return the ``learner`` parameters with the joints, prior and URDF of this replay."""
    from inverse_dynamics_learner.learner_config import LEARNER_SCHEMA

    learn_p = dict(config['learner'])
    if prior is not None:
        learn_p['prior'] = prior
    if urdf is not None:
        learn_p['urdf_path'] = str(urdf)
    learn_p['joint_names'] = list(names)
    armature = list(learn_p['prior_armature'])
    if armature and len(armature) != len(names):
        if armature == list(LEARNER_SCHEMA.defaults()['prior_armature']):
            learn_p['prior_armature'] = []  # the Puma's motor inertias: not for this robot
        else:
            raise ValueError(f'learner.prior_armature must list {len(names)} values (one per '
                             f'joint {names}) or be [], got {len(armature)}')
    return learn_p


def _choose_joints(topic: str, log_names: list[str], config: params.Config,
                   joints: list[str] | None, prior: str | None,
                   urdf: str | PathLike[str] | None) -> list[str]:
    """Return the learner's joint names (learner order) for a log with joints ``log_names``."""
    if len(set(log_names)) != len(log_names):
        raise ValueError(f'{topic}: duplicate joint names in the log: {log_names}')
    if joints is not None:
        joints = list(joints)
        if not joints or len(set(joints)) != len(joints) or not all(joints):
            raise ValueError(f'--joints must be distinct non-empty joint names, got {joints}')
    if urdf is not None:
        names = _urdf_joint_names(urdf)
        if joints is not None and sorted(joints) != sorted(names):
            raise ValueError(f'--joints {joints} must list the joints of {urdf} ({names}); the '
                             "learner uses them in the URDF's order")
        where = f'the joints of {urdf}'
    elif joints is not None:
        names, where = joints, '--joints'
    elif prior == 'none':
        names, where = list(log_names), 'the log'
    else:
        names, where = list(config['learner']['joint_names']), 'learner.joint_names'
    missing = [n for n in names if n not in log_names]
    if missing:
        hint = '' if urdf is not None or prior == 'none' else \
            "; learn on the log's own joints with --prior none or --urdf ROBOT.urdf, " \
            'or choose some with --joints'
        raise ValueError(f'{topic}: joints {missing} ({where}) are not in the log, whose '
                         f'joints are {log_names}{hint}')
    return names


def _select(msg: Any, names: list[str]) -> Any:
    """Return a JointState with only the joints ``names``, in that order (empty fields kept)."""
    from inverse_dynamics_learner import ros_messages as rm

    index = {n: i for i, n in enumerate(msg.name)}
    try:
        idx = np.array([index[n] for n in names], dtype=np.int64)
    except KeyError:
        return msg  # a message without these joints: the component rejects it (counted)

    def pick(values: Any) -> np.ndarray:
        arr = np.asarray(values, dtype=float)
        return arr[idx] if len(arr) == len(msg.name) else arr

    return rm.joint_state(rm.time_to_ns(msg.header.stamp), list(names), pick(msg.position),
                          pick(msg.velocity), pick(msg.effort))


def _not_found(path: Any, topic: str, stats: ReadStats) -> ValueError:
    from inverse_dynamics_learner.ros_messages import JOINT_STATE

    found = stats.topics_of_type(JOINT_STATE)
    listed = ', '.join(f'{t} ({n} messages)' for t, n in found.items()) or 'none'
    others = [t for t in sorted(stats.topics) if t not in found]
    shown = ', '.join(others[:12]) + (f', ... ({len(others)} in all)' if len(others) > 12 else '')
    more = f'; other topics: {shown}' if others else '' if found else '; the log has no topics'
    return ValueError(f'{path}: no {topic} messages to learn from; sensor_msgs/msg/JointState '
                      f'topics in the log: {listed}{more} (choose one with --topic)')


def replay(path: str | PathLike[str], config: params.Config | None = None,
           config_source: str = 'given', prior_from: str = 'auto', *,
           topic: str = JOINT_STATES, joints: list[str] | None = None,
           prior: str | None = None, urdf: str | PathLike[str] | None = None,
           holdout_fraction: float = HOLDOUT_FRACTION) -> ReplayResult:
    """
    Train a learner on the log at ``path`` in log order; return the result with its errors.

    ``config`` defaults to :func:`replay_config` (MCAP's own, else defaults). ``prior_from``:
    'simulation' (the runner's a-priori Puma model), 'urdf' (``learner.urdf_path``, default
    the package's a-priori Puma URDF) or 'auto' (simulation for a runner log, else URDF).
    ``topic``: the ``sensor_msgs/JointState`` topic to learn from (position rad, velocity
    rad/s, effort N·m). ``joints``: learn these joints only, in this order (default
    ``learner.joint_names``, or the log's joints with ``prior='none'``). ``prior``: 'full',
    'gravity' or 'none' (default ``learner.prior``). ``urdf``: the robot's URDF for the prior;
    its joints are looked up in the log by name. ``holdout_fraction`` of the samples (the last
    ones; 0 for none) are also predicted by the model frozen before them (see
    :func:`heldout_report`). Raises ValueError when the log has no usable ``topic``.
    """
    if prior_from not in PRIOR_SOURCES:
        raise ValueError(f'prior_from must be one of {PRIOR_SOURCES}, got {prior_from!r}')
    if prior is not None and prior not in PRIORS:
        raise ValueError(f'prior must be one of {PRIORS}, got {prior!r}')
    if not 0 <= holdout_fraction < 1:
        raise ValueError(f'holdout_fraction must be in [0, 1), got {holdout_fraction!r}')
    if not isinstance(topic, str) or not topic:
        raise ValueError(f'topic must be a topic name such as {JOINT_STATES!r}, got {topic!r}')
    if config is None:
        config, config_source = replay_config(path)
    if prior_from == 'auto':
        custom = urdf is not None or prior == 'none' or joints is not None
        prior_from = 'simulation' if config_source == 'mcap' and not custom else 'urdf'
    stats = ReadStats()
    state: dict[str, Any] = {}
    times: list[int] = []
    inputs: list[np.ndarray] = []
    efforts: list[np.ndarray] = []
    predicted: list[np.ndarray] = []
    tick_log: list[int] = []
    feedforward: list[tuple[int, Any]] = []
    counts = {topic: 0, REFERENCE: 0}

    def setup(msg: Any) -> None:
        log_names = [str(n) for n in msg.name]
        if not log_names:
            raise ValueError(f'{topic}: its JointState messages carry no joint names; replay '
                             'maps joints by name')
        if len(msg.effort) == 0:
            raise ValueError(f'{topic}: its JointState messages carry no effort (empty effort '
                             'array); replay learns from the measured joint torques in effort')
        names = _choose_joints(topic, log_names, config, joints, prior, urdf)
        learn_p = _learner_params(config, names, prior, urdf)
        if prior_from == 'simulation':
            if names != list(config['learner']['joint_names']):
                raise ValueError(f'the simulation prior is the Puma 560 of the runner: it needs '
                                 f"joints {config['learner']['joint_names']}, got {names}")
            the_prior = simulation_prior(config)
        else:
            the_prior = learner_setup.urdf_prior(learn_p, learner_setup.SOURCE_APRIORI_URDF)
        state.update(lc=learner_setup.build_learner_component(learn_p, the_prior),
                     learn_p=learn_p, prior=the_prior, log_names=log_names,
                     select=None if sorted(names) == sorted(log_names) else names)

    def tick(t_ns: int) -> None:
        lc = state['lc']
        sample = lc.estimator.estimate()
        before = lc.samples_learned
        pred = None if sample is None else lc.learner.predict(sample.q, sample.qd, sample.qdd)[0]
        for out_topic, msg in lc.update(t_ns):
            if out_topic == '/feedforward':
                feedforward.append((t_ns, msg))
        if lc.samples_learned > before:
            tick_log.append(len(times))
            times.append(t_ns)
            inputs.append(np.concatenate([sample.q, sample.qd, sample.qdd]))
            efforts.append(sample.tau)
            predicted.append(np.asarray(pred, dtype=float).reshape(lc.n_joints))
        else:
            tick_log.append(-1)

    next_tick: int | None = None
    start = last = 0
    early: list[Any] = []  # /reference records before the first joint state (names unknown)

    def handle(rec: Any) -> None:
        nonlocal next_tick, start, last
        m = rec.log_time_ns
        lc = state['lc']
        if next_tick is None:
            start = m
            next_tick = -(-m // lc.period_ns) * lc.period_ns  # first multiple >= m
        while next_tick < m:
            tick(next_tick)
            next_tick += lc.period_ns
        if rec.topic == topic:
            lc.receive(JOINT_STATES, rec.msg if state['select'] is None
                       else _select(rec.msg, state['select']))
        else:
            lc.receive(REFERENCE, rec.msg)
        counts[rec.topic] += 1
        last = m

    for rec in read_messages(path, [topic, REFERENCE], stats=stats):
        if rec.topic == topic and rec.typename != JOINT_STATE_TYPE:
            raise ValueError(f'{topic} carries {rec.typename}, not {JOINT_STATE_TYPE}; choose '
                             f'a JointState topic with --topic')
        if not state:
            if rec.topic != topic:
                early.append(rec)  # answered once the joint names are known
                continue
            setup(rec.msg)
            for old in early:
                handle(old)
            early.clear()
        handle(rec)
    if next_tick is None or counts[topic] == 0:
        raise _not_found(path, topic, stats)
    lc = state['lc']
    while next_tick <= last:
        tick(next_tick)
        next_tick += lc.period_ns
    if not times:
        rejected = dict(lc.rejected.items())
        raise ValueError(f'{path}: no usable samples in {counts[topic]} '
                         f'{topic} messages (rejected: {rejected}); check that they '
                         f'carry position, velocity and effort for joints {lc.joint_names}')
    result = ReplayResult(
        component=lc, config=config, config_source=config_source,
        prior_source='none' if state['learn_p']['prior'] == 'none' else prior_from,
        log_path=str(path), times_s=(np.array(times, dtype=np.int64) - start) / _NS,
        inputs=np.vstack(inputs), efforts=np.vstack(efforts),
        online_prediction=np.vstack(predicted), feedforward=feedforward,
        message_counts=counts, start_ns=start, end_ns=last, topic=topic,
        log_joint_names=state['log_names'], reading=stats.to_dict(),
        learner_params=state['learn_p'], prior=state['prior'], tick_log=tick_log)
    if holdout_fraction > 0:
        result.heldout = heldout_predictions(result, holdout_fraction)
    return result


def heldout_predictions(result: ReplayResult, fraction: float = HOLDOUT_FRACTION
                        ) -> dict[str, Any] | None:
    """
    Predict the last ``fraction`` of the samples with the model frozen before them.

    A fresh learner (same parameters, prior and seed) is driven through the same observe/tick
    sequence as the replay up to the first held-out sample, then frozen (no more samples, no
    optimiser steps) and asked for the held-out samples. Returns {'start_index', 'prediction'
    (K, n) N·m, 'prior' (K, n) N·m}, or None when fewer than 2 samples would be held out.
    """
    m = len(result.times_s)
    k = int(round(fraction * m))
    if k < 2 or k >= m:
        return None
    cut = m - k
    learner = learner_setup.build_learner_component(result.learner_params,
                                                    result.prior).learner
    n = result.component.n_joints
    X, Y = result.inputs, result.efforts
    for idx in result.tick_log:
        if idx == cut:
            break
        if idx >= 0:
            learner.observe(X[idx, :n], X[idx, n:2 * n], X[idx, 2 * n:], Y[idx])
        learner.tick()
    test = X[cut:]
    pred = learner.predict(test[:, :n], test[:, n:2 * n], test[:, 2 * n:])[0]
    return {'start_index': cut, 'prediction': np.asarray(pred, dtype=float).reshape(k, n),
            'prior': _prior_prediction(result.component.learner, test, n)}


def _prior_prediction(learner: Any, X: np.ndarray, n: int) -> np.ndarray | None:
    """Torques (N, n) of the prior the user gave (an identified prior: at its a-priori theta0)."""
    prior = getattr(learner, 'prior', None)
    if prior is None:
        return None
    if getattr(prior, 'adaptive', False):
        return np.asarray(prior.torques(X, prior.theta0), dtype=float).reshape(len(X), n)
    return np.asarray(prior(X), dtype=float).reshape(len(X), n)


def _rms(err: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(err**2, axis=0))


def nmse(pred: np.ndarray, target: np.ndarray, variance: np.ndarray | None = None) -> list[Any]:
    """
    Return the normalised MSE per joint: mean((pred − target)²) / var(target), (n,) list.

    ``variance`` (n,) N²·m² defaults to the variance of ``target`` (M, n) over its rows; a
    joint whose variance is 0 gives None. 1.0 is the error of predicting the mean torque.
    """
    var = np.var(target, axis=0) if variance is None else np.asarray(variance, dtype=float)
    mse = np.mean((pred - target)**2, axis=0)
    return [float(e / v) if v > 0 else None for e, v in zip(mse, var, strict=True)]


def windowed_rms(times_s: np.ndarray, err: np.ndarray, window_s: float = 1.0
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Return (window start times (W,) s, RMS (W, n)) of ``err`` (M, n) over windows of 1 s."""
    if not window_s > 0:
        raise ValueError(f'window_s must be > 0 s, got {window_s!r}')
    idx = np.floor(times_s / window_s).astype(np.int64)
    starts, rows = [], []
    for w in np.unique(idx):
        sel = idx == w
        starts.append(w * window_s)
        rows.append(_rms(err[sel]))
    return np.array(starts), np.vstack(rows)


def error_report(result: ReplayResult) -> dict[str, Any]:
    """
    Return the prediction-error report (N·m; nMSE dimensionless), the keys of ``replay.json``.

    Online (prequential: each sample predicted just before it is learned) RMS and nMSE per
    joint, over all samples and per 1 s window (nMSE normalised by the variance of the
    effort over the whole log); the final model and the prior on all samples; the held-out
    block (last samples, model frozen before them) next to the prior alone on them.
    """
    lc = result.component
    n = lc.n_joints
    X, Y = result.inputs, result.efforts
    final = lc.learner.predict(X[:, :n], X[:, n:2 * n], X[:, 2 * n:])[0]
    prior = _prior_prediction(lc.learner, X, n)
    online_err = result.online_prediction - Y
    var = np.var(Y, axis=0)
    w_t, w_rms = windowed_rms(result.times_s, online_err)
    w_nmse = [[float(r**2 / v) if v > 0 else None for r, v in zip(row, var, strict=True)]
              for row in w_rms]
    prior_over_time = None
    if prior is not None:
        prior_over_time = windowed_rms(result.times_s, prior - Y)[1].tolist()
    report: dict[str, Any] = {
        'log': result.log_path,
        'topic': result.topic,
        'config_source': result.config_source,
        'prior_source': result.prior_source,
        'learner': result.config['learner']['learner'],
        'joint_names': lc.joint_names,
        'log_joint_names': list(result.log_joint_names),
        'log_seconds': (result.end_ns - result.start_ns) / _NS,
        'messages': dict(result.message_counts),
        'reading': dict(result.reading),
        'samples_learned': lc.samples_learned,
        'ticks': lc.ticks,
        'feedforward_published': lc.feedforward_published,
        'rejected': {k: int(v) for k, v in sorted(lc.rejected.items())},
        'rms_online_error_Nm': _rms(online_err).tolist(),
        'nmse_online': nmse(result.online_prediction, Y),
        'rms_final_model_error_Nm': _rms(final - Y).tolist(),
        'nmse_final_model': nmse(final, Y),
        'rms_prior_error_Nm': None if prior is None else _rms(prior - Y).tolist(),
        'nmse_prior': None if prior is None else nmse(prior, Y),
        'rms_effort_Nm': _rms(Y).tolist(),
        'online_error_over_time': {'window_s': 1.0, 'start_s': w_t.tolist(),
                                   'rms_Nm': w_rms.tolist(), 'nmse': w_nmse,
                                   'prior_rms_Nm': prior_over_time},
        'heldout': heldout_report(result),
        'learner_diagnostics': lc.diagnostics(),
    }
    return report


def heldout_report(result: ReplayResult) -> dict[str, Any] | None:
    """Return the held-out block of ``replay.json`` (None when there was no held-out set)."""
    held = result.heldout
    if held is None:
        return None
    cut = held['start_index']
    Y = result.efforts[cut:]
    prior = held['prior']
    return {
        'fraction': round(len(Y) / len(result.efforts), 4),
        'samples': len(Y),
        'start_s': float(result.times_s[cut]),
        'rms_model_Nm': _rms(held['prediction'] - Y).tolist(),
        'nmse_model': nmse(held['prediction'], Y),
        'rms_prior_Nm': None if prior is None else _rms(prior - Y).tolist(),
        'nmse_prior': None if prior is None else nmse(prior, Y),
        'rms_effort_Nm': _rms(Y).tolist(),
    }


def _bars(ax: Any, names: list[str], bars: list[tuple[str, Any]], ylabel: str,
          log: bool = False) -> None:
    bars = [(label, v) for label, v in bars if v is not None]
    x = np.arange(len(names))
    width = 0.8 / max(1, len(bars))
    for i, (label, values) in enumerate(bars):
        vals = [np.nan if v is None else v for v in values]
        ax.bar(x + (i - (len(bars) - 1) / 2) * width, vals, width, label=label)
    ax.set_xticks(x, names, fontsize='small')
    ax.set_ylabel(ylabel)
    if log:
        ax.set_yscale('log')
    ax.legend(fontsize='small')


def write_plot(report: dict[str, Any], path: str | PathLike[str]) -> None:
    """Write the error plot (PNG): online nMSE over time, RMS per joint, held-out nMSE."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    names = report['joint_names']
    held = report.get('heldout')
    fig, axes = plt.subplots(3 if held else 2, 1, figsize=(9, 10 if held else 7))
    ax1 = axes[0]
    over = report['online_error_over_time']
    values = np.array([[np.nan if v is None else v for v in row] for row in over['nmse']])
    for j, name in enumerate(names):
        ax1.plot(over['start_s'], values[:, j], label=name)
    ax1.set_xlabel('log time (s)')
    ax1.set_ylabel('online (prequential) nMSE, 1 s windows')
    ax1.set_yscale('log')
    ax1.legend(ncol=4, fontsize='small')
    _bars(axes[1], names, [('prior', report['rms_prior_error_Nm']),
                           ('online (before learning)', report['rms_online_error_Nm']),
                           ('final model', report['rms_final_model_error_Nm'])],
          'RMS error over the log (N·m)')
    if held:
        _bars(axes[2], names, [('prior alone', held['nmse_prior']),
                               ('model frozen before them', held['nmse_model'])],
              f"nMSE on the last {held['samples']} samples (held out)", log=True)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_outputs(result: ReplayResult, out_dir: str | PathLike[str],
                  model_out: str | PathLike[str] | None = None) -> dict[str, Any]:
    """
    Write ``replay.json``, ``replay.png`` and the model to ``out_dir``; return the report.

    The model goes to ``model_out`` (default ``out_dir/model.npz``) when the learner can be
    saved (``model_io.save_learner``: SOGP); otherwise ``report['model']`` says why not.
    """
    from inverse_dynamics_learner.model_io import save_learner

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    report = error_report(result)
    target = Path(model_out) if model_out else out / 'model.npz'
    try:
        report['model'] = str(save_learner(result.component.learner, target))
    except ValueError as exc:
        report['model'] = None
        report['model_not_saved'] = str(exc)
    write_plot(report, out / 'replay.png')
    report['plot'] = str(out / 'replay.png')
    write_json(out / 'replay.json', report)
    return report
