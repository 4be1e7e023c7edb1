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
Convert messages between rclpy and the rosbags classes, and map a ParamSchema to ROS parameters.

The components (plant, controller, learner) speak the rosbags Jazzy message classes of
``ros_messages``; the rclpy nodes receive and publish rclpy's generated classes. Both follow the
same interface definitions, so the conversion walks the field definitions of the rosbags type
store and copies field by field, recursing into nested messages: numeric sequences become numpy
arrays (rosbags) or ``array.array`` (rclpy), strings stay strings. Nothing is validated here:
NaN, wrong lengths and bad stamps pass through unchanged, and the components reject and count
them, so the ROS graph and the in-process runner treat bad input alike.

Parameters: :func:`parameter_descriptor` turns a :class:`~.params.ParamSpec` into a
``rcl_interfaces/msg/ParameterDescriptor`` (type, description with unit and expected form,
numeric range, read_only), :func:`declare_parameters` declares a whole schema on a node and
:func:`read_parameters` reads the values back and validates them with the same rules as
``load_config`` (every problem reported together in one :class:`~.params.ConfigError`).

``pin_blas_threads`` limits the BLAS pools of a node process to one thread (the SOGP is 7×
slower on a busy machine with OpenBLAS's default pool), :func:`publish_while_ok` publishes
without a traceback during shutdown, and :func:`run_node` runs one node the Jazzy way.

The functions take duck-typed objects (anything with the message attributes; a node with
``declare_parameter``/``get_parameter``), so they are tested without ROS.

Example (inside a node)::

    types = import_message_types(['sensor_msgs/msg/JointState'])
    declare_parameters(node, LEARNER_SCHEMA, types)
    params = read_parameters(node, LEARNER_SCHEMA)        # ConfigError on a bad value
    msg = to_rosbags(rclpy_msg, 'sensor_msgs/msg/JointState')
    out = to_rclpy(rosbags_msg, types)
"""

from __future__ import annotations

from array import array
from collections.abc import Callable, Iterable, Mapping
from importlib import import_module
from math import ceil, floor, inf
import signal
import threading
from typing import Any

from inverse_dynamics_learner.params import ConfigError, ParamSchema, ParamSpec
from inverse_dynamics_learner.ros_messages import deserialize, serialize_cdr, TYPESTORE
import numpy as np
from rosbags.typesys.store import Nodetype

__all__ = [
    'ADAPTER_TYPES',
    'declare_parameters',
    'deeper',
    'import_message_types',
    'message_closure',
    'parameter_descriptor',
    'pin_blas_threads',
    'publish_while_ok',
    'read_parameters',
    'from_serialized',
    'serialized',
    'run_node',
    'to_rclpy',
    'to_rosbags',
]

#: numpy dtype and array.array typecode per ROS base type (numeric and bool).
_NUMERIC = {
    'float64': (np.float64, 'd'), 'float32': (np.float32, 'f'),
    'int8': (np.int8, 'b'), 'uint8': (np.uint8, 'B'), 'byte': (np.uint8, 'B'),
    'char': (np.uint8, 'B'), 'int16': (np.int16, 'h'), 'uint16': (np.uint16, 'H'),
    'int32': (np.int32, 'i'), 'uint32': (np.uint32, 'I'),
    'int64': (np.int64, 'q'), 'uint64': (np.uint64, 'Q'),
}
_FLOATS = ('float64', 'float32')
#: Schema types whose ROS parameter is declared with dynamic typing, so that an integer-valued
#: float in the params file (``110`` for ``110.0``, ``[90, 110]``) reaches the schema's coercion
#: as it does in ``invdyn``; rclpy's static typing would refuse it as an integer (array).
_INT_ACCEPTING = ('float', 'list[float]')
#: The environment variables that size the BLAS/OpenMP thread pools of child processes.
BLAS_THREAD_VARIABLES = ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS')
#: OpenBLAS's setter under the names of the numpy/scipy wheels (plain, 64-bit, scipy-openblas).
_OPENBLAS_SETTERS = ('openblas_set_num_threads', 'openblas_set_num_threads64_',
                     'scipy_openblas_set_num_threads64_', 'scipy_openblas_set_num_threads')
_INT64_MAX = 2**63 - 1

#: The message types the three nodes publish, subscribe or use for parameters.
ADAPTER_TYPES = (
    'sensor_msgs/msg/JointState', 'rosgraph_msgs/msg/Clock',
    'trajectory_msgs/msg/JointTrajectory', 'std_msgs/msg/Float64MultiArray',
    'diagnostic_msgs/msg/DiagnosticArray', 'rcl_interfaces/msg/ParameterDescriptor',
)


def _fields(typename: str) -> list[tuple[str, tuple[Any, Any]]]:
    try:
        return TYPESTORE.fielddefs[typename][1]
    except KeyError:
        raise ValueError(f'typename must be a ROS 2 Jazzy message type like '
                         f"'sensor_msgs/msg/JointState', got {typename!r}") from None


def message_closure(typenames: Iterable[str]) -> list[str]:
    """
    Return the given message types and every type nested in them, in dependency order.

    E.g. ``['trajectory_msgs/msg/JointTrajectory']`` gives the trajectory, its point, header,
    time and duration types: the classes :func:`to_rclpy` needs.
    """
    seen: dict[str, None] = {}

    def visit(name: str) -> None:
        if name in seen:
            return
        for _field, (nodetype, detail) in _fields(name):
            if nodetype == Nodetype.NAME:
                visit(detail)
            elif nodetype in (Nodetype.ARRAY, Nodetype.SEQUENCE) \
                    and detail[0][0] == Nodetype.NAME:
                visit(detail[0][1])
        seen[name] = None

    for name in typenames:
        visit(name)
    return list(seen)


def import_message_types(typenames: Iterable[str],
                         importer: Callable[[str], Any] = import_module,
                         ) -> dict[str, type]:
    """
    Import the rclpy classes of ``typenames`` and their nested types (lazily, in a node).

    ``'pkg/msg/Name'`` is looked up as ``importer('pkg.msg').Name``; a missing package raises
    ValueError naming the type.
    """
    out: dict[str, type] = {}
    for name in message_closure(typenames):
        pkg, kind, cls = name.split('/')
        try:
            out[name] = getattr(importer(f'{pkg}.{kind}'), cls)
        except (ImportError, AttributeError) as exc:
            raise ValueError(f'cannot import the ROS message class {name}: {exc}') from exc
    return out


# --------------------------------------------------------------------------------------------
# rclpy -> rosbags


def _base_to_rosbags(value: Any, base: str) -> Any:
    if base == 'string' or base == 'wstring':
        return str(value)
    if base == 'bool':
        return bool(value)
    if base in _FLOATS:
        return float(value)
    if isinstance(value, (bytes, bytearray)):  # rclpy 'byte' fields are bytes of length 1
        return int(value[0])
    return int(value)


def _field_to_rosbags(value: Any, nodetype: Any, detail: Any) -> Any:
    if nodetype == Nodetype.BASE:
        return _base_to_rosbags(value, detail[0])
    if nodetype == Nodetype.NAME:
        return to_rosbags(value, detail)
    (subtype, subdetail), _size = detail
    if subtype == Nodetype.NAME:
        return [to_rosbags(v, subdetail) for v in value]
    base = subdetail[0]
    if base in _NUMERIC:
        if base in ('byte', 'char') and value and isinstance(value[0], bytes):
            value = b''.join(value)
        if isinstance(value, (bytes, bytearray)):
            return np.frombuffer(bytes(value), dtype=np.uint8).copy()
        return np.array(value, dtype=_NUMERIC[base][0])
    if base == 'bool':
        return np.array(value, dtype=bool)
    return [str(v) for v in value]


def to_rosbags(msg: Any, typename: str) -> Any:
    """
    Copy an rclpy (or any attribute-compatible) message into the rosbags class of ``typename``.

    Every field of the interface definition is read with ``getattr`` (a missing field raises
    ValueError naming it); values are copied, never aliased.
    """
    kwargs = {}
    for name, (nodetype, detail) in _fields(typename):
        try:
            value = getattr(msg, name)
        except AttributeError:
            raise ValueError(f'msg must be a {typename} message: it has no field '
                             f'{name!r}') from None
        kwargs[name] = _field_to_rosbags(value, nodetype, detail)
    return TYPESTORE.types[typename](**kwargs)


# --------------------------------------------------------------------------------------------
# rosbags -> rclpy


def _base_to_rclpy(value: Any, base: str) -> Any:
    if base == 'string' or base == 'wstring':
        return str(value)
    if base == 'bool':
        return bool(value)
    if base in _FLOATS:
        return float(value)
    if base == 'byte':
        return bytes([int(value)])
    return int(value)


def _field_to_rclpy(value: Any, nodetype: Any, detail: Any, types: Mapping[str, type]) -> Any:
    if nodetype == Nodetype.BASE:
        return _base_to_rclpy(value, detail[0])
    if nodetype == Nodetype.NAME:
        return to_rclpy(value, types)
    (subtype, subdetail), _size = detail
    if subtype == Nodetype.NAME:
        return [to_rclpy(v, types) for v in value]
    base = subdetail[0]
    if base in _NUMERIC:
        dtype, code = _NUMERIC[base]
        arr = np.ascontiguousarray(value, dtype=dtype)
        if base == 'byte':
            return [bytes([b]) for b in arr.tolist()]
        if nodetype == Nodetype.ARRAY:  # rclpy holds fixed-size numeric arrays as numpy
            return arr.copy()
        return array(code, arr.tobytes())
    if base == 'bool':
        return [bool(v) for v in value]
    return [str(v) for v in value]


def to_rclpy(msg: Any, types: Mapping[str, type]) -> Any:
    """
    Copy a rosbags message into a new instance of its rclpy class from ``types``.

    ``types`` maps type names (``'std_msgs/msg/Header'``) to classes, e.g. from
    :func:`import_message_types`; it must hold the nested types too (ValueError otherwise).
    Numeric sequences are set as ``array.array`` (what rclpy stores), fixed arrays as numpy.
    """
    typename = getattr(msg, '__msgtype__', None)
    if typename is None:
        raise ValueError(f'msg must be a rosbags message object, got {type(msg).__name__}')
    try:
        cls = types[typename]
    except KeyError:
        raise ValueError(f'types has no class for {typename}; build it with '
                         f'import_message_types([{typename!r}])') from None
    out = cls()
    for name, (nodetype, detail) in _fields(typename):
        setattr(out, name, _field_to_rclpy(getattr(msg, name), nodetype, detail, types))
    return out


# --------------------------------------------------------------------------------------------
# parameters


def parameter_descriptor(spec: ParamSpec, read_only: bool = True) -> Any:
    """
    Return the ``rcl_interfaces/msg/ParameterDescriptor`` (rosbags class) of ``spec``.

    Type from ``spec.ros_type``; description with the unit; ``additional_constraints`` the
    expected form (e.g. 'a finite float, > 0'); a numeric constraint becomes a
    ``floating_point_range``/``integer_range`` (inclusive bounds, unbounded sides at ±inf or
    the int64 limits; open bounds are enforced by :func:`read_parameters`).
    """
    types = TYPESTORE.types
    unit = f' [{spec.unit}]' if spec.unit else ''
    lo, hi = spec.range
    float_range, int_range = [], []
    scalar = spec.type_name in ('int', 'float')
    if scalar and (lo is not None or hi is not None):
        if spec.type_name == 'float':
            float_range.append(types['rcl_interfaces/msg/FloatingPointRange'](
                from_value=-inf if lo is None else float(lo),
                to_value=inf if hi is None else float(hi), step=0.0))
        else:
            int_range.append(types['rcl_interfaces/msg/IntegerRange'](
                from_value=-_INT64_MAX - 1 if lo is None else ceil(lo),
                to_value=_INT64_MAX if hi is None else floor(hi), step=0))
    return types['rcl_interfaces/msg/ParameterDescriptor'](
        name=spec.name, type=spec.ros_type[1], description=spec.description + unit,
        additional_constraints=spec.expected(), read_only=bool(read_only),
        dynamic_typing=spec.type_name in _INT_ACCEPTING,
        floating_point_range=float_range, integer_range=int_range)


def declare_parameters(node: Any, schema: ParamSchema, types: Mapping[str, type],
                       writable: Iterable[str] = (),
                       parameter_type: Callable[[int], Any] | None = None) -> None:
    """
    Declare every parameter of ``schema`` on ``node`` with its default and descriptor.

    Parameters are read-only except those named in ``writable``. ``types`` must hold the rclpy
    ``rcl_interfaces/msg/ParameterDescriptor`` (and its range types). An empty-list default is
    declared by type (``parameter_type(type_id)``, rclpy's ``Parameter.Type``), since rclpy
    cannot infer it. A value from the params file or command line that rclpy refuses (wrong
    type, outside the range) raises :class:`ConfigError` naming ``node.key``.
    """
    writable = set(writable)
    unknown = writable - set(schema.specs)
    if unknown:
        raise ValueError(f'writable names unknown parameters {sorted(unknown)} of {schema.node}')
    errors = []
    for spec in schema:
        desc = to_rclpy(parameter_descriptor(spec, spec.name not in writable), types)
        value = spec.default
        if isinstance(value, list) and not value and parameter_type is not None:
            value = parameter_type(spec.ros_type[1])
        try:
            node.declare_parameter(spec.name, value, desc)
        except Exception as exc:  # rclpy's InvalidParameterTypeException and friends
            errors.append(f'{schema.node}.{spec.name}: expected {spec.expected()}'
                          f'{" [" + spec.unit + "]" if spec.unit else ""}: {exc}')
    if errors:
        raise ConfigError(errors, f'ROS parameters of {schema.node}')


def _python_value(value: Any) -> Any:
    """Turn rclpy parameter values (array.array, numpy, tuples) into plain Python values."""
    if isinstance(value, (str, bytes, bool, int, float)) or value is None:
        return value
    if isinstance(value, np.generic):
        return value.item()
    return [_python_value(v) for v in value]


def _get_parameter_value(node: Any, name: str) -> Any:
    """
    Return the value of parameter ``name``, or None when the params file left it unset.

    rcl's YAML parser turns an empty list (``key: []``) into an unset parameter; rclpy's
    ``get_parameter`` then raises ``ParameterUninitializedException`` for a statically typed
    one (and returns ``None`` for a dynamically typed one). Both become None here.
    """
    try:
        return node.get_parameter(name).value
    except Exception as exc:  # rclpy.exceptions.ParameterUninitializedException (not imported)
        if type(exc).__name__ == 'ParameterUninitializedException':
            return None
        raise


def read_parameters(node: Any, schema: ParamSchema) -> dict[str, Any]:
    """
    Read ``schema``'s parameters from ``node`` and validate them as ``load_config`` does.

    Returns {key: value}. Every problem (wrong type, NaN/Inf, outside the constraint, unset)
    is reported together in one :class:`ConfigError` naming ``node.key``. A list parameter
    written as ``[]`` in the params file (which rcl leaves unset) is the empty list, as in
    ``invdyn``; an unset scalar is an error.
    """
    values: dict[str, Any] = {}
    errors = []
    for spec in schema:
        raw = _python_value(_get_parameter_value(node, spec.name))
        where = f'{schema.node}.{spec.name}'
        if raw is None and spec.type_name.startswith('list'):
            raw = []
        elif raw is None:
            errors.append(f'{where}: expected {spec.expected()}, got an empty value '
                          "('[]' or nothing in the params file)")
            continue
        value, err = spec.coerce(raw, where)
        if err:
            errors.append(err)
        else:
            values[spec.name] = value
    if errors:
        raise ConfigError(errors, f'ROS parameters of {schema.node}')
    return values


def pin_blas_threads(n_threads: int = 1) -> list[str]:
    """
    Limit this process's BLAS thread pools to ``n_threads``; return the libraries changed.

    Sets ``OPENBLAS_NUM_THREADS``/``OMP_NUM_THREADS``/``MKL_NUM_THREADS`` (for child
    processes and libraries loaded later) and calls OpenBLAS's ``*set_num_threads`` in every
    OpenBLAS already mapped into the process (numpy's and scipy's wheels each bundle one), so
    it works after numpy was imported. Without ``/proc`` (not Linux) only the variables are set.
    """
    import ctypes
    import os

    if not isinstance(n_threads, int) or isinstance(n_threads, bool) or n_threads < 1:
        raise ValueError(f'n_threads must be an int >= 1, got {n_threads!r}')
    for var in BLAS_THREAD_VARIABLES:
        os.environ[var] = str(n_threads)
    try:
        with open('/proc/self/maps', encoding='utf-8') as maps:
            paths = sorted({line.split()[-1] for line in maps
                            if 'openblas' in line.lower() and line.split()[-1].startswith('/')})
    except OSError:
        return []
    changed = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for symbol in _OPENBLAS_SETTERS:
            setter = getattr(lib, symbol, None)
            if setter is not None:
                setter.argtypes, setter.restype = [ctypes.c_int], None
                setter(n_threads)
                changed.append(path)
                break
    return changed


def publish_while_ok(node: Any, publisher: Any, msg: Any) -> bool:
    """
    Publish ``msg``; return False, without raising, if the node's context has shut down.

    On Ctrl-C rclpy shuts the context down while a timer callback or the plant thread may
    still publish ("publisher's context is invalid"); that is the end of the run, not an
    error. A failure while the context is still valid is raised.
    """
    try:
        publisher.publish(msg)
        return True
    except Exception:
        context = getattr(node, 'context', None)
        if context is not None and not context.ok():
            return False
        raise


def deeper(qos: Any, depth: int) -> Any:
    """
    Return a copy of the QoS profile ``qos`` with history depth ``depth`` (``qos`` if it has none).

    The sensor-data profile keeps 5 messages: a subscriber that is busy for a few ms (a learner
    tick) would lose 1 kHz joint states that a deeper queue keeps.
    """
    import copy

    if not hasattr(qos, 'depth'):
        return qos
    out = copy.copy(qos)
    out.depth = int(depth)
    return out


def serialized(msg: Any) -> bytes:
    """
    Return the CDR bytes (with encapsulation header) of a rosbags message, as rmw sends them.

    An rclpy publisher publishes ``bytes`` as they are (``publish_raw``), so a node can send the
    components' rosbags messages without :func:`to_rclpy`'s field-by-field copy and rclpy's
    Python-to-C conversion; the fast CDR writers of ``ros_messages`` make it a few µs per
    1 kHz message. Subscribers (rclpy, C++, ``ros2 bag``) receive the same message.
    """
    typename = getattr(msg, '__msgtype__', None)
    if typename is None:
        raise ValueError(f'msg must be a rosbags message object, got {type(msg).__name__}')
    return bytes(serialize_cdr(msg, typename))


def from_serialized(data: bytes, typename: str) -> Any:
    """
    Deserialise the bytes of a raw rclpy subscription (``raw=True``) into the rosbags class.

    Undecodable bytes raise :class:`~.ros_messages.MessageError` (reason ``decode``), which the
    components count like any other malformed message.
    """
    return deserialize(data, typename)


def decode_or_count(node: Any, data: bytes, typename: str) -> Any:
    """
    Return :func:`from_serialized` of ``data``, or None after counting and logging a failure.

    A failure adds one to ``node.undecodable`` and logs a warning (throttled to one per 5 s)
    naming the type, so one bad publisher cannot stop a node's callback or flood its log.
    """
    try:
        return from_serialized(data, typename)
    except ValueError as err:
        node.undecodable += 1
        node.get_logger().warning(f'undecodable {typename}: {err}', throttle_duration_sec=5.0)
        return None


def run_node(name: str, build: Callable[[], Any], args: list[str] | None = None,
             startup_errors: tuple[type[BaseException], ...] = (ValueError,)) -> int:
    """
    Run one rclpy node (or several in one process) until shutdown; return the exit code.

    Pins the BLAS pools to one thread (:func:`pin_blas_threads`), then ``build()`` creates the
    node, or a list of nodes that share one executor (the one-process ``graph``; destroyed in
    that order), after ``rclpy.init(args)``. A params file that rcl refuses (e.g. a list mixing
    integers and floats) or a ``startup_errors`` exception (invalid parameters:
    ``ConfigError`` is a ValueError) is logged as fatal under ``name`` and gives 1; otherwise
    the node spins until Ctrl-C or an external shutdown, is destroyed and 0 is returned. An
    error raised by a callback while the context is shutting down (Ctrl-C during a timer) also
    ends the run with 0 and no traceback, and a second SIGINT during the clean-up is ignored.
    rclpy is imported here, lazily, so this module imports without ROS. SIGINT raises no
    KeyboardInterrupt while the node runs (rclpy's handler shuts it down), also during start-up.
    """
    pin_blas_threads(1)
    # Before rclpy.init, so that rclpy's own SIGINT handler (it shuts the contexts down and
    # wakes the executor) chains to this one instead of Python's KeyboardInterrupt: raised at
    # an arbitrary bytecode, that left half-built rclpy objects behind (a traceback from
    # ``Future.__del__`` at exit, seen on real Jazzy when Ctrl-C hit the executor making a task)
    previous_sigint = _sigint_without_exception()
    try:
        return _run_node(name, build, args, startup_errors)
    finally:
        _restore_sigint(previous_sigint)


def _run_node(name: str, build: Callable[[], Any], args: list[str] | None,
              startup_errors: tuple[type[BaseException], ...]) -> int:
    """`run_node` after the SIGINT handler is set."""
    import rclpy
    import rclpy.logging

    try:
        rclpy.init(args=args)
    except Exception as err:  # rclpy._rclpy_pybind11.RCLError: arguments or params file
        rclpy.logging.get_logger(name).fatal(
            f'cannot start: ROS 2 refused the arguments or the params file: {err}. '
            'A list must not mix integers and floats (write 110.0, not 110).')
        return 1
    try:
        built = build()
    except startup_errors as err:
        rclpy.logging.get_logger(name).fatal(f'cannot start: {err}')
        rclpy.try_shutdown()
        return 1
    except Exception:
        if rclpy.ok():
            raise
        return 0  # Ctrl-C during start-up: the context went away under the node being built
    nodes = list(built) if isinstance(built, (list, tuple)) else [built]
    try:
        _spin_until_shutdown(nodes)
    except KeyboardInterrupt:  # a further Ctrl-C right at the end of the clean-up
        pass
    return 0


def _spin_until_shutdown(nodes: list[Any]) -> None:
    """Spin ``nodes`` until Ctrl-C or shutdown, then destroy them and shut rclpy down."""
    import rclpy
    import rclpy.executors

    executor = rclpy.executors.SingleThreadedExecutor()
    for node in nodes:
        executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    except Exception:
        # A callback or the executor ran into the shutdown (Ctrl-C): rclpy's signal handler
        # shuts the context down from its own thread, so give it a moment to show.
        if not _context_ends(rclpy, 1.0):
            raise
    finally:
        # A terminal's Ctrl-C reaches every process of the group and `ros2 launch` forwards
        # another SIGINT: ignore it while cleaning up (launch escalates to SIGTERM if needed).
        previous = _ignore_sigint()
        try:
            for node in nodes:
                node.destroy_node()
            executor.shutdown(timeout_sec=1.0)
            rclpy.try_shutdown()
        finally:
            _restore_sigint(previous)


def _context_ends(rclpy: Any, timeout: float) -> bool:
    """Return whether ``rclpy.ok()`` turns false within ``timeout`` seconds."""
    import time

    deadline = time.monotonic() + timeout
    while rclpy.ok():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def _sigint_without_exception() -> Any:
    """
    Make SIGINT raise nothing in Python (main thread only); return the previous handler or None.

    rclpy's handler, installed by ``rclpy.init`` on top of this one, does the shutdown: the
    executor then ends with ``ExternalShutdownException`` at a defined point.
    """
    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGINT, _quiet_sigint)


def _quiet_sigint(signum: int, frame: Any) -> None:
    """SIGINT handler that only lets rclpy's shutdown (chained before it) take its course."""


def _ignore_sigint() -> Any:
    """Ignore SIGINT (main thread only); return the previous handler, or None."""
    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGINT, signal.SIG_IGN)


def _restore_sigint(previous: Any) -> None:
    if previous is not None:
        signal.signal(signal.SIGINT, previous)
