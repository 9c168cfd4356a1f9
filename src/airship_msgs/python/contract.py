"""The graph's interface contract: namespace, topics, their types and QoS, frame ids.

Every node and the recorder take names and QoS from here (pure data: no rclpy). Topic names
are relative to the vehicle namespace (`/airship` by default) unless they start with '/'.
"""

from __future__ import annotations

from dataclasses import dataclass

NAMESPACE = '/airship'

#: The /diagnostics status message by which a node tells the source that every endpoint of its
#: own has matched (repeated until its first input); not a status of the run.
READY_STATUS = 'ready: every endpoint matched, waiting for the clock'

#: Frame ids (REP 103 / 105).
ODOM_FRAME = 'odom'
BASE_LINK_FRAME = 'base_link'


@dataclass(frozen=True)
class Qos:
    """A QoS profile as data (the runtime makes the rclpy profile): reliable or best effort,
    keep-last `depth`, volatile."""

    reliable: bool
    depth: int


#: The lockstep loop's inputs: every message of every step is delivered, in order (the join
#: keeps the loop's nodes within a step of each other; 500 steps is room to spare).
LOCKSTEP_QOS = Qos(reliable=True, depth=500)
#: The recorder: reliable, and deep enough to hold ten seconds of every topic (a loop on the
#: same cores can outrun it for a while: two composed graphs on 2 cores lost one message of
#: 22,000 with a depth of two seconds).
RECORDER_QOS = Qos(reliable=True, depth=5000)
#: What the nodes publish with: reliable, and a writer history as deep as the recorder's queue.
#: The loop runs ahead of the recorder as far as the writers keep what it has not acknowledged:
#: with the lockstep depth (500 steps, 0.25 s of the composed graph), a composed graph beside
#: another on 2 cores lost 2 /clock messages of 2000 to its recorder.
OUTPUT_QOS = Qos(reliable=True, depth=RECORDER_QOS.depth)
#: Inputs from a real vehicle: best effort, the newest five (ROS's sensor-data profile).
SENSOR_QOS = Qos(reliable=False, depth=5)
#: Inputs of the loop in real time: reliable, but only the newest sample is kept, so a node that
#: falls behind takes the newest and never works through a queue of stale ones.
REALTIME_QOS = Qos(reliable=True, depth=1)
#: The profiles a `*_qos` option may name.
QOS_PROFILES = {'lockstep': LOCKSTEP_QOS, 'sensor_data': SENSOR_QOS, 'realtime': REALTIME_QOS}


def qos_profile(name: str) -> Qos:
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

    def resolved(self, namespace: str = NAMESPACE) -> str:
        """Fully qualified name under `namespace`."""
        return self.name if self.name.startswith('/') else f'{namespace.rstrip("/")}/{self.name}'


CLOCK = Topic('/clock', 'rosgraph_msgs/msg/Clock', 'sim time, one message per step')
ODOM = Topic('odom', 'nav_msgs/msg/Odometry',
             'measured pose in odom (ENU), twist in base_link (FLU); covariance from the noise '
             'model')
ESTIMATE_ODOM = Topic('estimate/odom', 'nav_msgs/msg/Odometry',
                      "the UKF's state estimate, covariance from P")
ESTIMATE_LUMPED_UNCERTAINTY = Topic('estimate/lumped_uncertainty',
                                    'airship_msgs/msg/LumpedUncertainty',
                                    'estimated lumped uncertainty, base_link (N, N m), 6x6 '
                                    'covariance')
TRUTH_ODOM = Topic('truth/odom', 'nav_msgs/msg/Odometry', 'noise-free state (analysis only)',
                   truth=True)
TRUTH_LUMPED_UNCERTAINTY = Topic('truth/lumped_uncertainty', 'airship_msgs/msg/LumpedUncertainty',
                                 'what the nominal model misses (analysis only)', truth=True)
REFERENCE = Topic('reference', 'trajectory_msgs/msg/MultiDOFJointTrajectory',
                  'one point: pose, velocity, acceleration in odom (ENU)')
ACTUATORS = Topic('control/actuators', 'airship_msgs/msg/ActuatorCommand',
                  'thrust N, tilt rad, elevators rad, rudder rad, tail thrust N')
WRENCH = Topic('control/wrench', 'geometry_msgs/msg/WrenchStamped',
               'the generalized force the controller asked for, base_link')
CONTROLLER_STATE = Topic('control/state', 'airship_msgs/msg/ControllerState',
                         'sliding surface, tracking error, desired pose, saturation, controller '
                         'kind')
APPLIED = Topic('actuators/applied', 'airship_msgs/msg/ActuatorCommand',
                'what the plant applied after limits and lags')
DIAGNOSTICS = Topic('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', 'per node, about 1 Hz')

TOPICS = (CLOCK, ODOM, ESTIMATE_ODOM, ESTIMATE_LUMPED_UNCERTAINTY, TRUTH_ODOM,
          TRUTH_LUMPED_UNCERTAINTY, REFERENCE, ACTUATORS, WRENCH, CONTROLLER_STATE, APPLIED,
          DIAGNOSTICS)
