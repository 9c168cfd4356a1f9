"""Unscented Kalman filter on the lumped uncertainty (model.md, "Observer").

State x = [eta (6), nu (6), d (6)]: pose (NED, ZYX Euler), body velocities (FRD) and the lumped
uncertainty d (N, N m, body FRD), modelled constant (d_dot = 0). Process model: explicit Euler at
the step dt with the nominal model, nu_dot = M^-1 (F_d + A + G + P(u) + d), u the applied
actuators (the observer runs the nominal actuator lag on the commands it is sent). Measurement:
eta and nu, linear. Angle residuals are wrapped; P is kept symmetric; a failed Cholesky resets P
to P0 around the current mean and is counted, never raised.

`LumpedUncertaintyUKF` subclasses filterpy's `UnscentedKalmanFilter` so that the 37 sigma points
are built, propagated through the process model and recombined in one jitted call; filterpy
supplies the filter state and the Merwe weights. The measurement is linear, h(x) = H x with
H = [I 0], so the unscented transform of the sigma points gives exactly z_pred = H x and
S = H P H^T + R, and the update is the Kalman one. The stock filter with the per-point functions
of this module gives the same numbers to rounding (tested).
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, NamedTuple

import numpy as np
import scipy.linalg
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter
from numba import njit
from pydantic import Field
from pydantic.dataclasses import dataclass as file_dataclass

from airship_model import model
from airship_model.config import FILE_CONFIG, Real, load_ros_parameters
from airship_model.model import Params
from airship_model.vehicle import Vehicle

STATE_SIZE = 18
MEASUREMENT_SIZE = 12
ANGLES = slice(3, 6)

Alpha = Annotated[Real, Field(gt=0.0, le=1.0)]
Beta = Annotated[Real, Field(ge=0.0, le=10.0)]
#: n + kappa >= 1 for the n = 18 states: below it the sigma points' spread is not real.
Kappa = Annotated[Real, Field(ge=1.0 - STATE_SIZE, le=100.0)]
StepLength = Annotated[Real, Field(gt=0.0, le=0.1)]
#: Standard deviations (in the unit of the field's name): 0 allowed where a state may be
#: known exactly; the lumped uncertainty's process noise and R must be above 0, or the
#: estimate cannot move and R is singular (the filter would reset its covariance every step).
PositionStd = Annotated[Real, Field(ge=0.0, le=100.0)]
AngleStd = Annotated[Real, Field(ge=0.0, le=math.pi)]
SpeedStd = Annotated[Real, Field(ge=0.0, le=20.0)]
LumpedStd = Annotated[Real, Field(ge=0.0, le=1e4)]
LumpedProcessStd = Annotated[Real, Field(gt=0.0, le=1e4)]
MeasurementStd = tuple[Annotated[Real, Field(gt=0.0, le=100.0)],
                       Annotated[Real, Field(gt=0.0, le=math.pi)],
                       Annotated[Real, Field(gt=0.0, le=20.0)],
                       Annotated[Real, Field(gt=0.0, le=20.0)]]


@file_dataclass(frozen=True, config=FILE_CONFIG)
class ObserverConfig:
    """Tuning of the UKF. Standard deviations per block of three axes; process noise is per
    step of `nominal_step_s` and scales with the actual step."""

    alpha: Alpha
    beta: Beta                                  # 2 is optimal for Gaussian priors
    kappa: Kappa
    nominal_step_s: StepLength
    # P0: measured states at the measurement noise, d at 10-20 % of the largest force.
    initial_std_position_m: PositionStd
    initial_std_attitude_rad: AngleStd
    initial_std_velocity_m_s: SpeedStd
    initial_std_rate_rad_s: SpeedStd
    initial_std_force_N: LumpedStd
    initial_std_moment_N_m: LumpedStd
    # Q per nominal step: kinematics near exact, dynamics moderate, d from how fast it changes.
    process_std_position_m: PositionStd
    process_std_attitude_rad: AngleStd
    process_std_velocity_m_s: SpeedStd
    process_std_rate_rad_s: SpeedStd
    process_std_force_N: LumpedProcessStd
    process_std_moment_N_m: LumpedProcessStd
    # R when the odometry carries no covariance (position m, attitude rad, velocity m/s,
    # rate rad/s).
    measurement_std: MeasurementStd

    def initial_covariance(self) -> np.ndarray:
        """P0, diagonal."""
        return np.diag(np.repeat([self.initial_std_position_m, self.initial_std_attitude_rad,
                                  self.initial_std_velocity_m_s, self.initial_std_rate_rad_s,
                                  self.initial_std_force_N, self.initial_std_moment_N_m], 3) ** 2)

    def process_covariance(self, dt: float) -> np.ndarray:
        """Q for a step of dt seconds, diagonal."""
        per_step = np.repeat([self.process_std_position_m, self.process_std_attitude_rad,
                              self.process_std_velocity_m_s, self.process_std_rate_rad_s,
                              self.process_std_force_N, self.process_std_moment_N_m], 3) ** 2
        return np.diag(per_step * (dt / self.nominal_step_s))

    def default_measurement_std(self) -> np.ndarray:
        """Per-axis standard deviation of [eta, nu] used when odometry has no covariance."""
        return np.repeat(self.measurement_std, 3)


@njit(cache=True)
def observer_transition(x: np.ndarray, dt: float, applied: np.ndarray, params: Params,
                        out: np.ndarray | None = None, scratch: np.ndarray | None = None
                        ) -> np.ndarray:
    """Explicit Euler step of the observer's process model over dt seconds (d held). Into `out`
    if given (not `x`); `scratch`: a (8, 6) array it may use (the sigma points share one)."""
    if out is None:
        out = np.empty(STATE_SIZE)
    if scratch is None:
        scratch = np.empty((8, 6))
    eta = x[:6]
    nu = x[6:12]
    rot = scratch[5:, :3]
    model.rotation_body_to_ned(eta[3], eta[4], eta[5], rot)
    eta_dot = model.kinematics(eta, nu, scratch[0], rot)
    nu_dot = model.dynamics(eta, nu, applied, params, x[12:], scratch[1], rot, scratch[2:5])
    for i in range(6):
        out[i] = x[i] + dt * eta_dot[i]
        out[6 + i] = x[6 + i] + dt * nu_dot[i]
    out[12:] = x[12:]
    return out


@njit(cache=True)
def _wrap_angle_columns(values: np.ndarray) -> None:
    """Wrap columns 3:6 of each row to [-pi, pi), in place."""
    for i in range(values.shape[0]):
        model.wrap_euler_angles(values[i])


@njit(cache=True)
def unscented_prediction(x: np.ndarray, covariance: np.ndarray, process_noise: np.ndarray,
                         dt: float, applied: np.ndarray, packed_params: np.ndarray,
                         mean_weights: np.ndarray, cov_weights: np.ndarray, spread: float
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The UKF's predict in one call: Merwe sigma points x +- rows of the upper Cholesky factor of
    spread * P (spread = n + lambda), each through `observer_transition`, then the weighted mean
    (angles as wrapped offsets from the centre point) and covariance plus Q. `packed_params`:
    the nominal model's record in a one-element array (`model.packed`).
    Returns (x_prior, P_prior, propagated sigma points)."""
    params = packed_params[0]
    n = x.shape[0]
    lower = np.linalg.cholesky(spread * covariance)
    sigmas = np.empty((2 * n + 1, n))
    scratch = np.empty((8, 6))
    point = np.empty(n)
    observer_transition(x, dt, applied, params, sigmas[0], scratch)
    for k in range(n):
        model.shifted(x, 1.0, lower[:, k], point)
        observer_transition(point, dt, applied, params, sigmas[k + 1], scratch)
        model.shifted(x, -1.0, lower[:, k], point)
        observer_transition(point, dt, applied, params, sigmas[n + k + 1], scratch)
    offsets = sigmas - sigmas[0]
    _wrap_angle_columns(offsets)
    mean = sigmas[0] + mean_weights @ offsets
    model.wrap_euler_angles(mean)
    deviations = sigmas - mean
    _wrap_angle_columns(deviations)
    weighted = deviations.copy()
    for i in range(weighted.shape[0]):
        weighted[i] *= cov_weights[i]
    prior = weighted.T @ deviations + process_noise
    return mean, 0.5 * (prior + prior.T), sigmas


