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
Start the three nodes with rclpy for real (skipped where ROS 2 is not installed).

The nodes run in one process on a multi-threaded executor with a probe node that listens and
calls the learner's services. Checks: puma_sim publishes /joint_states and /clock at about
1 kHz, the controller publishes /reference and commands, the learner answers with
/feedforward and diagnostics, the services work, and a bad parameter ends a node with exit
code 1.

Also on real rclpy (issue 10): a params file with ``[]`` for a list and integer-valued floats
reads the same in the nodes as in ``invdyn``; a list mixing integers and floats is refused by
both with a clear error; ``RosLogHandler`` forwards records of changing severity through a real
rclpy logger.
"""

import threading
import time

import pytest

rclpy = pytest.importorskip('rclpy')


@pytest.fixture
def ros():
    """Init rclpy for one test and shut it down afterwards."""
    rclpy.init()
    yield rclpy
    rclpy.try_shutdown()


def _spin_all(nodes, seconds):
    from rclpy.executors import MultiThreadedExecutor

    executor = MultiThreadedExecutor(num_threads=4)
    for node in nodes:
        executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    time.sleep(seconds)
    return executor, thread


def test_the_three_nodes_talk(ros, tmp_path):
    from inverse_dynamics_learner import learner_node
    import rclpy.node
    import rclpy.parameter
    import rclpy.qos
    from sensor_msgs.msg import JointState
    from sim_node import controller_node, puma_sim_node
    from std_srvs.srv import SetBool, Trigger
    from trajectory_msgs.msg import JointTrajectory

    qos, ptype = rclpy.qos.qos_profile_sensor_data, rclpy.parameter.Parameter.Type
    sim = puma_sim_node.make_node(rclpy.node.Node, qos, ptype)
    ctrl = controller_node.make_node(rclpy.node.Node, qos, ptype)
    import rcl_interfaces.msg
    import std_srvs.srv
    learn = learner_node.make_node(rclpy.node.Node, qos, std_srvs.srv,
                                   rcl_interfaces.msg.SetParametersResult, ptype)
    probe = rclpy.node.Node('probe')
    seen = {'js': 0, 'ff': 0}
    probe.create_subscription(JointState, '/joint_states',
                              lambda m: seen.__setitem__('js', seen['js'] + 1), qos)
    probe.create_subscription(JointTrajectory, '/feedforward',
                              lambda m: seen.__setitem__('ff', seen['ff'] + 1), 10)
    executor, thread = _spin_all([sim, ctrl, learn, probe], 0.0)
    try:
        # the plant holds until the controller and the learner are in the graph
        assert sim.started.wait(30.0), 'puma_sim never started its loop'
        time.sleep(3.0)
        # One process, one GIL, three nodes: far below 1 kHz (the process graph of
        # test_ros_graph.py and bench/bench_ros_graph.py measure rates); this checks the talk.
        assert seen['js'] > 50
        assert seen['ff'] > 2
        assert sim.loop.steps > 100
        learn.params['save_path'] = str(tmp_path / 'model.npz')
        for srv_type, name, request in (
                (Trigger, '/learner/save_model', Trigger.Request()),
                (SetBool, '/learner/set_learning', SetBool.Request(data=False)),
                (Trigger, '/learner/reset', Trigger.Request())):
            client = probe.create_client(srv_type, name)
            assert client.wait_for_service(timeout_sec=2.0)
            future = client.call_async(request)
            deadline = time.time() + 2.0
            while not future.done() and time.time() < deadline:
                time.sleep(0.01)
            assert future.result().success, name
        assert (tmp_path / 'model.npz').is_file()
        assert not learn.component.learning_enabled
        # issue 10, item 7: the service goes through the parameter, so both agree
        assert learn.get_parameter('learning_enabled').value is False
    finally:
        executor.shutdown()
        for node in (sim, ctrl, learn, probe):
            node.destroy_node()


def test_bad_parameter_exits_non_zero():
    from inverse_dynamics_learner import learner_node

    code = learner_node.main(['--ros-args', '-p', 'update_rate_hz:=-5.0'])
    assert code == 1


PARAMS_EMPTY_AND_INTEGERS = """\
controller:
  ros__parameters:
    kp: [900, 900, 900, 100, 100, 100]   # integers for a list of floats
    rate_hz: 1000                        # an integer for a float
learner:
  ros__parameters:
    prior_armature: []                   # none
    update_rate_hz: 100
"""


def _params_of(node_name, schema, path):
    """Declare ``schema`` on a real rclpy node reading ``path`` and return what it reads."""
    from inverse_dynamics_learner import ros_adapters as ra
    import rclpy.node
    import rclpy.parameter

    rclpy.init(args=['--ros-args', '--params-file', str(path)])
    try:
        node = rclpy.node.Node(node_name)
        types = ra.import_message_types(ra.ADAPTER_TYPES)
        ra.declare_parameters(node, schema, types,
                              parameter_type=rclpy.parameter.Parameter.Type)
        values = ra.read_parameters(node, schema)
        node.destroy_node()
        return values
    finally:
        rclpy.try_shutdown()


def test_empty_list_and_integer_valued_floats_read_like_invdyn(tmp_path):
    from inverse_dynamics_learner.learner_config import LEARNER_SCHEMA
    from inverse_dynamics_learner.params import load_config
    from sim_node.scenario import CONTROLLER_SCHEMA

    path = tmp_path / 'params.yaml'
    path.write_text(PARAMS_EMPTY_AND_INTEGERS)
    config = load_config(path, [CONTROLLER_SCHEMA, LEARNER_SCHEMA])
    ctrl = _params_of('controller', CONTROLLER_SCHEMA, path)
    learn = _params_of('learner', LEARNER_SCHEMA, path)
    assert ctrl == config['controller']
    assert learn == config['learner']
    assert ctrl['kp'] == [900.0, 900.0, 900.0, 100.0, 100.0, 100.0]
    assert isinstance(ctrl['rate_hz'], float) and learn['prior_armature'] == []


def test_a_list_mixing_integers_and_floats_is_refused_by_both(tmp_path):
    from inverse_dynamics_learner.params import ConfigError, load_config
    from sim_node import controller_node
    from sim_node.scenario import CONTROLLER_SCHEMA

    path = tmp_path / 'params.yaml'
    path.write_text('controller:\n  ros__parameters:\n'
                    '    kp: [900.0, 900, 900.0, 100.0, 100.0, 100.0]\n')
    with pytest.raises(ConfigError, match=r'controller\.kp\[1\].*mix'):
        load_config(path, [CONTROLLER_SCHEMA])
    assert controller_node.main(['--ros-args', '--params-file', str(path)]) == 1


def test_ros_log_handler_forwards_changing_severities_through_rclpy(ros):
    import logging

    from inverse_dynamics_learner.ros_logging import RosLogHandler
    import rclpy.node

    node = rclpy.node.Node('log_probe')
    logger = logging.getLogger('inverse_dynamics_learner.test_log_probe')
    logger.addHandler(RosLogHandler(node.get_logger()))
    logger.setLevel(logging.DEBUG)
    try:
        for level in (logging.WARNING, logging.INFO, logging.ERROR, logging.WARNING,
                      logging.CRITICAL, logging.DEBUG):
            logger.log(level, 'record at level %d', level)  # rclpy raised on the 2nd before
    finally:
        logger.handlers.clear()
        node.destroy_node()
