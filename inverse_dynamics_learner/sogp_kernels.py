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
Compiled (numba) kernels of ``SparseOnlineGPBank``: the per-sample update, deletion and prediction.

The numpy implementation in ``sogp.py`` is vectorised over the outputs but each 6-output update
is ~40 numpy calls on arrays of a few hundred elements, so it costs Python/numpy call overhead
(≈ 100 µs at max_basis 35) for a few 10⁴ flops.  These kernels do the same arithmetic in plain
loops, one output at a time, in the same order of operations as the numpy code where that is
cheap (the results agree to rounding, ≈ 1e-13 relative; tested in ``test/test_sogp_kernels.py``).

State layout (the bank's arrays, all C-contiguous): α (n, m1), C (n, m1, m1), Q (n, m1, m1),
BVs (n, m1, d), targets (n, m1), active (n, m1) bool, stamps (n, m1) int64, sizes (n,) int64,
amplitudes θ1 (n,), ARD weights θ2 (n, d), noise variances σ_n² (n,).  The outputs listed in
``outs`` (int64) are updated.  Scratch: k, ck, qk (n, m1), stats (n, 3) = (mean, σ², γ) of the
last update, col (2, m1).

The learner's glue (`gp_input_row`, `gp_input_rows`, `residual_and_replay`,
`combine_prediction`: input checks and scaling, the residual and replay row, the std guard and
the std) is compiled without fast-math for fixed signatures (`_jit_strict`): single correctly
rounded operations, so numpy's results bit for bit.

numba is optional at runtime: ``AVAILABLE`` is False when it cannot be imported (one log line) and
the bank then uses its numpy path.  Functions are compiled with ``cache=True`` (falling back to
no cache when the install tree and the user cache dir are not writable) and warmed up once per
process by ``warm_up()`` (the bank calls it at construction), so no JIT lands in a control loop.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

_LOG = logging.getLogger(__name__)

try:  # numba is a declared dependency, but the package must work without it
    import numba
except ImportError:  # pragma: no cover - exercised only where numba is missing
    numba = None
    _LOG.info('numba not importable: SOGP uses its numpy reference path (slower)')

AVAILABLE = numba is not None
#: LLVM fast-math flags: reassociation (vectorised dot products) and FMA contraction only; no
#: 'nnan'/'ninf' (the deletion score may overflow to inf) and no approximate reciprocals
_FAST = {'reassoc', 'contract', 'nsz'}


def check_compiled(value: Any, require_numba: bool = True) -> None:
    """
    Validate a ``compiled`` argument: True, False or None (= numba if importable).

    Raises ValueError for anything else and, with ``require_numba``, for True without numba.
    """
    if value is not None and not isinstance(value, bool | np.bool_):
        raise ValueError(f'compiled must be True, False or None, got {value!r}')
    if require_numba and value and not AVAILABLE:
        raise ValueError('compiled=True needs numba, which is not importable here')


def _jit(fn: Any) -> Any:
    """Compile with numba.njit, cached on disk where possible (else silently uncached)."""
    if numba is None:
        return fn
    try:
        return numba.njit(cache=True, nogil=True, fastmath=_FAST)(fn)
    except Exception:  # noqa: BLE001 - no writable cache locator: compile per process
        return numba.njit(cache=False, nogil=True, fastmath=_FAST)(fn)


def _glue_signatures() -> dict[str, Any]:
    """
    Signatures of the glue kernels: float64 arrays of any layout ('A').

    Inputs also read-only and unaligned (arrays decoded from a message buffer), outputs
    writable; so no new specialisation is ever compiled at run time.
    """
    if numba is None:
        return {}
    t = numba.types
    f8, b1 = t.float64, t.boolean
    in1 = t.Array(f8, 1, 'A', readonly=True, aligned=False)
    in2 = t.Array(f8, 2, 'A', readonly=True, aligned=False)
    out1, out2 = t.Array(f8, 1, 'A'), t.Array(f8, 2, 'A')
    return {
        'gp_input_row': b1(in1, in1, in1, in1, out1, in1, in1, f8, out1, out1),
        'gp_input_rows': b1(in2, in2, in2, in1, in1, f8, out2, out2),
        'residual_and_replay': t.void(in1, in2, in1, in1, out1, out2, out2, out2, out2,
                                      t.Array(b1, 2, 'A'), t.int64, b1),
        'combine_prediction': t.void(in2, in2, in2, in1, b1, out2, out2),
    }


_GLUE_SIGNATURES = _glue_signatures()


def _jit_strict(fn: Any) -> Any:
    """
    Compile eagerly for its signature (`_glue_signatures`) without fast-math, cached on disk.

    For the learner's glue kernels (`gp_input_row`, `gp_input_rows`, `residual_and_replay`,
    `combine_prediction`): they only copy, compare and do single +, −, ×, ÷, √ operations,
    which are correctly rounded and so give numpy's results bit for bit (fast-math could
    contract a·b + c into one FMA).  Arguments of another type raise TypeError (the callers
    check the types first).
    """
    if numba is None:
        return fn
    sig = _GLUE_SIGNATURES[fn.__name__]
    try:
        return numba.njit(sig, cache=True, nogil=True)(fn)
    except Exception:  # noqa: BLE001 - no writable cache locator: compile per process
        return numba.njit(sig, cache=False, nogil=True)(fn)


