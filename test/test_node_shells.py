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
Run the three real node classes against fake rclpy pieces, without ROS.

``learner_node``, ``controller_node`` and ``puma_sim_node`` build their classes on an injected
``Node`` base; here that base is :class:`FakeNode`, which follows rclpy's (Jazzy) rules where
the nodes depend on them: parameters are statically typed from the default value, overrides win,
read-only and range checks come before the on-set callbacks and a refused change is not stored;
``publish`` refuses a message of another class; a service callback gets ``(request, response)``
and must return a response; ``~/name`` services live under the node name. The message classes
are generated from the Jazzy interface definitions and, like rclpy's generated classes, check
every assignment (float fields take floats, numeric sequences are ``array.array``, nested fields
their class, ``byte`` a bytes of length 1) and have ``__slots__``.

The truth for every output is the same component built by the ROS-free builders
(``learner_setup``, ``node_setup``) and driven directly with the same messages: a node must
publish byte-for-byte (CDR) what its component produces. Services, parameter changes, timers,
the plant's deadline-loop thread and ``main`` (with a fake ``rclpy`` module) are exercised too.
"""

from array import array
from collections.abc import Sequence, Set
from enum import IntEnum
import logging
import math
import sys
import threading
import time
import types

from inverse_dynamics_learner import learner_node, learner_setup, model_io
from inverse_dynamics_learner import ros_adapters as ra
from inverse_dynamics_learner import ros_messages as rm
from inverse_dynamics_learner.learner_config import LEARNER_SCHEMA
import numpy as np
import pytest
from sim_node import controller_node, node_setup, puma_sim_node
from sim_node.feedforward_fallback import FeedforwardFallback
from sim_node.scenario import controller_a_priori_model, CONTROLLER_SCHEMA, PUMA_SIM_SCHEMA
from sim_node.worlds import world_overrides

Nodetype = ra.Nodetype
NAMES = [f'joint_{i + 1}' for i in range(6)]
MS = 1_000_000
#: A cheap learner (no hyperparameter search, 10 basis vectors) so that ticks take ~0.1 ms.
FAST = {'sogp.adapt_hyperparameters': False, 'sogp.max_basis': 10}


# ------------------------------------------------------------------ rclpy-like message classes
def _int_range(base):
    info = np.iinfo(np.uint8 if base in ('byte', 'char') else np.dtype(base))
    return int(info.min), int(info.max)


def _base_ok(base, value):
    if base in ('string', 'wstring'):
        return isinstance(value, str)
    if base == 'bool':
        return isinstance(value, bool)
    if base in ('float64', 'float32'):
        return isinstance(value, float)
    if base == 'byte':
        return isinstance(value, bytes) and len(value) == 1
    lo, hi = _int_range(base)
    return isinstance(value, int) and lo <= value <= hi


def _default(nodetype, detail):
    if nodetype == Nodetype.BASE:
        base = detail[0]
        return {'string': '', 'wstring': '', 'bool': False, 'float64': 0.0, 'float32': 0.0,
                'byte': b'\x00'}.get(base, 0)
    if nodetype == Nodetype.NAME:
        return FAKE[detail]()
    (subtype, subdetail), size = detail
    if subtype == Nodetype.BASE and subdetail[0] in ra._NUMERIC and subdetail[0] != 'byte':
        dtype, code = ra._NUMERIC[subdetail[0]]
        return np.zeros(size, dtype) if nodetype == Nodetype.ARRAY else array(code)
    return []


def _convert(where, nodetype, detail, value):
    """Check ``value`` for one field like rclpy's generated setters; return what is stored."""
    if nodetype == Nodetype.BASE:
        if not _base_ok(detail[0], value):
            raise AssertionError(f'The {where!r} field must be of type {detail[0]}, '
                                 f'got {value!r}')
        return value
    if nodetype == Nodetype.NAME:
        if not isinstance(value, FAKE[detail]):
            raise AssertionError(f'The {where!r} field must be a sub message of type '
                                 f'{detail}, got {type(value).__name__}')
        return value
    (subtype, subdetail), size = detail
    if subtype == Nodetype.BASE and subdetail[0] in ra._NUMERIC and subdetail[0] != 'byte':
        dtype, code = ra._NUMERIC[subdetail[0]]
        if nodetype == Nodetype.ARRAY:
            if isinstance(value, np.ndarray):
                if value.dtype != dtype or value.size != size:
                    raise AssertionError(f'The {where!r} numpy array is not {dtype}[{size}]')
                return value
        elif isinstance(value, array):
            if value.typecode != code:
                raise AssertionError(f"The {where!r} array.array must have typecode '{code}'")
            return value
    if isinstance(value, (str, np.ndarray)) or not isinstance(value, (Sequence, Set)):
        raise AssertionError(f'The {where!r} field must be a set or sequence, got '
                             f'{type(value).__name__}')
    value = list(value)
    for item in value:
        _convert(where, subtype, subdetail, item)
    if nodetype == Nodetype.ARRAY and len(value) != size:
        raise AssertionError(f'The {where!r} field must have {size} elements')
    if subtype == Nodetype.BASE and subdetail[0] in ra._NUMERIC and subdetail[0] != 'byte':
        dtype, code = ra._NUMERIC[subdetail[0]]
        return np.array(value, dtype) if nodetype == Nodetype.ARRAY else array(code, value)
    return value


def _strict_class(name, fields):
    """Return an rclpy-like message class with ``__slots__`` and checked field assignment."""

    def init(self, **kwargs):
        unknown = set(kwargs) - {f for f, _ in fields}
        if unknown:
            raise AssertionError(f'Invalid arguments passed to constructor: {sorted(unknown)}')
        for field, (nodetype, detail) in fields:
            setattr(self, field, kwargs[field] if field in kwargs else _default(nodetype, detail))

    def prop(field, nodetype, detail):
        def get(self):
            return getattr(self, '_' + field)

        def put(self, value):
            setattr(self, '_' + field, _convert(field, nodetype, detail, value))

        return property(get, put)

    namespace = {'__slots__': tuple('_' + f for f, _ in fields), '__init__': init}
    for field, (nodetype, detail) in fields:
        namespace[field] = prop(field, nodetype, detail)
    return type(name, (), namespace)


_TYPENAMES = ra.message_closure([*ra.ADAPTER_TYPES, 'rcl_interfaces/msg/SetParametersResult'])
FAKE = {n: _strict_class(n.split('/')[-1], rm.TYPESTORE.fielddefs[n][1]) for n in _TYPENAMES}
SetParametersResult = FAKE['rcl_interfaces/msg/SetParametersResult']

