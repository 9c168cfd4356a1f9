"""The graph's interface contract: namespace, topics, their types and QoS, frame ids, nodes.

Every node and the recorder take names and QoS from here. Topic names are relative to the
vehicle namespace (`/airship` by default) unless they start with '/'.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)

NAMESPACE = '/airship'

#: Frame ids (REP 103 / 105).
ODOM_FRAME = 'odom'
BASE_LINK_FRAME = 'base_link'

#: The lockstep loop: every message of every step is delivered, in order. The depth lets the
#: recorder fall up to one second (500 steps) behind without losing a message.
LOCKSTEP_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                          depth=500, durability=DurabilityPolicy.VOLATILE)
#: The recorder: reliable, and deep enough to hold two seconds of every topic.
RECORDER_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                          depth=1000, durability=DurabilityPolicy.VOLATILE)
#: Inputs from a real vehicle: best effort, newest first.
SENSOR_QOS = qos_profile_sensor_data
#: The profiles a node's `*_qos` parameter may name.
QOS_PROFILES = {'lockstep': LOCKSTEP_QOS, 'sensor_data': SENSOR_QOS}


def qos_profile(name: str) -> QoSProfile:
    """The QoS profile called `name` (ValueError naming the allowed ones otherwise)."""
    if name not in QOS_PROFILES:
        raise ValueError(f'QoS profile {name!r} is not one of {sorted(QOS_PROFILES)}')
    return QOS_PROFILES[name]


@dataclass(frozen=True)
class Topic:
    """One topic of the contract: name (relative to the namespace unless absolute), ROS type
    ('package/msg/Type'), frame and units, and who may subscribe."""

    name: str
    type_name: str
    description: str
    truth: bool = False

    def message_class(self) -> Any:
        """The rclpy message class of `type_name`."""
        package, _, name = self.type_name.split('/')
        return getattr(importlib.import_module(f'{package}.msg'), name)

    def resolved(self, namespace: str = NAMESPACE) -> str:
        """Fully qualified name under `namespace`."""
        return self.name if self.name.startswith('/') else f'{namespace.rstrip("/")}/{self.name}'


CLOCK = Topic('/clock', 'rosgraph_msgs/msg/Clock', 'sim time, one message per step')
ODOM = Topic('odom', 'nav_msgs/msg/Odometry',
             'measured pose in odom (ENU), twist in base_link (FLU); covariance from the noise model')
ESTIMATE_ODOM = Topic('estimate/odom', 'nav_msgs/msg/Odometry', "the UKF's state estimate, covariance from P")
ESTIMATE_LUMPED_UNCERTAINTY = Topic('estimate/lumped_uncertainty', 'airship_msgs/msg/LumpedUncertainty',
                                    'estimated lumped uncertainty, base_link (N, N m), 6x6 covariance')
TRUTH_ODOM = Topic('truth/odom', 'nav_msgs/msg/Odometry', 'noise-free state (analysis only)', truth=True)
TRUTH_LUMPED_UNCERTAINTY = Topic('truth/lumped_uncertainty', 'airship_msgs/msg/LumpedUncertainty',
                                 'what the nominal model misses (analysis only)', truth=True)
REFERENCE = Topic('reference', 'trajectory_msgs/msg/MultiDOFJointTrajectory',
                  'one point: pose, velocity, acceleration in odom (ENU)')
ACTUATORS = Topic('control/actuators', 'airship_msgs/msg/ActuatorCommand',
                  'thrust N, tilt rad, elevators rad, rudder rad, tail thrust N')
WRENCH = Topic('control/wrench', 'geometry_msgs/msg/WrenchStamped',
               'the generalized force the controller asked for, base_link')
CONTROLLER_STATE = Topic('control/state', 'airship_msgs/msg/ControllerState',
                         'sliding surface, tracking error, desired pose, saturation, controller kind')
APPLIED = Topic('actuators/applied', 'airship_msgs/msg/ActuatorCommand',
                'what the plant applied after limits and lags')
DIAGNOSTICS = Topic('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', 'per node, about 1 Hz')

TOPICS = (CLOCK, ODOM, ESTIMATE_ODOM, ESTIMATE_LUMPED_UNCERTAINTY, TRUTH_ODOM,
          TRUTH_LUMPED_UNCERTAINTY, REFERENCE, ACTUATORS, WRENCH, CONTROLLER_STATE, APPLIED,
          DIAGNOSTICS)