def _jit_inline(fn: Any) -> Any:
    """
    Compile ``fn`` for calls from other kernels only: inlined into each caller's Numba IR.

    A kernel that calls a separately compiled kernel rounds differently (fast-math across the
    call) depending on whether the callee was compiled in this process or loaded from numba's
    cache: a fresh install's first run gave other numbers than every later run.  Inlined at
    the IR level, each caller is one self-contained compiled (and cached) unit.
    """
    if numba is None:
        return fn
    return numba.njit(inline='always', nogil=True, fastmath=_FAST)(fn)


def _delete_one(alpha, C, Q, bv, target, active, size, col, j, loc):  # noqa: ANN001
    """Csató's exact deletion of BV slot ``loc`` of output j (``SparseOnlineGPBank._delete``)."""
    m1 = alpha.shape[1]
    qs = col[0]
    cs = col[1]
    for i in range(m1):
        qs[i] = Q[j, i, loc]
        cs[i] = C[j, i, loc]
    qstar = qs[loc]
    cstar = cs[loc]
    astar = alpha[j, loc]
    qs[loc] = 0.0
    cs[loc] = 0.0
    iq = 1.0 / qstar
    fa = astar * iq
    for i in range(m1):
        alpha[j, i] -= fa * qs[i]
    fc = cstar * iq * iq
    for i in range(m1):
        qi = qs[i]
        ci = cs[i]
        if qi == 0.0 and ci == 0.0:
            continue  # free slot or loc: every term below is ±0
        for m in range(m1):
            qc = (qi * cs[m] + qs[m] * ci) * iq
            C[j, i, m] -= qc
            qq = qi * qs[m]
            Q[j, i, m] -= qq * iq
            C[j, i, m] += qq * fc
    for i in range(m1):
        Q[j, loc, i] = 0.0
        Q[j, i, loc] = 0.0
        C[j, loc, i] = 0.0
        C[j, i, loc] = 0.0
    alpha[j, loc] = 0.0
    bv[j, loc, :] = 0.0
    target[j, loc] = 0.0
    active[j, loc] = False
    size[j] -= 1


def _kvec(bv, w, amp, x, j, k):  # noqa: ANN001
    """k[j, i] = θ1·exp(−Σ_t θ2_t (bv_it − x_t)²) for all slots i."""
    m1 = bv.shape[1]
    d = bv.shape[2]
    for i in range(m1):
        r2 = 0.0
        for t in range(d):
            df = bv[j, i, t] - x[t]
            r2 += df * df * w[j, t]
        k[j, i] = math.exp(-r2) * amp[j]


