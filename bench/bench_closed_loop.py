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
Benchmark the whole ROS-free closed loop (``invdyn run``): simulated s per wall s.

For each learner (``none``, ``sogp``) and recording on/off, runs ``run_closed_loop`` with the
default configuration (plots and progress off) for ``--duration`` simulated seconds, and prints
the real-time factor and the runner's per-component split in µs per 1 ms step (plant,
controller, learner: ``update`` plus ``receive`` incl. message parsing; recording:
serialisation + MCAP writing; rest: main loop, tracking log, message delivery).  ``x wall``
is simulated s per wall s, ``x cpu`` per CPU s of the loop's thread (the figure to trust when
other processes share the cores).  The issue's target is >= 10x real time on one core with
``sogp`` and recording on.

Run on one core: ``taskset -c 0 python bench/bench_closed_loop.py [--duration 6.4]``.
"""

from __future__ import annotations

import argparse
import io
import os
from pathlib import Path
import sys
import tempfile

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from inverse_dynamics_learner.params import load_config  # noqa: E402
from sim_node.cli import load_run_config  # noqa: E402
from sim_node.run_job import run_closed_loop  # noqa: E402
from sim_node.scenario import SCHEMAS  # noqa: E402

COMPONENTS = ('PlantComponent', 'ControllerComponent', 'LearnerComponent')


def run_once(learner: str, record: bool, duration: float) -> dict[str, float]:
    """One run; returns the real-time factor and µs per step of each part."""
    extra = []
    if learner == 'sogp-numpy':  # the SOGP on its numpy reference path
        learner, extra = 'sogp', ['learner.sogp.compiled=false']
    config = load_run_config(None, extra + [
        f'learner.learner={learner}', f"invdyn.record={'true' if record else 'false'}",
        'invdyn.plots=false', 'invdyn.progress=false', f'invdyn.duration={duration}',
    ])
    with tempfile.TemporaryDirectory() as tmp:
        report = run_closed_loop(config, tmp, stream=io.StringIO())
    steps = report['simulated_seconds'] * 1e3
    by = report['seconds_by_component']
    row = {'x_real_time': report['real_time_factor'],
           'x_cpu': report['real_time_factor_cpu']}
    accounted = 0.0
    for name in COMPONENTS:
        row[name] = 1e6 * by.get(name, 0.0) / steps
        accounted += by.get(name, 0.0)
    row['recording'] = 1e6 * report['seconds_recording'] / steps
    accounted += report['seconds_recording']
    row['rest'] = 1e6 * (report['wall_seconds'] - accounted) / steps
    row['total'] = 1e6 * report['wall_seconds'] / steps
    return row


def main() -> None:
    """Print the table (best of ``--repeat`` runs per configuration, by CPU real-time factor)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--duration', type=float, default=6.4, help='simulated s per run')
    ap.add_argument('--repeat', type=int, default=2, help='runs per configuration (best kept)')
    ap.add_argument('--learners', default='none,sogp',
                    help='comma-separated learners; sogp-numpy = sogp on the numpy path')
    ap.add_argument('--record', choices=('both', 'on', 'off'), default='both')
    args = ap.parse_args()
    load_config(None, SCHEMAS)  # warm imports before timing
    head = (f"{'learner':8} {'record':6} {'x wall':>7} {'x cpu':>7} {'plant':>7} {'ctrl':>7} "
            f"{'learner':>8} {'record':>7} {'rest':>6} {'total':>7}   (µs per 1 ms step)")
    print(f'closed loop, {args.duration} simulated s per run, best of {args.repeat}')
    print(head)
    print('-' * len(head))
    best: dict[tuple[str, bool], dict[str, float]] = {}
    for learner in args.learners.split(','):
        for record in {'both': (False, True), 'on': (True,), 'off': (False,)}[args.record]:
            rows = [run_once(learner, record, args.duration) for _ in range(args.repeat)]
            r = max(rows, key=lambda x: x['x_cpu'])
            best[learner, record] = r
            print(f"{learner:8} {'on' if record else 'off':6} {r['x_real_time']:6.2f}x "
                  f"{r['x_cpu']:6.2f}x "
                  f"{r['PlantComponent']:7.1f} {r['ControllerComponent']:7.1f} "
                  f"{r['LearnerComponent']:8.1f} {r['recording']:7.1f} {r['rest']:6.1f} "
                  f"{r['total']:7.1f}", flush=True)
    for record in (True, False):
        if ('sogp', record) in best and ('none', record) in best:
            a, b = best['sogp', record]['x_cpu'], best['none', record]['x_cpu']
            print(f"recording {'on' if record else 'off'}: invdyn run default (sogp) "
                  f'{a:.2f}x real time in CPU time, --learner none {b:.2f}x (same run; '
                  f'target >= 10x)')
    print(f'load average: {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs')


if __name__ == '__main__':
    main()
