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
The realistic-world targets: how much better than the rigid-body model alone is the SOGP.

``invdyn reproduce --only targets`` runs, for every seed, in the **realistic** world with the
full a-priori model (10 % error) as prior and for both control laws (computed torque and
PD + feedforward):

* the model alone (``learner.learner = none``), SOGP (the defaults: with the realistic world's
  adaptive prior, ``learner.prior_adaptation = rls``) and, as a baseline, the identified prior
  alone (``learner.learner = rls``, no GP), ``TARGET_SECONDS`` (96 s = 15 cycles of the
  asterisk), then a held-out motion with learning off;
* SOGP and the identified prior alone with the gravity-only prior under computed torque for
  ``GRAVITY_SECONDS`` (150 s of further learning after the first cycle);

and SOGP in the **ideal** world (computed torque, full prior, 96 s) for the no-regression check.
:func:`evaluate_targets` compares them with the targets below; each row of its result names the
measured value, the threshold and whether it passed.

Targets (each a row of the result):

* trained SOGP ≥ 2× better than the model alone: median over seeds of model / SOGP, last-cycle
  average RMS;
* no joint worse than the model alone by > 10 %: max over joints of SOGP / model, per-joint
  means over seeds;
* held-out motion ≥ 1.25× better than the model alone: median over seeds of model / SOGP;
* gravity prior after 150 s no worse than the full model alone: median over seeds of
  SOGP(gravity) / model(full) ≤ 1;
* ideal world, no regression beyond 0.02°: mean over seeds of SOGP's last-cycle average.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
import math
from typing import Any

import numpy as np

__all__ = ['CONTROLS', 'evaluate_targets', 'target_specs', 'targets_markdown']

TARGET_SECONDS = 96.0
GRAVITY_SECONDS = 150.0
CONTROLS = {'ct': 'computed_torque', 'pdff': 'pd_feedforward'}
CONTROL_LABELS = {'ct': 'computed torque', 'pdff': 'PD + feedforward'}
THRESHOLDS = {'ratio': 2.0, 'worst_joint': 1.10, 'heldout_ratio': 1.25,
              'gravity_ratio': 1.0, 'ideal_deg': 0.02}


def _cycles(seconds: float, period: float) -> int:
    return max(2, math.ceil(seconds / period - 1e-9))


def target_specs(seeds: Sequence[int], period: float, quick: bool = False) -> list[Any]:
    """
    Return the runs of the targets part (see the module docstring) for ``seeds``.

    Parameters
    ----------
    seeds
        Seeds of model error, sensor noise and learner (every run of a seed shares it).
    period
        Asterisk period, s.
    quick
        Smoke version: 2 cycles per run, 2 s held-out.

    """
    from sim_node.reproduce import (
        cycles_for,
        GP_RATE_HZ,
        HELDOUT_S,
        QUICK_CYCLES,
        QUICK_HELDOUT_S,
        RunSpec,
    )

    n_main = QUICK_CYCLES if quick else _cycles(TARGET_SECONDS, period)
    n_grav = QUICK_CYCLES if quick else cycles_for(GRAVITY_SECONDS, period)
    heldout = QUICK_HELDOUT_S if quick else HELDOUT_S
    specs = []
    for seed in seeds:
        common = ['invdyn.record=false', 'invdyn.plots=false', 'invdyn.progress=false',
                  f'learner.model_seed={seed}', f'controller.model_seed={seed}',
                  f'puma_sim.seed={seed}', f'learner.update_rate_hz={GP_RATE_HZ}']
        for short, law in CONTROLS.items():
            for learner in ('none', 'sogp', 'rls'):
                specs.append(RunSpec(
                    f'targets_{short}_{learner}_full', short, 'full', n_main,
                    tuple(common + [f'controller.control={law}', f'learner.learner={learner}',
                                    'learner.prior=full']), 'realistic', seed, heldout))
        for learner in ('sogp', 'rls'):
            specs.append(RunSpec(
                f'targets_ct_{learner}_gravity', 'ct', 'gravity', n_grav,
                tuple(common + ['controller.control=computed_torque', f'learner.learner={learner}',
                                'learner.prior=gravity']), 'realistic', seed, 0.0))
        specs.append(RunSpec(
            'targets_ct_sogp_full', 'ct', 'full', n_main,
            tuple(common + ['controller.control=computed_torque', 'learner.learner=sogp',
                            'learner.prior=full']), 'ideal', seed, 0.0))
    return specs