def _update_one(alpha, C, Q, bv, target, active, stamp, size, amp, w, noise, x, y, sid,  # noqa
                outs, tolerance, max_basis, dup_tol, var_floor, neg_tol, check,
                k, ck, qk, stats, col):
    """
    One online update of outputs outs (n_sel,) int64 with x (d,), y (n_sel,), sample id sid.

    Returns 0 when done, 1 (nothing changed) when ``check`` and some output's predictive
    variance or novelty is below −neg_tol·θ1 (the caller then repairs; stats hold σ² per output).
    """
    m1 = alpha.shape[1]
    bad = False
    for jj in range(outs.shape[0]):
        j = outs[jj]
        _kvec(bv, w, amp, x, j, k)
        mean = 0.0
        kck = 0.0
        kqk = 0.0
        for i in range(m1):
            ac = 0.0
            aq = 0.0
            for m in range(m1):
                km = k[j, m]
                ac += C[j, i, m] * km
                aq += Q[j, i, m] * km
            ck[j, i] = ac
            qk[j, i] = aq
        for i in range(m1):
            mean += k[j, i] * alpha[j, i]
            kck += k[j, i] * ck[j, i]
            kqk += k[j, i] * qk[j, i]
        a = amp[j]
        s2 = a + kck
        gamma = a - kqk
        stats[j, 0] = mean
        stats[j, 1] = s2
        stats[j, 2] = gamma
        if s2 < -neg_tol * a or gamma < -neg_tol * a:
            bad = True
    if check and bad:
        return 1
    for jj in range(outs.shape[0]):
        j = outs[jj]
        a = amp[j]
        mean = stats[j, 0]
        s2 = stats[j, 1]
        gamma = stats[j, 2]
        floor = var_floor * a
        if s2 < floor:
            s2 = floor
        denom = noise[j] + s2
        r = -1.0 / denom
        q = (y[jj] - mean) / denom
        full = gamma >= tolerance * a and gamma > floor
        slot = 0
        for i in range(m1):
            if not active[j, i]:
                slot = i
                break
        delete = False
        loc = 0
        if full and size[j] >= max_basis:
            ig = 1.0 / gamma
            best = np.inf
            for i in range(m1):
                if i == slot:
                    sf = 1.0
                    ef = -1.0
                elif active[j, i]:
                    sf = ck[j, i]
                    ef = qk[j, i]
                else:
                    continue
                an = alpha[j, i] + q * sf
                den = (Q[j, i, i] + (ef * ef) * ig) + (C[j, i, i] + (sf * sf) * r)
                if den < 1e-300:
                    den = 1e-300
                sc = an * an / den
                if sc < best:
                    best = sc
                    loc = i
            if loc == slot:
                full = False  # adding then deleting the new point = the sparse update
            else:
                delete = True
        s = ck[j]
        if full:
            s[slot] = 1.0
        else:
            for i in range(m1):
                s[i] += qk[j, i]
        for i in range(m1):
            alpha[j, i] += q * s[i]
        for i in range(m1):
            si = s[i]
            if si == 0.0:
                continue
            for m in range(m1):
                C[j, i, m] += (si * s[m]) * r
        if not full:
            continue
        e = qk[j]
        e[slot] = -1.0
        wg = 1.0 / gamma
        for i in range(m1):
            ei = e[i]
            if ei == 0.0:
                continue
            for m in range(m1):
                Q[j, i, m] += (ei * e[m]) * wg
        bv[j, slot, :] = x
        target[j, slot] = y[jj]
        active[j, slot] = True
        stamp[j, slot] = sid
        size[j] += 1
        if delete:
            _delete_one(alpha, C, Q, bv, target, active, size, col, j, loc)
        if dup_tol > 0.0:
            thr = 1.0 / (dup_tol * a)
            while size[j] > 1:
                hit = -1
                best = -np.inf
                for i in range(m1):
                    dq = Q[j, i, i]
                    if active[j, i] and dq > thr and dq > best:
                        best = dq
                        hit = i
                if hit < 0:
                    break
                _delete_one(alpha, C, Q, bv, target, active, size, col, j, hit)
    return 0


def _update_many(alpha, C, Q, bv, target, active, stamp, size, amp, w, noise, X, Y, ids,  # noqa
                 outs, tolerance, max_basis, dup_tol, var_floor, neg_tol,
                 k, ck, qk, stats, col):
    """
    Update outputs outs (n_sel,) with the samples X (N, d), Y (N, n_sel), ids (N,) in order.

    Returns the number of samples done; fewer than N when sample N_done needs a repair first.
    """
    for t in range(X.shape[0]):
        st = _update_one(alpha, C, Q, bv, target, active, stamp, size, amp, w, noise, X[t], Y[t],
                         ids[t], outs, tolerance, max_basis, dup_tol, var_floor, neg_tol, True,
                         k, ck, qk, stats, col)
        if st != 0:
            return t
    return X.shape[0]


def _predict_one(alpha, C, bv, amp, w, noise, x, with_var, include_noise, k, mean, var):  # noqa
    """Mean (n,) and, if with_var, latent (or noisy) variance (n,) at one input x (d,)."""
    n = alpha.shape[0]
    m1 = alpha.shape[1]
    for j in range(n):
        _kvec(bv, w, amp, x, j, k)
        mu = 0.0
        for i in range(m1):
            mu += k[j, i] * alpha[j, i]
        mean[j] = mu
        if not with_var:
            continue
        kck = 0.0
        for i in range(m1):
            ac = 0.0
            for m in range(m1):
                ac += C[j, i, m] * k[j, m]
            kck += k[j, i] * ac
        v = amp[j] + kck
        if v < 0.0:
            v = 0.0
        if include_noise:
            v += noise[j]
        var[j] = v


def _predict_many(alpha, C, bv, amp, w, noise, X, with_var, include_noise, k, mean, var):  # noqa
    """`_predict_one` for each row of X (N, d) into mean (N, n) and var (N, n)."""
    for t in range(X.shape[0]):  # _predict_one_in: `_predict_one` inlined (bound below)
        _predict_one_in(alpha, C, bv, amp, w, noise, X[t], with_var, include_noise, k, mean[t],
                        var[t])


def _givens_row(Rz, a):  # noqa: ANN001, ANN202
    """Fold one row a (p + 1,) into [R | z] (p, p + 1) by Givens rotations (a is overwritten)."""
    p = Rz.shape[0]
    m1 = Rz.shape[1]
    for i in range(p):
        ai = a[i]
        if ai == 0.0:
            continue
        rii = Rz[i, i]
        h = np.hypot(rii, ai)
        if rii < 0.0:
            h = -h
        c = rii / h
        s = ai / h
        Rz[i, i] = h
        a[i] = 0.0
        for col in range(i + 1, m1):
            x = Rz[i, col]
            y = a[col]
            Rz[i, col] = c * x + s * y
            a[col] = c * y - s * x


