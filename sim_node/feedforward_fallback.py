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
The controller's fallback when the learner's ``/feedforward`` stops: the model, ramped.

:class:`FeedforwardFallback` sits between the controller node and its
:class:`~sim_node.controller_component.ControllerComponent` (no change to the component): it
sees every ``/feedforward`` the node receives and, before each control step at ``t``, decides
the feedforward torque the component uses for ``t``:

* learned feedforward for ``t`` available and no ramp running: nothing to do (the component
  uses it);
* none for ``t`` (the learner is late, was killed, or has not started): the a-priori rigid-body
  model at the desired state, τ_m(t) = RNEA(q_d, q̇_d, q̈_d) + armature·q̈_d, plus the difference
  between the last torque applied and the model at the switch, decaying linearly to zero over
  ``ramp`` seconds, so the command does not step;
* learned feedforward back after an outage: the learned torque plus the difference to the last
  fallback torque, decaying over ``ramp`` seconds the same way.

The chosen torque is handed to the component as a one-point ``/feedforward`` message for ``t``
(which replaces any learned point for ``t``), so the component's control law, clamp and checks
stay the only ones. Units: N·m, times in integer ns.
"""

from __future__ import annotations

import logging
from typing import Any

from inverse_dynamics_learner import ros_messages as rm
import numpy as np
import pinocchio as pin

LOGGER = logging.getLogger(__name__)
FEEDFORWARD = '/feedforward'


class FeedforwardFallback:
    """
    Model-based, ramped feedforward for the control steps the learner does not cover.

    Parameters
    ----------
        component: The controller component (its ``trajectory``, ``joint_names``,
            ``period_ns`` and ``receive`` are used).
        model: The a-priori Pinocchio model (joint order = the component's joints).
        ramp: Time (s, > 0) over which the difference at a switch decays to zero.

    """

    def __init__(self, component: Any, model: pin.Model, ramp: float = 0.2) -> None:
        if not ramp > 0:
            raise ValueError(f'ramp must be > 0 s, got {ramp!r}')
        if model.nv != component.n_joints:
            raise ValueError(f'model must have {component.n_joints} joints, got {model.nv}')
        self.component = component
        self.model = model
        self.data = model.createData()
        self.armature = np.array(model.armature, dtype=float)
        self.ramp_ns = int(round(ramp * 1e9))
        self._learned: dict[int, np.ndarray] = {}
        self._last_tau: np.ndarray | None = None  # the feedforward used at the last step
        self._offset: np.ndarray | None = None  # difference at the last switch
        self._switch_ns: int | None = None
        self.active = False  # True while the model (not the learner) feeds forward
        self.switches_to_model = 0
        self.model_steps = 0  # control steps fed forward by the model
        self.switches_to_learner = 0

    def model_torque(self, t_ns: int) -> np.ndarray:
        """Return τ_m (n,) N·m of the a-priori model at the desired state of time ``t_ns``."""
        traj = self.component.trajectory
        i = (t_ns // self.component.period_ns) % traj.n_samples
        q, qd, qdd = traj.q[i], traj.qd[i], traj.qdd[i]
        return pin.rnea(self.model, self.data, q, qd, qdd) + self.armature * qdd

    def observe(self, msg: Any) -> None:
        """See a ``/feedforward`` message that the component also receives (bad ones: skip)."""
        try:
            ff = rm.parse_joint_trajectory(msg, self.component.joint_names,
                                           require=('positions', 'efforts'))
        except rm.MessageError:
            return  # the component rejects and counts it
        for t, eff in zip((ff.stamp_ns + ff.times_from_start_ns).tolist(), ff.efforts,
                          strict=True):
            self._learned[t] = eff

    def before_update(self, t_ns: int) -> np.ndarray | None:
        """
        Prepare the component's feedforward for the step at ``t_ns``; return what it injected.

        None means the component uses the learned feedforward it has for ``t_ns``.
        """
        learned = self._learned.pop(t_ns, None)
        if self._learned and min(self._learned) < t_ns:
            self._learned = {t: v for t, v in self._learned.items() if t > t_ns}
        if learned is None:
            tau = self.model_torque(t_ns)
            self.model_steps += 1
            if not self.active:
                self.active = True
                self.switches_to_model += 1
                self._switch_ns = t_ns
                self._offset = None if self._last_tau is None else self._last_tau - tau
                LOGGER.warning('no learned feedforward for t = %.3f s: the a-priori model, '
                               'ramped over %.2f s', t_ns * 1e-9, self.ramp_ns * 1e-9)
        else:
            tau = learned
            if self.active:
                self.active = False
                self.switches_to_learner += 1
                self._switch_ns = t_ns
                self._offset = None if self._last_tau is None else self._last_tau - tau
                LOGGER.warning('learned feedforward back at t = %.3f s, ramped in over %.2f s',
                               t_ns * 1e-9, self.ramp_ns * 1e-9)
        if self._offset is not None:
            left = 1.0 - (t_ns - self._switch_ns) / self.ramp_ns
            if left > 0.0:
                tau = tau + left * self._offset
            else:
                self._offset = None
        self._last_tau = tau
        if learned is not None and tau is learned:
            return None  # the component has exactly this point
        self.component.receive(FEEDFORWARD, rm.joint_trajectory(
            t_ns, self.component.joint_names, [0], self.component.trajectory.q[
                (t_ns // self.component.period_ns) % self.component.trajectory.n_samples
            ][None, :], efforts=tau[None, :]))
        return tau
