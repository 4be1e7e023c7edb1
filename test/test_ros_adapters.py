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
Test the ROS-side plumbing without ROS: message adapters, parameters, builders, deadline loop.

The rclpy message classes are replaced by duck-typed fakes generated from the same interface
definitions, storing numeric sequences as ``array.array`` like rclpy's generated classes; the
truth for a round trip is the CDR encoding of the original rosbags message. The fake node
follows rclpy's parameter rules (override replaces the default, type must match the
descriptor, range enforced).
"""

from array import array
from math import inf, nan
import os
import signal
import sys
import time
import types

from inverse_dynamics_learner import learner_setup
from inverse_dynamics_learner import ros_adapters as ra
from inverse_dynamics_learner import ros_messages as rm
from inverse_dynamics_learner.learner_config import LEARNER_SCHEMA
from inverse_dynamics_learner.learner_setup import build_learner_component, urdf_prior
from inverse_dynamics_learner.params import ConfigError, load_config
import numpy as np
import pytest
from sim_node import node_setup, scenario
from sim_node.cli import load_run_config

NAMES = [f'joint_{i + 1}' for i in range(6)]
Nodetype = ra.Nodetype  # rosbags' field-kind enum


def _fake_class(typename):
    """Return a class with rclpy-like defaults for every field of ``typename``."""
    fields = rm.TYPESTORE.fielddefs[typename][1]

    def init(self):
        for name, (nodetype, detail) in fields:
            if nodetype == Nodetype.BASE:
                base = detail[0]
                value = '' if base == 'string' else False if base == 'bool' else \
                    0.0 if base.startswith('float') else 0
            elif nodetype == Nodetype.NAME:
                value = FAKE_TYPES[detail]()
            else:
                value = array('d') if detail[0] == (Nodetype.BASE, ('float64', 0)) else []
            setattr(self, name, value)

    return type(typename.split('/')[-1], (), {'__init__': init})


FAKE_TYPES = {name: _fake_class(name) for name in ra.message_closure(ra.ADAPTER_TYPES)}


def _messages():
    q = np.linspace(-1, 1, 6)
    return [
        rm.joint_state(1_234_567_891, NAMES, q, 2 * q, 3 * q, frame_id='base'),
        rm.clock(5_000_000_001),
        rm.joint_trajectory(10_000_000, NAMES, [0, 1_000_000], np.vstack([q, -q]),
                            np.ones((2, 6)), np.zeros((2, 6)), efforts=np.full((2, 6), 0.5)),
        rm.float64_multiarray(q),
        rm.diagnostic_array(7, 'learner', 'hw', {'a': 1.5, 'b': 'x'}, level=1, message='m'),
    ]


@pytest.mark.parametrize('index', range(5))
def test_round_trip_through_rclpy_like_classes_preserves_the_cdr_bytes(index):
    msg = _messages()[index]
    fake = ra.to_rclpy(msg, FAKE_TYPES)
    assert type(fake).__name__ == msg.__msgtype__.split('/')[-1]
    back = ra.to_rosbags(fake, msg.__msgtype__)
    assert rm.serialize(back) == rm.serialize(msg)


def test_numeric_sequences_become_array_array_and_are_copies():
    msg = _messages()[0]
    fake = ra.to_rclpy(msg, FAKE_TYPES)
    assert isinstance(fake.position, array) and fake.position.typecode == 'd'
    assert list(fake.position) == msg.position.tolist()
    assert fake.header.frame_id == 'base' and fake.header.stamp.nanosec == 234_567_891
    fake.position[0] = 99.0
    back = ra.to_rosbags(fake, rm.JOINT_STATE)
    fake.position[1] = 77.0
    assert back.position[0] == 99.0 and back.position[1] == msg.position[1]


def test_adapters_pass_bad_content_through_for_the_component_to_reject():
    fake = ra.to_rclpy(_messages()[0], FAKE_TYPES)
    fake.position = array('d', [nan] * 5)
    back = ra.to_rosbags(fake, rm.JOINT_STATE)
    with pytest.raises(rm.MessageError) as err:
        rm.parse_joint_state(back, NAMES)
    assert err.value.reason == 'length'


def test_adapter_errors_name_the_problem():
    with pytest.raises(ValueError, match='no field'):
        ra.to_rosbags(object(), rm.CLOCK)
    with pytest.raises(ValueError, match='types has no class'):
        ra.to_rclpy(_messages()[1], {})
    with pytest.raises(ValueError, match='typename'):
        ra.to_rosbags(object(), 'nope/msg/Nope')
    with pytest.raises(ValueError, match='rosbags message'):
        ra.to_rclpy(object(), FAKE_TYPES)


def test_message_closure_and_import_with_a_fake_importer():
    closure = ra.message_closure([rm.JOINT_TRAJECTORY])
    assert closure[-1] == rm.JOINT_TRAJECTORY
    assert set(closure) == {rm.JOINT_TRAJECTORY, 'trajectory_msgs/msg/JointTrajectoryPoint',
                            'std_msgs/msg/Header', 'builtin_interfaces/msg/Time',
                            'builtin_interfaces/msg/Duration'}
    modules = {}

    def importer(name):
        modules.setdefault(name, type('M', (), {}))
        for typename, cls in FAKE_TYPES.items():
            pkg, kind, short = typename.split('/')
            if f'{pkg}.{kind}' == name:
                setattr(modules[name], short, cls)
        return modules[name]

    types = ra.import_message_types([rm.JOINT_TRAJECTORY], importer)
    assert types[rm.JOINT_TRAJECTORY] is FAKE_TYPES[rm.JOINT_TRAJECTORY]

    def failing(name):
        raise ImportError(f'No module named {name!r}')

    with pytest.raises(ValueError, match='trajectory_msgs/msg/JointTrajectory|Header|Time'):
        ra.import_message_types([rm.JOINT_TRAJECTORY], failing)


# ------------------------------------------------------------------------------- parameters
class FakeNode:
    """rclpy's parameter rules: overrides win over defaults, static types, ranges enforced."""

    def __init__(self, overrides=None):
        self.overrides = dict(overrides or {})
        self.values = {}
        self.descriptors = {}

    def declare_parameter(self, name, value, descriptor):
        value = self.overrides.get(name, value)
        kinds = {1: bool, 2: int, 3: float, 4: str, 8: list, 9: list}
        if not isinstance(value, kinds[descriptor.type]) or (
                descriptor.type in (2, 3) and isinstance(value, bool)):
            raise TypeError(f'Trying to set parameter {name!r} to {value!r} of wrong type')
        for rng in list(descriptor.floating_point_range) + list(descriptor.integer_range):
            if not rng.from_value <= value <= rng.to_value:
                raise ValueError(f'{name}: {value} not in range')
        self.values[name] = array('d', value) if descriptor.type == 8 else value
        self.descriptors[name] = descriptor

    def get_parameter(self, name):
        return type('P', (), {'value': self.values[name]})()