def _givens_fold(Rz, rows):  # noqa: ANN001, ANN202
    """
    Fold rows (m, p + 1) into the upper-triangular square-root information [R | z] (p, p + 1).

    One Givens rotation per non-zero entry (rows are overwritten): afterwards
    [R' | z']ᵀ[R' | z'] = [R | z]ᵀ[R | z] + rowsᵀrows.  Each rotation keeps the sign of R_ii and
    never decreases |R_ii|; leading zeros of a row (the regressor of joint j is zero for the
    bodies before j) cost nothing.  O(p²) per row.
    """
    for r in range(rows.shape[0]):
        _givens_row_in(Rz, rows[r])


def _fold_regressor(Rz, Y, T, A, theta0, theta_std, inv_noise, stiction, n_rows,  # noqa
                    n_rejected, row):
    """
    Fold the weighted rows of samples into [R | z]: row (i, j) = w_ij·[Y_ij∘s | τ_ij − Y_ij·θ0].

    Y (N, n, p) regressor, T (N, n) torques, A (N, 3n) the states [q, qd, qdd] (rad, rad/s,
    rad/s²), theta0 and theta_std (p,), inv_noise (n,) 1/σ_j.  Row (i, j) is learned (weight
    w_ij = 1/σ_j, counted in n_rows[j]) if |qd_ij| >= stiction, else skipped (n_rejected[j]).
    row (p + 1,) is work space.  Returns the number of rows learned.  Same rows as the reference
    path of ``AdaptiveRigidBodyPrior`` builds in numpy, folded one by one (`_givens_row`).
    """
    p = Y.shape[2]
    n = Y.shape[1]
    learned = 0
    for i in range(Y.shape[0]):
        for j in range(n):
            if not abs(A[i, n + j]) >= stiction:
                n_rejected[j] += 1
                continue
            n_rows[j] += 1
            learned += 1
            wij = inv_noise[j]
            acc = 0.0
            for k in range(p):
                y = Y[i, j, k]
                acc += y * theta0[k]
                row[k] = (y * theta_std[k]) * wij
            row[p] = (T[i, j] - acc) * wij
            _givens_row_in(Rz, row)
    return learned


# helpers called from other kernels are inlined there (`_jit_inline`); the names without a
# leading underscore are the entry points called from Python
_delete_one = _jit_inline(_delete_one)
_kvec = _jit_inline(_kvec)
update_one = _jit(_update_one)
_update_one = _jit_inline(_update_one)
update_many = _jit(_update_many)
predict_one = _jit(_predict_one)
_predict_one_in = _jit_inline(_predict_one)
predict_many = _jit(_predict_many)
givens_row = _jit(_givens_row)
_givens_row_in = _jit_inline(_givens_row)
givens_fold = _jit(_givens_fold)
fold_regressor = _jit(_fold_regressor)

_WARM = False


@_jit_strict
def gp_input_row(q, qd, qdd, tau, t, offset, inv, inv_v, x, z):  # noqa: ANN001, ANN201
    """
    One state's learner input and its scaled GP input, and whether the arguments are valid.

    q, qd, qdd (n,) rad, rad/s, rad/s²; tau (n,) N·m or (0,), copied into t (same length);
    offset, inv (3n,) the ``InputScaling`` offset and 1/scale; inv_v = 1/v of the friction
    features (s/rad).  Writes x (3n,) = [q, qd, qdd], z[:3n] = (x − offset)·inv and, if z has
    4n entries, z[3n:] = qd·inv_v (the caller applies numpy's tanh, so the features are
    numpy's).  The same operations, in the same order, as ``np.concatenate``,
    ``InputScaling.transform_into`` and ``np.multiply`` (bit for bit).  Returns False (outputs
    then unusable) if a length is not n (tau: n or 0) or an entry is NaN/Inf.
    """
    n = q.shape[0]
    d = 3 * n
    if (qd.shape[0] != n or qdd.shape[0] != n or (tau.shape[0] != n and tau.shape[0] != 0)
            or t.shape[0] != tau.shape[0] or offset.shape[0] != d or inv.shape[0] != d
            or x.shape[0] != d or (z.shape[0] != d and z.shape[0] != d + n)):
        return False
    ok = True
    for j in range(n):
        a = q[j]
        b = qd[j]
        c = qdd[j]
        ok = ok and np.isfinite(a) and np.isfinite(b) and np.isfinite(c)
        x[j] = a
        x[n + j] = b
        x[2 * n + j] = c
    for j in range(tau.shape[0]):
        a = tau[j]
        ok = ok and np.isfinite(a)
        t[j] = a
    for i in range(d):
        z[i] = (x[i] - offset[i]) * inv[i]
    if z.shape[0] > d:
        for j in range(n):
            z[d + j] = x[n + j] * inv_v
    return ok


