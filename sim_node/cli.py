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


"""``invdyn``: the ROS-free command line (``run``, ``replay``, ``reproduce``, ``config``)."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import os
import sys

# Small matrices everywhere: BLAS threads only add overhead and contention. Set before numpy is
# imported (the package modules are imported lazily below, after this).
for _var in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ.setdefault(_var, '1')

RUN_EXAMPLES = """\
examples:
  invdyn run                                   # defaults: SOGP, full prior, PD+feedforward, 64 s
  invdyn run --learner none                    # the rigid-body-model baseline
  invdyn run --world ideal                     # the exact, paper-like world
  invdyn run --prior gravity --duration 150
  invdyn run --control computed_torque --set learner.sogp.max_basis=50
  invdyn run --config config/asterisk.yaml --out runs/exp1
"""


def _add_run(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        'run', help='closed-loop learning run (the main job), recorded to MCAP',
        description='Simulate the Puma 560 tracking the asterisk at 1 kHz while the learner '
                    'learns its inverse dynamics at 100 Hz; record all topics to run.mcap and '
                    'write report.json and PNG plots to --out.',
        epilog=RUN_EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--config', help='ROS 2 params YAML; a bare name such as ideal.yaml that is '
                   'not a file here is looked up among the shipped configs (default: built-in '
                   'defaults, the same '
                   'as config/asterisk.yaml)')
    p.add_argument('--duration', type=float, help='simulated seconds (invdyn.duration, '
                   'default 64 = 10 asterisk cycles)')
    p.add_argument('--learner', choices=('sogp', 'lwpr', 'spgp', 'none', 'rls'),
                   help='learner.learner (default sogp; none = rigid-body model only; rls = '
                   'that model identified online, no GP)')
    p.add_argument('--prior', choices=('full', 'gravity', 'none'),
                   help='learner.prior (default full: the perturbed rigid-body model)')
    p.add_argument('--control', choices=('pd_feedforward', 'computed_torque', 'pd'),
                   help='controller.control (default pd_feedforward)')
    p.add_argument('--seed', type=int, help='seed of the a-priori model error and sensor '
                   'noise (sets learner/controller model_seed and puma_sim.seed)')
    p.add_argument('--world', choices=('realistic', 'ideal'), default='realistic',
                   help='simulated world (default realistic: encoders, drive velocity, '
                   'latency, torque noise, stick-slip friction, full model error; ideal: the '
                   'exact, paper-like world). Applied on top of --config; --set wins')
    p.add_argument('--out', default='runs/latest', help='output folder (default runs/latest)')
    p.add_argument('--set', action='append', default=[], metavar='NODE.KEY=VALUE',
                   help='override a parameter, e.g. --set learner.update_rate_hz=50 '
                   '(repeatable; see "invdyn config --describe")')
    p.add_argument('--quiet', action='store_true', help='no progress bar')


def _add_config(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser('config', help='print the default configuration or describe parameters',
                       description='Print the effective configuration as ROS 2 params YAML, '
                                   'or a table of every parameter with unit and description.')
    p.add_argument('--config', help='params YAML to load (default: built-in defaults)')
    p.add_argument('--set', action='append', default=[], metavar='NODE.KEY=VALUE')
    p.add_argument('--describe', action='store_true', help='describe every parameter')


def load_run_config(path: str | None, overrides: Sequence[str]) -> object:
    """Load (or default) and validate the scenario config, then apply overrides."""
    from inverse_dynamics_learner.params import apply_overrides, load_config
    from inverse_dynamics_learner.resources import resolve_user_path
    from sim_node.scenario import SCHEMAS

    config = load_config(None if path is None else resolve_user_path(path), SCHEMAS)
    if overrides:
        config = apply_overrides(config, list(overrides))
    return config


def world_override_strings(world: str) -> list[str]:
    """Return the ``--set`` strings of world ``world`` (see sim_node.worlds)."""
    from sim_node.worlds import override_strings

    return override_strings(world)


def _run(args: argparse.Namespace) -> int:
    overrides = world_override_strings(args.world) + list(args.set)
    if args.duration is not None:
        overrides.append(f'invdyn.duration={args.duration!r}')
    if args.learner:
        overrides.append(f'learner.learner={args.learner}')
    if args.prior:
        overrides.append(f'learner.prior={args.prior}')
    if args.control:
        overrides.append(f'controller.control={args.control}')
    if args.seed is not None:
        overrides += [f'learner.model_seed={args.seed}', f'controller.model_seed={args.seed}',
                      f'puma_sim.seed={args.seed}']
    if args.quiet:
        overrides.append('invdyn.progress=false')
    config = load_run_config(args.config, overrides)
    from sim_node.run_job import run_closed_loop

    report = run_closed_loop(config, args.out, stream=sys.stderr)
    print(f'outputs in {args.out}: report.json' +
          (', run.mcap' if config['invdyn']['record'] else '') +
          ''.join(f', {p}' for p in report.get('plots', [])))
    return 130 if report['interrupted'] else 0


def _config(args: argparse.Namespace) -> int:
    from inverse_dynamics_learner.params import describe, dump_config
    from sim_node.scenario import SCHEMAS

    if args.describe:
        print(describe(SCHEMAS))
        return 0
    print(dump_config(load_run_config(args.config, args.set)), end='')
    return 0


def build_parser() -> argparse.ArgumentParser:
    """Build the ``invdyn`` argument parser with all subcommands."""
    parser = argparse.ArgumentParser(
        prog='invdyn',
        description='Online inverse-dynamics learning with sparse online GPs, without ROS.')
    sub = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')
    _add_run(sub)
    _add_config(sub)
    try:
        from sim_node.replay_cli import add_replay

        add_replay(sub)
    except ImportError:
        pass
    try:
        from sim_node.reproduce import add_reproduce

        add_reproduce(sub)
    except ImportError:
        pass
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``invdyn``; returns the process exit code."""
    from inverse_dynamics_learner.params import ConfigError

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command == 'run':
            return _run(args)
        if args.command == 'config':
            return _config(args)
        return int(args.func(args))
    except BrokenPipeError:  # e.g. `invdyn config --describe | head`
        sys.stderr.close()
        return 0
    except ConfigError as err:
        print(f'invdyn: configuration error:\n{err}', file=sys.stderr)
        return 2
    except ValueError as err:  # a value the components reject (named in the message)
        print(f'invdyn: error: {err}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