def test_descriptors_carry_type_unit_range_and_read_only():
    spec = LEARNER_SCHEMA['update_rate_hz']
    d = ra.parameter_descriptor(spec)
    # floats are dynamically typed so that rclpy lets an integer-valued 110 (or [90, 110])
    # through to the schema, which converts it as invdyn does (issue 10, item 2)
    assert d.type == 3 and d.read_only and d.dynamic_typing
    assert '[Hz]' in d.description and d.additional_constraints == spec.expected()
    assert d.floating_point_range[0].from_value == 0.0
    assert d.floating_point_range[0].to_value == inf and not d.integer_range
    d = ra.parameter_descriptor(LEARNER_SCHEMA['sogp.max_basis'], read_only=False)
    assert d.type == 2 and not d.read_only and not d.dynamic_typing
    assert (d.integer_range[0].from_value, d.integer_range[0].to_value) == (1, 2000)
    d = ra.parameter_descriptor(LEARNER_SCHEMA['sogp.kernel'])
    assert d.type == 4 and not d.floating_point_range and 'ard' in d.additional_constraints


def test_declare_and_read_back_equals_the_params_file_loader(tmp_path):
    node = FakeNode({'update_rate_hz': 50.0, 'sogp.kernel': 'se'})
    ra.declare_parameters(node, LEARNER_SCHEMA, FAKE_TYPES, writable=['learning_enabled'])
    assert not node.descriptors['learning_enabled'].read_only
    assert node.descriptors['update_rate_hz'].read_only
    values = ra.read_parameters(node, LEARNER_SCHEMA)
    path = tmp_path / 'p.yaml'
    path.write_text('learner:\n  ros__parameters:\n    update_rate_hz: 50.0\n'
                    '    sogp:\n      kernel: se\n')
    assert values == load_config(path, [LEARNER_SCHEMA])['learner']
    ctrl = FakeNode()
    ra.declare_parameters(ctrl, scenario.CONTROLLER_SCHEMA, FAKE_TYPES)
    kp = ra.read_parameters(ctrl, scenario.CONTROLLER_SCHEMA)['kp']
    assert kp == scenario.CONTROLLER_SCHEMA['kp'].default


