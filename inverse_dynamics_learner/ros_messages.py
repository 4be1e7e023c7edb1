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
Build, parse and (de)serialise ROS 2 Jazzy messages without ROS.

The message classes are the real ROS 2 Jazzy interface definitions from the maintained
``rosbags`` type store (``get_typestore(Stores.ROS2_JAZZY)``), not hand-retyped copies, so the
CDR bytes, the ``ros2msg`` schema text and the RIHS01 type hashes are those of the ROS 2 types.

Builders take numpy arrays (SI units: rad, rad/s, N·m; stamps in integer nanoseconds) and return
message objects; parsers validate a message and return numpy arrays in a caller-given joint
order, mapping joints **by name**. A malformed message raises :class:`MessageError` (a
``ValueError``) whose ``reason`` is a short machine-readable code, and nothing is returned
partially.

Importing this module installs a ``points`` data descriptor and a ``__getstate__`` on the
rosbags ``trajectory_msgs/msg/JointTrajectory`` class (shared by every rosbags store of the
process): a trajectory from :func:`joint_trajectory` makes its point objects only when
``points`` is first read (the parser and the CDR writer read its (K, n) arrays). Every other
JointTrajectory behaves as before; a built one reads, compares, copies and pickles as the
constructors' message, except that ``vars(msg)`` has no ``points`` until the field is read.

Example::

    msg = joint_state(1_000_000, ["joint_1", "joint_2"], q, qd, tau)
    data = serialize(msg)                      # CDR, little endian, with encapsulation header
    back = deserialize(data, JOINT_STATE)
    stamp_ns, q2, qd2, tau2 = parse_joint_state(back, ["joint_2", "joint_1"])
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from functools import cache, lru_cache
from math import isfinite as _isfinite
from operator import attrgetter
from operator import is_ as _is
from operator import lt as _lt
import struct
from typing import Any, NamedTuple

import numpy as np
from rosbags.typesys import get_typestore, Stores

__all__ = [
    'CLOCK',
    'DIAGNOSTIC_ARRAY',
    'FLOAT64_MULTIARRAY',
    'JOINT_STATE',
    'JOINT_TRAJECTORY',
    'KNOWN_TYPES',
    'TYPESTORE',
    'DiagnosticStatusData',
    'JointStateData',
    'JointTrajectoryData',
    'ParsedTrajectory',
    'MessageError',
    'cdr_serializer',
    'cdr_writers',
    'clock',
    'deserialize',
    'diagnostic_array',
    'float64_multiarray',
    'joint_state',
    'joint_trajectory',
    'msgdef',
    'ns_to_time',
    'parse_clock',
    'parse_diagnostic_array',
    'parse_float64_multiarray',
    'parse_joint_state',
    'parse_joint_trajectory',
    'serialize',
    'serialize_cdr',
    'time_to_ns',
    'type_hash',
]

#: The ROS 2 Jazzy type store shared by the whole package (classes, CDR codecs, definitions).
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)

JOINT_STATE = 'sensor_msgs/msg/JointState'
CLOCK = 'rosgraph_msgs/msg/Clock'
JOINT_TRAJECTORY = 'trajectory_msgs/msg/JointTrajectory'
FLOAT64_MULTIARRAY = 'std_msgs/msg/Float64MultiArray'
DIAGNOSTIC_ARRAY = 'diagnostic_msgs/msg/DiagnosticArray'

#: The message types of the topics in the project conventions.
KNOWN_TYPES = (JOINT_STATE, CLOCK, JOINT_TRAJECTORY, FLOAT64_MULTIARRAY, DIAGNOSTIC_ARRAY)

# Class objects looked up once (builders run at 1-3 kHz).
_T = TYPESTORE.types
Time = _T['builtin_interfaces/msg/Time']
Duration = _T['builtin_interfaces/msg/Duration']
Header = _T['std_msgs/msg/Header']
JointState = _T[JOINT_STATE]
Clock = _T[CLOCK]
JointTrajectory = _T[JOINT_TRAJECTORY]
JointTrajectoryPoint = _T['trajectory_msgs/msg/JointTrajectoryPoint']
Float64MultiArray = _T[FLOAT64_MULTIARRAY]
MultiArrayLayout = _T['std_msgs/msg/MultiArrayLayout']
DiagnosticArray = _T[DIAGNOSTIC_ARRAY]
DiagnosticStatus = _T['diagnostic_msgs/msg/DiagnosticStatus']
KeyValue = _T['diagnostic_msgs/msg/KeyValue']

# Direct construction of the message objects the builders make at 1 kHz: an instance whose
# __dict__ holds the fields in declaration order, ``__msgtype__`` last, exactly what the
# dataclass constructor makes (test_step_path.py compares them), without its keyword handling.
_new = object.__new__
_TIME_T = 'builtin_interfaces/msg/Time'
_DURATION_T = 'builtin_interfaces/msg/Duration'
_HEADER_T = 'std_msgs/msg/Header'
_POINT_T = 'trajectory_msgs/msg/JointTrajectoryPoint'
_LAYOUT_T = 'std_msgs/msg/MultiArrayLayout'


def _make_time(sec: int, nanosec: int) -> Any:
    t = _new(Time)
    t.sec = sec
    t.nanosec = nanosec
    t.__msgtype__ = _TIME_T
    return t


def _make_header(stamp: Any, frame_id: str) -> Any:
    h = _new(Header)
    h.stamp = stamp
    h.frame_id = frame_id
    h.__msgtype__ = _HEADER_T
    return h


_NS = 1_000_000_000
_MAX_STAMP_NS = (2**31) * _NS - 1  # builtin_interfaces/Time.sec is int32
_EMPTY = np.empty(0, dtype=np.float64)
_EMPTY.flags.writeable = False  # shared by every message field sent empty
_LEVELS = {'OK': 0, 'WARN': 1, 'ERROR': 2, 'STALE': 3}


class MessageError(ValueError):
    """
    A message failed validation; ``reason`` is a short code, the text says what was expected.

    Reason codes: ``type`` (not the expected message type), ``stamp`` (bad time stamp),
    ``names`` (missing/extra/duplicate joint names), ``length`` (array length does not match
    the joint count), ``missing`` (a required field is empty), ``nonfinite`` (NaN or Inf),
    ``time_from_start`` (trajectory times not increasing), ``decode`` (bytes could not be
    deserialised), ``value`` (other bad content).
    """

    def __init__(self, reason: str, text: str) -> None:
        """Store the reason code and the human-readable explanation."""
        super().__init__(text)
        self.reason = reason


class JointStateData(NamedTuple):
    """
    Parsed ``sensor_msgs/JointState``: stamp ns, q (n,) rad, qd (n,) rad/s, effort (n,) N·m.

    ``effort`` is ``None`` only when the message has no efforts and they were not required.
    """

    stamp_ns: int
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray | None


class ParsedTrajectory(NamedTuple):
    """
    Parsed ``trajectory_msgs/JointTrajectory`` with K points for n joints (in caller order).

    ``times_from_start_ns`` (K,) int64 ns; ``positions`` (K, n) rad; ``velocities`` (K, n)
    rad/s, ``accelerations`` (K, n) rad/s², ``efforts`` (K, n) N·m, each ``None`` when absent
    from every point (and not required).
    """

    stamp_ns: int
    times_from_start_ns: np.ndarray
    positions: np.ndarray | None
    velocities: np.ndarray | None
    accelerations: np.ndarray | None
    efforts: np.ndarray | None

    @property
    def times_from_start(self) -> np.ndarray:
        """Point times (K,) in seconds."""
        return self.times_from_start_ns / _NS


JointTrajectoryData = ParsedTrajectory


class DiagnosticStatusData(NamedTuple):
    """One parsed ``diagnostic_msgs/DiagnosticStatus`` (values as the strings sent)."""

    name: str
    hardware_id: str
    level: int
    message: str
    values: dict[str, str]


# --------------------------------------------------------------------------------------------
# time stamps


