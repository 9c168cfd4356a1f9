"""NED/FRD <-> ENU/FLU at the boundary: signs of known cases and physical consistency."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from airship_msgs import frames


def enu_euler(eta: np.ndarray) -> np.ndarray:
    """(yaw, pitch, roll) of base_link in ENU for a NED pose, rad."""
    return Rotation.from_quat(frames.quaternion_from_euler_ned(*eta[3:])).as_euler('ZYX')


def test_known_orientations() -> None:
    north = np.array([0, 0, 0, 0.0, 0.0, 0.0])
    assert enu_euler(north)[0] == pytest.approx(math.pi / 2)            # north is +90 deg in ENU
    east = np.array([0, 0, 0, 0.0, 0.0, math.pi / 2])
    assert enu_euler(east)[0] == pytest.approx(0.0, abs=1e-12)
    nose_up = np.array([0, 0, 0, 0.0, math.radians(10), 0.0])
    assert math.degrees(enu_euler(nose_up)[1]) == pytest.approx(-10.0)  # FLU pitch is nose down
    right_wing_down = np.array([0, 0, 0, math.radians(5), 0.0, 0.0])
    assert math.degrees(enu_euler(right_wing_down)[2]) == pytest.approx(5.0)
    assert frames.yaw_enu_from_ned(0.0) == pytest.approx(math.pi / 2)


def test_positions_and_body_vectors() -> None:
    np.testing.assert_array_equal(frames.position_ned_to_enu([10.0, 2.0, -50.0]), [2.0, 10.0, 50.0])
    np.testing.assert_array_equal(frames.body_frd_to_flu([5.0, 1.0, -0.5]), [5.0, -1.0, 0.5])


def test_round_trip_of_random_poses() -> None:
    rng = np.random.default_rng(0)
    for _ in range(500):
        eta = np.concatenate([rng.normal(0, 50, 3), rng.uniform(-1.2, 1.2, 2),
                              rng.uniform(-math.pi, math.pi, 1)])
        back = frames.euler_ned_from_quaternion(frames.quaternion_from_euler_ned(*eta[3:]))
        np.testing.assert_allclose(back, eta[3:], atol=1e-10)
        position = frames.position_enu_to_ned(frames.position_ned_to_enu(eta[:3]))
        np.testing.assert_allclose(position, eta[:3])


def test_earth_velocity_is_the_same_in_both_conventions() -> None:
    rng = np.random.default_rng(1)
    for _ in range(200):
        phi, theta, psi = rng.uniform(-0.8, 0.8), rng.uniform(-0.8, 0.8), rng.uniform(-3, 3)
        v_frd = rng.normal(size=3)
        v_ned = Rotation.from_euler('ZYX', [psi, theta, phi]).as_matrix() @ v_frd
        quaternion = frames.quaternion_from_euler_ned(phi, theta, psi)
        r_enu_flu = Rotation.from_quat(quaternion).as_matrix()
        np.testing.assert_allclose(r_enu_flu @ frames.body_frd_to_flu(v_frd),
                                   frames.position_ned_to_enu(v_ned), atol=1e-12)


def test_covariances_follow_the_axes() -> None:
    pose = np.diag([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    np.testing.assert_array_equal(np.diag(frames.covariance_ned_to_enu(pose)), [2, 1, 3, 4, 5, 6])
    body = np.zeros((6, 6))
    body[0, 1] = body[1, 0] = 0.5                                        # u-v correlation
    assert frames.covariance_frd_to_flu(body)[0, 1] == -0.5              # v flips sign
    np.testing.assert_array_equal(frames.dof_ned_to_enu([1, 2, 3, 0.1, 0.2, 0.3]),
                                  [2, 1, -3, 0.1, -0.2, -0.3])
