"""Loading of YAML configuration files into frozen, validated dataclasses.

Every failure becomes one `ConfigError` whose message names the file, the field, the value and
what is allowed, so that a command-line user never sees a traceback.
"""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import ConfigDict, Field, Strict, TypeAdapter, ValidationError

from airship_runtime.step import ConfigError  # one error class for every file and parameter

T = TypeVar('T')

#: Config of every file dataclass: unknown keys are errors.
FILE_CONFIG = ConfigDict(extra='forbid')
#: A number as written in a file: an int or a float, never a string or a bool.
Real = typing.Annotated[float, Strict()]
Positive = typing.Annotated[Real, Field(gt=0)]
NonNegative = typing.Annotated[Real, Field(ge=0)]


def read_yaml(path: Path) -> Any:
    """Read one YAML document, turning I/O and syntax errors into `ConfigError`."""
    try:
        text = path.read_text(encoding='utf-8')
    except OSError as exc:
        raise ConfigError(f'{path}: cannot read the file: {exc.strerror}') from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f'{path}: not valid YAML: {exc}') from None


def packaged_or_path(name_or_path: str | Path, package: str, folder: str) -> Path:
    """Resolve a packaged file by name (`folder/NAME.yaml` in `package`) or a user's path."""
    candidate = Path(name_or_path)
    if candidate.suffix in {'.yaml', '.yml'} or candidate.exists():
        if not candidate.is_file():
            raise ConfigError(f'{candidate}: no such file')
        return candidate
    root = resources.files(package).joinpath(folder)
    packaged = root.joinpath(f'{name_or_path}.yaml')
    if not packaged.is_file():
        known = sorted(p.name.removesuffix('.yaml') for p in root.iterdir() if p.name.endswith('.yaml'))
        raise ConfigError(
            f'{name_or_path!r} is neither a file nor a packaged {folder[:-1]}; packaged: {", ".join(known)}'
        )
    return Path(str(packaged))


def _field_path(loc: tuple[int | str, ...]) -> str:
    """Render a pydantic location as `disturbances[1].end_s`, skipping union tags."""
    text = ''
    for part in loc:
        if isinstance(part, int):
            text += f'[{part}]'
        elif part.startswith(('function-', 'tagged-union')):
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
    msg = str(error['msg']).removeprefix('Value error, ')
    msg = msg.replace('Input should be', 'allowed:')
    value = error.get('input')
    field = _field_path(loc)
    if kind == 'value_error' and not loc:
        return msg
    return f'{field} = {value!r} is not allowed ({msg})'


def validate(cls: type[T], data: Any, source: str) -> T:
    """Validate `data` into `cls`, raising `ConfigError` that names the first bad field."""
    if not isinstance(data, Mapping):
        raise ConfigError(f'{source}: the file must hold a mapping of fields, not {type(data).__name__}')
    try:
        return TypeAdapter(cls).validate_python(data)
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
    return dict(section['ros__parameters'] or {})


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
