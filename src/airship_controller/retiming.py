"""A feasible reference (our extension, `ReferenceRetiming`): the path re-timed to the wind.

Every REPLAN_S the generator estimates the wind from the observer's state and lumped
uncertainty, and takes as its target the speed closest to the path's (among `CANDIDATES`
between the configured factors of it) whose feasibility margin (`feasibility.reference_margins`,
crab rates included; nominal model, the estimated wind) stays at least `margin` at every one of
`LOOKAHEAD_POINTS` along the next `lookahead_m` of path; if none does, the path's own speed. A
speed that only makes the infeasibility smaller is not taken: on the wind envelope at 2 m/s the
least infeasible speed was the fastest, which the controller flies worse (7 of 8 cases had a
larger error, 2026-12-18). The reference's
speed follows the target within `max_acceleration_m_s2`, and its distance along the path is the
integral of that speed, so the reference stays continuous and C1 in time.

The wind estimate: in a steady wind the lumped uncertainty is the aerodynamic force the nominal
model misses by taking the ground velocity for the airspeed, d = A(nu - R^T w) - A(nu). The wind
w (NED, horizontal) is the least-squares fit of that to d's X, Y and N (Gauss-Newton). A model
error (a CG shift, scaled aerodynamics) is then seen as some wind: the estimate is of the
airflow the lumped uncertainty explains, which is what the margin needs.
"""

from __future__ import annotations

import math

import numpy as np

from airship_controller.feasibility import reference_margins
from airship_controller.trajectory import Path2D, Reference
from airship_model import model
from airship_model.model import Params
from airship_model.scenario import ReferenceRetiming

#: Period of the speed planning, s.
REPLAN_S = 0.5
#: Speed factors tried between the configured limits.
CANDIDATES = 5
#: Points along the look-ahead at which a speed is judged (enough for the crab's rate).
LOOKAHEAD_POINTS = 16
#: The crab grid of the planning (coarser than the analysis': it runs in the loop), rad.
PLANNING_CRABS = np.radians(np.arange(-60.0, 60.5, 1.0))
#: The fitted axes of the lumped uncertainty: X, Y, N.
_FITTED = np.array([0, 1, 5])


def wind_from_lumped_uncertainty(eta: np.ndarray, nu: np.ndarray,
                                 lumped_uncertainty: np.ndarray, params: Params,
                                 guess: np.ndarray, iterations: int = 5) -> np.ndarray:
    """The horizontal wind (NED, m/s, [north, east, 0]) that explains the lumped uncertainty
    (body FRD, N and N m) at the estimated state (module docstring), from `guess`."""
    still = model.aerodynamics(nu, np.zeros(6), params)[_FITTED]

    def residual(wind: np.ndarray) -> np.ndarray:
        nu_r = model.air_relative_velocity(eta, nu, wind)
        return model.aerodynamics(nu_r, np.zeros(6), params)[_FITTED] - still - \
            lumped_uncertainty[_FITTED]

    wind = np.array([guess[0], guess[1], 0.0])
    step = 1e-4
    for _ in range(iterations):
        error = residual(wind)
        jacobian = np.empty((3, 2))
        for j in range(2):
            moved = wind.copy()
            moved[j] += step
            jacobian[:, j] = (residual(moved) - error) / step
        change, *_ = np.linalg.lstsq(jacobian, -error, rcond=None)
        wind[:2] += change
        if math.hypot(*change) < 1e-3:
            break
    return wind if np.all(np.isfinite(wind)) else np.zeros(3)


class ReferenceRetimer:
    """The path flown at a speed planned against the estimated wind (module docstring)."""

    def __init__(self, path: Path2D, config: ReferenceRetiming, params: Params) -> None:
        self.path = path
        self.config = config
        self.params = params.copy()
        self.distance_m = 0.0
        self.speed_m_s = path.speed_m_s
        self.target_m_s = path.speed_m_s
        self.wind_ned = np.zeros(3)
        self._last_t: float | None = None
        self._planned_t = -math.inf

    def margin_at(self, speed_m_s: float) -> float:
        """The least margin over the look-ahead at this speed (m/s) in the estimated wind."""
        self.params['wind_ned'] = self.wind_ned
        ahead = np.linspace(0.0, self.config.lookahead_m, LOOKAHEAD_POINTS)
        points = [self.path.at(self.distance_m + s, speed_m_s, 0.0, 0.0) for s in ahead]
        eta = np.array([p.eta for p in points])
        eta_dot = np.array([p.eta_dot for p in points])
        eta_ddot = np.array([p.eta_ddot for p in points])
        margins, _ = reference_margins(ahead / speed_m_s, eta_dot[:, :3], eta_ddot[:, :3],
                                       eta[:, 5], eta_dot[:, 5], eta_ddot[:, 5],
                                       [self.params] * LOOKAHEAD_POINTS, PLANNING_CRABS)
        return float(np.min(margins))

    def plan(self) -> float:
        """The target speed (m/s): the one closest to the path's with the margin asked for,
        else the path's (module docstring)."""
        nominal = self.path.speed_m_s
        factors = np.linspace(self.config.min_speed_factor, self.config.max_speed_factor,
                              CANDIDATES)
        for speed in sorted(nominal * factors, key=lambda speed: abs(speed - nominal)):
            if self.margin_at(speed) >= self.config.margin:
                return float(speed)
        return float(nominal)

    def reference(self, t: float, eta: np.ndarray | None, nu: np.ndarray | None,
                  lumped_uncertainty: np.ndarray | None) -> Reference:
        """The reference at time t (s), after the estimated state (NED, body FRD) and lumped
        uncertainty (N, N m) of the step before (None before the first estimate)."""
        if (eta is not None and nu is not None and lumped_uncertainty is not None
                and t - self._planned_t >= REPLAN_S - 1e-9):
            self.wind_ned = wind_from_lumped_uncertainty(eta, nu, lumped_uncertainty,
                                                         self.params, self.wind_ned)
            self.target_m_s = self.plan()
            self._planned_t = t
        dt = 0.0 if self._last_t is None else t - self._last_t
        self._last_t = t
        limit = self.config.max_acceleration_m_s2 * dt
        change = min(limit, max(-limit, self.target_m_s - self.speed_m_s))
        self.distance_m += (self.speed_m_s + 0.5 * change) * dt
        self.speed_m_s += change
        rate = change / dt if dt > 0 else 0.0
        return self.path.at(self.distance_m, self.speed_m_s, rate, t)
