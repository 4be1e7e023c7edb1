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
``invdyn reproduce``: rerun the paper's experiments (Tables I and II, Figs. 3–7).

Closed-loop runs (one process each, ``--jobs`` in parallel), all with the same trajectory
(the default asterisk, period 6.4 s), seed, a-priori model (10 % error), inputs x = [q, q̇, q̈]
and the paper's control scheme ``controller.control = computed_torque``
(τ = τ_ff + M̂(q)(Kp·e + Kd·ė), τ_ff = the learner's prediction):

* ``ct``   computed torque with the perturbed rigid-body model (``learner.learner = none``);
* ``lwpr`` LWPR on the residual of the prior, updated at 500 Hz (the paper's 400 Hz is not a
  multiple of the 1 kHz base step the runner needs, so the next feasible rate above it is used);
* ``spgp`` SPGP (M = 35), retrained in batch every ``spgp.retrain_period_samples`` samples;
* ``sogp`` SOGP (35 basis vectors), updated at 100 Hz;

each for the full-knowledge prior (Table I: "Init" = first cycle, final = the last cycle of a run
long enough for 90 s of further learning) and the gravity-only prior (Table II, 150 s).  The
computed-torque baseline does not learn; one run as long as the longest table serves both.

Fig. 7 (:func:`timing_experiment`): every learner, in this one process, is fed the same stream of
simulated inverse-dynamics samples; at each checkpoint (2 000 … 14 000, then 20 000, 50 000,
100 000 points processed) the time of one torque prediction and the amortised time of one update
(SPGP: storing the sample plus its share of the batch retraining, timed at that checkpoint) are
measured, and the update rate each learner can sustain inside a 1 kHz loop is derived.

Outputs in ``--out``: ``tables.md``, ``tables.csv``, ``report.json``, ``fig3_init_full.png``,
``fig4_final_full.png``, ``fig5_init_gravity.png``, ``fig6_final_gravity.png``,
``fig7_timing.png``.  ``--quick`` runs a smoke version (2 cycles per run, SPGP retrained every
400 samples, Fig. 7 to 2 000 points) used by the test suite.
"""

from __future__ import annotations

import argparse
import collections.abc
import concurrent.futures
import csv
import dataclasses
import math
import os
import pathlib
import sys
import time
from typing import Any, TextIO

import numpy as np
from sim_node.json_files import write_json

JOINTS = 6
# Tables I and II of the paper (deg): rows (learner, phase) -> 6 joints + average.
PAPER_TABLES: dict[str, dict[tuple[str, str], list[float]]] = {
    'full': {
        ('lwpr', 'init'): [1.25, 2.26, 1.74, 0.65, 0.75, 0.80, 1.24],
        ('lwpr', 'final'): [0.75, 0.94, 0.82, 0.25, 0.38, 0.45, 0.60],
        ('spgp', 'init'): [1.10, 1.75, 1.55, 0.60, 0.68, 0.75, 1.07],
        ('spgp', 'final'): [0.70, 0.85, 0.78, 0.22, 0.32, 0.45, 0.55],
        ('sogp', 'init'): [1.21, 1.88, 1.60, 0.63, 0.70, 0.82, 1.14],
        ('sogp', 'final'): [0.72, 0.84, 0.80, 0.22, 0.32, 0.47, 0.56],
    },
    'gravity': {
        ('lwpr', 'init'): [2.57, 4.78, 3.62, 0.95, 0.80, 0.75, 2.25],
        ('lwpr', 'final'): [0.80, 0.95, 0.80, 0.22, 0.41, 0.44, 0.60],
        ('spgp', 'init'): [0.48, 6.66, 5.29, 0.05, 0.12, 0.27, 2.15],
        ('spgp', 'final'): [0.75, 0.84, 0.75, 0.25, 0.30, 0.40, 0.55],
        ('sogp', 'init'): [0.50, 6.75, 5.43, 0.10, 0.14, 0.30, 2.20],
        ('sogp', 'final'): [0.77, 0.83, 0.76, 0.25, 0.32, 0.39, 0.55],
    },
}
PRIORS = ('full', 'gravity')
LEARN_SECONDS = {'full': 90.0, 'gravity': 150.0}
CONTROLLERS = ('ct', 'lwpr', 'spgp', 'sogp')
LABELS = {'ct': 'CT (10 % model)', 'lwpr': 'LWPR', 'spgp': 'SPGP', 'sogp': 'SOGP'}
LWPR_RATE_HZ = 500.0  # paper: 400 Hz; 2.5 ms is not a multiple of the 1 ms base step
GP_RATE_HZ = 100.0
ONLY_CHOICES = ('full', 'gravity', 'timing', 'targets')
DEFAULT_SEEDS = (0, 1, 2, 3, 4)
DEFAULT_WORLDS = ('realistic', 'ideal')
HELDOUT_S = 19.2  # three periods of the default held-out motion's length scale, s
QUICK_HELDOUT_S = 2.0
FULL_CHECKPOINTS = (2000, 4000, 6000, 8000, 10000, 12000, 14000, 20000, 50000, 100000)
QUICK_CHECKPOINTS = (250, 500, 1000, 2000)
QUICK_CYCLES = 2
QUICK_SPGP_PERIOD = 400


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One closed-loop run: controller, prior, number of trajectory cycles, config overrides."""

    name: str
    controller: str
    prior: str
    n_cycles: int
    overrides: tuple[str, ...] = dataclasses.field(default=())
    world: str = 'realistic'
    seed: int = 0
    heldout_seconds: float = 0.0

    @property
    def key(self) -> str:
        """Return the run's unique name among all worlds and seeds: ``world/seedN/name``."""
        return f'{self.world}/seed{self.seed}/{self.name}'


def cycles_for(learn_seconds: float, period: float) -> int:
    """
    Cycles of a run whose last cycle ends ≥ ``learn_seconds`` s after the first cycle ends.

    Parameters
    ----------
    learn_seconds
        Further learning after the first cycle, s (≥ 0).
    period
        Trajectory period, s (> 0).

    """
    if not (math.isfinite(learn_seconds) and learn_seconds >= 0):
        raise ValueError(f'learn_seconds must be finite and >= 0 s, got {learn_seconds!r}')
    if not (math.isfinite(period) and period > 0):
        raise ValueError(f'period must be finite and > 0 s, got {period!r}')
    return 1 + max(1, math.ceil(learn_seconds / period - 1e-9))


def experiment_specs(quick: bool, priors: collections.abc.Sequence[str], period: float,
                     seed: int = 0, world: str = 'realistic',
                     heldout_seconds: float = 0.0) -> list[RunSpec]:
    """
    List the closed-loop runs for the given priors ('full', 'gravity'); see the module docstring.

    Parameters
    ----------
    quick
        Smoke version (``QUICK_CYCLES`` cycles per run, short SPGP retrain period).
    priors
        Subset of ``PRIORS``.
    period
        Trajectory period, s, to size the runs.
    seed
        Seed of the model error, sensor noise and learner initialisation (all runs).
    world
        Simulated world, one of :data:`sim_node.worlds.WORLDS`.
    heldout_seconds
        Held-out motion played after training with learning off, s (0: none).

    """
    from sim_node.worlds import WORLDS

    if world not in WORLDS:
        raise ValueError(f'world must be one of {WORLDS}, got {world!r}')
    if not (math.isfinite(heldout_seconds) and heldout_seconds >= 0):
        raise ValueError(f'heldout_seconds must be finite and >= 0 s, got {heldout_seconds!r}')
    for p in priors:
        if p not in PRIORS:
            raise ValueError(f'priors must be a subset of {PRIORS}, got {list(priors)!r}')
    common = ['controller.control=computed_torque', 'invdyn.record=false',
              'invdyn.plots=false', 'invdyn.progress=false',
              f'learner.model_seed={seed}', f'controller.model_seed={seed}',
              f'puma_sim.seed={seed}']
    if quick:
        common.append(f'learner.spgp.retrain_period_samples={QUICK_SPGP_PERIOD}')
    learner_sets = {
        'lwpr': ['learner.learner=lwpr', f'learner.update_rate_hz={LWPR_RATE_HZ}'],
        'spgp': ['learner.learner=spgp', f'learner.update_rate_hz={GP_RATE_HZ}'],
        'sogp': ['learner.learner=sogp', f'learner.update_rate_hz={GP_RATE_HZ}'],
    }
    specs = []
    if priors:
        n_ct = QUICK_CYCLES if quick else max(cycles_for(LEARN_SECONDS[p], period)
                                              for p in priors)
        specs.append(RunSpec('ct', 'ct', 'full', n_ct, tuple(
            common + ['learner.learner=none', 'learner.prior=full']), world, seed,
            heldout_seconds))
    for p in priors:
        n_cyc = QUICK_CYCLES if quick else cycles_for(LEARN_SECONDS[p], period)
        for c in ('lwpr', 'spgp', 'sogp'):
            specs.append(RunSpec(f'{c}_{p}', c, p, n_cyc, tuple(
                common + learner_sets[c] + [f'learner.prior={p}']), world, seed,
                heldout_seconds))
    return specs


# ----------------------------------------------------------------------------- closed loop
def run_spec(spec: RunSpec, stream: TextIO | None = None) -> dict[str, Any]:
    """
    Run one closed-loop experiment; returns per-cycle RMS (deg) and joint-2 traces.

    The returned dict has ``per_cycle`` (C, 6) deg, ``q2_des`` / ``e2_first`` / ``e2_last``
    (joint 2 desired position and tracking error over the first and last cycle, rad, sampled
    every 5 ms), ``wall_seconds``, ``samples_learned``, ``feedforward_missing``, the learner's
    final diagnostics and, with ``spec.heldout_seconds`` > 0, ``heldout_rms`` (6,) deg: the
    RMS tracking error over the held-out motion played after training with learning off.
    """
    from sim_node.cli import load_run_config
    from sim_node.metrics import rms_per_cycle
    from sim_node.scenario import build_closed_loop
    from sim_node.worlds import override_strings

    stream = sys.stderr if stream is None else stream
    config = load_run_config(None, override_strings(spec.world) + list(spec.overrides))
    loop = build_closed_loop(config)
    runner, ctrl = loop.runner, loop.controller
    traj = loop.trajectory
    per_cycle_steps = traj.n_samples
    n_steps = spec.n_cycles * per_cycle_steps
    n_heldout = int(round(spec.heldout_seconds / (runner.step_ns * 1e-9)))
    err = np.empty((n_steps, JOINTS))
    started = time.perf_counter()
    next_report = 0.1
    total = n_steps + n_heldout
    for k in range(n_steps):
        runner.step()
        err[k] = ctrl.last_error
        if (k + 1) / total >= next_report:
            next_report = _progress(stream, spec, k + 1, total, started, next_report)
    heldout_rms = None
    if n_heldout:
        loop.begin_heldout(runner.now_ns, spec.heldout_seconds, seed=spec.seed)
        sq = np.zeros(JOINTS)
        for k in range(n_heldout):
            runner.step()
            sq += np.square(ctrl.last_error)
            if (n_steps + k + 1) / total >= next_report:
                next_report = _progress(stream, spec, n_steps + k + 1, total, started,
                                        next_report)
        heldout_rms = np.degrees(np.sqrt(sq / n_heldout))
    wall = time.perf_counter() - started
    t = np.arange(n_steps) * (runner.step_ns * 1e-9)
    cycles = rms_per_cycle(t, err, traj.period)
    dec = slice(0, per_cycle_steps, 5)
    lc = loop.learner
    out = {
        'name': spec.name,
        'key': spec.key,
        'world': spec.world,
        'seed': spec.seed,
        'controller': spec.controller,
        'prior': spec.prior,
        'n_cycles': spec.n_cycles,
        'overrides': list(spec.overrides),
        'per_cycle': cycles,
        'trace_time': t[:per_cycle_steps][dec],
        'q2_des': traj.q[:per_cycle_steps, 1][dec],
        'e2_first': err[:per_cycle_steps, 1][dec],
        'e2_last': err[n_steps - per_cycle_steps:, 1][dec],
        'wall_seconds': wall,
        'samples_learned': lc.samples_learned,
        'feedforward_missing': ctrl.feedforward_missing,
        'learner_diagnostics': lc.diagnostics(),
    }
    if heldout_rms is not None:
        out['heldout_rms'] = heldout_rms
        out['heldout_seconds'] = spec.heldout_seconds
    return out


def _progress(stream: TextIO, spec: RunSpec, done: int, total: int, started: float,
              next_report: float) -> float:
    """Print one progress line of a run; return the next fraction to report at."""
    wall = time.perf_counter() - started
    stream.write(f'  {spec.key:<30} {100 * done / total:3.0f} %  '
                 f'{done * 1e-3:6.1f} s simulated, {wall:6.1f} s wall\n')
    stream.flush()
    return next_report + 0.1


def _run_spec_quiet_blas(spec: RunSpec) -> dict[str, Any]:
    """Worker entry: single-threaded BLAS, then :func:`run_spec` (progress to stderr)."""
    for var in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS'):
        os.environ.setdefault(var, '1')
    return run_spec(spec)


def run_all(specs: collections.abc.Sequence[RunSpec], jobs: int,
            stream: TextIO) -> dict[str, dict[str, Any]]:
    """Run ``specs`` in ``jobs`` processes (1: in this process); results by ``spec.key``."""
    if jobs < 1:
        raise ValueError(f'jobs must be >= 1, got {jobs!r}')
    results: dict[str, dict[str, Any]] = {}
    total = len(specs)
    if jobs == 1 or total <= 1:
        for i, spec in enumerate(specs):
            stream.write(f'[{i + 1}/{total}] {spec.key}: {spec.n_cycles} cycles\n')
            results[spec.key] = run_spec(spec, stream)
            _report_done(results[spec.key], len(results), total, stream)
        return results
    # Longest runs first so that the pool finishes together.
    order = sorted(specs, key=lambda s: -s.n_cycles * (3 if s.controller == 'lwpr' else 1))
    with concurrent.futures.ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {}
        for spec in order:
            stream.write(f'queued {spec.key}: {spec.n_cycles} cycles\n')
            futures[pool.submit(_run_spec_quiet_blas, spec)] = spec
        for fut in concurrent.futures.as_completed(futures):
            res = fut.result()
            results[res['key']] = res
            _report_done(res, len(results), total, stream)
    return results


def _report_done(res: dict[str, Any], done: int, total: int, stream: TextIO) -> None:
    pc, name, wall = res['per_cycle'], res['key'], res['wall_seconds']
    stream.write(f'[{done}/{total}] {name} done in {wall:.0f} s: '
                 f'avg RMS init {np.mean(pc[0]):.3f}°, last {np.mean(pc[-1]):.3f}°\n')
    stream.flush()


# ----------------------------------------------------------------------------- tables
def build_tables(results: dict[str, dict[str, Any]], priors: collections.abc.Sequence[str],
                 quick: bool, period: float) -> dict[str, list[dict[str, Any]]]:
    """
    Rows of Tables I/II for one world and seed: controller, phase, our 6 joints + avg (deg).

    ``results`` maps run names (``ct``, ``sogp_full``...) to :func:`run_spec` results.  The
    final row of a learner is its last cycle; the CT row uses the CT run's cycle with the
    same index (CT does not learn, so its cycles differ only by the start transient).  Runs
    with a held-out motion add a row of phase ``heldout`` (learning off, after training).
    """
    tables: dict[str, list[dict[str, Any]]] = {}
    for p in priors:
        rows = []
        for c in CONTROLLERS:
            name = 'ct' if c == 'ct' else f'{c}_{p}'
            if name not in results:
                continue
            pc = np.asarray(results[name]['per_cycle'])
            ref = results.get(f'sogp_{p}', results[name])
            last_index = len(np.asarray(ref['per_cycle'])) - 1 if c == 'ct' else len(pc) - 1
            last_index = min(last_index, len(pc) - 1)
            learn_s = (last_index) * period
            for phase, idx in (('init', 0), ('final', last_index)):
                vals = pc[idx].tolist()
                paper = PAPER_TABLES[p].get((c, phase))
                label = 'Init' if phase == 'init' else (
                    f'{learn_s:.0f}s' if not quick else f'cycle {idx + 1}')
                rows.append({
                    'controller': c, 'phase': phase, 'label': f'{LABELS[c]}, {label}',
                    'cycle': idx + 1, 'ours': vals + [float(np.mean(vals))],
                    'paper': paper,
                })
            if 'heldout_rms' in results[name]:
                vals = np.asarray(results[name]['heldout_rms'], dtype=float).tolist()
                rows.append({
                    'controller': c, 'phase': 'heldout', 'label': f'{LABELS[c]}, held-out',
                    'cycle': None, 'ours': vals + [float(np.mean(vals))], 'paper': None,
                })
        tables[p] = rows
    return tables


def summary_ratios(tables: dict[str, list[dict[str, Any]]]) -> dict[str, dict[str, float]]:
    """Average-error ratios of the trained SOGP against the paper, LWPR, SPGP and CT."""
    out: dict[str, dict[str, float]] = {}
    for p, rows in tables.items():
        final = {r['controller']: r['ours'][-1] for r in rows if r['phase'] == 'final'}
        if 'sogp' not in final:
            continue
        paper_sogp = PAPER_TABLES[p][('sogp', 'final')][-1]
        ratios = {'sogp_final_avg_deg': final['sogp'],
                  'sogp_over_paper_sogp': final['sogp'] / paper_sogp}
        for c in ('lwpr', 'spgp', 'ct'):
            if c in final:
                ratios[f'sogp_over_{c}'] = final['sogp'] / final[c]
        out[p] = ratios
    return out


def _fmt(v: float) -> str:
    return f'{v:.2f}' if v >= 0.095 else f'{v:.3f}'


def _cell(row: dict[str, Any], j: int) -> str:
    """One table cell: mean (± sd over seeds when there are several) (paper)."""
    text = _fmt(row['ours'][j])
    if row.get('n_seeds', 1) > 1:
        text += f" ± {_fmt(row['ours_sd'][j])}"
    paper = row['paper']
    return text + (f' ({paper[j]:.2f})' if paper else '')


WORLD_TITLES = {'realistic': 'Realistic world (default: quantised encoders, drive-computed '
                             'velocity, actuator noise, 1 ms I/O latency, stick-slip friction, '
                             'model error beyond masses)',
                'ideal': 'Ideal world (exact sensors, no latency, smooth friction: the '
                         'paper-like world)'}


def tables_markdown(tables: dict[str, dict[str, list[dict[str, Any]]]],
                    ratios: dict[str, dict[str, Any]], timing: dict[str, Any] | None,
                    quick: bool, seeds: collections.abc.Sequence[int] = (0,)) -> str:
    """
    Markdown of Tables I/II per world (ours ± sd over seeds, paper in parentheses) and Fig. 7.

    ``tables[world][prior]`` are rows from :func:`sim_node.seed_stats.aggregate_tables`;
    ``ratios[world][prior]`` from :func:`summary_ratios`.
    """
    titles = {'full': 'Table I: RMS tracking error with full knowledge (deg)',
              'gravity': 'Table II: RMS tracking error with partial knowledge '
                         '(gravity prior) (deg)'}
    lines = ['# Reproduced tables' + (" (--quick smoke run, not the paper's durations)"
                                      if quick else ''), '']
    lines.append('Cells: ours, mean ± sd over seeds ' + ', '.join(str(x) for x in seeds) +
                 ' (paper). "× model": median over seeds of the row\'s average divided by the '
                 'model alone (CT row) in the same phase; < 1 is better. Control law: computed '
                 'torque τ = τ_ff + M̂(q)(Kp·e + Kd·ė) with τ_ff from the learner; the CT row '
                 'uses the 10 %-wrong rigid-body model as τ_ff (the paper prints no CT '
                 'numbers). Held-out rows: a different motion played after training with '
                 'learning off.')
    lines.append('')
    for world, by_prior in tables.items():
        lines += [f'## {WORLD_TITLES.get(world, world)}', '']
        for p, rows in by_prior.items():
            lines += [f'### {titles[p]}', '',
                      '| controller | ' + ' | '.join(f'J{j + 1}' for j in range(JOINTS)) +
                      ' | Avg | × model |', '|---' * (JOINTS + 3) + '|']
            for r in rows:
                cells = [_cell(r, j) for j in range(JOINTS + 1)]
                ratio = r.get('ratio_to_model_median')
                cells.append('–' if ratio is None or r['controller'] == 'ct'
                             else f'{ratio:.2f}')
                lines.append(f"| {r['label']} | " + ' | '.join(cells) + ' |')
            lines.append('')
            rt = ratios.get(world, {}).get(p)
            if rt:
                parts = [f"SOGP trained avg {rt['sogp_final_avg_deg']:.3f}°",
                         f"/ paper's SOGP {rt['sogp_over_paper_sogp']:.2f}"]
                for c in ('lwpr', 'spgp', 'ct'):
                    if f'sogp_over_{c}' in rt:
                        parts.append(f"/ {LABELS[c]} {rt[f'sogp_over_{c}']:.2f}")
                lines += ['Ratios of the means: ' + ', '.join(parts), '']
    if timing:
        spgp_period = timing['spgp_retrain_period']
        lines += ['## Fig. 7: computation time vs training points processed', '',
                  'Prediction = one torque prediction (6 joints) for one input x*; update = '
                  'amortised cost of one sample (observe + tick; SPGP: storing it plus '
                  f'1/{spgp_period} of the batch retraining at that N).', '',
                  '| points | ' + ' | '.join(
                      f'{LABELS[k]} predict µs | {LABELS[k]} update µs'
                      for k in timing['learners']) + ' | SPGP retrain s |',
                  '|---' * (2 * len(timing['learners']) + 2) + '|']
        for i, n in enumerate(timing['checkpoints']):
            cells = []
            for k in timing['learners']:
                d = timing['results'][k]
                cells += [f"{d['predict_us'][i]:.0f}", f"{d['update_us'][i]:.0f}"]
            rs = timing['results'].get('spgp', {}).get('retrain_s')
            tail = f' | {rs[i]:.2f} |' if rs else ' | – |'
            lines.append(f'| {n} | ' + ' | '.join(cells) + tail)
        lines += ['', 'Sustainable update rate inside a 1 kHz loop (one update + one '
                  'prediction per learner tick, tick period a whole number of 1 ms steps):', '',
                  '| learner | at N | cost per tick µs | max rate Hz | on the 1 kHz grid Hz |',
                  '|---|---|---|---|---|']
        for k in timing['learners']:
            for row in timing['results'][k]['sustainable']:
                lines.append(f"| {LABELS[k]} | {row['n']} | {row['tick_us']:.0f} | "
                             f"{row['max_rate_hz']:.0f} | {row['grid_rate_hz']:.0f} |")
        lines.append('')
    return '\n'.join(lines) + '\n'


def write_csv(path: pathlib.Path, tables: dict[str, dict[str, list[dict[str, Any]]]]) -> None:
    """
    tables.csv: one row per (world, table, controller, phase, joint|avg).

    Columns: mean over seeds, sd, number of seeds, the paper's value.
    """
    with open(path, 'w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(['world', 'table', 'controller', 'phase', 'cycle', 'joint', 'ours_deg',
                    'ours_sd_deg', 'n_seeds', 'paper_deg'])
        for world, by_prior in tables.items():
            for p, rows in by_prior.items():
                for r in rows:
                    sd = r.get('ours_sd', [0.0] * len(r['ours']))
                    for j, v in enumerate(r['ours']):
                        joint = str(j + 1) if j < JOINTS else 'avg'
                        paper = '' if r['paper'] is None else f"{r['paper'][j]:.2f}"
                        w.writerow([world, p, r['controller'], r['phase'], r['cycle'], joint,
                                    f'{v:.4f}', f'{sd[j]:.4f}', r.get('n_seeds', 1), paper])


