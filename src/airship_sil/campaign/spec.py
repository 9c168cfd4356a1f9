"""Campaign files: a base scenario, the controllers, axes over scenario fields and a success rule.

A campaign expands into cases: one resolved scenario per point of its `grid` (the product of
the grid axes' values), times its Latin-hypercube `samples` if it has any, each flown by every
controller. Axes name a scenario field by its path in the scenario file: keys joined by dots,
a list item by its index, a disturbance by its name
(`disturbances.wind.speed_m_s`, `disturbances.cg_shift.delta_r_G_m.0`,
`disturbances.aerodynamic_change.scale.CX1`, `navigation_noise.position_m`,
`trajectory.speed_m_s`, `seed`). Every case is validated like a scenario file before anything
runs; this schema is the only place the campaign's own limits live.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import re
from collections.abc import Iterator
from dataclasses import dataclass as plain_dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, Strict
from pydantic.dataclasses import dataclass
from scipy.stats import qmc

from airship_controller.smc import load_controller_config
from airship_estimator.ukf import load_observer_config
from airship_model.config import (
    FILE_CONFIG,
    ConfigError,
    Integer,
    Real,
    packaged_or_path,
    read_yaml,
    validate,
)
from airship_model.scenario import SEED_LIMIT, Scenario, read_scenario_file, scenario_from_data
from airship_sil.rundir import plain

#: The most runs (cases times controllers) one campaign may hold: 100,000 runs of a few tens of
#: seconds each are weeks of one core, so more is a typo in an axis, not a plan.
MAX_RUNS = 100_000
#: Values of one grid axis, at most (a map of more columns than this cannot be read).
MAX_AXIS_VALUES = 1000
Scalar = Real | Integer | Annotated[bool, Strict()] | str
#: A field path: names or indices joined by dots.
FieldPath = Annotated[str, Field(pattern=r'^[A-Za-z0-9_]+(\.[A-Za-z0-9_]+)*$')]
#: A campaign's name names its output folder.
Name = Annotated[str, Field(pattern=r'^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$')]


@dataclass(frozen=True, config=FILE_CONFIG)
class Linspace:
    """`num` evenly spaced values from `start` to `stop`, both included."""

    start: Real
    stop: Real
    num: Annotated[Integer, Field(ge=1, le=MAX_AXIS_VALUES)]

    @property
    def values(self) -> tuple[float, ...]:
        return tuple(float(v) for v in np.linspace(self.start, self.stop, self.num))


@dataclass(frozen=True, config=FILE_CONFIG)
class Samples:
    """`count` seeded Latin-hypercube samples over [low, high] of each field of `ranges`."""

    count: Annotated[Integer, Field(ge=1, le=MAX_RUNS)]
    seed: Annotated[Integer, Field(ge=0, lt=SEED_LIMIT)]
    ranges: dict[FieldPath, tuple[Real, Real]]

    def __post_init__(self) -> None:
        if not self.ranges:
            raise ValueError('ranges is empty: give at least one field and its [low, high]')
        for path, (low, high) in self.ranges.items():
            if not low < high:
                raise ValueError(f'ranges.{path}: [{low}, {high}] is not an interval (low < high)')

    def points(self) -> list[dict[str, float]]:
        """The samples: one mapping of field path to value per sample."""
        sampler = qmc.LatinHypercube(d=len(self.ranges), seed=self.seed)
        low, high = np.array(list(self.ranges.values())).T
        values = qmc.scale(sampler.random(self.count), low, high)
        return [dict(zip(self.ranges, map(float, row))) for row in values]


@dataclass(frozen=True, config=FILE_CONFIG)
class Rule:
    """One condition of success: a metric of the run (its path in metrics.json, windows by
    name: `whole_run.horizontal_error_m.max`, `windows.wind.heading_error_deg.rms`) at most or
    at least a bound."""

    metric: FieldPath
    at_most: Real | None = None
    at_least: Real | None = None

    def __post_init__(self) -> None:
        if (self.at_most is None) == (self.at_least is None):
            raise ValueError(f'{self.metric}: give one of at_most and at_least')

    def holds(self, value: float | None) -> bool:
        """Whether `value` meets the rule (a figure that was not computed does not)."""
        if value is None or not np.isfinite(value):
            return False
        return value <= self.at_most if self.at_most is not None else value >= self.at_least

    def describe(self) -> str:
        return (f'{self.metric} <= {self.at_most:g}' if self.at_most is not None
                else f'{self.metric} >= {self.at_least:g}')


@dataclass(frozen=True, config=FILE_CONFIG)
class Envelope:
    """The envelope edge: per value of `per` (or over all cases), the largest value of the
    axis `along` up to which every case holds."""

    along: FieldPath
    per: FieldPath | None = None


@dataclass(frozen=True, config=FILE_CONFIG)
class CampaignFile:
    """A campaign file (see the module docstring)."""

    name: Name
    scenario: str
    controllers: tuple[Literal['smc', 'usmc'], ...] = ('smc', 'usmc')
    description: str = ''
    set: dict[FieldPath, Any] = Field(default_factory=dict)
    grid: dict[FieldPath, tuple[Scalar, ...] | Linspace] = Field(default_factory=dict)
    samples: Samples | None = None
    success: tuple[Rule, ...] = (Rule('whole_run.horizontal_error_m.max', at_most=3.0),)
    envelope: Envelope | None = None
    controller_params: str | None = None
    observer_params: str | None = None

    def __post_init__(self) -> None:
        if not self.controllers or len(set(self.controllers)) != len(self.controllers):
            raise ValueError(f'controllers {list(self.controllers)}: give smc and/or usmc, '
                             'once each')
        if not self.success:
            raise ValueError('success is empty: give at least one rule')
        for path, values in self.grid.items():
            if isinstance(values, tuple) and not 1 <= len(values) <= MAX_AXIS_VALUES:
                raise ValueError(f'grid.{path}: {len(values)} values; 1 to {MAX_AXIS_VALUES} '
                                 'allowed')
        sampled = set(self.samples.ranges) if self.samples else set()
        for path in (set(self.grid) & sampled) | (set(self.set) & (set(self.grid) | sampled)):
            raise ValueError(f'{path} is given by more than one of set, grid and samples')
        runs = self.grid_size * (self.samples.count if self.samples else 1) * len(self.controllers)
        if runs > MAX_RUNS:
            raise ValueError(f'{runs} runs (cases times controllers); at most {MAX_RUNS}')
        axes = self.axes
        if self.envelope:
            for role, path in (('along', self.envelope.along), ('per', self.envelope.per)):
                if path is not None and path not in axes:
                    raise ValueError(f'envelope.{role} {path!r} is not an axis of grid or samples')

    @property
    def grid_values(self) -> dict[str, tuple[Any, ...]]:
        return {path: values.values if isinstance(values, Linspace) else values
                for path, values in self.grid.items()}

    @property
    def grid_size(self) -> int:
        return int(np.prod([len(values) for values in self.grid_values.values()], dtype=np.int64))

    @property
    def axes(self) -> list[str]:
        """The field paths the cases vary, grid axes first."""
        return list(self.grid) + (list(self.samples.ranges) if self.samples else [])


@plain_dataclass(frozen=True)
class Case:
    """One run of a campaign: a controller on a resolved scenario, with the resolved
    parameters of observer and controller (all plain data, as sent to a worker). `key`, a hash
    of what it flies, is its identity in the store: a resumed campaign knows what it has."""

    index: int
    controller: str
    values: dict[str, Any]
    scenario: dict[str, Any]
    observer: dict[str, Any]
    controller_parameters: dict[str, Any]
    key: str


def case_key(scenario: dict[str, Any], observer: dict[str, Any],
             controller: dict[str, Any]) -> str:
    """16 hex digits of the SHA-256 of the canonical JSON of a run's inputs."""
    text = json.dumps({'scenario': scenario, 'observer': observer, 'controller': controller},
                      sort_keys=True, separators=(',', ':'))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@plain_dataclass(frozen=True)
