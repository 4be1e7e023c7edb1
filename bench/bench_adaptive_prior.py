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
Benchmark the adaptive rigid-body prior (6-DOF Puma 560, p = 84 parameters), one core.

Prints median and p99 in µs of: ``RigidBodyPrior`` (RNEA) for one state, the adaptive prior
for one state (regressor · θ), its regressor alone, ``update`` of one sample (amortised over
the batched QR folds; the p99 shows a fold), ``estimate`` (one triangular solve) and
``adopt``.  Run: ``python bench/bench_adaptive_prior.py [--repeats 2000]``.
"""

from __future__ import annotations

import argparse
import time

from inverse_dynamics_learner.adaptive_prior import AdaptiveRigidBodyPrior
from inverse_dynamics_learner.priors import RigidBodyPrior
from inverse_dynamics_learner.threads import limit_blas_threads
import numpy as np
from sim_node.friction import FrictionModel
from sim_node.puma560 import build_model, default_puma560, perturbed_parameters


def _time(fn, repeats: int) -> tuple[float, float]:
    fn()
    t = np.empty(repeats)
    for i in range(repeats):
        s = time.perf_counter()
        fn()
        t[i] = time.perf_counter() - s
    return float(np.median(t) * 1e6), float(np.percentile(t, 99) * 1e6)


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--repeats', type=int, default=2000)
    args = ap.parse_args()
    limit_blas_threads(1)
    params = perturbed_parameters(default_puma560(), seed=0, rel_error=0.1, scope='full')
    base = RigidBodyPrior(build_model(params), 'full',
                          friction=FrictionModel.from_parameters(params, 0.05))
    prior = AdaptiveRigidBodyPrior.from_prior(base)
    rng = np.random.default_rng(0)
    X = np.hstack([rng.uniform(-2, 2, (args.repeats + 1, 6)),
                   rng.uniform(-1, 1, (args.repeats + 1, 12))])
    T = base(X[:50])
    k = iter(range(10 ** 9))
    rows = [
        ('RigidBodyPrior, 1 state', lambda: base(X[:1])),
        ('adaptive prior, 1 state', lambda: prior(X[:1])),
        ('regressor, 1 state', lambda: prior.regressor(X[:1])),
        ('update, 1 sample', lambda: prior.update(X[next(k) % 50], T[next(k) % 50])),
        ('estimate', prior.estimate),
        ('adopt', prior.adopt),
    ]
    print(f'adaptive prior, p = {prior.n_params} parameters, µs (median, p99)')
    for name, fn in rows:
        med, p99 = _time(fn, args.repeats)
        print(f'  {name:28s} {med:9.1f} {p99:9.1f}')


if __name__ == '__main__':
    main()