# ----------------------------------------------------------------------------- figures
def _pyplot() -> Any:
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    return plt


def tracking_figures(out: pathlib.Path, results: dict[str, dict[str, Any]],
                     priors: collections.abc.Sequence[str], world: str = 'realistic',
                     seed: int = 0) -> list[str]:
    """
    Figs. 3–6: joint-2 trajectory and tracking error per controller, init and final.

    ``results`` are the runs of one world and seed by run name; file names end in ``_world``.
    """
    plt = _pyplot()
    names = []
    numbers = {('full', 'init'): 3, ('full', 'final'): 4, ('gravity', 'init'): 5,
               ('gravity', 'final'): 6}
    for p in priors:
        for phase in ('init', 'final'):
            fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
            first = True
            for c in CONTROLLERS:
                name = 'ct' if c == 'ct' else f'{c}_{p}'
                if name not in results:
                    continue
                r = results[name]
                t = np.asarray(r['trace_time'])
                qd = np.degrees(np.asarray(r['q2_des']))
                e = np.degrees(np.asarray(r['e2_first' if phase == 'init' else 'e2_last']))
                if first:
                    ax1.plot(t, qd, 'k--', lw=1.5, label='desired')
                    first = False
                ax1.plot(t, qd - e, lw=1, label=LABELS[c])
                ax2.plot(t, e, lw=1, label=LABELS[c])
            ax1.set_ylabel('joint 2 position (deg)')
            ax2.set_ylabel('joint 2 error (deg)')
            ax2.set_xlabel('time within the cycle (s)')
            ax1.legend(fontsize=8, ncol=3)
            ax2.legend(fontsize=8, ncol=4)
            prior = 'full RBD prior' if p == 'full' else 'gravity prior'
            which = 'first cycle' if phase == 'init' else 'last cycle'
            fig.suptitle(f'Fig. {numbers[(p, phase)]}: joint 2 tracking, {prior}, {which} '
                         f'({world} world, seed {seed})')
            fig.tight_layout()
            fname = f'fig{numbers[(p, phase)]}_{phase}_{p}_{world}.png'
            fig.savefig(out / fname, dpi=100)
            plt.close(fig)
            names.append(fname)
    return names


