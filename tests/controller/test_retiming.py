"""The feasible reference (our extension): the wind recovered from a lumped uncertainty, the
path unchanged where it is feasible, re-timed within its acceleration where it is not."""

from __future__ import annotations

import math

import numpy as np

from airship_controller.retiming import ReferenceRetimer, wind_from_lumped_uncertainty
from airship_controller.trajectory import make_trajectory
from airship_model import model
from airship_model.scenario import ReferenceRetiming, load_scenario

STEP_S = 0.002


def test_the_wind_is_recovered_from_the_lumped_uncertainty_it_causes(params: np.void) -> None:
    eta = np.array([0.0, 0.0, -50.0, 0.02, -0.03, math.radians(30.0)])
    nu = np.array([4.8, 0.3, 0.1, 0.0, 0.0, 0.05])
    for wind in ([2.0, -1.0, 0.0], [-3.0, 2.5, 0.0], [0.5, 0.0, 0.0]):
        nu_r = model.air_relative_velocity(eta, nu, np.array(wind))
        lumped = (model.aerodynamics(nu_r, np.zeros(6), params)
                  - model.aerodynamics(nu, np.zeros(6), params))
        found = wind_from_lumped_uncertainty(eta, nu, lumped, params, np.zeros(3))
        np.testing.assert_allclose(found, wind, atol=1e-3)


def fly(retimer: ReferenceRetimer, seconds: float, wind_ned: np.ndarray, params: np.void
        ) -> list:
    """The references of `seconds` of steps, the estimates being those of a vehicle on the
    reference in `wind_ned` (its lumped uncertainty: the aerodynamics the wind adds)."""
    references, estimate = [], None
    for k in range(round(seconds / STEP_S)):
        reference = retimer.reference(k * STEP_S, *(estimate or (None, None, None)))
        references.append(reference)
        eta = reference.eta.copy()
        nu = np.zeros(6)
        rot = model.rotation_body_to_ned(0.0, 0.0, eta[5])
        nu[:3] = rot.T @ reference.eta_dot[:3]
        nu_r = model.air_relative_velocity(eta, nu, wind_ned)
        lumped = (model.aerodynamics(nu_r, np.zeros(6), params)
                  - model.aerodynamics(nu, np.zeros(6), params))
        estimate = (eta, nu, lumped)
    return references


def test_in_still_air_the_retimed_reference_is_the_path(params: np.void) -> None:
    path = make_trajectory(load_scenario('paper').trajectory).path
    retimer = ReferenceRetimer(path, ReferenceRetiming(enabled=True), params)
    for reference in fly(retimer, 40.0, np.zeros(3), params)[::250]:   # through the first corner
        fixed = path.reference(reference.t)
        np.testing.assert_allclose(reference.eta, fixed.eta, atol=1e-6)
        np.testing.assert_allclose(reference.eta_dot, fixed.eta_dot, atol=1e-9)


def test_where_no_speed_has_the_margin_the_path_keeps_its_own(params: np.void) -> None:
    # 3 m/s of tailwind 20 m before the first corner: the corner is infeasible at every speed of
    # 3-7 m/s, 6 m/s the least so; the plan is the path's speed, not the least bad one.
    path = make_trajectory(load_scenario('paper').trajectory).path
    config = ReferenceRetiming(enabled=True)
    retimer = ReferenceRetimer(path, config, params)
    retimer.distance_m, retimer.wind_ned = 90.0, np.array([3.0, 0.0, 0.0])
    speeds = path.speed_m_s * np.linspace(config.min_speed_factor, config.max_speed_factor, 5)
    margins = [retimer.margin_at(speed) for speed in speeds]
    assert max(margins) < 0.0
    assert speeds[int(np.argmax(margins))] != path.speed_m_s
    assert retimer.plan() == path.speed_m_s


def test_a_leg_that_lacks_margin_is_flown_slower_at_the_acceleration_limit(params: np.void) -> None:
    # Level flight at 5 m/s in still air needs 12 % of the thrust (margin 0.88), at 4 m/s 7.5 %:
    # asking for 0.9 on the first leg (the look-ahead short of its corner) slows it to 4 m/s.
    path = make_trajectory(load_scenario('paper').trajectory).path
    config = ReferenceRetiming(enabled=True, margin=0.9, lookahead_m=5.0)
    retimer = ReferenceRetimer(path, config, params)
    references = fly(retimer, 14.0, np.zeros(3), params)
    speeds = np.array([np.hypot(*r.eta_dot[:2]) for r in references])
    assert math.isclose(retimer.target_m_s, 4.0)
    assert abs(speeds[-1] - 4.0) < 1e-9                            # 1 m/s at 0.1 m/s^2: 10 s
    assert np.all(np.diff(speeds) <= 1e-12)
    assert np.all(np.abs(np.diff(speeds)) <= config.max_acceleration_m_s2 * STEP_S + 1e-12)
    along = [r.eta_ddot[:2] @ r.eta_dot[:2] / np.hypot(*r.eta_dot[:2]) for r in references[1:]]
    assert min(along) >= -config.max_acceleration_m_s2 - 1e-9       # the reference says so too
    distance = np.sum(np.hypot(*np.diff([r.eta[:2] for r in references], axis=0).T))
    assert abs(distance - retimer.distance_m) < 1e-3 * retimer.distance_m
