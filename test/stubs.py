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


"""Shared test doubles and checks: a recording learner, the general trajectory parser, etc."""

from inverse_dynamics_learner import ros_messages as rm
import numpy as np


class RecordingLearner:
    """Learner protocol stub with ``n_joints`` joints; records the samples it is given."""

    def __init__(self, n_joints: int = 2) -> None:
        self.n_joints = n_joints
        self.samples = []

    def observe(self, q, qd, qdd, tau):
        self.samples.append((np.copy(q), np.copy(qd), np.copy(qdd), np.copy(tau)))

    def tick(self):
        pass

    def predict(self, q, qd, qdd):
        return np.zeros_like(q), np.zeros_like(q)

    def diagnostics(self):
        return {'learner': 'stub'}

    def reset(self):
        self.samples.clear()


def general_parse_joint_trajectory(msg, names, require):
    """Return ``rm.parse_joint_trajectory`` through its general path (the fast one off)."""
    saved = rm._parse_trajectory_fast
    rm._parse_trajectory_fast = lambda *args: None
    try:
        return rm.parse_joint_trajectory(msg, names, require=require)
    finally:
        rm._parse_trajectory_fast = saved


def step_feedforward_model(ctrl, want, now, k):
    """
    Step a controller at ``now`` (ns) and check its feedforward store against a dict model.

    ``want`` maps point times (ns) to efforts (n,) of the feedforward received so far; the
    controller must use the point of ``now`` (bit for bit) when there is one, and its store must
    then hold exactly the later points, its lower bound at or below them. Returns the model's
    remaining points (later than now). ``k`` labels a failing step.
    """
    ctrl.update(now)
    used = want.pop(now, None)
    assert (ctrl.last_tau_ff is None) == (used is None), k
    if used is not None:
        assert ctrl.last_tau_ff.tobytes() == used.tobytes()
    want = {t: e for t, e in want.items() if t > now}
    assert set(ctrl._ff) == set(want), k
    assert ctrl._ff_oldest is None if not want else ctrl._ff_oldest <= min(want), k
    return want


#: the array fields of a SimState (sim_node.simulator)
STATE_FIELDS = ('q', 'qd', 'q_measured', 'qd_measured', 'qdd_true', 'tau_applied', 'q_start',
                'qd_start', 'tau_command', 'effort_measured')


def assert_same_state(a, b, k):
    """Assert two SimStates equal bit for bit (values, dtypes, shapes, flags, aliasing)."""
    assert a.time == b.time and a.step == b.step
    for name in STATE_FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape, (k, name)
        assert x.tobytes() == y.tobytes(), (k, name)
        assert x.flags.writeable == y.flags.writeable, (k, name)
    assert (a.tau_applied is a.tau_command) == (b.tau_applied is b.tau_command)
    assert (a.q_measured is a.q) == (b.q_measured is b.q)


def rosbags_cdr(msg):
    """Return rosbags' little-endian CDR bytes of a rosbags message (the reference serialiser)."""
    return bytes(rm.TYPESTORE.serialize_cdr(msg, msg.__msgtype__, little_endian=True))


#: PumaSimulator keyword sets that take the fused plant step down each of its branches
PLANT_PATH_CONFIGS = [
    # the realistic world (encoders, drive velocity, actuator noise, ripple, commanded effort)
    {'encoder_counts': 1000.0, 'velocity_source': 'drive', 'velocity_cutoff_hz': 200.0,
     'torque_noise': 0.3, 'torque_ripple': 0.4, 'ripple_cycles': 2.0,
     'effort_source': 'commanded'},
    # no sensing, ripple only, applied effort, three substeps
    {'torque_ripple': 0.5, 'ripple_cycles': 1.0, 'effort_source': 'applied', 'substeps': 3},
    # one substep (the first substep is the last), noise only, encoders with true velocity
    {'substeps': 1, 'torque_noise': 0.2, 'encoder_counts': 4000.0, 'velocity_source': 'true'},
    # neither noise nor ripple (τ_applied is τ_command), measured effort without noise
    {'effort_source': 'measured', 'velocity_source': 'drive'},
]


def plant_test_torques(sim, rbd, params, k):
    """
    Command (n,) N·m for step k of a plant path test: gravity, then break-away and reversal.

    From step 600 a sine of 1.5× the break-away torque on top (every branch of the stick-slip
    event rule); every 250th step (k % 250 == 7) far beyond the effort limits (clamped); every
    5th a strided array.  ``rbd``: the rigid-body model of ``params`` (a Puma560Parameters).
    """
    from sim_node.friction import StickSlipFriction

    breakaway = StickSlipFriction.from_parameters(params).static_pos
    tau = rbd.gravity(sim.state.q)
    if k >= 600:  # break away and reverse (every branch of the event rule)
        tau = tau + 1.5 * breakaway * np.sin(np.arange(6) + k * 0.004)
    if k % 250 == 7:
        tau = tau + 10.0 * params.effort_limits  # clamped
    if k % 5 == 0:
        tau = np.repeat(tau, 2)[::2]  # strided
    return tau