class Campaign:
    """A validated campaign: its file, where it came from, and its cases."""

    spec: CampaignFile
    source: Path
    cases: list[Case]

    @property
    def axes(self) -> list[str]:
        return self.spec.axes

    @property
    def keys(self) -> set[str]:
        """The keys of its runs."""
        return {case.key for case in self.cases}


def _item(container: Any, part: str, path: str) -> tuple[Any, Any]:
    """The key or index of `part` in `container` (a list item by index or, for items with a
    name, by name); ConfigError naming what there is."""
    if isinstance(container, dict):
        return container, part
    if isinstance(container, list):
        names = [item.get('name') for item in container if isinstance(item, dict)]
        if part in names:
            return container, names.index(part)
        if re.fullmatch(r'\d+', part) and int(part) < len(container):
            return container, int(part)
        there = ', '.join(str(n) for n in names if n) or f'indices 0-{len(container) - 1}'
        raise ConfigError(f'{path}: {part!r} is not an item of the list (there are: {there})')
    raise ConfigError(f'{path}: {part!r} is inside {type(container).__name__}, which has no fields')


def set_field(data: dict[str, Any], path: str, value: Any) -> None:
    """Set the field at dotted `path` of a scenario mapping, creating missing mappings."""
    parts = path.split('.')
    node: Any = data
    for part in parts[:-1]:
        container, key = _item(node, part, path)
        if isinstance(container, dict) and not isinstance(container.get(key), (dict, list)):
            if container.get(key) is not None:             # absent or null: a new mapping
                raise ConfigError(f'{path}: {part!r} is a value, not a mapping or list')
            container[key] = {}
        node = container[key]
    container, key = _item(node, parts[-1], path)
    if isinstance(container, list) and isinstance(container[key], dict):
        raise ConfigError(f'{path}: names a whole list item; name one of its fields')
    container[key] = list(value) if isinstance(value, tuple) else value


