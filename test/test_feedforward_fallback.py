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

"""FeedforwardFallback: the model when the learner's feedforward stops, ramped both ways."""

from inverse_dynamics_learner import ros_messages as rm
import numpy as np
import pinocchio as pin
import pytest
from sim_node.feedforward_fallback import FeedforwardFallback
from sim_node.node_setup import build_controller_component
from sim_node.scenario import controller_a_priori_model, CONTROLLER_SCHEMA

MS = 1_000_000
RAMP = 0.05  # s


@pytest.fixture()
def setup():
    params = CONTROLLER_SCHEMA.defaults()
    comp = build_controller_component(params)
    model = controller_a_priori_model(params)
    return comp, model, FeedforwardFallback(comp, model, ramp=RAMP)


def _learned_message(comp, t0, k, offset):
    """Return a /feedforward for k steps from t0: the model torques plus ``offset``."""
    fb = FeedforwardFallback(comp, controller_a_priori_model(CONTROLLER_SCHEMA.defaults()))
    eff = np.array([fb.model_torque(t0 + i * MS) + offset for i in range(k)])
    idx = [((t0 + i * MS) // MS) % comp.trajectory.n_samples for i in range(k)]
    return rm.joint_trajectory(t0, comp.joint_names, np.arange(k) * MS,
                               comp.trajectory.q[idx], efforts=eff)


def test_model_torque_at_rest_is_the_gravity_torque(setup):
    comp, model, fb = setup
    traj = comp.trajectory
    i = int(np.argmin(np.abs(traj.qd).sum(axis=1) + np.abs(traj.qdd).sum(axis=1)))
    q = traj.q[i]
    gravity = pin.computeGeneralizedGravity(model, model.createData(), q)
    moving = np.abs(traj.qd[i]).max() + np.abs(traj.qdd[i]).max()
    tau = fb.model_torque(i * MS)
    # at (near) rest the inverse dynamics are the gravity torque (a second pinocchio algorithm)
    assert np.allclose(tau, gravity, atol=1e-6 + 50 * moving)


def test_switch_to_the_model_is_continuous_and_linear_and_back_again(setup):
    comp, model, fb = setup
    offset = np.array([5.0, -8.0, 3.0, 1.0, -1.0, 0.5])
    msg = _learned_message(comp, 0, 20, offset)
    comp.receive('/feedforward', msg)
    comp.receive('/joint_states', rm.joint_state(0, comp.joint_names, comp.trajectory.q[0],
                                                 comp.trajectory.qd[0]))
    fb.observe(msg)
    for t in range(0, 20 * MS, MS):  # learned steps: nothing injected
        assert fb.before_update(t) is None
        comp.update(t)
    assert not fb.active
    ramp_steps = int(RAMP * 1e3)
    injected = []
    for t in range(20 * MS, (20 + ramp_steps + 5) * MS, MS):  # the learner stopped
        injected.append((t, fb.before_update(t)))
        comp.update(t)
    assert fb.active and fb.switches_to_model == 1
    # continuous: the difference at the switch is the last learned torque minus the model
    jump = fb.model_torque(19 * MS) + offset - fb.model_torque(20 * MS)
    for t, tau in injected:
        left = max(0.0, 1.0 - (t - 20 * MS) / (RAMP * 1e9))
        assert np.allclose(tau, fb.model_torque(t) + left * jump, atol=1e-9)
    # the command used the injected feedforward: tau_ff of the last step is the model's
    assert np.allclose(comp.last_tau_ff, fb.model_torque(injected[-1][0]))
    # back: learned feedforward with a new offset is ramped in from the model
    t_back = injected[-1][0] + MS
    msg = _learned_message(comp, t_back, ramp_steps + 5, -offset)
    comp.receive('/feedforward', msg)
    fb.observe(msg)
    first = fb.before_update(t_back)
    # no step at the switch: the last fallback torque (the plain model, its ramp was over)
    assert np.allclose(first, fb.model_torque(t_back - MS), atol=1e-9)
    assert fb.switches_to_learner == 1 and not fb.active
    back = fb.model_torque(t_back - MS) - (fb.model_torque(t_back) - offset)
    for k in range(1, ramp_steps + 5):
        t = t_back + k * MS
        tau = fb.before_update(t)
        left = 1.0 - k * MS / (RAMP * 1e9)
        if left > 0:
            assert np.allclose(tau, fb.model_torque(t) - offset + left * back, atol=1e-9)
        else:
            assert tau is None  # the component's own learned point


def test_commands_do_not_step_when_the_learner_stops(setup):
    comp, model, fb = setup
    offset = np.array([10.0, 20.0, 5.0, 1.0, 1.0, 1.0])
    plain = build_controller_component(CONTROLLER_SCHEMA.defaults())
    msg = _learned_message(comp, 0, 30, offset)
    state = rm.joint_state(0, comp.joint_names, comp.trajectory.q[0], comp.trajectory.qd[0])
    for c in (comp, plain):
        c.receive('/feedforward', msg)
        c.receive('/joint_states', state)
    steps = {id(comp): [], id(plain): []}
    for t in range(0, 40 * MS, MS):
        fb.before_update(t)
        for c in (comp, plain):
            c.update(t)
            steps[id(c)].append(c.last_tau.copy())
    with_fb = np.abs(np.diff(steps[id(comp)], axis=0)).max(axis=0)
    without = np.abs(np.diff(steps[id(plain)], axis=0)).max(axis=0)
    # without the fallback the command drops by the whole feedforward (the jump the fallback
    # removes); with it, 1 ms steps stay those of the moving model plus the ramp's slope
    assert np.all(without > 0.9 * np.abs(fb.model_torque(30 * MS) + offset) - 1.0)
    assert np.all(with_fb < 0.1 * without + 0.5)


def test_bad_ramp_is_refused(setup):
    comp, model, _fb = setup
    with pytest.raises(ValueError, match='ramp must be > 0'):
        FeedforwardFallback(comp, model, ramp=0.0)
