"""Frames at the ROS boundary: the cores' NED earth / FRD body <-> REP 103 ENU / FLU.

This module is the one place where frames change. The cores use eta = [x, y, z, phi, theta,
psi] (NED position m, ZYX Euler angles rad, body FRD -> NED) and body vectors in FRD; topics use
ENU positions in `odom`, quaternions of base_link (FLU) in `odom`, and body vectors in FLU.
Pure numpy: no ROS import.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

#: NED <-> ENU axes (its own inverse): (north, east, down) -> (east, north, up).
NED_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: FRD <-> FLU axes (its own inverse): (forward, right, down) -> (forward, left, up).
FRD_FLU = np.diag([1.0, -1.0, -1.0])
_FRD_FLU_SIGNS = np.array([1.0, -1.0, -1.0])
#: Per-DOF sign of a difference or rate of [roll, pitch, yaw] going from NED/FRD to ENU/FLU.
ANGLE_RATE_SIGNS = np.array([1.0, -1.0, -1.0])


def position_ned_to_enu(position_ned: np.ndarray) -> np.ndarray:
    """(north, east, down) m -> (east, north, up) m; shape (..., 3)."""
    return np.asarray(position_ned, dtype=float) @ NED_ENU.T


position_enu_to_ned = position_ned_to_enu  # the same permutation both ways


def variance_ned_to_enu(variance: np.ndarray) -> np.ndarray:
    """Per-axis variances of [position, small rotation] NED/FRD -> ENU/FLU (the diagonal of
    covariance_ned_to_enu: the axes are only permuted and flipped); shape (..., 6)."""
    return np.asarray(variance, dtype=float)[..., [1, 0, 2, 3, 4, 5]]


variance_enu_to_ned = variance_ned_to_enu


def body_frd_to_flu(vector_frd: np.ndarray) -> np.ndarray:
    """A body 3-vector (velocity, rate, force, torque) FRD -> FLU; shape (..., 3)."""
    return np.asarray(vector_frd, dtype=float) * _FRD_FLU_SIGNS


body_flu_to_frd = body_frd_to_flu


_SQRT_HALF = math.sqrt(0.5)


def _multiply(a: tuple[Any, Any, Any, Any], b: tuple[Any, Any, Any, Any]) -> tuple[Any, Any, Any, Any]:
    """Hamilton product of (x, y, z, w) quaternions (components scalars or arrays)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


#: NED_ENU as a quaternion (half turn about (1, 1, 0)/sqrt 2) and FRD_FLU (half turn about x).
_Q_NED_ENU = (_SQRT_HALF, _SQRT_HALF, 0.0, 0.0)
_Q_FRD_FLU = (1.0, 0.0, 0.0, 0.0)


def quaternion_from_euler_ned(phi: float, theta: float, psi: float) -> np.ndarray:
    """Orientation of base_link (FLU) in ENU, as (x, y, z, w) with w >= 0, from ZYX Euler angles
    (rad) of FRD in NED: q_enu_flu = q(NED_ENU) q_ned_frd(psi, theta, phi) q(FRD_FLU)."""
    cr, sr = math.cos(0.5 * phi), math.sin(0.5 * phi)
    cp, sp = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cy, sy = math.cos(0.5 * psi), math.sin(0.5 * psi)
    q_ned_frd = (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                 cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)
    q = np.array(_multiply(_multiply(_Q_NED_ENU, q_ned_frd), _Q_FRD_FLU))
    return -q if q[3] < 0.0 else q


def euler_ned_from_quaternion(quaternion_xyzw: np.ndarray) -> np.ndarray:
    """ZYX Euler angles [phi, theta, psi] (rad) of FRD in NED from base_link-in-ENU (x, y, z, w)
    quaternions (normalised here); shape (..., 4) -> (..., 3)."""
    q = np.asarray(quaternion_xyzw, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    inverse_p = (-_Q_NED_ENU[0], -_Q_NED_ENU[1], 0.0, 0.0)     # conjugates (w = 0)
    inverse_f = (-1.0, 0.0, 0.0, 0.0)
    x, y, z, w = _multiply(_multiply(inverse_p, (q[..., 0], q[..., 1], q[..., 2], q[..., 3])),
                           inverse_f)                            # elementwise on arrays
    phi = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    theta = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    psi = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.stack([phi, theta, psi], axis=-1)


def yaw_enu_from_ned(psi: float) -> float:
    """Heading clockwise from north (NED yaw) -> yaw counter-clockwise from east (ENU), rad."""
    return np.arctan2(np.cos(psi), np.sin(psi))


def dof_ned_to_enu(vector: np.ndarray) -> np.ndarray:
    """A per-DOF difference or rate [x, y, z, roll, pitch, yaw] (tracking error, sliding
    surface) NED/FRD -> ENU/FLU: position part permuted, pitch and yaw negated."""
    vector = np.asarray(vector, dtype=float)
    return np.concatenate([position_ned_to_enu(vector[..., :3]), ANGLE_RATE_SIGNS * vector[..., 3:]],
                          axis=-1)


_POSE_AXES = np.block([[NED_ENU, np.zeros((3, 3))], [np.zeros((3, 3)), FRD_FLU]])
_BODY_AXES = np.block([[FRD_FLU, np.zeros((3, 3))], [np.zeros((3, 3)), FRD_FLU]])


def covariance_ned_to_enu(covariance: np.ndarray) -> np.ndarray:
    """6x6 covariance of [position, small rotation] NED/FRD -> ENU/FLU (position about the earth
    axes, rotation about the body axes: the permutation and sign flips of the axes)."""
    return _POSE_AXES @ np.asarray(covariance, dtype=float) @ _POSE_AXES.T


def covariance_frd_to_flu(covariance: np.ndarray) -> np.ndarray:
    """6x6 covariance of a body [linear, angular] vector (twist, wrench) FRD -> FLU."""
    return _BODY_AXES @ np.asarray(covariance, dtype=float) @ _BODY_AXES.T


covariance_enu_to_ned = covariance_ned_to_enu
covariance_flu_to_frd = covariance_frd_to_flu
