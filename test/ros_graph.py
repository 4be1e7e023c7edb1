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
Build this package with colcon and run its nodes as processes on a real ROS 2 Jazzy.

Shared by the real-ROS tier (test/test_ros_graph.py) and bench/bench_ros_graph.py.
:func:`ros_environment` finds Jazzy (the sourced environment, else ``/opt/ros/jazzy``);
:class:`Graph` builds the package into a directory with the colcon beside ``sys.executable``
and starts processes (each in its own process group, output to ``<base>/<name>.log``) on
loopback with a ``ROS_DOMAIN_ID`` of its own.
"""

import json
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys

REPO = Path(__file__).resolve().parents[1]
PROBE = REPO / 'test' / 'ros_probe.py'
SETUP = Path('/opt/ros/jazzy/setup.bash')
PACKAGE = 'inverse_dynamics_learner'
NODES = ('puma_sim', 'learner', 'controller')
NAMES = [f'joint_{i + 1}' for i in range(6)]


def _sourced(script: Path, env: dict[str, str]) -> dict[str, str] | None:
    """Return the environment after ``source script`` in bash, or None if that fails."""
    result = subprocess.run(['bash', '-c', f'source "{script}" > /dev/null && env -0'],
                            env=env, capture_output=True, timeout=120)
    if result.returncode != 0:
        return None
    pairs = (item.split('=', 1) for item in result.stdout.decode().split('\0') if '=' in item)
    return dict(pairs)


def _ros_environment() -> dict[str, str] | None:
    """Return a ROS 2 Jazzy environment (the current one if sourced), or None."""
    env = dict(os.environ)
    if env.get('ROS_DISTRO') == 'jazzy' and shutil.which('ros2', path=env.get('PATH')):
        return env
    if SETUP.is_file():
        sourced = _sourced(SETUP, env)
        if sourced and sourced.get('ROS_DISTRO') == 'jazzy':
            return sourced
    return None


ROS_ENV = _ros_environment()
COLCON = Path(sys.executable).parent / 'colcon'


def has_package(env: dict[str, str], package: str) -> bool:
    """Return whether ``package`` is installed in the ament prefixes of ``env``."""
    prefixes = env.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
    return any((Path(p) / 'share' / package / 'package.xml').is_file() for p in prefixes if p)


def missing() -> str | None:
    """Return why the real graph cannot run here (one line), or None when it can."""
    if ROS_ENV is None:
        return 'no ROS 2 Jazzy here (nothing sourced, no /opt/ros/jazzy)'
    if not COLCON.is_file():
        return (f'ROS 2 Jazzy found, but no colcon beside {sys.executable} '
                '(pip install colcon-common-extensions; .ci/run does)')
    return None


def _graph_env(install: Path) -> dict[str, str]:
    env = _sourced(install / 'setup.bash', ROS_ENV)
    assert env is not None, f'cannot source {install / "setup.bash"}'
    env.update({
        # INVDYN_ROS_DOMAIN_ID pins the domain (e.g. several checkouts on one machine)
        'ROS_DOMAIN_ID': os.environ.get('INVDYN_ROS_DOMAIN_ID') or str(100 + os.getpid() % 100),
        'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
        'RMW_IMPLEMENTATION': env.get('RMW_IMPLEMENTATION', 'rmw_cyclonedds_cpp'),
        'OPENBLAS_NUM_THREADS': '1', 'OMP_NUM_THREADS': '1', 'MKL_NUM_THREADS': '1',
        'PYTHONUNBUFFERED': '1', 'RCUTILS_COLORIZED_OUTPUT': '0',
    })
    env.pop('ROS_LOCALHOST_ONLY', None)
    return env


class Graph:
    """The built package, its environment and the processes started in it."""

    def __init__(self, base: Path) -> None:
        """Build the package with colcon under ``base`` (AssertionError if that fails)."""
        self.base = base
        (base / 'colcon_home').mkdir()
        env = dict(ROS_ENV, COLCON_HOME=str(base / 'colcon_home'))
        result = subprocess.run(
            [str(COLCON), '--log-base', str(base / 'log'), 'build', '--merge-install',
             '--base-paths', str(REPO), '--build-base', str(base / 'build'),
             '--install-base', str(base / 'install'), '--event-handlers', 'console_direct+'],
            cwd=base, env=env, capture_output=True, text=True, timeout=300)
        output = result.stdout + result.stderr
        assert result.returncode == 0, 'colcon build failed:\n' + output[-4000:]
        self.install = base / 'install'
        self.env = _graph_env(self.install)
        self.config = self.install / 'share' / PACKAGE / 'config' / 'asterisk.yaml'
        self.procs: list[tuple[subprocess.Popen, Path]] = []

    def start(self, cmd: list[str], name: str) -> subprocess.Popen:
        """Start ``cmd`` in its own process group, output to ``<base>/<name>.log``."""
        log = self.base / f'{name}.log'
        proc = subprocess.Popen(cmd, cwd=self.base, env=self.env, stdout=log.open('w'),
                                stderr=subprocess.STDOUT, start_new_session=True)
        self.procs.append((proc, log))
        return proc

    def interrupt(self, proc: subprocess.Popen, timeout: float = 60.0) -> tuple[int, str]:
        """Ctrl-C: SIGINT to the process group; return (exit code, its output)."""
        os.killpg(proc.pid, signal.SIGINT)
        try:
            code = proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            code = proc.wait()
        log = next(log for p, log in self.procs if p is proc)
        return code, log.read_text(errors='replace')

    def cli(self, *args: str, timeout: float = 90.0) -> str:
        """Run ``ros2 <args>`` and return its output (stdout + stderr)."""
        result = subprocess.run(['ros2', *args], cwd=self.base, env=self.env,
                                capture_output=True, text=True, timeout=timeout)
        return result.stdout + result.stderr

    def probe(self, seconds: float = 5.0, rogue: bool = False, kill: int = 0,
              kill_at: float = 1.0, wait: float = 120.0) -> dict:
        """
        Run the probe subscriber for ``seconds`` and return what it saw.

        It first waits up to ``wait`` s for a ``/feedforward``; ``kill``: SIGKILL that process
        group ``kill_at`` s into the window.
        """
        cmd = [sys.executable, str(PROBE), '--seconds', str(seconds), '--wait', str(wait)]
        if kill:
            cmd += ['--kill', str(kill), '--kill-at', str(kill_at)]
        result = subprocess.run(cmd + (['--rogue'] if rogue else []), cwd=self.base,
                                env=self.env, capture_output=True, text=True, timeout=240)
        assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-4000:]
        return json.loads(result.stdout.strip().splitlines()[-1])

    def close(self) -> None:
        """Kill whatever still runs, and the ros2 daemon of this domain."""
        for proc, _log in self.procs:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        subprocess.run(['ros2', 'daemon', 'stop'], env=self.env, capture_output=True,
                       timeout=60)
