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


"""Tests of the realistic-world targets evaluation (``sim_node.targets``) on synthetic runs."""

from __future__ import annotations

import numpy as np
import pytest
from sim_node import targets

PERIOD = 6.4


def _runs(seeds: list[int], model: float, sogp: float, heldout_gain: float) -> dict:
    """Synthetic run results: constant per-joint RMS, the worst SOGP joint 5 % above the rest."""
    res = {}
    for s in seeds:
        for short in targets.CONTROLS:
            for learner, level in (('none', model), ('sogp', sogp)):
                pc = np.full((3, 6), level * (1 + 0.01 * s))
                if learner == 'sogp':
                    pc[:, 4] *= 1.05
                held = np.full(6, level * (1 if learner == 'none' else heldout_gain))
                res[f'realistic/seed{s}/targets_{short}_{learner}_full'] = {
                    'per_cycle': pc.tolist(), 'heldout_rms': held.tolist()}
        res[f'realistic/seed{s}/targets_ct_sogp_gravity'] = {
            'per_cycle': np.full((3, 6), 0.9 * model * (1 + 0.01 * s)).tolist()}
        res[f'ideal/seed{s}/targets_ct_sogp_full'] = {'per_cycle': np.full((3, 6), 0.01).tolist()}
    return res


def test_specs_cover_seeds_controls_and_worlds() -> None:
    """Per seed: 2 laws x (model, SOGP, prior alone) + 2 gravity + ideal; their configs load."""
    from sim_node.cli import load_run_config
    from sim_node.worlds import override_strings

    specs = targets.target_specs([0, 3], PERIOD)
    assert len(specs) == 18 and len({s.key for s in specs}) == 18
    learners = {s.name: dict(o.split('=', 1) for o in s.overrides)['learner.learner']
                for s in specs}
    assert learners['targets_ct_rls_full'] == learners['targets_ct_rls_gravity'] == 'rls'
    for s in specs:
        cfg = load_run_config(None, override_strings(s.world) + list(s.overrides))
        assert cfg['learner']['model_seed'] == cfg['puma_sim']['seed'] == s.seed
        assert s.n_cycles == (25 if s.prior == 'gravity' else 15)
        assert (s.heldout_seconds > 0) == (s.world == 'realistic' and s.prior == 'full')


def test_evaluate_targets_ratios() -> None:
    """Ratios, worst joint and pass/fail from hand-computed values."""
    seeds = [0, 1, 2]
    report = targets.evaluate_targets(_runs(seeds, 0.5, 0.1, 0.5), seeds)
    rows = {r['target']: r for r in report['rows']}
    ct = rows['computed torque: model alone / trained SOGP (last cycle, avg)']
    expected = 0.5 / (0.1 * (1 + 0.05 / 6))  # seed factors cancel in the ratio
    assert ct['measured'] == pytest.approx(expected)
    assert ct['passed'] and ct['per_seed'] == pytest.approx([expected] * 3)
    worst = rows['computed torque: worst joint SOGP / model alone']
    assert worst['measured'] == pytest.approx(0.2 * 1.05)
    assert 'joint_5' in worst['note'] and worst['passed']
    held = rows['PD + feedforward: held-out, model alone / trained SOGP']
    assert held['measured'] == pytest.approx(0.5 / (0.1 * 0.5)) and held['passed']
    grav = rows['computed torque: SOGP gravity prior (150 s) / full model alone']
    assert grav['measured'] == pytest.approx(0.9) and grav['passed']
    ideal = rows['ideal world: trained SOGP, computed torque (deg)']
    assert ideal['measured'] == pytest.approx(0.01) and ideal['passed']
    md = targets.targets_markdown(report)
    assert '| yes |' in md and '**no**' not in md


def test_evaluate_targets_failures_are_reported() -> None:
    """A learner that only matches the model fails the ratio targets."""
    report = targets.evaluate_targets(_runs([0], 0.5, 0.5, 1.0), [0])
    failed = {r['target'] for r in report['rows'] if not r['passed']}
    assert 'computed torque: model alone / trained SOGP (last cycle, avg)' in failed
    assert 'computed torque: held-out, model alone / trained SOGP' in failed
    assert '**no**' in targets.targets_markdown(report)


def test_baseline_rows_of_the_identified_prior_alone() -> None:
    """With the rls runs present, baseline rows (no target) give model / prior-alone ratios."""
    seeds = [0, 1]
    res = _runs(seeds, 0.5, 0.1, 0.5)
    for s in seeds:
        for short in targets.CONTROLS:
            res[f'realistic/seed{s}/targets_{short}_rls_full'] = {
                'per_cycle': np.full((3, 6), 0.25 * (1 + 0.01 * s)).tolist(),
                'heldout_rms': np.full(6, 0.4).tolist()}
        res[f'realistic/seed{s}/targets_ct_rls_gravity'] = {
            'per_cycle': np.full((3, 6), 0.6 * (1 + 0.01 * s)).tolist()}
    report = targets.evaluate_targets(res, seeds)
    rows = {r['target']: r for r in report['rows']}
    base = rows['computed torque: baseline, model alone / identified prior alone']
    assert base['measured'] == pytest.approx(2.0) and 'not a target' in base['note']
    held = rows['PD + feedforward: baseline, held-out, model alone / identified prior alone']
    assert held['measured'] == pytest.approx(0.5 / 0.4)
    grav = rows['computed torque: baseline, identified gravity prior alone (150 s) / full '
                'model alone']
    assert grav['measured'] == pytest.approx(1.2) and not grav['passed']
    assert 'identified prior alone, held-out' in targets.targets_markdown(report)
    # without them the report has no baseline rows (older result files)
    plain = targets.evaluate_targets(_runs(seeds, 0.5, 0.1, 0.5), seeds)
    assert not any('baseline' in r['target'] for r in plain['rows'])
