"""Feasibility of a reference: can the actuators make the force that flying it takes?

At one instant the reference gives the NED position rate v (m/s) and acceleration a (m/s^2), the
path heading psi_p and its rate and acceleration (rad, rad/s, rad/s^2). Flown level (roll and
pitch zero) with the heading psi = psi_p + crab, the body moves with nu = [R^T v, 0, 0, psi_p']
and nu_dot = [R^T a - w x R^T v, 0, 0, psi_p''], and the vehicle needs the generalized force
    tau = M nu_dot - F_d(nu) - A(nu_r, 0) - G(eta)      (body FRD, N and N m)
from its actuators, with the model `params` (true CG, aerodynamics and wind, for the analysis;
the estimates, for a reference that adapts). Roll and pitch are left free: the pendulum CG
settles them at small angles, so L and M are not asked of the actuators. The other four are
    X = Fx,   Z = Fz + q CZ4 de,   Y = q CY4 dr + Tt,   N = q CN4 dr + xt Tt,
with q = rho Va^2 / 2. Y and N fix the rudder and the tail rotor (a 2 x 2 system); X and Z share
the vectored main thrust hypot(Fx, Fz) <= T_max (Fx >= 0), Z also the symmetric elevator. The
*utilization* is the largest demand over its limit (the rudder, the tail rotor, the thrust and
the elevator, each against the limit on its side), minimised over the split of Z; the heading
is free, so the crab that needs the least is taken, within MAX_SIDESLIP of the airflow (the
aerodynamic model is one of moderate angles). Y and N nearly coincide (rudder and tail rotor act
close together), so the utilization has a narrow valley in the crab, that of the steady turn's
sideslip: a grid finds it, a golden-section search refines it. Along a reference
(`reference_margins`) the crab changes, by tens of degrees in a corner of a crosswind: a second
pass adds its rate and acceleration to the heading's and takes the best crab near the first
pass's. margin = 1 - utilization: >= 0 feasible.
A backward force, which the thrust (T >= 0, tilt within +-90 deg) cannot give, counts as 1 plus
its share of the full thrust: infeasible, by how much. A side force and a yaw moment out of the
tail rotor's ratio at zero airspeed cannot be made at all: utilization inf, margin MARGIN_FLOOR.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from airship_model import model
from airship_model.model import Params

#: The margin reported for a demand that no deflection of the actuators can meet.
MARGIN_FLOOR = -9.0
#: Headings tried around the path tangent: every half degree within +-90 deg, rad.
CRAB_ANGLES = np.radians(np.arange(-90.0, 90.25, 0.5))
#: The largest sideslip (rad) that a feasible heading may fly with.
MAX_SIDESLIP = math.radians(30.0)
_GOLDEN = 0.5 * (math.sqrt(5.0) - 1.0)


@njit(cache=True)
def _share(demand: float, low: float, high: float) -> float:
    """The fraction of its limit on the demanded side (low <= 0 <= high, low < high). Past a
    zero limit (a backward thrust) it is 1 plus the demand over the range on the other side:
    infeasible, and by how much."""
    if demand >= 0.0:
        return demand / high if high > 0.0 else 1.0 + demand / -low
    return demand / low if low < 0.0 else 1.0 - demand / high


@njit(cache=True)
def required_wrench(velocity_ned: np.ndarray, acceleration_ned: np.ndarray, heading: float,
                    yaw_rate: float, yaw_acceleration: float, params: Params
                    ) -> tuple[np.ndarray, float]:
    """(tau, airspeed): the generalized force (body FRD, N and N m) that level flight with this
    motion and heading (rad) needs of the actuators under `params`, and the airspeed (m/s)."""
    eta = np.zeros(6)
    eta[5] = heading
    rot = model.rotation_body_to_ned(0.0, 0.0, heading)
    nu = np.zeros(6)
    nu_dot = np.zeros(6)
    for i in range(3):
        nu[i] = (rot[0, i] * velocity_ned[0] + rot[1, i] * velocity_ned[1]
                 + rot[2, i] * velocity_ned[2])
        nu_dot[i] = (rot[0, i] * acceleration_ned[0] + rot[1, i] * acceleration_ned[1]
                     + rot[2, i] * acceleration_ned[2])
    nu[5] = yaw_rate
    nu_dot[0] += yaw_rate * nu[1]          # - w x nu_lin with w = (0, 0, r)
    nu_dot[1] -= yaw_rate * nu[0]
    nu_dot[5] = yaw_acceleration
    nu_r = model.air_relative_velocity(eta, nu, params.wind_ned)
    airspeed = math.sqrt(nu_r[0] ** 2 + nu_r[1] ** 2 + nu_r[2] ** 2)
    tau = (model.mat_vec(params.M, nu_dot) - model.coriolis_centrifugal(nu, params)
           - model.aerodynamics(nu_r, np.zeros(6), params) - model.aerostatics(eta, params))
    return tau, airspeed


@njit(cache=True)
def utilization(tau: np.ndarray, airspeed: float, params: Params) -> float:
    """The largest share of an actuator's limit that making tau's X, Y, Z and N takes (module
    docstring); inf when no deflection makes them."""
    p = params
    qbar = 0.5 * p.rho * airspeed * airspeed
    # Lateral: rudder and tail rotor from Y and N.
    det = qbar * (p.CY4 * p.xt - p.CN4)
    if abs(det) > 1e-9:
        rudder = (tau[1] * p.xt - tau[5]) / det
        tail = (qbar * p.CY4 * tau[5] - qbar * p.CN4 * tau[1]) / det
    elif abs(tau[5] - p.xt * tau[1]) < 1e-6:       # no airspeed: the tail rotor alone
        rudder, tail = 0.0, tau[1]
    else:
        return math.inf
    lateral = max(_share(rudder, p.u_min[4], p.u_max[4]), _share(tail, p.u_min[5], p.u_max[5]))
    # Longitudinal: X from the thrust alone, Z split between the thrust and the elevator.
    thrust_max = p.u_max[0]
    if tau[0] < 0.0:
        return max(lateral, _share(tau[0], 0.0, thrust_max), abs(tau[2]) / thrust_max)
    elevator = qbar * abs(p.CZ4) * min(-p.u_min[2], p.u_max[2], -p.u_min[3], p.u_max[3])
    heave = abs(tau[2])
    if elevator <= 0.0:
        return max(lateral, math.hypot(tau[0], heave) / thrust_max)
    if tau[0] / thrust_max >= heave / elevator:
        return max(lateral, tau[0] / thrust_max)
    low, high = 0.0, heave             # the thrust's share of |Z|: balance the two utilizations
    for _ in range(50):
        middle = 0.5 * (low + high)
        if math.hypot(tau[0], middle) / thrust_max < (heave - middle) / elevator:
            low = middle
        else:
            high = middle
    return max(lateral, math.hypot(tau[0], high) / thrust_max)


@njit(cache=True)
def heading_utilization(velocity_ned: np.ndarray, acceleration_ned: np.ndarray, heading: float,
                        yaw_rate: float, yaw_acceleration: float, params: Params) -> float:
    """`utilization` of level flight with this motion and heading (rad); inf past MAX_SIDESLIP."""
    tau, airspeed = required_wrench(velocity_ned, acceleration_ned, heading, yaw_rate,
                                    yaw_acceleration, params)
    if airspeed > 1e-9:
        rot = model.rotation_body_to_ned(0.0, 0.0, heading)
        side = (rot[0, 1] * (velocity_ned[0] - params.wind_ned[0])
                + rot[1, 1] * (velocity_ned[1] - params.wind_ned[1]))
        if abs(side) > airspeed * math.sin(MAX_SIDESLIP):
            return math.inf
    return utilization(tau, airspeed, params)


@njit(cache=True)
def reference_margin(velocity_ned: np.ndarray, acceleration_ned: np.ndarray, path_heading: float,
                     yaw_rate: float, yaw_acceleration: float, params: Params,
                     crab_angles: np.ndarray) -> tuple[float, float]:
    """(margin, crab): 1 - the least utilization over the headings path_heading + crab, and the
    crab (rad, > 0 nose right of the path) that needs it; margin MARGIN_FLOOR if none works.
    `crab_angles` is an even grid; the best of it is refined within one spacing."""
    best, best_crab = math.inf, 0.0
    for crab in crab_angles:
        need = heading_utilization(velocity_ned, acceleration_ned, path_heading + crab, yaw_rate,
                                   yaw_acceleration, params)
        if need < best or (need == best and abs(crab) < abs(best_crab)):
            best, best_crab = need, crab
    if best == math.inf:
        return MARGIN_FLOOR, 0.0
    spacing = crab_angles[1] - crab_angles[0] if len(crab_angles) > 1 else 0.0
    low, high = best_crab - spacing, best_crab + spacing
    for _ in range(30):
        left = high - _GOLDEN * (high - low)
        right = low + _GOLDEN * (high - low)
        if (heading_utilization(velocity_ned, acceleration_ned, path_heading + left, yaw_rate,
                                yaw_acceleration, params)
                < heading_utilization(velocity_ned, acceleration_ned, path_heading + right,
                                      yaw_rate, yaw_acceleration, params)):
            high = right
        else:
            low = left
    crab = 0.5 * (low + high)
    need = heading_utilization(velocity_ned, acceleration_ned, path_heading + crab, yaw_rate,
                               yaw_acceleration, params)
    if need < best:
        best, best_crab = need, crab
    return max(MARGIN_FLOOR, 1.0 - best), best_crab


#: Crab offsets tried in the second pass of `reference_margins`, rad.
_NEAR = np.radians(np.arange(-2.0, 2.25, 0.5))
#: The crab series is smoothed over this many samples before it is differentiated.
_SMOOTHING = 9


def reference_margins(t: np.ndarray, velocity_ned: np.ndarray, acceleration_ned: np.ndarray,
                      path_heading: np.ndarray, path_yaw_rate: np.ndarray,
                      path_yaw_acceleration: np.ndarray, params: list[Params],
                      crab_angles: np.ndarray = CRAB_ANGLES) -> tuple[np.ndarray, np.ndarray]:
    """(margin, crab) at the times t (s, increasing) of a reference (rows of NED m/s, m/s^2;
    rad, rad/s, rad/s^2) under the plant `params` of each time (module docstring), the first pass
    over `crab_angles`. A row with a NaN gives NaN."""
    count = len(t)
    margin, crab = np.full(count, np.nan), np.full(count, np.nan)
    known = np.all(np.isfinite(np.column_stack([velocity_ned, acceleration_ned, path_heading,
                                                path_yaw_rate, path_yaw_acceleration])), axis=1)
    rows = np.flatnonzero(known)
    for i in rows:
        margin[i], crab[i] = reference_margin(velocity_ned[i], acceleration_ned[i], path_heading[i],
                                              path_yaw_rate[i], path_yaw_acceleration[i],
                                              params[i], crab_angles)
    if count < _SMOOTHING:
        return margin, crab
    kernel = np.ones(_SMOOTHING) / _SMOOTHING
    smooth = np.convolve(np.pad(crab, _SMOOTHING // 2, mode='edge'), kernel, mode='valid')
    crab_rate = np.gradient(smooth, t)
    crab_acceleration = np.gradient(crab_rate, t)
    for i in rows:
        if np.isfinite(crab_acceleration[i]):
            margin[i], crab[i] = reference_margin(
                velocity_ned[i], acceleration_ned[i], path_heading[i],
                path_yaw_rate[i] + crab_rate[i], path_yaw_acceleration[i] + crab_acceleration[i],
                params[i], smooth[i] + _NEAR)
    return margin, crab
