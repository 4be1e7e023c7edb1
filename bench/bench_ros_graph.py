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
Benchmark the launch graph on real ROS 2 Jazzy: topic rates, gaps, plant deadline misses.

Builds the package with colcon (the colcon beside this Python), runs
``ros2 launch inverse_dynamics_learner asterisk.launch.py`` (recording on unless
``--no-record``) on loopback, lets it warm up, then a subscriber process counts
``/joint_states``, ``/effort_controller/commands``, ``/feedforward`` and ``/clock`` for
``--seconds``: rate (Hz, nominal 1000/1000/100/1000) and inter-arrival gaps (p50, p99, max;
the command period jitter). After Ctrl-C it reads ``puma_sim``'s summary line (steps, deadline
overruns, max lateness, skipped steps) and the learner's mean update time from its
diagnostics. Prints one table and, with ``--json``, the raw numbers.

Run (ROS 2 Jazzy installed, colcon in this Python)::

    python bench/bench_ros_graph.py [--seconds 10] [--warmup 10] [--no-record] [--sim-time]
        [--three-processes] [--json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import re
import sys
import tempfile
import time

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))

import ros_graph  # noqa: E402

NOMINAL_HZ = {'/joint_states': 1000.0, '/effort_controller/commands': 1000.0,
              '/feedforward': 100.0, '/clock': 1000.0}
SUMMARY = re.compile(r'stopped after (\d+) steps, (\d+) overruns \(max ([\d.]+) ms late\), '
                     r'(\d+) skipped(?:, (\d+) later than one period; step work mean '
                     r'([\d.]+) ms)?')
COMMAND_PERIOD = re.compile(r'command period over (\d+) samples: p50 ([\d.]+) ms, '
                            r'p99 ([\d.]+) ms, max ([\d.]+) ms')
LATENCY = re.compile(r'feedforward latency \(reference to feedforward, wall\) over (\d+) '
                     r'samples: p50 ([\d.]+) ms, p99 ([\d.]+) ms, max ([\d.]+) ms')
FALLBACK = re.compile(r'feedforward fallback: (\d+) of (\d+) control steps')


def run(seconds: float, warmup: float, record: bool, sim_time: bool = False,
        single_process: bool = True) -> dict:
    """Run the launch graph once; return the probe's numbers and the plant's summary."""
    with tempfile.TemporaryDirectory(prefix='bench_ros_graph_') as tmp:
        graph = ros_graph.Graph(Path(tmp))
        try:
            proc = graph.start(['ros2', 'launch', ros_graph.PACKAGE, 'asterisk.launch.py',
                                f'record:={"true" if record else "false"}',
                                f'use_sim_time:={"true" if sim_time else "false"}',
                                f'single_process:={"true" if single_process else "false"}',
                                f'bag_dir:={Path(tmp) / "bag"}'], 'launch')
            graph.probe(1.0)  # until /feedforward flows
            time.sleep(warmup)
            seen = graph.probe(seconds)
            code, output = graph.interrupt(proc)
        finally:
            graph.close()
    match = SUMMARY.search(output)
    plant = dict(zip(('steps', 'overruns', 'max_late_ms', 'skipped', 'misses', 'work_ms'),
                     (int(match[1]), int(match[2]), float(match[3]), int(match[4]),
                      int(match[5] or -1), float(match[6] or 'nan')), strict=True)) \
        if match else None

    def stats(pattern: re.Pattern) -> dict | None:
        found = pattern.search(output)
        return dict(zip(('samples', 'p50_ms', 'p99_ms', 'max_ms'),
                        (int(found[1]), *map(float, found.groups()[1:])),
                        strict=True)) if found else None

    fallback = FALLBACK.search(output)
    diag = seen['diagnostics']
    return {'stats': seen['stats'], 'plant': plant, 'exit_code': code,
            'command_period': stats(COMMAND_PERIOD),
            'feedforward_latency': stats(LATENCY),
            'fallback_steps': [int(fallback[1]), int(fallback[2])] if fallback else None,
            'learner_tick_us': {k: float(diag[f'update_time_{k}_us'])
                                for k in ('p50', 'p99', 'max') if f'update_time_{k}_us' in diag},
            'traceback': 'Traceback' in output,
            'learner_mean_update_us': seen['diagnostics'].get('mean_update_time_us')}