@pytest.mark.parametrize('key, value, text', [
    ('update_rate_hz', 0.0, 'update_rate_hz'),         # open bound: the ROS range allows 0
    ('sogp.kernel', 'rbf', 'sogp.kernel'),             # not one of the choices
    ('joint_names', ['a', 'b'], None),                 # accepted: length is the learner's job
])
def test_read_parameters_validates_like_load_config(key, value, text):
    node = FakeNode()
    ra.declare_parameters(node, LEARNER_SCHEMA, FAKE_TYPES)
    node.values[key] = value   # as if set by a params file the ROS range cannot express
    if text is None:
        assert ra.read_parameters(node, LEARNER_SCHEMA)[key] == value
        return
    with pytest.raises(ConfigError, match=f'learner.{text}'):
        ra.read_parameters(node, LEARNER_SCHEMA)


def test_declare_reports_every_refused_override_by_name():
    node = FakeNode({'update_rate_hz': 'fast', 'sogp.max_basis': 0})
    with pytest.raises(ConfigError) as err:
        ra.declare_parameters(node, LEARNER_SCHEMA, FAKE_TYPES)
    text = str(err.value)
    assert 'learner.update_rate_hz' in text and 'learner.sogp.max_basis' in text
    with pytest.raises(ValueError, match='unknown parameters'):
        ra.declare_parameters(FakeNode(), LEARNER_SCHEMA, FAKE_TYPES, writable=['nope'])


# -------------------------------------------------------------- malformed messages, learner
def _states(k0, k1, names=NAMES):
    out = []
    for k in range(k0, k1):
        t = k * 1e-3
        q = 0.3 * np.sin(t * np.arange(1, 7))
        qd = 0.3 * np.arange(1, 7) * np.cos(t * np.arange(1, 7))
        out.append(rm.joint_state(k * 1_000_000, names, q, qd, 2.0 * q + 0.1 * qd))
    return out


def _reference(k):
    q = np.full((1, 6), 0.1 * k)
    return rm.joint_trajectory(k * 1_000_000, NAMES, [0], q, q, q)


def _drive(component, bad):
    """Feed 200 ms of states; ``bad`` maps a step index to malformed messages sent before it."""
    ffs = []
    for k, msg in enumerate(_states(0, 200)):
        for topic, junk in bad.get(k, []):
            component.receive(topic, junk)
        component.receive('/joint_states', msg)
        if k % 10 == 0:
            component.receive('/reference', _reference(k))
            ffs += [m for topic, m in component.update(k * 1_000_000) if topic == '/feedforward']
    return ffs


