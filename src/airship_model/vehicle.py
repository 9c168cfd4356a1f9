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
    Real,
    load,
    packaged_or_path,
)

#: Actuator order of every actuator vector u: thrust N, tilt rad, elevators rad, rudder rad, tail N.
ACTUATOR_NAMES = ('thrust', 'tilt', 'elevator_left', 'elevator_right', 'rudder', 'tail_thrust')


#: The schema's limits of a vehicle: generous for any airship the model is meant for (a few
#: metres to a few hundred), there to refuse typos and units gone wrong, never a real design.
Length = Annotated[Real, Field(gt=0.0, le=300.0)]             # m
Offset = Annotated[Real, Field(ge=-300.0, le=300.0)]          # m, body FRD from the CV
Volume = Annotated[Real, Field(gt=0.0, le=1e7)]               # m^3
Mass = Annotated[Real, Field(gt=0.0, le=1e7)]                 # kg
Force = Annotated[Real, Field(ge=0.0, le=1e9)]                # N
Inertia = Annotated[Real, Field(gt=0.0, le=1e12)]             # kg m^2
ProductOfInertia = Annotated[Real, Field(ge=-1e12, le=1e12)]  # kg m^2
AddedMass = Annotated[Real, Field(ge=0.0, le=1e12)]           # kg, kg m, kg m^2
Coefficient = Annotated[Real, Field(ge=-100.0, le=100.0)]     # aerodynamic, dimensionless
Damping = Annotated[Real, Field(ge=0.0, le=1e12)]             # linear and quadratic damping, SI
ActuatorLimit = Annotated[Real, Field(ge=-1e7, le=1e7)]       # N or deg


@dataclass(frozen=True, config=FILE_CONFIG)
class Actuator:
    """Limits and first-order lag of one actuator, in the unit its key names (N or deg)."""

    min: ActuatorLimit
    max: ActuatorLimit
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
                raise ValueError(f'{name} limits [{limit.min}, {limit.max}] deg '
                                 'leave [-90, 90] deg')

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
    L: Length
    D: Length
    V: Volume
    x_cv_from_nose: Length
    m: Mass
    B: Force
    r_G: tuple[Offset, Offset, Offset]
    Jx: Inertia
    Jy: Inertia
    Jz: Inertia
    Jxz: ProductOfInertia
    a11: AddedMass
    a22: AddedMass
    a33: AddedMass
    a44: AddedMass
    a55: AddedMass
    a66: AddedMass
    a_fin: AddedMass
    l_fin_am: Offset
    CX1: Coefficient
    CX2: Coefficient
    CY1: Coefficient
    CY2: Coefficient
    CY3: Coefficient
    CY4: Coefficient
    CZ1: Coefficient
    CZ2: Coefficient
    CZ3: Coefficient
    CZ4: Coefficient
    CL2: Coefficient
    CL3: Coefficient
    CM1: Coefficient
    CM2: Coefficient
    CM3: Coefficient
    CM4: Coefficient
    CN1: Coefficient
    CN2: Coefficient
    CN3: Coefficient
    CN4: Coefficient
    Zq_lin: Damping
    Mq_lin: Damping
    Lp_lin: Damping
    Kqq: Damping
    Kpp: Damping
    xp: Offset
    yp: Offset
    zp: Offset
    xt: Offset
    zt: Offset
    actuators: Actuators

    def __post_init__(self) -> None:
        if max(abs(c) for c in self.r_G) >= self.L / 2:
            raise ValueError(f'r_G {list(self.r_G)} m lies outside the hull '
                             f'(|r_G| < L/2 = {self.L / 2})')
        from airship_model.model import mass_matrix  # here: that module imports this one

        eigenvalues = np.linalg.eigvalsh(mass_matrix(self))
        if eigenvalues[0] <= 0:
            raise ValueError(f'the mass matrix M is not positive definite (smallest eigenvalue '
                             f'{eigenvalues[0]:.4g}); check m, r_G, J*, a** and a_fin * l_fin_am')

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
