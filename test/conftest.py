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
Test-suite setup: single-threaded BLAS before numpy loads.

The learners work on small matrices (tens of rows) where OpenBLAS threads only add overhead and,
on the 2-core CI machine, contention between numpy's and scipy's separate thread pools.
"""

import os

for _var in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ.setdefault(_var, '1')

import pytest  # noqa: E402


@pytest.fixture
def nlml_phases(monkeypatch):
    """
    Count NLML evaluations ('evaluations') and the phases run of them ('phases').

    Wraps ``NLMLObjective.phases`` (every evaluation, called or run ahead phase by phase) and
    ``evaluate_unchecked`` (a call in one piece: all phases); the counts are a dict the test
    reads before and after the calls it checks.
    """
    import inverse_dynamics_learner.nlml as nlml_module

    calls = {'evaluations': 0, 'phases': 0}
    original = nlml_module.NLMLObjective.phases

    def counting(self, log_params):
        calls['evaluations'] += 1
        inner = original(self, log_params)
        while True:
            calls['phases'] += 1
            try:
                next(inner)
            except StopIteration as stop:
                return stop.value
            yield

    direct = nlml_module.NLMLObjective.evaluate_unchecked

    def counting_direct(self, lp, extreme=True):
        if self.direct:  # the four phases in one piece (else it runs `phases`, counted above)
            calls['evaluations'] += 1
            calls['phases'] += nlml_module.EVALUATION_PHASES
        return direct(self, lp, extreme)

    monkeypatch.setattr(nlml_module.NLMLObjective, 'phases', counting)
    monkeypatch.setattr(nlml_module.NLMLObjective, 'evaluate_unchecked', counting_direct)
    return calls