_BOOL, _STRING = (Nodetype.BASE, ('bool', 0)), (Nodetype.BASE, ('string', 0))


def _service(name, request_fields):
    return type(name, (), {
        'Request': _strict_class(f'{name}_Request', request_fields),
        'Response': _strict_class(f'{name}_Response',
                                  [('success', _BOOL), ('message', _STRING)]),
    })


SRV = types.SimpleNamespace(Trigger=_service('Trigger', []),
                            SetBool=_service('SetBool', [('data', _BOOL)]))


def rclpy_msg(msg):
    """Return the rclpy-like copy of a rosbags message (what a subscription delivers)."""
    return ra.to_rclpy(msg, FAKE)


def cdr(msg):
    """Return the CDR bytes of an rclpy-like message of ``typename`` (the comparison truth)."""
    name = next(n for n, cls in FAKE.items() if type(msg) is cls)
    return rm.serialize(ra.to_rosbags(msg, name))


# ------------------------------------------------------------------ rclpy-like parameters, node
class ParameterType(IntEnum):
    """rclpy.parameter.Parameter.Type: the rcl_interfaces/ParameterType ids."""

    NOT_SET = 0
    BOOL = 1
    INTEGER = 2
    DOUBLE = 3
    STRING = 4
    BYTE_ARRAY = 5
    BOOL_ARRAY = 6
    INTEGER_ARRAY = 7
    DOUBLE_ARRAY = 8
    STRING_ARRAY = 9

    @classmethod
    def from_parameter_value(cls, value):
        """Infer the type as rclpy does (bool before int; an empty list is a byte array)."""
        if value is None:
            return cls.NOT_SET
        for typ, kind in ((bool, cls.BOOL), (int, cls.INTEGER), (float, cls.DOUBLE),
                          (str, cls.STRING)):
            if isinstance(value, typ):
                return kind
        if isinstance(value, (list, tuple, array)):
            for typ, kind in ((bytes, cls.BYTE_ARRAY), (bool, cls.BOOL_ARRAY),
                              (int, cls.INTEGER_ARRAY), (float, cls.DOUBLE_ARRAY),
                              (str, cls.STRING_ARRAY)):
                if all(isinstance(v, typ) for v in value):
                    return kind
        raise TypeError(f'The given value is not one of the allowed types {value!r}')


class Parameter:
    """rclpy.parameter.Parameter: name, type_ and value."""

    Type = ParameterType

    def __init__(self, name, type_=None, value=None):
        self.name = name
        self.type_ = ParameterType.from_parameter_value(value) if type_ is None else type_
        self.value = value


class FakeQoS:
    """A QoS profile (only compared by identity)."""

    def __init__(self, depth, reliability):
        self.depth, self.reliability = depth, reliability


SENSOR_QOS = FakeQoS(5, 'best_effort')


class FakeLogger:
    """Record log calls like rclpy's RcutilsLogger."""

    def __init__(self):
        self.records = []

    def __getattr__(self, level):
        if level not in ('debug', 'info', 'warning', 'warn', 'error', 'fatal'):
            raise AttributeError(level)
        return lambda text, **kwargs: self.records.append((level, text))

    def text(self, level):
        return '\n'.join(t for lv, t in self.records if lv == level)


class FakeClock:
    """The node clock; the test sets ``ns`` (simulation time)."""

    def __init__(self):
        self.ns = 0

    def now(self):
        return types.SimpleNamespace(nanoseconds=self.ns)


def _typename(cls):
    return next(n for n, c in FAKE.items() if c is cls)


class FakePublisher:
    """Keep what is published; refuse other message classes like rclpy; bytes are CDR."""

    def __init__(self, msg_type, topic, qos):
        self.msg_type, self.topic, self.qos, self.sent = msg_type, topic, qos, []
        self.raw = 0

    def publish(self, msg):
        if isinstance(msg, bytes):  # rclpy's publish_raw: the subscribers get these bytes
            self.raw += 1
            msg = rclpy_msg(rm.deserialize(msg, _typename(self.msg_type)))
        if not isinstance(msg, self.msg_type):  # rclpy's Publisher.publish does the same
            raise TypeError(f'Expected {self.msg_type.__name__}, got {type(msg).__name__}')
        self.sent.append(msg)


class InvalidParameterError(Exception):
    """rclpy's InvalidParameterTypeException / InvalidParameterValueException."""


