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

"""The ``invdyn replay`` subcommand: learn offline from a ROS 2 MCAP log (see ``replay.py``)."""

from __future__ import annotations

import argparse
import sys

REPLAY_EXAMPLES = """\
examples:
  invdyn replay runs/latest/run.mcap               # reproduce the run's learner offline
  invdyn replay robot_bag/ --topic /robot/left_arm/joint_states --prior none
      # any robot: learn from scratch on the log's own joint names
  invdyn replay robot_bag/ --topic /arm/joint_states --urdf arm.urdf --joints j1,j2,j3
      # the robot's URDF as prior (joints mapped by name; extra joints, e.g. a gripper, dropped)
  invdyn replay run.mcap --config config/asterisk.yaml --set learner.sogp.max_basis=50
  invdyn replay run.mcap --prior-from urdf --model-out model.npz
      # a model for the ROS learner node (same URDF prior): ros2 run ... -p model_path:=...
"""


def add_replay(sub: argparse._SubParsersAction) -> None:
    """Register ``replay`` on the ``invdyn`` subparsers (``func`` runs it)."""
    p = sub.add_parser(
        'replay', help='train the learner offline on a recorded MCAP log and report its error',
        description='Read a sensor_msgs/JointState topic (position, velocity, effort; and '
                    '/reference) from a ROS 2 MCAP file or rosbag2 directory (ours or from ros2 '
                    'bag record; joints mapped by name), train the learner in log order at '
                    'learner.update_rate_hz exactly as the runner does, and write replay.json '
                    '(prequential RMS and nMSE per joint and over time, held-out nMSE next to '
                    'the prior), replay.png and the model (.npz) for the learner node.',
        epilog=REPLAY_EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('log', metavar='LOG.mcap', help='MCAP file or rosbag2 directory')
    p.add_argument('--topic', default='/joint_states',
                   help='the JointState topic to learn from (default /joint_states)')
    p.add_argument('--joints', type=_names, metavar='A,B,C',
                   help='learn only these joints, in this order (names as in the log)')
    p.add_argument('--urdf', metavar='ROBOT.urdf',
                   help="the robot's URDF for the prior (its joints are found in the log by "
                   'name); a bare name such as puma560.urdf means the shipped file')
    p.add_argument('--prior', choices=('full', 'gravity', 'none'),
                   help='learner.prior: rigid-body model, gravity only, or none (learn from '
                   "scratch; the joints are the log's, or --joints)")
    p.add_argument('--holdout', type=float, default=0.2, metavar='FRACTION',
                   help='fraction of the last samples also predicted by the model frozen '
                   'before them, next to the prior alone (default 0.2; 0 = none)')
    p.add_argument('--config', help='params YAML (default: the config stored in the log by '
                   "'invdyn run', else the built-in defaults); asterisk.yaml = the shipped one")
    p.add_argument('--set', action='append', default=[], metavar='NODE.KEY=VALUE',
                   help='override a parameter, e.g. --set learner.update_rate_hz=50')
    p.add_argument('--prior-from', choices=('auto', 'simulation', 'urdf'), default='auto',
                   help="prior model: 'simulation' = the runner's a-priori Puma model, "
                   "'urdf' = learner.urdf_path (default: the package's Puma URDF); 'auto' "
                   '(default) = simulation for logs written by invdyn run, else urdf')
    p.add_argument('--out', default='runs/replay', help='output folder (default runs/replay)')
    p.add_argument('--model-out', help='where to save the model (default OUT/model.npz)')
    p.set_defaults(func=run_replay)


def _names(text: str) -> list[str]:
    names = [n.strip() for n in text.split(',')]
    if not all(names):
        raise argparse.ArgumentTypeError(f'expected comma-separated joint names, got {text!r}')
    return names


def shipped_or_given(path: str | None) -> str | None:
    """Return ``path``, or the shipped config file of that bare name when ``path`` is absent."""
    from pathlib import Path

    from inverse_dynamics_learner import resources

    if path is None or Path(path).exists() or Path(path).name != path:
        return path
    try:
        return str(resources.config_file(path))
    except (FileNotFoundError, ValueError):
        return path


def run_replay(args: argparse.Namespace) -> int:
    """Run ``invdyn replay`` for parsed arguments; return the exit code (0, or 2 on errors)."""
    from sim_node.replay import replay, replay_config, write_outputs

    try:
        config, source = replay_config(args.log, shipped_or_given(args.config), args.set)
        result = replay(args.log, config, source, prior_from=args.prior_from,
                        topic=args.topic, joints=args.joints, prior=args.prior,
                        urdf=shipped_or_given(args.urdf), holdout_fraction=args.holdout)
    except (OSError, ValueError) as err:
        if type(err).__name__ == 'ConfigError':
            raise  # invdyn's main prints configuration errors (exit code 2)
        text = str(err).strip().replace('\n', ' ') or type(err).__name__
        print(f'invdyn replay: error: {text}', file=sys.stderr)
        return 2
    report = write_outputs(result, args.out, args.model_out)
    print(format_report(report))
    print(f"{report['samples_learned']} samples from {report['log_seconds']:.1f} s of "
          f"{report['topic']} (config: {report['config_source']}, prior: "
          f"{report['prior_source']}); outputs in {args.out}: replay.json, replay.png"
          + _model_note(report))
    return 0


def format_report(report: dict) -> str:
    """Return the table ``invdyn replay`` prints: RMS (N·m) and nMSE per joint."""
    names = report['joint_names']
    width = max(10, max(len(n) for n in names) + 2)
    head = f"{'per joint':<34}" + ''.join(f'{n:>{width}}' for n in names)
    lines = [head, '-' * len(head)]

    def row(label: str, values: list | None, fmt: str) -> None:
        if values is not None:
            lines.append(f'{label:<34}' + ''.join(
                f'{"-":>{width}}' if v is None else f'{v:{width}{fmt}}' for v in values))

    row('RMS prior (N·m)', report['rms_prior_error_Nm'], '.4f')
    row('RMS online, prequential (N·m)', report['rms_online_error_Nm'], '.4f')
    row('RMS final model (N·m)', report['rms_final_model_error_Nm'], '.4f')
    row('nMSE prior', report['nmse_prior'], '.4f')
    row('nMSE online, prequential', report['nmse_online'], '.4f')
    held = report.get('heldout')
    if held:
        row(f"held-out nMSE prior (last {held['samples']})", held['nmse_prior'], '.4f')
        row(f"held-out nMSE model (last {held['samples']})", held['nmse_model'], '.4f')
    reading = report.get('reading') or {}
    for key, label in (('fallback_decoded', 'decoded by mcap_ros2'),
                       ('skipped', 'undecodable, skipped')):
        for topic, count in (reading.get(key) or {}).items():
            lines.append(f'{topic}: {count} messages {label}')
    for file in reading.get('truncated_files') or []:
        lines.append(f'{file}: truncated, read up to its last complete record')
    return '\n'.join(lines)


def _model_note(report: dict) -> str:
    if report['model']:
        return f", model {report['model']}"
    return f" (model not saved: {report.get('model_not_saved')})"
