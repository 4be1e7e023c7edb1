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
Benchmark of SogpLearner per-call costs vs basis size and samples processed (6 joints).

Two learners (``--learners``): ``default`` is the learner of the default realistic world as the
config builds it (``learner_config.build_learner`` with the default config and the realistic
world's overrides: SogpLearner with the adaptive rigid-body prior, ``prior_adaptation: rls``,
``std_guard`` 1, prior refreshes on the replay buffer; the Puma 560, its 10 %-wrong a-priori
model as prior, data from the true Puma model plus friction-like terms); ``plain`` is the
earlier row: SogpLearner with a fixed full-RNEA prior of Pinocchio's sample manipulator and a
perturbed-model residual (friction-like terms) to learn, the bench options below.

Prints, for max_basis ∈ {35, 100, 200} and samples processed ∈ {10³, 10⁴, 10⁵}, the median and
99th percentile (µs) of ``observe``, ``predict_mean`` (mean only), ``predict`` (mean + std, one
state), ``predict`` of a /reference of 10 states (mean + std, the batch the learner component
predicts per tick), one optimiser segment ``tick()`` (round-robin: one joint's NCG segment,
≤ 1 NLML evaluation, including the rebuild steps while a rebuild is pending), and the sums
observe + predict + tick (the issue-12 target) and observe + predict(10) + tick (what the
component does per tick).  Data: a 6-joint sum-of-sines trajectory.  Cost must be flat in
samples processed.  ``--paths compiled numpy`` runs the numba kernels and the numpy reference
path in the same run and prints the ratio of their obs+pred+tick medians.  The last columns are
the thread CPU time of observe + predict + tick (p50/p99/max), which excludes the time slices
lost to other processes on a shared machine.  ``--stream N`` instead feeds one learner N
samples (1 kHz observe, 100 Hz predict + tick) and prints the per-tick cost per decade of
samples (flat in N).  ``--tick-hz 1000`` ticks the learner at every sample (learning at
1 kHz) with the default learner's optimiser evaluations split over ticks
(``learner.sogp.split_evaluations``) and 2 rebuild updates per tick (the same rebuild work per
second as 20 at 100 Hz).  Run: ``python bench/bench_learner.py [--quick] [--inputs random]
[--learners default plain] [--samples 1000 1000000] [--stream 1000000] [--tick-hz 1000]``.
"""

from __future__ import annotations

import argparse
import gc
import os
import time

os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')
os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('MKL_NUM_THREADS', '1')

from inverse_dynamics_learner.learner import SogpLearner  # noqa: E402
from inverse_dynamics_learner.priors import RigidBodyPrior  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402


def make_stream(n: int, kind: str, seed: int = 0, start: int = 0, truth=None):
    """
    Return inputs q, qd, qdd (n, 6) and torques tau (n, 6) at 1 kHz from sample ``start``.

    ``truth``: the rigid-body model of the torques, a prior callable X (N, 18) -> (N, 6) N·m
    (default: the full RNEA of Pinocchio's sample manipulator).
    """
    rng = np.random.default_rng(seed if start == 0 else [seed, start])
    if kind == 'random':
        q = rng.uniform(-2, 2, (n, 6))
        qd = rng.uniform(-2, 2, (n, 6))
        qdd = rng.uniform(-5, 5, (n, 6))
    else:
        t = (start + np.arange(n))[:, None] * 1e-3
        w = np.linspace(0.5, 1.7, 6)[None, :]
        ph = np.arange(6)[None, :]
        q = np.sin(w * t + ph) + 0.3 * np.sin(2.7 * w * t)
        qd = w * np.cos(w * t + ph) + 0.81 * w * np.cos(2.7 * w * t)
        qdd = -(w**2) * np.sin(w * t + ph) - 2.187 * w**2 * np.sin(2.7 * w * t)
    if truth is None:
        truth = RigidBodyPrior(pin.buildSampleModelManipulator(), 'full')
    X = np.hstack([q, qd, qdd])
    tau = 1.1 * truth(X) + 0.3 * qd + 0.2 * np.tanh(5 * qd) + 0.01 * rng.normal(size=(n, 6))
    return q, qd, qdd, tau


#: states per /reference in the batch-predict column (``--reference-points``)
REFERENCE_POINTS = 10
TICK_EVERY = 10
"""Samples per learner tick (samples at 1 kHz; 10 = the default 100 Hz learner)."""
#: thread CPU time (µs) of the calls timed last by `timed`, per call
LAST_CPU: list[np.ndarray] = []


def timed(fn, args_list) -> np.ndarray:
    """Wall time (µs) of fn(*args) for each args in args_list (CPU times into LAST_CPU)."""
    out = np.empty(len(args_list))
    cpu = np.empty(len(args_list))
    clock, cpu_clock = time.perf_counter, time.thread_time_ns
    for i, a in enumerate(args_list):
        c0 = cpu_clock()
        t0 = clock()
        fn(*a)
        out[i] = clock() - t0
        cpu[i] = cpu_clock() - c0
    LAST_CPU.append(cpu * 1e-3)
    return out * 1e6


def make_learner(which: str, max_basis: int, options: dict):
    """
    Return (learner, truth) for ``which`` = ``default`` or ``plain`` (see the module docstring).

    ``options``: ``compiled`` for both; the rebuild/swap options only for ``plain`` (the default
    learner takes every setting from the config).  ``truth``: the rigid-body model of the data.
    """
    compiled = options.get('compiled', True)
    if which == 'plain':
        model = pin.buildSampleModelManipulator()
        prior = RigidBodyPrior(model, 'full')
        learner = SogpLearner(6, prior, max_basis=max_basis, length_scale=2.0, amplitude=1.0,
                              **options)
        return learner, None
    from inverse_dynamics_learner.learner_config import build_learner
    from sim_node.cli import load_run_config, world_override_strings
    from sim_node.puma560 import build_model, default_puma560
    from sim_node.scenario import learner_prior

    overrides = world_override_strings('realistic') + [
        f'learner.sogp.max_basis={max_basis}', f'learner.sogp.compiled={bool(compiled)}']
    if TICK_EVERY == 1:  # learning at 1 kHz: a tick's share of the optimiser and the rebuilds
        overrides += ['learner.sogp.split_evaluations=true',
                      'learner.sogp.rebuild_updates_per_tick=2']
    config = load_run_config(None, overrides)
    learner = build_learner(config['learner'], learner_prior(config))
    if getattr(learner.prior, 'adaptive', False):
        learner.prior.compiled = bool(compiled)  # the prior's fold: numba or the scipy reference
    return learner, RigidBodyPrior(build_model(default_puma560()), 'full')


def run(which: str, max_basis: int, checkpoints: list[int], reps: int, kind: str,
        options: dict | None = None) -> list[tuple]:
    """Fill the learner up to each checkpoint (observe at 1 kHz, tick at 100 Hz), then time."""
    learner, truth = make_learner(which, max_basis, options or {})
    n_total = max(checkpoints) + 4 * reps + 20
    q, qd, qdd, tau = make_stream(n_total, kind, truth=truth)
    learner.observe(q[0], qd[0], qdd[0], tau[0])  # first calls outside the timing
    learner.predict(q[0], qd[0], qdd[0])
    learner.reset()
    learner.fit_initial_hyperparameters(q[:2000:4], qd[:2000:4], qdd[:2000:4], tau[:2000:4],
                                        max_points=300)
    rows = []
    i = 0
    gc.collect()
    gc.freeze()  # as a real-time loop would: no full GC passes over the setup's objects
    for cp in checkpoints:
        while i < cp:
            learner.observe(q[i], qd[i], qdd[i], tau[i])
            if i % TICK_EVERY == 0:
                learner.tick()
            i += 1
        obs_args = [(q[j], qd[j], qdd[j], tau[j]) for j in range(i, i + reps)]
        LAST_CPU.clear()
        t_obs = timed(learner.observe, obs_args)
        i += reps
        st_args = [(q[j], qd[j], qdd[j]) for j in range(i, i + reps)]
        t_mean = timed(learner.predict_mean, st_args)
        t_pred = timed(learner.predict, st_args)
        k = REFERENCE_POINTS
        ref_args = [(q[j:j + k], qd[j:j + k], qdd[j:j + k]) for j in range(i, i + reps)]
        t_ref = timed(learner.predict, ref_args)
        t_tick = timed(learner.tick, [()] * reps)
        cpu_total = LAST_CPU[0] + LAST_CPU[2] + LAST_CPU[4]  # observe + predict + tick
        rows.append((max_basis, cp, t_obs, t_mean, t_pred, t_ref, t_tick, learner, cpu_total))
    return rows


def stream(which: str, max_basis: int, n_samples: int, kind: str, options: dict,
           chunk: int = 10_000) -> None:
    """
    One learner fed ``n_samples`` samples as a stream; per-tick cost printed per decade.

    Samples at 1 kHz (``observe`` each), and every 10th sample a learner tick of 100 Hz:
    ``predict`` of the next state and one ``tick()`` (as the closed loop does).  For every decade
    of samples processed (10² .. n_samples] prints median / p99 / max of the tick alone and of
    observe + predict + tick of that sample, in wall time and in the thread's CPU time (which
    excludes the time slices lost to other processes).  Data are generated in chunks.
    """
    learner, truth = make_learner(which, max_basis, options)
    q, qd, qdd, tau = make_stream(2000, kind, truth=truth)
    learner.fit_initial_hyperparameters(q[::4], qd[::4], qdd[::4], tau[::4], max_points=300)
    gc.collect()
    gc.freeze()
    ticks = np.empty(n_samples // TICK_EVERY + 1)
    totals = np.empty(n_samples // TICK_EVERY + 1)
    at = np.empty(n_samples // TICK_EVERY + 1, dtype=np.int64)
    cpu = np.empty(n_samples // TICK_EVERY + 1)
    k = 0
    clock, cpu_clock = time.perf_counter, time.thread_time_ns
    t_start = time.process_time()
    for c0 in range(0, n_samples, chunk):
        q, qd, qdd, tau = make_stream(min(chunk, n_samples - c0), kind, start=c0, truth=truth)
        for i in range(q.shape[0]):
            t0 = clock()
            c0_ns = cpu_clock()
            learner.observe(q[i], qd[i], qdd[i], tau[i])
            if (c0 + i) % TICK_EVERY:
                continue
            learner.predict(q[i], qd[i], qdd[i])
            t2 = clock()
            learner.tick()
            t3 = clock()
            cpu[k] = cpu_clock() - c0_ns
            ticks[k], totals[k], at[k] = t3 - t2, t3 - t0, c0 + i + 1
            k += 1
    cpu_total = time.process_time() - t_start
    ticks, totals, at, cpu = ticks[:k] * 1e6, totals[:k] * 1e6, at[:k], cpu[:k] * 1e-3
    print(f'stream of {n_samples} samples, {which} learner, M = {max_basis}, {options}: '
          f'{cpu_total:.0f} s CPU '
          f'({n_samples / cpu_total:.0f} samples per CPU s incl. data generation); µs per tick')
    hdr = (f"{'samples':>19} | {'ticks':>6} | {'tick p50 / p99 / max':>22} | "
           f"{'obs+pred+tick p50 / p99 / max':>30} | {'same, thread CPU time':>30}")
    print(hdr)
    print('-' * len(hdr))
    lo = 100
    while lo < n_samples:
        hi = lo * 10
        sel = (at > lo) & (at <= hi)
        if sel.any():
            a, b, c = ticks[sel], totals[sel], cpu[sel]
            print(f'{f"({lo}, {min(hi, n_samples)}]":>19} | {sel.sum():6d} | '
                  f'{np.median(a):6.0f} / {np.percentile(a, 99):6.0f} / {a.max():6.0f} | '
                  f'{np.median(b):8.0f} / {np.percentile(b, 99):8.0f} / {b.max():8.0f} | '
                  f'{np.median(c):8.0f} / {np.percentile(c, 99):8.0f} / {c.max():8.0f}',
                  flush=True)
        lo = hi


def main() -> None:
    """Parse arguments, run and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--quick', action='store_true', help='samples 1e3, 1e4 only; fewer reps')
    ap.add_argument('--inputs', choices=('trajectory', 'random'), default='trajectory',
                    help='smooth trajectory (realistic) or uniformly random inputs (worst case)')
    ap.add_argument('--max-basis', type=int, nargs='*', default=[35, 100, 200])
    ap.add_argument('--learners', nargs='*', choices=('default', 'plain'),
                    default=['default', 'plain'],
                    help='default realistic learner (config) and/or the plain SOGP row')
    ap.add_argument('--replay-size', type=int, default=3000,
                    help='0 with --swap-threshold 0 = the earlier immediate rebuild')
    ap.add_argument('--rebuild-updates', type=int, default=20, help='rebuild updates per tick')
    ap.add_argument('--swap-threshold', type=float, default=0.1)
    ap.add_argument('--reference-points', type=int, default=10,
                    help='states of the /reference predicted per tick (the realistic default '
                         'run publishes 20)')
    ap.add_argument('--samples', type=int, nargs='*', default=None,
                    help='checkpoints (samples processed); default 1e3 1e4 1e5 (--quick: 1e3 1e4)')
    ap.add_argument('--paths', nargs='*', choices=('compiled', 'numpy'), default=['compiled'],
                    help='SOGP implementations to time in this run (ratio printed for both)')
    ap.add_argument('--tick-hz', type=int, choices=(100, 1000), default=100,
                    help='learner tick rate (samples at 1 kHz). 1000: a tick per sample and, for '
                         'the default learner, learner.sogp.split_evaluations=true and '
                         'rebuild_updates_per_tick=2 (the same optimiser and rebuild work per '
                         'second as 20 at 100 Hz)')
    ap.add_argument('--stream', type=int, default=0, metavar='N',
                    help='instead of the table: one learner per --max-basis fed N samples '
                         '(e.g. 1000000), per-tick cost printed per decade of samples')
    args = ap.parse_args()
    global REFERENCE_POINTS, TICK_EVERY
    REFERENCE_POINTS = args.reference_points
    TICK_EVERY = 1000 // args.tick_hz
    options = {'replay_size': args.replay_size, 'rebuild_updates_per_tick': args.rebuild_updates,
               'swap_threshold': args.swap_threshold}
    checkpoints = [1_000, 10_000] if args.quick else [1_000, 10_000, 100_000]
    if args.samples:
        checkpoints = sorted(args.samples)
    reps = 300 if args.quick else 1000
    if args.stream:
        print(f'load average at start: {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs')
        for which in args.learners:
            for mb in args.max_basis:
                for path in args.paths:
                    opts = {'compiled': path == 'compiled'}
                    if which == 'plain':
                        opts.update(options)
                    stream(which, mb, args.stream, args.inputs, opts)
        print(f'load average at end: {os.getloadavg()[0]:.1f}')
        return
    threads = os.environ['OPENBLAS_NUM_THREADS']
    print(f'SogpLearner, 6 joints, ARD kernel, inputs={args.inputs}, '
          f'OPENBLAS_NUM_THREADS={threads}; times in µs '
          f'(median / p99 over {reps} calls); plain: {options}; default: config; '
          f'learner ticks at {args.tick_hz} Hz'
          + (' (split_evaluations, rebuild_updates_per_tick 2)' if args.tick_hz == 1000 else ''))
    print(f'load average at start: {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs')
    k = REFERENCE_POINTS
    cols = ('observe', 'predict mean', 'predict m+std', f'pred {k} m+std', 'tick (1 seg)',
            'obs+pred+tick', f'o+pred{k}+t')
    hdr = (f"{'learner':>7} {'path':>8} {'M':>4} {'samples':>8} {'BVs':>9} | "
           + ' | '.join(f'{c:>13}' for c in cols) + f" | {'tick max':>8} | {'o+p+t max':>9}"
           + f" | {'o+p+t CPU p50/p99/max':>21}")
    print(hdr)
    print('-' * len(hdr))
    medians: dict[tuple, float] = {}
    for which in args.learners:
        for mb in args.max_basis:
            for path in args.paths:
                opts = {'compiled': path == 'compiled'}
                if which == 'plain':
                    opts.update(options)
                rows = run(which, mb, checkpoints, reps, args.inputs, opts)
                for m, cp, t_obs, t_mean, t_pred, t_ref, t_tick, learner, cpu in rows:
                    total = t_obs + t_pred + t_tick
                    total10 = t_obs + t_ref + t_tick
                    medians[which, path, m, cp] = float(np.median(total))
                    medians['cpu', which, path, m, cp] = float(np.median(cpu))
                    sizes = learner.gp.basis_size
                    cells = [
                        f'{np.median(t):6.0f} /{np.percentile(t, 99):6.0f}'
                        for t in (t_obs, t_mean, t_pred, t_ref, t_tick, total, total10)
                    ]
                    bvs = f'{sizes.min():>4}-{sizes.max():<4}'
                    print(f'{which:>7} {path:>8} {m:>4} {cp:>8} {bvs} | '
                          + ' | '.join(cells) + f' | {t_tick.max():8.0f} | {total.max():9.0f}'
                          f' | {np.median(cpu):6.0f} /{np.percentile(cpu, 99):6.0f} /'
                          f'{cpu.max():6.0f}', flush=True)
    for key, med in medians.items():
        if key[1] == 'compiled' and (key[0], 'numpy', *key[2:]) in medians:
            which, _, m, cp = key
            cpu_ratio = (medians['cpu', which, 'numpy', m, cp]
                         / medians['cpu', which, 'compiled', m, cp])
            print(f'{which} M={m} samples={cp}: obs+pred+tick median numpy / compiled = '
                  f"{medians[which, 'numpy', m, cp] / med:.1f}x (wall), {cpu_ratio:.1f}x "
                  f'(thread CPU)')
    print(f'load average at end: {os.getloadavg()[0]:.1f}')


if __name__ == '__main__':
    main()
