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
Benchmark: the learner fed through LearnerComponent under realistic sensing, old vs new code.

The Puma 560 plant (no friction, 0.5 ms steps) follows a smooth joint-space motion with a
computed-torque law on its true state; it applies command + white torque noise (``--torque-noise``
N·m per step).  The messages carry what a drive reports (``test/realistic_sensing.py``): encoder
positions quantised to 2π/(1000·|G_j|) rad, velocity = backward difference + 150 Hz first-order
low-pass, effort = the command, irregular stamps (1–3 plant steps apart) and 10 % dropped.  The
stream goes through ``LearnerComponent`` (100 Hz ticks, one sample per tick) with a SOGP on the
a-priori model (10 % parameter error, seed 0) as prior.  Prequential error: before each sample
is learned, the prediction at the sample's (q̂, q̇̂, q̈̂) is compared with the plant's TRUE inverse
dynamics there (RNEA of the true model), so label noise does not enter the error.

``old``: legacy estimator (acceleration_half_window = 5) and the earlier swap (replay_size = 0,
swap_threshold = 0).  ``new``: the defaults.  Prints per-joint RMS (N·m) over the second half of
the run and the per-tick cost (median / max µs) of ``update``.

Run: ``python bench/bench_label_noise.py [--duration 40] [--seed 0]``.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import sys
import time

os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')
os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('MKL_NUM_THREADS', '1')
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))

from inverse_dynamics_learner import ros_messages as rm  # noqa: E402
from inverse_dynamics_learner.learner import SogpLearner  # noqa: E402
from inverse_dynamics_learner.learner_component import JOINT_STATES, LearnerComponent  # noqa
from inverse_dynamics_learner.priors import RigidBodyPrior  # noqa: E402
import numpy as np  # noqa: E402
from realistic_sensing import realistic_stream  # noqa: E402
from sim_node.puma560 import build_model, default_puma560, perturbed_parameters  # noqa: E402

NAMES = [f'joint_{i + 1}' for i in range(6)]


class Probe:
    """Wrap a learner: record the prequential error of each sample before it is learned."""

    def __init__(self, learner, truth, prior):
        self.learner, self.truth, self.prior = learner, truth, prior
        self.n_joints = learner.n_joints
        self.err, self.prior_err, self.stamps = [], [], []

    def observe(self, q, qd, qdd, tau):
        true = self.truth.rnea(q, qd, qdd)
        self.err.append(self.learner.predict_mean(q, qd, qdd) - true)
        self.prior_err.append(self.prior(np.r_[q, qd, qdd][None, :])[0] - true)
        self.learner.observe(q, qd, qdd, tau)

    def __getattr__(self, name):
        return getattr(self.learner, name)


def run(stream, prior, old: bool, seed: int, window: float = 0.04, **learner_options):
    """Feed the stream through a LearnerComponent; return the probe and tick times (µs)."""
    opts = {'replay_size': 0, 'swap_threshold': 0.0} if old else dict(learner_options)
    learner = SogpLearner(6, prior, **opts)
    probe = Probe(learner, stream.dynamics, prior)
    comp = LearnerComponent(probe, NAMES, acceleration_half_window=5 if old else 0,
                            report_timing=False, sample_window=window)
    period = 10_000_000
    next_tick = int(stream.stamps_ns[0]) + period
    ticks = []
    for st, q, qd, e in zip(stream.stamps_ns, stream.q, stream.qd, stream.effort, strict=True):
        while st >= next_tick:
            t0 = time.perf_counter()
            comp.update(next_tick)
            ticks.append(time.perf_counter() - t0)
            next_tick += period
        comp.receive(JOINT_STATES, rm.joint_state(int(st), NAMES, q, qd, e))
    return probe, 1e6 * np.array(ticks)


def main() -> None:
    """Parse arguments, run old and new, print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--duration', type=float, default=40.0, help='simulated s')
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--torque-noise', type=float, default=0.5, help='N·m per plant step')
    ap.add_argument('--window', type=float, default=0.08, help='sample_window of new, s')
    ap.add_argument('--new-only', action='store_true', help='skip the old code')
    ap.add_argument('--min-noise-ratio', type=float, default=1e-3, help='of new')
    ap.add_argument('--friction-features', type=float, default=0.1, help='of new, rad/s')
    args = ap.parse_args()
    stream = realistic_stream(duration=args.duration, torque_noise=args.torque_noise,
                              seed=args.seed)
    prior = RigidBodyPrior(build_model(perturbed_parameters(default_puma560(), seed=0,
                                                            rel_error=0.1)), 'full')
    print(f'realistic sensing (1000 counts/rev, 150 Hz drive velocity, effort = command, '
          f'{args.torque_noise} N·m torque noise, 10 % drops), {args.duration} s, seed '
          f'{args.seed}; new: window {args.window} s, min_noise_ratio {args.min_noise_ratio}, '
          f'friction_features {args.friction_features}; prequential RMS N·m over the second half')
    print(f"{'':14}" + ''.join(f'{n:>9}' for n in NAMES) + f"{'mean':>9} | tick µs med / max")
    for name, old in (('old', True), ('new', False)):
        if old and args.new_only:
            continue
        probe, ticks = run(stream, prior, old, args.seed, args.window,
                           min_noise_ratio=args.min_noise_ratio,
                           friction_features=args.friction_features)
        half = len(probe.err) // 2
        rows = {'prior alone': np.array(probe.prior_err[half:]),
                f'SOGP {name}': np.array(probe.err[half:])}
        for label, e in rows.items():
            if label == 'prior alone' and not old and not args.new_only:
                continue
            r = np.sqrt(np.mean(e**2, axis=0))
            tail = (f' | {np.median(ticks):6.0f} / {ticks.max():6.0f}'
                    if label.startswith('SOGP') else '')
            print(f'{label:14}' + ''.join(f'{v:9.3f}' for v in r) + f'{r.mean():9.3f}' + tail)
        diag = probe.learner.diagnostics()
        print(f"{'':14}samples {len(probe.err)}, swaps "
              f"{sum(diag[f'joint{j + 1}_swaps'] for j in range(6))}, noise σ_n "
              + ' '.join(f"{np.sqrt(diag[f'joint{j + 1}_noise']):.3f}" for j in range(6)))


if __name__ == '__main__':
    main()
