"""Feasibility of a reference: known answers (trim in still air, a turn in a tailwind as fast as
the ground speed), and the utilization against admissible actuator settings."""

from __future__ import annotations

import itertools
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from airship_controller.feasibility import (
    CRAB_ANGLES,
    MARGIN_FLOOR,
    reference_margin,
    reference_margins,
    required_wrench,
    utilization,
)
from airship_model import model
from airship_sim.trim import level_flight_trim

SPEED = 5.0          # ground speed, m/s
CORNER = 25.0        # apex radius of the paper's corners, m


def margin_of(params: np.void, lateral_acceleration: float, wind_ned: tuple[float, float],
              ) -> tuple[float, float]:
    """(margin, crab) of flying north at SPEED with this lateral acceleration (m/s^2, > 0 to the
    right, a right turn) in this wind (NED, m/s)."""
    flown = params.copy()
    flown['wind_ned'] = [*wind_ned, 0.0]
    return reference_margin(np.array([SPEED, 0.0, 0.0]), np.array([0.0, lateral_acceleration, 0.0]),
                            0.0, lateral_acceleration / SPEED, 0.0, flown, CRAB_ANGLES)


def test_trim_in_still_air_needs_only_the_trim_thrust(params: np.void) -> None:
    margin, crab = margin_of(params, 0.0, (0.0, 0.0))
    trim = level_flight_trim(params, SPEED)          # solved separately, with the pitch free
    assert margin > 0.8
    assert math.isclose(margin, 1.0 - trim.thrust_N / params['u_max'][0], abs_tol=0.01)
    assert abs(crab) < math.radians(0.5)


def test_the_paper_corner_in_still_air_is_feasible(params: np.void) -> None:
    margin, crab = margin_of(params, SPEED**2 / CORNER, (0.0, 0.0))
    assert 0.2 < margin < 0.9
    assert 0.0 < crab < math.radians(15.0)        # nose into the turn: the hull's sideslip lift


def test_a_tailwind_as_fast_as_the_ground_speed_makes_the_turn_infeasible(params: np.void) -> None:
    straight, _ = margin_of(params, 0.0, (SPEED, 0.0))
    turn, _ = margin_of(params, SPEED**2 / CORNER, (SPEED, 0.0))
    assert straight > 0.99                         # drifting with the air needs nothing
    assert turn == MARGIN_FLOOR                    # no airspeed: no side force to turn with


def test_the_turn_margin_shrinks_as_the_tailwind_grows(params: np.void) -> None:
    margins = [margin_of(params, SPEED**2 / CORNER, (wind, 0.0))[0]
               for wind in (0.0, 1.0, 2.0, 3.0)]
    assert all(later < earlier for earlier, later in itertools.pairwise(margins))
    assert margins[0] > 0.0 > margins[-1]


@settings(max_examples=60, deadline=None)
@given(rudder=st.floats(-0.5, 0.5), tail=st.floats(-2.3, 2.3), thrust=st.floats(0.0, 30.0),
       tilt=st.floats(-1.5, 1.5), elevator=st.floats(-0.5, 0.5), airspeed=st.floats(1.0, 8.0))
def test_a_wrench_that_admissible_actuators_make_needs_no_more_than_they_use(
        params: np.void, rudder: float, tail: float, thrust: float, tilt: float, elevator: float,
        airspeed: float) -> None:
    # Only forward thrust is in the model's reach (Fx >= 0).
    fx, fz = thrust * abs(math.cos(tilt)), -thrust * math.sin(tilt)
    qbar = 0.5 * params['rho'] * airspeed**2
    tau = np.zeros(6)
    tau[0] = fx
    tau[1] = qbar * params['CY4'] * rudder + tail
    tau[2] = fz + qbar * params['CZ4'] * elevator
    tau[5] = qbar * params['CN4'] * rudder + params['xt'] * tail
    used = max(abs(rudder) / params['u_max'][4], abs(tail) / params['u_max'][5],
               math.hypot(fx, fz) / params['u_max'][0], abs(elevator) / params['u_max'][2])
    assert utilization(tau, airspeed, params) <= used + 1e-9


def test_a_backward_force_is_infeasible_by_its_share_of_the_thrust(params: np.void) -> None:
    tau = np.zeros(6)
    tau[0] = -0.1 * params['u_max'][0]
    assert math.isclose(utilization(tau, 5.0, params), 1.1)


def test_the_required_wrench_of_trim_is_the_trim_thrust(params: np.void) -> None:
    trim = level_flight_trim(params, SPEED)
    tau, airspeed = required_wrench(np.array([SPEED, 0.0, 0.0]), np.zeros(3), 0.0, 0.0, 0.0, params)
    assert airspeed == SPEED
    # Level flight (pitch zero) needs the trim's axial force; the trim's pitch differs slightly.
    assert math.isclose(tau[0], trim.thrust_N * math.cos(trim.theta), rel_tol=0.05)
    assert abs(tau[1]) < 1e-9 and abs(tau[5]) < 1e-9
    np.testing.assert_allclose(model.aerostatics(np.zeros(6), params)[:3], 0.0, atol=1e-3)


def test_along_a_steady_reference_the_second_pass_changes_nothing(params: np.void) -> None:
    count = 30
    t = np.arange(count) * 0.1
    velocity = np.tile([SPEED, 0.0, 0.0], (count, 1))
    acceleration = np.tile([0.0, SPEED**2 / CORNER, 0.0], (count, 1))
    rate = np.full(count, SPEED / CORNER)
    margins, crabs = reference_margins(t, velocity, acceleration, np.zeros(count), rate,
                                       np.zeros(count), [params] * count)
    single = margin_of(params, SPEED**2 / CORNER, (0.0, 0.0))
    np.testing.assert_allclose(margins, single[0], atol=1e-6)
    np.testing.assert_allclose(crabs, single[1], atol=1e-4)
