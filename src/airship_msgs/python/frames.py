"""Frames at the ROS boundary: the cores' NED earth / FRD body <-> REP 103 ENU / FLU.

This module is the one place where frames change. The cores use eta = [x, y, z, phi, theta,
psi] (NED position m, ZYX Euler angles rad, body FRD -> NED) and body vectors in FRD; topics use
ENU positions in `odom`, quaternions of base_link (FLU) in `odom`, and body vectors in FLU.

Every change of axes here is a signed permutation (NED <-> ENU swaps north and east and flips
down; FRD <-> FLU flips y and z), so vectors and covariances change by indexing and signs, both
ways alike. The conversions of a message's fields are jitted kernels of one message
(`_odometry_into`, `_reference_into`), which both a node's reader of one message's bytes
(`read_odometry`, `read_reference`) and the kernels over the rows of a whole recorded topic (the
bag reader's `*_from_rows`) call: one formula, the same numbers either way.
Pure numpy and numba: no ROS import.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, vectorize

#: NED -> ENU (its own inverse): ENU axis i is NED axis PERMUTATION[i] times SIGN[i].
NED_ENU_AXES = np.array([1, 0, 2])
NED_ENU_SIGNS = np.array([1.0, 1.0, -1.0])
#: FRD -> FLU (its own inverse).
FRD_FLU_SIGNS = np.array([1.0, -1.0, -1.0])
#: Per-DOF sign of a difference or rate of [roll, pitch, yaw] going from NED/FRD to ENU/FLU.
ANGLE_RATE_SIGNS = np.array([1.0, -1.0, -1.0])

#: [position, small rotation] NED/FRD -> ENU/FLU, and a body [linear, angular] FRD -> FLU.
POSE_AXES = np.array([1, 0, 2, 3, 4, 5])
POSE_SIGNS = np.concatenate([NED_ENU_SIGNS, FRD_FLU_SIGNS])
BODY_AXES = np.arange(6)
BODY_SIGNS = np.concatenate([FRD_FLU_SIGNS, FRD_FLU_SIGNS])
#: A per-DOF difference or rate [x, y, z, roll, pitch, yaw] (tracking error, sliding surface).
DOF_AXES = POSE_AXES
DOF_SIGNS = np.concatenate([NED_ENU_SIGNS, ANGLE_RATE_SIGNS])


def signed_permutation(values: np.ndarray, axes: np.ndarray, signs: np.ndarray) -> np.ndarray:
    """values[..., axes] * signs: a change of axes of vectors along the last axis."""
    return np.asarray(values, dtype=float)[..., axes] * signs


def position_ned_to_enu(position_ned: np.ndarray) -> np.ndarray:
    """(north, east, down) m -> (east, north, up) m; shape (..., 3)."""
    return signed_permutation(position_ned, NED_ENU_AXES, NED_ENU_SIGNS)


position_enu_to_ned = position_ned_to_enu  # the same permutation both ways


def body_frd_to_flu(vector_frd: np.ndarray) -> np.ndarray:
    """A body 3-vector (velocity, rate, force, torque) FRD -> FLU; shape (..., 3)."""
    return np.asarray(vector_frd, dtype=float) * FRD_FLU_SIGNS



def body_wrench_frd_to_flu(wrench: np.ndarray) -> np.ndarray:
    """A body [force, torque] or [linear, angular] 6-vector FRD <-> FLU; shape (..., 6)."""
    return np.asarray(wrench, dtype=float) * BODY_SIGNS


def dof_ned_to_enu(vector: np.ndarray) -> np.ndarray:
    """A per-DOF difference or rate [x, y, z, roll, pitch, yaw] NED/FRD <-> ENU/FLU: position
    part permuted, pitch and yaw negated; shape (..., 6)."""
    return signed_permutation(vector, DOF_AXES, DOF_SIGNS)


def _covariance_change(covariance: np.ndarray, axes: np.ndarray, signs: np.ndarray) -> np.ndarray:
    covariance = np.asarray(covariance, dtype=float)
    return covariance[..., axes[:, None], axes[None, :]] * np.outer(signs, signs)


def covariance_ned_to_enu(covariance: np.ndarray) -> np.ndarray:
    """6x6 covariance of [position, small rotation] NED/FRD <-> ENU/FLU (position about the
    earth axes, rotation about the body axes)."""
    return _covariance_change(covariance, POSE_AXES, POSE_SIGNS)


def covariance_frd_to_flu(covariance: np.ndarray) -> np.ndarray:
    """6x6 covariance of a body [linear, angular] vector (twist, wrench) FRD <-> FLU."""
    return _covariance_change(covariance, BODY_AXES, BODY_SIGNS)



_SQRT_HALF = math.sqrt(0.5)


@njit(cache=True)
def _multiply(ax: float, ay: float, az: float, aw: float, bx: float, by: float, bz: float,
              bw: float) -> tuple[float, float, float, float]:
    """Hamilton product of (x, y, z, w) quaternions."""
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


@njit(cache=True)
def quaternions_from_euler_ned(euler: np.ndarray) -> np.ndarray:
    """Orientations of base_link (FLU) in ENU as (x, y, z, w), w >= 0, from ZYX Euler angles
    [phi, theta, psi] (rad) of FRD in NED, per row: q_enu_flu = q(NED->ENU) q_ned_frd q(FRD->FLU)
    with q(NED->ENU) a half turn about (1, 1, 0)/sqrt 2 and q(FRD->FLU) one about x.
    Shape (n, 3) -> (n, 4)."""
    out = np.empty((euler.shape[0], 4))
    for i in range(euler.shape[0]):
        cr, sr = math.cos(0.5 * euler[i, 0]), math.sin(0.5 * euler[i, 0])
        cp, sp = math.cos(0.5 * euler[i, 1]), math.sin(0.5 * euler[i, 1])
        cy, sy = math.cos(0.5 * euler[i, 2]), math.sin(0.5 * euler[i, 2])
        x, y, z, w = _multiply(_SQRT_HALF, _SQRT_HALF, 0.0, 0.0,
                               sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                               cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)
        x, y, z, w = _multiply(x, y, z, w, 1.0, 0.0, 0.0, 0.0)
        sign = -1.0 if w < 0.0 else 1.0
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = sign * x, sign * y, sign * z, sign * w
    return out


@njit(cache=True)
def _euler_ned(qx: float, qy: float, qz: float, qw: float) -> tuple[float, float, float]:
    """ZYX Euler angles (phi, theta, psi), rad, of FRD in NED from one base_link-in-ENU
    quaternion (x, y, z, w), normalised here; NaN for a zero quaternion."""
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if norm == 0.0:
        return math.nan, math.nan, math.nan
    x, y, z, w = _multiply(-_SQRT_HALF, -_SQRT_HALF, 0.0, 0.0, qx / norm, qy / norm, qz / norm,
                           qw / norm)
    x, y, z, w = _multiply(x, y, z, w, -1.0, 0.0, 0.0, 0.0)
    return (math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)),
            math.asin(min(1.0, max(-1.0, 2.0 * (w * y - z * x)))),
            math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


@njit(cache=True)
def euler_ned_from_quaternions(quaternions: np.ndarray) -> np.ndarray:
    """ZYX Euler angles [phi, theta, psi] (rad) of FRD in NED from base_link-in-ENU (x, y, z, w)
    quaternions (normalised here; NaN for a zero one), per row: the inverse of
    quaternions_from_euler_ned. Shape (n, 4) -> (n, 3)."""
    out = np.empty((quaternions.shape[0], 3))
    for i in range(quaternions.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = _euler_ned(quaternions[i, 0], quaternions[i, 1],
                                                     quaternions[i, 2], quaternions[i, 3])
    return out


def quaternion_from_euler_ned(phi: float, theta: float, psi: float) -> np.ndarray:
    """One orientation of base_link in ENU (x, y, z, w) from Euler angles of FRD in NED, rad."""
    return quaternions_from_euler_ned(np.array([[phi, theta, psi]]))[0]


def euler_ned_from_quaternion(quaternion_xyzw: np.ndarray) -> np.ndarray:
    """Euler angles (rad) from base_link-in-ENU quaternions; shape (..., 4) -> (..., 3)."""
    q = np.asarray(quaternion_xyzw, dtype=float)
    return euler_ned_from_quaternions(q.reshape(-1, 4)).reshape((*q.shape[:-1], 3))


@vectorize(['float64(float64)'], cache=True)
def yaw_enu_from_ned(psi: float) -> float:
    """Heading clockwise from north (NED yaw) <-> yaw counter-clockwise from east (ENU), rad,
    wrapped to (-pi, pi] (the map is its own inverse); a ufunc, also in jitted code."""
    return math.atan2(math.cos(psi), math.sin(psi))


@njit(cache=True)
def _axes_changed(values: np.ndarray, offset: int, axes: np.ndarray, signs: np.ndarray,
                  out: np.ndarray) -> None:
    """out[j] = signs[j] * values[offset + axes[j]] for each j of out: a vector of `values` from
    `offset` with its axes changed."""
    for j in range(out.shape[0]):
        out[j] = signs[j] * values[offset + axes[j]]


@njit(cache=True)
def _covariance_row(covariance: np.ndarray, offset: int, axes: np.ndarray, signs: np.ndarray,
                    out: np.ndarray) -> None:
    """out (36, row-major) = the 6x6 block of `covariance` at (offset, offset), axes changed."""
    for a in range(6):
        for b in range(6):
            out[6 * a + b] = signs[a] * signs[b] * covariance[offset + axes[a], offset + axes[b]]


@njit(cache=True)
def _odometry_into(position: np.ndarray, orientation: np.ndarray, linear: np.ndarray,
                   angular: np.ndarray, pose_covariance: np.ndarray,
                   twist_covariance: np.ndarray, eta: np.ndarray, nu: np.ndarray,
                   std: np.ndarray) -> None:
    """One nav_msgs/Odometry's fields (ENU position (3), xyzw quaternion (4), FLU twist (3) x 2,
    row-major 6x6 covariances (36) x 2) into eta (6, NED), nu (6, FRD) and the per-axis std of
    [eta, nu] (12)."""
    eta[3], eta[4], eta[5] = _euler_ned(orientation[0], orientation[1], orientation[2],
                                        orientation[3])
    _axes_changed(position, 0, NED_ENU_AXES, NED_ENU_SIGNS, eta[:3])
    _axes_changed(linear, 0, BODY_AXES, BODY_SIGNS, nu[:3])
    _axes_changed(angular, 0, BODY_AXES, BODY_SIGNS, nu[3:])
    for j in range(6):
        std[j] = math.sqrt(max(pose_covariance[7 * POSE_AXES[j]], 0.0))
        std[6 + j] = math.sqrt(max(twist_covariance[7 * j], 0.0))


@njit(cache=True)
def odometry_from_rows(position: np.ndarray, orientation: np.ndarray, linear: np.ndarray,
                       angular: np.ndarray, pose_covariance: np.ndarray,
                       twist_covariance: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(eta NED, nu FRD, per-axis std of [eta, nu]) from nav_msgs/Odometry fields per row: ENU
    position (n, 3), xyzw quaternion (n, 4), FLU twist (n, 3) x 2, row-major 6x6 covariances
    (n, 36) x 2."""
    n = position.shape[0]
    eta, nu, std = np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 12))
    for i in range(n):
        _odometry_into(position[i], orientation[i], linear[i], angular[i], pose_covariance[i],
                       twist_covariance[i], eta[i], nu[i], std[i])
    return eta, nu, std


