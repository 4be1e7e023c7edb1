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
Statistics over seeds for the closed-loop tables: mean ± sd per cell, ratios to the model alone.

A table (see :func:`sim_node.reproduce.build_tables`) is a list of rows with ``controller``,
``phase`` and ``ours`` (6 joint RMS errors + their average, deg).  Runs with different seeds give
tables of the same shape; :func:`aggregate_tables` combines them row by row:

* ``ours`` = mean over seeds, ``ours_sd`` = sample standard deviation (ddof = 1; 0 for one seed),
  ``ours_per_seed`` = the per-seed values;
* ``ratio_to_model`` = per seed, the row's average divided by the average of the model-alone row
  (controller ``ct``) of the same phase and seed; ``ratio_to_model_median`` and ``_mean`` over
  seeds.  A ratio < 1 means better than the rigid-body model alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ['aggregate_tables', 'mean_sd', 'ratio_summary']


def mean_sd(values: Sequence[Sequence[float]] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Mean and sample standard deviation over the first axis.

    Parameters
    ----------
    values
        (S, k): S seeds of k numbers (S >= 1).

    Returns
    -------
    (mean (k,), sd (k,)); sd uses ddof = 1 and is 0 for a single seed.

    """
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 2 or arr.shape[0] < 1:
        raise ValueError(f'values must be (S, k) with S >= 1 seeds, got shape {arr.shape}')
    sd = arr.std(axis=0, ddof=1) if arr.shape[0] > 1 else np.zeros(arr.shape[1])
    return arr.mean(axis=0), sd


def ratio_summary(ratios: Sequence[float]) -> dict[str, float]:
    """Median, mean, min and max of per-seed ratios (each > 0)."""
    r = np.asarray(ratios, dtype=float)
    if r.ndim != 1 or r.size == 0:
        raise ValueError(f'ratios must be a non-empty 1-D sequence, got shape {r.shape}')
    return {'median': float(np.median(r)), 'mean': float(r.mean()), 'min': float(r.min()),
            'max': float(r.max())}


def _model_row(rows: Sequence[dict[str, Any]], phase: str) -> dict[str, Any] | None:
    for r in rows:
        if r['controller'] == 'ct' and r['phase'] == phase:
            return r
    return None


def aggregate_tables(per_seed: Sequence[Sequence[dict[str, Any]]]) -> list[dict[str, Any]]:
    """
    Combine one table per seed (same rows in the same order) into one table with statistics.

    Parameters
    ----------
    per_seed
        S tables; table s row i must have the same ``controller`` and ``phase`` for every s.

    Returns
    -------
    Rows with the keys of the first table's rows (``ours`` replaced by the mean) plus
    ``ours_sd``, ``ours_per_seed`` (S, 7), ``n_seeds`` and, where a model-alone row of the same
    phase exists, ``ratio_to_model`` (S,) and ``ratio_to_model_median``/``_mean``.

    """
    if not per_seed:
        raise ValueError('per_seed must hold at least one table')
    first = per_seed[0]
    for s, table in enumerate(per_seed):
        keys = [(r['controller'], r['phase']) for r in table]
        if keys != [(r['controller'], r['phase']) for r in first]:
            raise ValueError(f'table of seed index {s} has rows {keys}, expected the rows of '
                             f'the first table')
    out = []
    for i, row in enumerate(first):
        values = np.array([table[i]['ours'] for table in per_seed], dtype=float)
        mean, sd = mean_sd(values)
        new = dict(row)
        new.update(ours=mean.tolist(), ours_sd=sd.tolist(), ours_per_seed=values.tolist(),
                   n_seeds=len(per_seed))
        ratios = []
        for table in per_seed:
            model = _model_row(table, row['phase'])
            if model is None:
                break
            ratios.append(float(table[i]['ours'][-1]) / float(model['ours'][-1]))
        else:
            summary = ratio_summary(ratios)
            new.update(ratio_to_model=ratios, ratio_to_model_median=summary['median'],
                       ratio_to_model_mean=summary['mean'])
        out.append(new)
    return out