@_jit_strict
def gp_input_rows(Q, QD, QDD, offset, inv, inv_v, X, Z):  # noqa: ANN001, ANN201
    """
    `gp_input_row` for a batch: Q, QD, QDD (N, n) into X (N, 3n) and Z (N, 3n or 4n).

    Returns False if the shapes differ or an entry is NaN/Inf.
    """
    N = Q.shape[0]
    n = Q.shape[1]
    d = 3 * n
    if (QD.shape[0] != N or QD.shape[1] != n or QDD.shape[0] != N or QDD.shape[1] != n
            or offset.shape[0] != d or inv.shape[0] != d or X.shape[0] != N
            or X.shape[1] != d or Z.shape[0] != N or (Z.shape[1] != d and Z.shape[1] != d + n)):
        return False
    ok = True
    for t in range(N):
        for j in range(n):
            a = Q[t, j]
            b = QD[t, j]
            c = QDD[t, j]
            ok = ok and np.isfinite(a) and np.isfinite(b) and np.isfinite(c)
            X[t, j] = a
            X[t, n + j] = b
            X[t, 2 * n + j] = c
        for i in range(d):
            Z[t, i] = (X[t, i] - offset[i]) * inv[i]
        if Z.shape[1] > d:
            for j in range(n):
                Z[t, d + j] = X[t, n + j] * inv_v
    return ok


@_jit_strict
def residual_and_replay(t, m, x, z, r, rb_x, rb_t, rb_z, rb_r, rb_m, i, raw):  # noqa: ANN001
    """
    Residual r = t − m[0] (n,) N·m and the sample's replay-buffer row i (i < 0: no buffer).

    Row i of rb_z, rb_r, rb_m gets z (dg,), r and True (every joint learned); with ``raw`` also
    rb_x, rb_t the raw input x (3n,) and torques t.  ``np.subtract`` and the row assignments
    of ``SogpLearner.observe``, bit for bit.
    """
    for j in range(t.shape[0]):
        r[j] = t[j] - m[0, j]
    if i < 0:
        return
    for k in range(z.shape[0]):
        rb_z[i, k] = z[k]
    for j in range(r.shape[0]):
        rb_r[i, j] = r[j]
        rb_m[i, j] = True
    if raw:
        for k in range(x.shape[0]):
            rb_x[i, k] = x[k]
        for j in range(t.shape[0]):
            rb_t[i, j] = t[j]


@_jit_strict
def combine_prediction(m0, mean, var, amp, guard, tau, std):  # noqa: ANN001, ANN201
    """
    Torque mean τ = m0 + w·mean and std √var (N, n) from the prior m0 and the GP's mean, var.

    With ``guard`` the std-guard weight w = clip(1 − var/θ1, 0, 1) (θ1 = amp (n,), exponent 1),
    else w = 1 (no product).  The operations of ``SogpLearner.predict`` (``_guard_weight``,
    ``mean * w``, ``m0 + mean``, ``np.sqrt``) in the same order, bit for bit.
    """
    for t in range(m0.shape[0]):
        for j in range(m0.shape[1]):
            v = var[t, j]
            mu = mean[t, j]
            if guard:
                w = 1.0 - v / amp[j]
                if w < 0.0:
                    w = 0.0
                elif w > 1.0:
                    w = 1.0
                mu = mu * w
            tau[t, j] = m0[t, j] + mu
            std[t, j] = np.sqrt(v)


@_jit
def ard_neg_sq_dists(Xc: np.ndarray, t2: np.ndarray, out: np.ndarray) -> None:
    """
    Write −Σ_i θ2_i (x_ai − x_bi)² for the pairs a > b of rows of Xc (N, d) into ``out``.

    ``out`` (N(N−1)/2,) holds the strict lower triangle row by row; the distances are summed
    directly (no cancellation, so no clamping to <= 0 is needed).  The caller takes np.exp of
    it (numpy's vectorised exp is ≈ 3× the scalar libm one) and `ard_fill_kernel` scatters.
    """
    n, d = Xc.shape
    k = 0
    for a in range(n):
        for b in range(a):
            s = 0.0
            for i in range(d):
                diff = Xc[a, i] - Xc[b, i]
                s += t2[i] * diff * diff
            out[k] = -s
            k += 1


@_jit
def ard_fill_kernel(e: np.ndarray, theta1: float, out: np.ndarray) -> None:
    """Fill ``out`` (N, N) with K_f = θ1·e (e: strict lower triangle, row by row), diag θ1."""
    n = out.shape[0]
    k = 0
    for a in range(n):
        out[a, a] = theta1
        for b in range(a):
            v = theta1 * e[k]
            out[a, b] = v
            out[b, a] = v
            k += 1