def _last(results: Mapping[str, Any], world: str, seed: int, name: str) -> np.ndarray:
    """Last-cycle RMS per joint (6,) deg of one run."""
    return np.asarray(results[f'{world}/seed{seed}/{name}']['per_cycle'], dtype=float)[-1]


def _heldout(results: Mapping[str, Any], seed: int, name: str) -> np.ndarray:
    return np.asarray(results[f'realistic/seed{seed}/{name}']['heldout_rms'], dtype=float)


def _row(name: str, measured: float, threshold: float, higher_is_better: bool,
         per_seed: Sequence[float] | None, note: str) -> dict[str, Any]:
    passed = measured >= threshold if higher_is_better else measured <= threshold
    return {'target': name, 'measured': float(measured), 'threshold': float(threshold),
            'comparison': '>=' if higher_is_better else '<=', 'passed': bool(passed),
            'per_seed': None if per_seed is None else [float(v) for v in per_seed],
            'note': note}


def evaluate_targets(results: Mapping[str, Any], seeds: Sequence[int],
                     quick: bool = False) -> dict[str, Any]:
    """
    Compare the targets runs with the thresholds.

    Parameters
    ----------
    results
        :func:`sim_node.reproduce.run_spec` results by run key (``world/seedN/name``).
    seeds
        The seeds the runs were made with.
    quick
        Whether the runs were the smoke version (the thresholds are then not meaningful).

    Returns
    -------
    ``rows`` (one per target: measured, threshold, passed, per-seed values), ``per_joint``
    (mean over seeds of the last-cycle RMS per joint, deg, per control law and learner), and
    ``quick``.

    """
    rows = []
    per_joint: dict[str, Any] = {}
    for short in CONTROLS:
        model = np.array([_last(results, 'realistic', s, f'targets_{short}_none_full')
                          for s in seeds])
        sogp = np.array([_last(results, 'realistic', s, f'targets_{short}_sogp_full')
                         for s in seeds])
        ratio = model.mean(axis=1) / sogp.mean(axis=1)
        label = CONTROL_LABELS[short]
        rows.append(_row(f'{label}: model alone / trained SOGP (last cycle, avg)',
                         float(np.median(ratio)), THRESHOLDS['ratio'], True, ratio,
                         'median over seeds; aim 3'))
        worst = sogp.mean(axis=0) / model.mean(axis=0)
        rows.append(_row(f'{label}: worst joint SOGP / model alone',
                         float(worst.max()), THRESHOLDS['worst_joint'], False, None,
                         f'joint_{int(np.argmax(worst)) + 1}; per-joint means over seeds'))
        h_model = np.array([_heldout(results, s, f'targets_{short}_none_full') for s in seeds])
        h_sogp = np.array([_heldout(results, s, f'targets_{short}_sogp_full') for s in seeds])
        h_ratio = h_model.mean(axis=1) / h_sogp.mean(axis=1)
        rows.append(_row(f'{label}: held-out, model alone / trained SOGP',
                         float(np.median(h_ratio)), THRESHOLDS['heldout_ratio'], True, h_ratio,
                         'median over seeds; learning off'))
        per_joint[short] = {'model': model.mean(axis=0).tolist(),
                            'sogp': sogp.mean(axis=0).tolist(),
                            'model_heldout': h_model.mean(axis=0).tolist(),
                            'sogp_heldout': h_sogp.mean(axis=0).tolist()}
        key = f'targets_{short}_rls_full'
        if all(f'realistic/seed{s}/{key}' in results for s in seeds):  # baseline, no target
            rls = np.array([_last(results, 'realistic', s, key) for s in seeds])
            h_rls = np.array([_heldout(results, s, key) for s in seeds])
            r_rls = model.mean(axis=1) / rls.mean(axis=1)
            rows.append(_row(f'{label}: baseline, model alone / identified prior alone',
                             float(np.median(r_rls)), THRESHOLDS['ratio'], True, r_rls,
                             'median over seeds; no GP; not a target'))
            hr_rls = h_model.mean(axis=1) / h_rls.mean(axis=1)
            rows.append(_row(f'{label}: baseline, held-out, model alone / identified prior alone',
                             float(np.median(hr_rls)), THRESHOLDS['heldout_ratio'], True, hr_rls,
                             'median over seeds; no GP; not a target'))
            per_joint[short]['rls'] = rls.mean(axis=0).tolist()
            per_joint[short]['rls_heldout'] = h_rls.mean(axis=0).tolist()
    grav = np.array([_last(results, 'realistic', s, 'targets_ct_sogp_gravity') for s in seeds])
    model_ct = np.array([_last(results, 'realistic', s, 'targets_ct_none_full')
                         for s in seeds])
    g_ratio = grav.mean(axis=1) / model_ct.mean(axis=1)
    rows.append(_row('computed torque: SOGP gravity prior (150 s) / full model alone',
                     float(np.median(g_ratio)), THRESHOLDS['gravity_ratio'], False, g_ratio,
                     'median over seeds'))
    ideal = np.array([_last(results, 'ideal', s, 'targets_ct_sogp_full') for s in seeds])
    rows.append(_row('ideal world: trained SOGP, computed torque (deg)',
                     float(ideal.mean()), THRESHOLDS['ideal_deg'], False, ideal.mean(axis=1),
                     'mean over seeds of the last-cycle average'))
    per_joint['gravity_sogp'] = grav.mean(axis=0).tolist()
    if all(f'realistic/seed{s}/targets_ct_rls_gravity' in results for s in seeds):
        g_rls = np.array([_last(results, 'realistic', s, 'targets_ct_rls_gravity')
                          for s in seeds])
        gr = g_rls.mean(axis=1) / model_ct.mean(axis=1)
        rows.append(_row('computed torque: baseline, identified gravity prior alone (150 s) / '
                         'full model alone', float(np.median(gr)), THRESHOLDS['gravity_ratio'],
                         False, gr, 'median over seeds; no GP; not a target'))
        per_joint['gravity_rls'] = g_rls.mean(axis=0).tolist()
    per_joint['ideal_sogp'] = ideal.mean(axis=0).tolist()
    return {'rows': rows, 'per_joint': per_joint, 'seeds': [int(s) for s in seeds],
            'quick': bool(quick), 'world': 'realistic'}