def test_malformed_messages_are_rejected_counted_and_change_nothing():
    config = load_run_config(None, ['learner.prior=none'])
    params = config['learner']
    clean = build_learner_component(params, urdf_prior(params))
    dirty = build_learner_component(params, urdf_prior(params))
    with_nan = _states(50, 51)[0]
    with_nan.position[2] = nan
    short = _states(60, 61)[0]
    short.velocity = short.velocity[:5]
    old = _states(30, 31)[0]                           # stamp goes backwards
    bad_ref = _reference(100)
    bad_ref.points[0].accelerations = np.array([inf] * 6)
    bad = {51: [('/joint_states', with_nan)], 61: [('/joint_states', short)],
           71: [('/joint_states', old)], 100: [('/reference', bad_ref)]}
    ff_clean, ff_dirty = _drive(clean, {}), _drive(dirty, bad)
    assert len(ff_clean) == len(ff_dirty) == 20
    for a, b in zip(ff_clean, ff_dirty, strict=True):
        assert rm.serialize(a) == rm.serialize(b)      # torque output unaffected
    q, qd, qdd = np.zeros((3, 6)), np.ones((3, 6)), np.full((3, 6), 2.0)
    assert np.array_equal(clean.learner.predict(q, qd, qdd)[0],
                          dirty.learner.predict(q, qd, qdd)[0])   # model unaffected
    assert clean.samples_learned == dirty.samples_learned > 10
    diag = dirty.diagnostics()
    assert diag['rejected_total'] == 4
    assert diag['rejected/' + '/joint_states:nonfinite'] == 1
    assert diag['rejected/' + '/joint_states:length'] == 1
    assert diag['rejected/' + '/joint_states:stamp_not_increasing'] == 1
    assert diag['rejected/' + '/reference:nonfinite'] == 1
    assert clean.diagnostics()['rejected_total'] == 0


def test_urdf_prior_checks_joint_names():
    params = dict(LEARNER_SCHEMA.defaults(), urdf_path=str(learner_setup.SOURCE_URDF))
    prior = urdf_prior(params)
    assert prior(np.zeros((2, 18))).shape == (2, 6)
    with pytest.raises(ValueError, match='joint_names'):
        urdf_prior(dict(params, joint_names=NAMES[::-1]))
    with pytest.raises(ValueError, match='urdf_path'):
        urdf_prior(dict(params, urdf_path=''))


# ---------------------------------------------------------------------- builders and loop
def test_node_builders_equal_the_runners_components():
    config = load_run_config(None, [])
    loop = scenario.build_closed_loop(config)
    plant = node_setup.build_plant_component(config['puma_sim'], config['controller'])
    ctrl = node_setup.build_controller_component(config['controller'])
    tau = np.linspace(-5, 5, 6)
    for k in range(30):
        now = k * 1_000_000
        for a, b in (loop.plant, plant), (loop.controller, ctrl):
            out_a, out_b = a.update(now), b.update(now)
            assert [t for t, _ in out_a] == [t for t, _ in out_b]
            for (_, ma), (_, mb) in zip(out_a, out_b, strict=True):
                assert rm.serialize(ma) == rm.serialize(mb)
        assert np.array_equal(loop.plant.simulator.state.q, plant.simulator.state.q)
        for comp in (loop.plant, plant):
            comp.receive('/effort_controller/commands', rm.float64_multiarray(tau))
    assert loop.controller.last_tau.tolist() == ctrl.last_tau.tolist()
    assert set(scenario.PUMA_SIM_SCHEMA.specs) >= {'rate_hz', 'command_timeout'}


class FakeClock:
    """A monotonic clock that advances only by sleeps and by the step's own duration."""

    def __init__(self):
        self.now = 100.0
        self.slept = []

    def __call__(self):
        return self.now

    def sleep(self, seconds):
        assert seconds >= 0
        self.slept.append(seconds)
        self.now += seconds


def _run_loop(durations, max_lag=20):
    clock = FakeClock()
    it = iter(durations)
    starts = []

    def step():
        starts.append(clock.now - 100.0)
        clock.now += next(it)

    loop = node_setup.DeadlineLoop(1e-3, step, clock=clock, sleep=clock.sleep, max_lag=max_lag)
    loop.run(lambda: loop.steps >= len(durations))
    return loop, np.array(starts)


def test_deadline_loop_keeps_absolute_deadlines_and_counts_overruns():
    durations = [0.0002] * 5 + [0.0015] + [0.0002] * 6
    loop, starts = _run_loop(durations)
    assert loop.steps == 12 and loop.overruns == 1 and loop.skipped == 0
    expected = np.arange(12) * 1e-3
    expected[6] = 5e-3 + 1.5e-3          # the step after an overrun starts at once
    assert np.allclose(starts, expected, atol=1e-9)  # then back on the grid, no drift
    assert loop.max_late == pytest.approx(0.5e-3)
    assert loop.misses == 0                          # 0.5 ms late: not a missed step
    assert loop.busy == pytest.approx(sum(durations))  # the step work, from the clock
    assert loop.max_busy == pytest.approx(0.0015)
    assert 'stopped after 12 steps, 1 overruns' in loop.summary()
    loop, _ = _run_loop([0.0002, 0.0025, 0.0002])
    # the long step ends 1.5 ms after its deadline (a miss), the next one still 0.7 ms late
    assert (loop.overruns, loop.misses) == (2, 1)


