"""Loading of YAML configuration files into frozen, validated dataclasses.

Every failure becomes one `ConfigError` whose message names the file, the field, the value and
what is allowed, so that a command-line user never sees a traceback.
"""

from __future__ import annotations

import dataclasses
import functools
import re
import typing
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import AllowInfNan, ConfigDict, Field, Strict, TypeAdapter, ValidationError

from airship_runtime.step import ConfigError  # one error class for every file and parameter

T = TypeVar('T')

#: Config of every file dataclass: unknown keys are errors.
FILE_CONFIG = ConfigDict(extra='forbid')
#: A number as written in a file: an int or a float, never a string or a bool, and finite
#: (no field of ours means anything at NaN or infinity).
Real = typing.Annotated[float, Strict(), AllowInfNan(False)]
Positive = typing.Annotated[Real, Field(gt=0)]
NonNegative = typing.Annotated[Real, Field(ge=0)]
#: A whole number as written in a file: never a bool (`seed: true` is not 1), a float or a string.
Integer = typing.Annotated[int, Strict()]


class StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader, stricter: a key given twice is an error (not "the last one wins"),
    and floats are read as YAML 1.2 reads them (`1e-5` is a number, not a string)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f'key {key!r} is given twice', key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


StrictLoader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?$|^[-+]?\.(inf|Inf|INF)$'
               r'|^\.(nan|NaN|NAN)$'),
    list('-+0123456789.'))
StrictLoader.add_constructor(
    'tag:yaml.org,2002:map',
    lambda loader, node: loader.construct_mapping(node))      # mappings inside lists too

#: A configuration file larger than this is refused (ours are a few kB).
MAX_YAML_BYTES = 10_000_000


def read_yaml(path: Path) -> Any:
    """Read one YAML document, turning I/O, encoding, syntax and size errors into one-line
    `ConfigError`s."""
    try:
        if path.stat().st_size > MAX_YAML_BYTES:
            raise ConfigError(f'{path}: {path.stat().st_size} bytes; a configuration file of at '
                              f'most {MAX_YAML_BYTES} bytes is expected')
        text = path.read_bytes().decode('utf-8')
    except OSError as exc:
        raise ConfigError(f'{path}: cannot read the file: {exc.strerror}') from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f'{path}: not a text file (byte {exc.start} is not UTF-8)') from None
    try:
        return yaml.load(text, Loader=StrictLoader)  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError as exc:
        where = getattr(exc, 'problem_mark', None)
        line = f' (line {where.line + 1})' if where is not None else ''
        problem = getattr(exc, 'problem', None) or str(exc).splitlines()[0]
        raise ConfigError(f'{path}: not valid YAML{line}: {problem}') from None
    except RecursionError:
        raise ConfigError(f'{path}: nested too deeply to be a configuration file') from None


def packaged_or_path(name_or_path: str | Path, package: str, folder: str) -> Path:
    """Resolve a packaged file by name (`folder/NAME.yaml` in `package`) or a user's path."""
    candidate = Path(name_or_path)
    if candidate.suffix in {'.yaml', '.yml'} or candidate.exists():
        if candidate.is_dir():
            raise ConfigError(f'{candidate}: a directory, not a {folder[:-1]} file')
        if not candidate.is_file():
            raise ConfigError(f'{candidate}: no such file')
        return candidate
    root = resources.files(package).joinpath(folder)
    packaged = root.joinpath(f'{name_or_path}.yaml')
    if not packaged.is_file():
        known = sorted(p.name.removesuffix('.yaml') for p in root.iterdir()
                       if p.name.endswith('.yaml'))
        raise ConfigError(f'{name_or_path!r} is neither a file nor a packaged {folder[:-1]}; '
                          f'packaged: {", ".join(known)}')
    return Path(str(packaged))


#: The names pydantic gives the branches of a union of plain types, in an error's location.
_TYPE_TAGS = {'float', 'int', 'str', 'bool'}


def _field_path(loc: tuple[int | str, ...]) -> str:
    """Render a pydantic location as `disturbances[1].end_s`, skipping union tags."""
    text = ''
    for part in loc:
        if isinstance(part, int):
            text += f'[{part}]'
        elif part.startswith(('function-', 'tagged-union')) or '[' in part or part in _TYPE_TAGS:
            continue
        else:
            text += f'.{part}' if text else part
    return text or '(top level)'


