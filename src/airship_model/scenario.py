"""Scenario files: vehicle, initial state, duration, step, seed, trajectory and disturbances.

A scenario is a YAML file (the packaged `paper` is the default). Times are sim time in seconds
from the start of the run; positions are earth NED in metres; headings are degrees clockwise
from north; the wind's `from_deg` is where it blows from (meteorological convention).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field
from pydantic.dataclasses import dataclass

from airship_model.config import (
    FILE_CONFIG,
    ConfigError,
    Integer,
    NonNegative,
    Positive,
    Real,
    packaged_or_path,
    read_yaml,
    validate,
)
from airship_model.model import AERO_COEFFICIENTS
from airship_model.vehicle import Vehicle, load_vehicle

Heading = Annotated[Real, Field(ge=-360.0, le=360.0)]
Speed = Annotated[Real, Field(gt=0, le=15.0)]
Vector2 = tuple[Real, Real]
Vector3 = tuple[Real, Real, Real]

#: Seeds are below this (numpy's generators take 64-bit seeds; ROS parameters are signed).
SEED_LIMIT = 2**63
#: The strongest wind the model is meant for, m/s (the airship's top speed is 15 m/s).
MAX_WIND_M_S = 20.0
#: Minimum wind onset and gust duration, s: the model omits the inertial force of accelerating air.
MIN_WIND_ONSET_S = 2.0


@dataclass(frozen=True, config=FILE_CONFIG)
class InitialState:
    """Where the run starts: trimmed level flight at `speed_m_s` along `heading_deg`."""

    position_ned_m: Vector3
    heading_deg: Heading = 0.0
    speed_m_s: Annotated[Real, Field(ge=0, le=15.0)] = 0.0


@dataclass(frozen=True, config=FILE_CONFIG)
class NavigationNoise:
    """Standard deviations of the odometry the plant reports (white, Gaussian, per axis); the
    limits are those of a navigation filter that still works at all."""

    position_m: Annotated[Real, Field(ge=0.0, le=100.0)] = 0.0
    attitude_deg: Annotated[Real, Field(ge=0.0, le=45.0)] = 0.0
    velocity_m_s: Annotated[Real, Field(ge=0.0, le=10.0)] = 0.0
    angular_rate_deg_s: Annotated[Real, Field(ge=0.0, le=90.0)] = 0.0


@dataclass(frozen=True, config=FILE_CONFIG)
class RoundedSquare:
    """The paper's square: `side_m` between opposite legs, corners of minimum radius
    `corner_radius_m`, flown at `speed_m_s` and `altitude_m` (above the NED origin, up)."""

    kind: Literal['rounded_square']
    side_m: Annotated[Real, Field(gt=0, le=10_000)]
    corner_radius_m: Positive
    altitude_m: Real
    speed_m_s: Speed
    start_corner_ned_m: Vector2 = (0.0, 0.0)
    first_leg_heading_deg: Heading = 0.0
    turn: Literal['right', 'left'] = 'right'

    def __post_init__(self) -> None:
        if self.corner_radius_m > self.side_m / 4:
            raise ValueError(f'corner_radius_m {self.corner_radius_m} is above side_m / 4 '
                             f'= {self.side_m / 4}: the corners would overlap')


@dataclass(frozen=True, config=FILE_CONFIG)
class Circle:
    """A circle of `radius_m` about `center_ned_m`, started north of it (right turn: eastwards)."""

    kind: Literal['circle']
    center_ned_m: Vector2
    radius_m: Positive
    altitude_m: Real
    speed_m_s: Speed
    turn: Literal['right', 'left'] = 'right'


@dataclass(frozen=True, config=FILE_CONFIG)
class FigureEight:
    """A figure-eight (lemniscate of Gerono) of half-length `radius_m` about `center_ned_m`."""

    kind: Literal['figure_eight']
    center_ned_m: Vector2
    radius_m: Positive
    altitude_m: Real
    speed_m_s: Speed
    heading_deg: Heading = 0.0


@dataclass(frozen=True, config=FILE_CONFIG)
class Waypoints:
    """Waypoints from a CSV file of `north_m,east_m,altitude_m` rows (relative paths are taken from
    the scenario file's folder), joined by straight legs and rounded corners."""

    kind: Literal['waypoints']
    file: str
    corner_radius_m: Positive
    speed_m_s: Speed


Trajectory = Annotated[RoundedSquare | Circle | FigureEight | Waypoints,
                       Field(discriminator='kind')]


@dataclass(frozen=True, config=FILE_CONFIG)
class ReferenceRetiming:
    """Our extension (off by default, the paper's reference is not re-timed): the trajectory
    generator flies the path at the speed, between `min_speed_factor` and `max_speed_factor` of
    the trajectory's, whose feasibility margin with the wind that the observer estimates stays at
    least `margin` over the next `lookahead_m` of path (if no speed does, the trajectory's own);
    the speed changes by at most `max_acceleration_m_s2`."""

    enabled: bool = False
    margin: Annotated[Real, Field(ge=0, le=0.9)] = 0.3
    min_speed_factor: Annotated[Real, Field(gt=0, le=1)] = 0.6
    max_speed_factor: Annotated[Real, Field(ge=1, le=2)] = 1.4
    max_acceleration_m_s2: Annotated[Real, Field(gt=0, le=1)] = 0.1
    lookahead_m: Annotated[Real, Field(gt=0, le=500)] = 60.0


@dataclass(frozen=True, config=FILE_CONFIG)
class _Window:
    """A disturbance window [start_s, end_s] whose strength rises and falls with a raised cosine
    over `ramp_s` at each end (inside the window)."""

    name: Annotated[str, Field(min_length=1)]
    start_s: NonNegative
    end_s: NonNegative
    ramp_s: NonNegative

    def __post_init__(self) -> None:
        if self.end_s <= self.start_s:
            raise ValueError(f'end_s {self.end_s} is not after start_s {self.start_s}')
        if 2 * self.ramp_s > self.end_s - self.start_s:
            raise ValueError(f'ramp_s {self.ramp_s} is more than half the window '
                             f'[{self.start_s}, {self.end_s}] s')


@dataclass(frozen=True, config=FILE_CONFIG)
class AerodynamicScaling(_Window):
    """Aerodynamic coefficients of the true plant multiplied by `scale` (name -> factor)."""

    kind: Literal['aerodynamic_scaling'] = 'aerodynamic_scaling'
    scale: dict[str, Annotated[Real, Field(ge=0, le=10)]] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        super().__post_init__()
        unknown = sorted(set(self.scale) - set(AERO_COEFFICIENTS))
        if unknown or not self.scale:
            raise ValueError(f'scale keys {unknown or "(none)"}: allowed are the aerodynamic '
                             f'coefficients {", ".join(AERO_COEFFICIENTS)}')


@dataclass(frozen=True, config=FILE_CONFIG)
class CgShift(_Window):
    """CG of the true plant moved by `delta_r_G_m` (body FRD, m): changes M, F_d and G."""

    kind: Literal['cg_shift'] = 'cg_shift'
    delta_r_G_m: tuple[Annotated[Real, Field(ge=-0.5, le=0.5)], ...] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        super().__post_init__()
        if len(self.delta_r_G_m) != 3:
            raise ValueError(f'delta_r_G_m {list(self.delta_r_G_m)} must have 3 items (x, y, z)')


@dataclass(frozen=True, config=FILE_CONFIG)
class Gust:
    """A 1-cosine gust along the mean wind: v = A/2 (1 - cos(2 pi (t - start) / duration))."""

    start_s: NonNegative
    duration_s: Annotated[Real, Field(ge=MIN_WIND_ONSET_S)]
    amplitude_m_s: Annotated[Real, Field(ge=-10.0, le=10.0)]


@dataclass(frozen=True, config=FILE_CONFIG)
class Turbulence:
    """Dryden turbulence (MIL-F-8785C forms, on the NED axes), seeded from the scenario seed."""

    intensity_m_s: Annotated[Real, Field(gt=0, le=5.0)]
    length_scale_m: Annotated[Real, Field(gt=0, le=2000.0)]
    airspeed_m_s: Speed = 5.0


@dataclass(frozen=True, config=FILE_CONFIG)
class Wind(_Window):
    """Steady wind of `speed_m_s` from `from_deg`, plus gusts and optional turbulence."""

    kind: Literal['wind'] = 'wind'
    speed_m_s: Annotated[Real, Field(ge=0, le=MAX_WIND_M_S)] = 0.0
    from_deg: Annotated[Real, Field(ge=0, le=360.0)] = 0.0
    gusts: tuple[Gust, ...] = ()
    turbulence: Turbulence | None = None

    @property
    def peak_speed_m_s(self) -> float:
        """An upper bound of the wind speed in the window: steady, largest gust, 3 sigma of the
        turbulence (m/s)."""
        gust = max((abs(g.amplitude_m_s) for g in self.gusts), default=0.0)
        turbulence = 3.0 * self.turbulence.intensity_m_s if self.turbulence else 0.0
        return self.speed_m_s + gust + turbulence

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.peak_speed_m_s > MAX_WIND_M_S:
            raise ValueError(f'speed, gust and 3 sigma of turbulence add up to '
                             f'{self.peak_speed_m_s:.1f} m/s; at most {MAX_WIND_M_S} m/s')
        if self.ramp_s < MIN_WIND_ONSET_S:
            raise ValueError(f'ramp_s {self.ramp_s} is below {MIN_WIND_ONSET_S} s: the model '
                             'omits the inertial force of accelerating air')
        for gust in self.gusts:
            if gust.start_s < self.start_s or gust.start_s + gust.duration_s > self.end_s:
                raise ValueError(f'gust [{gust.start_s}, {gust.start_s + gust.duration_s}] s '
                                 f'leaves the window [{self.start_s}, {self.end_s}] s')


@dataclass(frozen=True, config=FILE_CONFIG)
class MeasurementNoise(_Window):
    """Extra odometry noise (a degraded navigation filter) on top of the scenario's baseline."""

    kind: Literal['measurement_noise'] = 'measurement_noise'
    noise: NavigationNoise = NavigationNoise()


Disturbance = Annotated[AerodynamicScaling | CgShift | Wind | MeasurementNoise,
                        Field(discriminator='kind')]


@dataclass(frozen=True, config=FILE_CONFIG)
class Scenario:
    """One run: what flies, from where, for how long, along what, through what."""

    name: Annotated[str, Field(min_length=1)]
    duration_s: Annotated[Real, Field(gt=0, le=86_400)]
    seed: Annotated[Integer, Field(ge=0, lt=SEED_LIMIT)]
    initial_state: InitialState
    trajectory: Trajectory
    vehicle: str = 'default'
    description: str = ''
    step_s: Annotated[Real, Field(gt=0, le=0.02)] = 0.002
    navigation_noise: NavigationNoise = NavigationNoise()
    disturbances: tuple[Disturbance, ...] = ()
    reference_retiming: ReferenceRetiming = ReferenceRetiming()

    def __post_init__(self) -> None:
        if self.duration_s < self.step_s:
            raise ValueError(f'duration_s {self.duration_s} s is shorter than one step (step_s '
                             f'{self.step_s} s)')
        names = [event.name for event in self.disturbances]
        for name in names:
            if names.count(name) > 1 or name == 'initial':
                raise ValueError(f'disturbance name {name!r} is used twice or reserved; names '
                                 "must be unique and not 'initial'")
        winds = [event for event in self.disturbances if isinstance(event, Wind)]
        for event in winds:                  # the total is largest at some window's start
            overlapping = [w for w in winds if w.start_s <= event.start_s < w.end_s]
            total = sum(w.peak_speed_m_s for w in overlapping)
            if len(overlapping) > 1 and total > MAX_WIND_M_S:
                raise ValueError(f'wind events {", ".join(w.name for w in overlapping)} overlap at '
                                 f'{event.start_s} s with up to {total:.1f} m/s together; at most '
                                 f'{MAX_WIND_M_S} m/s (the limit of one event) is allowed')

    def check_events_inside(self) -> None:
        """ConfigError unless every disturbance lies inside [0, duration_s] (checked on the file
        as written: a shorter `--duration` may cut events off)."""
        for index, event in enumerate(self.disturbances):
            if event.end_s > self.duration_s:
                raise ConfigError(f'disturbances[{index}] ({event.name}): [{event.start_s}, '
                                  f'{event.end_s}] s is not inside the scenario (duration_s '
                                  f'{self.duration_s} s)')

    @property
    def steps(self) -> int:
        """Number of plant steps in the run."""
        return round(self.duration_s / self.step_s)

    def load_vehicle(self) -> Vehicle:
        """The scenario's vehicle (validated when the scenario was loaded)."""
        return load_vehicle(self.vehicle)


def _anchor_paths(data: Any, folder: Path) -> Any:
    """Make the file paths of a scenario mapping absolute, relative to the scenario's folder."""
    if not isinstance(data, dict):
        return data
    data = dict(data)
    vehicle = data.get('vehicle')
    if isinstance(vehicle, str) and vehicle.endswith(('.yaml', '.yml')):
        data['vehicle'] = str((folder / vehicle).resolve())
    trajectory = data.get('trajectory')
    if isinstance(trajectory, dict) and isinstance(trajectory.get('file'), str):
        data['trajectory'] = {**trajectory, 'file': str((folder / trajectory['file']).resolve())}
    return data


def read_scenario_file(name_or_path: str | Path) -> tuple[Path, Any]:
    """The file of a packaged scenario (by name) or of a path, and its contents with file paths
    made absolute (not yet validated)."""
    path = packaged_or_path(name_or_path, 'airship_model', 'scenarios')
    return path, _anchor_paths(read_yaml(path), path.parent)


def load_scenario(name_or_path: str | Path = 'paper', **overrides: Any) -> Scenario:
    """Load a packaged scenario by name or a scenario file by path; `overrides` replace top-level
    fields (e.g. `duration_s`, `seed`) and are validated like the file."""
    path, data = read_scenario_file(name_or_path)
    return scenario_from_data(data, str(path), **overrides)


def scenario_from_data(data: Any, source: str, **overrides: Any) -> Scenario:
    """Validate the contents of a scenario file (`source` names it in errors); `overrides` as in
    `load_scenario`."""
    as_written = validate(Scenario, data, source)
    try:
        as_written.check_events_inside()
    except ConfigError as exc:
        raise ConfigError(f'{source}: {exc}') from None
    if not overrides:
        scenario = as_written
    else:
        written = ', '.join(f'{key}={value!r}' for key, value in overrides.items())
        scenario = validate(Scenario, {**data, **overrides}, f'{source} with {written}')
    try:
        scenario.load_vehicle()
    except ConfigError as exc:
        raise ConfigError(f'{source}: vehicle: {exc}') from None
    if isinstance(scenario.trajectory, Waypoints) and not Path(scenario.trajectory.file).is_file():
        raise ConfigError(f'{source}: trajectory.file = {scenario.trajectory.file!r} is not '
                          'allowed (no such file; a CSV of north_m,east_m,altitude_m rows is '
                          'required)')
    return scenario