def test_period_stats_percentiles_of_the_intervals():
    times = iter([0.0, 0.001, 0.002, 0.0035, 0.0045])
    stats = node_setup.PeriodStats(size=3, clock=lambda: next(times))
    assert stats.percentiles_ms() == (0.0, 0.0, 0.0)
    for _ in range(5):
        stats.tick()
    # intervals 1, 1, 1.5, 1 ms; the ring keeps the last three (1.5 overwrote nothing, the
    # fourth replaced the first): {1.0, 1.5, 1.0}
    p50, p99, top = stats.percentiles_ms()
    assert (p50, top) == pytest.approx((1.0, 1.5))
    assert p99 == pytest.approx(np.percentile([1.0, 1.5, 1.0], 99))
    assert stats.count == 4 and 'over 3 samples' in stats.summary('command period')
    stats.record(0.010)
    assert stats.percentiles_ms()[2] == pytest.approx(10.0)
    with pytest.raises(ValueError, match='size'):
        node_setup.PeriodStats(size=0)


def test_deadline_loop_resynchronises_after_a_stall():
    loop, starts = _run_loop([0.1005, 0.0001, 0.0001, 0.0001])
    assert loop.overruns == 1 and loop.skipped == 99    # 99 deadlines dropped, no burst
    assert np.allclose(starts, [0.0, 0.1005, 0.101, 0.102], atol=1e-9)
    with pytest.raises(ValueError, match='period'):
        node_setup.DeadlineLoop(0.0, lambda: None)
    with pytest.raises(ValueError, match='max_lag'):
        node_setup.DeadlineLoop(1e-3, lambda: None, max_lag=0)


_OPENBLAS_GETTERS = ('openblas_get_num_threads', 'openblas_get_num_threads64_',
                     'scipy_openblas_get_num_threads64_', 'scipy_openblas_get_num_threads')


def _openblas_threads(path):
    import ctypes

    lib = ctypes.CDLL(path)
    for name in _OPENBLAS_GETTERS:
        getter = getattr(lib, name, None)
        if getter is not None:
            getter.restype = ctypes.c_int
            return getter()
    raise AssertionError(f'{path} has no openblas_get_num_threads')


def test_pin_blas_threads_sets_every_loaded_openblas_to_one_thread(monkeypatch):
    """Issue 10, item 7: the nodes pin BLAS after numpy is imported; OpenBLAS reports it."""
    for var in ra.BLAS_THREAD_VARIABLES:
        monkeypatch.setenv(var, '4')
    np.linalg.svd(np.eye(3))  # numpy's OpenBLAS is loaded
    changed = ra.pin_blas_threads(2)
    if not changed:
        pytest.skip('this numpy uses no OpenBLAS (nothing to pin)')
    assert all(_openblas_threads(path) == 2 for path in changed)
    assert ra.pin_blas_threads(1) == changed
    assert all(_openblas_threads(path) == 1 for path in changed)
    assert all(os.environ[var] == '1' for var in ra.BLAS_THREAD_VARIABLES)
    with pytest.raises(ValueError, match='n_threads'):
        ra.pin_blas_threads(0)


class ParameterUninitializedException(Exception):  # noqa: N818 (rclpy's name)
    """Stands in for rclpy's exception of the same name (matched by name, rclpy not needed)."""


