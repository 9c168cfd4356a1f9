"""Core arrays <-> messages: round trips, frame ids, exact stamps."""

from __future__ import annotations

import numpy as np
import pytest

from airship_msgs import contract, convert


def test_stamps_are_exact_nanoseconds() -> None:
    time = convert.stamp(123.456)
    assert (time.sec, time.nanosec) == (123, 456_000_000)
    for k in (0, 1, 7, 99_999, 100_000):
        assert convert.stamp(k * 0.002).nanosec % 2_000_000 == 0
        assert convert.seconds(convert.stamp(k * 0.002)) == pytest.approx(k * 0.002, abs=1e-12)


def test_odometry_round_trip_with_covariance() -> None:
    rng = np.random.default_rng(3)
    eta = np.array([12.0, -4.0, -50.0, 0.05, -0.04, 2.9])
    nu = np.array([5.0, 0.2, -0.1, 0.01, 0.02, -0.03])
    std = rng.uniform(0.01, 0.1, 12)
    message = convert.odometry_message(7.5, eta, nu, std)
    assert message.header.frame_id == contract.ODOM_FRAME
    assert message.child_frame_id == contract.BASE_LINK_FRAME
    assert message.pose.pose.position.z == pytest.approx(50.0)            # altitude up
    assert message.twist.twist.linear.y == pytest.approx(-0.2)            # FLU
    t, eta_back, nu_back, std_back = convert.odometry_arrays(message)
    assert t == 7.5
    np.testing.assert_allclose(eta_back, eta, atol=1e-12)
    np.testing.assert_allclose(nu_back, nu, atol=1e-15)
    np.testing.assert_allclose(std_back, std, atol=1e-15)
    assert convert.quaternion_norm_error(message) < 1e-12


def test_actuators_lumped_uncertainty_wrench_state_and_reference_round_trip() -> None:
    u = np.array([3.7, -0.2, 0.1, 0.05, -0.3, 1.2])
    t, back = convert.actuator_array(convert.actuator_message(2.0, u))
    assert t == 2.0
    np.testing.assert_array_equal(back, u)                                  # no frame change

    d = np.array([1.0, -2.0, 3.0, 0.1, -0.2, 0.3])
    cov = np.diag([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    cov[1, 5] = cov[5, 1] = 0.4
    message = convert.lumped_uncertainty_message(2.0, d, cov)
    assert message.wrench.force.y == 2.0 and message.wrench.torque.z == -0.3
    _, d_back, cov_back = convert.lumped_uncertainty_arrays(message)
    np.testing.assert_allclose(d_back, d)
    np.testing.assert_allclose(cov_back, cov)

    _, tau = convert.wrench_array(convert.wrench_message(2.0, d))
    np.testing.assert_allclose(tau, d)

    s = np.array([0.1, -0.2, 0.3, 0.01, 0.02, -0.03])
    e = np.array([1.0, 2.0, -0.5, 0.0, 0.1, 0.2])
    state = convert.controller_state_message(2.0, 'usmc', s, e, np.array([1, 2, -50, 0, 0, 0.0]),
                                             np.array([True, False, False, False, False, True]))
    assert state.controller == 'usmc' and list(state.saturated) == [True, False, False, False, False, True]
    assert state.desired_pose[2] == 50.0 and state.desired_pose[5] == pytest.approx(np.pi / 2)
    _, s_back, e_back, eta_d_back, saturated_back = convert.controller_state_arrays(state)
    np.testing.assert_allclose(s_back, s)
    np.testing.assert_allclose(e_back, e)
    np.testing.assert_allclose(eta_d_back, [1, 2, -50, 0, 0, 0], atol=1e-12)
    np.testing.assert_array_equal(saturated_back, [1, 0, 0, 0, 0, 1])

    eta_d = np.array([10.0, 20.0, -50.0, 0.0, 0.0, 0.7])
    rates = np.array([4.0, 3.0, 0.0, 0.0, 0.0, 0.1])
    accelerations = np.array([-0.3, 0.4, 0.0, 0.0, 0.0, 0.01])
    reference = convert.reference_message(9.0, eta_d, rates, accelerations)
    assert reference.header.frame_id == contract.ODOM_FRAME
    assert reference.points[0].velocities[0].angular.z == pytest.approx(-0.1)   # yaw rate about up
    t, eta_back, rates_back, acc_back = convert.reference_arrays(reference)
    assert t == 9.0
    np.testing.assert_allclose(eta_back, eta_d, atol=1e-12)
    np.testing.assert_allclose(rates_back, rates)
    np.testing.assert_allclose(acc_back, accelerations)


def test_contract_names_resolve_under_the_namespace() -> None:
    assert contract.ODOM.resolved() == '/airship/odom'
    assert contract.CLOCK.resolved('/blimp2') == '/clock'
    assert contract.ESTIMATE_LUMPED_UNCERTAINTY.resolved('/blimp2') == '/blimp2/estimate/lumped_uncertainty'
    assert {t.name for t in contract.TOPICS if t.truth} == {'truth/odom', 'truth/lumped_uncertainty'}
    assert len({t.name for t in contract.TOPICS}) == len(contract.TOPICS)