def timing_figure(out: pathlib.Path, timing: dict[str, Any]) -> str:
    """Fig. 7: prediction and amortised update time vs points processed (log–log)."""
    plt = _pyplot()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    n = np.asarray(timing['checkpoints'])
    for k in timing['learners']:
        d = timing['results'][k]
        ax1.plot(n, d['predict_us'], 'o-', label=LABELS[k])
        ax2.plot(n, d['update_us'], 'o-', label=LABELS[k])
    for ax, title in ((ax1, 'one torque prediction'), (ax2, 'one update (amortised)')):
        ax.set_xscale('log')
        ax.set_yscale('log')
        ax.set_xlabel('training points processed')
        ax.set_ylabel('time (µs)')
        ax.set_title(title)
        ax.axhline(1000.0, color='grey', ls=':', lw=1)
        ax.legend()
    fig.suptitle('Fig. 7: computation time vs training points processed')
    fig.tight_layout()
    fig.savefig(out / 'fig7_timing.png', dpi=100)
    plt.close(fig)
    return 'fig7_timing.png'


# ----------------------------------------------------------------------------- Fig. 7
def sample_stream(n_samples: int, seed: int = 0) -> tuple[np.ndarray, ...]:
    """
    Simulate inverse-dynamics samples near the asterisk, (N, 6) each: q, q̇, q̈, τ.

    Points cycle through the 1 kHz asterisk grid, perturbed with Gaussian noise (0.01 rad,
    0.02 rad/s, 0.2 rad/s²) so that no two are equal; τ is the true plant's inverse dynamics
    (rigid body + friction) at the perturbed point, i.e. exact samples of the learned function.
    """
    from sim_node.friction import FrictionModel
    from sim_node.puma560 import build_model, default_puma560, RigidBodyDynamics
    from sim_node.trajectories import asterisk_joint_trajectory

    if n_samples < 1:
        raise ValueError(f'n_samples must be >= 1, got {n_samples!r}')
    params = default_puma560()
    model = build_model(params)
    traj = asterisk_joint_trajectory(model)
    idx = np.arange(n_samples) % traj.n_samples
    rng = np.random.default_rng(seed)
    Q = traj.q[idx] + 0.01 * rng.standard_normal((n_samples, JOINTS))
    QD = traj.qd[idx] + 0.02 * rng.standard_normal((n_samples, JOINTS))
    QDD = traj.qdd[idx] + 0.2 * rng.standard_normal((n_samples, JOINTS))
    rbd = RigidBodyDynamics(model, FrictionModel.from_parameters(params, velocity_scale=0.05))
    T = np.asarray(rbd(Q, QD, QDD))
    return Q, QD, QDD, T