def targets_markdown(report: Mapping[str, Any]) -> str:
    """Markdown table of :func:`evaluate_targets`' rows and the per-joint means."""
    seeds = ', '.join(str(s) for s in report['seeds'])
    lines = ['# Realistic-world targets' + (' (--quick: thresholds not meaningful)'
                                            if report['quick'] else ''), '',
             f'Realistic world, full prior with 10 % error unless named, seeds {seeds}.', '',
             '| target | measured | threshold | passed | per seed |', '|---|---|---|---|---|']
    for r in report['rows']:
        per = '' if r['per_seed'] is None else ', '.join(f'{v:.3g}' for v in r['per_seed'])
        lines.append(f"| {r['target']} ({r['note']}) | {r['measured']:.3g} | "
                     f"{r['comparison']} {r['threshold']:.3g} | "
                     f"{'yes' if r['passed'] else '**no**'} | {per} |")
    lines += ['', '| last-cycle RMS, mean over seeds (deg) | ' +
              ' | '.join(f'J{j + 1}' for j in range(6)) + ' | Avg |', '|---' * 8 + '|']
    pj = report['per_joint']
    for short in CONTROLS:
        for key, what in (('model', 'model alone'), ('sogp', 'trained SOGP'),
                          ('rls', 'identified prior alone'),
                          ('model_heldout', 'model alone, held-out'),
                          ('sogp_heldout', 'trained SOGP, held-out'),
                          ('rls_heldout', 'identified prior alone, held-out')):
            if key not in pj[short]:
                continue
            vals = pj[short][key]
            lines.append(f'| {CONTROL_LABELS[short]}: {what} | ' +
                         ' | '.join(f'{v:.3f}' for v in vals) + f' | {np.mean(vals):.3f} |')
    for key, what in (('gravity_sogp', 'computed torque: SOGP, gravity prior, 150 s'),
                      ('gravity_rls', 'computed torque: identified gravity prior alone, 150 s'),
                      ('ideal_sogp', 'ideal world, computed torque: trained SOGP')):
        if key not in pj:
            continue
        vals = pj[key]
        lines.append(f'| {what} | ' + ' | '.join(f'{v:.3f}' for v in vals) +
                     f' | {np.mean(vals):.3f} |')
    return '\n'.join(lines) + '\n'