@_jit
def ard_nlml_gradient(Kinv: np.ndarray, alpha: np.ndarray, Kf: np.ndarray, Xc: np.ndarray,
                      t2: np.ndarray, noise: float, g: np.ndarray) -> None:
    """
    NLML gradient (d + 2,) of the ARD kernel from the lower triangle of K⁻¹ (N, N), α = K⁻¹y.

    With W = K⁻¹ − ααᵀ and M = W∘K_f: g[0] = ½ ΣM (log θ1), g[1 + i] = −θ2_i Σ_{a>b} M_ab
    (x_ai − x_bi)² (log θ2_i), g[-1] = ½ σ_n² tr W (log σ_n²); one pass over the lower triangle.
    """
    n, d = Xc.shape
    s_m = 0.0
    tr_w = 0.0
    per = np.zeros(d)
    for a in range(n):
        w = Kinv[a, a] - alpha[a] * alpha[a]
        tr_w += w
        s_m += 0.5 * w * Kf[a, a]
        for b in range(a):
            m = (Kinv[a, b] - alpha[a] * alpha[b]) * Kf[a, b]
            s_m += m
            for i in range(d):
                diff = Xc[a, i] - Xc[b, i]
                per[i] += m * diff * diff
    g[0] = s_m
    for i in range(d):
        g[1 + i] = -t2[i] * per[i]
    g[d + 1] = 0.5 * noise * tr_w


# ---------------------------------------------------------------- LAPACK from compiled code
# The NLML's Cholesky, solve and inverse are scipy's LAPACK routines (dpotrf, dpotrs, dtrtri,
# dlauum).  scipy.linalg.lapack reaches them through f2py wrappers (argument parsing, a Fortran
# copy of a C-ordered input, new output arrays: ≈ 2–5 µs per call); these kernels call the same
# routines of the same library through ``scipy.linalg.cython_lapack``'s function pointers, on
# the caller's work arrays.  The pointers are passed in as integers (``LAPACK_ADDRESSES``), so
# the compiled code holds no process-specific constant and can be cached.  A symmetric
# C-ordered matrix has the memory of its Fortran-ordered copy, so the routines see exactly the
# bytes the f2py wrappers pass them and return the same bits; the factor L (lower, Fortran
# sense) is then the C-ordered array's transpose.  Tested against scipy.linalg.lapack in
# test/test_speed6_tick.py.


def _lapack_setup() -> tuple[tuple[int, int, int, int] | None, Any, Any, Any, Any]:
    """Return (addresses of dpotrf, dpotrs, dtrtri, dlauum; the four call intrinsics)."""
    if numba is None:
        return (None, None, None, None, None)
    try:
        from numba.core import cgutils
        from numba.extending import get_cython_function_address, intrinsic

        ir = cgutils.ir  # numba's LLVM IR builder (llvmlite, which numba brings) as numba uses it

        addresses = tuple(
            int(get_cython_function_address('scipy.linalg.cython_lapack', name))
            for name in ('dpotrf', 'dpotrs', 'dtrtri', 'dlauum'))
    except Exception:  # noqa: BLE001 - no cython_lapack or numba internals moved: f2py path
        return (None, None, None, None, None)

    def codegen(spec: str) -> Any:
        """Call (address, args…) as void f(args…, int *info); spec: c char, i int, a array."""
        def gen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
            i32 = ir.IntType(32)
            ptrs = []
            for kind, ty, val in zip(spec, sig.args[1:], args[1:], strict=True):
                if kind == 'c':
                    ptrs.append(cgutils.alloca_once_value(builder,
                                                          builder.trunc(val, ir.IntType(8))))
                elif kind == 'i':
                    ptrs.append(cgutils.alloca_once_value(builder, builder.trunc(val, i32)))
                else:
                    ptrs.append(context.make_array(ty)(context, builder, val).data)
            info = cgutils.alloca_once_value(builder, i32(0))
            ptrs.append(info)
            fnty = ir.FunctionType(ir.VoidType(), [p.type for p in ptrs])
            builder.call(builder.inttoptr(args[0], fnty.as_pointer()), ptrs)
            return builder.sext(builder.load(info), ir.IntType(64))
        return gen

    i8 = numba.types.int64

    @intrinsic
    def potrf(typingctx, addr, uplo, n, a, lda):  # noqa: ANN001, ANN202
        return i8(addr, uplo, n, a, lda), codegen('ciai')

    @intrinsic
    def potrs(typingctx, addr, uplo, n, nrhs, a, lda, b, ldb):  # noqa: ANN001, ANN202
        return i8(addr, uplo, n, nrhs, a, lda, b, ldb), codegen('ciiaiai')

    @intrinsic
    def trtri(typingctx, addr, uplo, diag, n, a, lda):  # noqa: ANN001, ANN202
        return i8(addr, uplo, diag, n, a, lda), codegen('cciai')

    @intrinsic
    def lauum(typingctx, addr, uplo, n, a, lda):  # noqa: ANN001, ANN202
        return i8(addr, uplo, n, a, lda), codegen('ciai')

    return (addresses, potrf, potrs, trtri, lauum)


LAPACK_ADDRESSES, _potrf, _potrs, _trtri, _lauum = _lapack_setup()
#: the NLML's LAPACK kernels below can be used (numba and scipy's cython_lapack importable)
LAPACK_AVAILABLE = LAPACK_ADDRESSES is not None
_L, _N = 76, 78  # ord('L'), ord('N')


