"""Frames at the ROS boundary: the cores' NED earth / FRD body <-> REP 103 ENU / FLU.

This module is the one place where frames change. The cores use eta = [x, y, z, phi, theta,
psi] (NED position m, ZYX Euler angles rad, body FRD -> NED) and body vectors in FRD; topics use
ENU positions in `odom`, quaternions of base_link (FLU) in `odom`, and body vectors in FLU.
Pure numpy/scipy: no ROS import.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

#: NED <-> ENU axes (its own inverse): (north, east, down) -> (east, north, up).
NED_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: FRD <-> FLU axes (its own inverse): (forward, right, down) -> (forward, left, up).
FRD_FLU = np.diag([1.0, -1.0, -1.0])
#: Per-DOF sign of a difference or rate of [roll, pitch, yaw] going from NED/FRD to ENU/FLU.
ANGLE_RATE_SIGNS = np.array([1.0, -1.0, -1.0])


def position_ned_to_enu(position_ned: np.ndarray) -> np.ndarray:
    """(north, east, down) m -> (east, north, up) m."""
    return NED_ENU @ np.asarray(position_ned, dtype=float)


position_enu_to_ned = position_ned_to_enu  # the same permutation both ways


def body_frd_to_flu(vector_frd: np.ndarray) -> np.ndarray:
    """A body 3-vector (velocity, rate, force, torque) FRD -> FLU."""
    return FRD_FLU @ np.asarray(vector_frd, dtype=float)


body_flu_to_frd = body_frd_to_flu


def quaternion_from_euler_ned(phi: float, theta: float, psi: float) -> np.ndarray:
    """Orientation of base_link (FLU) in ENU, as (x, y, z, w), from ZYX Euler angles (rad) of
    FRD in NED."""
    r_ned_frd = Rotation.from_euler('ZYX', [psi, theta, phi]).as_matrix()
    return Rotation.from_matrix(NED_ENU @ r_ned_frd @ FRD_FLU).as_quat()


def euler_ned_from_quaternion(quaternion_xyzw: np.ndarray) -> np.ndarray:
    """ZYX Euler angles [phi, theta, psi] (rad) of FRD in NED from a base_link-in-ENU (x, y, z, w)
    quaternion (normalised here)."""
    r_enu_flu = Rotation.from_quat(np.asarray(quaternion_xyzw, dtype=float)).as_matrix()
    psi, theta, phi = Rotation.from_matrix(NED_ENU @ r_enu_flu @ FRD_FLU).as_euler('ZYX')
    return np.array([phi, theta, psi])


def yaw_enu_from_ned(psi: float) -> float:
    """Heading clockwise from north (NED yaw) -> yaw counter-clockwise from east (ENU), rad."""
    return float(np.arctan2(np.cos(psi), np.sin(psi)))


def dof_ned_to_enu(vector: np.ndarray) -> np.ndarray:
    """A per-DOF difference or rate [x, y, z, roll, pitch, yaw] (tracking error, sliding
    surface) NED/FRD -> ENU/FLU: position part permuted, pitch and yaw negated."""
    vector = np.asarray(vector, dtype=float)
    return np.concatenate([NED_ENU @ vector[:3], ANGLE_RATE_SIGNS * vector[3:]])


def covariance_ned_to_enu(covariance: np.ndarray) -> np.ndarray:
    """6x6 covariance of [position, small rotation] NED/FRD -> ENU/FLU (position about the earth
    axes, rotation about the body axes: the permutation and sign flips of the axes)."""
    axes = np.zeros((6, 6))
    axes[:3, :3] = NED_ENU
    axes[3:, 3:] = FRD_FLU
    return axes @ np.asarray(covariance, dtype=float) @ axes.T


def covariance_frd_to_flu(covariance: np.ndarray) -> np.ndarray:
    """6x6 covariance of a body [linear, angular] vector (twist, wrench) FRD -> FLU."""
    axes = np.zeros((6, 6))
    axes[:3, :3] = FRD_FLU
    axes[3:, 3:] = FRD_FLU
    return axes @ np.asarray(covariance, dtype=float) @ axes.T


covariance_enu_to_ned = covariance_ned_to_enu
covariance_flu_to_frd = covariance_frd_to_flu
