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


"""Tests of the delayed local-polynomial acceleration estimator."""

from inverse_dynamics_learner.acceleration import AccelerationEstimator, SampleEstimator
import numpy as np
import pytest


def _feed(est, times, q, qd, effort):
    for k, t in enumerate(times):
        est.push(int(round(t * 1e9)), q[k], qd[k], effort[k])


def test_recovers_analytic_acceleration_of_smooth_motion():
    dt = 1e-3
    times = np.arange(0, 0.05, dt)
    w = np.array([3.0, 5.0])
    q = np.sin(np.outer(times, w))
    qd = np.cos(np.outer(times, w)) * w
    effort = np.zeros_like(q)
    est = AccelerationEstimator(2, half_window=5)
    _feed(est, times, q, qd, effort)
    sample = est.estimate()
    tc = sample.stamp_ns * 1e-9
    assert tc == pytest.approx(times[-1 - 5])
    truth = -np.sin(w * tc) * w**2
    # Quadratic fit over +-5 ms of a sinusoid: error O(h^2 * w^4 * ...) << 1e-3 rad/s^2.
    np.testing.assert_allclose(sample.qdd, truth, atol=1e-3)
    np.testing.assert_allclose(sample.q, np.sin(w * tc))


def test_irregular_stamps_use_actual_times():
    rng = np.random.default_rng(0)
    times = np.round(np.cumsum(rng.uniform(0.5e-3, 1.5e-3, size=20)) * 1e9) * 1e-9
    a = np.array([2.0, -1.0, 0.5])
    qd = np.outer(times, a) + 0.3  # constant acceleration a
    q = np.zeros_like(qd)
    est = AccelerationEstimator(3, half_window=4)
    _feed(est, times, q, qd, np.ones_like(q))
    np.testing.assert_allclose(est.estimate().qdd, a, rtol=1e-9)


def test_torque_pairing_is_mean_of_centre_and_next_effort():
    times = np.arange(11) * 1e-3
    effort = np.arange(11, dtype=float)[:, None] * np.ones((1, 2))
    est = AccelerationEstimator(2, half_window=5)
    _feed(est, times, np.zeros((11, 2)), np.zeros((11, 2)), effort)
    np.testing.assert_allclose(est.estimate().tau, [5.5, 5.5])


def test_not_ready_until_window_full_and_bad_input_leaves_state():
    est = AccelerationEstimator(2, half_window=2)
    for k in range(4):
        est.push(k * 1000, np.zeros(2), np.zeros(2), np.zeros(2))
        assert est.estimate() is None
    with pytest.raises(ValueError, match='stamp_ns must increase'):
        est.push(3000, np.zeros(2), np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match='qd must be finite'):
        est.push(5000, np.zeros(2), np.array([np.nan, 0.0]), np.zeros(2))
    with pytest.raises(ValueError, match=r'q must have shape \(2,\)'):
        est.push(5000, np.zeros(3), np.zeros(2), np.zeros(2))
    assert not est.ready()
    est.push(4000, np.zeros(2), np.ones(2), np.zeros(2))
    assert est.ready()


def test_rejected_state_with_a_full_window_leaves_the_estimate_unchanged():
    est = AccelerationEstimator(2, half_window=2)
    for k in range(7):
        est.push(k * 1000, np.full(2, k * 0.1), np.full(2, k * 0.01), np.full(2, float(k)))
    before = est.estimate()
    with pytest.raises(ValueError, match='effort must be finite'):
        est.push(8000, np.zeros(2), np.zeros(2), np.array([1.0, np.inf]))
    with pytest.raises(ValueError, match=r'qd must have shape \(2,\)'):
        est.push(8000, np.zeros(2), np.zeros(3), np.zeros(2))
    after = est.estimate()
    assert after.stamp_ns == before.stamp_ns
    for field in ('q', 'qd', 'qdd', 'tau'):
        np.testing.assert_array_equal(getattr(after, field), getattr(before, field))


# ---------------------------------------------------------------- the time-windowed estimator
def _integrate_piecewise_constant(rng, n, steps, dt_range=(0.3e-3, 2e-3)):
    """Exact motion under a piecewise-constant acceleration a_k on (t_{k-1}, t_k]."""
    t = np.r_[0.0, np.cumsum(rng.uniform(*dt_range, steps))]
    t = np.round(t * 1e9) * 1e-9
    dt = np.diff(t)
    a = rng.normal(size=(steps, n))
    q, v = np.zeros((steps + 1, n)), np.zeros((steps + 1, n))
    q[0], v[0] = 0.1, 0.3
    for k in range(steps):
        q[k + 1] = q[k] + v[k] * dt[k] + 0.5 * a[k] * dt[k] ** 2
        v[k + 1] = v[k] + a[k] * dt[k]
    return t, q, v, np.vstack([np.zeros((1, n)), a])


