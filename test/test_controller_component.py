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


"""The controller component the runner and the ROS node drive: control laws and rejections."""

import os

from inverse_dynamics_learner import ros_messages as rm
import numpy as np
import pytest
from sim_node.cli import load_run_config
from sim_node.controller_component import ControllerComponent
from sim_node.controllers import PD_KD, PD_KP
from sim_node.plant_component import PlantComponent
from sim_node.puma560 import build_model, default_puma560, JOINT_NAMES, PUMA_EFFORT_LIMITS
from sim_node.run_job import run_closed_loop
from sim_node.simulator import PumaSimulator
from sim_node.trajectories import asterisk_joint_trajectory, JointTrajectory
from sim_node.worlds import override_strings
from stubs import step_feedforward_model

NAMES = list(JOINT_NAMES)


@pytest.fixture(scope='module')
def short_trajectory():
    return asterisk_joint_trajectory(build_model(default_puma560()), n_rays=2)


def test_computed_torque_with_the_exact_model_tracks_within_001_deg(tmp_path):
    # The runner's computed-torque law (feedforward + M̂(q)·(Kp e + Kd ė)) with an exact a-priori
    # model and no learning: the error is the integrator's, not the model's (issue 3).
    # In the ideal world (exact sensors, no latency, smooth friction known to the model).
    common = override_strings('ideal') + [
        'learner.learner=none', 'controller.control=computed_torque', 'invdyn.record=false',
        'invdyn.plots=false', 'invdyn.progress=false', 'invdyn.duration=6.4']
    exact = common + ['controller.model_error=0', 'learner.model_error=0']
    report = run_closed_loop(load_run_config(None, exact), tmp_path / 'ct',
                             stream=open(os.devnull, 'w'))
    cycle = np.array(report['rms_error_deg']['first_cycle'])
    assert np.all(cycle < 0.01), cycle
    wrong = run_closed_loop(load_run_config(None, common), tmp_path / 'ct_wrong',
                            stream=open(os.devnull, 'w'))
    assert np.mean(wrong['rms_error_deg']['first_cycle']) > 10 * np.mean(cycle)


def _controller(traj, control='pd_feedforward'):
    model = build_model(default_puma560())
    return ControllerComponent(traj, NAMES, control, PD_KP, PD_KD, PUMA_EFFORT_LIMITS,
                               a_priori_model=model)


def test_pd_feedforward_law_matches_its_formula_and_clamps(short_trajectory):
    ctrl = _controller(short_trajectory)
    q_d, qd_d, _ = short_trajectory.sample_index(3)
    q = q_d - 0.01
    qd = qd_d + 0.02
    ctrl.receive('/joint_states', rm.joint_state(3_000_000, NAMES, q, qd, np.zeros(6)))
    ff = np.array([1.0, -2.0, 3.0, 0.1, 0.2, 500.0])  # the last one exceeds the limit
    pos = np.tile(q_d, (1, 1))
    ctrl.receive('/feedforward', rm.joint_trajectory(0, NAMES, [3_000_000], pos, efforts=[ff]))
    out = dict(ctrl.update(3_000_000))
    tau = rm.parse_float64_multiarray(out['/effort_controller/commands'], 6)
    expected = np.clip(ff + PD_KP * 0.01 + PD_KD * -0.02, -PUMA_EFFORT_LIMITS, PUMA_EFFORT_LIMITS)
    np.testing.assert_allclose(tau, expected, rtol=1e-12)
    assert tau[5] == PUMA_EFFORT_LIMITS[5]


def test_missing_feedforward_falls_back_to_feedback_and_is_counted(short_trajectory):
    ctrl = _controller(short_trajectory)
    q_d, qd_d, _ = short_trajectory.sample_index(5)
    ctrl.receive('/joint_states', rm.joint_state(5_000_000, NAMES, q_d - 0.01, qd_d,
                                                 np.zeros(6)))
    out = dict(ctrl.update(5_000_000))
    tau = rm.parse_float64_multiarray(out['/effort_controller/commands'], 6)
    np.testing.assert_allclose(tau, PD_KP * 0.01, rtol=1e-12)
    assert ctrl.feedforward_missing == 1


def test_malformed_messages_are_rejected_and_counted_without_effect(short_trajectory):
    ctrl = _controller(short_trajectory)
    q_d, qd_d, _ = short_trajectory.sample_index(2)
    ctrl.receive('/joint_states', rm.joint_state(2_000_000, NAMES, q_d, qd_d, np.zeros(6)))
    good = dict(ctrl.update(2_000_000))['/effort_controller/commands']
    bad_nan = rm.joint_state(2_500_000, NAMES, q_d, qd_d, np.zeros(6))
    bad_nan.position[0] = np.nan
    ctrl.receive('/joint_states', bad_nan)
    ctrl.receive('/joint_states', rm.joint_state(1_000_000, NAMES, q_d + 1, qd_d, np.zeros(6)))
    short = rm.joint_state(2_600_000, NAMES, q_d, qd_d, np.zeros(6))
    short.velocity = short.velocity[:5]
    ctrl.receive('/joint_states', short)
    ctrl.receive('/feedforward', rm.joint_trajectory(0, NAMES, [2_000_000], [q_d]))  # no effort
    assert sum(ctrl.rejected.values()) == 4
    again = _controller(short_trajectory)
    again.receive('/joint_states', rm.joint_state(2_000_000, NAMES, q_d, qd_d, np.zeros(6)))
    assert rm.serialize(good) == rm.serialize(dict(again.update(2_000_000))[
        '/effort_controller/commands'])


