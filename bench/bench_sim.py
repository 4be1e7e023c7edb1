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
Benchmark the simulated world: plant + controller at 1 kHz, cost split by component.

Prints
1. per-component cost (µs per call, best of 5): friction, ABA, RNEA, one plant step (1, 2, 4
   substeps), trajectory lookups, each controller;
2. the closed loop (trajectory lookup + controller + plant step) over one asterisk cycle per
   controller, as µs per step and simulated seconds per wall-clock second (target >= 20x);
3. the one-off cost of precomputing the asterisk by IK, and its peak joint speeds/accelerations.

Run on one core: ``taskset -c 0 python bench/bench_sim.py [--cycles 1]``.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
import sys
import time

from inverse_dynamics_learner import ros_messages as rm
import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sim_node.controllers import (  # noqa: E402
    ComputedTorqueController,
    PDController,
    PDFeedforwardController,
)
from sim_node.friction import FrictionModel  # noqa: E402
from sim_node.puma560 import (  # noqa: E402
    build_model,
    default_puma560,
    perturbed_parameters,
    RigidBodyDynamics,
)
from sim_node.simulator import PumaSimulator  # noqa: E402
from sim_node.trajectories import asterisk_joint_trajectory  # noqa: E402


def _best_us(fn: Callable[[], object], n: int, repeat: int = 5) -> float:
    """Best-of-``repeat`` mean wall time of ``fn`` in µs over ``n`` calls."""
    best = float('inf')
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best * 1e6