class FakeNode:
    """Record what a node creates; parameters follow rclpy's rules (see the module docstring)."""

    overrides: dict = {}

    def __init__(self, node_name, **kwargs):
        self.fake_name = node_name
        self.fake_parameters, self.fake_descriptors, self.fake_on_set = {}, {}, []
        self.fake_pubs, self.fake_subs, self.fake_services, self.fake_timers = {}, {}, {}, []
        self.fake_clock, self.fake_logger, self.fake_destroyed = FakeClock(), FakeLogger(), False

    # -- parameters
    def declare_parameter(self, name, value=None, descriptor=None, ignore_override=False):
        if not isinstance(descriptor, FAKE['rcl_interfaces/msg/ParameterDescriptor']):
            raise TypeError(f'{descriptor!r} is not a ParameterDescriptor')
        if name in self.fake_parameters:
            raise InvalidParameterError(f'parameter {name} already declared')
        if isinstance(value, ParameterType):
            descriptor.type, value = int(value), None
        else:
            descriptor.type = int(ParameterType.from_parameter_value(value))
        if not ignore_override and name in self.overrides:
            value = self.overrides[name]
        param = Parameter(name, value=value)
        result = self._apply_descriptor(param, descriptor, check_read_only=False)
        for callback in self.fake_on_set if result.successful else ():
            result = callback([param])
            if not result.successful:
                break
        if not result.successful:
            raise InvalidParameterError(result.reason)
        self.fake_parameters[name], self.fake_descriptors[name] = param, descriptor
        return param

    def get_parameter(self, name):
        param = self.fake_parameters[name]  # KeyError: ParameterNotDeclaredException
        if param.type_ == ParameterType.NOT_SET and not self.fake_descriptors[name].dynamic_typing:
            raise InvalidParameterError(f'parameter {name} is not initialized')
        return param

    def add_on_set_parameters_callback(self, callback):
        self.fake_on_set.insert(0, callback)

    def set_parameters(self, parameter_list):
        return [self.set_parameters_atomically([p]) for p in parameter_list]

    def set_parameters_atomically(self, parameter_list):
        undeclared = [p.name for p in parameter_list if p.name not in self.fake_parameters]
        if undeclared:
            raise InvalidParameterError(f'not declared: {undeclared}')
        for p in parameter_list:
            result = self._apply_descriptor(p, self.fake_descriptors[p.name], True)
            if not result.successful:
                return result
        for callback in self.fake_on_set:
            result = callback(parameter_list)
            if not result.successful:
                return result
        for p in parameter_list:
            self.fake_parameters[p.name] = p
        return SetParametersResult(successful=True)

    @staticmethod
    def _apply_descriptor(param, descriptor, check_read_only):
        def refuse(reason):
            return SetParametersResult(successful=False, reason=reason)

        if check_read_only and descriptor.read_only:
            return refuse(f'Trying to set a read-only parameter: {param.name}.')
        if param.type_ != ParameterType.NOT_SET and param.type_ != descriptor.type:
            return refuse(f"Wrong parameter type, expected '{ParameterType(descriptor.type)}' "
                          f"got '{param.type_}'")
        ranges = {ParameterType.INTEGER: descriptor.integer_range,
                  ParameterType.DOUBLE: descriptor.floating_point_range}.get(param.type_)
        if ranges:
            lo, hi = sorted((ranges[0].from_value, ranges[0].to_value))
            edge = any(math.isclose(param.value, b, rel_tol=1e-6) for b in (lo, hi))
            if not edge and not lo < param.value < hi:
                return refuse(f'Parameter {param.name} out of range. Min: {lo}, Max: {hi}, '
                              f'value: {param.value}')
        return SetParametersResult(successful=True)

    # -- entities
    @staticmethod
    def _qos(qos):
        if not isinstance(qos, FakeQoS) and not (isinstance(qos, int) and qos >= 0):
            raise TypeError(f'Expected QoSProfile or int, but received {type(qos)!r}')
        return qos

    def create_publisher(self, msg_type, topic, qos_profile, *, callback_group=None):
        assert msg_type in FAKE.values() and topic not in self.fake_pubs
        self.fake_pubs[topic] = FakePublisher(msg_type, topic, self._qos(qos_profile))
        return self.fake_pubs[topic]

    def create_subscription(self, msg_type, topic, callback, qos_profile, *,
                            callback_group=None, raw=False):
        assert msg_type in FAKE.values() and topic not in self.fake_subs
        self.fake_subs[topic] = types.SimpleNamespace(
            msg_type=msg_type, callback=callback, qos=self._qos(qos_profile), raw=raw)
        return self.fake_subs[topic]

    def create_service(self, srv_type, srv_name, callback, *, qos_profile=None,
                       callback_group=None):
        name = f'/{self.fake_name}{srv_name[1:]}' if srv_name.startswith('~') else srv_name
        self.fake_services[name] = types.SimpleNamespace(srv_type=srv_type, callback=callback)
        return self.fake_services[name]

    def create_timer(self, timer_period_sec, callback, callback_group=None, clock=None,
                     autostart=True):
        timer = types.SimpleNamespace(period_ns=int(float(timer_period_sec) * 1e9),
                                      callback=callback)
        self.fake_timers.append(timer)
        return timer

    def get_clock(self):
        return self.fake_clock

    def get_logger(self):
        return self.fake_logger

    def get_name(self):
        return self.fake_name

    def destroy_node(self):
        self.fake_destroyed = True
        return True

    # -- what the executor does
    def deliver(self, topic, msg):
        sub = self.fake_subs[topic]
        assert isinstance(msg, sub.msg_type)
        if sub.raw:  # rclpy's raw subscription: the serialised message (CDR bytes)
            msg = rm.serialize(ra.to_rosbags(msg, _typename(sub.msg_type)))
        sub.callback(msg)

    def call(self, service, request):
        srv = self.fake_services[service]
        assert isinstance(request, srv.srv_type.Request)
        response = srv.callback(request, srv.srv_type.Response())
        if not isinstance(response, srv.srv_type.Response):  # rclpy's send_response refuses
            raise TypeError(f'service {service} returned {type(response).__name__}')
        return response

    def tick(self, now_ns):
        """Set the node clock to ``now_ns`` and fire its (only) timer."""
        self.fake_clock.ns = now_ns
        (timer,) = self.fake_timers
        timer.callback()

    def sent(self, topic):
        return self.fake_pubs[topic].sent


#: the ideal world's puma_sim parameters (no latency, effort = applied torque): the tests that
#: check message-by-message timing use it; the realistic defaults are tested on their own.
IDEAL_SIM = {k.split('.', 1)[1]: v for k, v in world_overrides('ideal').items()
             if k.startswith('puma_sim.')}


def node_base(**overrides):
    """Return a FakeNode class whose parameter overrides (a params file) are ``overrides``."""
    return type('Node', (FakeNode,), {'overrides': overrides})


class _FakePackage(types.ModuleType):
    """A fake ROS package module (``sensor_msgs``) holding ``msg``."""


@pytest.fixture
def ros(monkeypatch):
    """Install the fake message packages (``sensor_msgs.msg`` ...) and undo the log handlers."""
    for typename, cls in FAKE.items():
        pkg, kind, short = typename.split('/')
        parent = sys.modules.get(pkg) if isinstance(sys.modules.get(pkg), _FakePackage) \
            else _FakePackage(pkg)
        monkeypatch.setitem(sys.modules, pkg, parent)
        module = getattr(parent, kind, None) or types.ModuleType(f'{pkg}.{kind}')
        setattr(parent, kind, module)
        setattr(module, short, cls)
        monkeypatch.setitem(sys.modules, f'{pkg}.{kind}', module)
    loggers = [logging.getLogger(n) for n in ('inverse_dynamics_learner', 'sim_node')]
    saved = [(lg, list(lg.handlers), lg.level) for lg in loggers]
    yield
    for lg, handlers, level in saved:
        lg.handlers[:] = handlers
        lg.setLevel(level)


# ------------------------------------------------------------------ learner node
def joint_states(k0, k1, names=NAMES):
    """Return rosbags /joint_states for 1 ms steps k0..k1-1 (smooth motion, effort = torque)."""
    out = []
    w = np.arange(1, 7)
    for k in range(k0, k1):
        t = k * 1e-3
        q, qd = 0.3 * np.sin(w * t), 0.3 * w * np.cos(w * t)
        out.append(rm.joint_state(k * MS, names, q, qd, 2.0 * q + 0.5 * qd + 1.0))
    return out