def _jit_plain(fn: Any) -> Any:
    """Compile without fast-math, cached on disk where possible (copies and single ops only)."""
    if not LAPACK_AVAILABLE:
        return fn
    try:
        return numba.njit(cache=True, nogil=True)(fn)
    except Exception:  # noqa: BLE001 - no writable cache locator: compile per process
        return numba.njit(cache=False, nogil=True)(fn)


@_jit_plain
def chol_solve(Kf: np.ndarray, s: float, y: np.ndarray, A: np.ndarray, alpha: np.ndarray,
               potrf: int, potrs: int) -> int:
    """
    Factor K = K_f + s·I and solve α = K⁻¹y, as scipy's dpotrf(clean=1) and dpotrs; return info.

    K_f (N, N) symmetric C-ordered; A (N, N) C-ordered receives Lᵀ (L the lower Cholesky
    factor, strict lower triangle of A zeroed as the wrapper's ``clean``); alpha (N,) receives
    K⁻¹y for y (N,).  Returns dpotrf's info (0 = success; then alpha is set) or dpotrs's.
    """
    n = Kf.shape[0]
    for a in range(n):
        for b in range(n):
            A[a, b] = Kf[a, b]
        A[a, a] = Kf[a, a] + s
    info = _potrf(potrf, _L, n, A, n)
    if info != 0:
        return info
    for a in range(n):
        for b in range(a):
            A[a, b] = 0.0
    for a in range(n):
        alpha[a] = y[a]
    return _potrs(potrs, _L, n, 1, A, n, alpha, n)


@_jit_plain
def triangular_inverse(A: np.ndarray, out: np.ndarray, trtri: int) -> int:
    """Write Lᵀ⁻¹ (C order; L⁻¹ in LAPACK's Fortran sense) of A = Lᵀ (N, N) into out: dtrtri."""
    n = A.shape[0]
    for a in range(n):
        for b in range(n):
            out[a, b] = A[a, b]
    return _trtri(trtri, _L, _N, n, out, n)


@_jit_plain
def inverse_from_triangular_inverse(Linv: np.ndarray, lauum: int) -> int:
    """Overwrite Linv (C order, = (L⁻¹)ᵀ) with K⁻¹ = L⁻ᵀL⁻¹ (lower, Fortran sense): dlauum."""
    n = Linv.shape[0]
    return _lauum(lauum, _L, n, Linv, n)


