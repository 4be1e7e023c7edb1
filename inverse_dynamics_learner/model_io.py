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
Save and load a whole ``SogpLearner`` as one ``.npz`` file (no pickle, atomic writes).

The file holds every learned array (BVs, α, C, Q, stored targets, hyperparameters, noise, input
scaling, the recent-sample window, the replay buffer (format version 2), counters) as plain numpy
arrays, plus one array ``metadata``:
a numpy unicode string with JSON (format name, ``FORMAT_VERSION``, the constructor settings and
the prior's description).  It is written with ``allow_pickle=False`` semantics (no object arrays)
to a temporary file in the target directory, flushed, fsynced and moved into place with
``os.replace``, so a reader never sees a half-written model.

Loading checks the format name and version and every array's shape; a truncated or corrupt file,
another format version or an inconsistent state raises ValueError.  A rigid-body prior built from a
Pinocchio model or URDF is stored in the metadata and rebuilt; a prior that cannot be serialised
(a user callable, a custom friction function) must be passed again: ``load_learner(path, prior)``.
An adaptive prior (``adaptive_prior.py``) is described in the metadata and its learned state
(serving parameters, information matrix) saved as ``prior_*`` arrays.
Hyperparameter-optimiser runs in progress and rebuilds not yet swapped in are not saved: the
loaded learner serves the saved posterior and starts a new run from its hyperparameters.  A
version-1 file (no replay buffer) loads with an empty buffer, which fills from the next sample.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
import tempfile
from typing import Any
import zipfile

import numpy as np

from .learner import SogpLearner
from .priors import describe_prior, prior_from_description

FORMAT_NAME = 'inverse_dynamics_learner.SogpLearner'
FORMAT_VERSION = 2
#: versions this software reads (1: no replay buffer; loaded with an empty buffer)
READABLE_VERSIONS = (1, 2)


def save_learner(learner: SogpLearner, path: str | os.PathLike[str]) -> Path:
    """Write ``learner`` to ``path`` (.npz) atomically; returns the path written."""
    return write_model(model_snapshot(learner), path)


def model_snapshot(learner: SogpLearner) -> dict[str, np.ndarray]:
    """
    Return the arrays of ``learner``'s model file (copies, with ``metadata``), not written yet.

    The fast part of :func:`save_learner`: a node that shares the learner with a control loop
    takes the snapshot under its lock and writes it with :func:`write_model` outside, so that
    the disk never stalls the loop.
    """
    if not isinstance(learner, SogpLearner):
        raise ValueError(f'learner must be a SogpLearner, got {type(learner).__name__}')
    meta = {
        'format': FORMAT_NAME,
        'format_version': FORMAT_VERSION,
        'config': learner.get_config(),
        'prior': describe_prior(learner.prior),
    }
    arrays = learner.get_state_arrays()
    arrays['metadata'] = np.array(json.dumps(meta))  # numpy unicode scalar array, no pickle
    for name, a in arrays.items():
        if a.dtype == object:
            raise ValueError(f'internal error: array {name!r} would need pickle')
    return arrays


def write_model(arrays: dict[str, np.ndarray], path: str | os.PathLike[str]) -> Path:
    """Write a :func:`model_snapshot` to ``path`` (.npz) atomically; returns the path written."""
    path = Path(path)
    directory = path.parent if str(path.parent) else Path('.')
    fd, tmp = tempfile.mkstemp(prefix=f'.{path.name}.', suffix='.tmp', dir=directory)
    try:
        with os.fdopen(fd, 'wb') as f:
            np.savez(f, **arrays)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def _read(path: Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {name: z[name] for name in z.files}
    except FileNotFoundError:
        raise
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError) as exc:
        raise ValueError(
            f'{path}: not a readable model file (truncated or corrupt): {exc}'
        ) from exc
    if 'metadata' not in arrays:
        raise ValueError(f"{path}: not a model file (no 'metadata' entry)")
    try:
        meta = json.loads(str(arrays.pop('metadata')))
    except json.JSONDecodeError as exc:
        raise ValueError(f'{path}: corrupt metadata: {exc}') from exc
    if not isinstance(meta, dict) or meta.get('format') != FORMAT_NAME:
        raise ValueError(f'{path}: not a {FORMAT_NAME} file')
    if meta.get('format_version') not in READABLE_VERSIONS:
        raise ValueError(
            f'{path}: format version {meta.get("format_version")!r}; this software reads '
            f'versions {READABLE_VERSIONS}'
        )
    return meta, arrays


def _prior_identity(desc: dict[str, Any]) -> tuple[Any, ...]:
    """Return what makes two priors the same model (not object addresses or file paths)."""
    model = desc.get('urdf_text') or desc.get('pinocchio_model')
    return (desc.get('name'), desc.get('mode'), desc.get('n_joints'), model,
            desc.get('armature'), desc.get('friction_kind'), desc.get('friction') is None,
            desc.get('theta0'), desc.get('theta_std'), desc.get('velocity_scale'))


def _prior_label(desc: dict[str, Any]) -> str:
    """Return a short human-readable label of a prior description."""
    source = desc.get('urdf_path') or ('a URDF' if desc.get('urdf_text') else
                                       'a Pinocchio model' if desc.get('pinocchio_model') else '')
    friction = desc.get('friction_kind') or ('custom' if desc.get('friction') else 'none')
    return f'{desc.get("name")!r} ({source}; friction {friction})'


def _adaptive_from(desc: dict[str, Any], base: Any, path: Path, allow_change: bool) -> Any:
    """
    Return the stored adaptive prior when ``base`` is the rigid-body prior it started from.

    A file trained with an adaptive prior (``prior_adaptation: rls``) may be loaded by passing
    the fixed rigid-body prior it was built from: the stored prior is rebuilt from the file (its
    learned state follows) after checking that at zero data it equals ``base`` at random states
    (at rest for a gravity prior), to 1e-9 relative.
    """
    adaptive = prior_from_description(desc)
    n = adaptive.n_joints
    rng = np.random.default_rng(0)
    X = np.hstack([rng.uniform(-2, 2, (4, n)), rng.uniform(-1, 1, (4, 2 * n))])
    if adaptive.mode == 'gravity':
        X[:, n:] = 0.0
    try:
        ref = np.asarray(base(X), dtype=float)
        same = ref.shape == (4, n) and np.allclose(adaptive.torques(X, adaptive.theta0), ref,
                                                   rtol=1e-9, atol=1e-9 * (1 + np.abs(ref).max()))
    except (ValueError, TypeError):
        same = False
    if not same and not allow_change:
        raise ValueError(
            f'prior: {path} was trained against an adaptive prior started from another model '
            f'than the {_prior_label(describe_prior(base))} passed; pass the same prior (or '
            'allow_prior_change=True)')
    return adaptive


def load_learner(path: str | os.PathLike[str], prior: Any = None,
                 allow_prior_change: bool = False) -> SogpLearner:
    """
    Load a learner saved by ``save_learner``; ``prior`` is passed again or rebuilt from the file.

    The model learned the residual on top of the prior it was trained with, so a passed
    ``prior`` must be the same rigid-body model (same mode, robot model, armature and friction
    law) as the stored one, else ValueError naming both, unless ``allow_prior_change`` (the
    residual is then added to a different prior, which is rarely what one wants).

    Raises FileNotFoundError for a missing file and ValueError for a corrupt or truncated file,
    another format version, an inconsistent state, a prior that differs from the stored one, or
    a non-serialisable prior not passed again.
    """
    path = Path(path)
    meta, arrays = _read(path)
    if prior is None:
        prior = prior_from_description(meta['prior'])
    elif not callable(prior):
        raise ValueError('prior must be a callable prior(X (N, 3n)) -> (N, n)')
    elif meta['prior'].get('name') == 'adaptive' and not getattr(prior, 'adaptive', False):
        prior = _adaptive_from(meta['prior'], prior, path, allow_prior_change)
    elif not allow_prior_change:
        stored, given = _prior_identity(meta['prior']), _prior_identity(describe_prior(prior))
        if stored != given:
            raise ValueError(
                f'prior: {path} was trained against the prior {_prior_label(meta["prior"])}, '
                f'but {_prior_label(describe_prior(prior))} was passed; pass the same prior '
                '(or allow_prior_change=True to add the learned residual to another prior)')
    try:
        cfg = dict(meta['config'])
        learner = SogpLearner(
            int(cfg['n_joints']),
            prior,
            kernel=cfg['kernel'],
            max_basis=int(cfg['max_basis']),
            tolerance=float(cfg['tolerance']),
            duplicate_tolerance=float(cfg['duplicate_tolerance']),
            adapt_hyperparameters=bool(cfg['adapt_hyperparameters']),
            window=int(cfg['window']),
            window_stride=int(cfg['window_stride']),
            tick_mode=cfg['tick_mode'],
            adapter_options=cfg['adapter_options'],
            # version-1 files predate the replay buffer: default size, empty buffer
            replay_size=int(cfg.get('replay_size', 3000)),
            rebuild_updates_per_tick=int(cfg.get('rebuild_updates_per_tick', 20)),
            swap_threshold=float(cfg.get('swap_threshold', 0.1)),
            # files written before the stuck-joint rule learned every label
            stuck_velocity=float(cfg.get('stuck_velocity', 0.0)),
            stuck_horizon=float(cfg.get('stuck_horizon', 0.04)),
            prior_refresh_samples=int(cfg.get('prior_refresh_samples', 500)),
            std_guard=float(cfg.get('std_guard', 0.0)),
        )
    except (KeyError, TypeError) as exc:
        raise ValueError(f'{path}: incomplete configuration in metadata: {exc}') from exc
    try:
        learner.set_state_arrays(arrays)
    except ValueError as exc:
        raise ValueError(f'{path}: inconsistent model state: {exc}') from exc
    return learner