def reference(k):
    """Return a rosbags /reference of two points at step k."""
    q = np.vstack([np.full(6, 0.01 * k), np.full(6, 0.01 * k + 0.1)])
    return rm.joint_trajectory(k * MS, NAMES, [0, 5 * MS], q, 0.5 * q, -q)


def make_learner(tmp_path, **overrides):
    params = dict(FAST, save_path=str(tmp_path / 'model.npz'), **overrides)
    return learner_node.make_node(node_base(**params), SENSOR_QOS, SRV, SetParametersResult,
                                  ParameterType)


def twin_of(node):
    """Build the learner component from the node's parameters with the ROS-free builders."""
    prior = learner_setup.urdf_prior(node.params, learner_setup.SOURCE_APRIORI_URDF)
    return learner_setup.build_learner_component(node.params, prior), prior


def drive(node, ticks, k0=0, twin=None):
    """
    Feed ``ticks`` learner periods (p joint states + a reference each); each ends with a tick.

    The joint states of steps k+1..k+p; the last one's stamp is the next multiple of the
    learner period, which makes the node tick at that time with everything queued.
    ``twin`` (a component) gets the same messages and updates at the same times; returns
    (next step index, the twin's outputs).
    """
    p = node.period_ns // MS
    outs = []
    for i in range(ticks):
        k = k0 + p * i
        states = joint_states(k + 1, k + p + 1)
        for msg in states[:-1]:
            node.deliver('/joint_states', rclpy_msg(msg))
        node.deliver('/reference', rclpy_msg(reference(k + p - 1)))
        node.deliver('/joint_states', rclpy_msg(states[-1]))  # stamp (k + p) ms: the tick
        if twin is not None:
            for msg in states:
                twin.receive('/joint_states', msg)
            twin.receive('/reference', reference(k + p - 1))
            outs += twin.update((k + p) * MS)
    return k0 + p * ticks, outs


def diag_values(msg):
    (status,) = msg.status
    return {kv.key: kv.value for kv in status.values}, status.level


def test_learner_node_declares_and_wires_what_the_docs_say(ros, tmp_path):
    node = make_learner(tmp_path, update_rate_hz=50.0)
    assert set(node.fake_parameters) == set(LEARNER_SCHEMA.specs)
    writable = {n for n, d in node.fake_descriptors.items() if not d.read_only}
    assert writable == set(learner_node.WRITABLE)
    assert node.get_parameter('update_rate_hz').value == 50.0      # the override won
    # no timer: the joint-state stamps drive the ticks
    assert not node.fake_timers and node.period_ns == 20 * MS == node.component.period_ns
    qos = node.fake_subs['/joint_states'].qos
    assert (qos.reliability, qos.depth) == ('best_effort', 100)  # sensor QoS, deeper
    assert node.fake_subs['/reference'].qos == 10
    assert node.fake_subs['/joint_states'].raw and node.fake_subs['/reference'].raw
    assert node.fake_subs['/joint_states'].msg_type is FAKE[rm.JOINT_STATE]
    assert set(node.fake_pubs) == {'/feedforward', '/learner/diagnostics'}
    assert {n: s.srv_type for n, s in node.fake_services.items()} == {
        '/learner/reset': SRV.Trigger, '/learner/save_model': SRV.Trigger,
        '/learner/set_learning': SRV.SetBool}
    assert len(node.fake_on_set) == 1
    assert 'at 50 Hz' in node.fake_logger.text('info')


def test_learner_node_publishes_exactly_what_the_component_predicts(ros, tmp_path):
    node = make_learner(tmp_path)
    twin, _ = twin_of(node)
    _, outs = drive(node, 30, twin=twin)
    ffs = node.sent('/feedforward')
    assert len(ffs) == 30 == node.fake_pubs['/feedforward'].raw  # sent as CDR bytes
    want = [m for topic, m in outs if topic == '/feedforward']
    assert [cdr(m) for m in ffs] == [rm.serialize(m) for m in want]
    assert node.component.samples_learned == twin.samples_learned >= 25
    # the published torque is the learner's prediction for the reference points
    ref = reference(299)
    parsed = rm.parse_joint_trajectory(ref, NAMES)
    tau, _ = node.component.learner.predict(parsed.positions, parsed.velocities,
                                            parsed.accelerations)
    got = np.array([list(p.effort) for p in ffs[-1].points])
    assert np.array_equal(got, np.asarray(tau))
    assert list(ffs[-1].points[1].positions) == ref.points[1].positions.tolist()
    values, level = diag_values(node.sent('/learner/diagnostics')[0])
    assert level == b'\x00' and values['samples_learned'] == '0'  # first tick, nothing yet


def _random_inputs(seed=1):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1, 1, (3, 5, 6))


def test_save_model_service_writes_a_model_that_loads_and_predicts_the_same(ros, tmp_path):
    node = make_learner(tmp_path)
    drive(node, 30)
    response = node.call('/learner/save_model', SRV.Trigger.Request())
    path = tmp_path / 'model.npz'
    assert response.success and response.message == str(path.resolve())
    _, prior = twin_of(node)                      # the node's prior, built independently
    loaded = model_io.load_learner(path, prior=prior)
    q, qd, qdd = _random_inputs()
    mean, std = node.component.learner.predict(q, qd, qdd)
    mean2, std2 = loaded.predict(q, qd, qdd)
    assert np.array_equal(mean, mean2) and np.array_equal(std, std2)
    # a directory that does not exist: the service says so, the old file stays
    before = path.read_bytes()
    result = node.set_parameters([Parameter('save_path', value=str(tmp_path / 'no' / 'm.npz'))])
    assert result[0].successful
    response = node.call('/learner/save_model', SRV.Trigger.Request())
    assert not response.success and response.message.startswith('not saved')
    assert path.read_bytes() == before


def test_save_model_writes_the_file_outside_the_lock_the_control_loop_waits_for(
        ros, tmp_path, monkeypatch):
    # In `graph` the plant thread takes node.lock for every tick: the snapshot (copies) is
    # taken under it, the slow part (compress, fsync) runs without it, and a tick that runs
    # while the file is being written does not change what is written.
    node = make_learner(tmp_path)
    k, _ = drive(node, 30)
    seen = {}
    original = model_io.write_model

    def writing(arrays, path):
        seen['locked'] = node.lock.locked()
        drive(node, 5, k0=k)  # the loop goes on during the write
        return original(arrays, path)

    monkeypatch.setattr(model_io, 'write_model', writing)
    expected = model_io.model_snapshot(node.component.learner)
    assert node.call('/learner/save_model', SRV.Trigger.Request()).success
    assert seen == {'locked': False}
    with np.load(tmp_path / 'model.npz', allow_pickle=False) as z:
        assert sorted(z.files) == sorted(expected)
        for name in z.files:
            assert np.array_equal(z[name], expected[name]), name
    assert node.component.learner.n_observed > int(expected['gp_counters'][0])