def main(argv: list[str] | None = None) -> int:
    """Parse arguments, run the graph, print the table; return 0 (1 if ROS is missing)."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--seconds', type=float, default=10.0, help='measuring window (s)')
    parser.add_argument('--warmup', type=float, default=10.0, help='wait before (s)')
    parser.add_argument('--no-record', action='store_true', help='launch with record:=false')
    parser.add_argument('--sim-time', action='store_true',
                        help='launch with use_sim_time:=true (/clock subscriptions)')
    parser.add_argument('--three-processes', action='store_true',
                        help='launch with single_process:=false (puma_sim, learner, controller)')
    parser.add_argument('--json', action='store_true', help='also print the raw numbers')
    args = parser.parse_args(argv)
    why = ros_graph.missing()
    if why:
        print(f'bench_ros_graph: {why}', file=sys.stderr)
        return 1
    result = run(args.seconds, args.warmup, not args.no_record, args.sim_time,
                 not args.three_processes)
    print(f'launch graph, single_process={"false" if args.three_processes else "true"}, '
          f'record={"off" if args.no_record else "on"}, '
          f'use_sim_time={"true" if args.sim_time else "false"}, '
          f'{args.seconds:g} s window after {args.warmup:g} s warm-up')
    print(f'{"topic":30s} {"Hz":>8s} {"nominal":>8s} {"p50 ms":>7s} {"p99 ms":>7s} '
          f'{"max ms":>7s}')
    for topic, nominal in NOMINAL_HZ.items():
        s = result['stats'].get(topic)
        if s is None:
            print(f'{topic:30s} {"none":>8s} {nominal:8.0f}')
            continue
        print(f'{topic:30s} {s["rate_hz"]:8.1f} {nominal:8.0f} {s["p50_gap_ms"]:7.2f} '
              f'{s["p99_gap_ms"]:7.2f} {s["max_gap_ms"]:7.1f}')
    plant = result['plant']
    if plant:
        share = plant['overruns'] / max(plant['steps'], 1)
        print(f'puma_sim: {plant["steps"]} steps, {plant["overruns"]} deadline overruns '
              f'({100 * share:.1f} %), max {plant["max_late_ms"]:.2f} ms late, '
              f'{plant["skipped"]} steps skipped, {plant["misses"]} steps > 1 ms late, '
              f'step work mean {plant["work_ms"]:.3f} ms')
    else:
        print('puma_sim: no summary line in the launch output')
    for key, what in (('command_period', 'controller command period (wall)'),
                      ('feedforward_latency', 'feedforward latency, /reference (and the '
                       'joint state of that step) to its /feedforward (wall)')):
        cp = result[key]
        if cp:
            print(f'{what}, {cp["samples"]} samples: p50 {cp["p50_ms"]:.3f} ms, p99 '
                  f'{cp["p99_ms"]:.3f} ms, max {cp["max_ms"]:.1f} ms')
    if result['fallback_steps']:
        used, total = result['fallback_steps']
        print(f'control steps fed forward by the a-priori model (learner late or absent): '
              f'{used} of {total}')
    tick = result['learner_tick_us']
    if tick:
        print('learner tick (last 1000): ' + ', '.join(f'{k} {v:.0f} µs' for k, v in tick.items()))
    if result['learner_mean_update_us'] is not None:
        print(f'learner mean update: {float(result["learner_mean_update_us"]):.0f} µs')
    print(f'Ctrl-C: exit code {result["exit_code"]}, '
          f'{"a traceback" if result["traceback"] else "no traceback"}')
    if args.json:
        print(json.dumps(result, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
