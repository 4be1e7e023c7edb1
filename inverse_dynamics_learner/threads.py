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
Pin the BLAS/OpenMP thread pools of the process (threadpoolctl), for every entry point.

The learner's linear algebra is on matrices of 35–200 rows: a multi-threaded OpenBLAS only adds
synchronisation, and on a loaded machine a spinning pool thread costs whole scheduler slices
(measured on real robot data: 13 ms per observe + tick with the default threads against 1.9 ms
with one thread, issue 12).  ``invdyn`` sets ``OPENBLAS_NUM_THREADS`` before numpy loads, but
library users and the ROS nodes start with the default pools, so ``SogpLearner`` calls
``limit_blas_threads`` at construction (parameter ``blas_threads``, config
``learner.sogp.blas_threads``).  The limit is process wide (the pools are), and it is set once,
not around each call: threadpoolctl's context manager costs ~0.1–1 ms per entry.
"""

from __future__ import annotations

import logging

_LOG = logging.getLogger(__name__)

try:
    import threadpoolctl
except ImportError:  # pragma: no cover - exercised only where threadpoolctl is missing
    threadpoolctl = None

_warned = False


def limit_blas_threads(threads: int | None) -> bool:
    """
    Limit every BLAS and OpenMP thread pool loaded in this process to ``threads`` threads.

    ``threads`` ≥ 1, or None/0 to leave the pools as they are.  Returns True when a limit was
    applied; False when not asked to or threadpoolctl is missing (logged once).  ValueError for
    anything other than an integer ≥ 0 or None.
    """
    if threads is None:
        return False
    if isinstance(threads, bool) or int(threads) != threads or threads < 0:
        raise ValueError(f'blas_threads must be an integer >= 0 (0 = unchanged), got {threads!r}')
    if threads == 0:
        return False
    global _warned
    if threadpoolctl is None:
        if not _warned:
            _LOG.warning('threadpoolctl not importable: BLAS threads not limited to %d (set '
                         'OPENBLAS_NUM_THREADS=%d before starting Python)', threads, threads)
            _warned = True
        return False
    threadpoolctl.threadpool_limits(limits=int(threads))
    return True


def blas_thread_counts() -> list[int]:
    """Return the current number of threads of each loaded BLAS/OpenMP pool (threadpoolctl)."""
    if threadpoolctl is None:
        return []
    return [int(info['num_threads']) for info in threadpoolctl.threadpool_info()]