def test_set_learning_and_reset_services(ros, tmp_path):
    # without the std guard: the random probes are far from the 25 samples, where the guard
    # (rightly) leaves the prior alone and nothing learned would show
    node = make_learner(tmp_path, **{'sogp.std_guard': 0.0})
    k = drive(node, 20)[0]
    learned = node.component.samples_learned
    q, qd, qdd = _random_inputs()
    mean = node.component.learner.predict(q, qd, qdd)[0]
    response = node.call('/learner/set_learning', SRV.SetBool.Request(data=False))
    assert response.success and response.message == 'learning off'
    n_ff = len(node.sent('/feedforward'))
    k = drive(node, 5, k)[0]
    assert node.component.samples_learned == learned              # nothing learned ...
    assert len(node.sent('/feedforward')) == n_ff + 5             # ... but still predicting
    assert np.array_equal(node.component.learner.predict(q, qd, qdd)[0], mean)
    assert node.call('/learner/set_learning', SRV.SetBool.Request(data=True)).message \
        == 'learning on'
    drive(node, 5, k)
    assert node.component.samples_learned == learned + 5
    fresh, _ = twin_of(node)
    fresh_mean = fresh.learner.predict(q, qd, qdd)[0]
    assert not np.allclose(node.component.learner.predict(q, qd, qdd)[0], fresh_mean)
    response = node.call('/learner/reset', SRV.Trigger.Request())
    assert response.success and response.message == 'learned model cleared'
    assert node.component.samples_learned == 0
    assert np.allclose(node.component.learner.predict(q, qd, qdd)[0], fresh_mean,
                       rtol=0, atol=1e-9)                           # back to the prior


def test_parameter_changes_are_applied_or_refused_whole(ros, tmp_path):
    node = make_learner(tmp_path)
    k = drive(node, 15)[0]
    learned = node.component.samples_learned
    (result,) = node.set_parameters([Parameter('learning_enabled', value=False)])
    assert result.successful and not node.component.learning_enabled
    assert node.get_parameter('learning_enabled').value is False
    k = drive(node, 5, k)[0]
    assert node.component.samples_learned == learned
    new_path = tmp_path / 'other.npz'
    assert node.set_parameters([Parameter('save_path', value=str(new_path))])[0].successful
    assert node.params['save_path'] == str(new_path)
    assert node.call('/learner/save_model', SRV.Trigger.Request()).success
    assert new_path.is_file()
    refused = [
        [Parameter('learning_enabled', value='yes')],           # wrong type: rclpy refuses
        [Parameter('update_rate_hz', value=50.0)],              # read-only: rclpy refuses
        [Parameter('save_path', value='')],                     # the node refuses
        [Parameter('learning_enabled', value=True), Parameter('save_path', value='')],
    ]
    reasons = []
    for params in refused:
        result = node.set_parameters_atomically(params)
        assert not result.successful
        reasons.append(result.reason)
    assert 'Wrong parameter type' in reasons[0] and 'read-only' in reasons[1]
    assert 'learner.save_path' in reasons[2] and 'learner.save_path' in reasons[3]
    # nothing of a refused change is applied, not even the valid half of the atomic one
    assert not node.component.learning_enabled and node.params['save_path'] == str(new_path)
    assert node.get_parameter('learning_enabled').value is False
    assert node.period_ns == 10 * MS
    assert node.set_parameters([Parameter('learning_enabled', value=True)])[0].successful
    drive(node, 5, k)
    assert node.component.samples_learned == learned + 5


def test_malformed_messages_are_counted_in_the_published_diagnostics(ros, tmp_path):
    node = make_learner(tmp_path)
    k = drive(node, 5)[0]
    short = rclpy_msg(joint_states(k, k + 1)[0])
    short.position = array('d', [0.0] * 5)
    with_nan = rclpy_msg(joint_states(k + 1, k + 2)[0])
    with_nan.velocity[3] = math.nan
    renamed = rclpy_msg(reference(k))
    renamed.joint_names = NAMES[::-1][:5]
    node.deliver('/joint_states', short)
    node.deliver('/joint_states', with_nan)
    node.deliver('/reference', renamed)
    n_ff = len(node.sent('/feedforward'))
    # a good joint state > 1 s later: a tick, with the diagnostics due
    node.deliver('/joint_states', rclpy_msg(joint_states(2_000, 2_001)[0]))
    assert len(node.sent('/feedforward')) == n_ff  # the bad reference was not answered
    values, level = diag_values(node.sent('/learner/diagnostics')[-1])
    assert level == b'\x01' and values['rejected_total'] == '3'
    assert values['rejected//joint_states:length'] == '1'
    assert values['rejected//joint_states:nonfinite'] == '1'
    assert sum(int(v) for key, v in values.items() if key.startswith('rejected//reference')) == 1
    assert 'rejected /joint_states message (length)' in node.fake_logger.text('warning')


@pytest.mark.parametrize('overrides, text', [
    ({'update_rate_hz': -5.0}, 'learner.update_rate_hz'),   # outside the descriptor's range
    ({'update_rate_hz': 5}, 'learner.update_rate_hz'),      # an int for a double
    ({'sogp.kernel': 'rbf'}, 'learner.sogp.kernel'),        # read back and validated
    ({'joint_names': NAMES[::-1]}, 'learner.joint_names'),  # not the URDF's joints
])
def test_learner_node_refuses_bad_parameters(ros, tmp_path, overrides, text):
    with pytest.raises(ValueError, match=text.replace('.', r'\.')):
        make_learner(tmp_path, **overrides)


# ------------------------------------------------------------------ controller node
def make_controller(**overrides):
    return controller_node.make_node(node_base(**overrides), SENSOR_QOS, ParameterType)


def twin_controller(node):
    """Return the node's controller component and fallback, from the ROS-free builders."""
    twin = node_setup.build_controller_component(node.params)
    return twin, FeedforwardFallback(twin, controller_a_priori_model(node.params))