def _sustainable(n: int, update_us: float, predict_us: float) -> dict[str, float]:
    tick_us = update_us + predict_us
    max_rate = min(1000.0, 1e6 / tick_us)
    grid = 1000.0 / max(1, math.ceil(tick_us / 1000.0 - 1e-9))
    return {'n': int(n), 'tick_us': tick_us, 'max_rate_hz': max_rate, 'grid_rate_hz': grid}


def timing_experiment(checkpoints: collections.abc.Sequence[int], spgp_retrain_period: int,
                      stream: TextIO, seed: int = 0,
                      n_predict: int = 200) -> dict[str, Any]:
    """
    Fig. 7 measurements for LWPR, SPGP and SOGP in this process (see module docstring).

    Parameters
    ----------
    checkpoints
        Increasing numbers of points processed at which to measure (≥ 1).
    spgp_retrain_period
        SPGP samples per retraining; its cost is amortised over these.
    stream
        Progress output.
    seed
        Seed of the sample stream and the learners.
    n_predict
        Single-point predictions timed per checkpoint (median reported).

    Returns
    -------
    ``checkpoints``, ``learners``, ``results[learner]`` with ``predict_us``, ``update_us``
    (lists, one per checkpoint), SPGP also ``retrain_s``, and ``sustainable`` rates.

    """
    from inverse_dynamics_learner.learner_config import build_learner
    from sim_node.cli import load_run_config
    from sim_node.scenario import build_closed_loop

    cps = [int(c) for c in checkpoints]
    if not cps or cps[0] < 1 or any(b <= a for a, b in zip(cps, cps[1:], strict=False)):
        raise ValueError(f'checkpoints must be increasing positive integers, got {cps!r}')
    if spgp_retrain_period < 1:
        raise ValueError(f'spgp_retrain_period must be >= 1, got {spgp_retrain_period!r}')
    n_max = cps[-1]
    Q, QD, QDD, T = sample_stream(n_max + n_predict, seed)
    config = load_run_config(None, ['invdyn.record=false', f'learner.model_seed={seed}'])
    prior = build_closed_loop(config).learner.learner.prior  # the full (10 %-wrong) prior
    results: dict[str, Any] = {}
    learners = ('lwpr', 'spgp', 'sogp')
    for kind in learners:
        section = dict(config['learner'])
        section['learner'] = kind
        # SPGP: no retraining inside observe; retrain() is timed once at each checkpoint.
        section['spgp.retrain_period_samples'] = 10_000_000
        learner = build_learner(section, prior, seed=seed)
        predict_us, update_us, retrain_s = [], [], []
        done, acc = 0, 0.0
        started = time.perf_counter()
        for n in cps:
            t0 = time.perf_counter()
            for i in range(done, n):
                learner.observe(Q[i], QD[i], QDD[i], T[i])
                learner.tick()
            acc = time.perf_counter() - t0
            per_sample = acc / (n - done)
            done = n
            if kind == 'spgp':
                t1 = time.perf_counter()
                learner.retrain()
                rt = time.perf_counter() - t1
                retrain_s.append(rt)
                per_sample += rt / spgp_retrain_period
            update_us.append(1e6 * per_sample)
            ts = []
            for i in range(n_max, n_max + n_predict):
                t1 = time.perf_counter()
                learner.predict(Q[i], QD[i], QDD[i])
                ts.append(time.perf_counter() - t1)
            predict_us.append(1e6 * float(np.median(ts)))
            stream.write(f'  Fig. 7 {kind:<5} {n:>7} points: predict {predict_us[-1]:8.0f} µs, '
                         f'update {update_us[-1]:9.0f} µs'
                         + (f', retrain {retrain_s[-1]:.2f} s' if kind == 'spgp' else '')
                         + f'  ({time.perf_counter() - started:.0f} s)\n')
            stream.flush()
        res: dict[str, Any] = {'predict_us': predict_us, 'update_us': update_us}
        if kind == 'spgp':
            res['retrain_s'] = retrain_s
        paper_n = max((i for i, n in enumerate(cps) if n <= 15000), default=0)
        picks = sorted({paper_n, len(cps) - 1})
        res['sustainable'] = [_sustainable(cps[i], update_us[i], predict_us[i]) for i in picks]
        results[kind] = res
    return {'checkpoints': cps, 'learners': list(learners), 'results': results,
            'spgp_retrain_period': spgp_retrain_period}


