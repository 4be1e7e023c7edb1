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
The ROS-free controller component: trajectory, /reference out, feedforward in, torque out.

Holds everything the ``controller`` ROS node does.  Every ``reference_period`` (10 ms) it
publishes on ``/reference`` the desired positions, velocities and accelerations for the *next*
interval (one point per control step; the first message also covers the current interval), so
that the learner has one tick to answer on ``/feedforward``.  Every control step (1 ms) it reads
the newest joint state, looks up the feedforward torque for the current time (matched by absolute
time = header.stamp + time_from_start) and publishes the total torque command on
``/effort_controller/commands``.

Control laws (``control``):
* ``pd_feedforward`` (default): τ = τ_ff + Kp·e + Kd·ė.
* ``computed_torque``: τ = τ_ff + M̂(q)·(Kp·e + Kd·ė), the computed-torque law of the paper's
  eq. 2 with the model's acceleration term split off: τ_ff = f̂(q_d, q̇_d, q̈_d) is the learner's
  torque at the reference and M̂ the a-priori inertia matrix; to first order in the tracking error
  this equals f̂(q, q̇, q̈_d + Kp·e + Kd·ė).  The learner runs at 100 Hz and cannot answer at the
  measured state every millisecond, which is why the law is written this way.
* ``pd``: τ = Kp·e + Kd·ė (feedforward ignored).
When no feedforward is available for the current step (start-up, or the learner is late), the
feedback part alone is applied and the miss is counted (``feedforward_missing``) and logged once.
"""

from __future__ import annotations

from collections import Counter
import logging
import math
from typing import Any

from inverse_dynamics_learner import ros_messages as rm
import numpy as np
import pinocchio as pin
from sim_node import control_kernels, plant_kernels
from sim_node.trajectories import JointTrajectory

LOGGER = logging.getLogger(__name__)

JOINT_STATES = '/joint_states'
FEEDFORWARD = '/feedforward'
COMMANDS = '/effort_controller/commands'
REFERENCE = '/reference'
CONTROL_LAWS = ('pd_feedforward', 'computed_torque', 'pd')


def _gains(name: str, value: Any, n: int) -> np.ndarray:
    arr = np.array(value, dtype=float).reshape(-1)
    if arr.size == 1:
        arr = np.full(n, arr[0])
    if arr.shape != (n,) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ValueError(f'{name} must be {n} finite gains >= 0, got {value!r}')
    return arr


def _sealed(arr: np.ndarray) -> np.ndarray:
    """Return a read-only C-contiguous ``arr`` (n,): itself if it is its own writeable copy."""
    if not arr.flags.c_contiguous or not arr.flags.owndata:  # (never for parsed copies)
        arr = np.array(arr, order='C')
    arr.setflags(write=False)
    return arr


class ControllerComponent:
    """
    Trajectory generation and joint torque control from ROS 2 messages.

    Parameters
    ----------
        trajectory: Periodic desired joint trajectory on the control grid.
        joint_names: Names of the n joints, in model order.
        control: One of ``CONTROL_LAWS``.
        kp: Position gains (n,): N·m/rad for ``pd*``, 1/s² for ``computed_torque``.
        kd: Velocity gains (n,): N·m·s/rad for ``pd*``, 1/s for ``computed_torque``.
        effort_limits: Output clamp (n,), N·m.
        dt: Control period, s (must equal the trajectory grid step).
        reference_period: Period of ``/reference``, s (a multiple of ``dt``).
        a_priori_model: Pinocchio model whose inertia matrix M̂(q) ``computed_torque`` uses.

    """

    inputs = {
        JOINT_STATES: 'sensor_msgs/msg/JointState',
        FEEDFORWARD: 'trajectory_msgs/msg/JointTrajectory',
    }
    outputs = {
        COMMANDS: 'std_msgs/msg/Float64MultiArray',
        REFERENCE: 'trajectory_msgs/msg/JointTrajectory',
    }

    def __init__(
        self,
        trajectory: JointTrajectory,
        joint_names: list[str],
        control: str,
        kp: Any,
        kd: Any,
        effort_limits: Any,
        dt: float = 1e-3,
        reference_period: float = 0.01,
        a_priori_model: pin.Model | None = None,
    ) -> None:
        n = len(joint_names)
        if control not in CONTROL_LAWS:
            raise ValueError(f'control must be one of {CONTROL_LAWS}, got {control!r}')
        if control == 'computed_torque' and a_priori_model is None:
            raise ValueError("control 'computed_torque' needs a_priori_model (for M̂(q))")
        if not dt > 0:
            raise ValueError(f'dt must be > 0 s, got {dt!r}')
        self.period_ns = int(round(dt * 1e9))
        self.reference_period_ns = int(round(reference_period * 1e9))
        if self.reference_period_ns <= 0 or self.reference_period_ns % self.period_ns:
            raise ValueError(
                f'reference_period must be a positive multiple of dt = {dt} s, '
                f'got {reference_period!r}'
            )
        grid_dt = trajectory.period / len(trajectory.times)
        if abs(grid_dt - dt) > 1e-12:
            raise ValueError(f'trajectory grid step {grid_dt} s must equal dt = {dt} s')
        self.trajectory = trajectory
        self._n_samples = int(trajectory.n_samples)
        self._origin_ns = 0  # time of the trajectory's sample 0
        # /reference relative times (K,) ns per window offset, immutable (sealed)
        self._window_times: dict[int, np.ndarray] = {}
        # per trajectory: (trajectory, its q, q̇, q̈ tables, their (3, N, n) stack or None)
        self._ref_tables: dict[int, tuple[Any, ...]] = {}
        self._ref_names: list[str] | None = None  # the checked names the stacks were made for
        self._next: tuple[JointTrajectory, int] | None = None  # scheduled switch
        self.joint_names = list(joint_names)
        self.n_joints = n
        self.control = control
        self.kp = _gains('kp', kp, n)
        self.kd = _gains('kd', kd, n)
        lim = np.array(effort_limits, dtype=float)
        if lim.shape != (n,) or np.any(~(lim > 0)):
            raise ValueError(f'effort_limits must be {n} values > 0 N·m, got {effort_limits!r}')
        self.effort_limits = lim
        self._neg_limits = -lim
        self.dt = float(dt)
        self._model = a_priori_model
        self._data = a_priori_model.createData() if a_priori_model is not None else None
        self._q: np.ndarray | None = None
        self._qd: np.ndarray | None = None
        self._ff: dict[int, np.ndarray] = {}
        self._ff_oldest: int | None = None  # <= min(self._ff); None when empty
        self._ff_on_grid = True  # every stored time is a multiple of period_ns
        self._last_js_stamp: int | None = None
        self.rejected: Counter[str] = Counter()
        self.feedforward_missing = 0
        self._missing_logged = False
        self.last_error = np.zeros(n)
        #: desired positions (n,) rad of the last command, None before the first one
        self.last_desired: np.ndarray | None = None
        self.last_tau = np.zeros(n)
        self.last_tau_ff: np.ndarray | None = None
        # the PD(+FF) laws on the compiled kernel (bit for bit the numpy expressions below)
        self._compiled = control_kernels.AVAILABLE and control != 'computed_torque'
        self._zero_n = np.zeros(n)
        self._tau_scratch = np.empty(n)  # the compiled law's torque, before its command copy
        self._zero_n.flags.writeable = False  # (like the stored feedforward rows: one type)
        self._pd = control_kernels.pd_command
        self._pd_traj: JointTrajectory | None = None  # the trajectory `_pd` is bound for
        if self._compiled:  # compile for these arrays now (read-only tables), not in the loop
            # (the joint states `receive` stores are read-only (n,) float64: `_sealed`)
            scratch = np.zeros(n)
            scratch.flags.writeable = False
            control_kernels.pd_command(trajectory.q, trajectory.qd, 0, scratch, scratch,
                                       self.kp, self.kd, scratch, False, self._neg_limits,
                                       self.effort_limits, np.empty(n), np.empty(n))
            if all(a.dtype == np.float64 and a.flags.c_contiguous
                   for a in (trajectory.q, trajectory.qd, self.kp, self.kd, lim)):
                # the entry point for exactly these types (no per-argument dispatch): used
                # while this trajectory is followed, with the C-contiguous float64 (n,)
                # read-only joint states and writeable feedforward rows `receive` stores
                self._pd = plant_kernels.fast_entry(
                    control_kernels.pd_command, trajectory.q, trajectory.qd, 0, scratch,
                    scratch, self.kp, self.kd, self._zero_n, False, self._neg_limits,
                    self.effort_limits, np.empty(n), np.empty(n))
                self._pd_traj = trajectory

    # ------------------------------------------------------------------ inputs
    def receive(self, topic: str, msg: Any) -> None:
        """Take a joint state or a feedforward message (malformed ones are counted)."""
        try:
            if topic == JOINT_STATES:
                # (the plant's sealed message: its own read-only arrays, unchecked; any other
                # message: `parse_joint_state`'s checked copies)
                stamp, q, qd, _ = rm._parse_joint_state_sealed(msg, self.joint_names,
                                                               require_effort=False)
                last = self._last_js_stamp
                if last is not None and stamp <= last:
                    raise rm.MessageError('stamp', 'joint state stamp did not increase')
                self._last_js_stamp = stamp
                if q.flags.writeable or qd.flags.writeable:  # the parser's copies: sealed too
                    q, qd = _sealed(q), _sealed(qd)  # (one kernel type: read-only C (n,))
                self._q, self._qd = q, qd
            elif topic == FEEDFORWARD:
                # (the learner's sealed message: its own immutable arrays, unchecked; any
                # other message: `parse_joint_trajectory`'s checked copies)
                ff = rm._parse_joint_trajectory_sealed(msg, self.joint_names,
                                                       require=('positions', 'efforts'))
                base = ff.stamp_ns
                efforts = ff.efforts  # (a new parsed array, or the sealed immutable block)
                if efforts.flags.writeable or not efforts.flags.c_contiguous:
                    if not efforts.flags.c_contiguous:  # (rows: C (n,) for the kernel)
                        efforts = np.ascontiguousarray(efforts)
                    efforts.setflags(write=False)  # (the kernel's type; logged by reference)
                store = self._ff
                if not store:
                    self._ff_on_grid = True
                times = ff.times_from_start_ns.tolist()
                for t, eff in zip(times, efforts, strict=True):
                    store[base + t] = eff
                if self._ff_on_grid:
                    step = self.period_ns
                    self._ff_on_grid = base % step == 0 and not any(t % step for t in times)
                self._ff_oldest = min(store)
            else:
                raise ValueError(f'topic must be one of {sorted(self.inputs)}, got {topic!r}')
        except rm.MessageError as err:
            key = f'{topic}:{err.reason}'
            if self.rejected[key] == 0:
                LOGGER.warning('rejected %s message (%s): %s', topic, err.reason, err)
            self.rejected[key] += 1

    # ------------------------------------------------------------------ trajectory switch
    def switch_trajectory(self, trajectory: JointTrajectory, start_ns: int) -> None:
        """
        Follow ``trajectory`` from ``start_ns`` on (its sample 0 at ``start_ns``).

        ``start_ns`` must be a multiple of the reference period and not in the past of the
        reference already published: /reference windows from ``start_ns`` on are taken from the
        new trajectory, the commands from ``start_ns`` on too. The caller makes the two
        trajectories join smoothly (e.g. both at rest at the same pose).
        """
        grid_dt = trajectory.period / len(trajectory.times)
        if abs(grid_dt - self.dt) > 1e-12:
            raise ValueError(f'trajectory grid step {grid_dt} s must equal dt = {self.dt} s')
        if start_ns < 0 or start_ns % self.reference_period_ns:
            raise ValueError(f'start_ns must be a multiple >= 0 of the reference period '
                             f'{self.reference_period_ns} ns, got {start_ns}')
        self._next = (trajectory, int(start_ns))

    def _maybe_switch(self, t_ns: int) -> None:
        """Make the scheduled trajectory the current one once ``t_ns`` reaches its start."""
        if self._next is not None and t_ns >= self._next[1]:
            self.trajectory, self._origin_ns = self._next
            self._n_samples = int(self.trajectory.n_samples)
            self._next = None

    # ------------------------------------------------------------------ update
    def _window_table(self, traj: JointTrajectory) -> np.ndarray | None:
        """
        Return the read-only (3, N, n) stack of ``traj``'s q, q̇, q̈ tables, or None.

        Made once per trajectory (and its three tables, by identity) when each table is a
        read-only float64 (N, n) array, all finite (as `JointTrajectory` stores them) and
        the joint names pass `joint_trajectory`'s checks; None otherwise (or once the names
        changed), and `_reference_message` then takes `joint_trajectory` (its checks, its
        errors).  The tables are never written (read-only), so the stack stays equal to them.
        """
        q, qd, qdd = traj.q, traj.qd, traj.qdd
        ctx = self._ref_tables.get(id(traj))
        if ctx is not None and ctx[0] is traj and ctx[1] is q and ctx[2] is qd \
                and ctx[3] is qdd:
            return ctx[4] if self.joint_names == self._ref_names else None
        table = None
        n = self.n_joints
        try:
            names = list(rm._checked_names(tuple(self.joint_names), 'names'))
        except (TypeError, ValueError):
            names = None
        if names is not None and len(names) == n and all(
                type(a) is np.ndarray and a.dtype == np.float64 and a.ndim == 2
                and a.shape == q.shape and a.shape[1] == n and not a.flags.writeable
                for a in (q, qd, qdd)):
            stack = np.stack((q, qd, qdd))
            if np.isfinite(stack).all():
                table = stack
                table.setflags(write=False)
                self._ref_names = names
        if len(self._ref_tables) >= 4:
            self._ref_tables.clear()
        self._ref_tables[id(traj)] = (traj, q, qd, qdd, table)  # (holds traj: a unique id)
        return table if table is not None and self.joint_names == self._ref_names else None

    def _reference_message(self, now_ns: int) -> Any:
        step = self.period_ns
        first = now_ns + (0 if now_ns == 0 else self.reference_period_ns)
        last = now_ns + 2 * self.reference_period_ns
        traj, origin = self.trajectory, self._origin_ns
        if self._next is not None and first >= self._next[1]:
            traj, origin = self._next  # the window lies after the scheduled switch
        k0, count = first // step, (last - first) // step
        # relative times (first − now) + i·step: the same for every window but the first
        # (now is a multiple of the step), one immutable array per offset: shared by the
        # sealed messages, copied by `joint_trajectory`
        times = self._window_times.get(first - now_ns)
        if times is None:
            times = rm._sealed_copy(np.arange(count, dtype=np.int64) * step + (first - now_ns))
            self._window_times[first - now_ns] = times
        i0 = (k0 - origin // step) % traj.n_samples
        table = self._window_table(traj)
        if table is not None and i0 + count <= table.shape[1]:
            # the window does not wrap: one copy of the rows of the prepared (3, N, n) table,
            # whose three (count, n) blocks are the message's fields (what `joint_trajectory`
            # makes of the row slices below: the same values, row blocks of one new array)
            # Sealed (immutable, bytes-backed, see `rm._joint_trajectory_sealed`): the learner's
            # sealed parse returns these blocks without checks or copies
            w = rm._sealed_copy(table[:, i0:i0 + count])
            return rm._joint_trajectory_sealed(now_ns, self._ref_names.copy(), times,
                                               (w[0], w[1], w[2], None))
        if i0 + count <= traj.n_samples:  # the window does not wrap: row slices, no gather
            q, qd, qdd = traj.q[i0:i0 + count], traj.qd[i0:i0 + count], \
                traj.qdd[i0:i0 + count]
        else:
            idx = (np.arange(k0, k0 + count) - origin // step) % traj.n_samples
            q, qd, qdd = traj.q[idx], traj.qd[idx], traj.qdd[idx]
        return rm.joint_trajectory(now_ns, self.joint_names, times, q, qd, qdd)

    def update(self, now_ns: int) -> list[tuple[str, Any]]:
        """Publish the reference (every reference period) and the torque command for now."""
        if now_ns % self.reference_period_ns:
            out: list[tuple[str, Any]] = []
        else:
            out = [(REFERENCE, self._reference_message(now_ns))]
        if self._q is None:
            return out  # no joint state yet: nothing to control
        if self._next is not None:
            self._maybe_switch(now_ns)
        traj = self.trajectory
        # (origin 0 until a switch_trajectory)
        i = ((now_ns - self._origin_ns) // self.period_ns) % self._n_samples
        ff = self._ff
        tau_ff = ff.pop(now_ns, None)
        control = self.control
        if control == 'pd':
            tau_ff = None  # feedforward ignored
        oldest = self._ff_oldest  # a lower bound of the stored times (None: nothing stored)
        if oldest == now_ns:  # the oldest point was now's: a bound of the rest, not below now
            # (a bound < the next now, e.g. now + 1 ns, would make every next step scan):
            # the next grid time when all are on the grid, else the exact minimum
            if not ff:
                self._ff_oldest = oldest = None
            elif self._ff_on_grid:
                self._ff_oldest = oldest = now_ns + self.period_ns
            else:
                self._ff_oldest = oldest = min(ff)
        # Drop feedforward points that are already in the past.
        if oldest is not None and oldest < now_ns:
            for t in [t for t in ff if t < now_ns]:
                del ff[t]
            self._ff_oldest = min(ff) if ff else None
        if tau_ff is None and control != 'pd':
            self.feedforward_missing += 1
            if not self._missing_logged and now_ns > 0:
                LOGGER.warning('no feedforward for t = %.3f s: feedback only', now_ns * 1e-9)
                self._missing_logged = True
        if self._compiled:
            # (tau: the component's scratch, copied into the command below)
            e, tau = np.empty(self.n_joints), self._tau_scratch
            kernel = self._pd if traj is self._pd_traj else control_kernels.pd_command
            total = kernel(
                traj.q, traj.qd, i, self._q, self._qd, self.kp, self.kd,
                self._zero_n if tau_ff is None else tau_ff, tau_ff is not None,
                self._neg_limits, self.effort_limits, e, tau)
            # Σ|τ| < 1e300: every entry finite and the sum below too (no need to take it)
            if not total < 1e300 and not math.isfinite(sum(tau.tolist())):
                raise ValueError(f'torque command is not finite at t = {now_ns * 1e-9} s: '
                                 f'{tau}')
        else:
            e = traj.q[i] - self._q
            ed = traj.qd[i] - self._qd
            feedback = self.kp * e
            feedback += self.kd * ed
            if self.control == 'computed_torque':
                M = pin.crba(self._model, self._data, self._q)
                M = np.triu(M) + np.triu(M, 1).T
                feedback = M @ feedback
            tau = feedback if tau_ff is None else tau_ff + feedback
            tau = np.maximum(tau, self._neg_limits)  # = np.clip, several times cheaper
            np.minimum(tau, self.effort_limits, out=tau)
            if not math.isfinite(sum(tau.tolist())):  # NaN stays NaN through the clamp
                raise ValueError(f'torque command is not finite at t = {now_ns * 1e-9} s: '
                                 f'{tau}')
        # (tau is finite: the message's data an immutable copy, which the plant's parse need
        # not check again; last_tau is that copy)
        cmd = rm._float64_multiarray_sealed(tau)
        self.last_error = e
        self.last_desired = traj.q[i]
        self.last_tau = cmd.data
        self.last_tau_ff = tau_ff
        out.append((COMMANDS, cmd))
        return out