@njit(cache=True)
def linear_update(x: np.ndarray, covariance: np.ndarray, z: np.ndarray, noise: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                             np.ndarray, np.ndarray, np.ndarray]:
    """Kalman update for z = [eta, nu] = H x, H = [I 0]; angle innovations wrapped.
    Returns (x, P, S, S^-1, K, innovation y)."""
    m = z.shape[0]
    system = covariance[:m, :m] + noise
    system_inv = np.linalg.inv(system)
    gain = np.ascontiguousarray(covariance[:, :m]) @ np.ascontiguousarray(system_inv)
    innovation = z - x[:m]
    model.wrap_euler_angles(innovation)
    posterior = x + gain @ innovation
    model.wrap_euler_angles(posterior)
    updated = covariance - gain @ system @ gain.T
    return (posterior, 0.5 * (updated + updated.T), system, system_inv, gain, innovation)


@njit(cache=True)
def predicted_update(x_prior: np.ndarray, covariance_prior: np.ndarray, eta: np.ndarray,
                     nu: np.ndarray, noise: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                np.ndarray, np.ndarray, bool]:
    """`linear_update` of a prior with the odometry z = [eta, nu]: (x, P, S, S^-1, K, y, z,
    whether the prior and the posterior are finite)."""
    z = np.empty(eta.shape[0] + nu.shape[0])
    z[:eta.shape[0]] = eta
    z[eta.shape[0]:] = nu
    posterior, covariance, system, system_inv, gain, innovation = linear_update(
        x_prior, covariance_prior, z, noise)
    finite = model.all_finite(x_prior) and model.all_finite(posterior)
    return posterior, covariance, system, system_inv, gain, innovation, z, finite


