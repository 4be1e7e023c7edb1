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


"""Tests of the statistics over seeds (``sim_node.seed_stats``) against hand-computed values."""

from __future__ import annotations

import statistics

import numpy as np
import pytest
from sim_node import seed_stats


def _table(ct: float, sogp: float, scale: float = 1.0) -> list[dict]:
    return [
        {'controller': 'ct', 'phase': 'final', 'label': 'CT', 'paper': None,
         'ours': [ct * scale] * 6 + [ct * scale]},
        {'controller': 'sogp', 'phase': 'final', 'label': 'SOGP', 'paper': [0.5] * 7,
         'ours': [sogp * (j + 1) for j in range(6)] + [sogp * 3.5]},
    ]


def test_mean_sd_matches_statistics_module() -> None:
    """Mean and sample sd (ddof 1) equal Python's statistics.mean / stdev; one seed: sd 0."""
    values = [[1.0, 2.0], [2.0, 5.0], [4.0, 11.0]]
    mean, sd = seed_stats.mean_sd(values)
    for k in range(2):
        col = [v[k] for v in values]
        assert mean[k] == pytest.approx(statistics.mean(col))
        assert sd[k] == pytest.approx(statistics.stdev(col))
    mean1, sd1 = seed_stats.mean_sd([[3.0, 4.0]])
    assert mean1.tolist() == [3.0, 4.0] and sd1.tolist() == [0.0, 0.0]
    with pytest.raises(ValueError, match='values'):
        seed_stats.mean_sd([1.0, 2.0])


def test_aggregate_rows_and_ratios() -> None:
    """Row means over seeds; ratio to the model row per seed and its median."""
    tables = [_table(0.5, 0.1), _table(0.4, 0.2), _table(0.6, 0.05)]
    rows = seed_stats.aggregate_tables(tables)
    assert [r['controller'] for r in rows] == ['ct', 'sogp']
    sogp = rows[1]
    assert sogp['n_seeds'] == 3
    assert sogp['ours'][-1] == pytest.approx((0.35 + 0.7 + 0.175) / 3)
    expected = [0.35 / 0.5, 0.7 / 0.4, 0.175 / 0.6]
    assert sogp['ratio_to_model'] == pytest.approx(expected)
    assert sogp['ratio_to_model_median'] == pytest.approx(statistics.median(expected))
    assert rows[0]['ratio_to_model_median'] == pytest.approx(1.0)
    assert sogp['paper'] == [0.5] * 7  # passed through
    np.testing.assert_allclose(sogp['ours_per_seed'][2], tables[2][1]['ours'])


def test_aggregate_refuses_mismatched_tables() -> None:
    """Tables of different rows cannot be combined; an empty list is an error."""
    with pytest.raises(ValueError, match='rows'):
        seed_stats.aggregate_tables([_table(0.5, 0.1), _table(0.5, 0.1)[:1]])
    with pytest.raises(ValueError, match='at least one'):
        seed_stats.aggregate_tables([])
