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
The learner component's 1 kHz input path (sixth pass) against its reference paths.

The batched joint-state decode, the estimator's checked push and its window read as ring views
must give exactly what the one-message-at-a-time path and the index gathers give: the same
bytes, the same counters, the same errors.
"""

import dataclasses

from inverse_dynamics_learner import ros_messages as rm
from inverse_dynamics_learner.acceleration import _sample, SampleEstimator, TrainingSample
from inverse_dynamics_learner.learner_component import JOINT_STATES, LearnerComponent
import numpy as np
import pytest
from stubs import RecordingLearner

NAMES = [f'joint_{i + 1}' for i in range(3)]


def _component(capacity_messages=None):
    comp = LearnerComponent(RecordingLearner(3), NAMES, update_rate_hz=100.0,
                            sample_window=0.012, sample_min_messages=8, report_timing=False)
    if capacity_messages is not None:  # a small ring, so that the runs wrap around it often
        comp._estimator = SampleEstimator(3, window=0.012, min_messages=8,
                                          capacity=capacity_messages)
    return comp


def _ring(est):
    """Return the buffered states, oldest first (bytes), their count and the last stamp."""
    idx = (est._head - est._count + np.arange(est._count)) % est._ring_size
    return tuple(getattr(est, a)[idx].tobytes() for a in ('_stamps', '_q', '_qd', '_effort')) \
        + (est._count, int(est._last_stamp))


def _odd_but_valid(rng, msg):
    """Give one field of ``msg`` another form of n float values (the parser converts it)."""
    field = ('position', 'velocity', 'effort')[int(rng.integers(3))]
    values = getattr(msg, field)
    kind = int(rng.integers(5))
    if kind == 0:
        setattr(msg, field, values.astype(np.float32))
    elif kind == 1:
        setattr(msg, field, values.tolist())                  # a Python list
    elif kind == 2:
        setattr(msg, field, np.repeat(values, 2)[::2])        # a strided view
    elif kind == 3:
        setattr(msg, field, np.round(values * 10).astype(np.int64))
    else:
        setattr(msg, field, [int(v) for v in np.round(values * 10)])


def _odd_and_invalid(rng, msg):
    """Give ``msg`` a field the parser rejects (or a stamp of another type)."""
    field = ('position', 'velocity', 'effort')[int(rng.integers(3))]
    values = getattr(msg, field)
    kind = int(rng.integers(6))
    if kind == 0:
        setattr(msg, field, values[:, None])                  # (n, 1)
    elif kind == 1:
        setattr(msg, field, np.array([str(v) for v in values]))
    elif kind == 2:
        setattr(msg, field, None)
    elif kind == 3:
        bad = values.copy()
        bad[1] = -np.inf
        setattr(msg, field, bad)
    elif kind == 4:
        setattr(msg, field, np.concatenate([values, values]))
    else:
        setattr(msg, field, np.zeros(0))


@pytest.mark.parametrize('capacity', [None, 37])
@pytest.mark.parametrize('seed', [0, 1])
def test_batched_decode_equals_the_per_message_path_for_odd_fields(seed, capacity):
    rng = np.random.default_rng(seed)
    fast, ref = _component(capacity), _component(capacity)
    t = 0
    for tick in range(1, 60):
        msgs = []
        while t < tick * 10_000_000:
            t += 1_000_000 + int(rng.integers(0, 300_000))
            msgs.append(rm.joint_state(t, NAMES, *rng.normal(size=(3, 3))))
        roll = rng.random()
        if roll < 0.2:
            _odd_but_valid(rng, msgs[int(rng.integers(len(msgs)))])
        elif roll < 0.35:
            _odd_and_invalid(rng, msgs[int(rng.integers(len(msgs)))])
        elif roll < 0.4:  # a repeated stamp inside the batch
            i = int(rng.integers(1, len(msgs)))
            msgs[i].header.stamp = msgs[i - 1].header.stamp
        for m in msgs:
            fast.receive(JOINT_STATES, m)
            ref.on_joint_state(m)
        fast.update(tick * 10_000_000)
        ref.update(tick * 10_000_000)
        assert _ring(fast._estimator) == _ring(ref._estimator)
        assert fast._last_js_stamp == ref._last_js_stamp
    assert fast.rejected == ref.rejected and sum(ref.rejected.values()) >= 3
    a, b = np.array(fast.learner.samples), np.array(ref.learner.samples)
    assert a.shape == b.shape and len(a) > 30 and a.tobytes() == b.tobytes()


def test_a_whole_batch_of_odd_valid_fields_is_taken_with_the_parsed_values():
    rng = np.random.default_rng(7)
    fast, ref = _component(), _component()
    msgs = [rm.joint_state(1_000_000 * (i + 1), NAMES, *rng.normal(size=(3, 3)))
            for i in range(12)]
    for m in msgs:
        m.position = m.position.astype(np.float32)   # every message: float32 positions
        m.effort = m.effort.tolist()                 # and a list of efforts
        ref.on_joint_state(m)
    assert fast._push_batch([]) is False
    assert fast._push_batch(msgs) is True  # taken in one piece, with the parser's values
    assert _ring(fast.estimator) == _ring(ref.estimator)
    assert not fast.rejected and not ref.rejected


def _states(rng, count, start_ns=0):
    stamps = start_ns + 1_000_000 * np.arange(1, count + 1) + rng.integers(0, 400_000, count)
    return [(int(s), rng.normal(size=3), rng.normal(size=3), rng.normal(size=3))
            for s in stamps]


@pytest.mark.parametrize('capacity', [16, 50, 1024])
def test_checked_push_equals_push_one_by_one_across_the_wrap_and_beyond_the_capacity(capacity):
    rng = np.random.default_rng(capacity)
    one = SampleEstimator(3, window=0.012, min_messages=8, capacity=capacity)
    many = SampleEstimator(3, window=0.012, min_messages=8, capacity=capacity)
    states = _states(rng, 3 * capacity + 5)
    k = 0
    while k < len(states):
        size = int(rng.choice([1, 7, capacity - 1, capacity + 3]))
        batch = states[k:k + size]
        k += size
        for s in batch:
            one.push(*s)
        q, qd, e = (np.stack([s[i] for s in batch]) for i in (1, 2, 3))
        many._push_checked([s[0] for s in batch], q, qd, e)
        assert _ring(one) == _ring(many)
    last = int(many._last_stamp)
    before = _ring(many)
    with pytest.raises(ValueError, match='increase'):
        many._push_checked([last, last + 5], q[:2], q[:2], q[:2])
    assert _ring(many) == before


class _GatherEstimator(SampleEstimator):
    """The reference: the window's indices from a search of the whole ordered ring, gathered."""

    def _window_span(self):
        return None

    def _window_indices(self):
        c = self._count
        idx = (self._head - c + np.arange(c)) % self.capacity
        first = np.searchsorted(self._stamps[idx], self._last_stamp - self._window_ns)
        return idx[first:]