def wrap_angles(values: np.ndarray) -> np.ndarray:
    """Wrap the Euler-angle columns (3:6 of the last axis) to [-pi, pi), rad, in place."""
    values[..., ANGLES] = (values[..., ANGLES] + np.pi) % (2.0 * np.pi) - np.pi
    return values


def residual(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a - b with wrapped angle differences (state or measurement vectors, or rows of them)."""
    return wrap_angles(np.subtract(a, b))


def state_add(x: np.ndarray, dx: np.ndarray) -> np.ndarray:
    """x + dx with the angles wrapped."""
    return wrap_angles(x + dx)


def weighted_mean(sigmas: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Weighted mean of sigma points, angles averaged as wrapped offsets from the first point."""
    centre = sigmas[0]
    return state_add(centre, weights @ residual(sigmas, centre))


def measure(x: np.ndarray) -> np.ndarray:
    """h(x) = [eta, nu]: the linear measurement model."""
    return x[:MEASUREMENT_SIZE]


class LumpedUncertaintyUKF(UnscentedKalmanFilter):
    """filterpy's UKF whose predict and update each run as one jitted call."""

    def __init__(self, dt: float, points: MerweScaledSigmaPoints,
                 packed_params: np.ndarray) -> None:
        """`packed_params`: the nominal model's record in a one-element array (`model.packed`),
        shared with the caller."""
        super().__init__(STATE_SIZE, MEASUREMENT_SIZE, dt, hx=measure, fx=observer_transition,
                         points=points, x_mean_fn=weighted_mean, z_mean_fn=weighted_mean,
                         residual_x=residual, residual_z=residual, state_add=state_add)
        self._packed_params = packed_params
        self._spread = points.alpha**2 * (STATE_SIZE + points.kappa)

    def predict(self, dt: float | None = None, UT: Any = None, fx: Any = None,
                **fx_args: Any) -> None:
        """Sigma points, process model and unscented transform in one call (filterpy's predict
        also re-draws sigma points from the prior for its update; the linear update needs none).
        `predicted`: the result of `prediction` made beforehand with these same inputs."""
        predicted = fx_args.get('predicted')
        self.x, self.P, self.sigmas_f = predicted if predicted is not None else self.prediction(
            self._dt if dt is None else dt, fx_args['applied'])
        self.x_prior, self.P_prior = self.x, self.P

    def prediction(self, dt: float, applied: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What `predict` over dt (s) with `applied` would make of the current x, P and Q
        (x_prior, P_prior, propagated sigma points), without changing the filter."""
        return unscented_prediction(self.x, self.P, self.Q, dt, applied, self._packed_params,
                                    self.Wm, self.Wc, self._spread)

    def update(self, z: np.ndarray, R: Any = None, UT: Any = None, hx: Any = None,
               **hx_args: Any) -> None:
        """Kalman update for the linear measurement of eta and nu (see the module docstring)."""
        self._posterior(*linear_update(self.x, self.P, np.asarray(z, dtype=float),
                                       self.R if R is None else R), np.array(z, copy=True))

    def update_predicted(self, predicted: tuple[np.ndarray, np.ndarray, np.ndarray],
                         eta: np.ndarray, nu: np.ndarray, R: np.ndarray) -> bool:
        """`predict` with a prediction made ahead (x_prior, P_prior, sigma points), then
        `update` with z = [eta, nu], in one jitted call: the observer's usual step. False, and
        the filter unchanged, when the prior or the posterior is not finite or S is singular
        (the guarded steps of `LumpedUncertaintyObserver.observe` then take it)."""
        try:
            *posterior, z, finite = predicted_update(predicted[0], predicted[1], eta, nu, R)
        except np.linalg.LinAlgError:
            return False
        if not finite:
            return False
        self.x_prior, self.P_prior, self.sigmas_f = predicted
        self._posterior(*posterior, z)
        return True

    def _posterior(self, x: np.ndarray, P: np.ndarray, S: np.ndarray,
                   SI: np.ndarray, K: np.ndarray, y: np.ndarray,
                   z: np.ndarray) -> None:
        """The filter's state and filterpy's attributes after an update."""
        self.x, self.P, self.S, self.SI, self.K, self.y, self.z = x, P, S, SI, K, y, z
        self.x_post, self.P_post = self.x, self.P
        self._log_likelihood = None
        self._likelihood = None
        self._mahalanobis = None


def stock_ukf(dt: float, config: ObserverConfig, params: Params) -> UnscentedKalmanFilter:
    """The same filter built from stock filterpy (per-point loops), for comparison."""
    points = MerweScaledSigmaPoints(STATE_SIZE, config.alpha, config.beta, config.kappa,
                                    sqrt_method=scipy.linalg.cholesky)

    def fx(x: np.ndarray, step: float, applied: np.ndarray) -> np.ndarray:
        return observer_transition(x, step, applied, params)

    return UnscentedKalmanFilter(STATE_SIZE, MEASUREMENT_SIZE, dt, hx=measure, fx=fx, points=points,
                                 x_mean_fn=weighted_mean, z_mean_fn=weighted_mean,
                                 residual_x=residual, residual_z=residual, state_add=state_add)


class ObserverEstimate(NamedTuple):
    """The observer's output at time t (s): eta (NED), nu (body FRD), the lumped uncertainty d
    (N, N m, body FRD), the covariance of [eta, nu] (12x12) and of d (6x6), how many covariance
    resets happened so far, and the last update's innovation y and S^-1, from which
    `innovation_nis`. The arrays are views of the filter's own, which each step replaces and
    never writes: read them, do not write them. A named tuple: made at 500 Hz, it costs a
    quarter of what a frozen dataclass does (0.24 against 0.97 us)."""

    t: float
    eta: np.ndarray
    nu: np.ndarray
    lumped_uncertainty: np.ndarray
    state_covariance: np.ndarray
    lumped_uncertainty_covariance: np.ndarray
    covariance_resets: int
    innovation: np.ndarray
    innovation_covariance_inverse: np.ndarray

    @property
    def innovation_nis(self) -> float:
        """The normalised innovation squared of the last update, y^T S^-1 y (made when asked:
        the node reports it once a second)."""
        return float(self.innovation @ self.innovation_covariance_inverse @ self.innovation)


#: Covariance resets on this many odometry samples in a row end the run: the filter is no
#: longer estimating anything (its tuning or the odometry is wrong).
MAX_CONSECUTIVE_RESETS = 10


class ObserverDivergedError(RuntimeError):
    """The observer had to reset its covariance on MAX_CONSECUTIVE_RESETS samples in a row."""


class LumpedUncertaintyObserver:
    """The observer node's core: odometry and actuator commands in, estimates out.

    `observe(stamp_ns, eta, nu, std)` predicts from the previous odometry stamp with the actuators
    the nominal lag model says were applied, then updates with the odometry. `command(u)` records
    the command sent after that odometry; it acts from then on. `predict_ahead()`, while the node
    waits for the next odometry, makes the prediction for the stamp it expects; `observe` uses it
    if that stamp comes, so the estimates are the same, bit for bit, whether it is called or not.
    """

    def __init__(self, vehicle: Vehicle, config: ObserverConfig, *, stock: bool = False) -> None:
        self.config = config
        self._packed_params = model.packed(model.plant_params(vehicle))
        self._p0 = config.initial_covariance()
        if stock:
            self.filter = stock_ukf(config.nominal_step_s, config, self.params)
        else:
            points = MerweScaledSigmaPoints(STATE_SIZE, config.alpha, config.beta, config.kappa)
            self.filter = LumpedUncertaintyUKF(config.nominal_step_s, points,
                                               self._packed_params)
        self._stamp_ns: int | None = None
        self._applied: np.ndarray | None = None
        self._command = np.zeros(6)
        self.covariance_resets = 0
        self._resets_in_a_row = 0
        self._default_r = np.diag(config.default_measurement_std() ** 2)
        self._q_step = -1.0
        self._r_key = b''                          # the bytes of the std that made _r
        self._r = self._default_r
        self._q = np.zeros((STATE_SIZE, STATE_SIZE))
        self._step_ns: int | None = None           # between the last two odometry stamps
        #: (stamp ns, x_prior, P_prior, sigma points) made by `predict_ahead` for that stamp.
        self._ahead: tuple[int, np.ndarray, np.ndarray, np.ndarray] | None = None

    @property
    def params(self) -> Params:
        """The nominal model's parameter record (a view into the packed one the steps take)."""
        return self._packed_params[0]

    @classmethod
    def compile(cls, vehicle: Vehicle, config: ObserverConfig) -> None:
        """Run a throwaway observer of `vehicle` through three steps, so that numba compiles (or
        loads from its cache) the filter's kernels now rather than in a run's first step."""
        observer = cls(vehicle, config)
        step_ns = round(config.nominal_step_s * 1e9)
        for stamp in (0, step_ns, 2 * step_ns):             # the last from a prediction ahead
            observer.observe(stamp, np.zeros(6), np.zeros(6))
            observer.predict_ahead()

    def predict_ahead(self) -> None:
        """Make the prediction for the next odometry, expected one step (the last one) after the
        latest: what it depends on (x, P, the applied actuators, dt) is known before it comes.
        Nothing is made before the second sample, or for the stock filter."""
        self._ahead = None
        if (self._step_ns is None or self._applied is None
                or not isinstance(self.filter, LumpedUncertaintyUKF)):
            return
        dt = self._step_ns / 1e9                  # as observe() will compute it
        self.filter.Q = self._process_noise(dt)
        try:
            predicted = self.filter.prediction(dt, self._applied)
        except (np.linalg.LinAlgError, scipy.linalg.LinAlgError):
            return                                # observe() resets P when the stamp comes
        self._ahead = (self._stamp_ns + self._step_ns, *predicted)

    def _process_noise(self, dt: float) -> np.ndarray:
        """Q for a step of dt s (rebuilt only when dt changes)."""
        if dt != self._q_step:
            self._q, self._q_step = self.config.process_covariance(dt), dt
        return self._q

    def command(self, u: np.ndarray) -> None:
        """Record the actuator command (N, rad) sent after the latest odometry."""
        self._command = np.asarray(u, dtype=float).copy()
        if self._applied is None:
            self._applied = self._command.copy()

    def observe(self, stamp_ns: int, eta: np.ndarray, nu: np.ndarray,
                std: np.ndarray | None = None) -> ObserverEstimate:
        """Fuse one odometry sample stamped `stamp_ns` (integer ns: the time step between two
        samples is exact); `std` is its per-axis 1-sigma (zeros or None: the configured
        default)."""
        r = self._measurement_noise(std)
        ukf = self.filter
        if self._stamp_ns is None:
            z = np.concatenate([eta, nu])
            ukf.x = np.concatenate([z, np.zeros(6)])
            ukf.P = self._p0.copy()
        else:
            dt = (stamp_ns - self._stamp_ns) / 1e9
            applied = self._applied if self._applied is not None else self._command
            ukf.Q = self._process_noise(dt)
            ahead = (self._ahead[1:] if self._ahead is not None and self._ahead[0] == stamp_ns
                     else None)                          # made for this stamp
            self._ahead = None
            if ahead is not None and ukf.update_predicted(ahead, eta, nu, r):
                z = ukf.z
                self._resets_in_a_row = 0
            else:
                z = np.concatenate([eta, nu])
                self._guarded_step(stamp_ns, dt, applied, ahead, z, r)
            self._applied = model.actuator_lag_exact(applied, self._command, dt,
                                                     self._packed_params)
        self._step_ns = None if self._stamp_ns is None else stamp_ns - self._stamp_ns
        self._stamp_ns = stamp_ns
        self._last_measurement = z
        x, covariance = ukf.x, ukf.P
        return ObserverEstimate(stamp_ns / 1e9, x[:6], x[6:12], x[12:], covariance[:12, :12],
                                covariance[12:, 12:], self.covariance_resets, ukf.y, ukf.SI)

    def _guarded_step(self, stamp_ns: int, dt: float, applied: np.ndarray,
                      predicted: tuple[np.ndarray, np.ndarray, np.ndarray] | None,
                      z: np.ndarray, r: np.ndarray) -> None:
        """Predict over dt (s) with the `applied` actuators (or take the prediction made ahead),
        then update with z and R, each guarded (`_guarded`); ObserverDivergedError once the
        covariance was reset on MAX_CONSECUTIVE_RESETS odometry samples in a row."""
        ukf = self.filter

        def mean_only() -> None:
            ukf.x = observer_transition(ukf.x, dt, applied, self.params)

        resets = self.covariance_resets
        ahead = {} if predicted is None else {'predicted': predicted}   # which cannot fail
        self._guarded(lambda: ukf.predict(dt=dt, applied=applied, **ahead), mean_only)
        self._guarded(lambda: ukf.update(z, R=r), lambda: None)
        self._resets_in_a_row = self._resets_in_a_row + 1 if self.covariance_resets > resets else 0
        if self._resets_in_a_row >= MAX_CONSECUTIVE_RESETS:
            raise ObserverDivergedError(
                f'the observer reset its covariance on {self._resets_in_a_row} odometry samples '
                f'in a row (at {stamp_ns / 1e9:.3f} s): its tuning or the odometry is wrong')

    def _measurement_noise(self, std: np.ndarray | None) -> np.ndarray:
        """R from the odometry's per-axis std (rebuilt only when its bytes change), else the
        default."""
        if std is None:
            return self._default_r
        key = std.tobytes()
        if key != self._r_key:
            self._r_key = key
            self._r = (np.diag(np.maximum(np.asarray(std, dtype=float), 1e-9) ** 2) if std.any()
                       else self._default_r)
        return self._r

    def _guarded(self, step: Any, fallback: Any) -> None:
        """Run a filter step; on a failed Cholesky reset P to P0 around the mean and retry; if that
        fails too, run `fallback` (the mean alone) with P = P0. Counted, never raised."""
        ukf = self.filter
        try:
            step()
        except (np.linalg.LinAlgError, scipy.linalg.LinAlgError):
            self.covariance_resets += 1
            ukf.P = self._p0.copy()
            try:
                step()
            except (np.linalg.LinAlgError, scipy.linalg.LinAlgError):
                fallback()
                ukf.P = self._p0.copy()
        if not model.all_finite(ukf.x):
            self.covariance_resets += 1
            ukf.x = np.concatenate([self._last_measurement, np.zeros(6)])
            ukf.P = self._p0.copy()


def load_observer_config(path: str | Path | None = None, **overrides: Any) -> ObserverConfig:
    """The observer node's parameters: the packaged file, then the user's ROS parameter file
    `path` (only what it sets), then `overrides`."""
    defaults = Path(str(resources.files('airship_estimator') / 'params' / 'observer.yaml'))
    return load_ros_parameters(ObserverConfig, defaults, 'observer', Path(path) if path else None,
                               **overrides)