# ----------------------------------------------------------------------------- command
def reproduce(out: str | os.PathLike[str], quick: bool = False,
              only: collections.abc.Sequence[str] = ONLY_CHOICES, jobs: int = 2,
              seeds: collections.abc.Sequence[int] = DEFAULT_SEEDS,
              worlds: collections.abc.Sequence[str] = DEFAULT_WORLDS,
              heldout_seconds: float | None = None,
              stream: TextIO = sys.stderr,
              max_points: int | None = None) -> dict[str, Any]:
    """
    Run the selected experiments and write tables, figures and report.json to ``out``.

    Parameters
    ----------
    out
        Output folder (created).
    quick
        Smoke version (see module docstring).
    only
        Any of 'full', 'gravity' (closed-loop tables), 'timing' (Fig. 7) and 'targets' (the
        realistic-world targets of :mod:`sim_node.targets`).
    jobs
        Parallel processes for the closed-loop runs (≥ 1).
    seeds
        Seeds of the model error, sensor noise and learner initialisation; every table cell is
        the mean ± sd over them.
    worlds
        Worlds of the tables (any of :data:`sim_node.worlds.WORLDS`); the targets part always
        uses its own (realistic, plus ideal for the no-regression check).
    heldout_seconds
        Held-out motion after training, s (None: ``QUICK_HELDOUT_S`` with ``quick``, else
        ``HELDOUT_S``; 0: none).
    stream
        Progress output.
    max_points
        Drop Fig. 7 checkpoints above this many points (None: keep all).

    Returns
    -------
    The report dictionary (also ``report.json``).

    """
    from sim_node import seed_stats, targets
    from sim_node.worlds import WORLDS

    if max_points is not None and (isinstance(max_points, bool) or max_points < 1):
        raise ValueError(f'max_points must be None or an integer >= 1, got {max_points!r}')
    for o in only:
        if o not in ONLY_CHOICES:
            raise ValueError(f'only must name some of {ONLY_CHOICES}, got {list(only)!r}')
    if not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f'jobs must be an integer >= 1, got {jobs!r}')
    seeds = [int(x) for x in seeds]
    if not seeds or any(x < 0 for x in seeds) or len(set(seeds)) != len(seeds):
        raise ValueError(f'seeds must be distinct integers >= 0, got {seeds!r}')
    worlds = list(dict.fromkeys(worlds))
    if not worlds or any(w not in WORLDS for w in worlds):
        raise ValueError(f'worlds must name some of {WORLDS}, got {worlds!r}')
    if heldout_seconds is None:
        heldout_seconds = QUICK_HELDOUT_S if quick else HELDOUT_S
    outp = pathlib.Path(out)
    outp.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    period = _trajectory_period()
    priors = [p for p in PRIORS if p in only]
    specs = [spec for world in worlds for seed in seeds
             for spec in experiment_specs(quick, priors, period, seed, world, heldout_seconds)]
    target_specs = targets.target_specs(seeds, period, quick) if 'targets' in only else []
    results = run_all(specs + target_specs, jobs, stream) if specs or target_specs else {}
    tables: dict[str, dict[str, list[dict[str, Any]]]] = {}
    ratios: dict[str, dict[str, Any]] = {}
    figures: list[str] = []
    for world in worlds if priors else []:
        per_seed = []
        for seed in seeds:
            prefix = f'{world}/seed{seed}/'
            runs = {k[len(prefix):]: v for k, v in results.items() if k.startswith(prefix)}
            per_seed.append(build_tables(runs, priors, quick, period))
            if seed == seeds[0]:
                figures += tracking_figures(outp, runs, priors, world, seed)
        tables[world] = {p: seed_stats.aggregate_tables([t[p] for t in per_seed])
                         for p in priors}
        ratios[world] = summary_ratios(tables[world])
    target_report = targets.evaluate_targets(results, seeds, quick) if target_specs else None
    timing = None
    if 'timing' in only:
        stream.write('Fig. 7 timing (all learners in this process)\n')
        spgp_period = QUICK_SPGP_PERIOD if quick else _default_spgp_period()
        checkpoints = [c for c in (QUICK_CHECKPOINTS if quick else FULL_CHECKPOINTS)
                       if max_points is None or c <= max_points]
        if not checkpoints:
            raise ValueError(f'max_points = {max_points} leaves no Fig. 7 checkpoint')
        timing = timing_experiment(checkpoints, spgp_period, stream, seed=seeds[0])
        figures.append(timing_figure(outp, timing))
    md = ''
    if target_report is not None:
        md += targets.targets_markdown(target_report) + '\n'
    if tables or timing or target_report is None:
        md += tables_markdown(tables, ratios, timing, quick, seeds)
    (outp / 'tables.md').write_text(md)
    write_csv(outp / 'tables.csv', tables)
    report = {
        'quick': quick, 'only': list(only), 'seeds': seeds, 'worlds': worlds, 'jobs': jobs,
        'heldout_seconds': heldout_seconds,
        'trajectory_period_s': period, 'lwpr_update_rate_hz': LWPR_RATE_HZ,
        'gp_update_rate_hz': GP_RATE_HZ, 'tables': tables, 'ratios': ratios,
        'targets': target_report,
        'paper_tables': {p: {f'{c}/{ph}': v for (c, ph), v in t.items()}
                         for p, t in PAPER_TABLES.items()},
        'runs': results, 'timing': timing, 'figures': figures,
        'wall_seconds': time.perf_counter() - started,
        'machine': _machine(),
        'source': _source_revision(),
    }
    write_json(outp / 'report.json', report, indent=1, sort_keys=False)
    stream.write(md)
    return report


