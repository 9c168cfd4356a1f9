"""Level-flight trim of the plant: the state and actuators that keep it in steady straight
flight."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import fsolve

from airship_model import model
from airship_model.config import ConfigError
from airship_model.model import Params

#: Below this airspeed the surfaces have no authority: trim is rest with zero input, m/s.
HOVER_SPEED_M_S = 0.1


@dataclass(frozen=True)
class Trim:
    """Steady level flight at `speed_m_s` along heading `psi` (rad): pitch theta (rad), and
    actuators u = [T, 0, de, de, 0, 0] (N, rad) with the tilt, rudder and tail rotor at zero."""

    speed_m_s: float
    theta: float
    thrust_N: float
    elevator: float

    @property
    def actuators(self) -> np.ndarray:
        """The trim actuator vector u."""
        return np.array([self.thrust_N, 0.0, self.elevator, self.elevator, 0.0, 0.0])

    def state(self, position_ned: np.ndarray, psi: float) -> np.ndarray:
        """Plant state x = [eta, nu, applied actuators] in this trim at `position_ned` (m)."""
        x = np.zeros(model.STATE_SIZE)
        x[:3] = position_ned
        x[4] = self.theta
        x[5] = psi
        x[6] = self.speed_m_s * np.cos(self.theta)
        x[8] = self.speed_m_s * np.sin(self.theta)
        x[12:] = self.actuators
        return x


def level_flight_trim(params: Params, speed_m_s: float) -> Trim:
    """Solve X = Z = M = 0 for (T, de, theta) in level flight at `speed_m_s` through still air.

    Level flight means the velocity is horizontal: body u = V cos(theta), w = V sin(theta), so
    alpha = theta. Raises `ConfigError` (the scenario asks for a flight the vehicle cannot make)
    when no trim exists within the actuator limits.
    """
    if speed_m_s < HOVER_SPEED_M_S:
        return Trim(speed_m_s, 0.0, 0.0, 0.0)

    def residual(unknowns: np.ndarray) -> np.ndarray:
        thrust, elevator, theta = unknowns
        x = Trim(speed_m_s, theta, thrust, elevator).state(np.zeros(3), 0.0)
        nu_dot = model.dynamics(x[:6], x[6:12], x[12:], params, np.zeros(6))
        return nu_dot[[0, 2, 4]]

    solution, _, converged, message = fsolve(residual, np.array([1.0, 0.0, 0.0]),
                                                full_output=True, xtol=1e-12)
    trim = Trim(speed_m_s, float(solution[2]), float(solution[0]), float(solution[1]))
    limits_ok = (params['u_min'][0] <= trim.thrust_N <= params['u_max'][0]
                 and params['u_min'][2] <= trim.elevator <= params['u_max'][2])
    if converged != 1 or not limits_ok:
        raise ConfigError(f'initial_state.speed_m_s: no level-flight trim at {speed_m_s} m/s '
                          f'within the actuator limits (T = {trim.thrust_N:.3g} N, de = '
                          f'{np.degrees(trim.elevator):.3g} deg; {message.strip()})')
    return trim
