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
Puma 560 plant: forward dynamics (ABA) with friction, stepped at a fixed rate.

The ABA and diag M(q) are Pinocchio's (``dynamics='pinocchio'``, this class's default) or the
compiled ones of `plant_kernels` (``dynamics='compiled'``, the scenario's default
``puma_sim.dynamics``: equal to rounding, and the whole stick-slip step in one kernel call).

The commanded torque is clamped to the effort limits and held constant over the step (zero-order
hold). Each step of ``dt`` is split into ``substeps`` semi-implicit Euler substeps of
h = dt/substeps: q̈ = ABA(q, q̇, τ − τ_f(q̇)); q̇ += h·q̈; q += h·q̇.
The state is checked after every step; a non-finite or blown-up state raises
`SimulationDivergedError` and the simulator refuses to step again until `reset`.

Example::

    params = default_puma560()
    sim = PumaSimulator(build_model(params), FrictionModel.from_parameters(params),
                        effort_limits=params.effort_limits)
    sim.reset(QN)
    state = sim.step(np.zeros(6))       # SimState at t = 1 ms
"""

from __future__ import annotations

from dataclasses import dataclass, fields
import math
from typing import Any

import numpy as np
import pinocchio as pin
from sim_node import plant_kernels
from sim_node.friction import FrictionModel, StickSlipFriction

__all__ = ['DYNAMICS', 'EFFORT_SOURCES', 'PumaSimulator', 'SimState',
           'SimulationDivergedError', 'VELOCITY_SOURCES']

#: the forward dynamics of the plant: Pinocchio's ABA / CRBA (through boost.python), or the
#: compiled ABA / diag M of `plant_kernels` (the same algorithms, another rounding; the whole
#: stick-slip step then runs in one compiled call)
DYNAMICS = ('pinocchio', 'compiled')

#: what ``effort`` in the measured state is: the torque setpoint the drive applied (after the
#: clamp, without actuator noise), a noisy measurement of the applied torque, or the true
#: applied torque (the ideal world).
EFFORT_SOURCES = ('commanded', 'measured', 'applied')
#: how the measured velocity is obtained: as a drive computes it from the encoder counts, or
#: the true state (the ideal world).
VELOCITY_SOURCES = ('drive', 'true')


class SimulationDivergedError(RuntimeError):
    """Raised when the simulated state becomes non-finite or exceeds the blow-up bounds."""


@dataclass(frozen=True, slots=True)
class SimState:
    """
    Plant state after one step (all arrays (n,), read-only, owned by this object).

    Attributes
    ----------
        time: simulation time at the end of the step (s).
        step: number of steps taken since reset.
        q, qd: true joint positions (rad) and velocities (rad/s) at ``time``.
        q_measured, qd_measured: the same with the configured sensor noise (rad, rad/s).
        qdd_true: plant acceleration at the start of the step, ABA(q_start, q̇_start,
            tau_applied − τ_f), rad/s²; (q_start, qd_start, qdd_true, tau_applied) is an exact
            inverse-dynamics sample of the plant.
        tau_applied: true torque applied (held) over the step: the clamped command plus the
            actuator noise and ripple (N·m).
        q_start, qd_start: true state at the start of the step (rad, rad/s).
        tau_command: the clamped torque setpoint of the step, without actuator noise (N·m).
        effort_measured: the effort the drive reports for the step (``effort_source``), N·m.

    """

    time: float
    step: int
    q: np.ndarray
    qd: np.ndarray
    q_measured: np.ndarray
    qd_measured: np.ndarray
    qdd_true: np.ndarray
    tau_applied: np.ndarray
    q_start: np.ndarray
    qd_start: np.ndarray
    tau_command: np.ndarray
    effort_measured: np.ndarray


_new_object = object.__new__


class _StateBuilder:
    """
    A mutable twin of `SimState`'s layout (the same slots, in the same order), for `_make_state`.

    An instance is filled by plain slot stores and then becomes a `SimState` by ``__class__``
    assignment, which Python allows between classes of identical layout: the result is a
    genuine `SimState` (frozen again from then on), the object the dataclass ``__init__``
    makes, built in about half the time of the slot descriptors' ``__set__`` calls.
    """

    __slots__ = SimState.__slots__


# (the twin must have exactly SimState's fields as its slots, in declaration order)
assert _StateBuilder.__slots__ == tuple(f.name for f in fields(SimState))


def _make_state(time: float, step: int, q: np.ndarray, qd: np.ndarray, q_measured: np.ndarray,
                qd_measured: np.ndarray, qdd_true: np.ndarray, tau_applied: np.ndarray,
                q_start: np.ndarray, qd_start: np.ndarray, tau_command: np.ndarray,
                effort_measured: np.ndarray) -> SimState:
    """
    Return ``SimState(time, step, q, ...)`` without the frozen dataclass's ``__init__``.

    The same object (the fields stored in a `_StateBuilder`, which then becomes a `SimState`):
    ≈ 0.5 µs instead of ≈ 3.5 µs per step (≈ 1.1 µs by the slots' descriptors, as before).
    """
    st = _new_object(_StateBuilder)
    st.time = time
    st.step = step
    st.q = q
    st.qd = qd
    st.q_measured = q_measured
    st.qd_measured = qd_measured
    st.qdd_true = qdd_true
    st.tau_applied = tau_applied
    st.q_start = q_start
    st.qd_start = qd_start
    st.tau_command = tau_command
    st.effort_measured = effort_measured
    st.__class__ = SimState
    return st


def _positive(name: str, value: float) -> float:
    """Return ``value`` as a finite float > 0 or raise ValueError naming it."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a number > 0, got {value!r}') from None
    if not math.isfinite(x) or x <= 0.0:
        raise ValueError(f'{name} must be finite and > 0, got {x}')
    return x


def _nonneg_vector(name: str, value: object, n: int) -> np.ndarray:
    """Return a finite (n,) array >= 0 (a scalar is broadcast) or raise ValueError."""
    arr = np.array(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f'{name} must be a scalar or have shape ({n},), got {arr.shape}')
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ValueError(f'{name} must be finite and >= 0, got {arr.tolist()}')
    return arr


class PumaSimulator:
    """
    Forward-dynamics plant of a fixed-base revolute robot with friction and effort limits.

    Parameters
    ----------
        model: Pinocchio model with nq == nv == n (revolute joints), armature included.
        friction: link-side friction; None means no friction.
        dt: step (control period), s; default 1e-3 (1 kHz).
        substeps: semi-implicit Euler substeps per step, >= 1; default 2 (h = 0.5 ms).
        effort_limits: symmetric torque limits (n,) N·m, or None for the model's effort limits;
            ``np.inf`` disables clamping.
        position_noise, velocity_noise: standard deviation of the Gaussian sensor noise on
            measured q (rad) and q̇ (rad/s); scalar or (n,); default 0.
        seed: seed of the noise generator (deterministic runs).
        max_velocity: Euclidean norm ‖q̇‖ (rad/s) at or above which the state counts as blown
            up; default 100.
        max_position: Euclidean norm ‖q‖ (rad) at or above which the state counts as blown up;
            default 1000.
        check_stability: if True (default), refuse a friction model whose smoothed Coulomb slope
            makes the substep unstable (h·λ_max(M⁻¹D) ≥ 2, see `friction.py`).
        gear_ratios: motor/link gear ratios G (n,), needed by ``encoder_counts`` and
            ``torque_ripple``; default all 1.
        encoder_counts: encoder counts per motor revolution; measured positions are quantised
            to steps of 2π/(counts·|G_j|) rad (floor, as a counter); 0 (default) = exact.
        velocity_source: 'true' (default: the true velocity) or 'drive': the backward
            difference of the quantised positions through a first-order low-pass.
        velocity_cutoff_hz: cutoff of that low-pass (Hz); 0 = the raw difference.
        torque_noise: std of the white actuator torque noise added to the command, held over
            the step, scalar or (n,) N·m; default 0.
        torque_ripple: amplitude A_j of the position-dependent (cogging-like) ripple
            A_j·sin(k·G_j·q_j + φ_j) added to the command, scalar or (n,) N·m; default 0.
        ripple_cycles: k, ripple periods per motor revolution (> 0 when ripple is on).
        effort_source: what ``effort_measured`` is, one of `EFFORT_SOURCES`: 'applied'
            (default: the true applied torque), 'commanded' (the clamped setpoint) or
            'measured' (the applied torque plus Gaussian noise of std ``effort_noise`` N·m).
        effort_noise: std of that measurement noise, scalar or (n,) N·m.
        dynamics: one of `DYNAMICS`: 'pinocchio' (default: ``pin.aba`` for q̈ and ``pin.crba``
            for diag M) or 'compiled' (`plant_kernels.aba` / `plant_kernels.mass_diagonal`:
            equal to Pinocchio's to rounding, ≈ 1e-15 relative, so a run's bits differ; a
            revolute chain of at most `plant_kernels.MAX_BODIES` joints).

    Friction is a `FrictionModel` (smooth, integrated explicitly) or a `StickSlipFriction`.
    For the latter each substep applies a Karnopp-style event rule per joint, with the diagonal
    M_jj(q) of the mass matrix (evaluated when an event occurs, at most every 10 steps: it
    changes little in 10 ms) as the joint's effective inertia:
    a slipping joint whose velocity would cross (or reach) zero is stopped and sticks; a stuck
    joint (q̇_j = 0) is held by the friction torque τ_hold = τ_hold + M_jj·q̈_j (the net
    non-friction torque, refined every substep) as long as that lies within the breakaway
    levels [Ts⁻, Ts⁺]; beyond them it breaks away with q̈_j = (τ_net − Ts)/M_jj. Energy can
    only leave through friction: stopping a joint removes kinetic energy, a stuck joint does
    no work.

    """

    def __init__(
        self,
        model: pin.Model,
        friction: FrictionModel | None = None,
        dt: float = 1e-3,
        substeps: int = 2,
        effort_limits: np.ndarray | None = None,
        position_noise: float | np.ndarray = 0.0,
        velocity_noise: float | np.ndarray = 0.0,
        seed: int = 0,
        max_velocity: float = 100.0,
        max_position: float = 1000.0,
        check_stability: bool = True,
        gear_ratios: np.ndarray | None = None,
        encoder_counts: float = 0.0,
        velocity_source: str = 'true',
        velocity_cutoff_hz: float = 0.0,
        torque_noise: float | np.ndarray = 0.0,
        torque_ripple: float | np.ndarray = 0.0,
        ripple_cycles: float = 0.0,
        effort_source: str = 'applied',
        effort_noise: float | np.ndarray = 0.0,
        dynamics: str = 'pinocchio',
    ) -> None:
        """Validate the configuration and allocate the work buffers; state starts at q = 0."""
        if not isinstance(model, pin.Model):
            raise ValueError(f'model must be a pinocchio.Model, got {type(model).__name__}')
        if model.nq != model.nv:
            raise ValueError(f'model must have nq == nv (revolute joints), got '
                             f'nq={model.nq}, nv={model.nv}')
        n = model.nv
        if friction is not None and not isinstance(friction, FrictionModel | StickSlipFriction):
            raise ValueError(f'friction must be a FrictionModel, a StickSlipFriction or None, '
                             f'got {type(friction).__name__}')
        if friction is not None and friction.n != n:
            raise ValueError(f'friction must be for {n} joints, got {friction.n}')
        dt = _positive('dt', dt)
        if isinstance(substeps, bool) or not isinstance(substeps, int | np.integer) \
                or substeps < 1:
            raise ValueError(f'substeps must be an int >= 1, got {substeps!r}')
        if effort_limits is None:
            lim = getattr(model, 'upperEffortLimit', None)
            lim = np.array(lim if lim is not None else model.effortLimit, dtype=float)
        else:
            lim = np.array(effort_limits, dtype=float)
        if lim.shape != (n,) or np.any(np.isnan(lim)) or np.any(lim <= 0):
            raise ValueError(f'effort_limits must have shape ({n},) with entries > 0 N·m '
                             f'(inf allowed), got {lim.tolist()}')
        pos_noise = _nonneg_vector('position_noise', position_noise, n)
        vel_noise = _nonneg_vector('velocity_noise', velocity_noise, n)
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
            raise ValueError(f'seed must be an int, got {seed!r}')
        vmax = _positive('max_velocity', max_velocity)
        qmax = _positive('max_position', max_position)
        h = dt / int(substeps)
        if isinstance(friction, FrictionModel) and check_stability:
            rate = friction.max_damping_rate(np.array(model.armature))
            if h * rate >= 2.0:
                vs_min = friction.velocity_scale * h * rate / 2.0
                raise ValueError(
                    f'friction velocity_scale={friction.velocity_scale} rad/s is too small for '
                    f'substep h={h} s (h·λ_max = {h * rate:.3g} >= 2): use velocity_scale > '
                    f'{vs_min:.3g} rad/s or more substeps'
                )
        if dynamics not in DYNAMICS:
            raise ValueError(f'dynamics must be one of {DYNAMICS}, got {dynamics!r}')
        dyn = None
        if dynamics == 'compiled':
            dyn = plant_kernels.chain_model(model)
            if dyn is None:
                raise ValueError(
                    "dynamics='compiled' needs a serial or tree chain of at most "
                    f'{plant_kernels.MAX_BODIES} revolute joints (RX, RY, RZ, unaligned); '
                    "use dynamics='pinocchio' for this model")
        self.model = model
        self.data = model.createData()
        self.dynamics = dynamics
        self._dyn = dyn
        if dyn is not None:
            self._aba_scr = np.zeros((n + 1, plant_kernels.B_COLS))
            plant_kernels.warm_up_dynamics()
            self._aba = self._aba_compiled
        else:
            self._aba = pin.aba
        self.friction = friction
        self.n = n
        self.dt = dt
        self.substeps = int(substeps)
        self.h = h
        self.effort_limits = lim
        self.position_noise = pos_noise
        self.velocity_noise = vel_noise
        self.seed = int(seed)
        self.max_velocity = vmax
        self.max_position = qmax
        self._noisy = bool(np.any(pos_noise > 0) or np.any(vel_noise > 0))
        gears = np.ones(n) if gear_ratios is None else np.array(gear_ratios, dtype=float)
        if gears.shape != (n,) or not np.all(np.isfinite(gears)) or np.any(gears == 0):
            raise ValueError(f'gear_ratios must be a finite non-zero ({n},) array, '
                             f'got {gears.tolist()}')
        counts = float(encoder_counts)
        if not math.isfinite(counts) or counts < 0:
            raise ValueError(f'encoder_counts must be >= 0 counts per motor revolution '
                             f'(0 = no quantisation), got {encoder_counts!r}')
        if velocity_source not in VELOCITY_SOURCES:
            raise ValueError(f'velocity_source must be one of {VELOCITY_SOURCES}, '
                             f'got {velocity_source!r}')
        cutoff = float(velocity_cutoff_hz)
        if not math.isfinite(cutoff) or cutoff < 0:
            raise ValueError(f'velocity_cutoff_hz must be >= 0 Hz, got {velocity_cutoff_hz!r}')
        if effort_source not in EFFORT_SOURCES:
            raise ValueError(f'effort_source must be one of {EFFORT_SOURCES}, '
                             f'got {effort_source!r}')
        t_noise = _nonneg_vector('torque_noise', torque_noise, n)
        ripple = _nonneg_vector('torque_ripple', torque_ripple, n)
        e_noise = _nonneg_vector('effort_noise', effort_noise, n)
        cycles = float(ripple_cycles)
        if not math.isfinite(cycles) or cycles < 0 or (np.any(ripple > 0) and cycles == 0):
            raise ValueError(f'ripple_cycles must be > 0 periods per motor revolution when '
                             f'torque_ripple is on, got {ripple_cycles!r}')
        self.gear_ratios = gears
        self.encoder_counts = counts
        #: encoder resolution at the joints, 2π/(counts·|G|), (n,) rad (0 = exact)
        self.encoder_resolution = (2.0 * math.pi / (counts * np.abs(gears)) if counts > 0
                                   else np.zeros(n))
        self.velocity_source = velocity_source
        self.velocity_cutoff_hz = cutoff
        self._vel_alpha = 1.0 - math.exp(-2.0 * math.pi * cutoff * dt) if cutoff > 0 else 1.0
        self._vel_gain = self._vel_alpha / dt
        with np.errstate(divide='ignore'):
            self._inv_resolution = np.where(self.encoder_resolution > 0,
                                            1.0 / self.encoder_resolution, 0.0)
        self.torque_noise = t_noise
        self.torque_ripple = ripple
        self.ripple_cycles = cycles
        self.effort_source = effort_source
        self.effort_noise = e_noise
        self._ripple_gain = cycles * gears
        self._quantise = counts > 0
        self._drive_velocity = velocity_source == 'drive'
        self._sensing = self._quantise or self._drive_velocity
        self._actuator_noise = bool(np.any(t_noise > 0))
        self._ripple = bool(np.any(ripple > 0))
        self._effort_noise = effort_source == 'measured' and bool(np.any(e_noise > 0))
        self._stick_slip = isinstance(friction, StickSlipFriction)
        if self._stick_slip:
            self._ss_coeffs = (friction.coulomb_pos.tolist(), friction.coulomb_neg.tolist(),
                               friction.viscous.tolist(), (friction.stiction_ratio - 1).tolist(),
                               friction.static_pos.tolist(), friction.static_neg.tolist(),
                               1.0 / friction.stribeck_velocity)
            self._ss_coef = np.array([friction.coulomb_pos, friction.coulomb_neg,
                                      friction.viscous, friction.stiction_ratio - 1,
                                      friction.static_pos, friction.static_neg])
            self._ss_inv_vs = 1.0 / friction.stribeck_velocity
            self._compiled = plant_kernels.AVAILABLE
            plant_kernels.warm_up()
        else:
            self._compiled = False
        self._block = 1000  # noise samples drawn per generator call
        self._lower = -lim
        # The float state and work vectors (q, q̇, stick-slip hold torque, friction, net
        # torque, next q̇, diag M, counted q, filtered drive velocity, ripple argument k·G·q + φ
        # of the next step and its sine): views of the rows of one array, which the fused
        # step's kernels take as one argument (`plant_kernels.W_*`); every path updates
        # them in place.
        pk = plant_kernels
        self._work = np.zeros((pk.W_ROWS, n))
        (self._q, self._qd, self._hold, self._tau_f, self._tau_net, self._qd_next,
         self._m_diag_arr, self._q_counted, self._v_filtered, self._ripple_arg,
         self._ripple_sin) = self._work
        self._qdd = np.zeros(n)
        self._zero_n = np.zeros(n)
        self._keep = 1.0 - self._vel_alpha
        self._upper = lim  # (private references: the types the kernels were bound for)
        self._ripple_amp = ripple
        # the fused step's constants (`plant_kernels.C_*`, `S_*`, `F_*`); its squared norm
        # bounds lie a little inside the exact ones (a state near a bound gets the exact
        # check, see `plant_kernels.advance_finish`); the ripple phase is set by `reset`
        consts = self._consts = np.zeros((pk.C_ROWS, n))
        consts[pk.C_LOWER], consts[pk.C_UPPER], consts[pk.C_AMP] = -lim, lim, ripple
        if self._stick_slip:
            consts[pk.C_COEF:pk.C_COEF + 6] = self._ss_coef
        consts[pk.C_INVRES], consts[pk.C_RES] = self._inv_resolution, self.encoder_resolution
        consts[pk.C_RGAIN] = self._ripple_gain
        self._scalars = np.array([h, self._ss_inv_vs if self._stick_slip else 0.0,
                                  (vmax * (1.0 - 1e-9)) ** 2, (qmax * (1.0 - 1e-9)) ** 2,
                                  self._keep, self._vel_gain])
        self._flags = np.array([self._actuator_noise, self._ripple, self._sensing,
                                self._quantise, self._drive_velocity], dtype=bool)
        # `_step_fused` covers the configurations without random sensor or effort noise
        # (each drawn after the step's sensing); the others run `_step_compiled`
        self._fusable = not self._noisy and not self._effort_noise
        if self._compiled:
            self._bind_kernels()
        self.reset(np.zeros(n))

    def _bind_kernels(self) -> None:
        """
        Bind the kernels' entry points for the types `_step_compiled` passes (no dispatch).

        Every array `_step_compiled` hands them is a float64 (bool: ``stuck``) C-contiguous
        array of this simulator's (the command is made contiguous first), every flag a bool
        and every scale a float, as in these scratch arguments; `plant_kernels.fast_entry`
        falls back to the checked dispatcher when it cannot bind.
        """
        n = self.n

        def z() -> np.ndarray:
            return np.zeros(n)

        def b() -> np.ndarray:
            return np.zeros(n, dtype=bool)

        coef, inv_vs, h = self._ss_coef.copy(), float(self._ss_inv_vs), float(self.h)
        assert coef.flags.c_contiguous and coef.dtype == np.float64
        self._k_actuate = plant_kernels.fast_entry(
            plant_kernels.actuate_net_torque, z(), z(), z(), z(), True, z(), z(), True, z(),
            z(), z(), b(), z(), coef, inv_vs, z(), z())
        self._k_advance = plant_kernels.fast_entry(
            plant_kernels.advance_net_torque, z(), z(), z(), h, b(), z(), z(), coef, z(), True,
            z(), True, inv_vs, z(), z())
        self._k_sense = plant_kernels.fast_entry(
            plant_kernels.sense, z(), z(), True, z(), z(), True, z(), z(), float(self._keep),
            float(self._vel_gain), z(), z())
        pk = plant_kernels
        block, w, c = np.zeros((4, n)), np.zeros((pk.W_ROWS, n)), np.zeros((pk.C_ROWS, n))
        f, sc = np.zeros(5, dtype=bool), np.zeros(6)
        self._p_actuate = pk.fast_entry(pk.packed_actuate, z(), np.zeros((0, n)), 0, block, b(),
                                        w, c, f, sc)
        self._p_advance = pk.fast_entry(pk.packed_advance, z(), b(), True, block, w, c, sc)
        self._p_finish = pk.fast_entry(pk.packed_finish, z(), b(), True, block, z(), z(), w,
                                       c, f, sc)
        # what `_step_fused` reads every step and never changes after construction, in one
        # tuple (one unpack instead of ~20 attribute loads)
        self._fused_context = (
            n, self.model, self.data, pin.aba, self._q, self._qd, self._tau_net, self._work,
            self._consts, self._flags, self._scalars, self._p_actuate, self._p_advance,
            self._p_finish, range(self.substeps - 1), self._sensing, self._actuator_noise,
            self._ripple, self._ripple_arg, self._ripple_sin, self._ripple_gain, self._zero_n,
            self.effort_source == 'commanded', np.empty, np.sin)
        if self._dyn is not None:
            dyn, scr = self._dyn, self._aba_scr
            self._p_step = pk.fast_entry(
                plant_kernels.fused_step, z(), np.zeros((0, n)), 0, np.zeros((5, n)), b(), True,
                z(), z(), w, c, f, sc, dyn.copy(), scr.copy(), 1)
            self._aba_context = (
                n, self._q, self._qd, self._work, self._consts, self._flags, self._scalars,
                dyn, scr, self._p_step, self.substeps, self._sensing, self._actuator_noise,
                self._ripple, self._ripple_arg, self._ripple_sin, self._ripple_gain,
                self._zero_n, self.effort_source == 'commanded', np.empty, np.sin)
            self._step_fused = self._step_fused_aba  # (an instance attribute: the method)

    # ------------------------------------------------------------------ state
    def _checked(self, name: str, x: object) -> np.ndarray:
        """Return a finite float (n,) copy of ``x`` or raise ValueError naming ``name``."""
        arr = np.array(x, dtype=float)
        if arr.shape != (self.n,):
            raise ValueError(f'{name} must have shape ({self.n},), got {arr.shape}')
        if not np.all(np.isfinite(arr)):
            raise ValueError(f'{name} must be finite, got {arr.tolist()}')
        return arr

    def reset(self, q0: np.ndarray, qd0: np.ndarray | None = None) -> SimState:
        """Set the state to (q0 rad, qd0 rad/s; default rest), time 0, reseed noise; return it."""
        q = self._checked('q0', q0)
        qd = np.zeros(self.n) if qd0 is None else self._checked('qd0', qd0)
        if np.linalg.norm(qd) >= self.max_velocity or np.linalg.norm(q) >= self.max_position:
            raise ValueError(f'q0/qd0 must have norms below max_position={self.max_position} '
                             f'rad / max_velocity={self.max_velocity} rad/s')
        self._q[:] = q  # (in place: rows of the work array)
        self._qd[:] = qd
        self._step = 0
        self._diverged: str | None = None
        self._rng = np.random.default_rng(self.seed)
        # Actuator and effort-measurement noise have their own streams, so that switching them
        # on leaves the sensor-noise stream (and the ideal world) unchanged.
        self._act_rng = np.random.default_rng([self.seed, 1])
        self._eff_rng = np.random.default_rng([self.seed, 2])
        self._act_block = np.empty((0, self.n))
        self._eff_block = np.empty((0, self.n))
        self._block_i = 0
        self._eff_i = 0
        phases = np.random.default_rng([self.seed, 3]).uniform(0.0, 2.0 * math.pi, self.n)
        self._ripple_phase = phases
        self._consts[plant_kernels.C_RPHASE] = phases
        self._ripple_ready = False  # `_ripple_arg` not yet that of the current state
        # stick-slip state: joints at rest start stuck, held by zero friction
        self._stuck = qd == 0.0
        self._hold[:] = 0.0
        self._m_diag: list[float] | None = None
        self._m_diag_step = 0
        # drive velocity estimator state: last counted position, filter output
        self._q_counted[:] = self._count(q)
        self._v_filtered[:] = qd
        qm, qdm = self._measure(q, qd, first=True)
        zero = np.zeros(self.n)
        self._state = SimState(0.0, 0, q.copy(), qd.copy(), qm, qdm, zero, zero, q.copy(),
                               qd.copy(), zero, zero)
        return self._state

    @property
    def state(self) -> SimState:
        """Return the latest `SimState` (after `reset` or the last `step`)."""
        return self._state

    @property
    def time(self) -> float:
        """Return the simulation time, s."""
        return self._state.time

    @property
    def stuck(self) -> np.ndarray:
        """Joints currently sticking (stick-slip friction only), (n,) bool copy."""
        return self._stuck.copy()

    def _count(self, q: np.ndarray) -> np.ndarray:
        """Return the encoder reading of q (n,) rad: floor(q/res)·res (q if exact)."""
        if not self._quantise:
            return q.copy()
        qc = np.multiply(q, self._inv_resolution)
        np.floor(qc, out=qc)
        qc *= self.encoder_resolution
        return qc

    def _measure(self, q: np.ndarray, qd: np.ndarray,
                 first: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Return measured (q, qd): encoder counts, drive velocity, configured seeded noise."""
        if self._sensing:
            qc = self._count(q)
            if self._drive_velocity:
                vf = self._v_filtered
                if not first:
                    # v ← (1 − α)·v + α·(q_c − q_c,prev)/dt
                    raw = np.subtract(qc, self._q_counted)
                    raw *= self._vel_gain
                    vf *= 1.0 - self._vel_alpha
                    vf += raw
                v = vf.copy()
            else:
                v = qd.copy()
            self._q_counted[:] = qc
            q, qd = qc, v
        if not self._noisy:
            return q.copy(), qd.copy()
        rng = self._rng
        return (q + self.position_noise * rng.standard_normal(self.n),
                qd + self.velocity_noise * rng.standard_normal(self.n))

    def _actuator_torque(self, tau: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Return the applied torque: the setpoint plus white noise and ripple at q, (n,) N·m."""
        if self._actuator_noise:
            if self._block_i >= self._act_block.shape[0]:
                self._act_block = self._act_rng.standard_normal((self._block, self.n))
                self._act_block *= self.torque_noise
                self._block_i = 0
            out = np.add(tau, self._act_block[self._block_i])
            self._block_i += 1
        else:
            out = tau.copy()
        if self._ripple:
            r = np.multiply(self._ripple_gain, q)
            r += self._ripple_phase
            np.sin(r, out=r)
            r *= self.torque_ripple
            out += r
        return out

    def _effort(self, tau_command: np.ndarray, tau_applied: np.ndarray) -> np.ndarray:
        """Return the drive's effort report for the step (see ``effort_source``), (n,) N·m."""
        if self.effort_source == 'commanded':
            return tau_command
        if self.effort_source == 'applied' or not self._effort_noise:
            return tau_applied
        if self._eff_i >= self._eff_block.shape[0]:
            self._eff_block = self._eff_rng.standard_normal((self._block, self.n))
            self._eff_block *= self.effort_noise
            self._eff_i = 0
        out = tau_applied + self._eff_block[self._eff_i]
        self._eff_i += 1
        out.flags.writeable = False
        return out

    # ------------------------------------------------------------------ step
    def step(self, tau: np.ndarray) -> SimState:
        """
        Apply ``tau`` (n,) N·m (clamped to the effort limits) for one step; return the state.

        Raises ValueError for a wrong-length or non-finite command (state unchanged) and
        `SimulationDivergedError` if the state blows up (then every further step raises too).
        """
        if self._diverged is not None:
            raise SimulationDivergedError(f'simulation already diverged: {self._diverged}; '
                                          'call reset()')
        cmd = np.asarray(tau, dtype=float)
        if cmd.shape != (self.n,):
            raise ValueError(f'tau must have shape ({self.n},) N·m, got {cmd.shape}')
        if not math.isfinite(sum(cmd.tolist())) and not np.all(np.isfinite(cmd)):
            raise ValueError(f'tau must be finite, got {cmd.tolist()}')
        return self._step_checked(cmd)

    def step_valid(self, tau: np.ndarray) -> SimState:
        """
        `step` for a command the caller has already validated: float64 (n,) N·m, all finite.

        The plant component's path (its commands are parsed, or its own zeros): skips
        `step`'s conversion and checks, nothing else (a diverged simulator still refuses).
        """
        if self._diverged is not None:
            raise SimulationDivergedError(f'simulation already diverged: {self._diverged}; '
                                          'call reset()')
        return self._step_checked(tau)

    def _step_checked(self, cmd: np.ndarray) -> SimState:
        """One step of a checked command (float64 (n,) N·m, finite) on the configured path."""
        if self._compiled:
            return self._step_fused(cmd) if self._fusable else self._step_compiled(cmd)
        return self._step_numpy(cmd)

    def _step_numpy(self, cmd: np.ndarray) -> SimState:
        """Run the numpy path of `step` (``cmd`` checked, float64 (n,) N·m)."""
        tau_command = np.maximum(cmd, self._lower)
        np.minimum(tau_command, self.effort_limits, out=tau_command)
        q_start, qd_start = self._state.q, self._state.qd
        if self._actuator_noise or self._ripple:
            tau_applied = self._actuator_torque(tau_command, q_start)
        else:
            tau_applied = tau_command
        q, qd, buf = self._q, self._qd, self._qdd
        model, data, h = self.model, self.data, self.h
        friction, tau_f, tau_net = self.friction, self._tau_f, self._tau_net
        qdd_true = None
        if self._stick_slip:
            qdd_true = self._stick_slip_substeps_py(tau_applied)
        else:
            for _ in range(self.substeps):
                if friction is not None:
                    friction.torque_into(qd, tau_f)
                    np.subtract(tau_applied, tau_f, out=tau_net)
                    qdd = self._aba(model, data, q, qd, tau_net)
                else:
                    qdd = self._aba(model, data, q, qd, tau_applied)
                if qdd_true is None:
                    qdd_true = qdd  # Pinocchio returns a fresh array
                np.multiply(qdd, h, out=buf)
                qd += buf
                np.multiply(qd, h, out=buf)
                q += buf
        t = self._end_step(q, qd, tau_applied)
        q_new, qd_new = q.copy(), qd.copy()
        q_new.flags.writeable = False
        qd_new.flags.writeable = False
        qdd_true.flags.writeable = False
        tau_applied.flags.writeable = False
        tau_command.flags.writeable = False
        if self._noisy or self._sensing:
            qm, qdm = self._measure(q_new, qd_new)
        else:
            qm, qdm = q_new, qd_new
        effort = self._effort(tau_command, tau_applied)
        self._state = st = _make_state(t, self._step, q_new, qd_new, qm, qdm, qdd_true,
                                       tau_applied, q_start, qd_start, tau_command, effort)
        return st

    def _end_step(self, q: np.ndarray, qd: np.ndarray, tau_applied: np.ndarray) -> float:
        """
        Count the step and check the new state's bounds; return the time t (s) after it.

        Euclidean-norm bounds on q (rad) and qd (rad/s), (n,) each (math.hypot: far cheaper
        than np.dot on 6 values); NaN and Inf fail the comparison and raise through `_diverge`.
        """
        self._step += 1
        t = self._step * self.dt
        if not (math.hypot(*qd.tolist()) < self.max_velocity
                and math.hypot(*q.tolist()) < self.max_position):
            self._diverge(t, q, qd, tau_applied)
        return t

    def _diverge(self, t: float, q: np.ndarray, qd: np.ndarray, tau_applied: np.ndarray) -> None:
        """Record why the state blew up and raise `SimulationDivergedError`."""
        bad = ~np.isfinite(qd) | ~np.isfinite(q) | (np.abs(qd) >= self.max_velocity) \
            | (np.abs(q) >= self.max_position)
        joint = int(np.argmax(bad)) if bad.any() else int(np.argmax(np.abs(qd)))
        self._diverged = (
            f'state blew up at t={t:.6f} s (step {self._step}) on joint_{joint + 1}: '
            f'q={q[joint]!r} rad, qd={qd[joint]!r} rad/s (bounds ||q|| < '
            f'{self.max_position} rad, ||qd|| < {self.max_velocity} rad/s); '
            f'last tau={tau_applied.tolist()}'
        )
        raise SimulationDivergedError(self._diverged)

    def _step_compiled(self, cmd: np.ndarray) -> SimState:
        """
        `step` with stick-slip friction on the compiled kernels (``cmd`` checked, (n,) N·m).

        Clamp + actuator noise + ripple in one kernel, the substeps' kernels around one ABA
        each, the sensing (encoder counts, drive velocity) in one kernel: the same IEEE
        operations in the same order as the numpy path of `step` (which runs when
        ``_compiled`` is False), so the states are bit for bit equal
        (test_loop_fast_paths.py).
        """
        n = self.n
        q_start, qd_start = self._state.q, self._state.qd
        tau_command = np.empty(n)
        tau_applied = np.empty(n)
        noise = self._zero_n
        use_noise, use_ripple = self._actuator_noise, self._ripple
        if use_noise:
            if self._block_i >= self._act_block.shape[0]:
                self._act_block = self._act_rng.standard_normal((self._block, n))
                self._act_block *= self.torque_noise
                self._block_i = 0
            noise = self._act_block[self._block_i]
            self._block_i += 1
        r = self._ripple_sin
        if use_ripple:  # numpy's sin, as the numpy path (not the C library's)
            np.multiply(self._ripple_gain, q_start, out=r)
            r += self._ripple_phase
            np.sin(r, out=r)
        q, qd = self._q, self._qd
        stuck, hold, coef, inv_vs = self._stuck, self._hold, self._ss_coef, self._ss_inv_vs
        tau_f, tau_net = self._tau_f, self._tau_net
        # clamp + noise + ripple and the first substep's friction in one kernel, then per
        # substep one ABA and one kernel (event rule, integration, the next substep's
        # friction): the substeps of `_stick_slip_substeps_py` as kernels, in the same order
        if not cmd.flags.c_contiguous:  # (the entry points take C-contiguous arrays only)
            cmd = cmd.copy()
        self._k_actuate(cmd, self._lower, self._upper, noise, use_noise, r, self._ripple_amp,
                        use_ripple, tau_command, tau_applied, qd, stuck, hold, coef, inv_vs,
                        tau_f, tau_net)
        if not (use_noise or use_ripple):
            tau_applied = tau_command  # as the numpy path: one array (the same values)
        model, data, h, new, m_diag = self.model, self.data, self.h, self._qd_next, \
            self._m_diag_arr
        # diag M(q) still cached from an earlier step: the value an event would fetch
        have_m = self._m_diag is not None and self._step - self._m_diag_step < 10
        advance, aba = self._k_advance, self._aba
        last = self.substeps - 1
        qdd_true = None
        for s in range(self.substeps):
            qdd = aba(model, data, q, qd, tau_net)
            if qdd_true is None:
                qdd_true = qdd
            if advance(q, qd, qdd, h, stuck, hold, tau_f, coef, m_diag, have_m, new, s < last,
                       inv_vs, tau_applied, tau_net) < 0:
                self._mass_diagonal(q)  # fills m_diag (cached over 10 steps)
                have_m = True
                advance(q, qd, qdd, h, stuck, hold, tau_f, coef, m_diag, True, new, s < last,
                        inv_vs, tau_applied, tau_net)
        t = self._end_step(q, qd, tau_applied)
        q_new, qd_new = q.copy(), qd.copy()
        if self._sensing:  # (before the read-only flags: the kernel's compiled signature)
            qm, qdm = np.empty(n), np.empty(n)
            self._k_sense(q_new, qd_new, self._quantise, self._inv_resolution,
                          self.encoder_resolution, self._drive_velocity, self._q_counted,
                          self._v_filtered, self._keep, self._vel_gain, qm, qdm)
        elif self._noisy:
            qm, qdm = q_new.copy(), qd_new.copy()
        else:
            qm, qdm = q_new, qd_new
        q_new.setflags(write=False)
        qd_new.setflags(write=False)
        qdd_true.setflags(write=False)
        tau_applied.setflags(write=False)
        tau_command.setflags(write=False)
        if self._noisy:
            rng = self._rng
            qm = qm + self.position_noise * rng.standard_normal(n)
            qdm = qdm + self.velocity_noise * rng.standard_normal(n)
        source = self.effort_source  # (`_effort`'s first two cases inline)
        effort = tau_command if source == 'commanded' else (
            tau_applied if source == 'applied' else self._effort(tau_command, tau_applied))
        self._state = st = _make_state(t, self._step, q_new, qd_new, qm, qdm, qdd_true,
                                       tau_applied, q_start, qd_start, tau_command, effort)
        return st

    def _fused_actuation_inputs(self, q_start: np.ndarray, use_noise: bool, use_ripple: bool,
                                arg: np.ndarray, rsin: np.ndarray, rgain: np.ndarray,
                                sin: Any) -> int:
        """
        Prepare a fused step's actuator noise row and ripple sine; return the noise row index.

        Draws the next block of actuator noise when the current one is used up (the row index
        into ``_act_block``, advanced), and writes sin(gain·q_start + phase) (n,) into
        ``rsin`` with numpy's sin, as the numpy path (the argument is reused when the last
        step left it ready).  Shared by `_step_fused` and `_step_fused_aba`.
        """
        i = self._block_i
        if use_noise:
            if i >= self._act_block.shape[0]:
                self._act_block = self._act_rng.standard_normal((self._block, self.n))
                self._act_block *= self.torque_noise
                i = 0
            self._block_i = i + 1
        if use_ripple:  # numpy's sin, as the numpy path (not the C library's)
            if not self._ripple_ready:
                np.multiply(rgain, q_start, out=arg)
                arg += self._ripple_phase
            sin(arg, rsin)
            self._ripple_ready = False
        return i

    def _fused_end(self, near_bound: bool, q: np.ndarray, qd: np.ndarray, out: np.ndarray,
                   sensing: bool, qm: np.ndarray, qdm: np.ndarray, use_ripple: bool) -> float:
        """
        End a fused step: advance the step count; return the new time, s.

        ``near_bound`` (the kernel's bounds test failed or was too close to call): the exact
        check of `_end_step` (raises on divergence), then rows 2, 3 of ``out`` (q, q̇) and
        the sensing into ``qm``, ``qdm`` that the kernel left undone.  Shared by
        `_step_fused` and `_step_fused_aba`.
        """
        if near_bound:
            t = self._end_step(q, qd, out[1])
            out[2] = q
            out[3] = qd
            if sensing:
                self._k_sense(out[2], out[3], self._quantise, self._inv_resolution,
                              self.encoder_resolution, self._drive_velocity, self._q_counted,
                              self._v_filtered, self._keep, self._vel_gain, qm, qdm)
            return t
        self._step += 1
        self._ripple_ready = use_ripple
        return self._step * self.dt

    def _step_fused(self, cmd: np.ndarray) -> SimState:
        """
        `_step_compiled` without random sensor / effort noise, in fewer calls (``cmd`` checked).

        The step's four read-only output vectors (τ_command, τ_applied, q, q̇) are the rows
        of one fresh (4, n) block, written by the kernels and made read-only at once (each
        row a read-only view owned by this step's state, never reused); the sensed q, q̇
        (writeable, as on the other paths) fresh (n,) arrays; the last
        substep's kernel also checks the bounds (exactly, in Python, near them), copies the
        state, senses it and computes the next step's ripple argument; the kernels take the
        simulator's vectors packed (`plant_kernels.packed_*`).  The same IEEE operations in
        the same order as `_step_compiled` and the numpy path (test_loop_fast_paths.py,
        test_speed6_plant.py).
        """
        (n, model, data, aba, q, qd, tau_net, w, c, f, sc, p_actuate, p_advance, p_finish,
         more_substeps, sensing, use_noise, use_ripple, arg, rsin, rgain, zero, commanded,
         empty, sin) = self._fused_context
        state = self._state
        q_start, qd_start = state.q, state.qd
        out = empty((4, n))
        if sensing:
            qm, qdm = empty(n), empty(n)
        else:
            qm = qdm = zero  # (not written: sensing off)
        i = self._fused_actuation_inputs(q_start, use_noise, use_ripple, arg, rsin, rgain, sin)
        stuck = self._stuck
        if not cmd.flags.c_contiguous:  # (the entry points take C-contiguous arrays only)
            cmd = cmd.copy()
        p_actuate(cmd, self._act_block, i, out, stuck, w, c, f, sc)
        # diag M(q) still cached from an earlier step: the value an event would fetch
        have_m = self._m_diag is not None and self._step - self._m_diag_step < 10
        qdd_true = qdd = aba(model, data, q, qd, tau_net)
        for _ in more_substeps:
            if p_advance(qdd, stuck, have_m, out, w, c, sc) < 0:
                self._mass_diagonal(q)  # fills diag M (cached over 10 steps)
                have_m = True
                p_advance(qdd, stuck, True, out, w, c, sc)
            qdd = aba(model, data, q, qd, tau_net)
        rc = p_finish(qdd, stuck, have_m, out, qm, qdm, w, c, f, sc)
        if rc == -1:
            self._mass_diagonal(q)  # fills diag M (cached over 10 steps)
            rc = p_finish(qdd, stuck, True, out, qm, qdm, w, c, f, sc)
        t = self._fused_end(rc == -2, q, qd, out, sensing, qm, qdm, use_ripple)
        out.setflags(write=False)
        qdd_true.setflags(write=False)
        tau_command, tau_applied, q_new, qd_new = out  # read-only row views
        if not (use_noise or use_ripple):
            tau_applied = tau_command  # as the numpy path: one array (the same values)
        if not sensing:
            qm, qdm = q_new, qd_new
        effort = tau_command if commanded else tau_applied
        self._state = st = _make_state(t, self._step, q_new, qd_new, qm, qdm, qdd_true,
                                       tau_applied, q_start, qd_start, tau_command, effort)
        return st

    def _aba_compiled(self, model: pin.Model, data: pin.Data, q: np.ndarray, qd: np.ndarray,
                      tau: np.ndarray) -> np.ndarray:
        """
        ``pin.aba(model, data, q, qd, tau)`` by `plant_kernels.aba` (``dynamics='compiled'``).

        q (n,) rad, q̇ (n,) rad/s, τ (n,) N·m, float64 C-contiguous (the simulator's own
        vectors); returns a fresh q̈ (n,) rad/s².  ``model`` and ``data`` are not used (this
        simulator's model, as its chain).
        """
        out = np.empty(self.n)
        plant_kernels.aba(self._dyn, q, qd, tau, out, self._aba_scr)
        return out

    def _step_fused_aba(self, cmd: np.ndarray) -> SimState:
        """
        `_step_fused` with ``dynamics='compiled'``: the whole step in one kernel call.

        `plant_kernels.fused_step` does the actuation, every substep (the compiled ABA, the
        event rule with diag M(q) compiled when an event needs it and it is not cached, the
        integration), the bounds test, the copies and the sensing; q̈ of the first substep is
        row 4 of the step's fresh (5, n) block (read-only, as the other four rows).  Python
        only for the ripple's sine (numpy's, as on the other paths), the noise block, the
        diag M cache's step and the exact bounds test near a bound.  The same IEEE operations
        in the same order as `_step_compiled` and the numpy path with these dynamics
        (test_speed7_plant.py).
        """
        (n, q, qd, w, c, f, sc, dyn, scr, p_step, substeps, sensing, use_noise, use_ripple,
         arg, rsin, rgain, zero, commanded, empty, sin) = self._aba_context
        state = self._state
        q_start, qd_start = state.q, state.qd
        out = empty((5, n))
        if sensing:
            qm, qdm = empty(n), empty(n)
        else:
            qm = qdm = zero  # (not written: sensing off)
        i = self._fused_actuation_inputs(q_start, use_noise, use_ripple, arg, rsin, rgain, sin)
        if not cmd.flags.c_contiguous:  # (the entry points take C-contiguous arrays only)
            cmd = cmd.copy()
        # diag M(q) still cached from an earlier step: the value an event would fetch
        have_m = self._m_diag is not None and self._step - self._m_diag_step < 10
        rc = p_step(cmd, self._act_block, i, out, self._stuck, have_m, qm, qdm, w, c, f, sc,
                    dyn, scr, substeps)
        if rc & 1:  # diag M(q) evaluated in this step (at its start's step count)
            self._m_diag = w[plant_kernels.W_MDIAG].tolist()
            self._m_diag_step = self._step
        t = self._fused_end(bool(rc & 2), q, qd, out, sensing, qm, qdm, use_ripple)
        out.setflags(write=False)
        tau_command, tau_applied, q_new, qd_new, qdd_true = out  # read-only row views
        if not (use_noise or use_ripple):
            tau_applied = tau_command  # as the numpy path: one array (the same values)
        if not sensing:
            qm, qdm = q_new, qd_new
        effort = tau_command if commanded else tau_applied
        self._state = st = _make_state(t, self._step, q_new, qd_new, qm, qdm, qdd_true,
                                       tau_applied, q_start, qd_start, tau_command, effort)
        return st

    def _mass_diagonal(self, q: np.ndarray) -> list[float]:
        """Return diag M(q) (kg·m²) as a list, re-evaluated at most every 10 steps."""
        if self._m_diag is None or self._step - self._m_diag_step >= 10:
            if self._dyn is not None:
                plant_kernels.mass_diagonal(self._dyn, q, self._aba_scr, self._m_diag_arr)
                self._m_diag = self._m_diag_arr.tolist()
            else:
                self._m_diag = pin.crba(self.model, self.data, q).diagonal().tolist()
                self._m_diag_arr[:] = self._m_diag
            self._m_diag_step = self._step
        return self._m_diag

    def _stick_slip_substeps_py(self, tau_applied: np.ndarray) -> np.ndarray:
        """
        Integrate one step with stick-slip friction (event rule, class docstring); return q̈₀.

        The numpy path of `step` and the reference of the compiled steps' substeps (tests
        compare them).
        """
        # Scalar Python per joint: for 6 joints far cheaper than a dozen numpy calls.
        q, qd, buf = self._q, self._qd, self._qdd
        model, data, h = self.model, self.data, self.h
        cp, cn, b, rm1, tsp, tsn, ivs = self._ss_coeffs
        stuck, hold = self._stuck, self._hold  # numpy (n,) bool / float, state across steps
        st, hd = stuck.tolist(), hold.tolist()
        n = self.n
        rng_n = range(n)
        exp = math.exp
        m_diag = None
        qdd_true = None
        changed = False
        for _ in range(self.substeps):
            v = qd.tolist()
            tf = [0.0] * n
            for j in rng_n:
                x = v[j]
                if st[j]:
                    tf[j] = hd[j]
                elif x > 0.0:
                    y = x * ivs
                    tf[j] = cp[j] * (1.0 + rm1[j] * exp(-y * y)) + b[j] * x
                elif x < 0.0:
                    y = x * ivs
                    tf[j] = cn[j] * (1.0 + rm1[j] * exp(-y * y)) + b[j] * x
            qdd = self._aba(model, data, q, qd, np.subtract(tau_applied, tf))
            if qdd_true is None:
                qdd_true = qdd
            acc = qdd.tolist()
            new = [v[j] + h * acc[j] for j in rng_n]
            for j in rng_n:
                if not st[j] and v[j] * new[j] > 0.0:
                    continue  # slipping on in the same direction
                if m_diag is None:
                    m_diag = self._mass_diagonal(q)
                changed = True
                # net non-friction torque on joint j (per-joint estimate with M_jj)
                net = tf[j] + m_diag[j] * acc[j]
                if st[j] and not tsn[j] <= net <= tsp[j]:
                    ts = tsp[j] if net > 0.0 else tsn[j]
                    new[j] = h * (net - ts) / m_diag[j]   # breaks away
                    st[j] = False
                    hd[j] = 0.0
                else:  # sticks (or reaches / crosses zero and is caught)
                    new[j] = 0.0
                    st[j] = True
                    hd[j] = tsn[j] if net < tsn[j] else (tsp[j] if net > tsp[j] else net)
            qd[:] = new
            np.multiply(qd, h, out=buf)
            q += buf
        if changed:
            stuck[:] = st
            hold[:] = hd
        return qdd_true

    def energy(self) -> float:
        """Total mechanical energy ½q̇ᵀM(q)q̇ + potential (J) of the current true state."""
        q, qd = self._q, self._qd
        M = pin.crba(self.model, self.data, q)
        M = np.triu(M) + np.triu(M, 1).T
        pot = pin.computePotentialEnergy(self.model, self.data, q)
        return float(0.5 * qd @ M @ qd + pot)