def _machine() -> dict[str, Any]:
    """Describe the machine the numbers were measured on: CPU count, platform, Python."""
    import platform

    return {'cpus': os.cpu_count(), 'platform': platform.platform(),
            'processor': platform.processor() or platform.machine(),
            'python': platform.python_version()}


def _source_revision() -> dict[str, Any]:
    """Git commit of the source tree and whether it had uncommitted changes (or unknown)."""
    import subprocess

    root = pathlib.Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(['git', 'rev-parse', 'HEAD'], cwd=root, capture_output=True,
                              text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(['git', 'status', '--porcelain', '--untracked-files=no'],
                               cwd=root, capture_output=True, text=True, timeout=10,
                               check=True).stdout.strip() != ''
    except (OSError, subprocess.SubprocessError):
        return {'commit': 'unknown', 'dirty': None}
    return {'commit': head, 'dirty': dirty}


def _trajectory_period() -> float:
    from sim_node.cli import load_run_config
    from sim_node.puma560 import build_model, default_puma560
    from sim_node.scenario import desired_trajectory

    config = load_run_config(None, [])
    return float(desired_trajectory(config['controller'], build_model(default_puma560()),
                                    1.0 / config['puma_sim']['rate_hz']).period)


def _default_spgp_period() -> int:
    from sim_node.cli import load_run_config

    return int(load_run_config(None, [])['learner']['spgp.retrain_period_samples'])


def _cmd(args: argparse.Namespace) -> int:
    only: list[str] = []
    for item in args.only or list(ONLY_CHOICES):
        only += [s for s in item.split(',') if s]
    seeds = args.seeds if args.seeds is not None else (
        [args.seed] if args.seed is not None else (
            [0] if args.quick else list(DEFAULT_SEEDS)))
    try:
        reproduce(args.out, quick=args.quick, only=only, jobs=args.jobs, seeds=seeds,
                  worlds=args.worlds or list(DEFAULT_WORLDS),
                  heldout_seconds=args.heldout, max_points=args.max_points)
    except ValueError as err:
        print(f'invdyn reproduce: {err}', file=sys.stderr)
        return 2
    print(f'outputs in {args.out}: tables.md, tables.csv, report.json, PNGs')
    return 0


def add_reproduce(sub: argparse._SubParsersAction) -> None:
    """Register the ``reproduce`` subcommand on the ``invdyn`` subparsers."""
    p = sub.add_parser(
        'reproduce', help="rerun the paper's experiments: Tables I/II, Figs. 3–7, targets",
        description='Closed-loop runs of computed torque, LWPR, SPGP and SOGP with the full '
                    'and the gravity-only prior (Tables I, II; Figs. 3–6) in the realistic and '
                    'the ideal world over several seeds, with a held-out motion after '
                    'training; the computation time vs training points (Fig. 7); and the '
                    'realistic-world targets (SOGP against the model alone). Writes tables.md, '
                    'tables.csv, report.json and PNGs to --out.',
        epilog='examples:\n  invdyn reproduce --out runs/reproduce --jobs 2   # everything, '
               'hours on 2 cores\n'
               '  invdyn reproduce --quick --out /tmp/smoke     # smoke version, ~2 min\n'
               '  invdyn reproduce --only targets --seeds 0 1 2 3 4\n'
               '  invdyn reproduce --only full --worlds ideal --seeds 0\n',
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--quick', action='store_true',
                   help=f'smoke version: {QUICK_CYCLES} cycles per run, SPGP retrained every '
                        f'{QUICK_SPGP_PERIOD} samples, Fig. 7 up to {QUICK_CHECKPOINTS[-1]} '
                        'points, seed 0 only unless --seeds')
    p.add_argument('--out', default='runs/reproduce', help='output folder '
                   '(default runs/reproduce)')
    parts = ', '.join(ONLY_CHOICES)
    p.add_argument('--only', nargs='+', metavar='PART',
                   help=f'run only these parts, any of {parts} (default all)')
    p.add_argument('--jobs', type=int, default=2, help='parallel closed-loop runs (default 2)')
    p.add_argument('--seeds', type=int, nargs='+', metavar='N',
                   help='seeds of model error, noise and learner; cells are mean ± sd over '
                        f'them (default {" ".join(map(str, DEFAULT_SEEDS))}; --quick: 0)')
    p.add_argument('--seed', type=int, default=None, help='one seed (same as --seeds N)')
    p.add_argument('--worlds', nargs='+', metavar='WORLD',
                   help=f'worlds of the tables (default {" ".join(DEFAULT_WORLDS)})')
    p.add_argument('--heldout', type=float, default=None, metavar='S',
                   help=f'held-out motion after training, s (default {HELDOUT_S}; --quick '
                        f'{QUICK_HELDOUT_S}; 0 = none)')
    p.add_argument('--max-points', type=int, default=None, metavar='N',
                   help='Fig. 7: stop at the last checkpoint <= N points (default: all, '
                        'up to 100 000; LWPR and SPGP take minutes per 10 000 points)')
    p.set_defaults(func=_cmd)