@pytest.mark.parametrize('source', ['position', 'velocity'])
def test_weights_pair_the_torque_exactly_with_the_estimated_acceleration(source):
    # Torque = acceleration held over each step (unit inertia): q̈̂ = Σ w_k a_k must equal τ̂
    # exactly, with irregular stamps, and Σ w = 1.
    rng = np.random.default_rng(3)
    t, q, v, a = _integrate_piecewise_constant(rng, 2, 60)
    est = SampleEstimator(2, window=0.04, source=source, max_gap=0.01)
    _feed(est, t, q, v, a)
    s = est.estimate()
    np.testing.assert_allclose(s.tau, s.qdd, rtol=1e-9, atol=1e-12)
    assert est.last_weights.sum() == pytest.approx(1.0, abs=1e-12)
    # a non-trivial filter: the weights spread over the window, not on one step
    assert est.last_weights.max() < 0.2


@pytest.mark.parametrize('source', ['position', 'velocity'])
def test_exact_for_a_cubic_motion_at_the_window_centre(source):
    rng = np.random.default_rng(4)
    times = np.round(np.cumsum(rng.uniform(0.5e-3, 3e-3, 40)) * 1e9) * 1e-9
    c = np.array([[0.2, -0.1], [1.0, 0.5], [3.0, -2.0], [7.0, 4.0]])  # q = Σ c_p t^p
    q = sum(c[p] * times[:, None] ** p for p in range(4))
    qd = sum(p * c[p] * times[:, None] ** (p - 1) for p in range(1, 4))
    est = SampleEstimator(2, window=0.05, order=3, source=source, min_messages=8)
    _feed(est, times, q, qd, np.zeros_like(q))
    s = est.estimate()
    tc = s.stamp_ns * 1e-9
    assert tc == pytest.approx(0.5 * (times[-1] + times[np.searchsorted(times, times[-1] - 0.05)]),
                               abs=1e-9)
    np.testing.assert_allclose(s.q, sum(c[p] * tc**p for p in range(4)), atol=1e-12)
    np.testing.assert_allclose(s.qd, sum(p * c[p] * tc ** (p - 1) for p in range(1, 4)),
                               atol=1e-9)
    np.testing.assert_allclose(s.qdd, 2 * c[2] + 6 * c[3] * tc, atol=1e-7)


def test_too_few_messages_gap_and_short_windows_give_no_sample_and_are_counted():
    est = SampleEstimator(1, window=0.04, min_messages=8)
    z = np.zeros(1)
    for k in range(5):  # 5 messages over 40 ms: too few
        est.push(k * 10_000_000, z, z, z)
    assert est.estimate() is None and est.skipped['too_few_messages'] == 1
    est.reset()
    for k in range(20):  # 20 messages over 19 ms: span < half the window
        est.push(100_000_000 + k * 1_000_000, z, z, z)
    assert est.estimate() is None and est.skipped['too_short'] == 1
    est.reset()
    stamps = [200e6 + k * 1e6 for k in range(15)] + [240e6 + k * 1e6 for k in range(15)]
    for st in stamps:  # a 26 ms hole in a 40 ms window
        est.push(int(st), z, z, z)
    assert est.estimate() is None and est.skipped['gap'] == 1
    for k in range(30):  # 1 ms spacing again: the hole has left the window
        est.push(int(255e6 + k * 1e6), z, z, z)
    assert est.estimate() is not None


def test_sample_estimator_rejects_bad_input_and_parameters():
    est = SampleEstimator(2)
    est.push(1000, np.zeros(2), np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match='stamp_ns must increase'):
        est.push(1000, np.zeros(2), np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match='effort must be finite'):
        est.push(2000, np.zeros(2), np.zeros(2), np.array([np.nan, 0]))
    with pytest.raises(ValueError, match='window must be a duration'):
        SampleEstimator(2, window=0)
    with pytest.raises(ValueError, match='source must be one of'):
        SampleEstimator(2, source='effort')
    with pytest.raises(ValueError, match='min_messages must be'):
        SampleEstimator(2, min_messages=3)


