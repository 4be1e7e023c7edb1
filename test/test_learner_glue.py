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
The compiled glue of ``SogpLearner.observe``/``predict`` gives the general path's numbers exactly.

The glue (``sogp_kernels.gp_input_row``/``gp_input_rows``/``combine_prediction``, the work
arrays of ``learner._Glue``, the unchecked prior and bank calls) must not change behaviour: a
learner fed through it and one forced through the general path (validation, ``joint_inputs``,
``gp_inputs``, ``_prior``, ``_guard_weight``) hold bit-identical state and predict
bit-identical torques and stds, for every kind of prior, with and without friction features,
std guard and stuck joints.  The kernels themselves are compared with the numpy expressions they
replace, and bad input still raises the general path's errors with the model unchanged.
"""

from __future__ import annotations

import copy

from inverse_dynamics_learner import sogp_kernels
from inverse_dynamics_learner.adaptive_prior import AdaptiveRigidBodyPrior
from inverse_dynamics_learner.learner import SogpLearner
from inverse_dynamics_learner.priors import RigidBodyPrior, ZeroPrior
from inverse_dynamics_learner.scaling import InputScaling
import numpy as np
import pytest
from sim_node.puma560 import build_model, default_puma560

pytestmark = pytest.mark.skipif(not sogp_kernels.AVAILABLE, reason='needs numba')

N = 6
MODEL = build_model(default_puma560())


def _custom_prior(X: np.ndarray) -> np.ndarray:
    """Return a plain callable prior (no ``evaluate_unchecked``): 2·sin(q), N·m."""
    return 2.0 * np.sin(X[:, :N])


def _prior(kind: str):
    if kind == 'adaptive':
        return AdaptiveRigidBodyPrior.from_prior(RigidBodyPrior(MODEL, 'full'))
    if kind == 'full':
        return RigidBodyPrior(MODEL, 'full', friction='urdf')
    if kind == 'gravity':
        return RigidBodyPrior(MODEL, 'gravity')
    if kind == 'zero':
        return ZeroPrior(N)
    return _custom_prior


def _stream(n: int, seed: int = 3) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 3.0, n)[:, None]
    phase = rng.uniform(0, 2 * np.pi, N)
    q = np.sin(1.3 * t + phase)
    qd = 1.3 * np.cos(1.3 * t + phase)
    qd[::7, 2] = 0.0  # joints at rest now and then (stuck labels, rows the prior rejects)
    qdd = -1.69 * q
    tau = RigidBodyPrior(MODEL, 'full')(np.hstack([q, qd, qdd])) * 1.1 + 0.3 * np.tanh(qd / 0.05)
    return q, qd, qdd, tau + 0.01 * rng.normal(size=tau.shape)


def _pair(kind: str, **options) -> tuple[SogpLearner, SogpLearner]:
    """Return the same learner twice: ``fast`` takes the glue, ``ref`` the general path."""
    made = []
    for _ in range(2):
        scaling = InputScaling(np.linspace(-0.2, 0.3, 3 * N), np.linspace(0.5, 3.0, 3 * N))
        made.append(SogpLearner(N, _prior(kind), max_basis=12, replay_size=120,
                                prior_refresh_samples=40, window=20, window_stride=3,
                                scaling=scaling, **options))
    fast, ref = made
    ref._observe_fast = lambda *args: False
    ref._predict_fast = lambda *args: None
    taken = {'observe': 0, 'predict': 0}

    def observe_fast(*args, _f=fast._observe_fast):
        done = _f(*args)
        taken['observe'] += bool(done)
        return done

    def predict_fast(*args, _f=fast._predict_fast):
        out = _f(*args)
        taken['predict'] += out is not None
        return out

    fast._observe_fast, fast._predict_fast, fast.taken = observe_fast, predict_fast, taken
    return fast, ref


def _assert_same_state(a: SogpLearner, b: SogpLearner) -> None:
    sa, sb = a.get_state_arrays(), b.get_state_arrays()
    assert sa.keys() == sb.keys()
    for k in sa:
        np.testing.assert_array_equal(sa[k], sb[k], err_msg=k)
    for k in ('_rb_x', '_rb_t', '_rb_z', '_rb_r', '_rb_m', '_win_z', '_win_r', '_win_id',
              '_win_m'):  # the raw buffers too (the saved replay rows are derived from them)
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k), err_msg=k)


def _assert_same_predictions(a: SogpLearner, b: SogpLearner, q, qd, qdd) -> None:
    for args in ((q[0], qd[0], qdd[0]), (q[:1], qd[:1], qdd[:1]), (q[:7], qd[:7], qdd[:7]),
                 (q[::2, :], qd[::2, :], qdd[::2, :])):  # the last: strided rows
        for fa, fb in ((a.predict, b.predict), (a.predict_mean, b.predict_mean)):
            out_a, out_b = fa(*args), fb(*args)
            for x, y in zip(np.atleast_1d(out_a), np.atleast_1d(out_b), strict=True):
                assert x.shape == y.shape and x.dtype == y.dtype
                np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize('kind, options', [
    ('adaptive', {'std_guard': 1.0}),  # the default realistic learner's form
    ('adaptive', {'std_guard': 0.0, 'friction_features': 0.0}),
    ('full', {'std_guard': 1.0, 'stuck_velocity': 0.05}),
    ('gravity', {'std_guard': 0.0}),
    ('full', {'std_guard': 2.0, 'friction_features': 0.0}),  # exponent 2: general predict
    ('zero', {}),
    ('custom', {'std_guard': 1.0}),  # a plain callable: observe glue, general predict
])
def test_glue_gives_the_general_paths_state_and_predictions_bit_for_bit(kind, options):
    fast, ref = _pair(kind, **options)
    q, qd, qdd, tau = _stream(260)
    for i in range(200):
        for learner in (fast, ref):
            learner.observe(q[i], qd[i], qdd[i], tau[i])
            learner.tick()
        if i % 25 == 0:
            _assert_same_predictions(fast, ref, q[i:i + 20], qd[i:i + 20], qdd[i:i + 20])
    _assert_same_state(fast, ref)
    _assert_same_predictions(fast, ref, q[200:], qd[200:], qdd[200:])
    assert fast.taken['observe'] == 200  # the glue was used, not the general path
    if kind == 'custom' or options.get('std_guard') == 2.0:
        assert fast.taken['predict'] == 0
    else:
        assert fast.taken['predict'] > 0
    if kind == 'adaptive':
        assert fast.n_prior_refreshes > 0 and fast.prior.n_rejected.sum() > 0
    if 'stuck_velocity' in options:
        assert fast.n_stuck_labels.sum() > 0


def _readonly(a: np.ndarray) -> np.ndarray:
    out = np.frombuffer(np.ascontiguousarray(a).tobytes()).reshape(a.shape)
    assert not out.flags.writeable
    return out


def _unaligned(a: np.ndarray) -> np.ndarray:
    buf = np.zeros(a.size * 8 + 1, np.uint8)
    out = buf[1:].view(np.float64).reshape(a.shape)
    out[...] = a
    assert not out.flags.aligned
    return out


def _strided(a: np.ndarray) -> np.ndarray:
    out = np.zeros(a.shape[:-1] + (2 * a.shape[-1],))[..., ::2]
    out[...] = a
    return out


def test_read_only_unaligned_and_strided_inputs_take_the_glue_with_the_same_results():
    # arrays decoded from a message buffer are read-only and may be unaligned
    fast, ref = _pair('adaptive', std_guard=1.0)
    q, qd, qdd, tau = _stream(120)
    for i in range(100):
        fast.observe(_readonly(q[i]), _unaligned(qd[i]), _strided(qdd[i]), _readonly(tau[i]))
        ref.observe(q[i], qd[i], qdd[i], tau[i])
        fast.tick()
        ref.tick()
    _assert_same_state(fast, ref)
    for conv in (_readonly, _unaligned, _strided):
        for args in ((q[100], qd[100], qdd[100]), (q[100:], qd[100:], qdd[100:])):
            for a, b in zip(fast.predict(*map(conv, args)), ref.predict(*args), strict=True):
                np.testing.assert_array_equal(a, b)
    assert fast.taken == {'observe': 100, 'predict': 6}


def test_a_copy_of_the_work_arrays_keeps_its_views():
    fast, _ = _pair('adaptive', std_guard=1.0)
    q, qd, qdd, tau = _stream(5)
    fast.observe(q[0], qd[0], qdd[0], tau[0])
    for g in (copy.deepcopy(fast._glue), copy.copy(fast._glue)):
        assert g is not fast._glue and g.x is not fast._glue.x
        g.x[:] = 1.0
        g.Z[0, :] = 2.0
        g.t[:] = 3.0
        assert np.all(g.X == 1.0) and np.all(g.z == 2.0) and np.all(g.F == 2.0)
        assert np.all(g.T == 3.0) and g.F.shape == (1, N)


@pytest.mark.parametrize('field, value, word', [
    ('q', np.r_[0.1, np.nan, 0, 0, 0, 0], 'q must be finite'),
    ('qd', np.r_[0.1, 0, 0, np.inf, 0, 0], 'qd must be finite'),
    ('qdd', np.zeros(5), 'qdd must have shape'),
    ('tau', np.r_[np.nan, 0, 0, 0, 0, 0], 'tau must be finite'),
    ('tau', np.zeros(7), 'tau must have shape'),
    ('q', np.zeros(6, np.float32), 'same shape'),  # float32 q, (N, 6) rest: general path
])
def test_bad_observation_through_the_glue_raises_and_changes_nothing(field, value, word):
    fast, _ = _pair('adaptive', std_guard=1.0)
    q, qd, qdd, tau = _stream(40)
    for i in range(30):
        fast.observe(q[i], qd[i], qdd[i], tau[i])
    args = {'q': q[30], 'qd': qd[30], 'qdd': qdd[30], 'tau': tau[30]}
    args[field] = value
    if word == 'same shape':
        args.update(qd=qd[:2], qdd=qdd[:2])
    before = fast.get_state_arrays()
    with pytest.raises(ValueError, match=word):
        fast.observe(**args)
    if word != 'same shape':
        with pytest.raises(ValueError, match=word):
            fast.predict(args['q'], args['qd'], args['qdd']) if field != 'tau' else (
                fast.observe(**args))
    after = fast.get_state_arrays()
    for k in before:
        np.testing.assert_array_equal(before[k], after[k], err_msg=k)


def _random_rows(rng, N_rows, n):
    scale = 10.0 ** rng.integers(-300, 300, (N_rows, n)) * rng.uniform(-1, 1, (N_rows, n))
    return np.where(rng.random((N_rows, n)) < 0.5, rng.normal(size=(N_rows, n)), scale)


def test_input_kernels_equal_the_numpy_expressions_they_replace():
    rng = np.random.default_rng(0)
    n, d = N, 3 * N
    sc = InputScaling(rng.normal(size=d), rng.uniform(0.01, 100, d))
    inv_v = 1.0 / 0.07
    for _ in range(50):
        Q, QD, QDD = (_random_rows(rng, 9, n) for _ in range(3))
        X = np.hstack([Q, QD, QDD])
        want = sc.transform(X)
        want_f = X[:, n:2 * n] * inv_v
        Xk, Zk = np.empty((9, d)), np.empty((9, d + n))
        assert sogp_kernels.gp_input_rows(Q, QD, QDD, sc.offset, sc._inv, inv_v, Xk, Zk)
        np.testing.assert_array_equal(Xk, X)
        np.testing.assert_array_equal(Zk, np.hstack([want, want_f]))
        Z3 = np.empty((9, d))
        assert sogp_kernels.gp_input_rows(Q, QD, QDD, sc.offset, sc._inv, inv_v, Xk, Z3)
        np.testing.assert_array_equal(Z3, want)
        tau = rng.normal(size=n)
        x, z, t = np.empty(d), np.empty(d + n), np.empty(n)
        assert sogp_kernels.gp_input_row(Q[0], QD[0], QDD[0], tau, t, sc.offset, sc._inv,
                                         inv_v, x, z)
        np.testing.assert_array_equal(x, X[0])
        np.testing.assert_array_equal(z, np.r_[want[0], want_f[0]])
        np.testing.assert_array_equal(t, tau)
    ok = np.zeros(n)
    x, z, t, none = np.empty(d), np.empty(d), np.empty(n), np.zeros(0)
    for bad in (np.nan, np.inf, -np.inf):
        for k in range(4):
            args = [ok.copy() for _ in range(4)]
            args[k][2] = bad
            assert not sogp_kernels.gp_input_row(*args, t, sc.offset, sc._inv, 1.0, x, z)
    assert sogp_kernels.gp_input_row(ok, ok, ok, none, none, sc.offset, sc._inv, 1.0, x, z)
    for wrong in ((ok[:5], ok, ok, ok), (ok, ok, ok, ok[:5]), (ok, ok, ok[:4], none)):
        assert not sogp_kernels.gp_input_row(*wrong, t if wrong[3].size == n else none,
                                             sc.offset, sc._inv, 1.0, x, z)
    Q = np.zeros((3, n))
    assert not sogp_kernels.gp_input_rows(Q, Q[:2], Q, sc.offset, sc._inv, 1.0,
                                          np.empty((3, d)), np.empty((3, d)))
    Q[1, 4] = np.nan
    assert not sogp_kernels.gp_input_rows(Q, Q * 0, Q * 0, sc.offset, sc._inv, 1.0,
                                          np.empty((3, d)), np.empty((3, d)))


def test_combine_kernel_equals_the_guard_and_sum_of_predict():
    rng = np.random.default_rng(1)
    amp = rng.uniform(0.1, 10, N)
    for _ in range(50):
        m0, mean = _random_rows(rng, 8, N), _random_rows(rng, 8, N)
        var = amp * rng.uniform(0, 1.5, (8, N))
        var[0] = 0.0
        var[1] = amp  # w = 0 exactly
        w = np.clip(1.0 - var / amp, 0.0, 1.0)
        for guard, want in ((True, m0 + mean * w), (False, m0 + mean)):
            tau, std = np.empty((8, N)), np.empty((8, N))
            sogp_kernels.combine_prediction(m0, mean, var, amp, guard, tau, std)
            np.testing.assert_array_equal(tau, want)
            np.testing.assert_array_equal(std, np.sqrt(var))
