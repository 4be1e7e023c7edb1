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
The main job: one closed-loop learning run, recorded to MCAP, with a report and plots.

``run_closed_loop`` is what ``invdyn run`` calls.  It builds the components from the config,
steps them for the configured duration, records every topic to ``run.mcap``, and writes
``report.json`` (every figure, the config used, versions) and PNG plots to the output folder.
SIGINT (Ctrl-C) stops the run between two steps: the MCAP is finished and a partial report is
written (``"interrupted": true``).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
import platform
import signal
import sys
import time
from typing import Any, TextIO

from inverse_dynamics_learner.params import Config, dump_config
from inverse_dynamics_learner.recording import CONVENTION_TOPICS, McapRecorder
import numpy as np
from sim_node.json_files import json_default, write_json
from sim_node.metrics import rms_per_cycle, TrackingLog
from sim_node.scenario import build_closed_loop, ClosedLoop
from sim_node.worlds import world_name


def _dist_version(name: str) -> str:
    """Return an installed distribution's version (some packages have no __version__)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(name)
    except PackageNotFoundError:
        return 'unknown'


def _versions() -> dict[str, str]:
    from inverse_dynamics_learner import __version__
    import pinocchio
    import scipy

    return {
        'inverse_dynamics_learner': __version__,
        'python': platform.python_version(),
        'numpy': np.__version__,
        'scipy': scipy.__version__,
        'pinocchio': pinocchio.__version__,
        'mcap': _dist_version('mcap'),
        'rosbags': _dist_version('rosbags'),
        'platform': platform.platform(),
    }


class _Progress:
    """A one-line progress bar with the live tracking error, on a terminal stream."""

    def __init__(self, total_s: float, stream: TextIO, enabled: bool) -> None:
        self.total_s = total_s
        self.stream = stream
        self.enabled = enabled
        self.started = time.perf_counter()
        self._last_draw = 0.0

    def draw(self, sim_s: float, rms_deg: np.ndarray, final: bool = False) -> None:
        now = time.perf_counter()
        if not self.enabled or (not final and now - self._last_draw < 0.2):
            return
        self._last_draw = now
        frac = min(sim_s / self.total_s, 1.0)
        width = 30
        bar = '#' * int(frac * width) + '-' * (width - int(frac * width))
        wall = now - self.started
        speed = sim_s / wall if wall > 0 else 0.0
        err = ' '.join(f'{e:5.2f}' for e in rms_deg)
        self.stream.write(
            f'\r[{bar}] {sim_s:6.1f}/{self.total_s:.1f} s  {speed:5.1f}x real time  '
            f'RMS err (deg, last 1 s): {err}'
        )
        if final:
            self.stream.write('\n')
        self.stream.flush()


def _format_table(first: np.ndarray, last: np.ndarray, names: list[str],
                  first_label: str, last_label: str, world: str = '') -> str:
    title = f'RMS error (deg), {world}' if world else 'RMS tracking error (deg)'
    head = f'{title:<28}' + ''.join(f'{n:>9}' for n in names) + \
        f"{'avg':>9}"
    lines = [head, '-' * len(head)]
    for label, row in ((first_label, first), (last_label, last)):
        if row is None:
            continue
        lines.append(f'{label:<28}' + ''.join(f'{v:9.3f}' for v in row) +
                     f'{float(np.mean(row)):9.3f}')
    return '\n'.join(lines)


def _heldout_report(loop: ClosedLoop, data: dict[str, np.ndarray], start_ns: int | None,
                    duration: float, step_ns: int) -> dict[str, Any] | None:
    """RMS error (deg) per joint and mean over the held-out part of the log, or None."""
    if duration <= 0:
        return None
    out: dict[str, Any] = {'duration_s': duration, 'trajectory_seed': loop.heldout_seed,
                           'start_s': None if start_ns is None else start_ns * 1e-9,
                           'rms_error_deg': None, 'rms_error_deg_mean': None,
                           'seconds_played': 0.0}
    if start_ns is None:
        return out
    rows = data['time'] >= start_ns * 1e-9 - 0.25 * step_ns * 1e-9
    if not rows.any():
        return out
    rms = np.degrees(np.sqrt(np.mean(data['error'][rows] ** 2, axis=0)))
    out.update(rms_error_deg=rms.tolist(), rms_error_deg_mean=float(rms.mean()),
               seconds_played=float(rows.sum() * step_ns * 1e-9))
    return out


def run_closed_loop(
    config: Config,
    out_dir: str | os.PathLike[str],
    stream: TextIO = sys.stderr,
    stop_after_steps: int | None = None,
) -> dict[str, Any]:
    """
    Run the closed loop described by ``config``; write outputs to ``out_dir``.

    Parameters
    ----------
    config
        Validated config with sections puma_sim, controller, learner, invdyn.
    out_dir
        Output folder (created): run.mcap, report.json, *.png.
    stream
        Where progress and the final table are printed.
    stop_after_steps
        Simulate an interruption after this many steps (tests).

    Returns
    -------
    dict
        The report (also written to ``report.json``).

    """
    # Build (and so validate) everything before any output exists: a bad parameter that only
    # the components can check (e.g. an unreachable initial position) leaves no files behind.
    loop = build_closed_loop(config)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    opts = config['invdyn']
    interrupted = {'flag': False}

    def _on_sigint(signum: int, frame: Any) -> None:
        interrupted['flag'] = True

    # The handler is in place before the log file exists, so Ctrl-C can never leave it
    # half-written: the loop stops between two steps and the recorder is closed below.
    previous = signal.signal(signal.SIGINT, _on_sigint)
    recorder = None
    try:
        if opts['record']:
            recorder = McapRecorder(out / 'run.mcap', CONVENTION_TOPICS,
                                    custom_data={'invdyn.config': dump_config(config)})
            loop.runner.recorder = recorder
        report = _drive(loop, config, out, stream, interrupted, stop_after_steps)
    finally:
        signal.signal(signal.SIGINT, previous)
        if recorder is not None:
            try:
                loop.runner.flush_recording()  # the runner hands messages over in batches
            finally:
                recorder.close()
    if recorder is not None:
        report['mcap'] = {'path': str(out / 'run.mcap'),
                          'bytes': (out / 'run.mcap').stat().st_size}
    report = json.loads(json.dumps(report, default=json_default))
    write_json(out / 'report.json', report)
    return report


def _drive(loop: ClosedLoop, config: Config, out: Path, stream: TextIO,
           interrupted: dict[str, bool], stop_after_steps: int | None) -> dict[str, Any]:
    opts = config['invdyn']
    runner, ctrl, lc = loop.runner, loop.controller, loop.learner
    plant_sim = loop.plant.simulator
    step_s = runner.step_ns * 1e-9
    n_train = int(round(opts['duration'] / step_s))
    n_steps = n_train
    heldout_s = opts['heldout_duration']
    heldout_start: int | None = None
    if heldout_s > 0:
        # the held-out motion starts at the first cycle boundary at or after the training end
        period_ns = int(round(loop.trajectory.period * 1e9))
        start_ns = -(-n_train * runner.step_ns // period_ns) * period_ns
        n_steps = start_ns // runner.step_ns + int(round(heldout_s / step_s))
    n = len(loop.joint_names)
    log = TrackingLog(n_steps, n)
    diag_times: list[float] = []
    diag_rows: list[dict[str, Any]] = []
    progress = _Progress(n_steps * step_s, stream, opts['progress'])
    window = max(1, int(round(1.0 / step_s)))
    started = time.perf_counter()
    cpu_started = time.thread_time()  # this thread's CPU time: robust under load
    steps_done = 0
    step, append_refs = runner.step, log.append_refs
    for k in range(n_steps):
        if interrupted['flag'] or (stop_after_steps is not None and k >= stop_after_steps):
            interrupted['flag'] = True
            break
        if k == n_train and heldout_s > 0:
            heldout_start = loop.begin_heldout(runner.now_ns, heldout_s, opts['heldout_seed'])
        t = runner.now_ns * 1e-9
        step()
        # the true tracking error (desired − true joint position), not the controller's view
        # through the sensors (the same numbers in the ideal world)
        desired, q = ctrl.last_desired, plant_sim.state.q
        if desired is not None and not q.flags.writeable:
            # by reference, the error taken in blocks: none of these arrays is ever written
            # again (a row of the trajectory's read-only tables, the simulator's read-only
            # per-step state, the controller's read-only per-step command and a row of its
            # read-only feedforward store; test_speed7_graph.py checks each producer)
            append_refs(t, desired, q, ctrl.last_tau, ctrl.last_tau_ff)
        else:  # (before the first command; the state after reset: writeable arrays)
            log.append(t, ctrl.last_error if desired is None else desired - q,
                       ctrl.last_tau, ctrl.last_tau_ff)
        steps_done += 1
        if (k + 1) % window == 0:
            diag_times.append(t)
            diag_rows.append(lc.diagnostics())
            err = log.error[max(0, log.size - window): log.size]
            progress.draw(t + step_s, np.degrees(np.sqrt(np.mean(err**2, axis=0))))
    wall = time.perf_counter() - started
    cpu = time.thread_time() - cpu_started
    sim_s = steps_done * step_s
    if log.size:
        err = log.error[max(0, log.size - window): log.size]
        progress.draw(sim_s, np.degrees(np.sqrt(np.mean(err**2, axis=0))), final=True)

    data = log.view()
    period = loop.trajectory.period
    n_cycle_rows = min(log.size, n_train)
    cycles = rms_per_cycle(data['time'][:n_cycle_rows], data['error'][:n_cycle_rows], period) \
        if n_cycle_rows else np.zeros((0, n))
    first = cycles[0] if len(cycles) else None
    last = cycles[-1] if len(cycles) else None
    world = world_name(config)
    report: dict[str, Any] = {
        'world': world,
        'interrupted': bool(interrupted['flag']),
        'simulated_seconds': sim_s,
        'wall_seconds': wall,
        'real_time_factor': sim_s / wall if wall > 0 else math.inf,
        'cpu_seconds': cpu,
        'real_time_factor_cpu': sim_s / cpu if cpu > 0 else math.inf,
        'trajectory_period_s': period,
        'joint_names': loop.joint_names,
        'rms_error_deg': {
            'first_cycle': first,
            'last_cycle': last,
            'per_cycle': cycles,
            'first_cycle_mean': None if first is None else float(np.mean(first)),
            'last_cycle_mean': None if last is None else float(np.mean(last)),
        },
        'heldout': _heldout_report(loop, data, heldout_start, heldout_s, runner.step_ns),
        'feedforward_missing_steps': ctrl.feedforward_missing,
        'learner_diagnostics': lc.diagnostics(),
        'message_counts': dict(runner.message_counts),
        'seconds_by_component': dict(runner.seconds_by_component),
        'seconds_recording': runner.seconds_recording,
        'config': {section: dict(values) for section, values in config.items()},
        'versions': _versions(),
    }
    if first is not None:
        table = _format_table(first, last, loop.joint_names, 'first cycle',
                              f'last cycle (#{len(cycles)})', world=world)
        held = report['heldout']
        if held is not None and held['rms_error_deg'] is not None:
            row = np.array(held['rms_error_deg'])
            table += '\n' + f"{'held-out, learning off':<28}" + \
                ''.join(f'{v:9.3f}' for v in row) + f'{float(np.mean(row)):9.3f}'
        stream.write(table + '\n')
        report['table'] = table
    else:
        stream.write('run shorter than one trajectory cycle: no per-cycle table\n')
    if interrupted['flag']:
        stream.write(f'interrupted after {sim_s:.3f} s: partial report written\n')
    if config['invdyn']['plots'] and log.size > 1:
        from sim_node.plots import write_plots

        report['plots'] = write_plots(out, data, loop.joint_names, diag_times, diag_rows)
    return report
