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
Start the simulated Puma 560, the learner and the controller, and record every topic to MCAP.

Usage::

    ros2 launch inverse_dynamics_learner asterisk.launch.py
    ros2 launch inverse_dynamics_learner asterisk.launch.py record:=false
    ros2 launch inverse_dynamics_learner asterisk.launch.py params_file:=/path/to/my.yaml \
        bag_dir:=runs/trial_3

Launch arguments:

* ``single_process``: ``true`` (default) runs the three nodes in one process (the ``graph``
  executable: the plant, the controller and the learner call each other directly on the
  plant's thread and still publish every topic; see ``sim_node/graph_node.py`` and the
  measured rates in docs/ros.md); ``false`` runs ``puma_sim``, ``learner`` and
  ``controller`` as three processes that talk over DDS only (e.g. to replace one of them by
  your own node).
* ``params_file``: ROS 2 parameters YAML read by all three nodes (default: the package's
  ``config/asterisk.yaml``, the same file ``invdyn run`` reads).
* ``use_sim_time``: ``false`` (default). The learner and the controller take their time from
  the ``/joint_states`` stamps (simulation time) in any case; ``true`` makes their ROS clocks
  (log times) follow ``/clock`` too, at the cost of a 1 kHz ``/clock`` subscription each
  (``single_process:=false`` only). ``puma_sim`` is the clock's source and never follows it.
* ``record``: ``true`` (default) runs ``ros2 bag record -s mcap -a --use-sim-time -o
  <bag_dir>``: the bag's log times are simulation time, like the stamps and like the logs of
  ``invdyn run``, so ``invdyn replay`` of a launch bag sees the same timing as of a runner log.
* ``bag_dir``: output directory of the recording; it must not exist yet (default:
  ``asterisk_<date>-<time>`` in the current directory).
"""

import time

from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.conditions import IfCondition, UnlessCondition
from launch.launch_description import LaunchDescription
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare

PACKAGE = 'inverse_dynamics_learner'
EXECUTABLES = ('puma_sim', 'learner', 'controller')
#: One BLAS/OpenMP thread per node process (the nodes also pin it themselves at start).
SINGLE_THREAD_BLAS = dict.fromkeys(
    ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS'), '1')


def generate_launch_description() -> LaunchDescription:
    """
    Return the launch description: five arguments, the nodes and the optional recorder.

    The nodes are the one-process ``graph`` (``single_process:=true``) or the three
    executables.

    Each node is named like its executable, so the ``<node>: ros__parameters`` sections of the
    params file (``puma_sim``, ``learner``, ``controller``) and the service names
    (``/learner/save_model``...) match.
    """
    single_process = LaunchConfiguration('single_process')
    params_file = LaunchConfiguration('params_file')
    use_sim_time = LaunchConfiguration('use_sim_time')
    record = LaunchConfiguration('record')
    bag_dir = LaunchConfiguration('bag_dir')

    arguments = [
        DeclareLaunchArgument(
            'single_process', default_value='true', choices=['true', 'false'],
            description='Run the three nodes in one process (graph executable)'),
        DeclareLaunchArgument(
            'params_file',
            default_value=PathJoinSubstitution(
                [FindPackageShare(PACKAGE), 'config', 'asterisk.yaml']),
            description='ROS 2 parameters YAML for puma_sim, learner and controller'),
        DeclareLaunchArgument(
            'use_sim_time', default_value='false', choices=['true', 'false'],
            description='ROS clocks of learner and controller follow /clock (three processes)'),
        DeclareLaunchArgument(
            'record', default_value='true', choices=['true', 'false'],
            description='Record all topics with ros2 bag record -s mcap'),
        DeclareLaunchArgument(
            'bag_dir', default_value='asterisk_' + time.strftime('%Y_%m_%d-%H_%M_%S'),
            description='Output directory of the MCAP recording (must not exist)'),
    ]
    sim_time = {'use_sim_time': ParameterValue(use_sim_time, value_type=bool)}
    graph = Node(
        package=PACKAGE,
        executable='graph',  # no name=: it would rename all three nodes of the process
        output='screen',
        parameters=[params_file],
        additional_env=SINGLE_THREAD_BLAS,
        condition=IfCondition(single_process),
    )
    nodes = [
        Node(
            package=PACKAGE,
            executable=executable,
            name=executable,
            output='screen',
            parameters=[params_file,
                        {'use_sim_time': False} if executable == 'puma_sim' else sim_time],
            additional_env=SINGLE_THREAD_BLAS,
            condition=UnlessCondition(single_process),
        )
        for executable in EXECUTABLES
    ]
    recorder = ExecuteProcess(
        cmd=['ros2', 'bag', 'record', '-s', 'mcap', '-a', '--use-sim-time', '-o', bag_dir],
        name='record',
        output='screen',
        condition=IfCondition(record),
    )
    return LaunchDescription(arguments + [graph] + nodes + [recorder])