def _labels(stream, est, every=10, skip=100):
    """
    Per sample: estimator output, the plant's truth and the label error.

    The label error is τ̂ − ID(q̂, q̇̂, q̈̂).
    """
    rows = []
    for i, (st, q, qd, e) in enumerate(zip(stream.stamps_ns, stream.q, stream.qd,
                                           stream.effort, strict=True)):
        est.push(int(st), q, qd, e)
        if i % every or i < skip:
            continue
        s = est.estimate()
        if s is None:
            continue
        row = {'s': s, 'label': s.tau - stream.dynamics.rnea(s.q, s.qd, s.qdd)}
        row['q'], row['qd'], _ = stream.truth_at(s.stamp_ns * 1e-9)
        if isinstance(est, SampleEstimator):
            w, c = est.last_weights, est.last_coefficients
            ts = est._stamps[est._window_indices()] * 1e-9
            k = np.searchsorted(stream.t, ts)
            # kernel-smoothed TRUE acceleration: mean acceleration of each message interval
            a_bar = np.diff(stream.qd_true[k], axis=0) / np.diff(ts)[:, None]
            row['qdd_smoothed'] = w @ a_bar
            M = np.array(pinocchio_mass(stream, s.q))
            # predicted label std from the noise levels: torque noise Σ w_k n_k and the
            # quantisation error δ/√12 of each position through c and M(q)
            row['std'] = np.sqrt((0.5 * np.linalg.norm(w)) ** 2
                                 + np.linalg.norm(c) ** 2 * (M**2) @ (stream.quantum**2 / 12))
            row['qdd_std'] = np.linalg.norm(c) * stream.quantum / np.sqrt(12)
        rows.append(row)
    return rows


def pinocchio_mass(stream, q):
    """Joint-space mass matrix of the plant at q, (n, n) kg·m²."""
    import pinocchio as pin

    dyn = stream.dynamics
    M = pin.crba(dyn.model, dyn.data, q)
    return np.triu(M) + np.triu(M, 1).T


@pytest.fixture(scope='module')
def realistic():
    from realistic_sensing import realistic_stream

    return realistic_stream(duration=2.5, seed=1)


def test_against_the_plant_truth_under_realistic_sensing(realistic):
    stream = realistic
    rows = _labels(stream, SampleEstimator(6, window=0.04))
    assert len(rows) > 150
    err = lambda key: np.array([r['s'].__getattribute__(key) - r[key] for r in rows])  # noqa
    rms = lambda a: np.sqrt(np.mean(a**2, axis=0))  # noqa: E731
    # q: the fit averages the quantisation error (δ/√12 per raw sample) down
    assert np.all(rms(err('q')) < 0.5 * stream.quantum / np.sqrt(12))
    # q̇: within a few quantisation steps per window; the raw drive velocity lags by ~1.5 ms
    raw_qd_err = rms(stream.qd - np.array(
        [stream.truth_at(t * 1e-9)[1] for t in stream.stamps_ns]))
    assert np.all(rms(err('qd')) < 0.2 * raw_qd_err)
    # q̈ against the kernel-smoothed true acceleration; bound: 3 x the quantisation-predicted std
    qdd_err = np.array([r['s'].qdd - r['qdd_smoothed'] for r in rows])
    qdd_std = np.sqrt(np.mean([r['qdd_std'] ** 2 for r in rows], axis=0))
    assert np.all(rms(qdd_err) < 3.0 * qdd_std + 0.02)
    # the label: τ̂ − ID_plant(q̂, q̇̂, q̈̂) against the std predicted from the noise levels
    label = np.array([r['label'] for r in rows])
    predicted = np.sqrt(np.mean([r['std'] ** 2 for r in rows], axis=0))
    assert np.all(rms(label) < 2.0 * predicted + 0.02), (rms(label), predicted)
    assert np.all(rms(label) > 0.3 * predicted)  # the bound is not vacuous


def test_clearly_better_than_the_legacy_estimator_under_realistic_sensing(realistic):
    rms = lambda rows: np.sqrt(np.mean([r['label'] ** 2 for r in rows], axis=0))  # noqa: E731
    new = rms(_labels(realistic, SampleEstimator(6, window=0.04)))
    old = rms(_labels(realistic, AccelerationEstimator(6, half_window=5)))
    assert np.all(new < old / 3), (new, old)


def test_filter_weights_remove_the_torque_jitter_that_the_centre_mean_keeps():
    # Ideal sensing (exact q, q̇, effort = applied torque) with 0.5 N·m per-step torque jitter:
    # the legacy centre-mean pairing errs by ~0.5/√2 N·m; the weights w_k = Δt·Σ_{i≥k} c_i of the
    # same velocity differentiator (h = 5) leave only the O(window) variation of the dynamics.
    from realistic_sensing import realistic_stream

    stream = realistic_stream(duration=1.0, h=1e-3, ideal_sensing=True, seed=2)
    rms = lambda rows: np.sqrt(np.mean([r['label'] ** 2 for r in rows], axis=0))  # noqa: E731
    old = rms(_labels(stream, AccelerationEstimator(6, half_window=5), skip=50))
    vel = rms(_labels(stream, SampleEstimator(6, 0.010, order=2, source='velocity'), skip=50))
    pos = rms(_labels(stream, SampleEstimator(6, 0.010, order=3), skip=50))
    assert np.all(old > 0.5 / np.sqrt(2) * 0.6)
    assert np.all(vel < 2e-2 * old)
    # positions of the plant's semi-implicit Euler step (q += h·q̇_new) differ from continuous
    # motion by a·h²/2 per step, which the position kernel assumes: a small residual remains
    assert np.all(pos < 0.2 * old)