def test_plant_rejects_bad_commands_and_times_out_to_zero_torque():
    model = build_model(default_puma560())
    sim = PumaSimulator(model, None)
    sim.reset(np.zeros(6))
    plant = PlantComponent(sim, NAMES, command_timeout=0.005)
    plant.update(0)
    plant.receive('/effort_controller/commands', rm.float64_multiarray(np.ones(5)))
    nan_cmd = rm.float64_multiarray(np.ones(6))
    nan_cmd.data[2] = np.nan
    plant.receive('/effort_controller/commands', nan_cmd)
    assert sum(plant.rejected.values()) == 2
    plant.receive('/effort_controller/commands', rm.float64_multiarray(np.full(6, 2.0)))
    for k in range(1, 10):
        js = dict(plant.update(k * 1_000_000))['/joint_states']
        effort = rm.parse_joint_state(js, NAMES).effort
        if k <= 5:
            np.testing.assert_array_equal(effort, np.full(6, 2.0))
        else:  # older than the 5 ms timeout: zero torque
            np.testing.assert_array_equal(effort, np.zeros(6))
    assert plant.timeouts == 4


def test_reference_windows_are_the_trajectory_samples_at_their_times():
    # /reference from the window slices (and the gather where a window wraps around the
    # cycle, N = 37 samples is no multiple of the 10-step window), through a scheduled
    # trajectory switch, against the samples at each point's absolute time
    rng = np.random.default_rng(3)
    trajs = [JointTrajectory(*(rng.normal(size=(37, 6)) for _ in range(3)), dt=1e-3),
             JointTrajectory(*(rng.normal(size=(23, 6)) for _ in range(3)), dt=1e-3)]
    ctrl = ControllerComponent(trajs[0], NAMES, 'pd', PD_KP, PD_KD, PUMA_EFFORT_LIMITS)
    switch_ns = 150_000_000
    ctrl.switch_trajectory(trajs[1], switch_ns)
    ctrl.receive('/joint_states', rm.joint_state(0, NAMES, np.zeros(6), np.zeros(6)))
    wrapped = 0
    for k in range(300):
        now = k * 1_000_000
        out = dict(ctrl.update(now))
        if now % 10_000_000:
            assert '/reference' not in out
            continue
        ref = rm.parse_joint_trajectory(out['/reference'], NAMES,
                                        require=('positions', 'velocities', 'accelerations'))
        assert ref.stamp_ns == now
        first = 0 if now == 0 else 10_000_000
        np.testing.assert_array_equal(ref.times_from_start_ns,
                                      np.arange(first, 20_000_000, 1_000_000))
        for t_rel, q, qd, qdd in zip(ref.times_from_start_ns, ref.positions, ref.velocities,
                                     ref.accelerations, strict=True):
            t = now + int(t_rel)
            traj, origin = (trajs[1], switch_ns) if t >= switch_ns else (trajs[0], 0)
            i = ((t - origin) // 1_000_000) % traj.n_samples
            assert q.tobytes() == traj.q[i].tobytes() and qd.tobytes() == traj.qd[i].tobytes()
            assert qdd.tobytes() == traj.qdd[i].tobytes()
        i0 = ((now + first - (switch_ns if now + first >= switch_ns else 0)) // 1_000_000) \
            % (23 if now + first >= switch_ns else 37)
        wrapped += i0 + len(ref.positions) > (23 if now + first >= switch_ns else 37)
    assert wrapped >= 5  # the gather path ran too


def test_feedforward_store_keeps_exactly_the_future_points(short_trajectory):
    # windows at irregular times (some late, some missing, some points off the 1 ms grid):
    # after every step the store holds exactly the points later than now, its lower bound is
    # <= all of them, and the point of now was used when there was one
    ctrl = _controller(short_trajectory)
    ctrl.receive('/joint_states', rm.joint_state(0, NAMES, np.zeros(6), np.zeros(6)))
    rng = np.random.default_rng(6)
    want: dict[int, np.ndarray] = {}
    for k in range(600):
        now = k * 1_000_000
        if k % 10 == 0 and rng.random() < 0.8:
            offs = np.arange(10, dtype=np.int64) * 1_000_000 + (
                500_000 if rng.random() < 0.2 else 0)
            stamp = now + int(rng.integers(-3, 8)) * 1_000_000 if k else 0
            eff = rng.normal(size=(10, 6))
            ctrl.receive('/feedforward', rm.joint_trajectory(
                stamp, NAMES, offs, np.zeros((10, 6)), efforts=eff))
            for t, e in zip((stamp + offs).tolist(), eff, strict=True):
                want[t] = e
        want = step_feedforward_model(ctrl, want, now, k)