def _allowed_fields(cls: Any, loc: tuple[int | str, ...]) -> list[str]:
    """Field names of the dataclass found at `loc` below `cls` (empty if it cannot be told)."""
    for part in loc:
        if isinstance(part, int):
            args = typing.get_args(cls)
            cls = args[0] if args else None
            continue
        if not dataclasses.is_dataclass(cls):
            return []
        cls = typing.get_type_hints(cls).get(part)
        while typing.get_origin(cls) is typing.Annotated:
            cls = typing.get_args(cls)[0]
    return [f.name for f in dataclasses.fields(cls)] if dataclasses.is_dataclass(cls) else []


def _describe(error: Mapping[str, Any], cls: type) -> str:
    """One sentence for one pydantic error: field, value, what is allowed."""
    loc = tuple(error['loc'])
    kind = error['type']
    if kind in {'extra_forbidden', 'unexpected_keyword_argument'}:
        allowed = _allowed_fields(cls, loc[:-1])
        known = f'; allowed fields: {", ".join(allowed)}' if allowed else ''
        return f'{_field_path(loc)} is not a known field ({error["input"]!r} given){known}'
    if kind == 'missing' and loc and isinstance(loc[-1], int):
        return f'{_field_path(loc[:-1])} = {error["input"]!r} has too few items'
    if kind in {'missing', 'missing_keyword_argument'}:
        return f'{_field_path(loc)} is missing; it is required'
    if kind in {'model_type', 'dataclass_type'} and error.get('input') is None:
        return f'{_field_path(loc)} is empty; a mapping is required'
    if kind == 'union_tag_invalid':
        return (f'{_field_path(loc)}.kind = {error["ctx"]["tag"]!r} is not allowed (allowed: '
                f'{error["ctx"]["expected_tags"]})')
    msg = str(error['msg']).removeprefix('Value error, ')
    msg = msg.replace('Input should be', 'allowed:').replace('a valid tuple', 'a list')
    value = error.get('input')
    field = _field_path(loc)
    if kind == 'value_error' and not loc:
        return msg
    if isinstance(value, (Mapping, list, tuple)) and kind == 'value_error':
        return f'{field}: {msg}'             # a check across fields: the value says nothing
    return f'{field} = {value!r} is not allowed ({msg})'


@functools.cache
def _adapter(cls: type[T]) -> TypeAdapter[T]:
    """The validator of `cls`, built once (building one takes milliseconds)."""
    return TypeAdapter(cls)


def validate(cls: type[T], data: Any, source: str) -> T:
    """Validate `data` into `cls`, raising `ConfigError` that names the first bad field."""
    if not isinstance(data, Mapping):
        raise ConfigError(f'{source}: the file must hold a mapping of fields, '
                          f'not {type(data).__name__}')
    try:
        return _adapter(cls).validate_python(data)
    except ValidationError as exc:
        errors = exc.errors(include_url=False)
        more = f' (and {len(errors) - 1} more problem(s))' if len(errors) > 1 else ''
        raise ConfigError(f'{source}: {_describe(errors[0], cls)}{more}') from None


def load(cls: type[T], path: Path) -> T:
    """Read and validate one YAML file into `cls`."""
    return validate(cls, read_yaml(path), str(path))


def _ros_parameters(path: Path, node: str) -> dict[str, Any]:
    """The `ros__parameters` of `node` (or of the `/**` wildcard) in a ROS 2 parameter file."""
    data = read_yaml(path)
    if not isinstance(data, Mapping):
        raise ConfigError(f'{path}: a ROS parameter file maps node names to ros__parameters')
    section = data.get(node, data.get(f'/{node}', data.get('/**')))
    if not isinstance(section, Mapping) or 'ros__parameters' not in section:
        raise ConfigError(f'{path}: no `{node}: ros__parameters:` section (nodes in the file: '
                          f'{", ".join(map(str, data))})')
    parameters = section['ros__parameters'] or {}
    if not isinstance(parameters, Mapping):
        raise ConfigError(f'{path}: {node}.ros__parameters is a {type(parameters).__name__}; a '
                          'mapping of parameter names to values is required')
    return dict(parameters)


def load_ros_parameters(cls: type[T], defaults: Path, node: str, path: Path | None = None,
                        **overrides: Any) -> T:
    """Validate a node's parameters into `cls`: the packaged `defaults` file, then the user's
    file `path` (only the parameters it sets), then `overrides`."""
    parameters = _ros_parameters(defaults, node)
    source = str(defaults)
    if path is not None:
        parameters.update(_ros_parameters(path, node))
        source = str(path)
    parameters.update(overrides)
    return validate(cls, parameters, f'{source} ({node})')