def _log_params_flags(lp: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> int:
    """
    Classify log-parameters lp (P,) against the box [lower, upper] (P,): bit flags.

    1: every entry finite; 2: some entry outside the box (lp < lower or lp > upper, i.e.
    the soft wall's excess is not all zero); 4: some entry > 709 or < −708 (exp may
    overflow or underflow).  Only comparisons, so exact.
    """
    flags = 1
    for i in range(lp.shape[0]):
        v = lp[i]
        if not math.isfinite(v):
            return 0
        if v < lower[i] or v > upper[i]:
            flags |= 2
        if v > 709.0 or v < -708.0:
            flags |= 4
    return flags


def _all_finite(a: np.ndarray) -> bool:
    """Return True if every entry of a (n,) is finite (numpy's np.isfinite(a).all())."""
    for i in range(a.shape[0]):
        if not math.isfinite(a[i]):
            return False
    return True


log_params_flags = _jit_plain(_log_params_flags)
all_finite = _jit_plain(_all_finite)


_NLML_ENTRIES: dict[bool, tuple[Any, ...]] = {}


def _entry_point(kernel: Any, *example: Any) -> Any:
    """Return the compiled entry point of ``kernel`` for the types of ``example`` (or kernel)."""
    try:
        kernel(*example)  # compiles (or loads) the specialisation for these types
        return kernel.overloads[tuple(numba.typeof(a) for a in example)].entry_point
    except Exception:  # noqa: BLE001 - an internal of numba moved: the checked dispatcher
        return kernel


def nlml_entries(single: bool) -> tuple[Any, ...]:
    """
    Return the NLML's kernels as compiled entry points for its work arrays' types.

    (ard_neg_sq_dists, ard_fill_kernel, chol_solve, triangular_inverse,
    inverse_from_triangular_inverse, ard_nlml_gradient, all_finite).  A numba dispatcher
    resolves the type of every argument on each call (≈ 0.5–1.5 µs per call here); the entry
    point skips that, so it must get exactly these types: float64 C-contiguous writable arrays
    (Xc (N, d), θ2 a contiguous slice, the strict lower triangle, K_f, the factor, α, y, g),
    Python floats and ints, and K⁻¹ as the Fortran-ordered view (C-ordered when N = 1:
    ``single``), as `NLMLObjective` passes them.  Without numba or the LAPACK kernels: the
    kernels themselves.
    """
    got = _NLML_ENTRIES.get(single)
    if got is not None:
        return got
    kernels = (ard_neg_sq_dists, ard_fill_kernel, chol_solve, triangular_inverse,
               inverse_from_triangular_inverse, ard_nlml_gradient, all_finite)
    if not LAPACK_AVAILABLE:
        return kernels
    n = 1 if single else 2
    potrf, potrs, trtri, lauum = LAPACK_ADDRESSES
    Xc, t2 = np.zeros((n, 2)), np.ones(4)[1:-1]
    e, Kf = np.ones(n * (n - 1) // 2), np.eye(n)
    A, Linv, alpha, g = np.empty((n, n)), np.empty((n, n)), np.empty(n), np.empty(4)
    got = (
        _entry_point(ard_neg_sq_dists, Xc, t2, e),
        _entry_point(ard_fill_kernel, e, 1.0, Kf),
        _entry_point(chol_solve, Kf, 0.5, np.ones(n), A, alpha, potrf, potrs),
        _entry_point(triangular_inverse, A, Linv, trtri),
        _entry_point(inverse_from_triangular_inverse, Linv, lauum),
        _entry_point(ard_nlml_gradient, Linv.T, alpha, Kf, Xc, t2, 0.1, g),
        _entry_point(all_finite, g),
    )
    _NLML_ENTRIES[single] = got
    return got


def warm_up() -> None:
    """Compile (or load from the cache) every kernel once per process on a tiny problem."""
    global _WARM
    if _WARM or not AVAILABLE:
        return
    n, m1, d = 2, 3, 2
    alpha = np.zeros((n, m1))
    C = np.zeros((n, m1, m1))
    Q = np.zeros((n, m1, m1))
    bv = np.zeros((n, m1, d))
    target = np.zeros((n, m1))
    active = np.zeros((n, m1), dtype=bool)
    stamp = np.zeros((n, m1), dtype=np.int64)
    size = np.zeros(n, dtype=np.int64)
    amp = np.ones(n)
    w = np.ones((n, d))
    noise = np.full(n, 0.1)
    k, ck, qk = np.zeros((n, m1)), np.zeros((n, m1)), np.zeros((n, m1))
    stats = np.zeros((n, 3))
    col = np.zeros((2, m1))
    X = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.01, 0.0]])
    Y = np.ones((4, n))
    ids = np.arange(4, dtype=np.int64)
    outs = np.arange(n, dtype=np.int64)
    update_many(alpha, C, Q, bv, target, active, stamp, size, amp, w, noise, X, Y, ids, outs,
                1e-3, 2, 1e-6, 1e-12, 1e-6, k, ck, qk, stats, col)
    update_one(alpha, C, Q, bv, target, active, stamp, size, amp, w, noise, X[0], Y[0], 9, outs,
               1e-3, 2, 1e-6, 1e-12, 1e-6, False, k, ck, qk, stats, col)
    mean, var = np.zeros(n), np.zeros(n)
    predict_one(alpha, C, bv, amp, w, noise, X[0], True, False, k, mean, var)
    predict_many(alpha, C, bv, amp, w, noise, X, True, False, k, np.zeros((4, n)),
                 np.zeros((4, n)))
    givens_fold(np.hstack([np.eye(2), np.zeros((2, 1))]), np.ones((2, 3)))
    fold_regressor(np.hstack([np.eye(2), np.zeros((2, 1))]), np.ones((1, 2, 2)), np.ones((1, 2)),
                   np.ones((1, 6)), np.ones(2), np.ones(2), np.ones(2), 0.01,
                   np.zeros(2, np.int64), np.zeros(2, np.int64), np.zeros(3))
    Kf, e = np.zeros((4, 4)), np.zeros(6)
    ard_neg_sq_dists(X, w[0], e)
    ard_fill_kernel(e, 1.0, Kf)
    ard_nlml_gradient(Kf, Y[:, 0].copy(), Kf, X, w[0], 0.1, np.zeros(d + 2))
    # K⁻¹ as the NLML passes it: LAPACK dlauum's output is Fortran-ordered (a signature of its
    # own; compiled on first use it stalled the ROS graph's plant thread for ~1 s)
    ard_nlml_gradient(np.asfortranarray(Kf), Y[:, 0].copy(), Kf, X, w[0], 0.1, np.zeros(d + 2))
    if LAPACK_AVAILABLE:  # the NLML's LAPACK kernels on an SPD 2 × 2 (C-ordered work arrays)
        potrf, potrs, trtri, lauum = LAPACK_ADDRESSES
        K2, A2, L2 = np.eye(2), np.empty((2, 2)), np.empty((2, 2))
        a2 = np.empty(2)
        chol_solve(K2, 0.5, np.ones(2), A2, a2, potrf, potrs)
        triangular_inverse(A2, L2, trtri)
        inverse_from_triangular_inverse(L2, lauum)
        ard_nlml_gradient(L2.T, a2, K2, X[:2], w[0], 0.1, np.zeros(d + 2))
        log_params_flags(a2, a2, a2)
        all_finite(a2)
        nlml_entries(False)  # the NLML's entry points, looked up now (not in a first tick)
    _WARM = True