def test_controller_node_publishes_reference_and_commands_like_its_component(ros):
    node = make_controller()
    qos = node.fake_subs['/joint_states'].qos
    assert (qos.reliability, qos.depth) == ('best_effort', 20)  # sensor QoS, deeper
    assert node.fake_subs['/joint_states'].raw and node.fake_subs['/feedforward'].raw
    assert set(node.fake_pubs) == {'/reference', '/effort_controller/commands'}
    assert not node.fake_timers  # driven by /joint_states, no timer, no /clock
    twin, fallback = twin_controller(node)
    plant = node_setup.build_plant_component({**PUMA_SIM_SCHEMA.defaults(), **IDEAL_SIM},
                                             node.params)
    expected = {'/reference': [], '/effort_controller/commands': []}
    for k in range(25):
        (_, js), _clock = plant.update(k * MS)
        node.deliver('/joint_states', rclpy_msg(js))  # runs the control step at its stamp
        twin.receive('/joint_states', js)
        fallback.before_update(k * MS)
        for topic, msg in twin.update(k * MS):
            expected[topic].append(msg)
            if topic == '/reference':           # answer like the learner: constant torque
                ff = rm.parse_joint_trajectory(msg, NAMES, require=('positions',))
                answer = rm.joint_trajectory(
                    ff.stamp_ns, NAMES, ff.times_from_start_ns, ff.positions,
                    efforts=np.full_like(ff.positions, 0.25))
                node.deliver('/feedforward', rclpy_msg(answer))
                twin.receive('/feedforward', answer)
                fallback.observe(answer)
            else:
                plant.receive('/effort_controller/commands', msg)
    for topic, msgs in expected.items():
        assert [cdr(m) for m in node.sent(topic)] == [rm.serialize(m) for m in msgs]
    assert len(node.sent('/reference')) == 3 and len(node.sent('/effort_controller/commands')) \
        == 25
    assert node.fake_pubs['/effort_controller/commands'].raw == 25  # sent as CDR bytes
    # only t = 0 lacks learned feedforward (the answer to the first reference arrives after
    # it): the model stood in for it, then the learned torque took over
    assert (node.fallback.switches_to_model, node.fallback.switches_to_learner) == (1, 1)
    assert node.component.feedforward_missing == twin.feedforward_missing == 0
    assert np.array_equal(np.array(node.sent('/effort_controller/commands')[-1].data),
                          twin.last_tau)


def _state_at(stamp_ns):
    return rm.joint_state(stamp_ns, NAMES, np.full(6, 1e-9 * stamp_ns), np.zeros(6),
                          np.zeros(6))


def test_controller_node_catches_up_missed_grid_points_in_order(ros):
    node = make_controller()
    twin, fallback = twin_controller(node)
    grid, want = [], []
    for stamp, first, last in ((0, 0, 0), (5 * MS + 300_000, 1, 5), (5 * MS + 900_000, 1, 0),
                               (1000 * MS, 1000 - controller_node.MAX_CATCH_UP + 1, 1000)):
        before = len(node.sent('/effort_controller/commands'))
        node.deliver('/joint_states', rclpy_msg(_state_at(stamp)))
        twin.receive('/joint_states', _state_at(stamp))
        assert len(node.sent('/effort_controller/commands')) - before == max(last - first + 1, 0)
        for k in range(first, last + 1):
            fallback.before_update(k * MS)
            want += [m for topic, m in twin.update(k * MS)
                     if topic == '/effort_controller/commands']
        grid += list(range(first, last + 1))
    got = node.sent('/effort_controller/commands')
    assert [cdr(m) for m in got] == [rm.serialize(m) for m in want]
    stamps = [rm.time_to_ns(ra.to_rosbags(m, rm.JOINT_TRAJECTORY).header.stamp)
              for m in node.sent('/reference')]
    assert stamps == [k * MS for k in grid if k % 10 == 0]   # no reference skipped or repeated
    # a rejected joint state (stamp not increasing) does not move the control time
    node.deliver('/joint_states', rclpy_msg(_state_at(999 * MS)))
    assert len(node.sent('/effort_controller/commands')) == len(want)


def test_controller_node_survives_a_non_finite_torque_and_sends_nothing(ros):
    node = make_controller()
    node.component.kp[0] = np.inf          # e.g. an overflow in the control law
    node.deliver('/joint_states', rclpy_msg(_state_at(0)))
    assert node.sent('/effort_controller/commands') == []
    assert 'no command at t = 0.000 s' in node.fake_logger.text('error')
    node.component.kp[0] = 1.0
    node.deliver('/joint_states', rclpy_msg(_state_at(1 * MS)))
    assert len(node.sent('/effort_controller/commands')) == 1


def test_controller_node_refuses_bad_parameters(ros):
    with pytest.raises(ValueError, match=r'controller\.kp'):
        make_controller(kp=[1.0, 2.0])
    with pytest.raises(ValueError, match=r'controller\.control'):
        make_controller(control='lqr')


# ------------------------------------------------------------------ puma_sim node
class GatedLoop(node_setup.DeadlineLoop):
    """The real DeadlineLoop on a fake clock whose ``sleep`` waits for the test's permit."""

    def __init__(self, period, step):
        self.fake_now = 100.0
        self.permits = threading.Semaphore(0)
        self._stop = threading.Event().is_set
        super().__init__(period, step, clock=lambda: self.fake_now, sleep=self._sleep)

    def run(self, should_stop):
        self._stop = should_stop
        super().run(should_stop)

    def _sleep(self, seconds):
        self.fake_now += seconds
        while not self._stop():
            if self.permits.acquire(timeout=0.005):
                return

    def advance(self, n=1):
        """Let the loop thread run ``n`` more steps, one at a time; wait until they are done."""
        for _ in range(n):
            target = self.steps + 1
            self.permits.release()
            deadline = time.monotonic() + 5.0
            while self.steps < target:
                assert time.monotonic() < deadline, 'the plant loop thread is stuck'
                time.sleep(1e-4)


def make_sim(monkeypatch, loop=GatedLoop, **overrides):
    monkeypatch.setattr(node_setup, 'DeadlineLoop', loop)
    return puma_sim_node.make_node(node_base(**overrides), SENSOR_QOS, ParameterType)


def command(tau):
    return rclpy_msg(rm.float64_multiarray(np.asarray(tau, dtype=float)))


