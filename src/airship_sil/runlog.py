"""The log of one run: its signals, one row per step, and where each comes from on the wire.

numpy only: the bag reader and the recorder's bag module use it without loading the loop's
nodes (the in-process loop, `airship_sil.loop`, fills it too).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: Logged signals and their widths; all in the cores' frames and SI units.
SIGNALS = {
    't': 1,
    'true_eta': 6, 'true_nu': 6, 'measured_eta': 6, 'measured_nu': 6,
    'reference_eta': 6, 'reference_eta_dot': 6, 'controller_eta_d': 6,
    'estimate_eta': 6, 'estimate_nu': 6,
    'estimate_lumped_uncertainty': 6, 'estimate_lumped_uncertainty_std': 6,
    'true_lumped_uncertainty': 6,
    'command': 6, 'applied': 6, 'wrench': 6, 'sliding_surface': 6, 'tracking_error': 6,
    'saturated': 6,
}


@dataclass
class RunLog:
    """Signals of one run, one row per step (arrays of shape (steps, width))."""

    controller: str
    signals: dict[str, np.ndarray]
    observation_points: dict[str, float]
    wall_time_s: float = 0.0
    covariance_resets: int = 0
    extra: dict[str, object] = field(default_factory=dict)

    @classmethod
    def allocate(cls, controller: str, steps: int, observation_points: dict[str, float]) -> RunLog:
        signals = {name: np.zeros((steps, width)) for name, width in SIGNALS.items()}
        return cls(controller, signals, observation_points)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    @property
    def tracked_from(self) -> str:
        """Whose pose the tracking errors are of: 'truth' (simulated runs), or 'estimate' (the
        observer's, for bags of real flights, which have no truth)."""
        return str(self.extra.get('tracked_from', 'truth'))

    def tracked_eta(self) -> np.ndarray:
        """The pose (NED, rad) that tracking is judged on: true, or estimated (see
        `tracked_from`)."""
        return self['true_eta'] if self.tracked_from == 'truth' else self['estimate_eta']

    def save(self, path: Path) -> None:
        """Write the signals to an .npz file, uncompressed: a 200 s run's 87 MB compressed only
        to 61 MB, and that took 4.6 s per controller (3.1 s at zlib's fastest level)."""
        np.savez(path, **self.signals)


#: Where each logged signal comes from: (topic, array of its decoded message). The in-process
#: loop and the bag reader both fill the log through this table.
SOURCES_OF_SIGNALS: dict[str, tuple[str, str]] = {
    'true_eta': ('truth/odom', 'eta'), 'true_nu': ('truth/odom', 'nu'),
    'measured_eta': ('odom', 'eta'), 'measured_nu': ('odom', 'nu'),
    'reference_eta': ('reference', 'eta'), 'reference_eta_dot': ('reference', 'eta_dot'),
    'controller_eta_d': ('control/state', 'eta_d'),
    'estimate_eta': ('estimate/odom', 'eta'), 'estimate_nu': ('estimate/odom', 'nu'),
    'estimate_lumped_uncertainty': ('estimate/lumped_uncertainty', 'lumped_uncertainty'),
    'estimate_lumped_uncertainty_std': ('estimate/lumped_uncertainty', 'std'),
    'true_lumped_uncertainty': ('truth/lumped_uncertainty', 'lumped_uncertainty'),
    'command': ('control/actuators', 'u'), 'applied': ('actuators/applied', 'u'),
    'wrench': ('control/wrench', 'wrench'),
    'sliding_surface': ('control/state', 'sliding_surface'),
    'tracking_error': ('control/state', 'tracking_error'),
    'saturated': ('control/state', 'saturated'),
}
#: Signals of poses whose angles are logged wrapped to [-pi, pi) (the trajectory's heading is
#: continuous; a quaternion on the wire is not).
WRAPPED_POSES = ('reference_eta', 'controller_eta_d')


def wrap_pose_angles(signals: dict[str, np.ndarray]) -> None:
    """Wrap the angle columns of WRAPPED_POSES in place."""
    for name in WRAPPED_POSES:
        signals[name][:, 3:6] = (signals[name][:, 3:6] + np.pi) % (2.0 * np.pi) - np.pi