def test_an_unset_parameter_from_an_empty_list_is_the_empty_list_like_invdyn(tmp_path):
    """An empty list, which rcl leaves unset, reads as []; an unset scalar is an error."""
    node = FakeNode()
    ra.declare_parameters(node, LEARNER_SCHEMA, FAKE_TYPES)
    real_get = node.get_parameter

    def get_parameter(name):
        if name in ('prior_armature', 'update_rate_hz'):
            raise ParameterUninitializedException(name)
        return real_get(name)

    node.get_parameter = get_parameter
    with pytest.raises(ConfigError) as err:
        ra.read_parameters(node, LEARNER_SCHEMA)
    assert 'learner.update_rate_hz' in str(err.value) and 'empty value' in str(err.value)
    assert 'prior_armature' not in str(err.value)

    def only_armature_unset(name):
        if name == 'prior_armature':
            raise ParameterUninitializedException(name)
        return real_get(name)

    node.get_parameter = only_armature_unset
    assert ra.read_parameters(node, LEARNER_SCHEMA)['prior_armature'] == []
    path = tmp_path / 'p.yaml'
    path.write_text('learner:\n  ros__parameters:\n    prior_armature: []\n')
    assert load_config(path, [LEARNER_SCHEMA])['learner']['prior_armature'] == []


def test_decode_or_count_decodes_good_bytes_and_counts_bad_ones():
    """Good CDR bytes decode to the sent message; garbage gives None, one count, one warning."""
    warnings = []

    class Logger:

        def warning(self, text, throttle_duration_sec=None):
            warnings.append((text, throttle_duration_sec))

    class Node:
        undecodable = 0

        def get_logger(self):
            return Logger()

    node = Node()
    msg = rm.joint_state(1_500_000, NAMES, np.arange(6.0), np.ones(6), -np.ones(6))
    data = rm.serialize_cdr(msg, rm.JOINT_STATE)
    got = ra.decode_or_count(node, data, rm.JOINT_STATE)
    assert list(got.name) == NAMES and np.array_equal(got.position, np.arange(6.0))
    assert (got.header.stamp.sec, got.header.stamp.nanosec) == (0, 1_500_000)
    assert node.undecodable == 0 and warnings == []
    assert ra.decode_or_count(node, b'\x00\x01\x00\x00\xff', rm.JOINT_STATE) is None
    assert node.undecodable == 1
    assert len(warnings) == 1 and rm.JOINT_STATE in warnings[0][0] and warnings[0][1] == 5.0


def test_run_node_sigint_raises_no_keyboard_interrupt_inside_the_executor(monkeypatch):
    """
    Ctrl-C while spinning: no KeyboardInterrupt at an arbitrary bytecode, a clean 0 exit.

    rclpy's own SIGINT handler (installed by init, chained before the Python one) shuts the
    context down, and the executor ends with ExternalShutdownException. A KeyboardInterrupt
    raised inside the executor's code leaves half-built rclpy objects (on real Jazzy: a
    ``Future.__del__`` traceback at exit). Here the fake executor sends itself SIGINT and
    records what Python raised.
    """
    seen = types.SimpleNamespace(interrupted=False, spun=False, destroyed=False)
    external = type('ExternalShutdownException', (Exception,), {})

    class Executor:

        def add_node(self, node):
            pass

        def spin(self):
            seen.spun = True
            try:
                os.kill(os.getpid(), signal.SIGINT)
                for _ in range(100):  # Python runs its handler between these bytecodes
                    time.sleep(0.001)
            except KeyboardInterrupt:
                seen.interrupted = True
            raise external  # what rclpy's shutdown makes the executor raise

        def shutdown(self, timeout_sec=None):
            pass

    class Node:

        def destroy_node(self):
            seen.destroyed = True

    fake = {
        'rclpy': {'init': lambda args=None: None, 'try_shutdown': lambda: None,
                  'ok': lambda: False},
        'rclpy.executors': {'ExternalShutdownException': external,
                            'SingleThreadedExecutor': Executor},
        'rclpy.logging': {'get_logger': lambda name: None},
    }
    for name, attrs in fake.items():
        module = types.ModuleType(name)
        vars(module).update(attrs)
        monkeypatch.setitem(sys.modules, name, module)
    sys.modules['rclpy'].executors = sys.modules['rclpy.executors']
    sys.modules['rclpy'].logging = sys.modules['rclpy.logging']
    before = signal.getsignal(signal.SIGINT)
    assert ra.run_node('fake', Node) == 0
    assert seen.spun and seen.destroyed
    assert not seen.interrupted
    assert signal.getsignal(signal.SIGINT) is before  # restored for the caller