def main() -> None:
    """Run the benchmark and print the tables."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--cycles', type=int, default=1, help='asterisk cycles per closed-loop run')
    ap.add_argument('--calls', type=int, default=5000, help='calls per component timing')
    args = ap.parse_args()

    params = default_puma560()
    model = build_model(params)
    data = model.createData()
    friction = FrictionModel.from_parameters(params)
    exact = RigidBodyDynamics(model, friction)
    pp = perturbed_parameters(params, seed=0)
    pert = RigidBodyDynamics(build_model(pp), FrictionModel.from_parameters(pp))

    t0 = time.perf_counter()
    traj = asterisk_joint_trajectory(model)
    t_ik = time.perf_counter() - t0

    q, qd, qdd = traj.sample_index(1234)
    tau = exact(q, qd, qdd)
    out = np.empty(6)
    lim = params.effort_limits
    controllers = {
        'PD': PDController(effort_limits=lim),
        'PD+FF (tau_ff given)': PDFeedforwardController(effort_limits=lim),
        'PD+FF (RBD+friction ff)': PDFeedforwardController(effort_limits=lim, feedforward=pert),
        'CT (RBD+friction)': ComputedTorqueController(pert, effort_limits=lim),
    }
    n = args.calls
    rows = [
        ('friction.torque_into (n,)', _best_us(lambda: friction.torque_into(qd, out), n)),
        ('friction(qd) validated', _best_us(lambda: friction(qd), n)),
        ('pin.aba', _best_us(lambda: pin.aba(model, data, q, qd, tau), n)),
        ('pin.rnea', _best_us(lambda: pin.rnea(model, data, q, qd, qdd), n)),
        ('RigidBodyDynamics(q,qd,qdd)', _best_us(lambda: exact(q, qd, qdd), n)),
        ('traj.sample_index(k)', _best_us(lambda: traj.sample_index(1234), n)),
        ('traj.sample(t) off-grid', _best_us(lambda: traj.sample(1.2345), n)),
    ]
    for sub in (1, 2, 4):
        sim = PumaSimulator(model, friction, substeps=sub, effort_limits=lim,
                            check_stability=False)
        sim.reset(q, qd)
        rows.append((f'plant step, {sub} substep(s)', _best_us(lambda s=sim: s.step(tau), n)))
    # the two worlds' plants as the runner builds them (simulator + drive I/O), same command
    from sim_node.scenario import build_plant  # noqa: E402
    from sim_node.worlds import world_config  # noqa: E402

    world_us = {}
    for world in ('ideal', 'realistic'):
        cfg = world_config(world)
        sim_w = build_plant(cfg['puma_sim'], traj).simulator
        sim_w.reset(q, qd)
        world_us[world] = _best_us(lambda s=sim_w: s.step(tau), n)
        rows.append((f'plant step, {world} world', world_us[world]))
        if world == 'realistic':  # the stick-slip substeps' Python reference, same scenario
            sim_py = build_plant(cfg['puma_sim'], traj).simulator
            sim_py._compiled = False
            sim_py.reset(q, qd)
            rows.append(('plant step, realistic, Py substeps',
                         _best_us(lambda s=sim_py: s.step(tau), n)))
        plant_w = build_plant(cfg['puma_sim'], traj)
        msg = rm.float64_multiarray(tau)
        clock = {'t': 0}

        def _tick(p=plant_w, c=clock, m=msg) -> None:
            p.update(c['t'])
            p.receive('/effort_controller/commands', m)
            c['t'] += 1_000_000

        world_us[world + ' component'] = _best_us(_tick, n, repeat=1)
        rows.append((f'plant component, {world}', world_us[world + ' component']))
    rows.append(('ratio realistic/ideal plant step',
                 world_us['realistic'] / world_us['ideal']))
    rows.append(('ratio realistic/ideal component',
                 world_us['realistic component'] / world_us['ideal component']))
    ff = tau.copy()
    for name, c in controllers.items():
        tff = ff if 'given' in name else None
        rows.append((f'controller {name}',
                     _best_us(lambda c=c, t=tff: c.compute(q, qd, q, qd, qdd, tau_ff=t), n)))

    print('\nComponent cost (µs per call, best of 5)')
    print(f"{'component':34s} {'µs':>8s}")
    for name, us in rows:
        print(f'{name:34s} {us:8.2f}')

    print(f'\nClosed loop, {args.cycles} asterisk cycle(s) at 1 kHz, plant with 2 substeps')
    print(f"{'controller':26s} {'µs/step':>8s} {'x real time':>12s} {'RMS err avg (deg)':>18s}")
    steps = traj.n_samples * args.cycles
    for name, c in controllers.items():
        sim = PumaSimulator(model, friction, effort_limits=lim)
        st = sim.reset(*traj.sample_index(0)[:2])
        tff = None
        if 'given' in name:
            # feedforward precomputed once (as a learner's prediction would be delivered)
            ffs = pert(traj.q, traj.qd, traj.qdd)
        err2 = np.zeros(6)
        t0 = time.perf_counter()
        for k in range(steps):
            qdes, qddes, qdddes = traj.sample_index(k)
            if 'given' in name:
                tff = ffs[k % traj.n_samples]
            st = sim.step(c.compute(st.q_measured, st.qd_measured, qdes, qddes, qdddes, tff))
        wall = time.perf_counter() - t0
        # error pass (outside the timing)
        sim = PumaSimulator(model, friction, effort_limits=lim)
        st = sim.reset(*traj.sample_index(0)[:2])
        for k in range(traj.n_samples):
            qdes, qddes, qdddes = traj.sample_index(k)
            tff = ffs[k] if 'given' in name else None
            st = sim.step(c.compute(st.q, st.qd, qdes, qddes, qdddes, tff))
            err2 += (traj.q[(k + 1) % traj.n_samples] - st.q) ** 2
        rms = np.degrees(np.sqrt(err2 / traj.n_samples)).mean()
        us = wall / steps * 1e6
        print(f'{name:26s} {us:8.1f} {1e3 / us:12.1f} {rms:18.3f}')

    # Plant cost of the two worlds inside the closed loop (PD+FF, τ_ff given), plant time only,
    # runs interleaved and best of 5 so that the ratio is robust to the machine's load.
    print('\nPlant step inside the closed loop (PD+FF, 1 asterisk cycle), ideal vs realistic')
    c = controllers['PD+FF (tau_ff given)']
    ffs = pert(traj.q, traj.qd, traj.qdd)
    plants = {w: build_plant(world_config(w)['puma_sim'], traj).simulator
              for w in ('ideal', 'realistic')}
    best = dict.fromkeys(plants, float('inf'))
    for _ in range(5):
        for w, sim_w in plants.items():
            st = sim_w.reset(*traj.sample_index(0)[:2])
            spent = 0.0
            for k in range(traj.n_samples):
                qdes, qddes, qdddes = traj.sample_index(k)
                tau_k = c.compute(st.q_measured, st.qd_measured, qdes, qddes, qdddes, ffs[k])
                t0 = time.perf_counter()
                st = sim_w.step(tau_k)
                spent += time.perf_counter() - t0
            best[w] = min(best[w], spent / traj.n_samples)
    for w, sec in best.items():
        print(f'{w:10s} plant step {sec * 1e6:8.1f} µs  ratio to ideal {sec / best["ideal"]:5.2f}')

    _, vmax, amax = traj.peak_abs()
    tau_all = exact(traj.q, traj.qd, traj.qdd)
    print(f'\nAsterisk precompute by IK: {traj.n_samples} samples in {t_ik:.2f} s')
    print('peak |qd| rad/s   ', np.round(vmax, 2), ' limits', params.velocity_limits)
    print('peak |qdd| rad/s^2', np.round(amax, 1))
    print('peak |tau| N m    ', np.round(np.abs(tau_all).max(axis=0), 1), ' limits', lim)


if __name__ == '__main__':
    main()