@pytest.mark.parametrize('source', ['position', 'velocity'])
@pytest.mark.parametrize('capacity', [20, 64, 1024])
def test_window_read_as_ring_views_is_bit_for_bit_the_gathered_window(source, capacity):
    rng = np.random.default_rng(11)
    kw = {'window': 0.012, 'min_messages': 8, 'capacity': capacity, 'source': source}
    fast, ref = SampleEstimator(3, **kw), _GatherEstimator(3, **kw)
    t = 0
    for step in range(900):
        # a steady rate (the reused fit), jitter (fresh fits), now and then a gap
        t += 1_000_000 if (step // 50) % 2 == 0 else 1_000_000 + int(rng.integers(0, 300_000))
        if step % 211 == 0:
            t += 5_000_000
        s = (t, rng.normal(size=3), rng.normal(size=3), rng.normal(size=3))
        fast.push(*s)
        ref.push(*s)
        a, b = fast.estimate(), ref.estimate()
        assert (a is None) == (b is None)
        if a is not None:
            assert a.stamp_ns == b.stamp_ns
            for x, y in zip((a.q, a.qd, a.qdd, a.tau), (b.q, b.qd, b.qdd, b.tau), strict=True):
                assert x.tobytes() == y.tobytes()
            assert fast.last_weights.tobytes() == ref.last_weights.tobytes()
    assert fast.skipped == ref.skipped and set(ref.skipped) >= {'too_few_messages', 'gap'}


def test_the_fast_sample_is_the_frozen_dataclass():
    q, qd, qdd, tau = (np.arange(3.0) + k for k in range(4))
    fast, ref = _sample(5, q, qd, qdd, tau), TrainingSample(5, q, qd, qdd, tau)
    assert type(fast) is TrainingSample and fast == ref and hash(fast.stamp_ns) == 5
    assert dataclasses.asdict(fast).keys() == dataclasses.asdict(ref).keys()
    assert all(getattr(fast, f.name) is getattr(ref, f.name)
               for f in dataclasses.fields(TrainingSample))
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.q = qd


# --------------------------------------------------------------------------- learner inputs
def _reference_joint_inputs(q, qd, qdd, n):
    """Return X and single as the general path defines them: converted, then stacked."""
    arrs = [np.asarray(v, dtype=np.float64) for v in (q, qd, qdd)]
    single = arrs[0].ndim == 1
    return (np.concatenate(arrs)[None, :] if single else np.hstack(arrs)), single


@pytest.mark.parametrize('shape', [(3,), (7, 3), (1, 3)])
def test_joint_inputs_fast_paths_equal_the_general_path(shape):
    from inverse_dynamics_learner.inputs import joint_inputs

    rng = np.random.default_rng(3)
    q, qd, qdd = (rng.normal(size=shape) for _ in range(3))
    for args in ((q, qd, qdd), (q.astype(np.float32), qd, qdd), (q.tolist(), qd, qdd),
                 (np.asfortranarray(q), qd, qdd), (q, qd.astype('>f8'), qdd)):
        X, single = joint_inputs(*args, 3)
        X_ref, single_ref = _reference_joint_inputs(*args, 3)
        assert single == single_ref and X.dtype == np.float64 and X.flags.c_contiguous
        assert X.tobytes() == X_ref.tobytes()
    for bad, match in (((np.full(shape, np.nan), qd, qdd), 'q must be finite'),
                       ((q, np.full(shape, np.inf), qdd), 'qd must be finite'),
                       ((q, qd, np.zeros(shape[:-1] + (4,))), 'qdd must have shape'),
                       ((q, qd[..., :2], qdd), 'qd must have shape')):
        with pytest.raises(ValueError, match=match):
            joint_inputs(*bad, 3)
    if len(shape) == 2:
        with pytest.raises(ValueError, match='same shape'):
            joint_inputs(q, np.vstack([qd, qd]), qdd, 3)


class _CountingPrior:
    """A plain callable prior (no evaluate_unchecked): X (N, 3n) -> (N, n), calls counted."""

    def __init__(self, n):
        self.n, self.calls = n, 0

    def __call__(self, X):
        self.calls += 1
        return np.asarray(X)[:, :self.n] * 2.0 + np.asarray(X)[:, 2 * self.n:]


def _priors():
    from inverse_dynamics_learner.priors import RigidBodyPrior, ZeroPrior
    from sim_node.puma560 import build_model, default_puma560

    model = build_model(default_puma560())
    return [ZeroPrior(6), RigidBodyPrior(model, friction='urdf'),
            RigidBodyPrior(model, mode='gravity', compiled=False), _CountingPrior(6)]


@pytest.mark.parametrize('which', range(4))
def test_prior_only_predict_without_the_second_check_is_the_prior(which):
    from inverse_dynamics_learner.prior_only import PriorOnlyLearner

    prior = _priors()[which]
    learner = PriorOnlyLearner(6, prior)
    rng = np.random.default_rng(which)
    q, qd, qdd = (rng.normal(size=(10, 6)) for _ in range(3))
    tau, std = learner.predict(q, qd, qdd)
    ref = np.asarray(prior(np.hstack([q, qd, qdd])), dtype=float)
    assert tau.tobytes() == ref.tobytes() and tau.shape == (10, 6)
    assert std.shape == (10, 6) and not std.any()
    one, one_std = learner.predict(q[3], qd[3], qdd[3])
    assert one.tobytes() == ref[3].tobytes() and one_std.shape == (6,)
    with pytest.raises(ValueError, match='qd must be finite'):
        learner.predict(q, np.full((10, 6), np.nan), qdd)


def test_prior_only_observe_fast_path_counts_and_the_general_path_raises():
    from inverse_dynamics_learner.prior_only import PriorOnlyLearner
    from inverse_dynamics_learner.priors import ZeroPrior

    learner = PriorOnlyLearner(6, ZeroPrior(6))
    ok = np.ones(6)
    learner.observe(ok, ok, ok, ok)
    learner.observe(ok.tolist(), ok, ok, ok.astype(np.float32))  # the general path
    learner.observe(ok, ok, np.full(6, 1e308), np.full(6, 1e308))  # an overflowing sum: exact
    assert learner.samples_seen == 3
    for args, match in (((ok, ok, ok, np.r_[ok[:5], np.nan]), 'tau must be a finite'),
                        ((ok, ok, ok, np.r_[np.inf, -np.inf, ok[:4]]), 'tau must be a finite'),
                        ((ok, np.r_[np.nan, ok[:5]], ok, ok), 'qd must be finite'),
                        ((ok, ok, ok, ok[:5]), 'tau must be a finite'),
                        ((ok[:5], ok[:5], ok[:5], ok[:5]), 'q must have shape')):
        with pytest.raises(ValueError, match=match):
            learner.observe(*args)
    assert learner.samples_seen == 3


# --------------------------------------------------------------------------- sogp observe
@pytest.mark.skipif(not __import__('inverse_dynamics_learner.sogp_kernels',
                                   fromlist=['AVAILABLE']).AVAILABLE, reason='needs numba')
def test_observe_row_is_looked_up_for_the_prior_in_use_and_gives_the_general_path():
    from inverse_dynamics_learner.adaptive_prior import AdaptiveRigidBodyPrior
    from inverse_dynamics_learner.learner import SogpLearner
    from inverse_dynamics_learner.priors import RigidBodyPrior
    from sim_node.puma560 import build_model, default_puma560

    model = build_model(default_puma560())

    def learner():
        prior = AdaptiveRigidBodyPrior.from_prior(RigidBodyPrior(model, 'full'))
        return SogpLearner(6, prior, max_basis=8, replay_size=40, window=0)

    fast, ref, other = learner(), learner(), learner()
    rng = np.random.default_rng(5)
    for k in range(30):
        q, qd, qdd = rng.normal(size=(3, 6))
        tau = rng.normal(size=6) * 5
        if k == 10:  # another prior's method: its own observe_row, not the cached one
            fast._evaluate_and_update = other.prior.evaluate_and_update
        fast.observe(q, qd, qdd, tau)
        ref._evaluate_and_update(np.concatenate([q, qd, qdd])[None, :].copy(), tau[None, :])
        prior = other.prior if k == 10 else fast.prior
        assert fast._observe_row_of(fast._evaluate_and_update).__self__ is prior
        fast._evaluate_and_update = fast.prior.evaluate_and_update
    # the prior's information after the rows folded through observe_row, and through the
    # checked evaluate_and_update (sample 10 went to the other prior)
    assert fast.prior.n_rows.sum() + other.prior.n_rows.sum() == ref.prior.n_rows.sum()
    assert 0 < other.prior.n_rows.sum() <= 6
    assert fast._observe_row_of(lambda X, T: X) is None  # a plain function: no observe_row