def test_puma_sim_node_steps_in_its_thread_and_applies_commands(ros, monkeypatch):
    node = make_sim(monkeypatch, command_timeout=0.02, **IDEAL_SIM)
    try:
        assert node.fake_pubs['/joint_states'].qos is node.fake_pubs['/clock'].qos is SENSOR_QOS
        assert node.fake_subs['/effort_controller/commands'].qos == 10
        assert node.thread.is_alive() and node.loop.period == 1e-3
        twin = node_setup.build_plant_component(node.params)
        deadline = time.monotonic() + 5.0
        while node.loop.steps < 1:                  # the thread runs step 0 at once
            assert time.monotonic() < deadline
            time.sleep(1e-4)
        expected = list(twin.update(0))
        tau = np.linspace(-3.0, 3.0, 6)
        for msg in (command(tau), command(np.ones(5))):   # the short one is rejected
            node.deliver('/effort_controller/commands', msg)
            twin.receive('/effort_controller/commands', ra.to_rosbags(
                msg, 'std_msgs/msg/Float64MultiArray'))
        for k in range(1, 41):
            node.loop.advance()
            expected += twin.update(k * MS)
        states = node.sent('/joint_states')
        assert len(states) == len(node.sent('/clock')) == 41 == node.loop.steps
        assert [cdr(m) for m in states] == [rm.serialize(m) for t, m in expected
                                            if t == '/joint_states']
        clocks = [rm.serialize(m) for t, m in expected if t == '/clock']
        assert [cdr(m) for m in node.sent('/clock')] == clocks
        assert [m.clock.nanosec for m in node.sent('/clock')] == [k * MS for k in range(41)]
        efforts = np.array([list(m.effort) for m in states])
        assert np.array_equal(efforts[0], np.zeros(6))
        assert np.allclose(efforts[1:21], tau, rtol=0, atol=1e-12)   # the command, applied
        assert np.array_equal(efforts[21:], np.zeros((20, 6)))       # then the 20 ms timeout
        assert node.plant.rejected['length'] == 1
        assert 'no command for' in node.fake_logger.text('warning')
        assert node.loop.overruns == 0
    finally:
        node.destroy_node()
    assert not node.thread.is_alive() and node.fake_destroyed
    assert 'stopped after 41 steps, 0 overruns' in node.fake_logger.text('info')


def test_puma_sim_node_real_time_loop_runs_and_stops_cleanly(ros, monkeypatch):
    node = make_sim(monkeypatch, loop=node_setup.DeadlineLoop)
    try:
        time.sleep(0.1)
    finally:
        node.destroy_node()
    assert not node.thread.is_alive()
    steps = node.loop.steps
    assert 20 <= steps <= 200                       # ~100 at 1 kHz, generous for CI
    stamps = [m.clock.sec * 10**9 + m.clock.nanosec for m in node.sent('/clock')]
    assert stamps == [k * MS for k in range(steps)]
    # the default 1 ms measurement latency: the state of t is sent at t + 1 ms, so the first
    # step sends none and every message's stamp is one step behind the clock
    js = node.sent('/joint_states')
    assert len(js) == steps - 1
    assert [m.header.stamp.nanosec for m in js] == [k * MS for k in range(steps - 1)]
    time.sleep(0.01)
    assert node.loop.steps == steps                 # nothing runs after destroy_node


def test_puma_sim_node_refuses_bad_parameters(ros, monkeypatch):
    with pytest.raises(ValueError, match=r'puma_sim\.rate_hz'):
        make_sim(monkeypatch, rate_hz=0.0)


# ------------------------------------------------------------------ main() with a fake rclpy
def _parse_ros_args(args):
    overrides = {}
    it = iter(args or [])
    for arg in it:
        if arg == '-p':
            key, text = next(it).split(':=')
            value = {'true': True, 'false': False}.get(text, text)
            for cast in (int, float):
                try:
                    value = cast(text)
                    break
                except ValueError:
                    pass
            overrides[key] = value
    return overrides


@pytest.fixture
def fake_rclpy(ros, monkeypatch):
    """Install a fake ``rclpy`` whose ``spin`` fires the node's timer a few times, then ^C."""
    state = types.SimpleNamespace(overrides={}, spun=None, shutdown=0, fatal=FakeLogger())

    class Node(FakeNode):
        """rclpy.node.Node: takes its overrides from the command line given to init."""

        def __init__(self, name, **kwargs):
            super().__init__(name, **kwargs)
            self.overrides = state.overrides

    def spin(node):
        state.spun = node
        for k in range(3):
            if node.fake_timers:
                node.tick(k * 10 * MS)
        if '/joint_states' in node.fake_subs:  # the learner and the controller follow these
            for msg in joint_states(1, 31):
                node.deliver('/joint_states', rclpy_msg(msg))
        time.sleep(0.02)
        raise KeyboardInterrupt

    class SingleThreadedExecutor:
        """rclpy.executors.SingleThreadedExecutor: spins its (here: one) node like ``spin``."""

        def __init__(self):
            self.nodes = []

        def add_node(self, node):
            self.nodes.append(node)

        def spin(self):
            (node,) = self.nodes
            spin(node)

        def shutdown(self, timeout_sec=None):
            pass

    def init(args=None):
        state.overrides = _parse_ros_args(args)

    def try_shutdown():
        state.shutdown += 1

    modules = {
        'rclpy': {'init': init, 'spin': spin, 'try_shutdown': try_shutdown},
        'rclpy.node': {'Node': Node},
        'rclpy.qos': {'qos_profile_sensor_data': SENSOR_QOS},
        'rclpy.parameter': {'Parameter': Parameter},
        'rclpy.executors': {'ExternalShutdownException': type('Ext', (Exception,), {}),
                            'SingleThreadedExecutor': SingleThreadedExecutor},
        'rclpy.logging': {'get_logger': lambda name: state.fatal},
        'std_srvs': {}, 'std_srvs.srv': vars(SRV),
    }
    for name, attrs in modules.items():
        module = types.ModuleType(name)
        vars(module).update(attrs)
        monkeypatch.setitem(sys.modules, name, module)
        if '.' in name:
            parent, child = name.split('.')
            setattr(sys.modules[parent], child, module)
    return state