def ns_to_time(stamp_ns: int, argname: str = 'stamp_ns') -> Any:
    """Convert integer nanoseconds (0 ≤ t < 2³¹ s) to a ``builtin_interfaces/Time``."""
    if type(stamp_ns) is not int:
        if isinstance(stamp_ns, bool) or not isinstance(stamp_ns, (int, np.integer)):
            raise ValueError(f'{argname} must be an int number of nanoseconds, got {stamp_ns!r}')
        stamp_ns = int(stamp_ns)
    if not 0 <= stamp_ns <= _MAX_STAMP_NS:
        raise ValueError(f'{argname} must be in [0, 2**31 s) as nanoseconds, got {stamp_ns}')
    return _make_time(stamp_ns // _NS, stamp_ns % _NS)


def time_to_ns(stamp: Any) -> int:
    """Convert a ``builtin_interfaces/Time`` (or Duration) to integer nanoseconds."""
    sec, nanosec = stamp.sec, stamp.nanosec
    if not 0 <= nanosec < _NS:
        raise MessageError('stamp', f'stamp.nanosec must be in [0, 1e9), got {nanosec}')
    return sec * _NS + nanosec


# --------------------------------------------------------------------------------------------
# builders


def _names(names: Sequence[str], argname: str = 'names') -> list[str]:
    if isinstance(names, str) or not isinstance(names, Sequence):
        raise ValueError(f'{argname} must be a sequence of str, got {type(names).__name__}')
    return list(_checked_names(tuple(names), argname))


@lru_cache(maxsize=64)
def _checked_names(names: tuple[str, ...], argname: str) -> tuple[str, ...]:
    for name in names:
        if not isinstance(name, str) or not name:
            raise ValueError(f'{argname} must contain non-empty str, got {name!r}')
    if len(set(names)) != len(names):
        raise ValueError(f'{argname} must not contain duplicates, got {list(names)}')
    return names


def _all_finite(arr: np.ndarray) -> bool:
    """Return True when no entry is NaN/Inf (a Python loop beats numpy below ~30 values)."""
    if arr.size <= 32:
        return all(map(_isfinite, arr.reshape(-1).tolist()))
    return bool(np.isfinite(arr).all())


def _sum_finite(values: list[float]) -> bool:
    """
    Fast sufficient test that no entry is NaN/Inf: their sum is finite.

    A NaN or an infinity makes the sum NaN or infinite, so a finite sum proves every entry
    finite; a non-finite sum of finite entries (overflow) makes callers run the exact check.
    """
    return _isfinite(sum(values))


_F64 = np.dtype(np.float64)
_INT64 = np.dtype(np.int64)


def _vector(values: Any, n: int, argname: str, *, optional: bool = False) -> np.ndarray:
    if values is None:
        if optional:
            return _EMPTY
        raise ValueError(f'{argname} must be an array of shape ({n},), got None')
    if (type(values) is np.ndarray and values.dtype is _F64 and values.shape == (n,)
            and _sum_finite(values.tolist())):
        return values.copy()  # fast path of the checks below; the message owns its data
    if type(values) is np.ndarray and values.dtype == np.float64:
        arr = values.copy()  # the message owns its data
    else:
        arr = np.array(values, dtype=np.float64)
    if arr.shape != (n,):
        raise ValueError(f'{argname} must have shape ({n},), got {arr.shape}')
    if not _all_finite(arr):
        raise ValueError(f'{argname} must be finite (no NaN/Inf), got {arr}')
    return arr


def joint_state(
    stamp_ns: int,
    names: Sequence[str],
    position: Any,
    velocity: Any = None,
    effort: Any = None,
    frame_id: str = '',
) -> Any:
    """
    Build a ``sensor_msgs/msg/JointState``: position/velocity/effort (n,) rad, rad/s, N·m.

    ``velocity``/``effort`` may be ``None`` (sent as empty arrays, as ROS allows).
    """
    names_l = _names(names)
    n = len(names_l)
    stamp = ns_to_time(stamp_ns)
    ndarray, f64 = np.ndarray, _F64
    if (type(position) is ndarray and type(velocity) is ndarray and type(effort) is ndarray
            and position.dtype is f64 and velocity.dtype is f64 and effort.dtype is f64
            and position.shape == velocity.shape == effort.shape == (n,)
            and _sum_finite(position.tolist() + velocity.tolist() + effort.tolist())):
        pos, vel, eff = position.copy(), velocity.copy(), effort.copy()  # `_vector`'s fast path
    else:
        pos = _vector(position, n, 'position')
        vel = _vector(velocity, n, 'velocity', optional=True)
        eff = _vector(effort, n, 'effort', optional=True)
    msg = _new(JointState)
    msg.header = _make_header(stamp, frame_id)
    msg.name = names_l
    msg.position = pos
    msg.velocity = vel
    msg.effort = eff
    msg.__msgtype__ = JOINT_STATE
    return msg


def clock(stamp_ns: int) -> Any:
    """Build a ``rosgraph_msgs/msg/Clock`` for simulation time ``stamp_ns`` (ns)."""
    msg = _new(Clock)
    msg.clock = ns_to_time(stamp_ns)
    msg.__msgtype__ = CLOCK
    return msg


# Builders for a producer that guarantees its data (the plant component, from the simulator's
# state): the same message objects as `joint_state` / `clock` build, without their checks of
# the arrays and names.  Anything that is not exactly what they trust goes to the public
# builders, which check (and raise) as always.


def _joint_state_trusted(stamp_ns: int, names: list[str], checked: tuple[str, ...],
                         position: np.ndarray, velocity: np.ndarray,
                         effort: np.ndarray) -> Any:
    """
    `joint_state` (empty frame_id) of data its producer guarantees; the same message object.

    The caller guarantees ``position``, ``velocity``, ``effort``: float64 ndarrays of shape
    (n,) (rad, rad/s, N·m), all finite (the simulator's state is, by its divergence check),
    with n == len(names); each is copied (the message owns its data).  ``checked`` is
    ``_checked_names(tuple(names), ...)`` of an earlier call: the names are used unchecked
    while ``names`` still equals it (else, and for a stamp that is not an int in
    [0, 2**31 s), the public `joint_state` runs, with its checks and errors).
    """
    if type(stamp_ns) is not int or not 0 <= stamp_ns <= _MAX_STAMP_NS \
            or type(names) is not list or len(names) != len(checked) \
            or tuple(names) != checked:
        return joint_state(stamp_ns, names, position, velocity, effort)
    msg = _new(JointState)
    msg.header = _make_header(_make_time(stamp_ns // _NS, stamp_ns % _NS), '')
    msg.name = list(checked)
    msg.position = position.copy()
    msg.velocity = velocity.copy()
    msg.effort = effort.copy()
    msg.__msgtype__ = JOINT_STATE
    return msg


# The plant's JointState "sealed" for the in-process controller: the trusted message, its
# three arrays immutable (read-only views of bytes objects: numpy refuses to make them
# writeable), remembered as the last one sealed.  While a message is that one and still holds
# exactly those arrays, `_parse_joint_state_sealed` skips the checks and copies of
# `parse_joint_state` (the producer guaranteed float64 (n,) finite data, and no one can have
# written it since); anything else is parsed by `parse_joint_state`.
_SEALED_JS: tuple[Any, ...] = (None, None, None, None, None)  # (msg, p, v, e, names)
# (the last `checked` tuple sealed, and its private list: the record's names, never written)
_SEALED_NAMES: tuple[Any, Any] = (None, None)
_frombuffer = np.frombuffer


def _joint_state_sealed(stamp_ns: int, names: list[str], checked: tuple[str, ...],
                        position: np.ndarray, velocity: np.ndarray,
                        effort: np.ndarray) -> Any:
    """
    `_joint_state_trusted` with immutable copies of position, velocity, effort (n,).

    Same caller guarantee as `_joint_state_trusted` (float64 (n,), finite, n == len(names)).
    The message is the one `_joint_state_trusted` makes except that its three arrays are
    read-only views of private bytes objects (same values; numpy cannot make them writeable:
    nothing can change them); it is remembered for `_parse_joint_state_sealed`.  When the
    trusted builder's conditions fail (names changed, stamp not an int in range) the public
    `joint_state` runs (its checks and errors) and nothing is sealed.
    """
    global _SEALED_JS, _SEALED_NAMES
    ck, private = _SEALED_NAMES
    if checked is not ck:  # (the sealed names as a private list, made once per `checked`)
        _SEALED_NAMES = ck, private = checked, list(checked)
    if type(stamp_ns) is not int or not 0 <= stamp_ns <= _MAX_STAMP_NS \
            or type(names) is not list or names != private:
        return joint_state(stamp_ns, names, position, velocity, effort)
    msg = _new(JointState)
    msg.header = _make_header(_make_time(stamp_ns // _NS, stamp_ns % _NS), '')
    msg.name = list(checked)
    msg.position = p = _frombuffer(position.tobytes())
    msg.velocity = v = _frombuffer(velocity.tobytes())
    msg.effort = e = _frombuffer(effort.tobytes())
    msg.__msgtype__ = JOINT_STATE
    _SEALED_JS = (msg, p, v, e, private)
    return msg


def _parse_joint_state_sealed(msg: Any, expected_names: list[str], *,
                              require_effort: bool = True) -> JointStateData:
    """
    `parse_joint_state`, without its checks and copies for the last message sealed.

    For the message last built by `_joint_state_sealed`, while it still holds the same three
    (immutable) array objects, its names equal the sealed ones, ``expected_names`` (a list)
    equals them too and its stamp is well formed, the message's own arrays are returned (the
    values `parse_joint_state` returns as copies; these are read-only and shared with the
    message).  Every other message, or that one after any such change, goes to
    `parse_joint_state` (its copies, its checks, its errors).
    """
    rec = _SEALED_JS
    if msg is rec[0]:
        p, v, e, names = rec[1], rec[2], rec[3], msg.name
        if (msg.position is p and msg.velocity is v and msg.effort is e
                and msg.__msgtype__ == JOINT_STATE
                and type(names) is list and names == rec[4]
                and type(expected_names) is list and expected_names == rec[4]):
            stamp = msg.header.stamp
            sec, nanosec = stamp.sec, stamp.nanosec
            if type(sec) is int and type(nanosec) is int and 0 <= nanosec < _NS:
                return JointStateData(sec * _NS + nanosec, p, v, e)
    return parse_joint_state(msg, expected_names, require_effort=require_effort)


def _clock_trusted(stamp_ns: int) -> Any:
    """`clock` of an int stamp (ns) without `ns_to_time`'s checks; the same message object."""
    if type(stamp_ns) is not int or not 0 <= stamp_ns <= _MAX_STAMP_NS:
        return clock(stamp_ns)  # (converts, or raises naming the stamp)
    msg = _new(Clock)
    msg.clock = _make_time(stamp_ns // _NS, stamp_ns % _NS)
    msg.__msgtype__ = CLOCK
    return msg


def _matrix(values: Any, k: int, n: int, argname: str) -> np.ndarray | None:
    if values is None:
        return None
    if (type(values) is np.ndarray and values.dtype is _F64 and values.shape == (k, n)
            and _isfinite(_add_reduce(values, None))):
        return values.copy()  # fast path of the checks below (a finite sum: all finite)
    arr = np.array(values, dtype=np.float64)
    if arr.shape != (k, n):
        raise ValueError(f'{argname} must have shape ({k}, {n}) (K points, n joints), '
                         f'got {arr.shape}')
    if not _all_finite(arr):
        raise ValueError(f'{argname} must be finite (no NaN/Inf)')
    return arr


_add_reduce = np.add.reduce  # (ndarray.sum without its Python wrapper)
_TIMES_OK: dict[bytes, None] = {}  # int64 (K,) times_from_start that passed the checks


def _times_ns(times_from_start_ns: Any) -> np.ndarray:
    times = np.asarray(times_from_start_ns)
    if times.dtype is _INT64 and times.ndim == 1 and times.size:
        key = times.tobytes()  # (the same window times come again and again)
        if key in _TIMES_OK:
            return times.copy()
        listed = times.tolist()
        if listed[0] >= 0 and all(a < b for a, b in zip(listed, listed[1:], strict=False)):
            if len(_TIMES_OK) >= 64:
                _TIMES_OK.clear()
            _TIMES_OK[key] = None
            return times.copy()  # fast path of the checks below
    if times.ndim != 1 or times.size == 0 or times.dtype.kind not in 'iu':
        raise ValueError('times_from_start_ns must be a non-empty integer array (K,) of '
                         f'nanoseconds, got {times!r}')
    times = times.astype(np.int64)
    if times[0] < 0 or np.any(np.diff(times) <= 0):
        raise ValueError(f'times_from_start_ns must be >= 0 and strictly increasing, '
                         f'got {times}')
    return times


def joint_trajectory(
    stamp_ns: int,
    names: Sequence[str],
    times_from_start_ns: Any,
    positions: Any,
    velocities: Any = None,
    accelerations: Any = None,
    efforts: Any = None,
    frame_id: str = '',
) -> Any:
    """
    Build a ``trajectory_msgs/msg/JointTrajectory`` with K points for n joints.

    ``times_from_start_ns`` (K,) integer ns, strictly increasing and ≥ 0 (integers keep the
    log exact); ``positions`` (K, n) rad; ``velocities`` (K, n) rad/s, ``accelerations``
    (K, n) rad/s², ``efforts`` (K, n) N·m. Any of the four may be ``None`` (empty arrays in
    every point), e.g. ``/reference`` without efforts.
    """
    if type(names) is list:  # (`_names` without its Sequence ABC test)
        names_l = list(_checked_names(tuple(names), 'names'))
    else:
        names_l = _names(names)
    n = len(names_l)
    times = _times_ns(times_from_start_ns)
    k = times.size
    blocks = _matrices((positions, velocities, accelerations, efforts), k, n)
    msg = _new(JointTrajectory)
    msg.header = _make_header(ns_to_time(stamp_ns), frame_id)
    msg.joint_names = names_l
    msg.__msgtype__ = JOINT_TRAJECTORY
    # The points are made from these (K, n) copies when first read (`_LazyPoints`); the
    # parser and the CDR writer read the arrays (`_built_blocks`).
    msg.__dict__[_BLOCKS] = [times, blocks, None, None, None]
    return msg


def _joint_trajectory_trusted(stamp_ns: int, names: list[str], times: np.ndarray,
                              blocks: tuple[np.ndarray | None, ...]) -> Any:
    """
    `joint_trajectory` (empty frame id) of arguments its caller guarantees valid; no checks.

    The caller guarantees: ``stamp_ns`` an int >= 0 ns; ``names`` a new list of n valid,
    distinct joint names that no one else holds; ``times`` a new int64 (K,) array, >= 0 and
    strictly increasing, that no one else holds; ``blocks`` the four fields (positions,
    velocities, accelerations, efforts), each a new finite float64 C-contiguous (K, n) array
    (or row blocks of one new array) that no one else holds and no one writes, or None.
    The message is then the one `joint_trajectory` makes of the same values (its points made
    from the blocks when first read; the same CDR and parse).
    """
    msg = _new(JointTrajectory)
    msg.header = _make_header(ns_to_time(stamp_ns), '')
    msg.joint_names = names
    msg.__msgtype__ = JOINT_TRAJECTORY
    msg.__dict__[_BLOCKS] = [times, blocks, None, None, None]
    return msg


# Trajectories "sealed" between in-process components (the controller's /reference, the
# learner's /feedforward): the trusted message of immutable arrays (read-only views of bytes
# objects, see `_joint_state_sealed`), remembered among the last two sealed.  While a message
# is one of those, its points never made and its builder's list, times, blocks, names and a
# well-formed stamp unchanged, `_parse_joint_trajectory_sealed` returns its own (immutable)
# arrays, without the checks and copies of `parse_joint_trajectory`; anything else is parsed
# by `parse_joint_trajectory` (its checks, copies and errors).
# the last two sealed (one per direction): (msg, its builder's list, times, blocks, names)
_SEALED_TRAJ: tuple[tuple[Any, ...], tuple[Any, ...]] = ((None,) * 5, (None,) * 5)


def _sealed_copy(arr: np.ndarray) -> np.ndarray:
    """Return an immutable copy of ``arr`` (same dtype, shape, values; C order; bytes-backed)."""
    return _ndarray(arr.shape, arr.dtype, arr.tobytes())


def _is_sealed(arr: np.ndarray) -> bool:
    """Whether ``arr`` is immutable: an array (or a view of one) over a ``bytes`` object."""
    base = arr.base
    return type(base) is bytes or (type(base) is _ndarray and type(base.base) is bytes)


_ndarray = np.ndarray


def _joint_trajectory_sealed(stamp_ns: int, names: list[str], times: np.ndarray,
                             blocks: tuple[np.ndarray | None, ...]) -> Any:
    """
    `_joint_trajectory_trusted` of immutable arrays; remembered for the sealed parse.

    The caller guarantees what `_joint_trajectory_trusted` needs (``stamp_ns`` an int in
    [0, 2**31 s) ns, ``names`` a new list of n checked names, ``times`` int64 (K,) >= 0 and
    strictly increasing, ``blocks`` finite float64 C-contiguous (K, n) or None), and in
    addition that ``times`` and every block are immutable (`_sealed_copy`, or a block of an
    earlier sealed message): they may then be shared between messages, since no one can
    write them.  The message is the one `joint_trajectory` makes of the same values.
    """
    global _SEALED_TRAJ
    msg = _joint_trajectory_trusted(stamp_ns, names, times, blocks)
    _SEALED_TRAJ = (msg, msg.__dict__[_BLOCKS], times, blocks, list(names)), _SEALED_TRAJ[0]
    return msg


def _parse_joint_trajectory_sealed(msg: Any, expected_names: list[str], *,
                                   require: Sequence[str] = ('positions',)
                                   ) -> ParsedTrajectory:
    """
    `parse_joint_trajectory`, without its checks and copies for a message sealed recently.

    For a message from `_joint_trajectory_sealed` (one of the last two), while its points were
    never made, its builder's list still holds the same times and blocks, its names equal the
    sealed ones, ``expected_names`` (a list) equals them too, every field in ``require`` is
    present and its stamp is well formed, the message's own immutable arrays are returned (the
    values `parse_joint_trajectory` returns as copies; these are read-only and shared with
    the message).  Every other message, or that one after any such change, goes to
    `parse_joint_trajectory` (its copies, its checks, its errors).
    """
    rec, older = _SEALED_TRAJ
    if rec[0] is not msg:
        rec = older
    if rec[0] is msg:
        d = msg.__dict__
        lazy, times, blocks, sealed = rec[1], rec[2], rec[3], rec[4]
        names = d.get('joint_names')
        if (d.get(_BLOCKS) is lazy and 'points' not in d and lazy[2] is None
                and lazy[0] is times and lazy[1] is blocks and type(msg) is JointTrajectory
                and d.get('__msgtype__') == JOINT_TRAJECTORY
                and type(names) is list and names == sealed
                and type(expected_names) is list and expected_names == sealed
                and (type(require) is tuple or type(require) is list)
                and all(f in _TRAJ_INDEX and blocks[_TRAJ_INDEX[f]] is not None
                        for f in require)):
            stamp = msg.header.stamp
            sec, nanosec = stamp.sec, stamp.nanosec
            if type(sec) is int and type(nanosec) is int and 0 <= nanosec < _NS:
                return ParsedTrajectory(sec * _NS + nanosec, times, *blocks)
    return parse_joint_trajectory(msg, expected_names, require=require)


_MATRIX_ARGS = ('positions', 'velocities', 'accelerations', 'efforts')


def _matrices(values: tuple[Any, ...], k: int, n: int) -> tuple[np.ndarray | None, ...]:
    """
    `_matrix` of each of the four trajectory fields, (K, n) float64 copies or None.

    When every given field is a float64 (K, n) array already, all are copied into one
    (m·K, n) array by one concatenation and checked by one finite sum (a finite sum: all
    finite); the fields are then row blocks of it.  Anything else (or a sum that is not
    finite: NaN, Inf or an overflow) takes `_matrix` field by field, which raises the error
    of the first bad field or returns separate copies.
    """
    present = [v for v in values if v is not None]
    ndarray, f64 = np.ndarray, _F64
    for v in present:
        if type(v) is not ndarray or v.dtype is not f64 or v.shape != (k, n):
            break
    else:
        if present:
            buf = np.concatenate(present)
            if _isfinite(_add_reduce(buf, None)):
                out: list[np.ndarray | None] = []
                i = 0
                for v in values:
                    if v is None:
                        out.append(None)
                    else:
                        out.append(buf[i:i + k])
                        i += k
                return tuple(out)
    return tuple(_matrix(v, k, n, name) for v, name in zip(values, _MATRIX_ARGS, strict=True))


#: attribute of a JointTrajectory built by `joint_trajectory`: the list
#: [times_from_start_ns (K,), (positions, velocities, accelerations, efforts) (K, n) or None,
#: points list once made, tuple of those points, tuple of their field arrays point by point]
_BLOCKS = '_idl_point_blocks'
_POINT_FIELDS = ('positions', 'velocities', 'accelerations', 'effort')
_POINT_ARRAYS = attrgetter(*_POINT_FIELDS)


def _make_points(times: np.ndarray, blocks: tuple[np.ndarray | None, ...]
                 ) -> tuple[list[Any], list[np.ndarray]]:
    """
    Make the JointTrajectoryPoint objects of K points from their (K, n) arrays.

    Each point's fields are row views of the blocks (``_EMPTY`` for a field None), its
    ``time_from_start`` a Duration of ``times`` (K,) ns; the objects are those the message
    constructors make (instance dicts in field order, ``__msgtype__`` last).  Returns the
    points and every point's four arrays, point by point.
    """
    k = times.shape[0]
    empty = [_EMPTY] * k
    rows = [empty if a is None else list(a) for a in blocks]
    points = []
    append = points.append
    fields: list[np.ndarray] = []
    extend = fields.extend
    for p, v, a, e, t in zip(*rows, times.tolist(), strict=True):
        extend((p, v, a, e))
        d = _new(Duration)  # as Duration(sec=..., nanosec=...), see _make_time
        d.sec = t // _NS
        d.nanosec = t % _NS
        d.__msgtype__ = _DURATION_T
        point = _new(JointTrajectoryPoint)
        point.positions = p
        point.velocities = v
        point.accelerations = a
        point.effort = e
        point.time_from_start = d
        point.__msgtype__ = _POINT_T
        append(point)
    return points, fields


_ATTR_ERROR = f"'{JointTrajectory.__name__}' object has no attribute 'points'"


class _LazyPoints:
    """
    The ``points`` field of ``JointTrajectory``, installed on the rosbags class.

    A data descriptor that keeps the field in the instance dict as before (get, set, delete
    act on ``__dict__['points']``), except for a message from `joint_trajectory` whose points
    were not read yet: there the first read makes them from the message's (K, n) arrays and
    stores them under ``points`` (at its place in the field order), so every user sees the
    same points as from the constructors.  Copies and pickles (``__getstate__``) make them
    first, so a copy carries real points.
    """

    __slots__ = ()

    def __get__(self, obj: Any, owner: type | None = None) -> Any:
        if obj is None:
            return self
        d = obj.__dict__
        try:
            return d['points']
        except KeyError:
            pass
        lazy = d.get(_BLOCKS)
        if type(lazy) is not list or lazy[2] is not None:
            raise AttributeError(_ATTR_ERROR)
        points, fields = _make_points(lazy[0], lazy[1])
        lazy[2:] = [points, tuple(points), tuple(fields)]
        items = list(d.items())  # put 'points' after 'joint_names', as __init__ orders them
        d.clear()
        for key, value in items:
            d[key] = value
            if key == 'joint_names':
                d['points'] = points
        d['points'] = points  # (at the end if 'joint_names' was deleted)
        return points

    def __set__(self, obj: Any, value: Any) -> None:
        obj.__dict__['points'] = value

    def __delete__(self, obj: Any) -> None:
        d = obj.__dict__
        if 'points' in d:
            del d['points']
            return
        lazy = d.get(_BLOCKS)
        if type(lazy) is not list or lazy[2] is not None:
            raise AttributeError(_ATTR_ERROR)
        del d[_BLOCKS]


def _trajectory_getstate(self: Any) -> Any:
    """``__getstate__`` of JointTrajectory: make lazy points first, then the default state."""
    if 'points' not in self.__dict__ and _BLOCKS in self.__dict__:
        getattr(self, 'points', None)
    return object.__getstate__(self)


if 'points' not in vars(JointTrajectory):  # (once per class, also if reloaded)
    JointTrajectory.points = _LazyPoints()
    JointTrajectory.__getstate__ = _trajectory_getstate


def _lazy_blocks(msg: Any) -> list[Any] | None:
    """Return the builder's list (see `_BLOCKS`) of a message whose points were never read."""
    d = getattr(msg, '__dict__', None)
    if d is None or 'points' in d:
        return None
    lazy = d.get(_BLOCKS)
    if type(lazy) is not list or lazy[2] is not None or type(msg) is not JointTrajectory:
        return None
    return lazy


def _built_blocks(msg: Any) -> tuple[np.ndarray | None, ...] | None:
    """
    Return the (K, n) arrays whose rows are the points' fields, if ``msg`` still holds them.

    For a message from `joint_trajectory` whose points were not read yet, its arrays; once
    read, only while its points list, points and field arrays are still the objects made
    from them (identity checks; the rows are views of these arrays, so writes into them
    show here too; a copied message has copies, not views, and is not taken).  Returns
    (positions, velocities, accelerations, efforts), None for a field empty in every point;
    otherwise (another message, anything replaced) None.
    """
    d = getattr(msg, '__dict__', None)
    if d is None:
        return None
    cache = d.get(_BLOCKS)
    if type(cache) is not list or len(cache) != 5:
        return None
    _times, blocks, points, point_objs, fields = cache
    if points is None:
        return blocks if 'points' not in d and type(msg) is JointTrajectory else None
    if d.get('points') is not points or len(points) != len(point_objs) \
            or not all(map(_is, points, point_objs)):
        return None
    if not all(map(_is, [x for p in points for x in _POINT_ARRAYS(p)], fields)):
        return None
    for first_row, block in zip(fields, blocks, strict=False):  # (the first point's fields)
        if block is not None and first_row.base is not (
                block if block.base is None else block.base):
            return None  # (copy.deepcopy, pickle: the rows are no longer views)
    return blocks


def float64_multiarray(values: Any) -> Any:
    """
    Build a ``std_msgs/msg/Float64MultiArray`` (n,) as ros2_control's effort controller wants.

    ros2_control's ``JointGroupEffortController`` reads ``data`` in its configured joint order
    and ignores the layout, so the layout is left empty (no dims, offset 0).
    """
    if (type(values) is np.ndarray and values.dtype is _F64 and values.ndim == 1
            and _sum_finite(values.tolist())):
        layout = _new(MultiArrayLayout)  # fast path of the checks below
        layout.dim = []
        layout.data_offset = 0
        layout.__msgtype__ = _LAYOUT_T
        msg = _new(Float64MultiArray)
        msg.layout = layout
        msg.data = values.copy()
        msg.__msgtype__ = FLOAT64_MULTIARRAY
        return msg
    arr = np.array(values, dtype=np.float64)
    if arr.ndim != 1:
        raise ValueError(f'values must have shape (n,), got {arr.shape}')
    if not _all_finite(arr):
        raise ValueError(f'values must be finite (no NaN/Inf), got {arr}')
    return Float64MultiArray(layout=MultiArrayLayout(dim=[], data_offset=0), data=arr)


# The controller's command "sealed" for the in-process plant: its data an immutable copy
# (a read-only view of a bytes object), remembered as the last one sealed, so that the plant's
# parse (`_parse_float64_multiarray_sealed`) need not check it again.
_SEALED_F64: tuple[Any, Any] = (None, None)  # (msg, data)


def _float64_multiarray_sealed(values: np.ndarray) -> Any:
    """
    `float64_multiarray` of an array its producer guarantees finite; data immutable.

    The caller guarantees ``values``: a float64 ndarray (n,), all finite.  The message is the
    one `float64_multiarray` makes except that its ``data`` is an immutable copy (a read-only
    view of a bytes object, same values), and it is remembered for
    `_parse_float64_multiarray_sealed`.  Anything that is visibly not such an array (type,
    dtype, ndim, layout) goes to the public builder (its copy, checks and errors).
    """
    global _SEALED_F64
    if not (type(values) is np.ndarray and values.dtype is _F64 and values.ndim == 1
            and values.flags.c_contiguous):
        return float64_multiarray(values)
    layout = _new(MultiArrayLayout)
    layout.dim = []
    layout.data_offset = 0
    layout.__msgtype__ = _LAYOUT_T
    msg = _new(Float64MultiArray)
    msg.layout = layout
    msg.data = data = _frombuffer(values.tobytes())
    msg.__msgtype__ = FLOAT64_MULTIARRAY
    _SEALED_F64 = (msg, data)
    return msg


def _parse_float64_multiarray_sealed(msg: Any, n: int) -> np.ndarray:
    """
    `parse_float64_multiarray` without its checks for the last message sealed: a copy (n,).

    For the message last built by `_float64_multiarray_sealed` while it still holds that
    (immutable) array, of shape (n,) (``n`` an int > 0), a writeable copy of it is returned
    (what `parse_float64_multiarray` returns); any other message, or that one after a change,
    goes to `parse_float64_multiarray` (its checks, its errors).
    """
    rec = _SEALED_F64
    if msg is rec[0]:
        data = rec[1]
        if (msg.data is data and type(n) is int and 0 < n == data.shape[0]
                and msg.__msgtype__ == FLOAT64_MULTIARRAY):
            return data.copy()
    return parse_float64_multiarray(msg, n)


def _format_value(value: Any) -> str:
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return repr(value)  # shortest round-tripping text
    return str(value)


def diagnostic_array(
    stamp_ns: int,
    name: str,
    hardware_id: str,
    values: Mapping[str, Any],
    level: int | str = 0,
    message: str = '',
) -> Any:
    """
    Build a ``diagnostic_msgs/msg/DiagnosticArray`` with one status.

    ``values`` maps keys to numbers or strings (floats sent with round-trip precision);
    ``level`` is 0..3 or one of ``"OK"``, ``"WARN"``, ``"ERROR"``, ``"STALE"``.
    """
    if isinstance(level, str):
        if level.upper() not in _LEVELS:
            raise ValueError(f'level must be 0..3 or one of {sorted(_LEVELS)}, got {level!r}')
        level = _LEVELS[level.upper()]
    if isinstance(level, bool) or not isinstance(level, (int, np.integer)) \
            or not 0 <= int(level) <= 3:
        raise ValueError(f'level must be 0..3 or one of {sorted(_LEVELS)}, got {level!r}')
    if not isinstance(name, str) or not isinstance(hardware_id, str) \
            or not isinstance(message, str):
        raise ValueError('name, hardware_id and message must be str')
    if not isinstance(values, Mapping):
        raise ValueError(f'values must be a mapping str -> value, got {type(values).__name__}')
    kvs = []
    for key, value in values.items():
        if not isinstance(key, str):
            raise ValueError(f'values keys must be str, got {key!r}')
        kvs.append(KeyValue(key=key, value=_format_value(value)))
    status = DiagnosticStatus(level=int(level), name=name, message=message,
                              hardware_id=hardware_id, values=kvs)
    return DiagnosticArray(header=Header(stamp=ns_to_time(stamp_ns), frame_id=''),
                           status=[status])


# --------------------------------------------------------------------------------------------
# parsers


def _check_type(msg: Any, typename: str) -> None:
    if getattr(msg, '__msgtype__', None) != typename:
        got = getattr(msg, '__msgtype__', type(msg).__name__)
        raise MessageError('type', f'expected a {typename} message, got {got}')


@lru_cache(maxsize=64)
def _permutation(have: tuple[str, ...], want: tuple[str, ...]) -> np.ndarray | None:
    """Return idx with have[idx[i]] == want[i], or None when the orders are equal."""
    if have == want:
        return None
    if len(set(have)) != len(have):
        dup = sorted({x for x in have if have.count(x) > 1})
        raise MessageError('names', f'duplicate joint names {dup} in message')
    missing = [x for x in want if x not in have]
    extra = [x for x in have if x not in want]
    if missing or extra:
        raise MessageError('names', f'joint names do not match: missing {missing}, '
                           f'unexpected {extra}; expected exactly {list(want)}')
    index = {name: i for i, name in enumerate(have)}
    return np.array([index[x] for x in want], dtype=np.intp)


def _expected(expected_names: Sequence[str]) -> tuple[str, ...]:
    if isinstance(expected_names, str):
        raise ValueError('expected_names must be a sequence of str, not a str')
    return _checked_expected(tuple(expected_names))


@lru_cache(maxsize=64)
def _checked_expected(want: tuple[str, ...]) -> tuple[str, ...]:
    if not want or len(set(want)) != len(want):
        raise ValueError(f'expected_names must be non-empty and unique, got {list(want)}')
    return want


def _field(values: Any, n: int, perm: np.ndarray | None, field: str, *,
           required: bool) -> np.ndarray | None:
    if (type(values) is np.ndarray and values.dtype is _F64 and values.shape == (n,)
            and _sum_finite(values.tolist())):
        return values[perm] if perm is not None else values.copy()  # fast path of the below
    arr = np.asarray(values, dtype=np.float64)
    if arr.size == 0 and not required:
        return None
    if arr.size == 0:
        raise MessageError('missing', f'{field} is required but empty')
    if arr.shape != (n,):
        raise MessageError('length', f'{field} has {arr.size} values, expected {n} '
                           f'(one per joint name)')
    if not _all_finite(arr):
        raise MessageError('nonfinite', f'{field} contains NaN/Inf: {arr}')
    return arr[perm] if perm is not None else arr.copy()


def parse_joint_state(
    msg: Any, expected_names: Sequence[str], *, require_effort: bool = True
) -> JointStateData:
    """
    Validate a JointState; return (stamp_ns, q, qd, effort), each (n,), in expected order.

    Joints are mapped by name (any order). Missing, extra or duplicate names, arrays whose
    length differs from the joint count, NaN/Inf or a bad stamp raise :class:`MessageError`.
    Position and velocity are required; effort too unless ``require_effort=False`` (then an
    empty effort gives ``None``).
    """
    want = _expected(expected_names)
    if type(msg) is JointState and msg.__msgtype__ == JOINT_STATE:  # the checks below, at once
        stamp = msg.header.stamp
        sec, nanosec = stamp.sec, stamp.nanosec
        p, v, e = msg.position, msg.velocity, msg.effort
        n = len(want)
        if (type(sec) is int and type(nanosec) is int and 0 <= nanosec < _NS
                and type(p) is np.ndarray and type(v) is np.ndarray and type(e) is np.ndarray
                and p.dtype is _F64 and v.dtype is _F64 and e.dtype is _F64
                and p.shape == v.shape == (n,) and (e.shape == (n,) or (
                    not require_effort and e.shape == (0,)))
                and _permutation(tuple(msg.name), want) is None
                and _sum_finite(p.tolist() + v.tolist() + e.tolist())):
            return JointStateData(sec * _NS + nanosec, p.copy(), v.copy(),
                                  e.copy() if e.shape[0] else None)
    _check_type(msg, JOINT_STATE)
    stamp_ns = time_to_ns(msg.header.stamp)
    perm = _permutation(tuple(msg.name), want)
    n = len(want)
    q = _field(msg.position, n, perm, 'position', required=True)
    qd = _field(msg.velocity, n, perm, 'velocity', required=True)
    tau = _field(msg.effort, n, perm, 'effort', required=require_effort)
    return JointStateData(stamp_ns, q, qd, tau)  # type: ignore[arg-type]


_TRAJ_FIELDS = {'positions': 'positions', 'velocities': 'velocities',
                'accelerations': 'accelerations', 'efforts': 'effort'}
_TRAJ_INDEX = {label: i for i, label in enumerate(_TRAJ_FIELDS)}  # (the blocks' order)


def parse_joint_trajectory(
    msg: Any, expected_names: Sequence[str], *, require: Sequence[str] = ('positions',)
) -> ParsedTrajectory:
    """
    Validate a JointTrajectory; return its K points as (K, n) arrays in expected order.

    Joints are mapped by name. A field (``positions``, ``velocities``, ``accelerations``,
    ``efforts``) must be present for all joints in all points or in none; the fields in
    ``require`` must be present. ``time_from_start`` must be ≥ 0 and strictly increasing.
    Violations raise :class:`MessageError`.
    """
    _check_type(msg, JOINT_TRAJECTORY)
    unknown = [f for f in require if f not in _TRAJ_FIELDS]
    if unknown or isinstance(require, str):
        raise ValueError(f'require must be a subset of {list(_TRAJ_FIELDS)}, got {require!r}')
    want = _expected(expected_names)
    fast = _parse_trajectory_fast(msg, want, require)
    if fast is not None:
        return fast
    # The general path: also produces the exact error of the first problem found.
    stamp_ns = time_to_ns(msg.header.stamp)
    perm = _permutation(tuple(msg.joint_names), want)
    n = len(want)
    points = msg.points
    if not points:
        raise MessageError('value', 'trajectory has no points')
    times = np.array([time_to_ns(p.time_from_start) for p in points], dtype=np.int64)
    if times[0] < 0 or np.any(np.diff(times) <= 0):
        raise MessageError('time_from_start', f'time_from_start must be >= 0 and strictly '
                           f'increasing, got {times} ns')
    out: dict[str, np.ndarray | None] = {}
    for label, attr in _TRAJ_FIELDS.items():
        rows = [_field(getattr(p, attr), n, perm, f'points[{i}].{attr}', required=False)
                for i, p in enumerate(points)]
        present = [r is not None for r in rows]
        if all(present):
            out[label] = np.vstack(rows)  # type: ignore[arg-type]
        elif not any(present):
            if label in require:
                raise MessageError('missing', f'{attr} is required in every point but empty')
            out[label] = None
        else:
            raise MessageError('length', f'{attr} present in some points but not all')
    return ParsedTrajectory(stamp_ns, times, out['positions'], out['velocities'],
                            out['accelerations'], out['efforts'])


def _parse_trajectory_fast(msg: Any, want: tuple[str, ...],
                           require: Sequence[str]) -> ParsedTrajectory | None:
    """
    Vectorised :func:`parse_joint_trajectory` for well-formed messages; None otherwise.

    Accepts only what the general path accepts (float64 arrays in every point, each field of
    length n in every point or empty in every point, finite, increasing times) and returns the
    same arrays; anything else returns None so that the general path raises the exact error.
    """
    try:
        perm = _permutation(tuple(msg.joint_names), want)
    except MessageError:
        return None
    stamp = msg.header.stamp
    lazy = _lazy_blocks(msg)
    if lazy is not None:  # points never read: the builder's checked, private arrays
        if not 0 <= stamp.nanosec < _NS:
            return None
        n = len(want)
        out: list[np.ndarray | None] = []
        for label, block in zip(_TRAJ_FIELDS, lazy[1], strict=True):
            if block is None:
                if label in require:
                    return None
                out.append(None)
            elif block.shape[1] != n:
                return None
            else:
                out.append(block[:, perm] if perm is not None else block.copy())
        return ParsedTrajectory(stamp.sec * _NS + stamp.nanosec, lazy[0].copy(), *out)
    points = msg.points
    if not points or not 0 <= stamp.nanosec < _NS:
        return None
    k, n = len(points), len(want)
    durations = [p.time_from_start for p in points]
    nanos = [d.nanosec for d in durations]
    if not (0 <= min(nanos) and max(nanos) < _NS):  # (NaN fails below, as it must)
        return None
    listed = [d.sec * _NS + x for d, x in zip(durations, nanos, strict=True)]
    if listed[0] < 0 or not all(map(_lt, listed, listed[1:])):
        return None
    out = []
    blocks = _built_blocks(msg)
    if blocks is not None:  # the builder's arrays: the same checks on them as a whole
        for label, block in zip(_TRAJ_FIELDS, blocks, strict=True):
            if block is None:
                if label in require:
                    return None
                out.append(None)
                continue
            if block.shape != (k, n) or not (_isfinite(float(block.sum()))
                                             or bool(np.isfinite(block).all())):
                return None
            out.append(block[:, perm] if perm is not None else block.copy())
        return ParsedTrajectory(stamp.sec * _NS + stamp.nanosec,
                                np.array(listed, dtype=np.int64), *out)
    for label, attr in _TRAJ_FIELDS.items():
        arrays = [getattr(p, attr) for p in points]
        try:
            sizes = set(map(len, arrays))
            if sizes == {0}:
                if label in require:
                    return None
                out.append(None)
                continue
            if sizes != {n}:
                return None
            block = np.concatenate(arrays)  # a new array: no aliasing
        except (TypeError, ValueError):
            return None
        if block.dtype is not _F64 or block.shape != (k * n,):
            return None
        if not _isfinite(float(block.sum())) and not bool(np.isfinite(block).all()):
            return None
        block = block.reshape(k, n)
        out.append(block[:, perm] if perm is not None else block)
    return ParsedTrajectory(stamp.sec * _NS + stamp.nanosec, np.array(listed, dtype=np.int64),
                            *out)


def parse_float64_multiarray(msg: Any, n: int) -> np.ndarray:
    """
    Validate a Float64MultiArray command and return its data (n,) (e.g. torques N·m).

    The layout is ignored (ros2_control convention); the data length must equal ``n``
    and all values must be finite, else :class:`MessageError`.
    """
    if type(msg) is Float64MultiArray and type(n) is int and n > 0:  # the checks below at once
        data = msg.data
        if (msg.__msgtype__ == FLOAT64_MULTIARRAY and type(data) is np.ndarray
                and data.dtype is _F64 and data.shape == (n,) and _sum_finite(data.tolist())):
            return data.copy()
    _check_type(msg, FLOAT64_MULTIARRAY)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n <= 0:
        raise ValueError(f'n must be a positive int, got {n!r}')
    return _field(msg.data, int(n), None, 'data', required=True)  # type: ignore[return-value]


def parse_clock(msg: Any) -> int:
    """Validate a ``rosgraph_msgs/Clock`` and return its time in nanoseconds."""
    _check_type(msg, CLOCK)
    return time_to_ns(msg.clock)


def parse_diagnostic_array(msg: Any) -> tuple[int, list[DiagnosticStatusData]]:
    """Return (stamp_ns, statuses) from a ``diagnostic_msgs/DiagnosticArray``."""
    _check_type(msg, DIAGNOSTIC_ARRAY)
    statuses = [
        DiagnosticStatusData(s.name, s.hardware_id, int(s.level), s.message,
                             {kv.key: kv.value for kv in s.values})
        for s in msg.status
    ]
    return time_to_ns(msg.header.stamp), statuses


# --------------------------------------------------------------------------------------------
# serialisation and definitions


def _known(typename: str) -> None:
    if typename not in TYPESTORE.fielddefs:
        raise ValueError('typename must be a ROS 2 Jazzy message type like '
                         f'"sensor_msgs/msg/JointState", got {typename!r}')


def serialize(msg: Any) -> bytes:
    """Serialise a message to CDR bytes (little endian, 4-byte encapsulation header) like rmw."""
    typename = getattr(msg, '__msgtype__', None)
    if typename is None:
        raise ValueError(f'msg must be a rosbags message object, got {type(msg).__name__}')
    return bytes(serialize_cdr(msg, typename))


# Fast CDR (little endian) writers for the high-rate message types.  Each writes exactly the
# bytes of ``TYPESTORE.serialize_cdr`` (test_ros_messages compares them on random messages),
# and gives up on anything unusual (arrays that are not 1-D float64, non-empty layouts, ...)
# so that the rosbags serialiser handles it.  Alignment is relative to the end
# of the 4-byte encapsulation header, as in CDR; sequences of float64 are aligned to 8 only
# when non-empty, as rosbags does.
_CDR_LE = b'\x00\x01\x00\x00'
_U32 = struct.Struct('<I')
_TIME = struct.Struct('<iI')
_PAD = (b'', b'\x00', b'\x00\x00', b'\x00\x00\x00', b'\x00\x00\x00\x00',
        b'\x00' * 5, b'\x00' * 6, b'\x00' * 7)


def _cdr_strings(pos: int, strings: Sequence[str], buf: list[bytes]) -> int:
    """Append the CDR of ``strings`` (each aligned to 4: length incl. NUL, bytes, NUL)."""
    for text in strings:
        raw = text.encode()
        pad = -pos & 3
        buf.append(_PAD[pad] + _U32.pack(len(raw) + 1) + raw + b'\x00')
        pos += pad + 5 + len(raw)
    return pos


@lru_cache(maxsize=64)
def _cdr_header_tail(frame_id: str, names: tuple[str, ...]) -> bytes:
    """CDR of ``frame_id`` followed by a sequence of ``names``, starting at offset 8."""
    buf: list[bytes] = []
    pos = _cdr_strings(8, (frame_id,), buf)
    pad = -pos & 3
    buf.append(_PAD[pad] + _U32.pack(len(names)))
    _cdr_strings(pos + pad + 4, names, buf)
    return b''.join(buf)


def _cdr_f64_seq(pos: int, arr: Any, buf: list[bytes]) -> int:
    """Append a sequence<float64> at ``pos``; returns the new position (raises on odd input)."""
    if type(arr) is not np.ndarray or arr.dtype is not _F64 or arr.ndim != 1:
        raise _NotFastError  # (tobytes() is in index order, contiguous or not)
    pad = -pos & 3
    pos += pad + 4
    count = arr.shape[0]
    if not count:
        buf.append(_PAD[pad] + b'\x00\x00\x00\x00')
        return pos
    pad8 = -pos & 7
    buf.append(_PAD[pad] + _U32.pack(count) + _PAD[pad8] + arr.tobytes())
    return pos + pad8 + 8 * count


class _NotFastError(Exception):
    """Raised inside a fast writer when the message needs the general serialiser."""


def _cdr_stamp_names(header: Any, names: Any) -> tuple[bytes, int]:
    stamp = header.stamp
    head = _TIME.pack(stamp.sec, stamp.nanosec) + _cdr_header_tail(header.frame_id,
                                                                   tuple(names))
    return head, len(head)


@lru_cache(maxsize=64)
def _cdr_seq_heads(pos: int, counts: tuple[int, ...]) -> tuple[bytes, ...]:
    """Return the padding + length prefix of consecutive sequence<float64> from ``pos``."""
    heads = []
    for count in counts:
        pad = -pos & 3
        pos += pad + 4
        if not count:
            heads.append(_PAD[pad] + b'\x00\x00\x00\x00')
            continue
        pad8 = -pos & 7
        heads.append(_PAD[pad] + _U32.pack(count) + _PAD[pad8])
        pos += pad8 + 8 * count
    return tuple(heads)


# The encapsulation header ``_CDR_LE`` read as a little-endian uint32, so that it is packed
# by the same ``struct`` call as the fields after it.
_CDR_LE_U32 = 0x100
_HEAD_STAMP = struct.Struct('<IiI')  # encapsulation header, then a builtin_interfaces/Time
# The last JointState layout: (frame_id, names (a private list copy), the three counts, the
# bytes between the stamp and the position values, those before the velocities, those before
# the efforts).  One entry: a run has one joint order, and a miss only recomputes it.
_JS_LAYOUT: list[tuple[Any, ...] | None] = [None]


def _joint_state_layout(frame_id: str, names: Sequence[str],
                        shapes: tuple[tuple[int, ...], ...]) -> tuple[Any, ...]:
    """Return (and cache) the constant parts of a JointState's CDR after its stamp."""
    if len(shapes[0]) != 1 or len(shapes[1]) != 1 or len(shapes[2]) != 1:
        raise _NotFastError  # (the three arrays must be 1-D)
    tail = _cdr_header_tail(frame_id, tuple(names))
    hp, hv, he = _cdr_seq_heads(8 + len(tail), (shapes[0][0], shapes[1][0], shapes[2][0]))
    layout = (frame_id, list(names), shapes, tail + hp, hv, he)
    if type(frame_id) is str and type(names) is list:
        _JS_LAYOUT[0] = layout
    return layout


def _cdr_joint_state(msg: Any) -> bytes:
    header = msg.header
    p, v, e = msg.position, msg.velocity, msg.effort
    ndarray, f64 = np.ndarray, _F64
    if (type(p) is not ndarray or p.dtype is not f64 or type(v) is not ndarray
            or v.dtype is not f64 or type(e) is not ndarray or e.dtype is not f64):
        raise _NotFastError
    shapes = (p.shape, v.shape, e.shape)  # (1-D: checked when the layout is made)
    names = msg.name
    frame_id = header.frame_id
    layout = _JS_LAYOUT[0]
    # (the prefixes depend only on frame_id, the names and the shapes: reuse the last ones
    # while they are equal; a list of str, a str and tuples of ints compare exactly)
    if (layout is None or type(names) is not list or layout[2] != shapes
            or layout[1] != names or type(frame_id) is not str or layout[0] != frame_id):
        layout = _joint_state_layout(frame_id, names, shapes)
    stamp = header.stamp
    head = _HEAD_STAMP.pack(_CDR_LE_U32, stamp.sec, stamp.nanosec)
    try:  # (contiguous float64 arrays: their buffers are their bytes)
        return b''.join((head, layout[3], p, layout[4], v, layout[5], e))
    except TypeError:  # a strided array: tobytes() is in index order
        return b''.join((head, layout[3], p.tobytes(), layout[4], v.tobytes(), layout[5],
                         e.tobytes()))


@lru_cache(maxsize=32)
def _cdr_points_layout(pos: int, k: int, counts: tuple[int, ...]) -> tuple[Any, ...]:
    """
    Byte layout of K points with ``counts`` values per field (same in every point) from ``pos``.

    Returns (template, f64 index, u32 index, size): the template is a zeroed uint8 buffer
    whose byte ``pos`` is the section's first byte and whose byte 0 is 8-aligned in the CDR
    data, with every padding and length prefix of the points written (zeros for the values),
    of a length that is a multiple of 8; the f64 index (float64 element indices into that
    buffer) lists the values field by field, point by point within a field, row by row
    within a point (the order of the fields' (K, n) arrays flattened one after the other);
    the u32 index lists each point's time_from_start as (sec, nanosec); ``size`` is the
    section's length in bytes.  Alignment is relative to the data start, so ``pos`` matters
    modulo 8 only (callers pass ``pos & 7``).
    """
    buf = bytearray(pos)
    field_idx: list[list[int]] = [[] for _ in counts]
    dur_idx: list[int] = []
    for _ in range(k):
        for f, count in enumerate(counts):
            pad = -pos & 3
            buf += _PAD[pad] + _U32.pack(count)
            pos += pad + 4
            if count:
                pad8 = -pos & 7
                buf += _PAD[pad8]
                pos += pad8
                field_idx[f].extend(range(pos // 8, pos // 8 + count))
                buf += bytes(8 * count)
                pos += 8 * count
        pad = -pos & 3
        buf += _PAD[pad]
        pos += pad
        dur_idx.extend((pos // 4, pos // 4 + 1))
        buf += bytes(8)
        pos += 8
    buf += bytes(-len(buf) & 7)
    template = np.frombuffer(bytes(buf), dtype=np.uint8)
    f64_idx = np.array([i for f in field_idx for i in f], dtype=np.intp)
    return template, f64_idx, np.array(dur_idx, dtype=np.intp), pos


_DURATION_PAIRS: dict[bytes, np.ndarray] = {}  # times_from_start (K,) ns bytes -> (2K,) u32
_MAX_SEC = 2**31 - 1


def _duration_pairs(times: np.ndarray) -> np.ndarray:
    """(sec, nanosec) of each of ``times`` (K,) int64 ns >= 0 as (2K,) uint32, cached."""
    key = times.tobytes()
    pairs = _DURATION_PAIRS.get(key)
    if pairs is None:
        secs = times // _NS
        if int(secs[-1]) > _MAX_SEC:  # (increasing: the last is the largest)
            raise _NotFastError
        pairs = np.empty(2 * times.shape[0], dtype=np.uint32)
        pairs[0::2] = secs
        pairs[1::2] = times % _NS
        if len(_DURATION_PAIRS) >= 64:
            _DURATION_PAIRS.clear()
        _DURATION_PAIRS[key] = pairs
    return pairs


# Plans of `_cdr_points_from_blocks` by (pos & 7, K, the four blocks' shapes or None):
# (template, the four fields' float64 indices (K, n) or None, u32 index, pos & 7, size)
_POINTS_PLANS: dict[tuple[Any, ...], tuple[Any, ...]] = {}


def _points_plan(key: tuple[Any, ...]) -> tuple[Any, ...]:
    """Return (and cache) the plan of `_cdr_points_from_blocks` for ``key`` (see above)."""
    phase, k, *shapes = key
    for shape in shapes:
        if shape is not None and (len(shape) != 2 or shape[0] != k):
            raise _NotFastError
    counts = tuple(0 if shape is None else shape[1] for shape in shapes)
    template, f64_idx, u32_idx, end = _cdr_points_layout(phase, k, counts)
    fields: list[np.ndarray | None] = []
    at = 0
    for shape in shapes:  # (f64_idx: field by field, each in the (K, n) order of its block)
        if shape is None:
            fields.append(None)
            continue
        fields.append(f64_idx[at:at + k * shape[1]].reshape(shape))
        at += k * shape[1]
    plan = (template, *fields, u32_idx, phase, end)
    if len(_POINTS_PLANS) >= 64:
        _POINTS_PLANS.clear()
    _POINTS_PLANS[key] = plan
    return plan


def _cdr_points_from_blocks(pos: int, points: list[Any] | None,
                            blocks: tuple[Any, ...], times: np.ndarray | None = None) -> bytes:
    """
    CDR of the points of a message from `joint_trajectory`, from their (K, n) arrays.

    The time_from_start values come from ``points`` (once made, they may have been changed),
    or, with ``points`` None (never made), from ``times`` (K,) ns.  One template copy and one
    indexed write per field (float64) and for the times (uint32 pairs), with the layout's
    plan cached by (pos & 7, K, the blocks' shapes).
    """
    k = len(points) if points is not None else times.shape[0]  # type: ignore[union-attr]
    bp, bv, ba, be = blocks
    key = (pos & 7, k, None if bp is None else bp.shape, None if bv is None else bv.shape,
           None if ba is None else ba.shape, None if be is None else be.shape)
    plan = _POINTS_PLANS.get(key)
    if plan is None:
        plan = _points_plan(key)
    template, ip, iv, ia, ie, u32_idx, phase, end = plan
    out = template.copy()
    values = out.view(np.float64)
    f64 = _F64
    for block, index in ((bp, ip), (bv, iv), (ba, ia), (be, ie)):
        if block is not None:
            if block.dtype is not f64:
                raise _NotFastError
            values[index] = block
    if points is None:
        pairs = _duration_pairs(times)  # type: ignore[arg-type]
    else:
        durations = [p.time_from_start for p in points]
        try:  # (out of int32 / uint32 range: OverflowError, as struct.error in the loop writer)
            pairs = np.array([(d.sec, d.nanosec) for d in durations],
                             dtype=_DURATION).view(np.uint32)
        except (OverflowError, TypeError, ValueError):
            raise _NotFastError from None
    out.view(np.uint32)[u32_idx] = pairs
    return out[phase:end].tobytes()


_DURATION = np.dtype([('sec', '<i4'), ('nanosec', '<u4')])


def _cdr_joint_trajectory(msg: Any) -> list[bytes]:
    head, pos = _cdr_stamp_names(msg.header, msg.joint_names)
    lazy = _lazy_blocks(msg)
    if lazy is not None:  # points never made: from the builder's arrays and times
        pad = -pos & 3
        pos += pad + 4
        return [_CDR_LE, head, _PAD[pad] + _U32.pack(lazy[0].shape[0]),
                _cdr_points_from_blocks(pos, None, lazy[1], lazy[0])]
    points = msg.points
    blocks = _built_blocks(msg)
    if blocks is not None and points:
        pad = -pos & 3
        pos += pad + 4
        return [_CDR_LE, head, _PAD[pad] + _U32.pack(len(points)),
                _cdr_points_from_blocks(pos, points, blocks)]
    pad = -pos & 3
    buf = [_CDR_LE, head, _PAD[pad] + _U32.pack(len(points))]
    pos += pad + 4
    ndarray, f64, pack_u32, pack_time, pads = np.ndarray, _F64, _U32.pack, _TIME.pack, _PAD
    append = buf.append
    for p in points:  # a point starts with a sequence: aligned to 4 like everything below
        # _cdr_f64_seq inlined for the four fields (this loop runs 40 times per message)
        for arr in (p.positions, p.velocities, p.accelerations, p.effort):
            if type(arr) is not ndarray or arr.dtype is not f64 or arr.ndim != 1:
                raise _NotFastError
            pad = -pos & 3
            pos += pad + 4
            count = arr.shape[0]
            if count:
                pad8 = -pos & 7
                append(pads[pad] + pack_u32(count) + pads[pad8] + arr.tobytes())
                pos += pad8 + 8 * count
            else:
                append(pads[pad] + b'\x00\x00\x00\x00')
        d = p.time_from_start
        pad = -pos & 3
        append(pads[pad] + pack_time(d.sec, d.nanosec))
        pos += pad + 8
    return buf


def _cdr_clock(msg: Any) -> bytes:
    c = msg.clock
    return _HEAD_STAMP.pack(_CDR_LE_U32, c.sec, c.nanosec)


# encapsulation header, layout.dim (an empty sequence), layout.data_offset, the length of
# data, and the padding that aligns its first float64 to 8 (at offset 16 of the data)
_F64MA_HEAD = struct.Struct('<IIII4x')
_F64MA_EMPTY = struct.Struct('<IIII')


def _cdr_float64_multiarray(msg: Any) -> bytes:
    layout = msg.layout
    if layout.dim:
        raise _NotFastError
    data = msg.data
    if type(data) is not np.ndarray or data.dtype is not _F64 or data.ndim != 1:
        raise _NotFastError
    count = data.shape[0]
    if count:
        return _F64MA_HEAD.pack(_CDR_LE_U32, 0, layout.data_offset, count) + data.tobytes()
    return _F64MA_EMPTY.pack(_CDR_LE_U32, 0, layout.data_offset, 0)


_FAST_CDR = {
    JOINT_STATE: _cdr_joint_state,
    JOINT_TRAJECTORY: _cdr_joint_trajectory,
    CLOCK: _cdr_clock,
    FLOAT64_MULTIARRAY: _cdr_float64_multiarray,
}


# What a fast writer may raise on a message it cannot write (odd field types or values):
# rosbags then serialises it or raises its own error.  (ValueError: comparing an odd field,
# e.g. a names list holding arrays, with the cached layout.)
_FALLBACK_ERRORS = (_NotFastError, struct.error, AttributeError, TypeError, ValueError,
                    UnicodeEncodeError)


def serialize_cdr(msg: Any, typename: str) -> bytes | memoryview:
    """
    CDR bytes (little endian, with encapsulation header) of ``msg`` of type ``typename``.

    The same bytes as ``TYPESTORE.serialize_cdr(msg, typename, little_endian=True)`` (which
    also refuses strided array views that this accepts), several times faster for
    ``JointState``, ``JointTrajectory``, ``Clock`` and ``Float64MultiArray``
    (the recorder's 1 kHz topics); other types and unusual field values go to rosbags.  The
    caller must have checked that ``msg`` is a ``typename`` message.
    """
    writer = _FAST_CDR.get(typename)
    if writer is not None:
        try:
            data = writer(msg)  # bytes, or the parts of them
            return data if type(data) is bytes else b''.join(data)
        except _FALLBACK_ERRORS:
            pass  # let rosbags serialise it (or raise its own error)
    return TYPESTORE.serialize_cdr(msg, typename, little_endian=True)


def cdr_serializer(typename: str) -> Callable[[Any], bytes | memoryview]:
    """
    Return ``lambda msg: serialize_cdr(msg, typename)`` with the writer looked up once.

    The same bytes and errors as :func:`serialize_cdr` (the recorder binds one per topic);
    ``typename`` must be a known type (else ValueError).
    """
    _known(typename)
    # rosbags generates a type's codecs (Python source, compiled) on its first use, ~10-50 ms
    # per type: done here, when the recorder registers the topic, not inside the loop
    TYPESTORE.get_msgdef(typename)
    writer = _FAST_CDR.get(typename)
    general = TYPESTORE.serialize_cdr
    if writer is None:
        def serialize(msg: Any) -> bytes | memoryview:
            return general(msg, typename, little_endian=True)
        return serialize

    def serialize_fast(msg: Any) -> bytes | memoryview:
        try:
            data = writer(msg)
            return data if type(data) is bytes else b''.join(data)
        except _FALLBACK_ERRORS:
            return general(msg, typename, little_endian=True)
    return serialize_fast


def cdr_writers(typename: str) -> tuple[Callable[[Any], Any] | None,
                                        Callable[[Any], bytes | memoryview],
                                        tuple[type[Exception], ...]]:
    """
    Return (fast, general, errors): the two writers behind :func:`cdr_serializer`.

    ``fast(msg)`` (None for a type without one) gives the CDR bytes or a list of their parts,
    or raises one of ``errors`` for a message it cannot write; ``general(msg)`` is rosbags'
    serialiser.  ``fast`` if it returns, else ``general``, is what ``cdr_serializer``
    gives (the recorder's batch loop calls them without the bound function in between).
    """
    cdr_serializer(typename)  # (checks the type, generates its codecs)
    general = TYPESTORE.serialize_cdr

    def serialize(msg: Any) -> bytes | memoryview:
        return general(msg, typename, little_endian=True)
    return _FAST_CDR.get(typename), serialize, _FALLBACK_ERRORS


def deserialize(data: bytes | bytearray | memoryview, typename: str) -> Any:
    """Deserialise CDR bytes of ``typename`` into a message object (raises MessageError)."""
    _known(typename)
    try:
        return TYPESTORE.deserialize_cdr(data, typename)
    except Exception as exc:  # rosbags raises SerdeError and friends
        raise MessageError('decode', f'could not deserialize {typename}: {exc}') from exc


@cache
def msgdef(typename: str) -> str:
    """
    Return the ``ros2msg`` schema text of ``typename`` with dependencies, as rosbag2 stores it.

    The root definition comes first, then each dependency after a line of 80 ``=`` and
    ``MSG: pkg/Type`` (the concatenated format rosbag2 writes into MCAP schemas). Unlike
    rosbag2, which copies the installed ``.msg`` files, the text has no comments.
    """
    _known(typename)
    text, _md5 = TYPESTORE.generate_msgdef(typename, ros_version=2)
    return text


@cache
def type_hash(typename: str) -> str:
    """Return the ROS 2 type description hash ``RIHS01_<64 hex>`` of ``typename``."""
    _known(typename)
    return TYPESTORE.hash_rihs01(typename)
