"""Sliding mode trajectory-tracking control: SMC, and USMC fed with the UKF's lumped uncertainty.

Tracking error e = eta - eta_d (angles wrapped), sliding surface s = e_dot + Lambda e, and
    tau = M J^-1 (eta_dd_d - J_dot nu - Lambda e_dot - K sw(s / Phi)) - (F_d + A_0 + G) - d_hat
with the nominal model (A_0: aerodynamics with the surfaces neutral; the surfaces are allocated)
and d_hat = 0 for the SMC. USMC uses the same gains: that is the paper's comparison. The USMC
passes the UKF's estimate through a first-order low-pass per DOF (`estimate_filter_s`): a UKF
quick enough to keep its state estimate unbiased under a changing d jitters from step to step,
and that jitter would otherwise go straight into the thrust. The thrust tilt follows the
allocated one through a lag of `tilt_lag_s_N2` / T^2 (both controllers): at the trim thrust the
state estimate's noise would otherwise swing the direction of a force that hardly matters.
The vehicle cannot make a pure side force, so the lateral position is tracked through the yaw
reference: psi_d = psi_path - atan(e_ct / lookahead), e_ct the cross-track error (m, > 0 right of
the path). The side force the vehicle needs is made by sideslip instead:
psi_d += (Y_turn - d_Y) / (q |CY_beta|), CY_beta = 2 (CY1 + CY2) the hull and fin side-force
slope. Y_turn, from the nominal model, is what the reference's turn needs (both controllers): the
centripetal force beyond the aerodynamics at zero sideslip. d_Y is the lateral lumped uncertainty,
which no actuator can cancel (USMC only; zero for the SMC). In a steady crosswind w the d_Y term
is the crab angle w / V, because the nominal model's d_Y = q CY_beta w / V does not depend on the
heading. Desired roll and pitch are zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from numba import njit
from pydantic import Field
from pydantic.dataclasses import dataclass as file_dataclass

from airship_controller.allocation import (
    actuators_from_virtual,
    allocate_prioritized,
    control_effectiveness,
)
from airship_controller.feasibility import required_wrench
from airship_controller.trajectory import Reference
from airship_model import model
from airship_model.config import FILE_CONFIG, Positive, Real, load_ros_parameters
from airship_model.model import Params
from airship_model.vehicle import Vehicle

PositiveVector = tuple[Positive, Positive, Positive, Positive, Positive, Positive]
FilterTime = Annotated[Real, Field(ge=0, le=10)]  # s; 0 passes the estimate straight through
FilterVector = tuple[FilterTime, FilterTime, FilterTime, FilterTime, FilterTime, FilterTime]
Priority = Literal[1, 2]  # an axis of the allocation: 1 allocated first, 2 gets what is left
SWITCHING_FUNCTIONS = ('sign', 'sat', 'tanh')


@file_dataclass(frozen=True, config=FILE_CONFIG)
class ControllerConfig:
    """Gains and allocation of the sliding mode controller; vectors are per DOF
    [x, y, z, phi, theta, psi] (SI: m, rad) or per virtual input [Fx, Fz, de, da, dr, Tt]."""

    kind: Literal['smc', 'usmc']
    switching: Literal['sign', 'sat', 'tanh']
    surface_slope: PositiveVector  # Lambda, 1/s
    switching_gain: PositiveVector  # K, m/s^2 and rad/s^2
    boundary_layer: PositiveVector  # Phi, m/s and rad/s
    cross_track_lookahead_m: Positive
    tau_weights: PositiveVector  # X, Y, Z (1/N), L, M, N (1/N m)
    axis_priority: tuple[Priority, Priority, Priority, Priority, Priority, Priority]  # 1 or 2
    input_weights: PositiveVector  # on v / half range
    aileron_share: Annotated[Real, Field(gt=0, lt=1)]  # of the elevator travel
    max_crab_deg: Annotated[Real, Field(ge=0, le=60)]  # sideslip feedforward limit
    estimate_filter_s: FilterVector  # per DOF low-pass on d_hat, s (USMC)
    tilt_lag_s_N2: Annotated[Real, Field(ge=0, le=100)]  # thrust tilt's lag x T^2, s N^2


@dataclass(frozen=True)
class ControlOutput:
    """One control step: actuator command u (N, rad), requested generalized force tau (body FRD,
    N, N m), sliding surface s and tracking error e (per DOF, SI), the reference used (yaw with
    the cross-track term), which actuators sit at a limit and whether any does (`saturated.any()`,
    made in the same jitted call: numpy's any() took 0.8 us of the 500 Hz step)."""

    command: np.ndarray
    wrench: np.ndarray
    sliding_surface: np.ndarray
    tracking_error: np.ndarray
    eta_d: np.ndarray
    saturated: np.ndarray
    any_saturated: bool


@njit(cache=True)
def sliding_mode_law(eta: np.ndarray, nu: np.ndarray, eta_d: np.ndarray, eta_dot_d: np.ndarray,
                     eta_ddot_d: np.ndarray, surface_slope: np.ndarray, switching_gain: np.ndarray,
                     boundary_layer: np.ndarray, switching: int, lumped_uncertainty: np.ndarray,
                     params: Params) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(tau, s, e) of the sliding mode law (module docstring); switching 0 sign, 1 sat, 2 tanh."""
    jac = model.kinematics_matrix(eta)
    e = eta - eta_d
    model.wrap_euler_angles(e)
    e_dot = model.mat_vec(jac, nu) - eta_dot_d
    s = e_dot + surface_slope * e
    ratio = s / boundary_layer
    if switching == 0:
        reaching = np.sign(ratio)
    elif switching == 1:
        reaching = np.minimum(1.0, np.maximum(-1.0, ratio))
    else:
        reaching = np.tanh(ratio)
    eta_ddot_cmd = eta_ddot_d - surface_slope * e_dot - switching_gain * reaching
    jac_rate = model.kinematics_matrix_rate(eta, nu)
    nu_dot_cmd = np.linalg.solve(jac, eta_ddot_cmd - model.mat_vec(jac_rate, nu))
    known = (model.coriolis_centrifugal(nu, params) + model.aerodynamics(nu, np.zeros(6), params)
             + model.aerostatics(eta, params))
    tau = model.mat_vec(params.M, nu_dot_cmd) - known - lumped_uncertainty
    return tau, s, e


@njit(cache=True)
def crab_angle(side_force_N: float, airspeed_m_s: float, params: Params,
               limit_rad: float) -> float:
    """Heading offset (rad, > 0 nose right) whose sideslip makes a side force Y (N, body FRD,
    > 0 right): Y / (q |CY_beta|), limited to +-limit_rad; zero without airspeed."""
    qbar = 0.5 * params.rho * airspeed_m_s * airspeed_m_s
    slope = abs(2.0 * (params.CY1 + params.CY2)) * qbar
    if slope < 1e-6:
        return 0.0
    return min(limit_rad, max(-limit_rad, side_force_N / slope))


@njit(cache=True)
def turn_side_force(reference_eta: np.ndarray, reference_eta_dot: np.ndarray,
                    reference_eta_ddot: np.ndarray, params: Params) -> float:
    """The side force (N, body FRD, > 0 right) that the nominal model needs beyond its
    aerodynamics at zero sideslip to fly the reference's turn: the sway row of the inverse
    dynamics (`feasibility.required_wrench`) at the reference's motion, heading along the path,
    level (where weight and buoyancy make no side force)."""
    tau, _ = required_wrench(reference_eta_dot[:3], reference_eta_ddot[:3], reference_eta[5],
                             reference_eta_dot[5], reference_eta_ddot[5], params)
    return tau[1]


@njit(cache=True)
def heading_reference(reference_eta: np.ndarray, reference_eta_dot: np.ndarray, eta: np.ndarray,
                      eta_dot: np.ndarray, lookahead_m: float) -> tuple[float, float]:
    """Yaw reference with the cross-track term, and its rate: (psi_d, psi_dot_d), rad, rad/s."""
    psi_path, psi_dot_path = reference_eta[5], reference_eta_dot[5]
    c, s = math.cos(psi_path), math.sin(psi_path)
    dx, dy = eta[0] - reference_eta[0], eta[1] - reference_eta[1]
    dx_dot, dy_dot = eta_dot[0] - reference_eta_dot[0], eta_dot[1] - reference_eta_dot[1]
    cross_track = -s * dx + c * dy
    cross_track_rate = -s * dx_dot + c * dy_dot - psi_dot_path * (c * dx + s * dy)
    ratio = cross_track / lookahead_m
    psi_d = psi_path - math.atan(ratio)
    psi_dot_d = psi_dot_path - cross_track_rate / lookahead_m / (1.0 + ratio * ratio)
    return psi_d, psi_dot_d


@njit(cache=True)
def control_step(eta: np.ndarray, nu: np.ndarray, reference_eta: np.ndarray,
                 reference_eta_dot: np.ndarray, reference_eta_ddot: np.ndarray,
                 estimate: np.ndarray, gains: np.ndarray, switching: int, lookahead_m: float,
                 max_crab_rad: float, tau_weights: np.ndarray, secondary_axes: np.ndarray,
                 input_weights: np.ndarray, v_min: np.ndarray, v_max: np.ndarray,
                 packed_params: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One control step: heading reference (cross-track and crab), sliding mode law, allocation.
    `gains` rows are Lambda, K, Phi; `estimate` is zero for the SMC; `packed_params`: the
    nominal model's record in a one-element array (`model.packed`).
    Returns (u clipped to the limits, tau, s, e, eta_d)."""
    params = packed_params[0]
    eta_dot = model.mat_vec(model.kinematics_matrix(eta), nu)
    psi_d, psi_dot_d = heading_reference(reference_eta, reference_eta_dot, eta, eta_dot,
                                         lookahead_m)
    airspeed = math.sqrt(nu[0] * nu[0] + nu[1] * nu[1] + nu[2] * nu[2])
    eta_d = reference_eta.copy()
    side_force = turn_side_force(reference_eta, reference_eta_dot, reference_eta_ddot, params)
    eta_d[5] = psi_d + crab_angle(side_force - estimate[1], airspeed, params, max_crab_rad)
    eta_dot_d = reference_eta_dot.copy()
    eta_dot_d[5] = psi_dot_d
    tau, surface, error = sliding_mode_law(eta, nu, eta_d, eta_dot_d, reference_eta_ddot,
                                           gains[0], gains[1], gains[2], switching, estimate,
                                           params)
    virtual = allocate_prioritized(tau, control_effectiveness(airspeed, params), tau_weights,
                                   secondary_axes, input_weights, v_min, v_max)
    command = actuators_from_virtual(virtual, params.u_max[0])
    command = np.minimum(np.maximum(command, params.u_min), params.u_max)
    return command, tau, surface, error, eta_d


@njit(cache=True)
def saturation(command: np.ndarray, at_u_min: np.ndarray, at_u_max: np.ndarray
               ) -> tuple[np.ndarray, bool]:
    """Which actuators of `command` (N, rad) sit at a limit (`at_u_min`, `at_u_max`: the limits
    moved in by 1e-9 of their unit), and whether any does. Zero thrust is idle, not saturation."""
    saturated = np.empty(command.shape[0], dtype=np.bool_)
    for i in range(command.shape[0]):
        saturated[i] = command[i] <= at_u_min[i] or command[i] >= at_u_max[i]
    saturated[0] = saturated[0] and command[0] > 0.0
    return saturated, saturated.any()


@njit(cache=True)
def lagged_tilt(previous_rad: float, tilt_rad: float, thrust_N: float, dt_s: float,
                tilt_lag_s_N2: float) -> float:
    """The tilt (rad) sent dt_s (s) after `previous_rad`: the allocated `tilt_rad` through a
    first-order lag of time constant `tilt_lag_s_N2` / T^2 (s), T the thrust (N). The direction
    of a small thrust matters little to the force, and at the trim thrust (3.7 N) the state
    estimate's noise would swing it."""
    lag_s = tilt_lag_s_N2 / max(thrust_N * thrust_N, 1e-12)
    return previous_rad + (1.0 - math.exp(-dt_s / lag_s)) * (tilt_rad - previous_rad)


@njit(cache=True)
def control_update(eta: np.ndarray, nu: np.ndarray, reference_eta: np.ndarray,
                   reference_eta_dot: np.ndarray, reference_eta_ddot: np.ndarray,
                   lumped_uncertainty: np.ndarray, state: np.ndarray, estimate_gain: np.ndarray,
                   first_step: bool, use_estimate: bool, tilt_dt_s: float, tilt_lag_s_N2: float,
                   gains: np.ndarray, switching: int, lookahead_m: float, max_crab_rad: float,
                   weights_and_limits: np.ndarray, secondary_axes: np.ndarray,
                   packed_params: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """A whole controller step in one call: the USMC's low-pass of the lumped uncertainty,
    `control_step`, the tilt's lag and which actuators saturate. `state` holds the low-passed
    estimate (0:6) and the last tilt sent (6), updated in place; on the `first_step` the
    estimate starts at the input. `estimate_gain`: the low-pass's gain per DOF for this step;
    `tilt_dt_s` < 0: no lag (the first step, or none configured). `weights_and_limits` rows:
    the tau weights, the input weights, v_min, v_max, and the actuator limits moved in by
    1e-9 (`saturation`). Returns (rows u, tau, s, e, eta_d; saturated; any saturated)."""
    estimate = state[:6]
    if not use_estimate:
        filtered = np.zeros(6)
    else:
        for i in range(6):
            if first_step:
                estimate[i] = lumped_uncertainty[i]
            else:
                estimate[i] = estimate[i] + estimate_gain[i] * (lumped_uncertainty[i] - estimate[i])
        filtered = estimate
    command, tau, surface, error, eta_d = control_step(
        eta, nu, reference_eta, reference_eta_dot, reference_eta_ddot, filtered, gains,
        switching, lookahead_m, max_crab_rad, weights_and_limits[0], secondary_axes,
        weights_and_limits[1], weights_and_limits[2], weights_and_limits[3], packed_params)
    if tilt_dt_s >= 0.0:
        command[1] = lagged_tilt(state[6], command[1], command[0], tilt_dt_s, tilt_lag_s_N2)
    state[6] = command[1]
    saturated, any_saturated = saturation(command, weights_and_limits[4], weights_and_limits[5])
    rows = np.empty((5, 6))
    rows[0], rows[1], rows[2], rows[3], rows[4] = command, tau, surface, error, eta_d
    return rows, saturated, any_saturated


class SlidingModeController:
    """SMC or USMC (`config.kind`) on the nominal model of `vehicle`."""

    def __init__(self, vehicle: Vehicle, config: ControllerConfig) -> None:
        self.config = config
        self._packed_params = model.packed(model.plant_params(vehicle))
        self._use_estimate = config.kind == 'usmc'
        self._switching = SWITCHING_FUNCTIONS.index(config.switching)
        self._gains = np.array([config.surface_slope, config.switching_gain, config.boundary_layer])
        self._secondary_axes = np.array(config.axis_priority) == 2
        u_min, u_max = vehicle.u_min, vehicle.u_max
        surface = min(-u_min[2], u_max[2], -u_min[3], u_max[3])
        aileron = config.aileron_share * surface
        thrust = u_max[0]
        #: The rows `control_update` takes: the tau and input weights, the virtual inputs'
        #: limits, and the actuators' limits moved in by 1e-9 of their unit (a command there
        #: sits at one); the virtual inputs' limits also by name, views of these rows.
        self._weights_and_limits = np.array([
            config.tau_weights, config.input_weights,
            [0.0, -thrust, -(surface - aileron), -aileron, u_min[4], u_min[5]],
            [thrust, thrust, surface - aileron, aileron, u_max[4], u_max[5]],
            u_min + 1e-9, u_max - 1e-9])
        self._v_min, self._v_max = self._weights_and_limits[2:4]
        self._max_crab = math.radians(config.max_crab_deg)
        self._filter_s = np.array(config.estimate_filter_s)
        self._lagged = self._filter_s > 0.0                # the DOFs the low-pass acts on
        #: The low-passed estimate (0:6) and the last tilt sent (6), and the stamp of that step.
        self._state = np.zeros(7)
        self._stamp_ns: int | None = None
        self._gain, self._gain_dt = np.ones(6), -1.0

    @property
    def params(self) -> Params:
        """The nominal model's parameter record (a view into the packed one the step takes)."""
        return self._packed_params[0]

    @classmethod
    def compile(cls, vehicle: Vehicle, config: ControllerConfig) -> None:
        """Run a throwaway controller of `vehicle` once, so that numba compiles (or loads from
        its cache) the control law and the allocation now rather than in a run's first step."""
        zeros = np.zeros(6)
        cls(vehicle, config).command(0, zeros, zeros, Reference(0.0, zeros, zeros, zeros), zeros)

    def _estimate_gain(self, dt: float) -> np.ndarray:
        """The low-pass's gain per DOF for a step of dt s (made again only when dt changes)."""
        if dt != self._gain_dt:
            gain = np.ones(6)
            gain[self._lagged] = 1.0 - np.exp(-dt / self._filter_s[self._lagged])
            self._gain, self._gain_dt = gain, dt
        return self._gain

    def command(self, stamp_ns: int, eta: np.ndarray, nu: np.ndarray, reference: Reference,
                lumped_uncertainty: np.ndarray) -> ControlOutput:
        """Actuator command at `stamp_ns` (integer ns, the odometry stamp: the time steps of the
        low-passes are exact) for the estimated state (eta NED, nu body FRD) and the reference;
        `lumped_uncertainty` (N, N m, body FRD) is used by the USMC only."""
        rows, saturated, any_saturated = self.command_rows(
            stamp_ns, eta, nu, reference.eta, reference.eta_dot, reference.eta_ddot,
            lumped_uncertainty)
        return ControlOutput(*rows, saturated, any_saturated)

    def command_rows(self, stamp_ns: int, eta: np.ndarray, nu: np.ndarray,
                     reference_eta: np.ndarray, reference_eta_dot: np.ndarray,
                     reference_eta_ddot: np.ndarray, lumped_uncertainty: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, bool]:
        """`command` as the node's 500 Hz step takes it, in one jitted call: (rows u, tau, s, e,
        eta_d of one array; saturated; any saturated). The USMC's estimate goes through a
        first-order low-pass per DOF (`estimate_filter_s`), the tilt through `lagged_tilt`."""
        if not isinstance(stamp_ns, (int, np.integer)):
            raise TypeError(f'stamp_ns is {stamp_ns!r}: the stamp in integer nanoseconds')
        first_step = self._stamp_ns is None
        dt_s = 0.0 if self._stamp_ns is None else max(stamp_ns - self._stamp_ns, 0) / 1e9
        tilt_lag_s_N2 = self.config.tilt_lag_s_N2
        result = control_update(
            eta, nu, reference_eta, reference_eta_dot, reference_eta_ddot, lumped_uncertainty,
            self._state, self._estimate_gain(dt_s), first_step, self._use_estimate,
            -1.0 if first_step or tilt_lag_s_N2 <= 0.0 else dt_s, tilt_lag_s_N2, self._gains,
            self._switching, self.config.cross_track_lookahead_m, self._max_crab,
            self._weights_and_limits, self._secondary_axes, self._packed_params)
        self._stamp_ns = stamp_ns
        return result


def load_controller_config(path: str | Path | None = None, **overrides: Any) -> ControllerConfig:
    """The controller node's parameters: the packaged file, then the user's ROS parameter file
    `path` (only what it sets), then `overrides`."""
    defaults = Path(str(resources.files('airship_controller') / 'params' / 'controller.yaml'))
    return load_ros_parameters(ControllerConfig, defaults, 'controller',
                               Path(path) if path else None, **overrides)
