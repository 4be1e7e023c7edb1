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
The compiled kernels give the same numbers whether compiled in this process or loaded from cache.

A fresh install compiles the kernels on its first run and loads them from numba's on-disk cache
afterwards.  With fast-math, a kernel calling a separately compiled kernel rounded differently
in the two cases (the first run of a fresh install gave other messages than every later run);
the helpers are now inlined into their callers (``sogp_kernels._jit_inline``).  Two child
processes share one empty cache directory: the first compiles everything, the second loads it.
"""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys

from inverse_dynamics_learner import sogp_kernels
import pytest

#: a default-style learner (adaptive prior, std guard, prior refreshes, hyperparameter
#: segments) on the Puma 560; prints one SHA-256 over every prediction and hyperparameter
_WORKLOAD = r"""
import hashlib
import numpy as np
from inverse_dynamics_learner.adaptive_prior import AdaptiveRigidBodyPrior
from inverse_dynamics_learner.learner import SogpLearner
from inverse_dynamics_learner.priors import RigidBodyPrior
from sim_node.puma560 import build_model, default_puma560

base = RigidBodyPrior(build_model(default_puma560()), 'full')
learner = SogpLearner(6, AdaptiveRigidBodyPrior.from_prior(base), max_basis=20,
                      prior_refresh_samples=50, replay_size=200, std_guard=1.0)
rng = np.random.default_rng(3)
t = np.linspace(0.0, 4.0, 400)[:, None]
phase = rng.uniform(0, 2 * np.pi, 6)
q = np.sin(1.3 * t + phase)
qd = 1.3 * np.cos(1.3 * t + phase)
qdd = -1.69 * q
tau = base(np.hstack([q, qd, qdd])) * 1.1 + 0.3 * np.tanh(qd / 0.05)
h = hashlib.sha256()
for k in range(400):
    learner.observe(q[k], qd[k], qdd[k], tau[k])
    learner.tick()
    m, s = learner.predict(q[k:k + 5], qd[k:k + 5], qdd[k:k + 5])
    h.update(m.tobytes())
    h.update(s.tobytes())
for kern in learner.gp.kernels:
    h.update(np.asarray(kern.log_params).tobytes())
h.update(learner.prior.estimate().tobytes())
print(h.hexdigest(), sum(a.n_evaluations for a in learner._adapters),
      learner.n_prior_refreshes)
"""


@pytest.mark.skipif(not sogp_kernels.AVAILABLE, reason='numba not importable')
def test_fresh_compile_and_cache_load_give_the_same_numbers(tmp_path: Path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / 'numba_cache'),
               OPENBLAS_NUM_THREADS='1', OMP_NUM_THREADS='1', MKL_NUM_THREADS='1')
    root = Path(__file__).resolve().parents[1]
    outputs = []
    for _ in range(2):
        proc = subprocess.run([sys.executable, '-c', _WORKLOAD], env=env, cwd=root,
                              capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stderr[-2000:]
        outputs.append(proc.stdout.split())
    assert any((tmp_path / 'numba_cache').rglob('*.nbi'))  # the second run loaded a cache
    digest, evaluations, refreshes = outputs[0]
    assert int(evaluations) > 0 and int(refreshes) > 0  # segments and refresh builds ran
    assert outputs[1] == outputs[0]
