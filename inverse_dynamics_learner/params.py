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
ROS 2 parameter files (``<node>: ros__parameters: {...}``): schema, loading, overrides.

The ROS-free runner and the ROS nodes read the same YAML file through this module. Each node
section has a :class:`ParamSchema` of :class:`ParamSpec` entries (type, default, unit,
description, constraint). :func:`load_config` reads a file, fills defaults and validates
everything before anything runs: an unknown node or key, a wrong type, NaN/Inf, or a value
outside its constraint is an error naming ``node.key`` and the expected form (all problems of
a file are reported together in one :class:`ConfigError`, a ``ValueError``).

Rules: an int is accepted for a float parameter (and converted; also ``[90, 110]`` for a list
of floats); a bool is never accepted for an int or float; floats must be finite. A list that
mixes element types in the file (``[90.0, 110]``) is an error, because ROS 2's parser (rcl)
refuses the whole file for it; ``[]`` is the empty list (rcl leaves it unset, the nodes read
it as empty, see ``ros_adapters.read_parameters``). Nested mappings under
``ros__parameters`` are joined with dots (``a: {b: 1}`` is ``a.b``), as ROS 2 does. The node
name may carry a namespace (``/robot/learner`` matches ``learner``) or be the wildcard ``/**``
(or ``/*``), whose parameters apply to every node that declares them; a node's own section wins
over the wildcard. YAML is read with ruamel.yaml (YAML 1.2, safe loader; duplicate keys are
errors).

Example::

    schema = ParamSchema("learner", [ParamSpec("update_rate_hz", float, 100.0, "Hz",
                                               "learner tick rate", ">0")])
    config = load_config("config/asterisk.yaml", [schema])
    config = apply_overrides(config, ["learner.update_rate_hz=50"])
    config["learner"]["update_rate_hz"]      # 50.0
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from io import StringIO
import json
import math
import os
from pathlib import Path
import re
from typing import Any

from ruamel.yaml import YAML
from ruamel.yaml.error import YAMLError

__all__ = [
    'ConfigError',
    'Config',
    'ParamSchema',
    'ParamSpec',
    'apply_overrides',
    'describe',
    'dump_config',
    'load_config',
    'parse_config',
]

_TYPES = {'bool': bool, 'int': int, 'float': float, 'str': str,
          'list[float]': list[float], 'list[str]': list[str]}
_TYPE_NAMES = {v: k for k, v in _TYPES.items()}
#: ROS 2 parameter type names and rcl_interfaces/ParameterType ids per our type.
ROS_TYPES = {'bool': ('bool', 1), 'int': ('integer', 2), 'float': ('double', 3),
             'str': ('string', 4), 'list[float]': ('double_array', 8),
             'list[str]': ('string_array', 9)}
_NAME_RE = re.compile(r'^[A-Za-z][A-Za-z0-9_]*(\.[A-Za-z][A-Za-z0-9_]*)*$')
_WILDCARDS = ('/**', '/*')


class ConfigError(ValueError):
    """Invalid configuration; ``errors`` lists every problem, each naming ``node.key``."""

    def __init__(self, errors: Sequence[str], source: str = '') -> None:
        """Store the problems and build a message with one line per problem."""
        self.errors = list(errors)
        where = f' in {source}' if source else ''
        super().__init__(f'invalid configuration{where}:\n  ' + '\n  '.join(self.errors))


# --------------------------------------------------------------------------------------------
# constraints


@dataclass(frozen=True)
class _Constraint:
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[Any, ...] | None = None

    def check(self, value: Any) -> bool:
        if self.choices is not None:
            return value in self.choices
        if self.lo is not None and (value < self.lo or (self.lo_open and value == self.lo)):
            return False
        return not (self.hi is not None
                    and (value > self.hi or (self.hi_open and value == self.hi)))

    def text(self) -> str:
        if self.choices is not None:
            return 'one of ' + ', '.join(str(c) for c in self.choices)
        if self.lo is not None and self.hi is not None:
            return (f"in {'(' if self.lo_open else '['}{self.lo:g}, "
                    f"{self.hi:g}{')' if self.hi_open else ']'}")
        if self.lo is not None:
            return f"{'>' if self.lo_open else '>='} {self.lo:g}"
        if self.hi is not None:
            return f"{'<' if self.hi_open else '<='} {self.hi:g}"
        return ''


_CMP_RE = re.compile(r'^\s*(>=|<=|>|<)\s*([-+0-9.eE]+|[-+]?inf)\s*$')
_RANGE_RE = re.compile(r'^\s*([\[(])\s*([-+0-9.eE]+)\s*,\s*([-+0-9.eE]+)\s*([\])])\s*$')


def _parse_constraint(constraint: Any, name: str) -> _Constraint | None:
    if constraint is None or constraint == '':
        return None
    if isinstance(constraint, (tuple, list, set, frozenset)):
        if not constraint:
            raise ValueError(f'{name}: constraint choices must not be empty')
        return _Constraint(choices=tuple(constraint))
    if isinstance(constraint, str):
        m = _CMP_RE.match(constraint)
        if m:
            op, num = m.group(1), float(m.group(2))
            if op in ('>', '>='):
                return _Constraint(lo=num, lo_open=op == '>')
            return _Constraint(hi=num, hi_open=op == '<')
        m = _RANGE_RE.match(constraint)
        if m:
            lo, hi = float(m.group(2)), float(m.group(3))
            if not lo <= hi:
                raise ValueError(f'{name}: empty range {constraint!r}')
            return _Constraint(lo=lo, hi=hi, lo_open=m.group(1) == '(',
                               hi_open=m.group(4) == ')')
    raise ValueError(f"{name}: constraint must be like '>0', '>=0', '<1', '[0, 1]', '(0, 1]' "
                     f'or a tuple of choices, got {constraint!r}')


# --------------------------------------------------------------------------------------------
# specs


def _type_error(where: str, expected: str, value: Any) -> str:
    return f'{where}: expected {expected}, got {value!r} ({type(value).__name__})'


def _expected_form(typ: str) -> str:
    return {'bool': 'a bool (true/false)', 'int': 'an int', 'float': 'a finite float',
            'str': 'a string', 'list[float]': 'a list of finite floats',
            'list[str]': 'a list of strings'}[typ]


def _coerce_scalar(typ: str, value: Any, where: str) -> tuple[Any, str | None]:
    """Return (coerced value, None) or (None, error text)."""
    if typ == 'bool':
        if isinstance(value, bool):
            return value, None
    elif typ == 'int':
        if isinstance(value, int) and not isinstance(value, bool):
            return int(value), None
    elif typ == 'float':
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            v = float(value)
            if math.isfinite(v):
                return v, None
            return None, f'{where}: expected a finite float, got {value!r}'
    elif typ == 'str':
        if isinstance(value, str):
            return str(value), None
    return None, _type_error(where, _expected_form(typ), value)


@dataclass(frozen=True)
class ParamSpec:
    """
    One parameter: name, type, default, unit, description and an optional constraint.

    ``type`` is one of ``bool, int, float, str, list[float], list[str]`` (the Python objects
    or their names as strings). ``constraint`` is ``'>0'``, ``'>=0'``, ``'<x'``, ``'<=x'``,
    a range ``'[a, b]'`` / ``'(a, b]'`` / ``'[a, b)'`` / ``'(a, b)'`` (numbers; element-wise
    for lists), or a tuple of allowed values. ``length`` fixes the length of a list. The
    default must satisfy type and constraint.
    """

    name: str
    type: Any  # noqa: A003 (public field name of the ParamSpec API, used by keyword)
    default: Any
    unit: str = ''
    description: str = ''
    constraint: Any = None
    length: int | None = None
    _type_name: str = field(init=False, repr=False, compare=False, default='')
    _constraint: _Constraint | None = field(init=False, repr=False, compare=False,
                                            default=None)

    def __post_init__(self) -> None:
        """Check the name, type, constraint and default."""
        if not isinstance(self.name, str) or not _NAME_RE.match(self.name):
            raise ValueError(f"ParamSpec name must be like 'update_rate_hz' or "
                             f"'trajectory.period', got {self.name!r}")
        typ = self.type if isinstance(self.type, str) else _TYPE_NAMES.get(self.type)
        if typ not in _TYPES:
            raise ValueError(f'{self.name}: type must be one of {list(_TYPES)}, '
                             f'got {self.type!r}')
        object.__setattr__(self, '_type_name', typ)
        if self.length is not None and (not typ.startswith('list')
                                        or not isinstance(self.length, int)
                                        or self.length < 0):
            raise ValueError(f'{self.name}: length applies to list types and must be an '
                             f'int >= 0, got {self.length!r}')
        object.__setattr__(self, '_constraint', _parse_constraint(self.constraint, self.name))
        default, error = self.coerce(self.default, f'{self.name} (default)')
        if error:
            raise ValueError(error)
        object.__setattr__(self, 'default', default)

    @property
    def type_name(self) -> str:
        """Return the type as text: bool, int, float, str, list[float], list[str]."""
        return self._type_name

    @property
    def ros_type(self) -> tuple[str, int]:
        """ROS 2 parameter type (name, rcl_interfaces/ParameterType id), e.g. ('double', 3)."""
        return ROS_TYPES[self._type_name]

    @property
    def range(self) -> tuple[float | None, float | None]:  # noqa: A003 (public API)
        """Numeric bounds (lo, hi) of the constraint (None where unbounded), for descriptors."""
        c = self._constraint
        if c is None or c.choices is not None:
            return (None, None)
        return (c.lo, c.hi)

    @property
    def choices(self) -> tuple[Any, ...] | None:
        """Return the allowed values when the constraint is a set of choices."""
        return None if self._constraint is None else self._constraint.choices

    def expected(self) -> str:
        """Human-readable expected form, e.g. 'a finite float > 0 (Hz)'."""
        text = _expected_form(self._type_name)
        if self.length is not None:
            text += f' of length {self.length}'
        if self._constraint is not None:
            text += (' with elements ' if self._type_name.startswith('list') else ', ') \
                + self._constraint.text()
        return text

    def coerce(self, value: Any, where: str | None = None) -> tuple[Any, str | None]:
        """Return (validated value, None) or (None, error naming ``where``)."""
        where = where or self.name
        typ = self._type_name
        if typ.startswith('list'):
            if not isinstance(value, (list, tuple)):
                return None, _type_error(where, self.expected(), value)
            elem = typ[5:-1]
            out = []
            for i, item in enumerate(value):
                v, err = _coerce_scalar(elem, item, f'{where}[{i}]')
                if err:
                    return None, f'{err}; expected {self.expected()}'
                out.append(v)
            if self.length is not None and len(out) != self.length:
                return None, (f'{where}: expected {self.expected()}, got {len(out)} '
                              f'elements')
            if self._constraint is not None:
                bad = [v for v in out if not self._constraint.check(v)]
                if bad:
                    return None, f'{where}: elements {bad} violate {self._constraint.text()}'
            return out, None
        v, err = _coerce_scalar(typ, value, where)
        if err:
            return None, err
        if self._constraint is not None and not self._constraint.check(v):
            return None, f'{where}: expected {self.expected()}, got {value!r}'
        return v, None


class ParamSchema:
    """The declared parameters of one node section (``node_name``), in declaration order."""

    def __init__(self, node: str, specs: Iterable[ParamSpec], description: str = '') -> None:
        """Check the node name and that parameter names are unique."""
        if not isinstance(node, str) or not re.match(r'^[A-Za-z][A-Za-z0-9_]*$', node):
            raise ValueError(f"node must be a ROS node name like 'learner', got {node!r}")
        self.node = node
        self.description = description
        self.specs: dict[str, ParamSpec] = {}
        for spec in specs:
            if not isinstance(spec, ParamSpec):
                raise ValueError(f'{node}: specs must be ParamSpec, got {spec!r}')
            if spec.name in self.specs:
                raise ValueError(f'{node}: parameter {spec.name!r} declared twice')
            self.specs[spec.name] = spec

    def __contains__(self, key: object) -> bool:
        """Return True if the node declares ``key``."""
        return key in self.specs

    def __getitem__(self, key: str) -> ParamSpec:
        """Return the spec of ``key``."""
        return self.specs[key]

    def __iter__(self) -> Any:
        """Iterate over the specs in declaration order."""
        return iter(self.specs.values())

    def defaults(self) -> dict[str, Any]:
        """Return {key: default} for every parameter (fresh lists)."""
        return {k: list(s.default) if isinstance(s.default, list) else s.default
                for k, s in self.specs.items()}


class Config(dict):
    """A validated configuration ``{node: {key: value}}`` that remembers its schemas."""

    schemas: dict[str, ParamSchema]

    def __init__(self, data: Mapping[str, Mapping[str, Any]],
                 schemas: Mapping[str, ParamSchema]) -> None:
        """Wrap validated data (copied) with its schemas."""
        super().__init__({node: dict(values) for node, values in data.items()})
        self.schemas = dict(schemas)


def _schema_map(schemas: Iterable[ParamSchema] | Mapping[str, ParamSchema]
                ) -> dict[str, ParamSchema]:
    items = schemas.values() if isinstance(schemas, Mapping) else schemas
    out: dict[str, ParamSchema] = {}
    for schema in items:
        if not isinstance(schema, ParamSchema):
            raise ValueError(f'schemas must be ParamSchema objects, got {schema!r}')
        if schema.node in out:
            raise ValueError(f'schemas: node {schema.node!r} given twice')
        out[schema.node] = schema
    if not out:
        raise ValueError('schemas must not be empty')
    return out


# --------------------------------------------------------------------------------------------
# loading


def _yaml() -> YAML:
    yaml = YAML(typ='safe', pure=True)
    yaml.allow_duplicate_keys = False
    return yaml


def _flatten(params: Mapping[Any, Any], prefix: str, out: dict[str, Any],
             errors: list[str], where: str) -> None:
    for key, value in params.items():
        if not isinstance(key, str):
            errors.append(f'{where}: parameter names must be strings, got {key!r}')
            continue
        name = f'{prefix}{key}'
        if isinstance(value, Mapping):
            _flatten(value, name + '.', out, errors, where)
        elif isinstance(value, list) and len({_yaml_kind(v) for v in value}) > 1:
            first = next(i for i, v in enumerate(value) if _yaml_kind(v) != _yaml_kind(value[0]))
            errors.append(f'{where}.{name}[{first}]: a list must not mix element types, got '
                          f'{value!r} ({_yaml_kind(value[0])} and {_yaml_kind(value[first])});'
                          ' ROS 2 refuses the whole params file for it: write every element '
                          'alike, e.g. 110.0 instead of 110 in a list of floats')
        else:
            out[name] = value


def _yaml_kind(value: Any) -> str:
    """Return the YAML scalar kind of one list element, as rcl's parser tells them apart."""
    if isinstance(value, bool):
        return 'bool'
    if isinstance(value, int):
        return 'integer'
    if isinstance(value, float):
        return 'float'
    return 'string' if isinstance(value, str) else type(value).__name__


def _sections(doc: Any, errors: list[str]) -> list[tuple[str, dict[str, Any]]]:
    """Return [(node path as written, flat params)] from a parsed params document."""
    found: list[tuple[str, dict[str, Any]]] = []
    if doc is None:
        return found
    if not isinstance(doc, Mapping):
        errors.append("top level must be a mapping '<node_name>: {ros__parameters: {...}}'")
        return found

    def walk(node: Mapping[Any, Any], path: str) -> None:
        for key, value in node.items():
            if not isinstance(key, str):
                errors.append(f"{path or '<top>'}: node names must be strings, got {key!r}")
                continue
            full = f"{path}/{key.strip('/')}" if path else key
            if not isinstance(value, Mapping):
                errors.append(f"{full}: expected a mapping with 'ros__parameters', got "
                              f'{value!r}')
                continue
            if 'ros__parameters' in value:
                extra = [k for k in value if k != 'ros__parameters']
                if extra:
                    errors.append(f"{full}: only 'ros__parameters' may appear beside node "
                                  f'name, got {extra}')
                params = value['ros__parameters']
                if params is None:
                    params = {}
                if not isinstance(params, Mapping):
                    errors.append(f'{full}.ros__parameters: expected a mapping, got {params!r}')
                    continue
                flat: dict[str, Any] = {}
                _flatten(params, '', flat, errors, full)
                found.append((full, flat))
            else:
                walk(value, full)  # a namespace level

    walk(doc, '')
    return found


def _node_of(path: str) -> str:
    if path in _WILDCARDS:
        return path
    return path.strip('/').split('/')[-1]


#: Parameters every ROS 2 node declares itself (rclcpp/rclpy); a params file may set them for
#: any node. The ROS-free runner checks their type and otherwise ignores them.
ROS_BUILTIN_PARAMETERS = {'use_sim_time': bool}


def _check_builtin(key: str, value: Any, where: str, errors: list[str]) -> None:
    """Append an error if a ROS built-in parameter has the wrong type."""
    if not isinstance(value, ROS_BUILTIN_PARAMETERS[key]):
        errors.append(f'{where}: must be {ROS_BUILTIN_PARAMETERS[key].__name__} '
                      f'(true/false), got {value!r}')


def parse_config(text: str, schemas: Iterable[ParamSchema] | Mapping[str, ParamSchema],
                 source: str = '<string>') -> Config:
    """Parse and validate ROS 2 params YAML text; see :func:`load_config`."""
    smap = _schema_map(schemas)
    errors: list[str] = []
    try:
        doc = _yaml().load(text)
    except YAMLError as exc:
        raise ConfigError([f'not valid YAML: {exc}'], source) from exc
    sections = _sections(doc, errors)
    config = {node: schema.defaults() for node, schema in smap.items()}
    # wildcard sections first, then node sections (a node's own value wins)
    ordered = [s for s in sections if s[0] in _WILDCARDS] + \
        [s for s in sections if s[0] not in _WILDCARDS]
    for path, flat in ordered:
        node = _node_of(path)
        if node in _WILDCARDS:
            for key, value in flat.items():
                targets = [s for s in smap.values() if key in s]
                if not targets and key in ROS_BUILTIN_PARAMETERS:
                    _check_builtin(key, value, f'{path}.{key}', errors)
                    continue
                if not targets:
                    errors.append(f'{path}.{key}: no node declares this parameter '
                                  f'(nodes: {sorted(smap)})')
                for schema in targets:
                    v, err = schema[key].coerce(value, f'{schema.node}.{key} (from {path})')
                    if err:
                        errors.append(err)
                    else:
                        config[schema.node][key] = v
            continue
        if node not in smap:
            errors.append(f'{path}: unknown node {node!r}; expected one of {sorted(smap)} '
                          f"or '/**'")
            continue
        schema = smap[node]
        for key, value in flat.items():
            if key in ROS_BUILTIN_PARAMETERS and key not in schema:
                _check_builtin(key, value, f'{node}.{key}', errors)
                continue
            if key not in schema:
                errors.append(f'{node}.{key}: unknown parameter; {node} declares '
                              f'{sorted(schema.specs)}')
                continue
            v, err = schema[key].coerce(value, f'{node}.{key}')
            if err:
                errors.append(err)
            else:
                config[node][key] = v
    if errors:
        raise ConfigError(errors, source)
    return Config(config, smap)


def load_config(path: str | os.PathLike[str] | None,
                schemas: Iterable[ParamSchema] | Mapping[str, ParamSchema]) -> Config:
    """
    Read a ROS 2 params YAML file and return ``{node: {key: value}}`` with defaults filled.

    ``path=None`` gives the defaults. Unknown nodes/keys, wrong types, NaN/Inf and
    constraint violations raise :class:`ConfigError` listing every problem by ``node.key``.
    """
    if path is None:
        return parse_config('', schemas)
    p = Path(path)
    try:
        text = p.read_text(encoding='utf-8')
    except OSError as exc:
        raise ConfigError([f'cannot read {p}: {exc.strerror or exc}'], str(p)) from exc
    return parse_config(text, schemas, str(p))


# --------------------------------------------------------------------------------------------
# overrides


def _parse_override_value(raw: str, spec: ParamSpec) -> Any:
    try:
        value = _yaml().load(raw) if raw.strip() else None
    except YAMLError:
        value = raw
    if spec.type_name == 'str' and not isinstance(value, str):
        return raw  # a string parameter takes the text as written (e.g. 'name=123')
    if spec.type_name == 'list[str]' and isinstance(value, list):
        return [v if isinstance(v, str) else str(v) for v in value]
    return value


def apply_overrides(config: Mapping[str, Mapping[str, Any]], overrides: Iterable[str],
                    schemas: Iterable[ParamSchema] | Mapping[str, ParamSchema] | None = None
                    ) -> Config:
    """
    Return a new config with ``node.key=value`` overrides applied (input left unchanged).

    Values are parsed as YAML scalars or flow lists (``1e-3``, ``true``, ``[1, 2.5]``); a
    ``str`` parameter takes the text as written. A bare ``key=value`` applies to every node
    that declares ``key``. ``schemas`` defaults to those remembered by a :class:`Config`.
    All problems are reported together in one :class:`ConfigError`.
    """
    if schemas is None:
        if not isinstance(config, Config):
            raise ValueError('schemas must be given unless config comes from load_config')
        smap = config.schemas
    else:
        smap = _schema_map(schemas)
    if isinstance(overrides, str):
        raise ValueError("overrides must be a list of 'node.key=value' strings, not a str")
    new = {node: dict(values) for node, values in config.items()}
    errors: list[str] = []
    for item in overrides:
        if not isinstance(item, str) or '=' not in item:
            errors.append(f"override {item!r}: expected 'node.key=value'")
            continue
        lhs, raw = item.split('=', 1)
        lhs = lhs.strip()
        head, _, rest = lhs.partition('.')
        if rest and head in smap:
            targets = [(smap[head], rest)]
            if rest not in smap[head]:
                errors.append(f'{head}.{rest}: unknown parameter; {head} declares '
                              f'{sorted(smap[head].specs)}')
                continue
        else:
            targets = [(s, lhs) for s in smap.values() if lhs in s]
            if not targets:
                errors.append(f'override {item!r}: no node declares {lhs!r}; use node.key '
                              f'with node in {sorted(smap)}')
                continue
        for schema, key in targets:
            spec = schema[key]
            v, err = spec.coerce(_parse_override_value(raw, spec), f'{schema.node}.{key}')
            if err:
                errors.append(err)
            else:
                new.setdefault(schema.node, {})[key] = v
    if errors:
        raise ConfigError(errors, 'overrides')
    return Config(new, smap)


# --------------------------------------------------------------------------------------------
# output


def _format_float(v: float) -> str:
    text = repr(float(v))
    if 'e' in text:
        mant, exp = text.split('e')
        if '.' not in mant:
            mant += '.0'
        if exp[0] not in '+-':
            exp = '+' + exp
        return f'{mant}e{exp}'
    return text if '.' in text else text + '.0'


def _format_value(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return _format_float(value)
    if isinstance(value, str):
        return json.dumps(value)  # always quoted: never read back as another type
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_format_value(v) for v in value) + ']'
    raise ValueError(f'cannot write {value!r} ({type(value).__name__}) as a ROS parameter')


def _tree(values: Mapping[str, Any]) -> dict[str, Any] | None:
    """Nest dotted keys ('a.b' -> {'a': {'b': ...}}); None if a key is also a prefix."""
    root: dict[str, Any] = {}
    for key, value in values.items():
        node = root
        parts = key.split('.')
        for part in parts[:-1]:
            child = node.setdefault(part, {})
            if not isinstance(child, dict) or isinstance(child, _Leaf):
                return None
            node = child
        if parts[-1] in node:
            return None
        node[parts[-1]] = _Leaf(key, value)
    return root


class _Leaf(dict):
    """A parameter value in the tree (a dict subclass only to tell it from namespaces)."""

    def __init__(self, key: str, value: Any) -> None:
        super().__init__()
        self.key = key
        self.value = value


def dump_config(config: Mapping[str, Mapping[str, Any]], *, comments: bool = True) -> str:
    """
    Return the config as ROS 2 params YAML (floats always with a '.', strings quoted).

    Dotted keys are written nested (``a.b`` under ``a:``), as ROS 2 params files do. With
    ``comments`` and a :class:`Config`, each parameter line ends with unit and description.
    """
    schemas = config.schemas if isinstance(config, Config) else {}
    lines: list[str] = []
    for node, values in config.items():
        lines.append(f'{node}:')
        lines.append('  ros__parameters:' + ('' if values else ' {}'))
        schema = schemas.get(node)

        def emit(tree: Mapping[str, Any], indent: int, schema: Any = schema) -> None:
            for name, item in tree.items():
                pad = ' ' * indent
                if not isinstance(item, _Leaf):
                    lines.append(f'{pad}{name}:')
                    emit(item, indent + 2)
                    continue
                line = f'{pad}{name}: {_format_value(item.value)}'
                if comments and schema is not None and item.key in schema:
                    spec = schema[item.key]
                    note = f'[{spec.unit}] ' if spec.unit else ''
                    line += f'  # {note}{spec.description}'.rstrip()
                lines.append(line)

        tree = _tree(values)
        if tree is None:  # cannot nest: write dotted keys flat
            tree = {key: _Leaf(key, value) for key, value in values.items()}
        emit(tree, 4)
    return '\n'.join(lines) + '\n'


def _default_text(spec: ParamSpec) -> str:
    return _format_value(spec.default)


def describe(schemas: Iterable[ParamSchema] | Mapping[str, ParamSchema],
             fmt: str = 'text') -> str:
    """
    Return a table of all parameters (node.key, type, default, unit, constraint, meaning).

    ``fmt="text"`` gives aligned columns for ``--help``; ``fmt="markdown"`` a Markdown table.
    """
    smap = _schema_map(schemas)
    if fmt not in ('text', 'markdown'):
        raise ValueError(f"fmt must be 'text' or 'markdown', got {fmt!r}")
    header = ('parameter', 'type', 'default', 'unit', 'constraint', 'description')
    rows = []
    for node, schema in smap.items():
        for spec in schema:
            c = spec._constraint.text() if spec._constraint is not None else ''
            if spec.length is not None:
                c = (c + '; ' if c else '') + f'length {spec.length}'
            rows.append((f'{node}.{spec.name}', spec.type_name, _default_text(spec),
                         spec.unit, c, spec.description))
    if fmt == 'markdown':
        out = StringIO()
        out.write('| ' + ' | '.join(header) + ' |\n')
        out.write('|' + '|'.join('---' for _ in header) + '|\n')
        for row in rows:
            cells = [f'`{row[0]}`', row[1], f'`{row[2]}`', *row[3:]]
            out.write('| ' + ' | '.join(c.replace('|', '\\|') for c in cells) + ' |\n')
        return out.getvalue()
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(5)]
    lines = ['  '.join(h.ljust(w) for h, w in zip(header[:5], widths, strict=True))
             + '  ' + header[5]]
    for row in rows:
        lines.append('  '.join(c.ljust(w) for c, w in zip(row[:5], widths, strict=True))
                     + '  ' + row[5])
    return '\n'.join(lines) + '\n'