@njit(cache=True)
def read_odometry(doubles: np.ndarray, starts: np.ndarray
                  ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """One nav_msgs/Odometry from its payload read as float64 (`codec.Layout.doubles`), its
    fields starting at `starts`: position, orientation, pose covariance, linear, angular, twist
    covariance. Returns (|q|, eta, nu, std) as `odometry_from_rows`."""
    orientation = doubles[starts[1]:starts[1] + 4]
    eta, nu, std = np.empty(6), np.empty(6), np.empty(12)
    _odometry_into(doubles[starts[0]:starts[0] + 3], orientation,
                   doubles[starts[3]:starts[3] + 3], doubles[starts[4]:starts[4] + 3],
                   doubles[starts[2]:starts[2] + 36], doubles[starts[5]:starts[5] + 36],
                   eta, nu, std)
    return math.sqrt(np.sum(orientation * orientation)), eta, nu, std


@njit(cache=True)
def write_odometry_fields(eta: np.ndarray, nu: np.ndarray, covariance: np.ndarray,
                          position: np.ndarray, orientation: np.ndarray,
                          pose_covariance: np.ndarray, linear: np.ndarray, angular: np.ndarray,
                          twist_covariance: np.ndarray) -> None:
    """Write nav_msgs/Odometry fields (ENU position, xyzw quaternion, pose covariance (36), FLU
    linear and angular twist, twist covariance (36)) of one state into the given arrays: eta
    (6, NED), nu (6, FRD) and the 12x12 covariance of [eta, nu] (its two diagonal 6x6 blocks
    travel)."""
    _axes_changed(eta, 0, NED_ENU_AXES, NED_ENU_SIGNS, position)
    _axes_changed(nu, 0, BODY_AXES, BODY_SIGNS, linear)
    _axes_changed(nu, 3, BODY_AXES, BODY_SIGNS, angular)
    _covariance_row(covariance, 0, POSE_AXES, POSE_SIGNS, pose_covariance)
    _covariance_row(covariance, 6, BODY_AXES, BODY_SIGNS, twist_covariance)
    orientation[:] = quaternions_from_euler_ned(eta[3:].reshape(1, 3))[0]


@njit(cache=True)
def write_body_wrench_fields(wrench: np.ndarray, covariance: np.ndarray, wrench_flu: np.ndarray,
                             covariance_flu: np.ndarray) -> None:
    """Write a body [force, torque] 6-vector (N, N m, FRD) and its 6x6 covariance as FLU fields:
    the vector (6) and the covariance row-major (36)."""
    _axes_changed(wrench, 0, BODY_AXES, BODY_SIGNS, wrench_flu)
    _covariance_row(covariance, 0, BODY_AXES, BODY_SIGNS, covariance_flu)


@njit(cache=True)
def write_reference_fields(eta: np.ndarray, eta_dot: np.ndarray, eta_ddot: np.ndarray,
                           translation: np.ndarray, rotation: np.ndarray, velocity: np.ndarray,
                           acceleration: np.ndarray) -> None:
    """Write a reference point's fields (ENU translation (3), xyzw rotation (4), ENU/FLU-signed
    rates (6) x 2) from eta_d, eta_dot_d, eta_ddot_d (NED, 6 each): the inverse of
    reference_from_rows."""
    _axes_changed(eta, 0, NED_ENU_AXES, NED_ENU_SIGNS, translation)
    _axes_changed(eta_dot, 0, DOF_AXES, DOF_SIGNS, velocity)
    _axes_changed(eta_ddot, 0, DOF_AXES, DOF_SIGNS, acceleration)
    rotation[:] = quaternions_from_euler_ned(eta[3:].reshape(1, 3))[0]


@njit(cache=True)
def write_controller_state_fields(sliding_surface: np.ndarray, tracking_error: np.ndarray,
                                  eta_d: np.ndarray, sliding_surface_enu: np.ndarray,
                                  tracking_error_enu: np.ndarray, desired_pose: np.ndarray) -> None:
    """Write a controller state's per-DOF fields (ENU/FLU signs, 6 each) from the core's (NED)
    and its desired pose [x, y, z, roll, pitch, yaw] in ENU from eta_d (NED, ZYX Euler)."""
    _axes_changed(sliding_surface, 0, DOF_AXES, DOF_SIGNS, sliding_surface_enu)
    _axes_changed(tracking_error, 0, DOF_AXES, DOF_SIGNS, tracking_error_enu)
    _axes_changed(eta_d, 0, NED_ENU_AXES, NED_ENU_SIGNS, desired_pose[:3])
    desired_pose[3], desired_pose[4] = eta_d[3], -eta_d[4]
    desired_pose[5] = yaw_enu_from_ned(eta_d[5])


@njit(cache=True)
def _reference_into(translation: np.ndarray, rotation: np.ndarray, velocity: np.ndarray,
                    acceleration: np.ndarray, eta: np.ndarray, eta_dot: np.ndarray,
                    eta_ddot: np.ndarray) -> None:
    """One reference point's fields (ENU translation (3), xyzw rotation (4), earth-frame rates
    of [position, roll, pitch, yaw] in ENU/FLU signs (6) x 2) into eta_d, eta_dot_d, eta_ddot_d
    (NED, 6 each)."""
    eta[3], eta[4], eta[5] = _euler_ned(rotation[0], rotation[1], rotation[2], rotation[3])
    _axes_changed(translation, 0, NED_ENU_AXES, NED_ENU_SIGNS, eta[:3])
    _axes_changed(velocity, 0, DOF_AXES, DOF_SIGNS, eta_dot)
    _axes_changed(acceleration, 0, DOF_AXES, DOF_SIGNS, eta_ddot)


@njit(cache=True)
def reference_from_rows(translation: np.ndarray, rotation: np.ndarray, velocity: np.ndarray,
                        acceleration: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(eta_d, eta_dot_d, eta_ddot_d), NED, per row, from a reference point's ENU translation
    (n, 3), xyzw rotation (n, 4) and earth-frame rates of [position, roll, pitch, yaw] in ENU/FLU
    signs (n, 6) x 2."""
    n = translation.shape[0]
    eta, eta_dot, eta_ddot = np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 6))
    for i in range(n):
        _reference_into(translation[i], rotation[i], velocity[i], acceleration[i], eta[i],
                        eta_dot[i], eta_ddot[i])
    return eta, eta_dot, eta_ddot


@njit(cache=True)
def read_reference(doubles: np.ndarray, starts: np.ndarray
                   ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """One reference point from its message's payload read as float64 (`codec.Layout.doubles`),
    its fields starting at `starts`: translation, rotation, velocity, acceleration. Returns
    (|q|, eta_d, eta_dot_d, eta_ddot_d) as `reference_from_rows`."""
    rotation = doubles[starts[1]:starts[1] + 4]
    eta, eta_dot, eta_ddot = np.empty(6), np.empty(6), np.empty(6)
    _reference_into(doubles[starts[0]:starts[0] + 3], rotation, doubles[starts[2]:starts[2] + 6],
                    doubles[starts[3]:starts[3] + 6], eta, eta_dot, eta_ddot)
    return math.sqrt(np.sum(rotation * rotation)), eta, eta_dot, eta_ddot
