"""The airship's physical parameters, loaded from a vehicle YAML file.

Field names are the symbols of `shared/design/model.md`; units are SI, body frame FRD with the
origin at the centre of volume (CV). Actuator limits are written in degrees where the key says
`_deg` and are exposed here in radians.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
from pydantic import Field
from pydantic.dataclasses import dataclass

from airship_model.config import (
    FILE_CONFIG,
    ConfigError,
    NonNegative,
    Positive,
    Real,
    load,
    packaged_or_path,
)

#: Actuator order of every actuator vector u: thrust N, tilt rad, elevators rad, rudder rad, tail N.
ACTUATOR_NAMES = ('thrust', 'tilt', 'elevator_left', 'elevator_right', 'rudder', 'tail_thrust')


@dataclass(frozen=True, config=FILE_CONFIG)
class Actuator:
    """Limits and first-order lag of one actuator, in the unit its key names (N or deg)."""

    min: Real
    max: Real
    time_constant_s: Annotated[Real, Field(gt=0, le=5.0)]

    def __post_init__(self) -> None:
        if self.min > self.max:
            raise ValueError(f'min {self.min} is above max {self.max}; min <= max is required')


@dataclass(frozen=True, config=FILE_CONFIG)
class Actuators:
    """The six actuators u = [T, mu, deL, deR, dr, Tt] of the vehicle."""

    thrust_N: Actuator
    tilt_deg: Actuator
    elevator_left_deg: Actuator
    elevator_right_deg: Actuator
    rudder_deg: Actuator
    tail_thrust_N: Actuator

    def __post_init__(self) -> None:
        if self.thrust_N.min < 0:
            raise ValueError(f'thrust_N.min {self.thrust_N.min} < 0: thrust cannot be negative')
        for name in ('tilt_deg', 'elevator_left_deg', 'elevator_right_deg', 'rudder_deg'):
            limit: Actuator = getattr(self, name)
            if not -90.0 <= limit.min <= limit.max <= 90.0:
                raise ValueError(f'{name} limits [{limit.min}, {limit.max}] deg leave [-90, 90] deg')

    def ordered(self) -> tuple[Actuator, ...]:
        """The actuators in the order of `ACTUATOR_NAMES`."""
        return (self.thrust_N, self.tilt_deg, self.elevator_left_deg, self.elevator_right_deg,
                self.rudder_deg, self.tail_thrust_N)


@dataclass(frozen=True, config=FILE_CONFIG)
class Vehicle:
    """Physical parameters of one airship (symbols and units of model.md)."""

    name: str
    rho: Annotated[Real, Field(gt=0, le=2.0)]
    g: Annotated[Real, Field(gt=0, le=30.0)]
    L: Positive
    D: Positive
    V: Positive
    x_cv_from_nose: NonNegative
    m: Positive
    B: NonNegative
    r_G: tuple[Real, Real, Real]
    Jx: Positive
    Jy: Positive
    Jz: Positive
    Jxz: Real
    a11: NonNegative
    a22: NonNegative
    a33: NonNegative
    a44: NonNegative
    a55: NonNegative
    a66: NonNegative
    a_fin: NonNegative
    l_fin_am: Real
    CX1: Real
    CX2: Real
    CY1: Real
    CY2: Real
    CY3: Real
    CY4: Real
    CZ1: Real
    CZ2: Real
    CZ3: Real
    CZ4: Real
    CL2: Real
    CL3: Real
    CM1: Real
    CM2: Real
    CM3: Real
    CM4: Real
    CN1: Real
    CN2: Real
    CN3: Real
    CN4: Real
    Zq_lin: NonNegative
    Mq_lin: NonNegative
    Lp_lin: NonNegative
    Kqq: NonNegative
    Kpp: NonNegative
    xp: Real
    yp: Real
    zp: Real
    xt: Real
    zt: Real
    actuators: Actuators

    def __post_init__(self) -> None:
        if max(abs(c) for c in self.r_G) >= self.L / 2:
            raise ValueError(f'r_G {list(self.r_G)} m lies outside the hull (|r_G| < L/2 = {self.L / 2})')
        from airship_model.model import mass_matrix  # noqa: PLC0415 (model imports this module)

        eigenvalues = np.linalg.eigvalsh(mass_matrix(self))
        if eigenvalues[0] <= 0:
            raise ValueError(
                f'the mass matrix M is not positive definite (smallest eigenvalue {eigenvalues[0]:.4g});'
                ' check m, r_G, J*, a** and a_fin * l_fin_am'
            )

    @property
    def W(self) -> float:
        """Weight m g, N."""
        return self.m * self.g

    @property
    def u_min(self) -> np.ndarray:
        """Lower actuator limits [N, rad, rad, rad, rad, N]."""
        return self._si('min')

    @property
    def u_max(self) -> np.ndarray:
        """Upper actuator limits [N, rad, rad, rad, rad, N]."""
        return self._si('max')

    @property
    def u_tau(self) -> np.ndarray:
        """Actuator first-order lag time constants, s."""
        return np.array([a.time_constant_s for a in self.actuators.ordered()])

    def _si(self, bound: str) -> np.ndarray:
        values = np.array([getattr(a, bound) for a in self.actuators.ordered()])
        values[1:5] = np.radians(values[1:5])
        return values


def load_vehicle(name_or_path: str | Path = 'default') -> Vehicle:
    """Load a packaged vehicle by name or a vehicle YAML file by path."""
    path = packaged_or_path(name_or_path, 'airship_model', 'vehicles')
    return load(Vehicle, path)


__all__ = ['ACTUATOR_NAMES', 'Actuator', 'Actuators', 'ConfigError', 'Vehicle', 'load_vehicle']
