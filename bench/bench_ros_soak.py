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
Soak the launch graph on real ROS 2 Jazzy: memory, basis size and rejected messages over time.

Builds the package with colcon (the colcon beside this Python), runs
``ros2 launch inverse_dynamics_learner asterisk.launch.py`` on loopback for ``--minutes``
(default 10) and every ``--interval`` seconds logs the resident memory (RSS, MB) of each process
of the launch, the learner's basis size per joint and ``rejected_total`` from
``/learner/diagnostics``, and the ``/joint_states`` and ``/feedforward`` rates seen by a
subscriber over one second. At the end (Ctrl-C of the launch) it prints whether memory is
flat: per process, the mean RSS of the last third of the samples within ``--tolerance`` MB of
the first third's (the first sample, taken while the model is still growing, is left out).

Run (ROS 2 Jazzy installed, colcon in this Python)::

    python bench/bench_ros_soak.py [--minutes 10] [--interval 30] [--three-processes] [--record]
"""

from __future__ import annotations

import argparse
from pathlib import Path
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))

import ros_graph  # noqa: E402

NAMES = ('graph', 'puma_sim', 'learner', 'controller', 'record', 'launch')


def _process_name(args: str) -> str | None:
    """Return which launch process a command line belongs to (None: not one of ours)."""
    if 'ros2 bag record' in args or 'bag record' in args:
        return 'record'
    if 'ros2 launch' in args:
        return 'launch'
    for name in ('graph', 'puma_sim', 'learner', 'controller'):
        if f'inverse_dynamics_learner/{name}' in args:
            return name
    return None


def rss_by_process(pgid: int) -> dict[str, float]:
    """Return {process name: RSS MB} of the launch's process group (children included)."""
    out = subprocess.run(['ps', '-o', 'rss=,args=', '-g', str(pgid)], capture_output=True,
                         text=True).stdout
    rss: dict[str, float] = {}
    for line in out.splitlines():
        kb, _, args = line.strip().partition(' ')
        name = _process_name(args)
        if name is not None and kb.isdigit():
            rss[name] = rss.get(name, 0.0) + int(kb) / 1024.0
    return rss


def flat(series: list[float], tolerance_mb: float) -> tuple[bool, float]:
    """Return (flat?, growth MB): last third's mean minus first third's (first sample left out)."""
    values = series[1:] if len(series) > 3 else series
    third = max(1, len(values) // 3)
    growth = sum(values[-third:]) / third - sum(values[:third]) / third
    return growth <= tolerance_mb, growth


def main(argv: list[str] | None = None) -> int:
    """Run the soak and print the log and the verdict; return 0 (1 if ROS is missing)."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--minutes', type=float, default=10.0, help='soak length (min)')
    parser.add_argument('--interval', type=float, default=30.0, help='sampling period (s)')
    parser.add_argument('--three-processes', action='store_true',
                        help='launch with single_process:=false')
    parser.add_argument('--record', action='store_true',
                        help='record the bag too (about 1 MB/s of disk)')
    parser.add_argument('--tolerance', type=float, default=10.0,
                        help='memory growth (MB) still counted as flat')
    args = parser.parse_args(argv)
    why = ros_graph.missing()
    if why:
        print(f'bench_ros_soak: {why}', file=sys.stderr)
        return 1
    rows = []
    with tempfile.TemporaryDirectory(prefix='bench_ros_soak_') as tmp:
        graph = ros_graph.Graph(Path(tmp))
        try:
            proc = graph.start(['ros2', 'launch', ros_graph.PACKAGE, 'asterisk.launch.py',
                                f'record:={"true" if args.record else "false"}',
                                'single_process:=' + ('false' if args.three_processes
                                                      else 'true'),
                                f'bag_dir:={Path(tmp) / "bag"}'], 'launch')
            graph.probe(1.0)  # until /feedforward flows
            start = time.monotonic()
            print(f'{"t min":>6s} ' + ' '.join(f'{n + " MB":>12s}' for n in NAMES)
                  + f' {"basis":>20s} {"rejected":>8s} {"js Hz":>7s} {"ff Hz":>6s}', flush=True)
            while True:
                t_min = (time.monotonic() - start) / 60.0
                rss = rss_by_process(proc.pid)
                seen = graph.probe(1.0, wait=5.0)
                diag = seen['diagnostics']
                basis = [int(diag.get(f'joint{j}_basis_size', -1)) for j in range(1, 7)]
                rates = {t: s['rate_hz'] for t, s in seen['stats'].items()}
                rows.append((t_min, rss, basis, int(diag.get('rejected_total', -1))))
                columns = ' '.join(f'{rss.get(n, float("nan")):12.1f}' for n in NAMES)
                print(f'{t_min:6.1f} {columns}'
                      + f' {",".join(map(str, basis)):>20s} {rows[-1][3]:8d} '
                      f'{rates.get("/joint_states", 0.0):7.0f} '
                      f'{rates.get("/feedforward", 0.0):6.1f}', flush=True)
                if t_min >= args.minutes:
                    break
                time.sleep(max(0.0, args.interval - 2.5))
            code, output = graph.interrupt(proc)
        finally:
            graph.close()
    traceback = 'a traceback' if 'Traceback' in output else 'no traceback'
    print(f'Ctrl-C: exit code {code}, {traceback}')
    verdicts = []
    for name in NAMES:
        series = [r[1][name] for r in rows if name in r[1]]
        if len(series) >= 2:
            ok, growth = flat(series, args.tolerance)
            verdicts.append(ok)
            print(f'{name:12s} RSS {series[0]:7.1f} -> {series[-1]:7.1f} MB, growth (last third '
                  f'- first third) {growth:+.1f} MB: {"flat" if ok else "GROWING"}')
    print('memory is flat' if verdicts and all(verdicts) else 'memory is NOT flat')
    return 0


if __name__ == '__main__':
    sys.exit(main())
