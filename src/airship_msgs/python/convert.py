"""Core arrays (NED / FRD, SI) <-> messages of the contract (ENU / FLU, REP 103).

Nodes call these and nothing else to cross the boundary. Stamps are exact integer nanoseconds.
"""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Transform, Twist, WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from airship_msgs.contract import BASE_LINK_FRAME, ODOM_FRAME
from airship_msgs.frames import (ANGLE_RATE_SIGNS, body_flu_to_frd, body_frd_to_flu,
                                 covariance_flu_to_frd, covariance_frd_to_flu,
                                 covariance_ned_to_enu, dof_ned_to_enu, euler_ned_from_quaternion,
                                 position_enu_to_ned, position_ned_to_enu,
                                 quaternion_from_euler_ned, variance_enu_to_ned, yaw_enu_from_ned)
from airship_msgs.msg import ActuatorCommand, ControllerState, LumpedUncertainty

NANOSECONDS = 1_000_000_000


def stamp(t_s: float) -> Time:
    """Sim or telemetry time in seconds -> builtin_interfaces/Time (rounded to 1 ns)."""
    total = round(t_s * NANOSECONDS)
    return Time(sec=total // NANOSECONDS, nanosec=total % NANOSECONDS)


def seconds(time: Time) -> float:
    """builtin_interfaces/Time -> seconds."""
    return time.sec + time.nanosec / NANOSECONDS


def stamp_ns(time: Time) -> int:
    """builtin_interfaces/Time -> integer nanoseconds (exact: how stamps are compared)."""
    return time.sec * NANOSECONDS + time.nanosec


def clock_message(t_s: float) -> Clock:
    """/clock at sim time t_s."""
    return Clock(clock=stamp(t_s))


def _full_covariance(covariance: np.ndarray | None, size: int) -> np.ndarray:
    """A covariance given as per-axis std (size,) or as a matrix (size, size)."""
    if covariance is None:
        return np.zeros((size, size))
    covariance = np.asarray(covariance, dtype=float)
    return np.diag(covariance**2) if covariance.ndim == 1 else covariance


def odometry_message(t_s: float, eta: np.ndarray, nu: np.ndarray,
                     covariance: np.ndarray | None = None) -> Odometry:
    """nav_msgs/Odometry from eta (NED) and nu (FRD); `covariance` of [eta, nu] as 12 per-axis
    std or a 12x12 matrix (the observer's P)."""
    message = Odometry()
    message.header.stamp = stamp(t_s)
    message.header.frame_id = ODOM_FRAME
    message.child_frame_id = BASE_LINK_FRAME
    pose = message.pose.pose
    pose.position.x, pose.position.y, pose.position.z = map(float, position_ned_to_enu(eta[:3]))
    q = quaternion_from_euler_ned(*eta[3:6])
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = map(float, q)
    twist = message.twist.twist
    twist.linear.x, twist.linear.y, twist.linear.z = map(float, body_frd_to_flu(nu[:3]))
    twist.angular.x, twist.angular.y, twist.angular.z = map(float, body_frd_to_flu(nu[3:6]))
    full = _full_covariance(covariance, 12)
    message.pose.covariance = covariance_ned_to_enu(full[:6, :6]).ravel()
    message.twist.covariance = covariance_frd_to_flu(full[6:, 6:]).ravel()
    return message


def odometry_fields(position: np.ndarray, quaternion: np.ndarray, linear: np.ndarray,
                    angular: np.ndarray, pose_variance: np.ndarray, twist_variance: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(eta NED, nu FRD, per-axis std of [eta, nu]) from the fields of nav_msgs/Odometry (ENU
    position, xyzw quaternion, FLU linear and angular twist, covariance diagonals); every
    argument of shape (..., k), so one call converts a whole recorded topic."""
    eta = np.concatenate([position_enu_to_ned(position), euler_ned_from_quaternion(quaternion)], axis=-1)
    nu = np.concatenate([body_flu_to_frd(linear), body_flu_to_frd(angular)], axis=-1)
    variance = np.concatenate([variance_enu_to_ned(pose_variance), twist_variance], axis=-1)
    return eta, nu, np.sqrt(np.maximum(variance, 0.0))


def odometry_arrays(message: Odometry) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """(t_s, eta NED, nu FRD, per-axis std of [eta, nu]) from nav_msgs/Odometry."""
    pose, twist = message.pose.pose, message.twist.twist
    q = pose.orientation
    eta, nu, std = odometry_fields(
        np.array([pose.position.x, pose.position.y, pose.position.z]), np.array([q.x, q.y, q.z, q.w]),
        np.array([twist.linear.x, twist.linear.y, twist.linear.z]),
        np.array([twist.angular.x, twist.angular.y, twist.angular.z]),
        np.asarray(message.pose.covariance)[::7], np.asarray(message.twist.covariance)[::7])
    return seconds(message.header.stamp), eta, nu, std


def quaternion_norm_error(message: Odometry) -> float:
    """| |q| - 1 | of an odometry orientation (0 for a valid quaternion)."""
    q = message.pose.pose.orientation
    return abs(float(np.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)) - 1.0)


def actuator_message(t_s: float, u: np.ndarray) -> ActuatorCommand:
    """airship_msgs/ActuatorCommand from u = [T, mu, deL, deR, dr, Tt] (N, rad, N)."""
    thrust, tilt, left, right, rudder, tail = map(float, u)
    message = ActuatorCommand(thrust=thrust, tilt=tilt, elevator_left=left, elevator_right=right,
                              rudder=rudder, tail_thrust=tail)
    message.header.stamp = stamp(t_s)
    message.header.frame_id = BASE_LINK_FRAME
    return message


def actuator_array(message: ActuatorCommand) -> tuple[float, np.ndarray]:
    """(t_s, u) from airship_msgs/ActuatorCommand."""
    return seconds(message.header.stamp), np.array([
        message.thrust, message.tilt, message.elevator_left, message.elevator_right,
        message.rudder, message.tail_thrust])


def lumped_uncertainty_message(t_s: float, lumped_uncertainty: np.ndarray,
                               covariance: np.ndarray | None = None) -> LumpedUncertainty:
    """airship_msgs/LumpedUncertainty (base_link FLU) from d (N, N m, body FRD) and its 6x6
    covariance (FRD)."""
    message = LumpedUncertainty()
    message.header.stamp = stamp(t_s)
    message.header.frame_id = BASE_LINK_FRAME
    force = body_frd_to_flu(lumped_uncertainty[:3])
    torque = body_frd_to_flu(lumped_uncertainty[3:])
    message.wrench.force.x, message.wrench.force.y, message.wrench.force.z = map(float, force)
    message.wrench.torque.x, message.wrench.torque.y, message.wrench.torque.z = map(float, torque)
    message.covariance = covariance_frd_to_flu(_full_covariance(covariance, 6)).ravel()
    return message


def body_wrench_fields(force: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """A body wrench [F, M] FRD (N, N m) from its FLU force and torque; shapes (..., 3)."""
    return np.concatenate([body_flu_to_frd(force), body_flu_to_frd(torque)], axis=-1)


def lumped_uncertainty_arrays(message: LumpedUncertainty) -> tuple[float, np.ndarray, np.ndarray]:
    """(t_s, d FRD, 6x6 covariance FRD) from airship_msgs/LumpedUncertainty."""
    w = message.wrench
    d = body_wrench_fields(np.array([w.force.x, w.force.y, w.force.z]),
                           np.array([w.torque.x, w.torque.y, w.torque.z]))
    covariance = covariance_flu_to_frd(np.reshape(message.covariance, (6, 6)))
    return seconds(message.header.stamp), d, covariance


def wrench_message(t_s: float, wrench: np.ndarray) -> WrenchStamped:
    """geometry_msgs/WrenchStamped (base_link) from tau (N, N m, body FRD)."""
    message = WrenchStamped()
    message.header.stamp = stamp(t_s)
    message.header.frame_id = BASE_LINK_FRAME
    force, torque = body_frd_to_flu(wrench[:3]), body_frd_to_flu(wrench[3:])
    message.wrench.force.x, message.wrench.force.y, message.wrench.force.z = map(float, force)
    message.wrench.torque.x, message.wrench.torque.y, message.wrench.torque.z = map(float, torque)
    return message


def wrench_array(message: WrenchStamped) -> tuple[float, np.ndarray]:
    """(t_s, tau FRD) from geometry_msgs/WrenchStamped."""
    w = message.wrench
    return seconds(message.header.stamp), body_wrench_fields(
        np.array([w.force.x, w.force.y, w.force.z]), np.array([w.torque.x, w.torque.y, w.torque.z]))


def controller_state_message(t_s: float, kind: str, sliding_surface: np.ndarray,
                             tracking_error: np.ndarray, eta_d: np.ndarray,
                             saturated: np.ndarray) -> ControllerState:
    """airship_msgs/ControllerState from the core's per-DOF vectors (NED/FRD convention)."""
    message = ControllerState(controller=kind)
    message.header.stamp = stamp(t_s)
    message.header.frame_id = ODOM_FRAME
    message.sliding_surface = dof_ned_to_enu(sliding_surface)
    message.tracking_error = dof_ned_to_enu(tracking_error)
    message.desired_pose = np.concatenate([position_ned_to_enu(eta_d[:3]),
                                           [eta_d[3], -eta_d[4], yaw_enu_from_ned(eta_d[5])]])
    message.saturated = [bool(flag) for flag in saturated]
    return message


def controller_state_fields(sliding_surface: np.ndarray, tracking_error: np.ndarray,
                            desired_pose: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(s, e, eta_d) in the NED/FRD convention from the fields of airship_msgs/ControllerState;
    shapes (..., 6)."""
    pose = np.asarray(desired_pose, dtype=float)
    eta_d = np.concatenate([position_enu_to_ned(pose[..., :3]), pose[..., 3:4], -pose[..., 4:5],
                            yaw_enu_from_ned(pose[..., 5:6])], axis=-1)   # the yaw map is its own inverse
    return dof_ned_to_enu(sliding_surface), dof_ned_to_enu(tracking_error), eta_d


def controller_state_arrays(message: ControllerState
                            ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(t_s, sliding surface, tracking error, desired pose eta_d, saturation flags as 0/1), back
    in the NED/FRD convention."""
    surface, error, eta_d = controller_state_fields(np.array(message.sliding_surface),
                                                    np.array(message.tracking_error),
                                                    np.array(message.desired_pose))
    return (seconds(message.header.stamp), surface, error, eta_d,
            np.asarray(message.saturated, dtype=float))


def reference_message(t_s: float, eta: np.ndarray, eta_dot: np.ndarray,
                      eta_ddot: np.ndarray) -> MultiDOFJointTrajectory:
    """trajectory_msgs/MultiDOFJointTrajectory with one point (pose, velocity, acceleration in
    odom ENU; angular rates about the ENU axes) from eta_d and its derivatives (NED)."""
    message = MultiDOFJointTrajectory()
    message.header.stamp = stamp(t_s)
    message.header.frame_id = ODOM_FRAME
    message.joint_names = [BASE_LINK_FRAME]
    point = MultiDOFJointTrajectoryPoint()
    transform = Transform()
    transform.translation.x, transform.translation.y, transform.translation.z = map(
        float, position_ned_to_enu(eta[:3]))
    q = quaternion_from_euler_ned(*eta[3:6])
    transform.rotation.x, transform.rotation.y, transform.rotation.z, transform.rotation.w = map(float, q)
    point.transforms = [transform]
    point.velocities = [_earth_twist(eta_dot)]
    point.accelerations = [_earth_twist(eta_ddot)]
    message.points = [point]
    return message


def _earth_twist(rates: np.ndarray) -> Twist:
    """Earth-frame rates of [position, roll, pitch, yaw] (NED) as an ENU twist."""
    twist = Twist()
    twist.linear.x, twist.linear.y, twist.linear.z = map(float, position_ned_to_enu(rates[:3]))
    twist.angular.x, twist.angular.y, twist.angular.z = map(float, ANGLE_RATE_SIGNS * rates[3:6])
    return twist


def earth_rates_fields(linear: np.ndarray, angular: np.ndarray) -> np.ndarray:
    """Earth-frame rates of [position, roll, pitch, yaw] (NED) from an ENU twist's linear and
    angular parts; shapes (..., 3)."""
    return np.concatenate([position_enu_to_ned(linear), ANGLE_RATE_SIGNS * np.asarray(angular)], axis=-1)


def reference_pose_fields(translation: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """eta_d (NED) from the reference point's ENU translation and xyzw rotation; (..., 3/4)."""
    return np.concatenate([position_enu_to_ned(translation), euler_ned_from_quaternion(rotation)],
                          axis=-1)


def _vector(v: object) -> np.ndarray:
    return np.array([v.x, v.y, v.z])


def reference_arrays(message: MultiDOFJointTrajectory) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """(t_s, eta_d, eta_dot_d, eta_ddot_d) in NED from the reference message."""
    point = message.points[0]
    transform = point.transforms[0]
    r = transform.rotation
    eta = reference_pose_fields(_vector(transform.translation), np.array([r.x, r.y, r.z, r.w]))
    velocity, acceleration = point.velocities[0], point.accelerations[0]
    return (seconds(message.header.stamp), eta,
            earth_rates_fields(_vector(velocity.linear), _vector(velocity.angular)),
            earth_rates_fields(_vector(acceleration.linear), _vector(acceleration.angular)))