def _copy(data: Any) -> Any:
    return json.loads(json.dumps(data))


def case_points(spec: CampaignFile) -> Iterator[dict[str, Any]]:
    """The axis values of every case: the grid's product, times the samples."""
    grid = spec.grid_values
    samples = spec.samples.points() if spec.samples else [{}]
    for values in itertools.product(*grid.values()):
        for sample in samples:
            yield {**dict(zip(grid, values)), **sample}


def load_campaign(name_or_path: str | Path) -> Campaign:
    """Read and validate a campaign file (packaged by name, or a path) and every case it makes;
    ConfigError naming the file and the case on the first problem."""
    path = packaged_or_path(name_or_path, 'airship_sil', 'campaigns')
    data = read_yaml(path)
    spec = validate(CampaignFile, data, str(path))
    folder = path.parent

    def resolve(name: str) -> str:
        """A file named in the campaign file: beside it; a packaged name as it is."""
        return str((folder / name).resolve()) if name.endswith(('.yaml', '.yml')) else name

    try:
        scenario_path, base = read_scenario_file(resolve(spec.scenario))
        observer = plain(load_observer_config(resolve(spec.observer_params)
                                              if spec.observer_params else None))
        controllers = {kind: plain(load_controller_config(
            resolve(spec.controller_params) if spec.controller_params else None, kind=kind))
            for kind in spec.controllers}
    except ConfigError as exc:
        raise ConfigError(f'{path}: {exc}') from None
    if not isinstance(base, dict):
        raise ConfigError(f'{scenario_path}: the file must hold a mapping of fields')
    for field, value in spec.set.items():
        try:
            set_field(base, field, _copy(value))
        except ConfigError as exc:
            raise ConfigError(f'{path}: set: {exc}') from None
    cases: list[Case] = []
    seen: dict[str, int] = {}
    for index, values in enumerate(case_points(spec)):
        data = _copy(base)
        try:
            for field, value in values.items():
                set_field(data, field, value)
            scenario = scenario_from_data(data, f'case {index} ({_describe(values)})')
        except ConfigError as exc:
            raise ConfigError(f'{path}: {exc}') from None
        resolved = plain(scenario)
        for kind in spec.controllers:
            key = case_key(resolved, observer, controllers[kind])
            if key in seen:
                raise ConfigError(f'{path}: cases {seen[key]} and {index} fly the same run '
                                  f'({_describe(values)}): an axis repeats a value')
            seen[key] = index
            cases.append(Case(index, kind, values, resolved, observer, controllers[kind], key))
    return Campaign(spec, path, cases)


def _describe(values: dict[str, Any]) -> str:
    return ', '.join(f'{path}={value:g}' if isinstance(value, float) else f'{path}={value}'
                     for path, value in values.items()) or 'the base scenario'


def case_scenario(case: Case) -> Scenario:
    """The case's scenario, validated again (in the worker that flies it)."""
    return validate(Scenario, case.scenario, f'case {case.index}')


__all__ = [
    'MAX_RUNS',
    'Campaign',
    'CampaignFile',
    'Case',
    'Rule',
    'case_key',
    'case_scenario',
    'load_campaign',
    'set_field',
]