@pytest.mark.parametrize('module, args, bad', [
    (learner_node, ['-p', 'sogp.adapt_hyperparameters:=false'], 'update_rate_hz:=-5.0'),
    (controller_node, [], 'rate_hz:=0.0'),
    (puma_sim_node, [], 'substeps:=0'),
])
def test_main_spins_then_shuts_down_and_exits_1_on_bad_parameters(
        fake_rclpy, tmp_path, monkeypatch, module, args, bad):
    monkeypatch.chdir(tmp_path)
    assert module.main(['--ros-args'] + args) == 0
    node = fake_rclpy.spun
    assert node.fake_destroyed and fake_rclpy.shutdown == 1
    if module is puma_sim_node:
        assert not node.thread.is_alive() and node.loop.steps > 0
    else:
        assert node.fake_pubs and any(p.sent for p in node.fake_pubs.values())
    fake_rclpy.spun = None
    assert module.main(['--ros-args', '-p', bad]) == 1
    assert fake_rclpy.spun is None and fake_rclpy.shutdown == 2
    assert 'cannot start' in fake_rclpy.fatal.text('fatal')
    assert bad.split(':=')[0] in fake_rclpy.fatal.text('fatal')


def test_schemas_match_the_nodes_under_test():
    """The parameters these tests override exist (a renamed key would make a test vacuous)."""
    for key in list(FAST) + ['save_path', 'learning_enabled', 'update_rate_hz', 'sogp.kernel']:
        assert key in LEARNER_SCHEMA
    assert {'kp', 'control', 'rate_hz'} <= set(CONTROLLER_SCHEMA.specs)
    assert {'command_timeout', 'rate_hz', 'substeps'} <= set(PUMA_SIM_SCHEMA.specs)


# ------------------------------------------------------------------ the one-process graph
class _ControllerWithFallback:
    """The controller component behind its FeedforwardFallback, for the runner (the twin)."""

    def __init__(self, component, fallback):
        self.component, self.fallback = component, fallback
        self.inputs, self.outputs = component.inputs, component.outputs
        self.period_ns = component.period_ns

    def receive(self, topic, msg):
        self.component.receive(topic, msg)
        if topic == '/feedforward':
            self.fallback.observe(msg)

    def update(self, now_ns):
        self.fallback.before_update(now_ns)
        return self.component.update(now_ns)


class _ListRecorder:
    """Keep what the runner records, in order."""

    def __init__(self):
        self.messages = []

    def write(self, topic, msg, log_time_ns):
        self.messages.append((topic, msg))


def test_graph_publishes_what_the_runner_computes_in_one_process(ros, monkeypatch):
    """The graph's direct calls give the runner's messages, byte for byte, on every topic."""
    from sim_node import graph_node
    from sim_node.runner import Runner

    monkeypatch.setattr(node_setup, 'DeadlineLoop', GatedLoop)
    threads_before = threading.active_count()
    nodes = graph_node.build_graph(node_base(**FAST, **IDEAL_SIM), SENSOR_QOS, SRV,
                                   SetParametersResult, ParameterType)
    sim, learner, ctrl = nodes
    assert [n.fake_name for n in nodes] == ['puma_sim', 'learner', 'controller']
    assert not sim.fake_subs and not learner.fake_subs and not ctrl.fake_subs  # direct calls
    try:
        # everything on the plant thread: step 0 has run once the loop waits for its gate
        deadline = time.monotonic() + 10.0
        while sim.loop.steps < 1:
            assert time.monotonic() < deadline, 'the plant thread did not start'
            time.sleep(1e-4)
        sim.loop.advance(59)
        assert threading.active_count() <= threads_before + 1  # the plant thread only
    finally:
        for node in nodes:
            node.destroy_node()
    assert not sim.thread.is_alive() and all(n.fake_destroyed for n in nodes)
    # a component warning (the fallback's switch to the learner) is forwarded once, not by
    # each of the three nodes of the process
    switch = 'sim_node.feedforward_fallback: learned feedforward back'
    logged = [n.fake_logger.text('warning').count(switch) for n in nodes]
    assert sorted(logged) == [0, 0, 1], logged
    # the truth: the in-process runner with the same components (and the same fallback)
    twin_ctrl = node_setup.build_controller_component(ctrl.params)
    recorder = _ListRecorder()
    runner = Runner([node_setup.build_plant_component(sim.params),
                     _ControllerWithFallback(twin_ctrl, FeedforwardFallback(
                         twin_ctrl, controller_a_priori_model(ctrl.params))),
                     twin_of(learner)[0]], recorder=recorder)
    runner.run(60)
    sources = {'/joint_states': sim, '/clock': sim, '/effort_controller/commands': ctrl,
               '/reference': ctrl, '/feedforward': learner}
    for topic, node in sources.items():
        want = [rm.serialize(m) for t, m in recorder.messages if t == topic]
        assert [cdr(m) for m in node.sent(topic)] == want, topic
        assert node.fake_pubs[topic].raw == len(want) > 0  # all sent as CDR bytes
    assert learner.component.ticks == 6 and ctrl.fallback.switches_to_learner == 1
    assert 'stopped after 60 steps' in sim.fake_logger.text('info')


def test_graph_without_learner_takes_feedforward_from_the_topic(ros, monkeypatch):
    from sim_node import graph_node

    monkeypatch.setattr(node_setup, 'DeadlineLoop', GatedLoop)
    nodes = graph_node.build_graph(node_base(**IDEAL_SIM), SENSOR_QOS, SRV, SetParametersResult,
                                   ParameterType, with_learner=False)
    sim, ctrl = nodes
    try:
        assert [n.fake_name for n in nodes] == ['puma_sim', 'controller']
        assert set(ctrl.fake_subs) == {'/feedforward'} and not sim.fake_subs
        deadline = time.monotonic() + 5.0
        while sim.loop.steps < 1:
            assert time.monotonic() < deadline
            time.sleep(1e-4)
        (ref,) = ctrl.sent('/reference')
        parsed = rm.parse_joint_trajectory(ra.to_rosbags(ref, rm.JOINT_TRAJECTORY), NAMES)
        answer = rm.joint_trajectory(parsed.stamp_ns, NAMES, parsed.times_from_start_ns,
                                     parsed.positions, efforts=np.full_like(parsed.positions, 0.5))
        ctrl.deliver('/feedforward', rclpy_msg(answer))  # queued for the plant thread
        sim.loop.advance(3)
        assert ctrl.fallback.switches_to_learner == 1  # the learned torque arrived and is used
        # step 0 ran on the model; from step 1 the learned 0.5 N·m, ramped in from the model's
        # torque at step 0: at step 3 the difference is still (1 - 2 ms / ramp) of it
        left = 1 - 2 * MS / ctrl.fallback.ramp_ns
        want = 0.5 + (ctrl.fallback.model_torque(0) - 0.5) * left
        assert np.allclose(ctrl.component.last_tau_ff, want, rtol=0, atol=1e-9)
    finally:
        for node in nodes:
            node.destroy_node()
    assert not sim.thread.is_alive()
