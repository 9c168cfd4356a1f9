"""The true airship of a scenario, stepped at a fixed step: the simulator node's core."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from airship_model import model
from airship_model.model import Params
from airship_model.scenario import Scenario
from airship_model.vehicle import Vehicle
from airship_sim.environment import Environment
from airship_sim.trim import level_flight_trim

#: The plant stops before the Euler kinematics become singular, rad.
MAX_PITCH_RAD = math.radians(80.0)


class PlantDivergedError(RuntimeError):
    """The simulated airship left the region where the model holds (pitch near 90 deg, NaN)."""


class Odometry(NamedTuple):
    """One odometry sample in the cores' frames: eta (NED, ZYX Euler) and nu (body FRD), with the
    per-axis standard deviations of its noise, stamped with sim time t (s). A named tuple: made
    at 500 Hz, it costs a quarter of what a frozen dataclass does."""

    t: float
    eta: np.ndarray
    nu: np.ndarray
    std: np.ndarray


@njit(cache=True)
def advanced(t: float, x: np.ndarray, command: np.ndarray, step_s: float,
             packed_params: np.ndarray) -> tuple[np.ndarray, bool]:
    """The state one RK4 step of step_s (s) after x at t (s), and whether it is still where the
    model holds (finite, |pitch| <= MAX_PITCH_RAD); its Euler angles wrapped if so."""
    x_next = model.rk4_step(t, x, command, step_s, packed_params)
    valid = model.all_finite(x_next) and abs(x_next[4]) <= MAX_PITCH_RAD
    if valid:
        model.wrap_euler_angles(x_next)
    return x_next, valid


@njit(cache=True)
def with_noise(x: np.ndarray, draw: np.ndarray, std: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """(eta, nu) of state x plus the noise draw (12 standard normal values) scaled by the
    per-axis std, the Euler angles wrapped."""
    eta, nu = np.empty(6), np.empty(6)
    for i in range(6):
        eta[i] = x[i] + draw[i] * std[i]
        nu[i] = x[6 + i] + draw[6 + i] * std[6 + i]
    model.wrap_euler_angles(eta)
    return eta, nu


class Plant:
    """True plant: state x = [eta, nu, applied actuators], sim time t_k = k h.

    At every step k the environment gives the true parameters of t_k; `step` integrates them with
    RK4 from t_k to t_k+1 holding the command.
    """

    def __init__(self, scenario: Scenario, vehicle: Vehicle | None = None) -> None:
        self.scenario = scenario
        self.vehicle = vehicle or scenario.load_vehicle()
        self._packed_nominal_params = model.packed(model.plant_params(self.vehicle))
        self.environment = Environment(scenario, self.vehicle)
        self.step_s = scenario.step_s
        self.k = 0
        start = scenario.initial_state
        trim = level_flight_trim(self.nominal_params, start.speed_m_s)
        self.trim = trim
        self.x = trim.state(np.asarray(start.position_ned_m, dtype=float),
                            math.radians(start.heading_deg))
        self._sample = self.environment.sample(self.t)

    @classmethod
    def compile(cls, scenario: Scenario) -> None:
        """Step a throwaway plant of `scenario` once, so that numba compiles (or loads from its
        cache) the jitted model now rather than in a run's first step."""
        plant = cls(scenario)
        plant.step(np.zeros(6))
        plant.measured_odometry()
        plant.true_lumped_uncertainty()

    @property
    def t(self) -> float:
        """Sim time of the current state, s."""
        return self.k * self.step_s

    @property
    def params(self) -> Params:
        """True plant parameters at the current step (wind included)."""
        return self._sample.params

    @property
    def nominal_params(self) -> Params:
        """The nominal model's parameters (no wind; a view into the packed record)."""
        return self._packed_nominal_params[0]

    def step(self, command: np.ndarray) -> None:
        """Integrate one step with actuator command u (N, rad; clipped and lagged by the plant)."""
        x, valid = advanced(self.t, self.x, command, self.step_s, self._sample.packed_params)
        if not valid:
            raise PlantDivergedError(
                f'the plant diverged at t = {self.t + self.step_s:.3f} s: pitch '
                f'{math.degrees(x[4]):.1f} deg (limit {math.degrees(MAX_PITCH_RAD):.0f}), '
                f'state {np.array2string(x[:12], precision=3)}')
        self.x = x
        self.k += 1
        self._sample = self.environment.sample(self.t)

    def measured_odometry(self) -> Odometry:
        """State as an off-the-shelf navigation filter reports it: true plus seeded white noise."""
        std = self._sample.noise_std
        eta, nu = with_noise(self.x, self.environment.noise_rng.standard_normal(12), std)
        return Odometry(self.t, eta, nu, std.copy())

    def applied_actuators(self) -> np.ndarray:
        """Actuator positions the plant applies now (after limits and lags), N and rad."""
        return self.x[12:].copy()

    def true_lumped_uncertainty(self) -> np.ndarray:
        """What the nominal model misses at the current state, N and N m, body FRD."""
        return model.true_lumped_uncertainty(self.x, self._sample.packed_params,
                                             self._packed_nominal_params)
