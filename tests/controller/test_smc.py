"""The sliding mode law: one code path for SMC and USMC, switching functions as options."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from airship_controller.smc import (
    SlidingModeController,
    lagged_tilt,
    load_controller_config,
    saturation,
    turn_side_force,
)
from airship_controller.trajectory import Reference
from airship_model.model import plant_params
from airship_model.vehicle import Vehicle


def state_and_reference(seed: int) -> tuple[np.ndarray, np.ndarray, Reference]:
    rng = np.random.default_rng(seed)
    eta = np.array([1.0, -0.5, -50.2, 0.02, -0.03, 0.1]) + rng.normal(0, 0.05, 6)
    nu = np.array([5.0, 0.1, -0.05, 0.01, 0.0, 0.02]) + rng.normal(0, 0.02, 6)
    reference = Reference(0.0, np.array([0.0, 0.0, -50.0, 0.0, 0.0, 0.05]),
                          np.array([5.0, 0.2, 0.0, 0.0, 0.0, 0.01]), np.zeros(6))
    return eta, nu, reference


def test_usmc_without_an_estimate_is_the_smc(vehicle: Vehicle) -> None:
    smc = SlidingModeController(vehicle, load_controller_config(kind='smc'))
    usmc = SlidingModeController(vehicle, load_controller_config(kind='usmc'))
    for seed in range(10):
        eta, nu, reference = state_and_reference(seed)
        a = smc.command(0, eta, nu, reference, np.ones(6))        # the SMC ignores it
        b = usmc.command(0, eta, nu, reference, np.zeros(6))
        np.testing.assert_array_equal(a.command, b.command)
        np.testing.assert_array_equal(a.wrench, b.wrench)


def test_usmc_subtracts_the_estimate_from_the_wrench(vehicle: Vehicle) -> None:
    estimate = np.array([2.0, 0.0, -1.0, 0.3, 0.5, 0.0])            # no d_Y: same heading reference
    smc = SlidingModeController(vehicle, load_controller_config(kind='smc'))
    usmc = SlidingModeController(vehicle, load_controller_config(kind='usmc'))
    eta, nu, reference = state_and_reference(3)
    a = smc.command(0, eta, nu, reference, estimate)
    b = usmc.command(0, eta, nu, reference, estimate)
    np.testing.assert_allclose(a.wrench - b.wrench, estimate, atol=1e-12)


def test_a_side_uncertainty_turns_the_usmc_heading_reference_into_the_wind(vehicle: Vehicle
                                                                          ) -> None:
    usmc = SlidingModeController(vehicle, load_controller_config(kind='usmc'))
    eta, nu, reference = state_and_reference(4)
    calm = SlidingModeController(vehicle, load_controller_config(kind='usmc')).command(
        0, eta, nu, reference, np.zeros(6))
    pushed_left = usmc.command(0, eta, nu, reference, np.array([0, -10.0, 0, 0, 0, 0]))
    assert pushed_left.eta_d[5] > calm.eta_d[5] + 0.05              # crab to the right


def test_both_controllers_lead_the_heading_into_a_turn(vehicle: Vehicle) -> None:
    # On the reference of a right turn (north at 5 m/s, 0.2 rad/s: 1 m/s^2 towards the east),
    # flown exactly, the heading reference leads the path by the sideslip whose side force is
    # the turn's centripetal need.
    reference = Reference(0.0, np.array([0.0, 0.0, -50.0, 0.0, 0.0, 0.0]),
                          np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.2]),
                          np.array([0.0, 1.0, 0.0, 0.0, 0.0, 0.0]))
    nu = np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.2])
    turn = turn_side_force(reference.eta, reference.eta_dot, reference.eta_ddot,
                           plant_params(vehicle))
    assert turn > 0.0                                                # to the right: inwards
    for kind in ('smc', 'usmc'):
        controller = SlidingModeController(vehicle, load_controller_config(kind=kind))
        lead = controller.command(0, reference.eta, nu, reference, np.zeros(6)).eta_d[5]
        qbar = 0.5 * vehicle.rho * 5.0**2
        assert lead == pytest.approx(turn / (qbar * abs(2.0 * (vehicle.CY1 + vehicle.CY2))))
        assert 0.02 < lead < math.radians(30.0)
    straight = Reference(0.0, reference.eta, np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
                         np.zeros(6))
    assert turn_side_force(straight.eta, straight.eta_dot, straight.eta_ddot,
                           plant_params(vehicle)) == pytest.approx(0.0, abs=1e-9)


def test_the_stamp_is_integer_nanoseconds(vehicle: Vehicle) -> None:
    """Seconds where nanoseconds belong would make every low-pass stand still; refused."""
    controller = SlidingModeController(vehicle, load_controller_config(kind='usmc'))
    eta, nu, reference = state_and_reference(0)
    with pytest.raises(TypeError, match='integer nanoseconds'):
        controller.command(0.002, eta, nu, reference, np.zeros(6))
    controller.command(np.int64(2_000_000), eta, nu, reference, np.zeros(6))


def test_each_dof_of_the_estimate_has_its_own_lag(vehicle: Vehicle) -> None:
    lags = (0.3, 0.3, 0.3, 0.3, 0.3, 0.05)
    usmc = SlidingModeController(vehicle, load_controller_config(kind='usmc',
                                                                 estimate_filter_s=lags))
    eta, nu, reference = state_and_reference(0)
    usmc.command(0, eta, nu, reference, np.zeros(6))
    usmc.command(100_000_000, eta, nu, reference, np.ones(6))     # a unit step, 0.1 s later
    np.testing.assert_allclose(usmc._state[:6], 1.0 - np.exp(-0.1 / np.array(lags)))


def test_the_tilt_lags_by_more_the_smaller_the_thrust(vehicle: Vehicle) -> None:
    config = load_controller_config()
    for thrust_N in (3.7, vehicle.u_max[0]):
        lag_s = config.tilt_lag_s_N2 / thrust_N**2
        assert lagged_tilt(0.0, 1.0, thrust_N, lag_s, config.tilt_lag_s_N2) == pytest.approx(
            1.0 - math.exp(-1.0))
    assert 0.1 < config.tilt_lag_s_N2 / 3.7**2 < 0.5                # ~0.3 s at the trim thrust
    assert config.tilt_lag_s_N2 / vehicle.u_max[0]**2 < 0.01        # at full thrust, none


def vertical_wrench(controller: SlidingModeController, depth_error_m: float) -> float:
    """Z of the wrench on the reference but for a depth error (no velocity error: s = Lambda e)."""
    reference = Reference(0.0, np.array([0.0, 0.0, -50.0, 0.0, 0.0, 0.0]),
                          np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.0]), np.zeros(6))
    eta = reference.eta + np.array([0.0, 0.0, depth_error_m, 0.0, 0.0, 0.0])
    nu = np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    return float(controller.command(0, eta, nu, reference, np.zeros(6)).wrench[2])


@pytest.mark.parametrize('switching', ['sign', 'sat', 'tanh'])
def test_far_from_the_surface_every_switching_function_saturates(vehicle: Vehicle,
                                                                 switching: str) -> None:
    config = load_controller_config(kind='smc', switching=switching)
    controller = SlidingModeController(vehicle, config)
    assert vertical_wrench(controller, 20.0) == pytest.approx(vertical_wrench(controller, 40.0),
                                                              rel=1e-5)


def test_near_the_surface_sign_switches_the_full_gain_and_sat_does_not(vehicle: Vehicle) -> None:
    def jump(switching: str) -> float:
        config = load_controller_config(kind='smc', switching=switching)
        controller = SlidingModeController(vehicle, config)
        return abs(vertical_wrench(controller, 0.01) - vertical_wrench(controller, -0.01))

    assert jump('sign') > 50 * jump('sat')
    assert jump('tanh') == pytest.approx(jump('sat'), rel=0.05)


@given(st.lists(st.integers(-2, 2), min_size=6, max_size=6))
def test_an_actuator_at_a_limit_is_saturated_but_idle_thrust_is_not(offsets: list[int]) -> None:
    """Each actuator below, at, inside or above its limits (offsets -2 to 2): flagged when at or
    beyond one, except zero thrust; `any` says whether one is flagged."""
    u_min = np.array([0.0, -1.0, -0.5, -0.5, -2.0, -1.0])
    u_max = np.array([8.0, 1.0, 0.5, 0.5, 2.0, 1.0])
    at_u_min, at_u_max = u_min + 1e-9, u_max - 1e-9
    command = np.select([np.array(offsets) == k for k in (-2, -1, 0, 1, 2)],
                        [u_min - 1.0, u_min, (u_min + u_max) / 2, u_max, u_max + 1.0])
    flags, any_saturated = saturation(command, at_u_min, at_u_max)
    expected = [abs(k) >= 1 for k in offsets]
    expected[0] = expected[0] and command[0] > 0.0
    assert flags.tolist() == expected and any_saturated == any(expected)
